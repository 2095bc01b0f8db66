"""Sphinx configuration of granfabric's API reference.

Build from the repository root, with granfabric installed (``pip install -e
".[test,docs]"``): ``python -m sphinx -W --keep-going -b html docs docs/_build/html``.
The pages document the installed package, so the simulator readers resolve
as ``granfabric.adapters``.
"""

import granfabric._version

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
