"""The cohesive Signorini-Coulomb law of the NSCD solver (LMGC90's IQS_WET_DS_CLB).

Closed-form checks: a particle pair hanging from a ceiling separates when
the hanging weight exceeds the adhesion force ``f_c``; a hanging chain
carries tensions ``k m g`` and fails at its top contact when
``(N - 1) m g > f_c``; a locked disk or sphere on an incline sticks while
``m g sin a <= mu (m g cos a + f_c)`` and slides above at
``g sin a - mu (g cos a + f_c/m)``; without cohesion (None or 0) the
solver's results are bit for bit those of the plain law.
"""

import numpy as np
import pytest

pytest.importorskip("numba")

from granfabric.errors import NSCDError
from granfabric.nscd import ContactDynamics, Wall, frame_from_state
from granfabric.nscd import _kernels as K
from granfabric.nscd.delassus import delassus_problem, natural_residual
from granfabric.nscd.laws import cohesion_impulse, contact_cohesion
from granfabric.nscd.protocols import box_walls, random_packing

G = 9.81
#: A small cohesion range: with range 0, the 1e-17 opening that an inexact solve leaves would break a bond.
RANGE = 1e-6


def _down(d, g=G):
    out = np.zeros(d)
    out[-1] = -g
    return out


def _chain(d, n, fc, *, wall_fc=None, tol=1e-10, solver="nlgs"):
    """``n`` unit-diameter particles hanging in a vertical line from a ceiling at height 0."""
    x = np.zeros((n, d))
    x[:, -1] = -0.5 - np.arange(n)
    up = np.zeros(d)
    up[-1] = -1.0  # the ceiling's normal points into the sample (down)
    return ContactDynamics(
        x,
        np.full(n, 0.5),
        dt=1e-3,
        walls=[Wall("ceiling", np.zeros(d), up)],
        gravity=_down(d),
        cohesion=fc,
        wall_cohesion=100.0 * n if wall_fc is None else wall_fc,
        cohesion_range=RANGE,
        lock_rotation=True,
        tol=tol,
        max_iter=10_000,
        solver=solver,
    )


@pytest.mark.parametrize("d", [2, 3])
def test_a_pair_hangs_until_its_weight_exceeds_the_adhesion(d):
    """A pair hangs from a ceiling while m g <= f_c, then separates.

    Gravity ramps up by 1% of g per step; while m g <= f_c the pair contact
    pulls m g and nothing moves; at the first step with m g > f_c it pulls
    exactly f_c and the lower particle leaves; once beyond the cohesion
    range it falls freely.
    """
    m = _chain(d, 2, fc=None).m[1]
    fc = 3.0 * m * G  # reached at step 300 of the ramp
    sim = _chain(d, 2, fc=fc)
    still = 1e-8 * G * sim.dt
    broke = None
    for k in range(1, 320):
        g = 0.01 * k * G
        sim.gravity = _down(d, g)
        sim.step()
        pp = sim.c2 >= 0
        fn = float(sim.contact_forces[pp][0] @ sim.normal[pp][0]) if pp.any() else 0.0
        if broke is None:
            if sim.v[1, -1] < -still:
                broke = k
                assert m * g > fc
                assert -fn == pytest.approx(fc, rel=1e-9)  # pulled at the adhesion force, no more
            else:
                assert m * g <= fc
                assert -fn == pytest.approx(m * g, rel=1e-9)
                assert np.abs(sim.v).max() < still
    assert broke == 301
    for _ in range(200):
        sim.step()
    assert sim.gap[sim.c2 >= 0].min(initial=np.inf) > RANGE  # separated beyond the range
    assert sim.x[1, -1] < -1.5 - 10 * RANGE
    # the upper particle stays glued to the ceiling
    assert sim.x[0, -1] == pytest.approx(-0.5, abs=1e-9)


