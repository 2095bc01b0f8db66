"""Simple shear of disks in a periodic cell against the seed (issue 12), beside the walled biaxial test.

Run:  python benchmarks/validate_periodic.py [--n 500] [--dim 2] [--strain 1.0] [--inertial 2e-3]
                                               [--routes dense,loose] [-o reference_data/nscd]
      python benchmarks/validate_periodic.py --table [--n 2000] [--dim 2]   (print a README table)
      python benchmarks/validate_periodic.py --readme README.md            (rewrite the README's tables)

For each preparation route (``dense``: compacted without friction,
``loose``: with ``mu_s``), ``n`` polydisperse disks (``--dim 2``) or spheres
(``--dim 3``; radii uniform in [r, 2r]) are compacted isotropically in a periodic cell by the cell's stress
servo to a static state at ``p = 1``
(``granfabric.nscd.protocols.periodic.compact_periodic``), then sheared in
simple shear (``L_xy = gamma_dot = I / t_p``, ``sigma_yy = 1`` held by the
servo, ``mu_s = 0.5``, no walls) to the shear strain ``--strain``
(``simple_shear``).  Frames are streamed into
``granfabric.series.analyze_series``; the critical state is the stationary
tail found by ``granfabric.series.critical_state`` (or the last 30% of the
frames when there is none, said so).  The same quantities as
``validate_nscd.py`` (the walled biaxial test) are written, so that the two
tables stand side by side: q/p against 1/2(a + a_n + a_t), z_c, a_c, the
weak network, sliding, the solid fraction; plus the cell's own
``tau/sigma_n`` and the servo's normal-stress error.  In 3D the law is
``q/p = 2/5 (a + a_n + a_t)`` (seed eq. qcp3D, ``q = (s1 - s3)/3``), written
beside the axisymmetric deviator ``(s1 - (s2 + s3)/2)/3`` (the deviator the
harmonic expansion describes; simple shear is not axisymmetric, so the two
differ by the intermediate stress).

Written to the output directory: ``periodic_<n>.csv`` (one row per
quantity), ``periodic_<n>.json`` (the same plus preparation, timings and
the machine load), ``series_periodic_<route>_<n>.csv``; in 3D
``periodic_3d_<n>.*`` and ``series_periodic_3d_<route>_<n>.csv``.  The
results of routes run earlier into the same JSON are kept.

``--table`` prints the markdown table of one JSON; ``--readme FILE``
rewrites every generated table block of the README (between
``<!-- periodic-table:begin <name> ...`` and ``<!-- periodic-table:end -->``,
the names in ``README_TABLES``) from the committed JSONs;
``tests/test_readme_periodic.py`` checks that the README is not stale.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))  # the sibling script validate_nscd.py
from validate_nscd import window_statistics


def _law_entries(dim, qp, pred, mean):
    """The q/p law's entries of the result: 2D against 1/2(a + a_n + a_t), 3D against 2/5(a + a_n + a_t)."""
    if dim == 2:
        return {"half_sum_anisotropies_c": pred, "rel_err_half_sum": abs(pred - qp) / abs(qp)}
    qa = mean("q_over_p_axisymmetric")
    return {
        "two_fifths_sum_anisotropies_c": pred,
        "rel_err_two_fifths": abs(pred - qp) / abs(qp),
        "q_over_p_axisymmetric_c": qa,
        "rel_err_axisymmetric": abs(pred - qa) / abs(qa),
        "q_over_p_exact_c": mean("q_over_p_exact"),
    }


