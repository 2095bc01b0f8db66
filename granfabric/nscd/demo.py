"""``granfabric demo``: a small biaxial test, simulated, analysed and drawn.

:func:`run_demo` prepares a dense 2D sample of ``n`` polydisperse disks
(:func:`~granfabric.nscd.protocols.compact`, friction off while
compacting), shears it biaxially with ``mu_s = 0.5`` up to ``strain``
(:func:`~granfabric.nscd.protocols.biaxial`), streams the frames into
:func:`granfabric.series.analyze_series`, looks for the critical state
(:func:`granfabric.series.critical_state`) and writes into ``output``:

* ``frames/frame_<step>.npz`` - the frames (format "nscd", readable by
  ``granfabric.io.read`` / ``iter_frames``);
* ``series.csv`` - one row per frame;
* ``summary.json`` and ``summary.csv`` - preparation, critical state (or
  why there is none) and the seed's values beside the measured ones;
* ``series.png``, ``xi.png``, ``network.png``, ``states.png``,
  ``force_pdf.png``, ``rose.png`` - the seed-style figures of
  :mod:`granfabric.plot` (the last frame, or the critical window's last).

Needs numba, pandas and matplotlib.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

__all__ = ["run_demo"]


def run_demo(
    output,
    *,
    n: int = 150,
    strain: float = 0.3,
    mu_s: float = 0.5,
    inertial: float = 2e-3,
    dt: float = 0.04,
    every: int = 40,
    seed: int = 0,
    route: str = "dense",
    progress: Callable | None = None,
    analysis_progress: bool = False,
) -> dict:
    """Simulate, analyse and plot a small biaxial test; returns the summary dict.

    ``dt`` is in units of ``<d> sqrt(rho/p)`` (``<d> = 1``, ``rho = p = 1``).
    ``progress`` is called with each frame (e.g.
    :func:`granfabric.nscd.cli_support.tqdm_progress`).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .. import plot
    from ..networks import coordination
    from ..series import analyze_series, critical_state
    from ..states import fit_accessible_states
    from .frames import frame_from_state, write_frames
    from .protocols import biaxial, compact

    out = Path(output)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    rng = np.random.default_rng(seed)
    prep = compact(n, 2, route=route, mu_s=mu_s, rng=rng, dt=dt, on_nonconvergence="ignore")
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
    except Exception as exc:  # no stationary tail: say so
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
    figs = {}
    figs["series"] = plot.series_figure(df, critical=cs)
    figs["xi"] = plot.xi_figure(last.contacts).figure
    figs["network"] = plot.force_network(last).figure
    try:
        fit = fit_accessible_states(df["z_nonrattler"], df["a"], z_min=3.0, method="envelope")
        zmax = max(float(fit.z_max), float(np.nanmax(df["z_nonrattler"])) + 0.05)
    except Exception:
        zmax = 4.0
    figs["states"] = plot.accessible_states(
        3.0, zmax, [df.rename(columns={"z": "z_all", "z_nonrattler": "z"})], labels=[f"{route}, n={n}"]
    ).figure
    figs["force_pdf"] = plot.force_pdf_figure(last.contacts)
    fig, axes = plt.subplots(1, 3, subplot_kw={"projection": "polar"}, figsize=(10.8, 3.8), layout="constrained")
    for ax, k in zip(axes, ("P", "fn", "ft")):
        plot.rose(last.contacts, kind=k, ax=ax)
    figs["rose"] = fig
    for name, f in figs.items():
        f.savefig(out / f"{name}.png", dpi=110)
        plt.close(f)
    summary["figures"] = [f"{name}.png" for name in figs]
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    return summary