@pytest.mark.parametrize("solver", ["nlgs", "apgd"])
@pytest.mark.parametrize("d", [2, 3])
@pytest.mark.parametrize("margin", [1.01, 0.99])
def test_a_hanging_chain_fails_at_its_top_contact_at_the_predicted_load(d, margin, solver):
    """N particles of weight m g: contact k from the top pulls (N - k) m g; the chain holds iff (N - 1) m g <= f_c.

    The same with ``solver="apgd"``, which takes the cohesive law through the shifted impulse ``P + P_c n``.
    """
    n = 5
    m = _chain(d, n, fc=None).m[0]
    fc = margin * (n - 1) * m * G
    sim = _chain(d, n, fc=fc, solver=solver)
    sim.run(20, on_nonconvergence="raise")
    if margin > 1:
        assert np.abs(sim.v).max() < 1e-8 * G * sim.dt
        pp = np.flatnonzero(sim.c2 >= 0)
        fn = np.einsum("ij,ij->i", sim.contact_forces[pp], sim.normal[pp])
        below = n - 1 - np.minimum(sim.c1[pp], sim.c2[pp])  # particles below the contact
        np.testing.assert_allclose(fn, -below * m * G, rtol=1e-9)
        assert fn.min() >= -fc
        # the frame keeps the tensile contacts
        fr = frame_from_state(sim)
        assert len(fr.contacts) == n - 1 and (fr.contacts.f_n < 0).all()
        assert fr.metadata["cohesion"] == fc and fr.metadata["n_tensile"] == n - 1
    else:
        # the top particle stays, the rest falls together (their contacts hold)
        assert sim.x[0, -1] == pytest.approx(-0.5, abs=1e-12)
        assert sim.v[0].max() == 0.0
        drop = sim.x[1:, -1] - (-0.5 - np.arange(1, n))
        assert (drop < 0).all()
        np.testing.assert_allclose(drop, drop[0], atol=1e-12)


def _incline(d, alpha, mu, fc, steps=200):
    nrm = np.zeros(d)
    s = np.zeros(d)
    nrm[0], nrm[-1] = -np.sin(alpha), np.cos(alpha)
    s[0], s[-1] = np.cos(alpha), np.sin(alpha)
    sim = ContactDynamics(
        nrm[None, :] * 1.0,
        [1.0],
        dt=1e-3,
        walls=[Wall("plane", np.zeros(d), nrm, mu=mu)],
        gravity=_down(d),
        lock_rotation=True,
        wall_cohesion=fc,
        cohesion_range=RANGE,
        tol=1e-10,
        max_iter=200,
    )
    sim.run(steps, on_nonconvergence="raise")
    return float(sim.v[0] @ s) / sim.time, sim


@pytest.mark.parametrize("d", [2, 3])
@pytest.mark.parametrize("frac", [0.98, 1.02])
def test_a_cohesive_block_on_an_incline_sticks_beyond_tan_mu(d, frac):
    """Shifted Coulomb: sticks iff tan a <= mu (1 + f_c / (m g cos a)); else a = g sin a - mu (g cos a + f_c/m)."""
    mu = 0.3
    m = ContactDynamics(np.zeros((1, d)), [1.0], dt=1.0).m[0]
    fc = 0.5 * m * G
    # the critical angle: sin a - mu cos a = mu f_c/(m g)
    k = mu * fc / (m * G)
    a_c = np.arcsin(k / np.hypot(1.0, mu)) + np.arctan(mu)
    assert np.tan(a_c) > 1.5 * mu  # well beyond the cohesionless limit
    a = frac * a_c
    acc, sim = _incline(d, a, mu, fc)
    expected = 0.0 if frac < 1 else -(G * np.sin(a) - mu * (G * np.cos(a) + fc / m))
    assert acc == pytest.approx(expected, abs=1e-9 * G)
    assert sim.max_overlap() < 1e-9
    if frac > 1:
        assert expected < 0


@pytest.mark.parametrize("d", [2, 3])
def test_without_cohesion_the_results_are_unchanged_bit_for_bit(d):
    runs = []
    for kw in (
        {},
        {"cohesion": None},
        {"cohesion": 0.0, "wall_cohesion": 0.0},
        {"cohesion": 0.0, "cohesion_rule": "scaled"},
    ):
        rng = np.random.default_rng(5)
        x, r, lo, hi = random_packing(25, d, rng, spacing=1.0, size_ratio=1.5)
        sim = ContactDynamics(
            x, r, dt=0.02, walls=box_walls(lo, hi, mu_wall=0.5), gravity=_down(d, 50.0), mu=0.5,
            alert=0.25, tol=1e-3, max_iter=300, rng=rng, **kw,
        )  # fmt: skip
        sim.run(60, on_nonconvergence="ignore")
        assert not sim.cohesive
        runs.append(sim)
    for other in runs[1:]:
        assert np.array_equal(runs[0].P, other.P)
        assert np.array_equal(runs[0].x, other.x)
        assert [s.iterations for s in runs[0].history] == [s.iterations for s in other.history]


