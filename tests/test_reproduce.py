"""granfabric.reproduce: the claim rule, the registry, the report's shape, resume and the command line."""

import json
import math

import pytest

from granfabric.cli import main
from granfabric.errors import OptionError
from granfabric.reproduce import (
    EXPERIMENTS,
    SCALES,
    ClaimSpec,
    Experiment,
    RunSpec,
    claim_status,
    claims_table,
    evaluate_claim,
    format_measured,
    list_experiments,
    not_run,
    run,
)

#: The claim ids that issue 11 requires in every report.
REQUIRED = {
    "qp_law_2d",
    "qp_law_3d",
    "z_c",
    "a_c",
    "same_critical_state",
    "z0_dense",
    "z0_loose",
    "accessible_states_path",
    "weak_fraction",
    "weak_p_share",
    "q_xi1_over_q",
    "weak_forces_uniform",
    "sliding_fraction",
    "sliding_in_weak",
    "sliding_direction",
    "qt_over_q",
    "mu_c_vs_mu_s",
    "dense_peak_loose_monotonic",
    "polydispersity_strength",
    "pentagons_vs_disks_a",
    "pentagons_vs_disks_force_anisotropy",
    "pentagons_vs_disks_qp",
    "edge_contacts_strong",
    "adhesion_tensile_direction",
    "adhesion_low_fabric",
    "adhesion_cohesion_c",
}


def test_every_required_claim_is_in_the_registry_once():
    ids = [c.id for e in EXPERIMENTS.values() for c in e.claims]
    assert len(ids) == len(set(ids))
    assert set(ids) >= REQUIRED


def test_every_experiment_has_every_scale():
    for e in EXPERIMENTS.values():
        assert set(e.parameters) == set(SCALES) and set(e.seconds) == set(SCALES)
        for s in SCALES:
            for r in e.runs(s):
                assert isinstance(r, RunSpec) and r.experiment == e.id


def test_value_rule_uses_the_absolute_tolerance():
    spec = ClaimSpec("z", None, "5", "z_c ~ 3.35", "value", seed=3.35, tolerance=0.1)
    assert claim_status(spec, 3.44) == "reproduced"
    assert claim_status(spec, 3.46) == "off"
    assert claim_status(spec, 3.26) == "reproduced"


def test_difference_rule_compares_with_zero():
    spec = ClaimSpec("law", "qcp", "3", "q/p = ...", "difference", tolerance=0.05)
    assert claim_status(spec, -0.04) == "reproduced"
    assert claim_status(spec, 0.051) == "off"


def test_qualitative_claims_need_their_test():
    spec = ClaimSpec("trend", None, "3", "rises", "qualitative", test="last > first")
    r = evaluate_claim(spec, {"first": 1.0, "last": 2.0}, test=lambda m: m["last"] > m["first"])
    assert r.status == "reproduced" and "last > first" in r.note
    assert evaluate_claim(spec, {"first": 2.0, "last": 1.0}, test=lambda m: m["last"] > m["first"]).status == "off"
    with pytest.raises(OptionError, match="needs its test"):
        evaluate_claim(spec, {})


def test_bad_measurements_and_specs_are_refused():
    spec = ClaimSpec("z", None, "5", "z_c", "value", seed=3.35, tolerance=0.1)
    with pytest.raises(OptionError, match="not finite"):
        claim_status(spec, math.nan)
    with pytest.raises(OptionError, match="expected a number"):
        claim_status(spec, "3.3")
    with pytest.raises(OptionError, match="needs a seed value and a tolerance"):
        ClaimSpec("z", None, "5", "z_c", "value", seed=3.35)
    with pytest.raises(OptionError, match="kind"):
        ClaimSpec("z", None, "5", "z_c", "guess")


def test_not_run_carries_the_reason():
    spec = EXPERIMENTS["pentagons_vs_disks"].claims[0]
    r = not_run(spec, "needs polygons")
    assert r.status == "not_run" and r.note == "needs polygons" and r.measured is None
    assert set(r.to_dict()) >= {"id", "equation", "seed", "measured", "tolerance", "status", "note"}


def test_format_measured():
    assert format_measured(0.123456) == "0.1235"
    assert format_measured(None) == "–"
    assert format_measured({"a": 1.0, "b": [1, 2]}) == "a 1; b [1, 2]"
    assert format_measured(math.nan) == "NaN"


