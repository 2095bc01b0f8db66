"""Sphinx configuration of granfabric's API reference.

Build from the repository root, with granfabric installed (``pip install -e
".[test,docs]"``): ``python -m sphinx -W --keep-going -b html docs docs/_build/html``.
The pages document the installed package, so the simulator readers resolve
as ``granfabric.adapters``.
"""

import pathlib
import sys

# Document the installed package.  ``python -m sphinx`` puts the working
# directory first on sys.path; from the repository root that would import
# granfabric from the source folder, where granfabric.adapters does not exist
# (adapters/ is mapped onto it by package-dir only when installed).
_root = pathlib.Path(__file__).resolve().parent.parent
sys.path[:] = [p for p in sys.path if pathlib.Path(p or ".").resolve() != _root]

import granfabric._version  # noqa: E402 (after the sys.path fix above)

project = "granfabric"
author = "the granfabric contributors"
copyright = "the granfabric contributors"
release = granfabric._version.__version__
version = release

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "numpydoc",
]

exclude_patterns = ["_build"]

# The docstrings give the types in numpydoc sections; keep the signatures short.
autodoc_typehints = "none"
autodoc_member_order = "bysource"
autosummary_generate = False

# Classes list their own members through autodoc (":members:" in the pages),
# so numpydoc must not add a second table of them (duplicate objects).
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False

html_theme = "alabaster"
html_title = f"granfabric {release}"