def test_the_one_kernel_without_mean_flow_is_the_walled_sweep_bit_for_bit():
    """gauss_seidel with ``cell`` True but L = 0 and no servo gives the walled sweep's impulses, velocities, stats.

    The cell's terms (``L l`` in the relative velocity, the servo's update) then add exact zeros, so the two
    paths of the one kernel agree bit for bit on particle-particle contacts (np.array_equal).
    """
    rng = np.random.default_rng(2)
    x, r, lo, hi = random_packing(30, 2, rng, spacing=1.0, size_ratio=1.5)
    sim = ContactDynamics(x, r, dt=0.02, walls=box_walls(lo, hi, mu_wall=0.3), gravity=_down(2, 50.0), alert=0.25)
    sim.run(40, on_nonconvergence="ignore")
    cand = sim._candidates(sim.x, np.array([w.point for w in sim.walls]), np.array([w.normal for w in sim.walls]))
    from granfabric.nscd.delassus import diagonal_blocks
    from granfabric.nscd.laws import contact_friction, signorini_offset

    pp = cand.c2 >= 0  # particle-particle contacts only: a cell has no walls
    c1, c2, nrm, gap, r1, r2 = cand.c1[pp], cand.c2[pp], cand.normal[pp], cand.gap[pp], cand.r1[pp], cand.r2[pp]
    nc = c1.size
    assert nc > 20
    no_wall = (np.zeros(1), np.zeros(1), np.zeros((1, 2)))
    wnn, wtt = diagonal_blocks(c1, c2, r1, r2, sim.im, sim.ii, no_wall[1])
    mu = contact_friction(c2, sim.mu, np.zeros(1))
    goff = signorini_offset(gap, sim.dt, "IQS")
    order = np.random.default_rng(0).permutation(nc).astype(np.int64)
    branch = nrm * (r1 + r2 + gap)[:, None]
    out = []
    for cell in (False, True):
        P = np.zeros((nc, 2))
        v, w = sim.v + sim.dt * sim.gravity, sim.w.copy()
        L = np.zeros((2, 2))
        st = K.gauss_seidel(
            2, order, c1, c2, nrm, goff, r1, r2, wnn, wtt, mu, P, v, w, no_wall[0], sim.im, sim.ii, no_wall[1],
            no_wall[2], 1.0, 1e-4, 1, 500, 1, 0,
            np.zeros(nc), cell, branch if cell else np.zeros((1, 2)), L, np.zeros((2, 2)),
        )  # fmt: skip
        assert not L.any()
        out.append((P, v, w, st))
    for a_, b_ in zip(out[0], out[1], strict=True):
        assert np.array_equal(a_, b_)
    assert out[0][3][K.STAT_CONVERGED] and np.abs(out[0][0]).max() > 0


@pytest.mark.parametrize("d", [2, 3])
def test_a_cohesive_packing_solves_the_shifted_law(d):
    """A tight solve of a cohesive packing satisfies the shifted law.

    The natural-map residual of the shifted law is small, and the exported
    Delassus problem in shifted impulses satisfies r_N >= 0,
    |r_T| <= mu r_N and u_N r_N = 0.
    """
    rng = np.random.default_rng(4)
    x, r, lo, hi = random_packing(30, d, rng, spacing=1.0, size_ratio=1.5)
    sim = ContactDynamics(
        x, r, dt=0.02, walls=box_walls(lo, hi, mu_wall=0.5), gravity=_down(d, 50.0), mu=0.5, alert=0.25,
        tol=1e-3, max_iter=500, rng=rng, cohesion=2.0, cohesion_range=0.01,
    )  # fmt: skip
    sim.run(120, on_nonconvergence="ignore")
    sim.tol, sim.max_iter = 1e-7, 200_000
    info = sim.step()
    assert info.converged
    assert info.residual < 1e-5
    pn = np.einsum("ij,ij->i", sim.P, sim.normal)
    pc = sim.cohesion_impulses
    assert (pn >= -pc * (1 + 1e-12)).all()
    W, q, mu, rr = delassus_problem(sim)
    rn = rr[0::d]
    rt = np.linalg.norm(rr.reshape(-1, d)[:, 1:], axis=1)
    assert (rn >= -1e-12 * np.abs(rn).max()).all()
    assert (rt <= mu * rn + 1e-9 * np.abs(rn).max()).all()
    u = (W @ rr + q).reshape(-1, d)
    assert np.all(u[:, 0] * rn <= 1e-6 * np.abs(q).max() * np.abs(rn).max())
    # the unshifted map is not zero there when contacts pull
    if (pn < 0).any():
        from granfabric.nscd.delassus import contact_velocities

        geo = (sim.c1, sim.c2, sim.normal, sim._r1, sim._r2)
        off = sim._free.goff[:, None] * sim.normal
        uu = contact_velocities(*geo, sim.v, sim.w, sim._free.vw, sim._free.wall_normal) + off
        assert natural_residual(sim.normal, uu, sim.P, sim._free.mu, 1.0) > natural_residual(
            sim.normal, uu, sim.P, sim._free.mu, 1.0, shift=pc
        )


