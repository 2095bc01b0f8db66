"""Progress of a whole run (issue 16, item 8): the compaction stage is shown, series bars have a total.

Bars go only to terminals (tqdm ``disable=None``); here they are forced on into a buffer.
"""

import io
import pathlib
import types

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
LAM = ROOT / "reference_data" / "lammps"

META = {
    "axial_strain": 0.05,
    "q_over_p_walls": 0.3,
    "solver_mean_iterations": 12.0,
    "solver_unconverged_steps": 0,
    "inertial_number": 1e-3,
}


def test_compaction_bar_then_shear_bar():
    from granfabric.cli._simulation import tqdm_stages

    sink = io.StringIO()
    pr = tqdm_stages(0.1, "biaxial", file=sink, disable=False)
    pr.compaction(200, 3e-2, np.array([0.9, 1.1]))
    pr.compaction(400, 2e-5, np.array([1.0, 1.0]))
    assert pr.bar is pr.stage_bar and pr.stage_bar.n == 400
    pr(types.SimpleNamespace(metadata=META))
    assert pr.bar is pr.shear.bar and pr.bar.n == pytest.approx(5.0)
    pr.close()
    text = sink.getvalue()
    assert "biaxial: compaction: 400 steps" in text and "v_rms=2.0e-05" in text and "stress=1" in text
    assert "biaxial: shear:  50%" in text and "q_p=0.300" in text
    assert text.index("compaction") < text.index("shear")


def test_no_bar_on_a_non_terminal():
    from granfabric.cli._simulation import tqdm_stages

    sink = io.StringIO()  # not a terminal: disable=None turns the bars off
    pr = tqdm_stages(0.1, "demo", file=sink)
    pr.compaction(10, 1.0, np.ones(2))
    pr(types.SimpleNamespace(metadata=META))
    pr.close()
    assert sink.getvalue() == ""


def test_periodic_compaction_calls_the_hook():
    from granfabric.nscd.protocols import compact_periodic

    calls = []
    compact_periodic(
        12, 2, max_steps=40, check_every=20, on_nonconvergence="ignore", progress=lambda *a: calls.append(a)
    )
    assert [c[0] for c in calls] == [20, 40]
    assert all(np.isfinite(c[1]) and c[2].shape == (2,) for c in calls)


def test_walled_compaction_feeds_the_stage_bar(monkeypatch):
    from granfabric.cli import _simulation

    seen = {}

    def fake_compact(*args, progress=None, **kw):
        seen["progress"] = progress
        raise RuntimeError("stop")  # builtin-raise: the test stops the run here

    monkeypatch.setattr(_simulation, "compact", fake_compact)
    pr = _simulation.tqdm_stages(0.1, "biaxial", file=io.StringIO())
    with pytest.raises(RuntimeError):
        next(_simulation.simulate_biaxial(10, progress=pr))
    assert seen["progress"] == pr.compaction


@pytest.mark.parametrize("chunk", [7, 13, 14, 1 << 22])
def test_series_total_counts_dump_frames(monkeypatch, chunk):
    from granfabric.cli import _common

    monkeypatch.setattr(_common, "COUNT_CHUNK", chunk)
    assert _common.frame_total(str(LAM / "biax2d.atoms_frames.dump.gz")) == 4
    assert _common.frame_total(str(LAM / "shear3d_triclinic.contacts_frames.dump.gz"), "lammps-dump") == 4
    assert _common.frame_total(str(ROOT / "reference_data" / "synthetic" / "contacts_2d.csv")) is None
    assert _common.frame_total("no such file") is None
