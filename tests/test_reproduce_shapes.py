"""reproduce pentagons_vs_disks (issue 13): RunSpec.shape, the polygon columns of frame_extras, the evaluation."""

from __future__ import annotations

import dataclasses
import json
import math
import pathlib
import sys

import numpy as np
import pytest

from granfabric import shapes as gshapes
from granfabric.errors import OptionError
from granfabric.reproduce import EXPERIMENTS, RunSpec, load_run
from granfabric.reproduce.experiments import WEAK_FABRIC_MARGIN
from granfabric.reproduce.runs import SHAPE_COLUMNS, frame_extras

ROOT = pathlib.Path(__file__).resolve().parent.parent


# ------------------------------------------------------------------ RunSpec
def test_runspec_shape_is_checked():
    with pytest.raises(OptionError, match="shape"):
        RunSpec("x", "y", shape="square")
    with pytest.raises(OptionError, match="needs dim=2 and test='walls'"):
        RunSpec("x", "y", shape="pentagon", dim=3)
    with pytest.raises(OptionError, match="needs dim=2 and test='walls'"):
        RunSpec("x", "y", shape="pentagon", test="simple_shear")
    assert RunSpec("x", "y", shape="pentagon").shape == "pentagon"


def test_the_default_shape_keeps_every_existing_run_identity(tmp_path):
    committed = json.loads((ROOT / "reference_data/reproduce/small/report.json").read_text())
    names = {e["id"]: [r["name"] for r in e["runs"]] for e in committed["experiments"]}
    for eid, e in EXPERIMENTS.items():
        if eid == "pentagons_vs_disks":
            continue
        for scale in ("smoke", "small", "paper"):
            for spec in e.runs(scale):
                assert spec.shape == "disk" and spec == dataclasses.replace(spec, shape="disk")
                assert spec.key == f"{eid}/{spec.name}"
        if names.get(eid):  # the committed report's runs are still the registry's
            assert names[eid] == [s.name for s in e.runs("small")]
    # a result.json written before the field existed (no "shape" in its spec) is still this run's
    spec = EXPERIMENTS["biaxial_2d"].runs("small")[0]
    old = {k: v for k, v in spec.to_dict().items() if k != "shape"}
    (tmp_path / "result.json").write_text(json.dumps({"spec": old}))
    (tmp_path / "series.csv").write_text("frame\n0\n")
    assert load_run(tmp_path, spec) is not None
    assert load_run(tmp_path, dataclasses.replace(spec, shape="pentagon")) is None


def test_the_experiment_runs_one_pentagon_and_one_disk_sample():
    e = EXPERIMENTS["pentagons_vs_disks"]
    assert e.unavailable is None
    for scale in ("smoke", "small", "paper"):
        pent, disk = e.runs(scale)
        assert (pent.shape, disk.shape) == ("pentagon", "disk")
        for r in (pent, disk):
            assert r.distribution == "seed3" and r.mu_s == 0.4 and r.route == "loose" and r.dim == 2
        assert dataclasses.replace(pent, shape="disk", name="disk", n=disk.n) == disk
    assert [r.n for r in e.runs("paper")] == [14400, 10000]
    assert all(r.n <= 100 for r in e.runs("smoke")) and all(r.n >= 400 for r in e.runs("small"))


# ------------------------------------------------------------ frame_extras
@pytest.fixture(scope="module")
def pile_frame():
    pytest.importorskip("numba")
    sys.path.insert(0, str(ROOT / "tests"))
    from test_nscd_polygons import _pile

    from granfabric.nscd import frame_from_state
    from granfabric.nscd.walls import Box

    sim = _pile(n=36, mu=0.4)
    sim.run(400, on_nonconvergence="ignore")
    return frame_from_state(sim, box=Box.standard(2))


