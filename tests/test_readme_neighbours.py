"""The README's from_particles benchmark table is generated from the committed run (no hand-copied numbers)."""

import importlib.util
import json
import pathlib

ROOT = pathlib.Path(__file__).resolve().parents[1]
RESULT = ROOT / "reference_data" / "neighbours" / "bench_neighbours.json"


def _bench():
    spec = importlib.util.spec_from_file_location("_gf_bench_neighbours", ROOT / "benchmarks" / "bench_neighbours.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_readme_table_is_the_committed_run():
    bench = _bench()
    result = json.loads(RESULT.read_text())
    text = (ROOT / "README.md").read_text()
    start, stop = text.index(bench.BEGIN), text.index(bench.END) + len(bench.END)
    assert text[start:stop] == bench.render(result, "reference_data/neighbours/bench_neighbours.json")


def test_the_run_reached_a_million_and_found_the_same_pairs():
    result = json.loads(RESULT.read_text())
    rows = {r["particles"]: r for r in result["rows"]}
    assert 1_000_000 in rows and result["limit_met"] is not None
    assert all(r["same_pairs_brute"] for r in result["rows"])
    assert all(r["same_pairs_ase"] in (True, None) for r in result["rows"])
    assert any(r["same_pairs_ase"] for r in result["rows"])  # ASE ran at some size