def test_the_scaled_rule_and_the_range():
    c2 = np.array([1, 2, -1])
    r1 = np.array([1.0, 1.0, 1.0])
    r2 = np.array([1.0, 3.0, 0.0])
    fc = contact_cohesion(c2, r1, r2, 2, 0.5, "scaled", 0.25)
    # 4 R*: 2 (equal radii 1: the diameter), 3 (radii 1 and 3); the wall contact takes wall_cohesion
    np.testing.assert_allclose(fc, [0.5 * 2.0, 0.5 * 3.0, 0.25])
    fc3 = contact_cohesion(c2, r1, r2, 3, 0.5, "scaled", 0.0)
    np.testing.assert_allclose(fc3, [0.5 * 4.0, 0.5 * 9.0, 0.0])
    np.testing.assert_allclose(contact_cohesion(c2, r1, r2, 3, 0.5, "constant", 0.0), [0.5, 0.5, 0.0])
    pc = cohesion_impulse(np.array([-0.1, 0.01, 0.02]), np.array([1.0, 1.0, 1.0]), 0.1, 0.01)
    np.testing.assert_allclose(pc, [0.1, 0.1, 0.0])
    with pytest.raises(NSCDError, match="adhesion forces must be finite and >= 0"):
        cohesion_impulse(np.zeros(1), np.array([-1.0]), 0.1, 0.0)


@pytest.mark.parametrize(
    "kw,match",
    [
        ({"cohesion": -1.0}, r"cohesion must be a finite number >= 0, got -1\.0"),
        ({"cohesion": "a"}, "cohesion: expected a number"),
        ({"wall_cohesion": float("inf")}, "wall_cohesion must be a finite number >= 0"),
        ({"cohesion_range": -0.1}, "cohesion_range must be a finite number >= 0"),
        ({"cohesion_rule": "vdw"}, "cohesion_rule must be 'constant' or 'scaled', got 'vdw'"),
        ({"cohesion_range": 0.5}, r"cohesion_range \(0\.5\) exceeds the alert distance \(0\.05\)"),
    ],
)
def test_bad_cohesion_arguments_raise_nscd_error(kw, match):
    with pytest.raises(NSCDError, match=match):
        ContactDynamics(np.zeros((1, 2)), [0.5], dt=1e-3, **kw)


def test_biaxial_with_a_cohesion_number_keeps_tensile_contacts():
    """With cohesion eta > 0, f_c = eta sigma3 <d> from the first shear step; eta = 0 is the plain run bit for bit."""
    import copy

    from granfabric.nscd.protocols import biaxial, compact

    prep = compact(40, 2, rng=np.random.default_rng(1), max_steps=400, on_nonconvergence="ignore")
    runs = {}
    for eta in (None, 0.0, 2.0):
        p = copy.deepcopy(prep)
        kw = {} if eta is None else {"cohesion": eta}
        runs[eta] = list(biaxial(p, inertial=1e-2, max_steps=60, every=30, on_nonconvergence="ignore", **kw))
    a, b, c = runs[None][-1], runs[0.0][-1], runs[2.0][-1]
    assert np.array_equal(a.contacts.force, b.contacts.force) and not b.metadata.get("n_tensile")
    m = c.metadata
    d_mean = m["d_mean"]
    assert m["cohesion_number"] == 2.0 and m["cohesion_force"] == pytest.approx(2.0 * m["sigma3"] * d_mean)
    assert m["cohesion_range"] == pytest.approx(1e-3 * d_mean)
    fn = c.contacts.f_n
    assert (fn >= -m["cohesion_force"] * (1 + 1e-9)).all()
    assert m["n_tensile"] == int((fn < 0).sum())
    # the analysis takes the tensile contacts: the series runs, sliding reads f_c from the metadata
    from granfabric import networks
    from granfabric.series import analyze_series

    df = analyze_series(runs[2.0], errors="raise", progress=False)
    assert len(df) == len(runs[2.0]) and np.isfinite(df["q_over_p"]).all()
    sn = networks.signed_networks(c)
    assert sn.n_contacts.sum() == len(c.contacts) and sn.n_contacts[0] == m["n_tensile"]
    assert networks.sliding(c).cohesion == m["cohesion_force"]