def run_route(route, args):
    from granfabric.networks import coordination
    from granfabric.nscd.frames import frame_from_state
    from granfabric.nscd.protocols.periodic import compact_periodic, simple_shear
    from granfabric.series import analyze_series

    rng = np.random.default_rng(args.seed)
    t0 = time.perf_counter()
    prep = compact_periodic(
        args.n,
        args.dim,
        route=route,
        mu_s=args.mu_s,
        rng=rng,
        dt=args.dt_compact,
        size_ratio=args.size_ratio,
        max_steps=args.max_compaction_steps,
        on_nonconvergence="ignore",
    )
    t_prep = time.perf_counter() - t0
    c0 = coordination(frame_from_state(prep.sim))
    print(
        f"[{route}] compaction: static={prep.static} steps={prep.steps} phi={prep.solid_fraction:.4f} "
        f"z0*={c0.z_nonrattler:.3f} stress={np.round(prep.stress, 5).tolist()} ({t_prep:.0f} s)",
        flush=True,
    )
    prep.sim.dt = args.dt
    prep.sim.max_iter = args.max_iter
    frames = []
    t1 = time.perf_counter()
    last = [t1]

    def gen():
        for fr in simple_shear(
            prep, inertial=args.inertial, max_strain=args.strain, every=args.every, on_nonconvergence="ignore"
        ):
            frames.append(fr)
            m = fr.metadata
            if time.perf_counter() - last[0] > 60:
                last[0] = time.perf_counter()
                print(
                    f"[{route}] gamma={m['shear_strain_test']:.3f} q/p={m['q_over_p_cell']:.3f} "
                    f"tau/sigma={-m['shear_over_normal']:.3f} phi={m['solid_fraction']:.4f} "
                    f"it={m['solver_mean_iterations']:.0f} ({last[0] - t1:.0f} s)",
                    flush=True,
                )
            yield fr

    df = analyze_series(gen(), mu_s=args.mu_s, errors="nan", progress=False)
    t_shear = time.perf_counter() - t1
    _cs, sel, mean, common = window_statistics(df, frames, route, args.mu_s, args.cs_tol)

    def meta_mean(key):
        return float(np.mean([f.metadata[key] for f in sel]))

    qp = mean("q_over_p")
    factor = 0.5 if args.dim == 2 else 0.4  # seed eq. qcp (2D) / qcp3D
    pred = factor * (mean("a") + mean("a_n") + mean("a_t"))
    syy = np.array([f.metadata["sigma_yy_window"] for f in frames])
    # peak of q/p over the first half of the test (the dense peak of the seed's Fig. qp)
    qps = df["q_over_p"].to_numpy(float)
    half = max(1, len(qps) // 2)
    out = {
        "route": route,
        "n": args.n,
        **({"dim": 3} if args.dim == 3 else {}),
        "static": bool(prep.static),
        "compaction_steps": int(prep.steps),
        "solid_fraction_0": float(prep.solid_fraction),
        "z0_nonrattler": float(c0.z_nonrattler),
        "prep_stress_error": float(np.abs(np.diag(prep.stress) - 1.0).max()),
        "critical_window_start_shear_strain": float(sel[0].metadata["shear_strain_test"]) if sel else None,
        "final_shear_strain": float(frames[-1].metadata["shear_strain_test"]),
        "q_over_p_c": qp,
        "q_over_p_peak": float(np.nanmax(qps[:half])),
        "q_over_p_peak_shear_strain": float(frames[int(np.nanargmax(qps[:half]))].metadata["shear_strain_test"]),
        **_law_entries(args.dim, qp, pred, mean),
        "tau_over_sigma_n_c": -meta_mean("shear_over_normal"),
        **common,
        "q_weak_over_q": common["q_weak_over_p"] / qp,
        "sigma_yy_mean": float(syy.mean()),
        "sigma_yy_rms_error": float(np.sqrt(np.mean((syy - 1.0) ** 2))),
        "cell_inertial_number_mean": float(np.mean([f.metadata["cell_inertial_number"] for f in frames])),
        "shear_steps": int(sum(f.metadata["solver_steps_in_window"] for f in frames)),
        "unconverged_share": sum(f.metadata["solver_unconverged_steps"] for f in frames)
        / max(1, sum(f.metadata["solver_steps_in_window"] for f in frames)),
        "inertial": args.inertial,
        "dt": args.dt,
        "size_ratio": args.size_ratio,
        "max_iter": args.max_iter,
        "max_overlap_shear_over_d": max(f.metadata["max_overlap"] for f in frames) / float(2 * prep.sim.r.mean()),
        "seconds_compaction": t_prep,
        "seconds_shear": t_shear,
        "load_average_end": os.getloadavg()[0],
    }
    print(f"[{route}] done: {json.dumps(out)}", flush=True)
    return out, df


ROWS = [
    ("q/p vs 1/2(a+a_n+a_t): relative difference", "rel_err_half_sum", "< 0.05"),
    ("q/p (critical)", "q_over_p_c", "-"),
    ("1/2(a+a_n+a_t) (critical)", "half_sum_anisotropies_c", "= q/p"),
    ("q/p peak (first half of the test)", "q_over_p_peak", "dense: peak"),
    ("tau/sigma_n (critical)", "tau_over_sigma_n_c", "-"),
    ("z_c (non-rattler)", "z_c", "3.35"),
    ("a_c", "a_c", "0.24"),
    ("a_nc", "a_nc", "-"),
    ("a_tc", "a_tc", "-"),
    ("weak fraction of contacts", "weak_fraction", "0.58"),
    ("weak share of p", "weak_p_share", "0.29"),
    ("q(xi=1)/q of weak network", "q_weak_over_q", "~0"),
    ("sliding fraction", "sliding_fraction", "~0.10"),
    ("sliding contacts in weak network", "sliding_weak_share", "~1"),
    ("q_t/q", "q_t_over_q", "< 0.10"),
    ("solid fraction, critical", "solid_fraction_c", "-"),
    ("z_0 (prepared, non-rattler)", "z0_nonrattler", "3.7 dense / 3.1 loose"),
    ("solid fraction prepared", "solid_fraction_0", "-"),
    ("sigma_yy / sigma_n, mean over the test", "sigma_yy_mean", "1"),
    ("critical window start, shear strain", "critical_window_start_shear_strain", "-"),
    ("final shear strain", "final_shear_strain", ">= 1"),
]

#: the CSV's rows in 3D (the seed gives only the law for spheres)
ROWS_3D = [
    ("q/p vs 2/5(a+a_n+a_t): relative difference", "rel_err_two_fifths", "< 0.05"),
    ("q/p (critical), q = (s1 - s3)/3", "q_over_p_c", "-"),
    ("2/5(a+a_n+a_t) (critical)", "two_fifths_sum_anisotropies_c", "= q/p"),
    ("q/p axisymmetric, (s1 - (s2 + s3)/2)/3p (critical)", "q_over_p_axisymmetric_c", "-"),
    ("q/p axisymmetric vs 2/5(a+a_n+a_t): relative difference", "rel_err_axisymmetric", "-"),
    ("q/p exact coaxial form (critical)", "q_over_p_exact_c", "-"),
    ("q/p peak (first half of the test)", "q_over_p_peak", "-"),
    ("tau/sigma_n (critical)", "tau_over_sigma_n_c", "-"),
    ("z_c (non-rattler)", "z_c", "-"),
    ("a_c", "a_c", "-"),
    ("a_nc", "a_nc", "-"),
    ("a_tc", "a_tc", "-"),
    ("weak fraction of contacts", "weak_fraction", "-"),
    ("weak share of p", "weak_p_share", "-"),
    ("q(xi=1)/q of weak network", "q_weak_over_q", "~0"),
    ("sliding fraction", "sliding_fraction", "-"),
    ("sliding contacts in weak network", "sliding_weak_share", "~1"),
    ("q_t/q", "q_t_over_q", "-"),
    ("solid fraction, critical", "solid_fraction_c", "-"),
    ("z_0 (prepared, non-rattler)", "z0_nonrattler", "-"),
    ("solid fraction prepared", "solid_fraction_0", "-"),
    ("sigma_yy / sigma_n, mean over the test", "sigma_yy_mean", "1"),
    ("critical window start, shear strain", "critical_window_start_shear_strain", "-"),
    ("final shear strain", "final_shear_strain", ">= 0.5"),
]


def _stem(n, dim):
    """The output files' stem: ``periodic_<n>`` (2D) or ``periodic_3d_<n>`` (3D)."""
    return f"periodic_{n}" if dim == 2 else f"periodic_3d_{n}"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=500)
    ap.add_argument("--dim", type=int, choices=(2, 3), default=2, help="2: disks (default), 3: spheres")
    ap.add_argument("--mu-s", type=float, default=0.5)
    ap.add_argument("--strain", type=float, default=1.0, help="final shear strain gamma")
    ap.add_argument("--inertial", type=float, default=2e-3)
    ap.add_argument("--dt", type=float, default=0.04, help="shear time step in units of <d> sqrt(rho/p)")
    ap.add_argument("--dt-compact", type=float, default=0.02)
    ap.add_argument("--max-compaction-steps", type=int, default=20000)
    ap.add_argument("--max-iter", type=int, default=1000, help="Gauss-Seidel sweep cap while shearing")
    ap.add_argument("--every", type=int, default=100)
    ap.add_argument("--cs-tol", type=float, default=0.05)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--size-ratio", type=float, default=2.0)
    ap.add_argument("--routes", default="dense")
    ap.add_argument("-o", "--output", default="reference_data/nscd")
    ap.add_argument(
        "--table",
        action="store_true",
        help="only print the markdown table of the README from periodic_<n>.json (3D: periodic_3d_<n>.json)",
    )
    ap.add_argument(
        "--readme",
        metavar="FILE",
        help="only rewrite the generated tables of FILE (the README) from the JSONs in the output directory",
    )
    args = ap.parse_args(argv)
    outdir = Path(args.output)
    if args.readme:
        path = Path(args.readme)
        path.write_text(update_readme(path.read_text(encoding="utf-8"), outdir), encoding="utf-8")
        return 0
    if args.table:
        name = _stem(args.n, args.dim).removeprefix("periodic_")
        if name in README_TABLES:
            print(readme_table(name, outdir))
        else:
            results = json.loads((outdir / f"{_stem(args.n, args.dim)}.json").read_text())["results"]
            print(markdown_table(results, rows=README_ROWS if args.dim == 2 else README_ROWS_3D, dim=args.dim))
        return 0
    outdir.mkdir(parents=True, exist_ok=True)
    results = {}
    for route in args.routes.split(","):
        res, df = run_route(route, args)
        results[route] = res
        series = (
            f"series_periodic_{route}_{args.n}.csv" if args.dim == 2 else f"series_periodic_3d_{route}_{args.n}.csv"
        )
        df.drop(columns=[c for c in ("notes",) if c in df.columns]).to_csv(
            outdir / series, index=False, float_format="%.5g"
        )
        _write(outdir, args, results)
    return 0


