"""``granfabric demo``: a small biaxial test, simulated, analysed and drawn.

:func:`run_demo` prepares a 2D sample of ``n`` polydisperse disks
(:func:`~granfabric.nscd.protocols.compact`; by default the dense route,
friction off while compacting), shears it biaxially with friction ``mu_s``
up to ``strain`` (:func:`~granfabric.nscd.protocols.biaxial`), streams the
frames into :func:`granfabric.series.analyze_series`, looks for the critical
state (:func:`granfabric.series.critical_state`) and writes into ``output``:

* ``frames/frame_<step>.npz`` - the frames (format "nscd", readable by
  ``granfabric.io.read`` / ``iter_frames``);
* ``series.csv`` - one row per frame;
* ``summary.json`` and ``summary.csv`` - preparation, critical state (or
  why there is none) and the seed's values beside the measured ones;
* ``series.png``, ``xi.png``, ``network.png``, ``states.png``,
  ``force_pdf.png``, ``rose.png`` - the seed-style figures of
  :mod:`granfabric.plot` (the single-frame ones from the last frame).

It needs numba, pandas and matplotlib, which are imported when it runs.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ._common import check_simulation_args

__all__ = ["EPILOG", "SUMMARY", "add_arguments", "run", "run_demo"]

SUMMARY = "simulate a small biaxial test, analyse it and write the seed-style figures and a table"

EPILOG = """examples:
  granfabric demo                      # 120 disks, 26.6 s measured (README); writes granfabric-demo/
  granfabric demo -o demo --n 400      # larger, slower, closer to a critical state
