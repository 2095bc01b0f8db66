"""The version lives in one place: granfabric/_version.py."""

import importlib.metadata

import granfabric
import granfabric._version


def test_one_version():
    version = granfabric._version.__version__
    assert granfabric.__version__ == version
    assert importlib.metadata.version("granfabric") == version  # pyproject.toml reads it (dynamic version)