#: README rows: label, key (or keys, the first present is shown), seed value
README_ROWS = [
    ("q/p against 1/2(a + a_n + a_t), relative difference", "rel_err_half_sum", "< 0.05"),
    ("q/p (critical)", "q_over_p_c", "-"),
    ("q/p peak, first half of the test", "q_over_p_peak", "dense: peak"),
    ("tau/sigma_n (critical)", "tau_over_sigma_n_c", "-"),
    ("z_0 prepared (non-rattler)", "z0_nonrattler", "3.7 dense, 3.1 loose"),
    ("z_c (non-rattler)", "z_c", "3.35"),
    ("a_c", "a_c", "0.24"),
    ("weak contacts (f_n < <f_n>)", "weak_fraction", "0.58"),
    ("weak share of p", "weak_p_share", "0.29"),
    ("q(xi = 1)/q", "q_weak_over_q", "~0"),
    ("sliding contacts", "sliding_fraction", "~0.10"),
    ("of which in the weak network", "sliding_weak_share", "almost all"),
    ("q_t/q", "q_t_over_q", "< 0.10"),
    ("solid fraction, prepared", "solid_fraction_0", "-"),
    ("solid fraction, critical", "solid_fraction_c", "-"),
    (
        "critical window from the strain (gamma; walls: axial)",
        ("critical_window_start_shear_strain", "critical_window_start_strain"),
        "-",
    ),
    ("sigma_yy / sigma_n, mean over the test", "sigma_yy_mean", "1"),
    ("final strain (gamma; walls: axial)", ("final_shear_strain", "final_axial_strain"), ">= 1"),
]

