"""``report.md`` and ``report.json`` of a reproduction run, and its figures."""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from .claims import _jsonable
from .experiments import EXPERIMENTS

__all__ = [
    "README_BEGIN",
    "README_END",
    "claims_table",
    "format_measured",
    "readme_section",
    "update_readme",
    "write_report",
]


def format_measured(x: Any) -> str:
    """A measurement for a table cell: numbers to 4 significant digits, mappings as ``key=value`` lists."""
    if x is None:
        return "–"
    if isinstance(x, bool):
        return str(x)
    if isinstance(x, int | float):
        return "NaN" if isinstance(x, float) and not math.isfinite(x) else f"{x:.4g}"
    if isinstance(x, Mapping):
        return "; ".join(f"{k} {format_measured(v)}" for k, v in x.items())
    if isinstance(x, list | tuple):
        return "[" + ", ".join(format_measured(v) for v in x) + "]"
    return str(x)


def _seed_text(eid: str, cid: str, seed: Any) -> str:
    e = EXPERIMENTS.get(eid)
    if e is not None:
        spec = next((c for c in e.claims if c.id == cid), None)
        if spec is not None and spec.seed_text:
            return spec.seed_text
    return "–" if seed is None else format_measured(seed)


def claims_table(report: Mapping[str, Any]) -> str:
    """The Markdown table of every claim of a report (used by the README's validation section too)."""
    rows = ["| claim | experiment | seed | measured | tolerance | status |", "|---|---|---|---|---|---|"]
    for e in report["experiments"]:
        for c in e["claims"]:
            tol = "–" if c["tolerance"] is None else format_measured(c["tolerance"])
            rows.append(
                f"| `{c['id']}` | {e['id']} | {_seed_text(e['id'], c['id'], c['seed'])} | "
                f"{format_measured(c['measured'])} | {tol} | **{c['status']}** |"
            )
    return "\n".join(rows)


def _runs_table(runs: Sequence[Mapping[str, Any]]) -> str:
    if not runs:
        return ""
    head = "| run | N | route | mu_s | span | I | static | phi_0 | z_0 bulk | window | q/p_c | z_c bulk | capped | s |"
    rows = [head, "|" + "---|" * 14]
    for r in runs:
        rows.append(
            "| "
            + " | ".join(
                [
                    r["name"],
                    str(r["n"]),
                    r["route"],
                    format_measured(r["mu_s"]),
                    # a named distribution (the seed's three sizes) has no span parameter: its name instead
                    r["distribution"] if r.get("distribution") == "seed3" else format_measured(r["size_ratio"]),
                    format_measured(r["inertial"]),
                    str(r["static"]),
                    format_measured(r["solid_fraction_0"]),
                    format_measured(r["z0_bulk"]),
                    "found" if r["critical_window_found"] else "last 30%",
                    format_measured(r["q_over_p_c"]),
                    format_measured(r["z_bulk_c"]),
                    format_measured(r["solver_capped_share"]),
                    f"{r['seconds']:.0f}",
                ]
            )
            + " |"
        )
    return "\n".join(rows)


def _markdown(report: Mapping[str, Any]) -> str:
    m = report["machine"]
    counts: dict[str, int] = {}
    for e in report["experiments"]:
        for c in e["claims"]:
            counts[c["status"]] = counts.get(c["status"], 0) + 1
    lines = [
        f"# granfabric reproduce — scale `{report['scale']}`",
        "",
        f"granfabric {report['granfabric_version']}; {m['cpus']} CPUs ({m['platform']}, Python {m['python']}); "
        f"{report['jobs']} job(s); load average {m['load_average_start']} at the start and "
        f"{m['load_average_end']} at the end; {report['seconds_total']:.0f} s for this invocation, "
        f"{report.get('seconds_simulated', math.nan):.0f} s of simulation in its runs (resumed runs included).",
        "",
        "Claims: " + ", ".join(f"{v} {k}" for k, v in sorted(counts.items())) + ". The status is computed from "
        "`measured`, `seed` and `tolerance` (absolute, in the unit of `measured`): reproduced when |measured − seed| "
        "≤ tolerance, or |measured| ≤ tolerance for a difference; qualitative claims state their test in the notes.",
        "",
        claims_table(report),
        "",
    ]
    for mg in report.get("merged", []):  # entries merged in from other invocations (benchmarks/merge_reproduce_report)
        mm = mg.get("machine") or {}
        lines += [
            f"Merged in from another invocation: {', '.join(mg['experiments'])} (granfabric {mg.get('granfabric_version')}, "
            f"{mg.get('jobs')} job(s), {float(mg.get('seconds_total') or 0):.0f} s, load average "
            f"{mm.get('load_average_start')} at its start and {mm.get('load_average_end')} at its end).",
            "",
        ]
    if report.get("failed_runs"):
        lines += ["**Failed runs:**", ""] + [f"- `{k}`: {v}" for k, v in report["failed_runs"].items()] + [""]
    for e in report["experiments"]:
        lines += [f"## {e['id']}: {e['title']}", "", f"Seed section {e['section']}; parameters `{e['params']}`; "]
        lines[-1] += f"{e['seconds']:.0f} s of simulation."
        lines.append("")
        rt = _runs_table(e["runs"])
        if rt:
            lines += [rt, ""]
        for c in e["claims"]:
            lines.append(f"- **`{c['id']}`** ({c['status']}): {c['note']}")
            if c.get("details"):
                lines.append(f"  Details: {format_measured(c['details'])}")
        lines.append("")
        for f in e.get("figures", []):
            lines += [f"![{f}](figures/{f})", ""]
    return "\n".join(lines)