def _mini_evaluate(params, results):
    res, series = results["tiny"]
    c = res["critical"]
    spec = ClaimSpec("mini_law", "qcp", "3", "q/p law", "difference", tolerance=1.0, measure="tiny")
    rel = abs(c["q_over_p"] - 0.5 * (c["a"] + c["a_n"] + c["a_t"])) / c["q_over_p"]
    assert len(series) == res["frames"]
    return [evaluate_claim(spec, rel)], [("mini.png", lambda fig: fig.add_subplot(111).plot(series["q_over_p"]))]


def _mini(strain):
    spec = ClaimSpec("mini_law", "qcp", "3", "q/p law", "difference", tolerance=1.0)
    return Experiment(
        "mini",
        "a tiny biaxial test",
        "3",
        (spec,),
        {s: {"strain": strain} for s in SCALES},
        dict.fromkeys(SCALES, 5),
        lambda p: [RunSpec("mini", "tiny", n=30, inertial=5e-2, strain=p["strain"], every=10, dt_compact=0.1)],
        _mini_evaluate,
    )


def _waiting():
    """An experiment that cannot run here (as pentagons_vs_disks was before the solver had polygons)."""
    spec = ClaimSpec("waiting_claim", None, "6", "needs a feature", "qualitative")
    return Experiment(
        "waiting",
        "needs a solver feature",
        "6",
        (spec,),
        {s: {} for s in SCALES},
        dict.fromkeys(SCALES, 0),
        lambda p: [],
        lambda p, r: ([], []),
        lambda: "needs polygons in the solver, issue 13",
    )


def test_run_writes_report_and_resume_skips_done_runs(tmp_path, monkeypatch):
    monkeypatch.setitem(EXPERIMENTS, "mini", _mini(0.02))
    monkeypatch.setitem(EXPERIMENTS, "waiting", _waiting())
    logs = []
    rep = run(["mini", "waiting"], scale="smoke", output=tmp_path, progress=False, log=logs.append)
    data = json.loads((tmp_path / "report.json").read_text())
    assert data["scale"] == "smoke" and data["granfabric_version"] == rep["granfabric_version"]
    exp = {e["id"]: e for e in data["experiments"]}
    mini = exp["mini"]
    assert mini["seconds"] > 0 and mini["params"] == {"strain": 0.02}
    (claim,) = mini["claims"]
    assert claim["id"] == "mini_law" and claim["status"] in ("reproduced", "off")
    assert claim["status"] == ("reproduced" if abs(claim["measured"]) <= 1.0 else "off")
    assert all(c["status"] == "not_run" and "issue 13" in c["note"] for c in exp["waiting"]["claims"])
    run_dir = tmp_path / "runs" / "mini" / "tiny"
    assert (run_dir / "series.csv").exists() and list((run_dir / "frames").glob("frame_*.npz"))
    assert (tmp_path / "figures" / "mini.png").stat().st_size > 0
    md = (tmp_path / "report.md").read_text()
    assert "`mini_law`" in md and "figures/mini.png" in md
    logs.clear()
    run(["mini"], scale="smoke", output=tmp_path, resume=True, progress=False, log=logs.append)
    assert any("1 run(s) already done, 0 to run" in m for m in logs)
    # another spec is another run: not skipped
    monkeypatch.setitem(EXPERIMENTS, "mini", _mini(0.03))
    logs.clear()
    run(["mini"], scale="smoke", output=tmp_path, resume=True, progress=False, log=logs.append)
    assert not any("already done" in m for m in logs)


def test_claims_table_lists_each_claim():
    rep = {"experiments": [{"id": "x", "claims": [not_run(EXPERIMENTS["adhesion_2d"].claims[0], "why").to_dict()]}]}
    t = claims_table(rep)
    assert "`adhesion_tensile_direction`" in t and "**not_run**" in t


def test_run_refuses_unknown_names(tmp_path):
    with pytest.raises(OptionError, match="scale"):
        run(scale="huge", output=tmp_path)
    with pytest.raises(OptionError, match="experiment"):
        run(["nope"], output=tmp_path)
    with pytest.raises(OptionError, match="jobs"):
        run(["biaxial_2d"], output=tmp_path, jobs=0)


