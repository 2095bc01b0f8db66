import os
import types

import matplotlib
import pytest

matplotlib.use("Agg")

os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture
def cli(capsys):
    """``granfabric.cli.main`` in this process: a namespace of returncode, stdout and stderr.

    argparse's exits (bad usage, ``--help``) give their exit code.  For the
    exit code of a real process use a subprocess (``tests/test_nscd_cli.py``'s
    ``run_cli``).
    """
    from granfabric.cli import main

    def run(*args):
        try:
            code = main([str(a) for a in args])
        except SystemExit as exc:  # argparse errors and --help
            code = exc.code
        out, err = capsys.readouterr()
        return types.SimpleNamespace(returncode=code, stdout=out, stderr=err)

    return run