#: the 500-disk table's walled columns as printed before the tables were generated from the walled JSONs:
#: the 2,000-disk biaxial tests at I = 1e-3 (validation_2000.json, two significant figures) and the 600-disk
#: loose test at I = 2e-3, a run not kept as a file (its row "IQS, 2e-3, 0.04, 1000" in reference_data/nscd/README.md)
_WALLS_500 = {
    "rel_err_half_sum": ("0.007 / 0.010", "0.008"),
    "q_over_p_c": ("0.267 / 0.283", "0.254"),
    "z0_nonrattler": ("3.88 / 3.105", "3.07"),
    "z_c": ("3.01 / 3.01", "2.89"),
    "a_c": ("0.239 / 0.264", "0.211"),
    "weak_fraction": ("0.587 / 0.589", "-"),
    "weak_p_share": ("0.266 / 0.267", "-"),
    "q_weak_over_q": ("0.065 / 0.071", "-"),
    "sliding_fraction": ("0.165 / 0.161", "0.197"),
    "sliding_weak_share": ("0.93 / 0.93", "-"),
    "q_t_over_q": ("0.104 / 0.093", "-"),
    "solid_fraction_c": ("0.8025 / 0.8024", "-"),
}

README_ROWS_3D = [
    ("q/p against 2/5(a + a_n + a_t), relative difference", ("rel_err_two_fifths", "rel_err_half_sum"), "< 0.05"),
    ("q/p (critical), q = (s1 - s3)/3", "q_over_p_c", "-"),
    ("2/5(a + a_n + a_t) (critical)", ("two_fifths_sum_anisotropies_c", "q_over_p_predicted_c"), "= q/p"),
    ("q/p axisymmetric, (s1 - (s2 + s3)/2)/3p", "q_over_p_axisymmetric_c", "-"),
    ("axisymmetric q/p against 2/5(a + a_n + a_t)", "rel_err_axisymmetric", "-"),
    ("q/p peak, first half of the test", "q_over_p_peak", "-"),
    ("tau/sigma_n (critical)", "tau_over_sigma_n_c", "-"),
    ("z_0 prepared (non-rattler)", "z0_nonrattler", "-"),
    ("z_c (non-rattler)", "z_c", "-"),
    ("a_c / a_nc / a_tc", ("a_c", "a_nc", "a_tc"), "-"),
    ("weak contacts (f_n < <f_n>)", "weak_fraction", "-"),
    ("weak share of p", "weak_p_share", "-"),
    ("q(xi = 1)/q", "q_weak_over_q", "~0"),
    ("sliding contacts", "sliding_fraction", "-"),
    ("of which in the weak network", "sliding_weak_share", "almost all"),
    ("q_t/q", "q_t_over_q", "-"),
    ("solid fraction, prepared / critical", ("solid_fraction_0", "solid_fraction_c"), "-"),
    ("sigma_yy / sigma_n, mean over the test", "sigma_yy_mean", "1"),
    ("steps unconverged at the sweep cap", "unconverged_share", "-"),
    ("final strain (gamma; walls: axial)", ("final_shear_strain", "final_axial_strain"), "-"),
]

