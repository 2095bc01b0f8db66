"""benchmarks/cohesion_study.py end to end on a tiny sample: simulate, then analyse (tables and fits written)."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

pytest.importorskip("numba")

_spec = importlib.util.spec_from_file_location(
    "cohesion_study", Path(__file__).resolve().parents[1] / "benchmarks" / "cohesion_study.py"
)
S = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(S)


def test_simulate_then_analyse(tmp_path, capsys):
    work, out = tmp_path / "runs", tmp_path / "out"
    common = ["--n", "24", "--strain", "0.004", "--inertial", "2e-2", "--every", "5", "--max-iter", "200"]
    assert S.main(["simulate", *common, "--etas", "0,1", "--fc", "0.5", "--pressures", "1,2", "-w", str(work)]) == 0
    log = json.loads((work / "log.json").read_text())
    assert set(log["runs"]) == {"eta0_s1", "eta1_s1", "eta0.5_s1", "eta0.25_s2"}
    assert log["runs"]["eta0.25_s2"]["f_c"] == pytest.approx(0.5 * log["runs"]["eta0.25_s2"]["d_mean"])
    assert S.main(["analyse", "-w", str(work), "--fc", "0.5", "--window", "0.5", "-o", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "| q/p (Love-Weber) |" in printed and "| f_c | sigma3 (runs) | c |" in printed
    data = json.loads((out / "cohesion_study.json").read_text())
    assert set(data["runs"]) == set(log["runs"])
    assert data["runs"]["eta0_s1"]["tensile_fraction"] == 0.0
    (fit,) = data["mohr_coulomb"]
    assert fit["sigma3"] == [1.0, 2.0] and fit["n_states"] == sum(fit["blocks_per_state"]) >= 2
    # two states fix the line exactly (no error estimate); more (a run with a second block in its window: the
    # frame count of these 24-particle runs depends on the sample's prepared stress) give a finite one
    assert (fit["c_stderr"] == float("inf")) == (fit["n_states"] == 2)
    assert (out / "cohesion_study.md").read_text() in printed
