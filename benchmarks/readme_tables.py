"""Regenerate the README's measured tables from the committed run outputs, so that no figure is copied by hand.

Run:  python benchmarks/readme_tables.py          # rewrite every block
      python benchmarks/readme_tables.py --check  # exit 1 if a block is stale

Each block of the README between ``<!-- NAME:begin ... -->`` and
``<!-- NAME:end -->`` is the output of the function registered for NAME in
:data:`BLOCKS`, computed from files under ``reference_data/``.
``tests/test_readme_tables.py`` checks that the README equals what this
script writes.  (The reproduction section has its own generator,
``benchmarks/update_readme_reproduce.py``.)
"""

from __future__ import annotations

import csv
import json
import sys
from collections.abc import Callable
from pathlib import Path
from statistics import mean, pstdev

ROOT = Path(__file__).resolve().parent.parent
NSCD = ROOT / "reference_data" / "nscd"


def _results(name: str) -> dict:
    return json.loads((NSCD / f"{name}.json").read_text())["results"]


def _pct(x: float, digits: int = 1) -> str:
    return f"{100 * x:.{digits}f}%"


def _minutes(seconds: float) -> str:
    return f"{seconds:,.0f} s ({seconds / 60:.0f} min)"


#: rows of the 2D table: label, key, seed's value, formatter
_ROWS_2D: list[tuple[str, str, str, Callable[[float], str]]] = [
    ("q/p against ½(a + a_n + a_t), relative difference", "rel_err_half_sum", "< 0.05", lambda x: f"{x:.3f}"),
    ("q/p (critical)", "q_over_p_c", "–", lambda x: f"{x:.3f}"),
    ("½(a + a_n + a_t)", "half_sum_anisotropies_c", "–", lambda x: f"{x:.3f}"),
    ("z_0 prepared (non-rattler)", "z0_nonrattler", "3.7 dense, 3.1 loose", lambda x: f"{x:.3f}"),
    ("z_c (non-rattler)", "z_c", "3.35", lambda x: f"{x:.3f}"),
    ("a_c", "a_c", "0.24", lambda x: f"{x:.3f}"),
    ("weak contacts (f_n < ⟨f_n⟩)", "weak_fraction", "58%", _pct),
    ("weak share of p", "weak_p_share", "29%", _pct),
    ("q(ξ = 1)/q", "q_weak_over_q", "≈ 0", lambda x: f"{x:.3f}"),
    ("sliding contacts", "sliding_fraction", "≈ 10%", _pct),
    ("of which in the weak network", "sliding_weak_share", "almost all", lambda x: _pct(x, 0)),
    ("q_t/q", "q_t_over_q", "< 10%", _pct),
    ("solid fraction, critical", "solid_fraction_c", "–", lambda x: f"{x:.4f}"),
    ("largest overlap while shearing / ⟨d⟩", "max_overlap_shear_over_d", "–", lambda x: f"{x:.2g}"),
]


def _window(r: dict) -> str:
    if r["critical_window_found"]:
        return f"the 5% stationary window (from strain_q {r['critical_window_start_strain']:.2f})"
    return f"the last {r['frames_in_window']} of {r['frames']} frames (no 5% stationary window)"


def _sci(x: float) -> str:
    """``2e-3`` for 0.002."""
    m, e = f"{x:.0e}".split("e")
    return f"{m}e{int(e)}"


#: the 3D runs of the validation table (column name, file under reference_data/nscd), where they exist
_RUNS_3D = (
    ("NLGS", "validation_3d_2000"),
    ('`solver="hybrid"`', "validation_3d_hybrid_2000"),
    ("NLGS", "validation_3d_cap10k_2000"),
    ("NLGS, another sample (`--seed 1`)", "validation_3d_cap10k_seed1_2000"),
)


def _shear_steps(r: dict) -> int:
    """The shear's steps of a validate_nscd.py route: recorded, or the series' last step less the compaction's."""
    if "shear_steps" in r:
        return int(r["shear_steps"])
    series = NSCD / (r["file"].replace("validation_", "series_").replace(f"_{r['n']}", f"_{r['route']}_{r['n']}"))
    with open(series.with_suffix(".csv"), newline="") as fh:
        last = list(csv.DictReader(fh))[-1]
    return int(last["step"]) - int(r["compaction_steps"])


