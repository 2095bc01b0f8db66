"""The README's periodic-cell tables are generated from the committed runs (benchmarks/validate_periodic.py)."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("validate_periodic", ROOT / "benchmarks" / "validate_periodic.py")
assert _spec is not None and _spec.loader is not None
vp = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(vp)

REFDIR = ROOT / "reference_data" / "nscd"


def test_readme_periodic_tables_equal_the_committed_runs():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    blocks = vp.readme_blocks(readme)
    assert {"2000", "500", "3d_500"} <= set(blocks), "README.md lost a generated periodic table"
    assert set(blocks) <= set(vp.README_TABLES)
    for name, block in blocks.items():
        assert block == vp.readme_block(name, REFDIR), (
            f"README.md's periodic table {name!r} is stale: run python benchmarks/validate_periodic.py --readme README.md"
        )
    assert vp.update_readme(readme, REFDIR) == readme


def test_the_2000_table_shows_every_route_of_the_json_and_the_walled_runs(tmp_path):
    results = json.loads((REFDIR / "periodic_2000.json").read_text())["results"]
    table = vp.readme_table("2000", REFDIR)
    head = table.splitlines()[0]
    for route in results:
        assert f"2,000 periodic {route}" in head
    assert "walls, 2,000 dense, I = 1e-3" in head and "walls, 2,000 loose, I = 1e-3" in head
    walls = json.loads((REFDIR / "validation_2000.json").read_text())["results"]
    z_row = next(line for line in table.splitlines() if line.startswith("| z_c (non-rattler) |"))
    assert f"| {walls['dense']['z_c']:.3g} | {walls['loose']['z_c']:.3g} |" in z_row
    # only the routes present: a JSON with one route gives a table with one periodic column
    one = {"results": {"loose": results[next(iter(results))] | {"route": "loose"}}}
    (tmp_path / "periodic_2000.json").write_text(json.dumps(one))
    for _, name, _ in vp.README_TABLES["2000"][3]:
        (tmp_path / name).write_text((REFDIR / name).read_text())
    head = vp.readme_table("2000", tmp_path).splitlines()[0]
    assert "periodic loose" in head and "periodic dense" not in head


@pytest.mark.parametrize("name", sorted(vp.README_TABLES))
def test_every_readme_table_names_its_sources(name):
    src, _, _, walls = vp.README_TABLES[name]
    if not (REFDIR / src).exists():
        pytest.skip(f"{src} is not committed yet")
    block = vp.readme_block(name, REFDIR)
    assert block.startswith(f"<!-- periodic-table:begin {name} - generated from reference_data/nscd/{src}")
    for _, f, _ in walls:
        assert f in block.splitlines()[0]
