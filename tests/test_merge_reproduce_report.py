"""benchmarks/merge_reproduce_report.py: one experiment's report merged into another, nothing edited by hand."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

from granfabric.errors import FormatError

_spec = importlib.util.spec_from_file_location(
    "merge_reproduce_report", Path(__file__).resolve().parents[1] / "benchmarks" / "merge_reproduce_report.py"
)
M = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(M)


def _claim(cid, status, measured=None):
    return {"id": cid, "equation": None, "seed": None, "measured": measured, "tolerance": None, "status": status,
            "note": "", "details": {}}  # fmt: skip


def _report(experiments, seconds, scale="small", failed=None):
    return {
        "scale": scale,
        "granfabric_version": "0",
        "experiments": experiments,
        "machine": {"cpus": 2, "platform": "x", "python": "3", "load_average_start": [1.0], "load_average_end": [2.0]},
        "seconds_total": 10.0,
        "seconds_simulated": seconds,
        "jobs": 2,
        "failed_runs": failed or {},
    }


def _entry(eid, seconds, status, figures=()):
    return {"id": eid, "title": eid, "section": "6", "params": {}, "seconds": seconds, "runs": [],
            "claims": [_claim(f"{eid}_c", status, 1.0)], "figures": list(figures)}  # fmt: skip


def test_merge_replaces_the_entry_and_keeps_the_rest(tmp_path):
    src, dst = tmp_path / "src", tmp_path / "dst"
    (src / "figures").mkdir(parents=True)
    dst.mkdir()
    (src / "figures" / "p.png").write_bytes(b"png")
    (src / "report.json").write_text(
        json.dumps(_report([_entry("pentagons_vs_disks", 900.0, "off", ["p.png"])], 900.0))
    )
    old = [_entry("biaxial_2d", 5000.0, "reproduced"), _entry("pentagons_vs_disks", 0.0, "not_run"),
           _entry("adhesion_2d", 4000.0, "off")]  # fmt: skip
    (dst / "report.json").write_text(
        json.dumps(_report(old, 9000.0, failed={"pentagons_vs_disks/disk": "x", "adhesion_2d/a": "y"}))
    )
    rep = M.merge(src, dst)
    data = json.loads((dst / "report.json").read_text())
    assert data == json.loads(json.dumps(rep))
    assert [e["id"] for e in data["experiments"]] == ["biaxial_2d", "pentagons_vs_disks", "adhesion_2d"]
    pent = data["experiments"][1]
    assert pent["claims"][0]["status"] == "off" and pent["seconds"] == 900.0
    assert data["seconds_simulated"] == 9900.0
    assert data["failed_runs"] == {"adhesion_2d/a": "y"}
    assert data["merged"][0]["experiments"] == ["pentagons_vs_disks"] and data["seconds_total"] == 10.0
    assert (dst / "figures" / "p.png").read_bytes() == b"png"
    md = (dst / "report.md").read_text()
    assert "Merged in from another invocation: pentagons_vs_disks" in md and "`pentagons_vs_disks_c`" in md
    # merging the same report again changes nothing but the merge log
    M.merge(src, dst)
    again = json.loads((dst / "report.json").read_text())
    assert again["seconds_simulated"] == 9900.0 and len(again["merged"]) == 2


def test_merge_refuses_another_scale(tmp_path):
    src, dst = tmp_path / "src", tmp_path / "dst"
    src.mkdir()
    dst.mkdir()
    (src / "report.json").write_text(json.dumps(_report([], 0.0, scale="smoke")))
    (dst / "report.json").write_text(json.dumps(_report([], 0.0)))
    with pytest.raises(FormatError, match="cannot merge a 'smoke' report into a 'small' one"):
        M.merge(src, dst)
    (src / "report.json").write_text(json.dumps({"scale": "small"}))
    with pytest.raises(FormatError, match="no 'experiments' list"):
        M.merge(src, dst)
