"""Merge the experiments of one ``granfabric reproduce`` report into another (e.g. the committed small report).

Run:  python benchmarks/merge_reproduce_report.py SOURCE_DIR [DEST_DIR]   (DEST_DIR: reference_data/reproduce/small)

``granfabric reproduce EXPERIMENT --scale small -o SOURCE_DIR`` runs some
experiments alone; this script puts each experiment entry of
``SOURCE_DIR/report.json`` into ``DEST_DIR/report.json`` in place of the entry
with the same id (or adds it, in the registry's order), without editing any
number by hand:

* ``seconds_simulated`` becomes the destination's, minus the replaced
  entries' ``seconds``, plus the new entries' (the runs' own times);
* ``failed_runs``: the destination's failures of the merged experiments'
  runs are dropped and the source's are added;
* ``merged`` (a list in the report) records each merge: the experiments, the
  source's version, jobs, wall time, load averages and machine;
* the figures the new entries name are copied from ``SOURCE_DIR/figures``;
* ``report.json`` and ``report.md`` are rewritten
  (:func:`granfabric.reproduce.report.write_report`, no figure redrawn).

The destination's own ``machine``, ``jobs`` and ``seconds_total`` (its last
invocation) are kept.  Both reports must be of the same scale.  The run
directories (``runs/``) are not copied: the committed report does not keep
them (``reference_data/reproduce/README.md``).  Then regenerate the README
block with ``python benchmarks/update_readme_reproduce.py``.
"""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path
from typing import Any

from granfabric.errors import FormatError
from granfabric.reproduce import EXPERIMENTS
from granfabric.reproduce.report import write_report

ROOT = Path(__file__).resolve().parent.parent


def merge(source: Path, dest: Path) -> dict[str, Any]:
    """Merge ``source/report.json``'s experiments into ``dest/report.json`` (module docstring); the merged report.

    Raises
    ------
    FormatError
        The two reports are of different scales, or one has no ``experiments``.
    """
    source, dest = Path(source), Path(dest)
    src = json.loads((source / "report.json").read_text())
    dst = json.loads((dest / "report.json").read_text())
    for path, rep in ((source, src), (dest, dst)):
        if not isinstance(rep.get("experiments"), list):
            raise FormatError("the report has no 'experiments' list", path=str(path / "report.json"))
    if src.get("scale") != dst.get("scale"):
        raise FormatError(
            f"cannot merge a {src.get('scale')!r} report into a {dst.get('scale')!r} one",
            path=str(source / "report.json"),
        )
    new = {e["id"]: e for e in src["experiments"]}
    old = {e["id"]: e for e in dst["experiments"]}
    seconds = float(dst.get("seconds_simulated", 0.0))
    seconds += sum(float(e["seconds"]) for e in new.values()) - sum(float(old[i]["seconds"]) for i in new if i in old)
    entries = {**old, **new}
    order = [i for i in EXPERIMENTS if i in entries] + [i for i in entries if i not in EXPERIMENTS]
    failed = {k: v for k, v in (dst.get("failed_runs") or {}).items() if k.split("/", 1)[0] not in new} | dict(
        src.get("failed_runs") or {}
    )
    merged = {
        **dst,
        "experiments": [entries[i] for i in order],
        "seconds_simulated": seconds,
        "failed_runs": failed,
        "merged": [
            *dst.get("merged", []),
            {
                "experiments": list(new),
                "granfabric_version": src.get("granfabric_version"),
                "jobs": src.get("jobs"),
                "seconds_total": src.get("seconds_total"),
                "machine": src.get("machine"),
            },
        ],
    }
    for e in new.values():
        for name in e.get("figures", []):
            (dest / "figures").mkdir(exist_ok=True)
            shutil.copyfile(source / "figures" / name, dest / "figures" / name)
    write_report(merged, dest, [])
    return merged


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if not args or len(args) > 2:
        print(__doc__.splitlines()[2], file=sys.stderr)
        return 2
    dest = Path(args[1]) if len(args) > 1 else ROOT / "reference_data" / "reproduce" / "small"
    rep = merge(Path(args[0]), dest)
    ids = rep["merged"][-1]["experiments"]
    print(f"merged {', '.join(ids)} into {dest}/report.json ({rep['seconds_simulated']:.0f} s of simulation in all)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
