"""benchmarks/bench_convergence_3d.py on a tiny sample: its parts run and report what they measured."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("numba")

ROOT = Path(__file__).resolve().parents[1]


def test_tiny_run_writes_json_and_text(tmp_path):
    out = tmp_path / "cv.json"
    r = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / "bench_convergence_3d.py"), "--n", "40", "--warm-steps", "3",
         "--steps", "3", "--orders", "2", "--json", str(out)],
        capture_output=True, text=True, cwd=tmp_path,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    res = json.loads(out.read_text())
    assert [u["solver"] for u in res["uncapped"]] == ["nlgs", "hybrid"]
    for u in res["uncapped"]:
        assert u["steps"] == 3 and u["sweeps_median"] <= u["sweeps_p95"] <= u["sweeps_max"]
        assert u["cpu_30pct_run_s"] == pytest.approx(u["cpu_per_step"] * 0.3 / 8e-5)
    names = [o["order"] for o in res["orders"]]
    assert names[:3] == ["the step's random order", "random order 1", "random order 2"] and "by pair key" in names
    assert all(o["sweeps"] >= 1 for o in res["orders"])
    assert set(res["sweep_price"]) == {"every sweep", "every 10 sweeps", "never"}
    assert out.with_suffix(".txt").read_text() == r.stdout