def test_frame_extras_on_a_polygon_frame_with_edge_edge_pairs(pile_frame):
    c = pile_frame.contacts
    assert (c.contact_type == 1).sum() >= 2  # at least one edge-edge pair
    ex = frame_extras(pile_frame, mu_s=0.4)  # default: a frame with contact groups gets the shape columns
    assert set(SHAPE_COLUMNS.values()) <= set(ex)
    # independently: merge the pairs, the strong network over the merged contacts
    merged = gshapes.merge_groups(c)
    strong = merged.f_n >= merged.f_n.mean()
    double = merged.contact_type == 1
    assert ex["edge_edge_fraction"] == pytest.approx(double.mean(), rel=1e-12)
    assert ex["edge_edge_share_of_strong"] == pytest.approx((double & strong).sum() / strong.sum(), rel=1e-12)
    bf = gshapes.both_frames(merged)
    assert ex["a_c_normal"] == bf.normal.a and ex["a_n_normal"] == bf.normal.a_n and ex["a_t_normal"] == bf.normal.a_t
    assert ex["a_b_branch"] == bf.branch.a and ex["a_ln_branch"] == bf.branch.a_n
    assert ex["a_c_normal"] != ex["a_b_branch"]  # polygons: the two frames differ
    assert gshapes.shape_statistics(pile_frame)["double_share_of_strong"] == ex["edge_edge_share_of_strong"]
    assert "z_bulk" in frame_extras(pile_frame, mu_s=0.4, shapes=False)
    assert "a_c_normal" not in frame_extras(pile_frame, mu_s=0.4, shapes=False)


def test_frame_extras_on_one_edge_edge_pair_and_on_disks():
    pytest.importorskip("numba")
    from granfabric.contacts import Frame
    from granfabric.nscd import frame_from_state
    from granfabric.nscd.polygon_solver import PolygonDynamics
    from granfabric.nscd.polygons import PolygonShapes

    sh = PolygonShapes.regular(5, [1.0, 1.0])
    x = np.array([[0.0, 0.0], [0.0, 2 * np.cos(np.pi / 5)]])  # flat sides touching
    sim = PolygonDynamics(x, sh, angle=np.array([np.pi / 5, 0.0]), dt=1e-3, velocity=[[0, 1], [0, -1]], tol=1e-10)
    sim.step()
    fr = frame_from_state(sim)
    ex = frame_extras(fr, mu_s=0.4)
    assert ex["edge_edge_fraction"] == 1.0 and ex["edge_edge_share_of_strong"] == 1.0
    assert ex["a_c_normal"] == pytest.approx(2.0)  # one merged contact: every normal along one axis
    # a frame without types (disks) asked for the shape columns: both frames coincide, no edge-edge share
    c = fr.contacts
    plain = dataclasses.replace(c, contact_type=None, contact_group=None)
    disks = Frame(contacts=plain, particles=fr.particles, metadata=fr.metadata, step=fr.step, time=fr.time)
    ex = frame_extras(disks, mu_s=0.4, shapes=True)
    assert math.isnan(ex["edge_edge_fraction"]) and "no contact types" in ex["extras_notes"]
    assert "a_c_normal" not in frame_extras(disks, mu_s=0.4)


# -------------------------------------------------------------- evaluation
def _results(**over):
    import pandas as pd

    crit = {
        "pentagon": {
            "a_c_normal": 0.15,
            "a_b_branch": 0.12,
            "a": 0.18,
            "a_n_normal": 0.45,
            "a_t_normal": 0.18,
            "q_over_p": 0.5,
            "edge_edge_share_of_strong": 0.6,
            "edge_edge_fraction": 0.3,
        },
        "disk": {
            "a_c_normal": 0.3,
            "a_b_branch": 0.3,
            "a": 0.3,
            "a_n_normal": 0.27,
            "a_t_normal": 0.06,
            "q_over_p": 0.3,
        },
    }
    for key, v in over.items():
        shape, col = key.split("__")
        crit[shape][col] = v
    out = {}
    for shape, c in crit.items():
        res = {"critical": c, "critical_window_found": True, "window_start": 2, "solid_fraction_0": 0.8}
        out[shape] = (res, pd.DataFrame({"axial_strain": np.linspace(0.01, 0.2, 10)}))
    return out