def test_shear_settings_check_the_cohesion():
    from granfabric.nscd.protocols import ShearSettings

    with pytest.raises(NSCDError, match=r"cohesion must be a finite number >= 0, got -0\.5"):
        ShearSettings(cohesion=-0.5)
    with pytest.raises(NSCDError, match="cohesion_range must be >= 0"):
        ShearSettings(cohesion=1.0, cohesion_range=-1.0)


def test_simulate_cohesion_option(tmp_path, capsys):
    from granfabric.cli import main
    from granfabric.io import iter_frames

    out = tmp_path / "run"
    code = main(["simulate", "biaxial", "--n", "30", "--strain", "0.005", "--every", "20", "--inertial", "1e-2",
                 "--cohesion", "1.5", "-q", "-o", str(out)])  # fmt: skip
    assert code == 0
    frames = list(iter_frames(out))
    assert frames[-1].metadata["cohesion_number"] == 1.5
    assert main(["simulate", "biaxial", "--cohesion", "-1", "-o", str(out)]) == 2
    assert "--cohesion must be a finite number >= 0, got -1.0" in capsys.readouterr().err
    assert main(["simulate", "biaxial", "--compaction-cohesion", "inf", "-o", str(out)]) == 2
    assert "--compaction-cohesion must be a finite number >= 0, got inf" in capsys.readouterr().err
    assert main(["simulate", "shear", "--compaction-cohesion", "0.5", "-o", str(out)]) == 2
    assert "--compaction-cohesion is for the walled biaxial and triaxial tests" in capsys.readouterr().err


def test_simulate_compaction_cohesion_and_cohesion_in_a_periodic_cell(tmp_path):
    from granfabric.cli import main
    from granfabric.io import iter_frames

    out = tmp_path / "prep"
    code = main(["simulate", "biaxial", "--n", "30", "--strain", "0.004", "--every", "20", "--inertial", "1e-2",
                 "--compaction-cohesion", "0.5", "-q", "-o", str(out)])  # fmt: skip
    assert code == 0
    last = list(iter_frames(out))[-1]
    # the preparation's law is kept in the shear (cohesion 0 there): tensile contacts, none below -f_c
    assert last.metadata["cohesion_number"] == 0.0 and (last.contacts.f_n < 0).any()
    out = tmp_path / "cell"
    code = main(["simulate", "shear", "--n", "30", "--strain", "0.004", "--every", "20", "--inertial", "1e-2",
                 "--cohesion", "1", "-q", "-o", str(out)])  # fmt: skip
    assert code == 0
    frames = list(iter_frames(out))
    assert frames[-1].metadata["cohesion_number"] == 1.0 and frames[-1].cell.periodic == (True, True)
    assert any((fr.contacts.f_n < 0).any() for fr in frames)