#: the README's generated tables: name -> (periodic JSON, dimension, rows, walled columns (header, JSON, route))
README_TABLES = {
    "2000": (
        "periodic_2000.json",
        2,
        README_ROWS,
        (
            ("walls, 2,000 dense, I = 1e-3", "validation_2000.json", "dense"),
            ("walls, 2,000 loose, I = 1e-3", "validation_2000.json", "loose"),
            ("walls, 5,000 dense, I = 2e-3", "validation_5000.json", "dense"),
        ),
    ),
    "500": ("periodic_500.json", 2, README_ROWS, ()),
    "3d_500": (
        "periodic_3d_500.json",
        3,
        README_ROWS_3D,
        (("walls (triaxial), 2,000 dense, I = 2e-3", "validation_3d_2000.json", "dense"),),
    ),
}

README_BEGIN = "<!-- periodic-table:begin {name} - generated from reference_data/nscd/{files} by benchmarks/validate_periodic.py --readme README.md; do not edit -->"
README_END = "<!-- periodic-table:end -->"


def _fmt(v):
    if v is None or isinstance(v, bool | str):
        return "-"
    return f"{v:.3g}" if abs(v) < 10 else f"{v:.0f}"


def _value(res, key):
    """A cell of the table: ``key``'s value, the first present of a tuple of alternatives, or "/"-joined values."""
    if isinstance(key, str):
        return _fmt(res.get(key))
    if key[0] in ("a_c", "solid_fraction_0"):  # several quantities in one cell
        return " / ".join(_fmt(res.get(k)) for k in key)
    return next((_fmt(res[k]) for k in key if k in res), "-")