def write_report(report: Mapping[str, Any], out: Path, figures: Sequence[tuple[str, Callable]]) -> None:
    """Write ``report.json``, the figures (``figures/``) and ``report.md`` into ``out``."""
    out = Path(out)
    (out / "report.json").write_text(json.dumps(_jsonable(dict(report)), indent=1) + "\n")
    if figures:
        from matplotlib.figure import Figure  # no pyplot: the caller's backend is left alone

        (out / "figures").mkdir(exist_ok=True)
        for name, draw in figures:
            fig = Figure(figsize=(5, 3.6), dpi=110)
            draw(fig)
            fig.tight_layout()
            fig.savefig(out / "figures" / name)
    (out / "report.md").write_text(_markdown(_jsonable(dict(report))))


#: Markers of the README section generated from a committed report (:func:`update_readme`).
README_BEGIN = "<!-- reproduce:begin - generated from {path} by benchmarks/update_readme_reproduce.py; do not edit -->"
README_END = "<!-- reproduce:end -->"


def readme_section(report: Mapping[str, Any], report_dir: str) -> str:
    """The README's validation section for a report committed under ``report_dir`` (a path relative to the repo)."""
    m = report["machine"]
    minutes = report["seconds_total"] / 60
    sim_minutes = report.get("seconds_simulated", math.nan) / 60
    counts: dict[str, int] = {}
    for e in report["experiments"]:
        for c in e["claims"]:
            counts[c["status"]] = counts.get(c["status"], 0) + 1
    lines = [
        README_BEGIN.format(path=f"{report_dir}/report.json"),
        "",
        f"`granfabric reproduce --scale {report['scale']} --jobs {report['jobs']} -o {report_dir}`: its runs took "
        f"{sim_minutes:.0f} min of simulation in all on {m['cpus']} CPUs (granfabric {report['granfabric_version']}; "
        + (
            f"the last invocation ran {minutes:.0f} min, load average {m['load_average_start']} at its start and "
            f"{m['load_average_end']} at its end"
            if report["seconds_total"] >= 60
            else "the last invocation only evaluated runs already done"
        )
        + "). Claims: "
        + ", ".join(f"{v} {k}" for k, v in sorted(counts.items()))
        + f". The full report, with each run, each claim's note and the figures: [`{report_dir}/report.md`]"
        f"({report_dir}/report.md).",
        "",
        claims_table(report),
        "",
    ]
    for e in report["experiments"]:
        for c in e["claims"]:
            det = c.get("details") or {}
            if c["id"] == "z_c" and "conventions" in det:
                lines.append("z_c under each counting convention (dense / loose, critical window, lowest I):")
                lines.append("")
                lines.append("| convention | dense | loose |")
                lines.append("|---|---|---|")
                for conv, v in det["conventions"].items():
                    lines.append(f"| `{conv}` | {format_measured(v['dense'])} | {format_measured(v['loose'])} |")
                lines.append("")
            sens = det.get("inertial_sensitivity")
            if sens:
                vals = ", ".join(
                    f"{format_measured(v)} at I = {format_measured(i)}"
                    for i, v in zip(sens["inertial"], sens["value"], strict=True)
                )
                ext = sens.get("extrapolated_to_I_2.5e-4")
                lines.append(
                    f"`{c['id']}` against the inertial number: {vals}"
                    + (
                        f"; {format_measured(sens['slope_per_decade'])} per decade of I, extrapolated to "
                        f"{format_measured(ext)} at I = 2.5×10⁻⁴."
                        if ext is not None
                        else "."
                    )
                )
                lines.append("")
    lines.append(README_END)
    return "\n".join(lines)


def update_readme(readme: Path, report_json: Path, report_dir: str) -> bool:
    """Rewrite the generated section of ``readme`` from ``report_json``; True when the file changed.

    Raises
    ------
    FormatError
        The README has no pair of markers.
    """
    from ..errors import FormatError

    text = Path(readme).read_text(encoding="utf-8")
    report = json.loads(Path(report_json).read_text())
    begin = "<!-- reproduce:begin"
    i = text.find(begin)
    j = text.find(README_END)
    if i < 0 or j < i:
        raise FormatError(f"no '{begin}...' / '{README_END}' markers", path=str(readme))
    new = text[:i] + readme_section(report, report_dir) + text[j + len(README_END) :]
    if new != text:
        Path(readme).write_text(new, encoding="utf-8")
    return new != text
