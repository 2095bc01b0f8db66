"""The README's polygon section holds the text generated from the committed runs (issue 13)."""

import importlib.util
import json
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("validate_polygons", ROOT / "benchmarks" / "validate_polygons.py")
V = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(V)
DATA = ROOT / "reference_data" / "nscd"


def _between(text, name):
    a, b = f"<!-- {name}:start -->\n", f"<!-- {name}:end -->"
    return text[text.index(a) + len(a) : text.index(b)].strip()


def test_readme_speed_paragraph_is_generated_from_the_benchmark():
    bench = json.loads((DATA / "bench_polygons_1000.json").read_text())
    assert _between((ROOT / "README.md").read_text(), "polygons-speed") == V.speed_text(bench), (
        "README.md's polygon section is stale: run python benchmarks/validate_polygons.py report --readme README.md"
    )
    assert bench["ratio_step"] <= 4.0  # the goal, as measured (not timed here)


def test_readme_s1_s2_table_is_generated_from_the_runs():
    files = [DATA / f"polygons_{s}_2000.json" for s in ("pentagon", "disk")]
    if not all(f.exists() for f in files):
        pytest.skip("the S1/S2 runs are not committed")
    pent, disk = (json.loads(f.read_text()) for f in files)
    assert _between((ROOT / "README.md").read_text(), "polygons-table") == V.readme_table(pent, disk)