@pytest.mark.parametrize("breakable", [False, True])
def test_a_broken_bond_stays_broken_with_the_breakable_law(breakable):
    """Two touching disks: pulled apart beyond the range, pushed back into contact, then pulled gently.

    The reversible law (IQS_WET_DS_CLB) holds the re-made contact; the breakable one (xQS_WET_DS_CLB) does not.
    """
    sim = ContactDynamics(
        [[0.0, 0.0], [1.0, 0.0]], [0.5, 0.5], dt=1e-2, cohesion=1.0, cohesion_range=1e-3,
        cohesion_breakable=breakable, lock_rotation=True, tol=1e-10, max_iter=1000,
    )  # fmt: skip
    sim.run(2)
    assert sim.cohesive and (sim.bonds is not None) == breakable
    assert frame_from_state(sim).metadata["n_cohesive"] == 1
    sim.v[1, 0] = 5.0  # far more than the adhesion can stop in a step
    sim.run(5)
    assert sim.x[1, 0] - sim.x[0, 0] > 1.0 + 0.1  # separated beyond the range (and the alert distance)
    sim.v[:] = 0.0
    sim.v[1, 0] = -5.0
    sim.run(10)  # the inelastic impact closes the contact
    assert sim.gap.min() <= 1e-3 and abs(sim.v[1, 0] - sim.v[0, 0]) < 1e-9
    sim.v[:] = 0.0
    # a gentle pull: reduced mass * relative speed well below f_c h
    m = sim.m[0]
    sim.v[1, 0] += 0.2 * sim.dt * 1.0 / m
    sim.run(5)
    rel = sim.v[1, 0] - sim.v[0, 0]
    if breakable:
        assert sim.bonds.size == 0 and rel > 0 and frame_from_state(sim).metadata["n_cohesive"] == 0
    else:
        assert abs(rel) < 1e-9


def _cell_pair(x1, gap_axis, fc, rel_speed, side=6.0):
    """Two unit disks along ``gap_axis``, particle 2 receding at ``rel_speed``, in a periodic box.

    They start overlapping by what the step's first half opens (``h (1 - theta) u``, theta = 1/2) and 1e-9 more,
    so that the intermediate configuration touches (the IQS offset is 0).
    """
    from granfabric.nscd.cell import Cell

    x = np.array([x1, x1], dtype=float)
    x[1, gap_axis] += 2.0 - 0.5e-2 * rel_speed - 1e-9
    v = np.zeros((2, 2))
    v[1, gap_axis] = rel_speed
    cell = Cell.box(np.array([side, side]))
    x = cell.wrap(x)
    sim = ContactDynamics(
        x, np.ones(2), dt=1e-2, velocity=v, cell=cell, cohesion=fc, cohesion_range=RANGE, tol=1e-12, max_iter=1000
    )
    sim.step()
    assert sim.c1.size == 1
    return float(sim.P[0] @ sim.normal[0]), sim


@pytest.mark.parametrize("axis", [0, 1])
@pytest.mark.parametrize("frac", [0.5, 2.0])
def test_adhesion_holds_a_receding_pair_across_a_periodic_boundary(axis, frac):
    """Cohesion in a periodic cell: a receding pair is pulled back as the same pair inside the cell.

    Particle 2 recedes at u from particle 1 (equal masses m): stopping the separation takes the impulse
    m u / 2; it is taken in tension when m u / 2 <= h f_c (the pair then moves together), otherwise the
    contact pulls h f_c and the pair separates at u - 2 h f_c / m.
    """
    m = ContactDynamics(np.zeros((1, 2)), [1.0], dt=1.0).m[0]
    h, u = 1e-2, 0.3
    fc = frac * m * u / 2 / h
    inside, _ = _cell_pair(np.array([2.0, 2.0]), axis, fc, u)
    x1 = np.array([2.0, 2.0])
    x1[axis] = 5.0  # particle 2 at 7 wraps to 1: the contact goes through the image
    across, sim = _cell_pair(x1, axis, fc, u)
    assert sim._shift[0].any()
    expected = -min(m * u / 2, h * fc)
    assert inside == pytest.approx(expected, rel=1e-10)
    assert across == pytest.approx(inside, rel=1e-12)
    sep = sim.v[1, axis] - sim.v[0, axis]
    assert sep == pytest.approx(max(0.0, u - 2 * h * fc / m), abs=1e-10)


def test_cohesion_is_accepted_with_every_solver_and_cell():
    from granfabric.nscd.cell import Cell

    x = np.array([[1.0, 1.0], [3.0, 1.0]])
    r = np.ones(2)
    assert ContactDynamics(x, r, dt=0.01, solver="apgd", cohesion=0.1).cohesive
    assert ContactDynamics(x, r, dt=0.01, cell=Cell.box(np.array([6.0, 6.0])), cohesion=0.1).cohesive
    sim = ContactDynamics(x, r, dt=0.01, cell=Cell.box(np.array([6.0, 6.0])))
    sim.set_cohesion(0.2)
    assert sim.cohesive