def _statuses(results):
    e = EXPERIMENTS["pentagons_vs_disks"]
    claims, figs = e.evaluate(e.parameters["small"], results)
    assert [c.id for c in claims] == [c.id for c in e.claims] and figs
    return {c.id: c for c in claims}


def test_evaluation_passes_on_the_seeds_picture():
    got = _statuses(_results())
    assert all(c.status == "reproduced" for c in got.values())
    assert "Enrichment (share of strong / share of all contacts): 2.00" in got["edge_contacts_strong"].note
    assert "normal frame" in got["pentagons_vs_disks_a"].note and "branch" in got["pentagons_vs_disks_a"].note


@pytest.mark.parametrize(
    ("claim", "over"),
    [
        ("pentagons_vs_disks_a", {"pentagon__a_c_normal": 0.3 - WEAK_FABRIC_MARGIN + 0.01}),
        ("pentagons_vs_disks_a", {"disk__a_c_normal": 0.45, "pentagon__a_c_normal": 0.2}),  # disks not ~0.3
        ("pentagons_vs_disks_force_anisotropy", {"pentagon__a_n_normal": 0.26}),
        ("pentagons_vs_disks_force_anisotropy", {"pentagon__a_t_normal": 0.05}),
        ("pentagons_vs_disks_qp", {"pentagon__q_over_p": 0.29}),
        ("edge_contacts_strong", {"pentagon__edge_edge_share_of_strong": 0.45}),
    ],
)
def test_each_claim_can_fail(claim, over):
    got = _statuses(_results(**over))
    assert got[claim].status == "off"
    assert all(c.status == "reproduced" for cid, c in got.items() if cid != claim)


# ------------------------------------------------------- the chain, tiny
def test_a_tiny_pentagons_vs_disks_runs_end_to_end(tmp_path, monkeypatch):
    pytest.importorskip("numba")
    import pandas as pd

    from granfabric.reproduce import run

    e = EXPERIMENTS["pentagons_vs_disks"]
    tiny = {**e.parameters["smoke"], "n_pentagon": 24, "n_disk": 24, "strain": 0.01, "frames": 3}
    monkeypatch.setitem(EXPERIMENTS, e.id, dataclasses.replace(e, parameters=dict.fromkeys(("smoke",), tiny)))
    rep = run([e.id], scale="smoke", output=tmp_path, progress=False, log=lambda m: None)
    (entry,) = rep["experiments"]
    assert [c["id"] for c in entry["claims"]] == [c.id for c in e.claims]
    assert all(c["status"] in ("reproduced", "off") for c in entry["claims"]), entry["claims"]
    assert (tmp_path / "figures" / "pentagons_vs_disks.png").stat().st_size > 0
    runs = tmp_path / "runs" / e.id
    pent = json.loads((runs / "pentagon" / "result.json").read_text())
    assert pent["spec"]["shape"] == "pentagon" and set(SHAPE_COLUMNS.values()) <= set(pent["critical"])
    ps, ds = (pd.read_csv(runs / k / "series.csv") for k in ("pentagon", "disk"))
    assert "type_simple_fraction" in ps and not any(c.startswith("type_") for c in ds)
    assert ds["edge_edge_fraction"].isna().all() and np.allclose(ds["a_c_normal"], ds["a_b_branch"])
    assert np.isfinite(ps["edge_edge_share_of_strong"]).all()


def test_the_runs_table_names_the_seeds_distribution():
    from granfabric.reproduce.report import _runs_table

    row = {"name": "pentagon", "n": 400, "route": "loose", "mu_s": 0.4, "size_ratio": 2.0, "inertial": 4e-3,
           "static": True, "solid_fraction_0": 0.77, "z0_bulk": 3.8, "critical_window_found": False,
           "q_over_p_c": 0.47, "z_bulk_c": 3.6, "solver_capped_share": 0.8, "seconds": 10.0}  # fmt: skip
    assert "| 0.4 | seed3 | 0.004 |" in _runs_table([{**row, "distribution": "seed3", "shape": "pentagon"}])
    assert "| 0.4 | 2 | 0.004 |" in _runs_table([row])  # entries written before the field: the span, as before
