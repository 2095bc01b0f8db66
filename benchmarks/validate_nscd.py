"""Validation of granfabric's theory on its own contact-dynamics data (issue 5).

Run:  python benchmarks/validate_nscd.py [--n 2000] [--strain 0.35] [--inertial 2e-3]
                                          [--routes dense,loose] [-o reference_data/nscd]
      python benchmarks/validate_nscd.py --dim 3 --n 2000 ...   (triaxial, spheres)
      python benchmarks/validate_nscd.py ... --solver hybrid      (the shear with ContactDynamics(solver="hybrid"))
      python benchmarks/validate_nscd.py ... --max-iter 10000 --tag cap10k   (files named ..._cap10k_...)

For each preparation route (``dense``: compacted without friction,
``loose``: compacted with friction ``mu_s``), a 2D sample of ``n``
polydisperse disks (radii uniform in [r, 2r]) is compacted isotropically
to a static state at ``p = 1`` (see ``granfabric.nscd.protocols.compact``),
then sheared biaxially (top wall at constant velocity, inertial number
``I``; lateral wall at constant stress) with ``mu_s = 0.5``.  Frames are
streamed into ``granfabric.series.analyze_series``; the critical state is
the stationary tail found by ``granfabric.series.critical_state``.

With ``--dim 3`` the sample is made of spheres and sheared triaxially
(lateral walls at constant stress); the law checked is the seed's
eq. qcp3D, q/p ~ 2/5 (a + a_n + a_t) with ``q = (s1 - s3)/3``, and the
files are named ``validation_3d_<n>.*`` and ``series_3d_<route>_<n>.csv``.
The seed's z_c, a_c and network figures are 2D values; they are printed
beside the 3D results for reference only.

Written to the output directory:

* ``validation_<n>.csv``: one row per quantity, with each route's
  measured critical-state value beside the seed's;
* ``validation_<n>.json``: the same plus the preparation (z_0, solid
  fraction, steps) and timings;
* ``series_<route>_<n>.csv``: the per-frame series (small).

Seed values (the seed paper of the design card): q/p equals
1/2 (a + a_n + a_t) (eq. qcp); z_c ~ 3.35 and a_c ~ 0.24 (fig. az); in the
critical state > 58% of the contacts are weak (f_n < <f_n>) and they carry
~29% of p; q(xi = 1) ~ 0; ~10% of contacts slide, nearly all weak; the
tangential share q_t/q is small (< 10%); loose and dense samples reach the
same critical state.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np


def window_statistics(df, frames, route, mu_s, cs_tol):
    """The critical window of a run's series and the figures every validation script reports over it.

    Returns ``(cs, sel, mean, entries)``: the critical state (None when the
    series has no stationary window; the last 30% of the frames are used
    then, and the reason is printed), the frames of the window, the window
    mean of a series column, and the common result entries (z, anisotropies,
    solid fraction, weak network, sliding, solver statistics).
    """
    from granfabric.errors import InsufficientDataError
    from granfabric.networks import sliding, weak_strong
    from granfabric.series import critical_state

    cs = None
    try:
        cs = critical_state(df, columns=("q_over_p", "z_nonrattler", "a"), tol=cs_tol)
    except InsufficientDataError as exc:  # no stationary tail: reported, not hidden
        print(f"[{route}] no critical-state window: {exc}", flush=True)
    # network statistics averaged over the critical window (or the last 30%)
    start = cs.start if cs is not None else int(0.7 * len(frames))
    sel = frames[start:]
    qw, sl_frac, sl_weak = [], [], []
    for fr in sel:
        qw.append(weak_strong(fr).q_weak_over_p)
        s = sliding(fr, mu_s=mu_s, tol=1e-3)
        sl_frac.append(s.fraction)
        if s.weak_share is not None:
            sl_weak.append(s.weak_share)
    tail = df.iloc[start:]

    def mean(col):
        return float(np.nanmean(tail[col].to_numpy(float)))

    entries = {
        "critical_window_found": cs is not None,
        "frames": len(frames),
        "frames_in_window": len(sel),
        "z_c": mean("z_nonrattler"),
        "a_c": mean("a"),
        "a_nc": mean("a_n"),
        "a_tc": mean("a_t"),
        "solid_fraction_c": mean("solid_fraction"),
        "weak_fraction": mean("weak_fraction"),
        "weak_p_share": mean("weak_p_share"),
        "q_weak_over_p": float(np.mean(qw)),
        "sliding_fraction": float(np.mean(sl_frac)),
        "sliding_weak_share": float(np.mean(sl_weak)) if sl_weak else None,
        "q_t_over_q": mean("q_t_over_q"),
        "mean_gs_iterations": float(np.mean([f.metadata["solver_mean_iterations"] for f in frames])),
        "unconverged_steps": int(sum(f.metadata["solver_unconverged_steps"] for f in frames)),
        "shear_steps": int(sum(f.metadata["solver_steps_in_window"] for f in frames)),
    }
    return cs, sel, mean, entries


def run_route(route, args):
    from granfabric.networks import coordination
    from granfabric.nscd.frames import frame_from_state
    from granfabric.nscd.protocols import SolverOverrides, biaxial, compact, triaxial
    from granfabric.series import analyze_series

    rng = np.random.default_rng(args.seed)
    t0 = time.perf_counter()
    tick = [t0]

    def report(steps, v, s):
        if time.perf_counter() - tick[0] > 60:
            tick[0] = time.perf_counter()
            print(
                f"[{route}] compaction step {steps}: v/v_ref={v:.2e} wall stress={np.round(s, 3).tolist()} "
                f"({tick[0] - t0:.0f} s)",
                flush=True,
            )

    prep = compact(
        args.n,
        args.dim,
        route=route,
        mu_s=args.mu_s,
        rng=rng,
        dt=args.dt_compact,
        size_ratio=args.size_ratio,
        max_steps=args.max_compaction_steps,
        on_nonconvergence="ignore",
        progress=report,
    )
    t_prep = time.perf_counter() - t0
    c0 = coordination(frame_from_state(prep.sim, box=prep.box))
    print(
        f"[{route}] compaction: static={prep.static} steps={prep.steps} phi={prep.solid_fraction:.4f} "
        f"z0*={c0.z_nonrattler:.3f} ({t_prep:.0f} s)",
        flush=True,
    )
    prep.sim.dt = args.dt
    # the shear's solver (the compaction's is the default), set and checked as the shear tests set it
    SolverOverrides(solver=args.solver, max_iter=args.max_iter, sweep_check_every=args.check_every).apply_solver(
        prep.sim
    )
    frames = []
    t1 = time.perf_counter()
    c1 = time.process_time()
    last = [t1]

    def gen():
        shear = biaxial if args.dim == 2 else triaxial
        for fr in shear(
            prep, inertial=args.inertial, max_strain=args.strain, every=args.every, on_nonconvergence="ignore"
        ):
            frames.append(fr)
            m = fr.metadata
            if time.perf_counter() - last[0] > 60:
                last[0] = time.perf_counter()
                print(
                    f"[{route}] eps1={m['axial_strain']:.3f} q/p={m['q_over_p_walls']:.3f} "
                    f"it={m['solver_mean_iterations']:.0f} ({last[0] - t1:.0f} s)",
                    flush=True,
                )
            yield fr

    df = analyze_series(gen(), mu_s=args.mu_s, errors="nan", progress=False)
    t_shear = time.perf_counter() - t1
    cpu_shear = time.process_time() - c1
    cs, _sel, mean, common = window_statistics(df, frames, route, args.mu_s, args.cs_tol)
    qp = mean("q_over_p")
    pred = (0.5 if args.dim == 2 else 0.4) * (mean("a") + mean("a_n") + mean("a_t"))
    qax = mean("q_over_p_axisymmetric")
    out = {
        "route": route,
        "n": args.n,
        "dim": args.dim,
        "static": bool(prep.static),
        "compaction_steps": int(prep.steps),
        "approach_steps": int(getattr(prep, "approach_steps", 0)),
        "solid_fraction_0": float(prep.solid_fraction),
        "z0_nonrattler": float(c0.z_nonrattler),
        "critical_window_start_strain": None if cs is None else cs.start_strain,
        "final_axial_strain": float(frames[-1].metadata["axial_strain"]),
        "q_over_p_c": qp,
        "half_sum_anisotropies_c": pred,
        "q_over_p_predicted_c": mean("q_over_p_predicted"),
        "q_over_p_exact_c": mean("q_over_p_exact"),
        "rel_err_half_sum": abs(pred - qp) / abs(qp),
        "q_over_p_axisymmetric_c": qax,
        "rel_err_axisymmetric": abs(pred - qax) / abs(qax),
        **common,
        "q_weak_over_q": common["q_weak_over_p"] / qp,
        "signorini": prep.sim.signorini,
        "inertial": args.inertial,
        "dt": args.dt,
        "size_ratio": args.size_ratio,
        "max_iter": args.max_iter,
        "check_every": args.check_every,
        "max_overlap_shear_over_d": max(f.metadata["max_overlap"] for f in frames) / float(2 * prep.sim.r.mean()),
        "seconds_compaction": t_prep,
        "seconds_shear": t_shear,
        "cpu_seconds_shear": cpu_shear,
    }
    print(f"[{route}] done: {json.dumps(out)}", flush=True)
    return out, df


SEED = [
    ("q/p vs 1/2(a+a_n+a_t): relative difference", "rel_err_half_sum", "< 0.05"),
    ("q/p (critical)", "q_over_p_c", "-"),
    ("1/2(a+a_n+a_t) (critical)", "half_sum_anisotropies_c", "= q/p"),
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
    ("z_0 (prepared, non-rattler)", "z0_nonrattler", "3.7 dense / 3.1 loose"),
    ("solid fraction prepared", "solid_fraction_0", "-"),
    ("critical window start, cumulative shear strain eps_q", "critical_window_start_strain", "-"),
]


SEED_3D = [
    ("q/p vs 2/5(a+a_n+a_t): relative difference", "rel_err_half_sum", "< 0.05"),
    ("q/p (critical)", "q_over_p_c", "-"),
    ("2/5(a+a_n+a_t) (critical)", "half_sum_anisotropies_c", "= q/p"),
    ("exact coaxial law (critical)", "q_over_p_exact_c", "= q/p"),
    ("q/p with s3 = (s2+s3)/2 (critical)", "q_over_p_axisymmetric_c", "= q/p (s2 = s3)"),
    ("that q/p vs 2/5(a+a_n+a_t): relative difference", "rel_err_axisymmetric", "< 0.05"),
] + [(label + " [2D seed value]", key, seed) for label, key, seed in SEED[3:]]


def _tag(args):
    tag = "" if args.dim == 2 else "3d_"
    tag = tag if args.solver == "nlgs" else f"{tag}{args.solver}_"
    return f"{tag}{args.tag}_" if args.tag else tag


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=2000)
    ap.add_argument("--dim", type=int, default=2, choices=(2, 3), help="2: disks, biaxial; 3: spheres, triaxial")
    ap.add_argument("--mu-s", type=float, default=0.5)
    ap.add_argument("--strain", type=float, default=0.35)
    ap.add_argument("--inertial", type=float, default=2e-3)
    ap.add_argument("--dt", type=float, default=0.04, help="shear time step in units of <d> sqrt(rho/p)")
    ap.add_argument("--dt-compact", type=float, default=0.05)
    ap.add_argument("--max-compaction-steps", type=int, default=20000)
    ap.add_argument(
        "--max-iter",
        type=int,
        default=1000,
        help="Gauss-Seidel sweep cap while shearing (600 disks: 66%% of the steps reach 1000 sweeps, "
        "1%% reach 3000, at +40%% time)",
    )
    ap.add_argument(
        "--check-every",
        type=int,
        default=1,
        help="the shear's convergence test every this many sweeps (ContactDynamics.check_every; LMGC90 tests "
        "every gs_it1 sweeps): the sums of the test cost about a quarter of a 3D sweep",
    )
    ap.add_argument("--every", type=int, default=40)
    ap.add_argument(
        "--solver",
        choices=("nlgs", "hybrid", "apgd"),
        default="nlgs",
        help="the shear's contact solver (ContactDynamics.solver; the compaction keeps the default); a solver "
        "other than nlgs writes files tagged with its name",
    )
    ap.add_argument(
        "--tag",
        default="",
        help="a name added to the output files (after the solver's), so that runs differing "
        "in other settings (e.g. --max-iter) do not overwrite each other",
    )
    ap.add_argument("--cs-tol", type=float, default=0.05)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--size-ratio", type=float, default=2.0, help="largest/smallest radius (uniform in between)")
    ap.add_argument("--routes", default="dense,loose")
    ap.add_argument("-o", "--output", default="reference_data/nscd")
    args = ap.parse_args(argv)
    if args.check_every < 1 or args.max_iter < 1:  # before the compaction, not after it
        ap.error("--check-every and --max-iter must be >= 1")
    outdir = Path(args.output)
    outdir.mkdir(parents=True, exist_ok=True)
    results = {}
    for route in args.routes.split(","):
        res, df = run_route(route, args)
        results[route] = res
        df.drop(columns=[c for c in ("notes",) if c in df.columns]).to_csv(
            outdir / f"series_{_tag(args)}{route}_{args.n}.csv", index=False, float_format="%.5g"
        )
        _write(outdir, args, results)
    return 0


def _write(outdir, args, results):
    # merge with the routes of an earlier (or concurrent) run into the same table
    old = outdir / f"validation_{_tag(args)}{args.n}.json"
    if old.exists():
        prev = json.loads(old.read_text()).get("results", {})
        results = {**{k: v for k, v in prev.items() if k not in results}, **results}
    routes = [r for r in ("dense", "loose") if r in results] + [r for r in results if r not in ("dense", "loose")]
    seeds = SEED if args.dim == 2 else SEED_3D
    lines = ["quantity,seed," + ",".join(routes)]
    for label, key, seed in seeds:
        vals = []
        for r in routes:
            v = results[r].get(key)
            vals.append("" if v is None else f"{v:.4g}")
        lines.append(f'"{label}","{seed}",' + ",".join(vals))
    (outdir / f"validation_{_tag(args)}{args.n}.csv").write_text("\n".join(lines) + "\n")
    meta = {"parameters": {k: v for k, v in vars(args).items() if k != "output"}, "results": results}
    (outdir / f"validation_{_tag(args)}{args.n}.json").write_text(json.dumps(meta, indent=1) + "\n")


if __name__ == "__main__":
    sys.exit(main())