def test_list_names_claims_sizes_and_times(monkeypatch):
    monkeypatch.setitem(EXPERIMENTS, "waiting", _waiting())
    text = list_experiments()
    for e in EXPERIMENTS:
        assert e in text
    assert (
        "of simulation (measured)" in text and "(estimated lower bound)" in text and "not run: needs polygons" in text
    )
    assert "small:" in list_experiments("small") and "paper:" not in list_experiments("small")


def test_cli_list_and_usage_errors(capsys, tmp_path):
    assert main(["reproduce", "--list"]) == 0
    assert "qp_law_2d" in capsys.readouterr().out
    assert main(["reproduce"]) == 2
    assert "needs -o DIR" in capsys.readouterr().err
    assert main(["reproduce", "--list", "-o", str(tmp_path)]) == 2
    assert main(["reproduce", "nope", "-o", str(tmp_path)]) == 2
    assert "experiment" in capsys.readouterr().err


def test_update_readme_rewrites_only_the_marked_section(tmp_path):
    from granfabric.errors import FormatError
    from granfabric.reproduce import report as R

    rep = {
        "scale": "small",
        "jobs": 2,
        "granfabric_version": "0",
        "seconds_total": 600.0,
        "seconds_simulated": 1200.0,
        "machine": {"cpus": 2, "load_average_start": [2.0], "load_average_end": [2.0]},
        "experiments": [
            {
                "id": "biaxial_2d",
                "claims": [
                    {
                        "id": "z_c",
                        "equation": "fig:az",
                        "seed": 3.35,
                        "measured": 3.3,
                        "tolerance": 0.1,
                        "status": "reproduced",
                        "note": "",
                        "details": {
                            "conventions": {"z_bulk": {"dense": 3.3, "loose": 3.3}},
                            "inertial_sensitivity": {"inertial": [1e-3, 4e-3], "value": [3.3, 3.2]},
                        },
                    }
                ],
            }
        ],
    }
    (tmp_path / "report.json").write_text(json.dumps(rep))
    readme = tmp_path / "README.md"
    readme.write_text("intro\n" + R.README_BEGIN.format(path="x") + "\nold\n" + R.README_END + "\nrest\n")
    assert R.update_readme(readme, tmp_path / "report.json", "ref/small")
    text = readme.read_text()
    assert text.startswith("intro\n") and text.endswith("\nrest\n") and "old" not in text
    assert (
        "| `z_bulk` | 3.3 | 3.3 |" in text
        and "20 min of simulation in all on 2 CPUs" in text
        and "the last invocation ran 10 min" in text
        and "3.3 at I = 0.001" in text
    )
    assert not R.update_readme(readme, tmp_path / "report.json", "ref/small")  # idempotent
    readme.write_text("no markers\n")
    with pytest.raises(FormatError, match="markers"):
        R.update_readme(readme, tmp_path / "report.json", "ref/small")


def test_runspec_test_kind_is_checked_and_old_specs_still_match(tmp_path):
    from granfabric.reproduce import load_run

    with pytest.raises(OptionError, match="test"):
        RunSpec("x", "y", test="triaxial")
    spec = RunSpec("x", "y")
    old = {k: v for k, v in spec.to_dict().items() if k not in ("test", "cohesion", "pressure")}
    (tmp_path / "result.json").write_text(json.dumps({"spec": old}))
    (tmp_path / "series.csv").write_text("frame\n0\n")
    assert load_run(tmp_path, spec) is not None  # written before those fields existed: their defaults
    assert load_run(tmp_path, RunSpec("x", "y", cohesion=0.3)) is None


def test_run_spec_solver():
    from granfabric.errors import OptionError
    from granfabric.reproduce import EXPERIMENTS, RunSpec

    assert RunSpec("e", "r").solver == "nlgs"
    with pytest.raises(OptionError, match="solver"):
        RunSpec("e", "r", solver="cg")
    with pytest.raises(OptionError, match=r"solver 'hybrid' is for the walled tests of disks and spheres"):
        RunSpec("e", "r", solver="hybrid", test="simple_shear")
    with pytest.raises(OptionError, match=r"solver 'hybrid' is for the walled tests of disks and spheres"):
        RunSpec("e", "r", solver="hybrid", shape="pentagon")
    # issue 15: the 3D experiment shears with the hybrid solver, every other experiment with NLGS
    for exp in EXPERIMENTS.values():
        for spec in exp.make_runs(exp.parameters["smoke"]):
            assert spec.solver == ("hybrid" if exp.id == "triaxial_3d" else "nlgs"), spec.key