def validation() -> str:
    """The walled biaxial (2,000 and 5,000 disks) and triaxial (2,000 spheres) runs of validate_nscd.py."""
    r2 = _results("validation_2000")
    routes = [k for k in ("dense", "loose") if k in r2]
    out = [
        "| quantity | seed | " + " | ".join(f"{r2[k]['n']:,} {k}" for k in routes) + " |",
        "|---|---|" + "---|" * len(routes),
    ]
    for label, key, seed, fmt in _ROWS_2D:
        out.append(f"| {label} | {seed} | " + " | ".join(fmt(r2[k][key]) for k in routes) + " |")
    d, lo = r2["dense"], r2["loose"]
    out += [
        "",
        f"Windows: dense, {_window(d)}; loose, {_window(lo)}. Loose and dense samples reach the same critical "
        f"state in z_c ({lo['z_c']:.3f} / {d['z_c']:.3f}) and solid fraction ({lo['solid_fraction_c']:.4f} / "
        f"{d['solid_fraction_c']:.4f}); q/p differs by {_pct(abs(lo['q_over_p_c'] / d['q_over_p_c'] - 1), 0)} "
        f"and a_c by {_pct(abs(lo['a_c'] / d['a_c'] - 1), 0)}. Compaction: "
        f"{d['seconds_compaction']:.0f} s (dense) and {lo['seconds_compaction']:.0f} s (loose) to the static "
        f"criterion; shear {d['seconds_shear']:,.0f} s and {lo['seconds_shear']:,.0f} s, the two runs side by "
        f"side on the 2-core machine. z_c is {3.35 - 0.5 * (d['z_c'] + lo['z_c']):.2f} below the seed's 3.35 "
        f"and the sliding fraction {0.5 * (d['sliding_fraction'] + lo['sliding_fraction']) / 0.10:.1f}× its 10%.",
    ]
    r5 = _results("validation_5000")["dense"]
    out += [
        "",
        f"The {r5['n']:,}-disk biaxial test (`--n {r5['n']} --routes dense`, I = {_sci(r5['inertial'])}) ran from its "
        f"isotropic state to {r5['final_axial_strain']:.0%} axial strain in {_minutes(r5['seconds_shear'])}; its "
        f"compaction got static in {r5['compaction_steps']:,} steps ({r5['seconds_compaction']:.0f} s). Over "
        f"{_window(r5)}: q/p {r5['q_over_p_c']:.3f} against ½(a + a_n + a_t) "
        f"{r5['half_sum_anisotropies_c']:.3f} ({_pct(r5['rel_err_half_sum'])}), z_c {r5['z_c']:.2f}, a_c "
        f"{r5['a_c']:.3f}, sliding {_pct(r5['sliding_fraction'], 0)} ({_pct(r5['sliding_weak_share'], 0)} in "
        f"the weak network); the largest overlap while shearing was {r5['max_overlap_shear_over_d']:.2g} ⟨d⟩ "
        f"(`reference_data/nscd/validation_{r5['n']}.csv`).",
    ]
    r3 = _results("validation_3d_2000")["dense"]
    cols = [
        (f"{name}, {_results(f)['dense']['max_iter']:,} cap", f, {**_results(f)["dense"], "file": f})
        for name, f in _RUNS_3D
        if (NSCD / f"{f}.json").exists()
    ]

    def row(label: str, cell: Callable[[dict], str]) -> str:
        return f"| {label} | " + " | ".join(cell(r) for _, _, r in cols) + " |"

    def capped(r: dict) -> str:
        steps = _shear_steps(r)
        return f"{r['unconverged_steps']:,} of {steps:,} ({_pct(r['unconverged_steps'] / steps)})"

    def shear_time(r: dict) -> str:
        cpu = r.get("cpu_seconds_shear")
        return _minutes(r["seconds_shear"]) + (f"; CPU {_minutes(cpu)}" if cpu is not None else "")

    out += [
        "",
        f"In 3D (`--dim 3 --n {r3['n']} --routes dense --max-iter {r3['max_iter']}`, triaxial, σ_3 constant, "
        f"I = {_sci(r3['inertial'])}; the other columns add `--solver`, `--max-iter`, `--check-every` and `--tag`; "
        + ", ".join(f"`reference_data/nscd/{f}.csv`" for _, f, _ in cols)
        + "):",
        "",
        f"| {r3['n']:,} spheres, dense | " + " | ".join(name for name, _, _ in cols) + " |",
        "|---|" + "---|" * len(cols),
        row("window", lambda r: _window(r).replace("the ", "", 1)),
        row("q/p, the seed's q = (σ_1 − σ_3)/3", lambda r: f"{r['q_over_p_c']:.3f}"),
        row("q/p with σ_3 → (σ_2 + σ_3)/2 (`q_over_p_axisymmetric`)", lambda r: f"{r['q_over_p_axisymmetric_c']:.4f}"),
        row(
            "2/5 (a + a_n + a_t) (eq. qcp3D)",
            lambda r: (
                f"{r['q_over_p_predicted_c']:.3f}: −{_pct(r['rel_err_half_sum'])} of the first, "
                f"−{_pct(r['rel_err_axisymmetric'])} of the second"
            ),
        ),
        row("exact coaxial law (granfabric.symbolic)", lambda r: f"{r['q_over_p_exact_c']:.3f}"),
        row("a_c, a_nc, a_tc", lambda r: f"{r['a_c']:.3f}, {r['a_nc']:.3f}, {r['a_tc']:.3f}"),
        row("z_0, z_c (non-rattler)", lambda r: f"{r['z0_nonrattler']:.2f}, {r['z_c']:.2f}"),
        row(
            "weak contacts, their share of p", lambda r: f"{_pct(r['weak_fraction'], 0)}, {_pct(r['weak_p_share'], 0)}"
        ),
        row(
            "sliding contacts, in the weak network",
            lambda r: f"{_pct(r['sliding_fraction'], 0)}, {_pct(r['sliding_weak_share'], 0)}",
        ),
        row("q_t/q", lambda r: f"{_pct(r['q_t_over_q'], 0)}"),
        row("solid fraction, critical", lambda r: f"{r['solid_fraction_c']:.4f}"),
        row("largest overlap while shearing / ⟨d⟩", lambda r: f"{r['max_overlap_shear_over_d']:.2g}"),
        row("sweeps (+ APGD iterations) per step, mean", lambda r: f"{r['mean_gs_iterations']:,.0f}"),
        row("convergence test every … sweeps", lambda r: f"{r.get('check_every', 1)}"),
        row("shear steps stopped at the cap", capped),
        row("shear time (wall; CPU)", shear_time),
    ]
    return "\n".join(out)


