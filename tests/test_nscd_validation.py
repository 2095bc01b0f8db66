"""The theory on the solver's own data.

A tiny biaxial run (CI) and a small run towards the critical state
(``slow``).  The 2,000-disk table is made
by ``benchmarks/validate_nscd.py`` (see ``reference_data/nscd/``).
"""

import numpy as np
import pytest

pytest.importorskip("numba")

from granfabric.networks import coordination
from granfabric.nscd.frames import frame_from_state
from granfabric.nscd.protocols import biaxial, compact
from granfabric.series import analyze_series


def _run(n, route, strain, every, inertial, seed, dt=0.04):
    prep = compact(n, 2, route=route, mu_s=0.5, rng=np.random.default_rng(seed), dt=0.05, on_nonconvergence="ignore")
    prep.sim.dt = dt
    prep.frame0 = frame_from_state(prep.sim, box=prep.box, metadata={"mu_s": 0.5})
    frames = list(biaxial(prep, inertial=inertial, max_strain=strain, every=every, on_nonconvergence="ignore"))
    return prep, frames, analyze_series(frames, mu_s=0.5, errors="nan", progress=False)


def test_tiny_biaxial_has_sensible_signs():
    prep, frames, df = _run(60, "dense", 0.03, 5, 5e-3, 4)
    assert prep.static
    qp = df["q_over_p"].to_numpy()
    half = len(qp) // 2
    # the prepared sample is isotropic; compression along the axis builds a
    # deviator (rigid grains: most of it within the first 0.1% of strain)
    qp0 = float(analyze_series([prep.frame0], errors="nan", progress=False)["q_over_p"].iloc[0])
    # 60 disks: particle contacts only, the wall contacts left out.  Small
    # packings hold an internal shear stress the frictionless walls balance
    # by uneven tractions (measured |q/p| 0.02-0.16 over seeds 4-6, both
    # with and without the kinetic-damping approach); an anisotropic
    # preparation would sit far above.
    assert abs(qp0) < 0.2
    assert qp[half:].mean() > qp0 + 0.05
    assert np.all(qp > 0)
    # the stress-force-fabric law on the measured anisotropies (seed eq. qcp)
    pred = df["q_over_p_predicted"].to_numpy()
    assert abs(pred[half:].mean() - qp[half:].mean()) < 0.1 * qp[half:].mean()
    # Love-Weber q/p of the contacts against the walls' own (window means)
    walls = np.array([f.metadata["q_over_p_walls"] for f in frames])
    assert abs(walls[half:].mean() - qp[half:].mean()) < 0.25 * qp[half:].mean()
    assert (df["strain_q"].diff().dropna() > 0).all()


@pytest.mark.slow
def test_small_biaxial_towards_the_critical_state():
    out = {}
    for route in ("dense", "loose"):
        prep, _, df = _run(300, route, 0.3, 40, 2e-3, 1)
        z0 = coordination(prep.frame0).z_nonrattler  # the prepared state (prep.sim has been sheared since)
        tail = df.iloc[int(0.6 * len(df)) :]
        m = {
            c: float(np.nanmean(tail[c]))
            for c in (
                "q_over_p",
                "a",
                "a_n",
                "a_t",
                "z_nonrattler",
                "weak_fraction",
                "weak_p_share",
                "sliding_fraction",
                "q_t_over_q",
                "solid_fraction",
            )
        }
        out[route] = (prep, z0, m)
        half = 0.5 * (m["a"] + m["a_n"] + m["a_t"])
        assert abs(half - m["q_over_p"]) < 0.05 * m["q_over_p"]
        assert 0.5 < m["weak_fraction"] < 0.7
        assert 0.15 < m["weak_p_share"] < 0.4
        assert m["q_t_over_q"] < 0.2
        assert 0.15 < m["q_over_p"] < 0.45
    (pd_, zd, md), (pl, zl, ml) = out["dense"], out["loose"]
    assert pd_.solid_fraction > pl.solid_fraction and zd > zl
    # both routes end near the same state (small sample: loose bounds)
    assert abs(md["q_over_p"] - ml["q_over_p"]) < 0.25 * md["q_over_p"]
    assert abs(md["solid_fraction"] - ml["solid_fraction"]) < 0.02