def markdown_table(results, *, rows=None, dim=2, walls=()):
    """A README table: the periodic runs (every route present), the seed, then walled columns ``(header, results)``.

    With no ``walls`` and the 2D rows, the 500-disk table as it stood (its walled columns are ``_WALLS_500``).
    """
    rows = README_ROWS if rows is None else rows
    routes = [r for r in ("dense", "loose") if r in results]
    n = results[routes[0]]["n"]
    body = "" if dim == 2 else "spheres, "
    head = [f"{n:,} {body}periodic {r}" for r in routes]
    legacy = dim == 2 and not walls
    wall_heads = (
        ["walls, 2,000 dense / loose, I = 1e-3", "walls, 600 loose, I = 2e-3"] if legacy else [h for h, _ in walls]
    )
    lines = [
        "| quantity | seed | " + " | ".join(head + wall_heads) + " |",
        "|---" * (2 + len(routes) + len(wall_heads)) + "|",
    ]
    for label, key, seed in rows:
        vals = [_value(results[r], key) for r in routes]
        if legacy:
            vals += list(_WALLS_500.get(key, ("-", "-")))
        else:
            vals += [_value(res, key) for _, res in walls]
        lines.append(f"| {label} | {seed} | " + " | ".join(vals) + " |")
    return "\n".join(lines)


def readme_table(name, refdir):
    """The README table ``name`` of ``README_TABLES`` from the JSONs in ``refdir``."""
    src, dim, rows, walls = README_TABLES[name]
    results = json.loads((Path(refdir) / src).read_text())["results"]
    wall_cols = [(h, json.loads((Path(refdir) / f).read_text())["results"][route]) for h, f, route in walls]
    return markdown_table(results, rows=rows, dim=dim, walls=wall_cols)


def readme_block(name, refdir):
    """The README block of table ``name``: begin marker, the table, end marker."""
    src, _, _, walls = README_TABLES[name]
    files = " and ".join(dict.fromkeys([src] + [f for _, f, _ in walls]))
    return README_BEGIN.format(name=name, files=files) + "\n" + readme_table(name, refdir) + "\n" + README_END


def readme_blocks(text):
    """``{name: block}`` of the generated periodic tables in the README ``text``."""
    out = {}
    start = 0
    key = "<!-- periodic-table:begin "
    while (i := text.find(key, start)) >= 0:
        j = text.index(README_END, i) + len(README_END)
        out[text[i + len(key) :].split(" ", 1)[0]] = text[i:j]
        start = j
    return out


def update_readme(text, refdir):
    """``text`` with every generated periodic table block rewritten from the JSONs in ``refdir``."""
    for name, block in readme_blocks(text).items():
        text = text.replace(block, readme_block(name, refdir))
    return text


def _write(outdir, args, results):
    stem = _stem(args.n, args.dim)
    old = outdir / f"{stem}.json"
    if old.exists():
        prev = json.loads(old.read_text()).get("results", {})
        results = {**{k: v for k, v in prev.items() if k not in results}, **results}
    routes = [r for r in ("dense", "loose") if r in results]
    lines = ["quantity,seed," + ",".join(routes)]
    for label, key, seed in ROWS if args.dim == 2 else ROWS_3D:
        vals = []
        for r in routes:
            v = results[r].get(key)
            vals.append("" if v is None else f"{v:.4g}")
        lines.append(f'"{label}","{seed}",' + ",".join(vals))
    (outdir / f"{stem}.csv").write_text("\n".join(lines) + "\n")
    meta = {"parameters": {k: v for k, v in vars(args).items() if k != "output"}, "results": results}
    (outdir / f"{stem}.json").write_text(json.dumps(meta, indent=1) + "\n")


if __name__ == "__main__":
    sys.exit(main())
