"""Every script in examples/ runs (as a subprocess, from the repository root) and prints its result."""

import os
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
SCRIPTS = sorted((ROOT / "examples").glob("*.py"))


def test_there_are_examples():
    assert len(SCRIPTS) >= 3


@pytest.mark.parametrize("script", SCRIPTS, ids=[s.name for s in SCRIPTS])
def test_example_runs(script, tmp_path):
    env = dict(os.environ, MPLBACKEND="Agg", GRANFABRIC_OUTPUT=str(tmp_path))
    r = subprocess.run(
        [sys.executable, str(script), str(tmp_path)], capture_output=True, text=True, cwd=ROOT, env=env, timeout=120
    )
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip()
    for line in r.stdout.splitlines():
        if line.startswith("wrote "):
            for word in line.split()[1:]:
                if word.endswith(".png"):
                    assert pathlib.Path(word).stat().st_size > 5000
