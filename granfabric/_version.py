"""The version of granfabric, kept in this one place.

``pyproject.toml`` reads it at build time (``[tool.setuptools.dynamic]``) and
:data:`granfabric.__version__` imports it.
"""

__version__ = "0.1.0"
