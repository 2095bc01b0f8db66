"""The README's measured tables are generated from the committed run outputs (benchmarks/readme_tables.py)."""

import importlib.util
import pathlib

ROOT = pathlib.Path(__file__).resolve().parent.parent


def _module():
    spec = importlib.util.spec_from_file_location("readme_tables", ROOT / "benchmarks" / "readme_tables.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_every_generated_block_of_the_readme_equals_its_committed_output():
    mod = _module()
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    for name in mod.BLOCKS:
        block = mod.render(name)
        assert block in text, f"README.md's '{name}' block is stale: run python benchmarks/readme_tables.py"


def test_the_validation_block_carries_the_committed_figures():
    import json

    mod = _module()
    block = mod.render("validation")
    r = json.loads((ROOT / "reference_data/nscd/validation_3d_2000.json").read_text())["results"]["dense"]
    assert f"| q/p, the seed's q = (σ_1 − σ_3)/3 | {r['q_over_p_c']:.3f} |" in block
    assert f"{r['unconverged_steps']:,}" in block


def test_the_solver_speed_block_carries_the_committed_ratios():
    import json

    mod = _module()
    block = mod.render("solver-speed-3d")
    run = json.loads((ROOT / "reference_data/nscd/bench_3d_hybrid.json").read_text())
    for pr in run["problems"]:
        h, s = pr["targets"]["1e-04"]["hybrid"], pr["targets"]["1e-04"]["siconos"]
        if h and s:
            assert f"| {s['time'] / h['time']:.1f}× |" in block
    tri = mod.render("triaxial-hybrid")
    runs = json.loads((ROOT / "reference_data/nscd/triaxial_hybrid_500.json").read_text())["runs"]
    for r in runs.values():
        assert f"| {100 * r['capped_share']:.1f}% |" in tri