def _e(x: float) -> str:
    """``1.9×10⁻⁴`` for 1.9e-4."""
    m, e = f"{x:.1e}".split("e")
    sup = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")
    return f"{m}×10{str(int(e)).translate(sup)}"


def _solver_cell(cell: dict, key: str, unit: str) -> str:
    c = cell.get(key)
    if c is None:
        low = cell.get(f"{key}_lowest")
        return "not reached" + (f" (lowest {_e(low)})" if low is not None else "")
    if key == "hybrid":
        work = f"{c['nlgs_sweeps']:,} sweeps" + (
            f" + {c['apgd_iterations']:,} iterations" if c["apgd_iterations"] else ""
        )
        return f"{c['time']:.3g} s ({work}; {c['finished_by']})"
    return f"{c['time']:.3g} s ({c['work']:,} {unit})"


def _problem(pr: dict) -> str:
    return "settled" if pr["label"] == "settled under gravity" else "shear step"


#: the runs of bench_nscd.py in the solver-speed table (reference_data/nscd/NAME.json), in order
SPEED_RUNS = ("bench_3d_hybrid", "bench_3d_hybrid_2000")


def solver_speed_3d() -> str:
    """NLGS, apgd, the hybrid and Siconos on the captured 3D problems (bench_nscd.py, bench_3d_hybrid.json)."""
    run = {
        "problems": [pr for name in SPEED_RUNS for pr in json.loads((NSCD / f"{name}.json").read_text())["problems"]]
    }
    out = [
        "| problem | residual | NLGS | apgd | hybrid | Siconos `fc3d_nsgs` | Siconos / hybrid |",
        "|---|---|---|---|---|---|---|",
    ]
    for pr in run["problems"]:
        name = f"{_problem(pr)}, {pr['particles']:,} spheres, {pr['contacts']:,} contacts"
        for i, (target, cell) in enumerate(pr["targets"].items()):
            h, s = cell.get("hybrid"), cell.get("siconos")
            ratio = f"{s['time'] / h['time']:.1f}×" if h and s else "–"
            out.append(
                f"| {name if i == 0 else ''} | {_e(float(target)).replace('1.0×', '')} | "
                f"{_solver_cell(cell, 'nlgs', 'sweeps')} | {_solver_cell(cell, 'apgd', 'iterations')} | "
                f"{_solver_cell(cell, 'hybrid', '')} | {_solver_cell(cell, 'siconos', 'iterations')} | {ratio} |"
            )
    # the goal 1, read off the same cells
    verdicts = []
    for pr in run["problems"]:
        t4, t5 = pr["targets"].get("1e-04", {}), pr["targets"].get("1e-05", {})
        h4, s4 = t4.get("hybrid"), t4.get("siconos")
        r4 = f"{s4['time'] / h4['time']:.1f}× Siconos at 10⁻⁴" if h4 and s4 else "no ratio at 10⁻⁴"
        if t5.get("siconos") is None:
            r5 = "Siconos does not reach 10⁻⁵" + (", the hybrid does" if t5.get("hybrid") else " (nor the hybrid)")
        else:
            r5 = "10⁻⁵ reached by both" if t5.get("hybrid") else "Siconos reaches 10⁻⁵, the hybrid does not"
        verdicts.append(f"{_problem(pr)} ({pr['particles']:,} spheres): {r4}; {r5}")
    out += ["", "Goal (≥ 4× Siconos at 10⁻⁴, 10⁻⁵ wherever Siconos reaches it): " + "; ".join(verdicts) + "."]
    return "\n".join(out)