"""


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the arguments of ``granfabric demo`` to ``p``."""
    p.add_argument("-o", "--output", default="granfabric-demo", help="output directory (default granfabric-demo)")
    p.add_argument("--n", type=int, default=120, help="number of disks (default 120)")
    p.add_argument("--strain", type=float, default=0.25, help="final axial strain (default 0.25)")
    p.add_argument("--mu-s", type=float, default=0.5, help="interparticle friction coefficient (default 0.5)")
    p.add_argument("--route", choices=("dense", "loose"), default="dense", help="preparation route")
    p.add_argument("--inertial", type=float, default=2e-3, help="inertial number (default 2e-3)")
    p.add_argument("--every", type=int, default=40, help="a frame every K steps (default 40)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    """Run :func:`run_demo` and print its summary (a few lines); returns 0.

    Raises
    ------
    UsageError
        An option out of its range (checked before the solver starts).
    """
    check_simulation_args(args)
    from ._simulation import tqdm_stages

    progress = None if args.quiet else tqdm_stages(args.strain, "demo", file=sys.stderr)
    try:
        s = run_demo(
            args.output,
            n=args.n,
            strain=args.strain,
            mu_s=args.mu_s,
            route=args.route,
            inertial=args.inertial,
            every=args.every,
            seed=args.seed,
            progress=progress,
        )
    finally:
        if progress is not None:
            progress.close()

    def f(v: float | None) -> str:
        return "n/a" if v is None else f"{v:.3f}"

    print(
        f"demo: {s['n']} disks, mu_s = {s['mu_s']}, {s['route']} route, {s['frames']} frames to axial strain "
        f"{s['final_axial_strain']:.3f} ({s['seconds_simulation']:.0f} s)"
    )
    print(
        f"  prepared: solid fraction {f(s['solid_fraction_0'])}, z0 (non-rattler) {f(s['z0_nonrattler'])}, "
        f"static: {s['preparation_static']}"
    )
    if s["critical_state_found"]:
        print(f"  critical state from strain_q = {f(s['critical_window_start_strain'])}:")
    else:
        print(f"  no critical-state window ({s['critical_state_note']}); values over the last 30% of the frames:")
    print(
        f"  q/p = {f(s['q_over_p'])}, 1/2(a + a_n + a_t) = {f(s['half_sum_anisotropies'])}; "
        f"z = {f(s['z'])}, a = {f(s['a'])}, a_n = {f(s['a_n'])}, a_t = {f(s['a_t'])}"
    )
    print(
        f"  weak network: {f(s['weak_fraction'])} of the contacts, {f(s['weak_p_share'])} of p; "
        f"sliding {f(s['sliding_fraction'])}; q_t/q = {f(s['q_t_over_q'])}"
    )
    print(f"  wrote {args.output}/: frames/, series.csv, summary.csv, summary.json, " + ", ".join(s["figures"]))
    return 0


def run_demo(
    output: str | os.PathLike,
    *,
    n: int = 150,
    strain: float = 0.3,
    mu_s: float = 0.5,
    inertial: float = 2e-3,
    dt: float = 0.04,
    every: int = 40,
    seed: int = 0,
    route: str = "dense",
    progress: Callable[[Any], Any] | None = None,
    analysis_progress: bool = False,
) -> dict[str, Any]:
    """Simulate, analyse and plot a small biaxial test (see the module docstring for what it writes).

    Parameters
    ----------
    output : path
        Output directory (created if needed).
    n : int
        Number of disks.
    strain : float
        Final axial strain.
    mu_s : float
        Interparticle friction coefficient.
    inertial : float
        Inertial number of the shear.
    dt : float
        Time step in units of ``<d> sqrt(rho/p)`` (``<d> = 1``, ``rho = p = 1``).
    every : int
        A frame every ``every`` time steps.
    seed : int
        Seed of ``numpy.random.default_rng`` for the initial packing.
    route : {"dense", "loose"}
        Preparation route of :func:`~granfabric.nscd.protocols.compact`.
    progress : callable, optional
        Called with each frame (e.g. :func:`granfabric.cli._simulation.tqdm_progress`); its
        ``compaction`` method, when it has one (:func:`granfabric.cli._simulation.tqdm_stages`),
        with each window of the compaction.
    analysis_progress : bool
        Progress bar of :func:`granfabric.series.analyze_series`.

    Returns
    -------
    dict
        The summary written to ``summary.json``: the run's settings, the
        preparation (``solid_fraction_0``, ``z0_nonrattler``,
        ``preparation_static``), whether a critical state was found and the
        means over it (or over the last 30% of the frames): ``q_over_p``,
        ``half_sum_anisotropies``, ``z``, ``a``, ``a_n``, ``a_t``, the weak
        network, sliding and ``q_t_over_q``; ``figures`` lists the PNG files.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .. import plot
    from ..networks import coordination
    from ..nscd.frames import frame_from_state, write_frames
    from ..nscd.protocols import biaxial, compact
    from ..series import analyze_series, critical_state
    from ..states import fit_accessible_states

    out = Path(output)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    rng = np.random.default_rng(seed)
    prep = compact(
        n,
        2,
        route=route,
        mu_s=mu_s,
        rng=rng,
        dt=dt,
        on_nonconvergence="ignore",
        progress=getattr(progress, "compaction", None),
    )
    z0 = coordination(frame_from_state(prep.sim, box=prep.box)).z_nonrattler
    t_prep = time.perf_counter() - t0
    frames = []

    def stream():
        for fr in write_frames(
            biaxial(prep, inertial=inertial, max_strain=strain, every=every, on_nonconvergence="ignore"), out / "frames"
        ):
            frames.append(fr)
            if progress is not None:
                progress(fr)
            yield fr

    df = analyze_series(stream(), mu_s=mu_s, errors="nan", progress=analysis_progress)
    t_sim = time.perf_counter() - t0
    df.drop(columns=["notes"], errors="ignore").to_csv(out / "series.csv", index=False, float_format="%.6g")
    cs, why = None, None
    try:
        cs = critical_state(df, columns=("q_over_p", "z_nonrattler", "a"), tol=0.05)
    except ValueError as exc:  # no stationary tail (InsufficientDataError): say so
        why = str(exc)
    start = cs.start if cs is not None else int(0.7 * len(df))
    tail = df.iloc[start:]

    def m(col):
        v = tail[col].to_numpy(float)
        v = v[np.isfinite(v)]
        return float(v.mean()) if v.size else None

    qp = m("q_over_p")
    half = None if None in (m("a"), m("a_n"), m("a_t")) else 0.5 * (m("a") + m("a_n") + m("a_t"))
    summary = {
        "n": n,
        "mu_s": mu_s,
        "route": route,
        "inertial_number": inertial,
        "seed": seed,
        "frames": len(frames),
        "final_axial_strain": float(frames[-1].metadata["axial_strain"]) if frames else None,
        "preparation_static": bool(prep.static),
        "preparation_steps": int(prep.steps),
        "solid_fraction_0": float(prep.solid_fraction),
        "z0_nonrattler": float(z0),
        "critical_state_found": cs is not None,
        "critical_state_note": why,
        "critical_window_start_strain": None if cs is None else cs.start_strain,
        "averaged_over": "critical window" if cs is not None else "last 30% of the frames (no critical window)",
        "q_over_p": qp,
        "half_sum_anisotropies": half,
        "q_over_p_predicted": m("q_over_p_predicted"),
        "z": m("z_nonrattler"),
        "a": m("a"),
        "a_n": m("a_n"),
        "a_t": m("a_t"),
        "weak_fraction": m("weak_fraction"),
        "weak_p_share": m("weak_p_share"),
        "sliding_fraction": m("sliding_fraction"),
        "q_t_over_q": m("q_t_over_q"),
        "seconds_simulation": t_sim,
        "seconds_preparation": t_prep,
    }
    seed_vals = {
        "q_over_p": "= 1/2(a+a_n+a_t)",
        "half_sum_anisotropies": "= q/p",
        "z": "3.35",
        "a": "0.24",
        "weak_fraction": "0.58",
        "weak_p_share": "0.29",
        "sliding_fraction": "~0.10",
        "q_t_over_q": "< 0.10",
        "z0_nonrattler": "3.7 (dense) / 3.1 (loose)",
    }
    rows = ["quantity,measured,seed"]
    for k, sv in seed_vals.items():
        v = summary[k]
        rows.append(f'{k},{"" if v is None else f"{v:.4g}"},"{sv}"')
    (out / "summary.csv").write_text("\n".join(rows) + "\n")
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")

    # figures
    last = frames[-1]
    figs: dict[str, Any] = {}
    figs["series"] = plot.series_figure(df, critical=cs)
    figs["xi"] = plot.xi_figure(last.contacts).figure
    figs["network"] = plot.force_network(last).figure
    # the domain is fitted to the run (the tightest one containing its path), not assumed
    zz, aa = df["z_nonrattler"].to_numpy(float), df["a"].to_numpy(float)
    ok = np.isfinite(zz) & np.isfinite(aa) & (zz > 0)
    fit = fit_accessible_states(zz[ok], aa[ok], method="envelope")
    summary["accessible_states"] = {
        "z_min": fit.z_min,
        "z_max": fit.z_max,
        "z_c": fit.z_c,
        "a_c": fit.a_c,
        "fit": "envelope of the run's (z*, a) path (granfabric.states.fit_accessible_states)",
    }
    ax = plot.accessible_states(
        fit, trajectories=[df.rename(columns={"z": "z_all", "z_nonrattler": "z"})], labels=[f"{route}, n={n}"]
    )
    ax.set_title(f"domain fitted to the path (envelope): z_min = {fit.z_min:.2f}, z_max = {fit.z_max:.2f}", fontsize=8)
    figs["states"] = ax.figure
    figs["force_pdf"] = plot.force_pdf_figure(last.contacts)
    fig, axes = plt.subplots(1, 3, subplot_kw={"projection": "polar"}, figsize=(10.8, 3.8), layout="constrained")
    for ax, k in zip(axes, ("P", "fn", "ft"), strict=True):
        plot.rose(last.contacts, kind=k, ax=ax)
    figs["rose"] = fig
    for name, f in figs.items():
        f.savefig(out / f"{name}.png", dpi=110)
        plt.close(f)
    summary["figures"] = [f"{name}.png" for name in figs]
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    return summary
