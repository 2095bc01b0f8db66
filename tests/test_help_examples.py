"""Every ``--help`` example that names files of this repository runs as written (issue 16, the new-user walk).

Examples are read from each subcommand's ``EPILOG``; continuation lines are joined, comments and
shell redirections dropped, ``-o`` outputs sent to a temporary folder.  Examples that name files a
checkout does not have (your own files) and the simulations (minutes each) are left out; the rest
run in this process.
"""

import importlib
import pathlib
import shlex

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
SUBCOMMANDS = ("analyze", "series", "plot", "reproduce", "simulate", "demo")  # derive: tests/test_symbolic.py
LONG = {"simulate", "demo"}  # runs of the solver: minutes each


def _examples():
    out = []
    for name in SUBCOMMANDS:
        epilog = importlib.import_module(f"granfabric.cli.{name}").EPILOG
        joined, buf = [], ""
        for line in epilog.splitlines():
            s = line.strip()
            if not (s.startswith("granfabric") or buf):
                continue
            buf += " " + s.rstrip("\\").strip() if buf else s.rstrip("\\").strip()
            if not s.endswith("\\"):
                joined.append(buf)
                buf = ""
        for cmd in joined:
            words = shlex.split(cmd.split("  #")[0].split(" > ")[0])
            out.append(pytest.param(words, id=" ".join(words[1:3])))
    return out


@pytest.mark.parametrize("words", _examples())
def test_help_example_runs(words, tmp_path, monkeypatch, capsys):
    from granfabric.cli import main

    sub = words[1]
    if sub in LONG or (sub == "reproduce" and "--list" not in words):
        pytest.skip("a simulation: minutes")
    rest = words[3:] if sub == "plot" else words[2:]
    positional = [w for w in rest[:1] if not w.startswith("-")]  # the input file or run directory
    paths = positional + [w for w in rest if "/" in w or w.endswith((".csv", ".gz", ".dump", ".atoms", ".local"))]
    missing = [w for w in paths if w.startswith("reference_data") and not (ROOT / w).exists()]
    assert not missing, f"the example names repository files that do not exist: {missing}"
    if any(not (ROOT / w).exists() for w in positional):
        pytest.skip("names your own files, or a run of granfabric simulate")
    monkeypatch.chdir(ROOT)
    args = list(words[1:])
    if "-o" in args:
        k = args.index("-o") + 1
        args[k] = str(tmp_path / pathlib.Path(args[k]).name)
    assert main(args) == 0, capsys.readouterr().err