def triaxial_hybrid() -> str:
    """The first shear steps of a dense 500-sphere triaxial test per solver (bench_nscd.py --triaxial-compare)."""
    run = json.loads((NSCD / "triaxial_hybrid_500.json").read_text())
    out = [
        f"| solver ({run['steps']} steps, {run['cap']:,} cap) | capped steps | sweeps + iterations per step | "
        "handed over to APGD | natural residual, median / largest | CPU s per step | "
        "q/p (± frame scatter); a, a_n, a_t: means over the frames |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in run["runs"].values():
        fr = r["frames"]
        qp = fr["q_over_p"]
        last = f"{mean(qp):.3f} ± {pstdev(qp):.3f}; " + ", ".join(f"{mean(fr[k]):.3f}" for k in ("a", "a_n", "a_t"))
        name = f"`{r['solver']}`" + (
            f" (stall_sweeps {r['stall_sweeps']}, stall_drop {r['stall_drop']})" if "stall_sweeps" in r else ""
        )
        out.append(
            f"| {name} | {_pct(r['capped_share'])} | {r['mean_work']:,.0f} ({r['mean_sweeps']:,.0f} + "
            f"{r['mean_apgd_iterations']:,.0f}) | {_pct(r['handed_over_share'])} | {_e(r['median_residual'])} / "
            f"{_e(r['max_residual'])} | {r['cpu_per_step']:.3f} | {last} |"
        )
    fr = next(iter(run["runs"].values()))["frames"]
    out += [
        "",
        f"Frames every {run['steps'] // len(fr['q_over_p'])} steps, axial strain {fr['strain_test'][0]:.3f} to "
        f"{fr['strain_test'][-1]:.3f}.",
    ]
    return "\n".join(out)


def convergence_3d() -> str:
    """Sweeps per converged 3D triaxial step and the price of a sweep (bench_convergence_3d.py)."""
    res = json.loads((NSCD / "convergence_3d_2000.json").read_text())
    out = [
        f"| {res['n']:,} spheres, {res['steps']} steps from step {res['warm_steps']}, 30,000 cap | mean | median | "
        "90th pct. | 95th pct. | largest | CPU s per step | a 30% run (CPU) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for u in res["uncapped"]:
        out.append(
            f"| `{u['solver']}` | {u['sweeps_mean']:,.0f} | {u['sweeps_median']:,.0f} | {u['sweeps_p90']:,.0f} | "
            f"{u['sweeps_p95']:,.0f} | {u['sweeps_max']:,} | {u['cpu_per_step']:.2f} | "
            f"{u['cpu_30pct_run_s'] / 60:,.0f} min |"
        )
    rnd = [o["sweeps"] for o in res["orders"] if "random" in o["order"]]
    named = [o for o in res["orders"] if "random" not in o["order"]]
    price = res["sweep_price"]
    out += [
        "",
        f"One captured step ({res['contacts']:,} contacts) to LMGC90's tolerance: {min(rnd):,} to {max(rnd):,} "
        f"sweeps over {len(rnd)} random orders ({max(rnd) / min(rnd):.1f}×); "
        + "; ".join(f"{o['order']} {o['sweeps']:,}" for o in named)
        + f". A sweep costs {price['every sweep']:.0f} ns per contact with LMGC90's test every sweep, "
        f"{price['every 10 sweeps']:.0f} ns with it every 10 sweeps and {price['never']:.0f} ns without it "
        f"(load {res['load_start']:.1f} at the start, {res['load_end']:.1f} at the end).",
    ]
    return "\n".join(out)


#: the generated blocks: README marker name -> (generator, the files it reads, for the marker line)
BLOCKS: dict[str, tuple[Callable[[], str], str]] = {
    "validation": (
        validation,
        "reference_data/nscd/validation_{2000,5000,3d_2000,3d_hybrid_2000,3d_cap10k_2000,3d_cap10k_seed1_2000}.json",
    ),
    "solver-speed-3d": (solver_speed_3d, "reference_data/nscd/bench_3d_hybrid{,_2000}.json"),
    "triaxial-hybrid": (triaxial_hybrid, "reference_data/nscd/triaxial_hybrid_500.json"),
    "convergence-3d": (convergence_3d, "reference_data/nscd/convergence_3d_2000.json"),
}


def render(name: str) -> str:
    """The whole block NAME, markers included."""
    fn, source = BLOCKS[name]
    return (
        f"<!-- {name}:begin - generated from {source} by benchmarks/readme_tables.py; do not edit -->\n"
        f"{fn()}\n<!-- {name}:end -->"
    )


def update(text: str) -> str:
    """``text`` (a README) with every registered block regenerated; a block without markers is an error."""
    for name in BLOCKS:
        begin, end = f"<!-- {name}:begin", f"<!-- {name}:end -->"
        i, j = text.find(begin), text.find(end)
        if i < 0 or j < i:
            raise SystemExit(f"README.md has no '{begin} ...' / '{end}' markers")
        text = text[:i] + render(name) + text[j + len(end) :]
    return text


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    unknown = [a for a in args if a != "--check"]
    if unknown:
        print(f"usage: python benchmarks/readme_tables.py [--check]  (unknown: {' '.join(unknown)})", file=sys.stderr)
        print("Regenerates the README blocks of BLOCKS; --check only says whether they are stale.", file=sys.stderr)
        return 0 if unknown in (["--help"], ["-h"]) else 2
    path = ROOT / "README.md"
    text = path.read_text(encoding="utf-8")
    new = update(text)
    if "--check" in args:
        print("README.md tables up to date" if new == text else "README.md tables are stale")
        return 0 if new == text else 1
    if new != text:
        path.write_text(new, encoding="utf-8")
    print(f"README.md {'updated' if new != text else 'already up to date'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
