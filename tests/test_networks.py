"""Force networks: exact answers on hand-built networks and property tests."""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from granfabric.contacts import ContactSet, Frame, Particles
from granfabric.errors import ContactDataError, InsufficientDataError, MissingFieldError
from granfabric.fabric import anisotropies
from granfabric.networks import (
    coordination,
    force_pdf,
    mean_normal_force,
    remove_rattlers,
    sliding,
    subnetwork_mask,
    weak_strong,
    xi_curve,
)
from granfabric.stress import invariants, love_weber_stress, stress_split
from granfabric.testing import harmonic_contacts_2d, harmonic_contacts_3d


# ---------------------------------------------------------------- fixtures
def square_lattice(n=4, f_h=1.0, f_v=3.0, f_t=0.0):
    """Periodic n x n square lattice of unit disks (spacing 1), loaded vertically.

    Every horizontal contact carries f_h, every vertical one f_v; the weak
    network (f_n < <f_n> = (f_h + f_v)/2) is exactly the horizontal contacts.
    """
    ids = np.arange(n * n).reshape(n, n)  # ids[row, col]
    right = np.roll(ids, -1, axis=1)
    up = np.roll(ids, -1, axis=0)
    id1 = np.concatenate([ids.ravel(), ids.ravel()])
    id2 = np.concatenate([right.ravel(), up.ravel()])
    m = n * n
    nrm = np.concatenate([np.tile([1.0, 0.0], (m, 1)), np.tile([0.0, 1.0], (m, 1))])
    tan = np.column_stack([-nrm[:, 1], nrm[:, 0]])
    fn = np.concatenate([np.full(m, f_h), np.full(m, f_v)])
    force = fn[:, None] * nrm + f_t * tan
    return ContactSet(id1, id2, nrm, nrm, force, volume=float(m))


def triangle(f=1.0):
    """Three touching disks of radius 1 at the corners of an equilateral triangle."""
    ang = np.array([0.0, np.pi / 3, 2 * np.pi / 3])
    n = np.column_stack([np.cos(ang), np.sin(ang)])
    # pairs (0->1) at 0 deg, (0->2) at 60 deg, (1->2) at 120 deg
    # normal forces given as such, so that they are exactly equal (f . n would round)
    return ContactSet([0, 0, 1], [1, 2, 2], 2 * n, n, normal_force=np.full(3, f), volume=10.0)


def from_arrays(id1, id2, normal, fn, ft=None, volume=1.0):
    normal = np.asarray(normal, float)
    fn = np.asarray(fn, float)
    if normal.shape[1] == 2:
        tan = np.column_stack([-normal[:, 1], normal[:, 0]])
    else:
        tan = np.zeros_like(normal)
    force = fn[:, None] * normal + (0 if ft is None else np.asarray(ft, float)[:, None] * tan)
    return ContactSet(id1, id2, normal, normal, force, volume=volume)


# ---------------------------------------------------------------- exact answers
def test_square_lattice_weak_strong_exact():
    c = square_lattice()
    ws = weak_strong(c)
    assert mean_normal_force(c) == 2.0
    assert (ws.n_weak, ws.n_strong) == (16, 16)
    assert ws.weak_fraction == 0.5
    # sigma = diag(f_h, f_v) = diag(1, 3): p = 2; weak: diag(1, 0)
    assert ws.p == pytest.approx(2.0)
    assert ws.p_weak == pytest.approx(0.5)
    assert ws.weak_p_share == pytest.approx(0.25)
    assert ws.q_weak_over_p == pytest.approx(-0.25)  # along the major (vertical) direction
    assert ws.q_strong_over_p == pytest.approx(0.75)
    np.testing.assert_allclose(ws.sigma_weak, [[1, 0], [0, 0]], atol=1e-14)
    np.testing.assert_allclose(ws.sigma_weak + ws.sigma_strong, love_weber_stress(c), atol=1e-14)
    np.testing.assert_allclose(ws.weak_deviator_over_p, [[0.25, 0], [0, -0.25]], atol=1e-14)
    # single-direction networks: a = 2 (all contacts along one axis), signed
    assert ws.weak["a"] == pytest.approx(-2.0)
    assert ws.strong["a"] == pytest.approx(2.0)
    assert ws.weak["a_abs"] == pytest.approx(2.0)
    assert ws.weak["theta_b"] == pytest.approx(0.0, abs=1e-12)
    assert ws.strong["theta_b"] == pytest.approx(np.pi / 2)
    assert ws.weak_angle_to_stress == pytest.approx(np.pi / 2)
    assert ws.strong_angle_to_stress == pytest.approx(0.0, abs=1e-7)
    d = ws.to_dict()
    for key in ("weak_fraction", "weak_p_share", "p_weak", "q_weak_over_p"):
        assert key in d


def test_square_lattice_xi_curve_steps():
    c = square_lattice()
    cur = xi_curve(c, [0.0, 0.5, 0.50001, 1.0, 1.5, 1.6, np.inf])
    np.testing.assert_allclose(cur.fraction, [0, 0, 0.5, 0.5, 0.5, 1, 1])
    np.testing.assert_allclose(cur.q_over_p, [0, 0, -0.25, -0.25, -0.25, 0.5, 0.5], atol=1e-14)
    np.testing.assert_allclose(cur.p_over_p, [0, 0, 0.25, 0.25, 0.25, 1, 1], atol=1e-14)
    assert list(cur.defined) == [False, False, True, True, True, True, True]
    assert cur.a[0] == 0.0 and cur.a[2] == pytest.approx(-2.0)
    assert cur.q_total_over_p == pytest.approx(0.5)
    d = cur.to_dict()
    assert {"xi", "q_over_p", "a", "a_n", "a_t", "fraction"} <= set(d)
    assert len({len(d[k]) for k in ("xi", "q_over_p", "a", "a_n", "a_t", "fraction")}) == 1


def test_xi_grid_order_and_default_grid():
    c = square_lattice()
    a = xi_curve(c, [1.6, 0.0, 1.0])
    np.testing.assert_array_equal(a.xi, [1.6, 0.0, 1.0])
    np.testing.assert_allclose(a.fraction, [1, 0, 0.5])
    full = xi_curve(c)
    assert full.xi.size == 201 and full.xi[0] == 0
    assert full.fraction[-1] == 1.0
    np.testing.assert_allclose(full.sigma[-1], love_weber_stress(c), atol=1e-14)
    df = full.to_dataframe()
    assert len(df) == 201 and "q_over_p" in df


def test_tangential_share_on_lattice():
    # tangential forces on horizontal contacts only add a shear stress sigma_xy
    c = square_lattice(f_t=0.2)
    cur = xi_curve(c, [np.inf])
    sp = stress_split(c)
    assert cur.q_t_over_q[0] == pytest.approx(sp.q_t_over_q)
    assert cur.q_n_over_p[0] + cur.q_t_over_p[0] == pytest.approx(cur.q_over_p[0])


def test_triangle_all_equal_forces():
    c = triangle()
    ws = weak_strong(c)
    assert ws.n_weak == 0 and ws.n_strong == 3
    assert ws.weak["defined"] is False and ws.weak["a"] == 0.0
    assert ws.weak_p_share == 0.0
    # isotropic: sum n n = 3/2 I, sigma = 2 * 3/2 / V I
    assert ws.p == pytest.approx(0.3)
    assert ws.q_strong_over_p == pytest.approx(0.0, abs=1e-14)
    z = coordination(c)
    assert (z.z, z.z_nonrattler, z.n_rattlers) == (2.0, 2.0, 0)
    assert z.particles_known is False and "invisible" in z.unseen
    z3 = coordination(c, min_contacts=3)
    assert z3.n_rattlers == 3 and z3.z_nonrattler == 0.0 and z3.n_backbone == 0 and z3.iterations == 1
    assert coordination(c, frictionless=True).min_contacts == 3


# ---------------------------------------------------------------- coordination
def test_rattler_chain_iterative_and_isolated_particles():
    # triangle 0-1-2 plus a dangling chain 2-3-4, and particle 9 with no contact at all
    n = np.tile([1.0, 0.0], (5, 1))
    c = from_arrays([0, 0, 1, 2, 3], [1, 2, 2, 3, 4], n, np.ones(5))
    parts = Particles(ids=[0, 1, 2, 3, 4, 9], position=np.zeros((6, 2)))
    z = coordination(c, parts)
    assert z.particles_known and z.unseen is None
    assert z.n_particles == 6 and z.n_isolated == 1
    np.testing.assert_array_equal(z.rattler_ids, [3, 4, 9])
    np.testing.assert_array_equal(z.backbone_ids, [0, 1, 2])
    assert z.iterations == 2  # 4 and 9 first, then 3
    assert z.z == pytest.approx(10 / 6)
    assert z.z_nonrattler == pytest.approx(2.0)
    assert z.rattler_fraction == pytest.approx(0.5)
    assert z.n_clusters == 1
    np.testing.assert_array_equal(z.k, [0, 1, 2, 3])
    np.testing.assert_allclose(z.pk, [1 / 6, 1 / 6, 3 / 6, 1 / 6])
    # the same through a Frame
    assert coordination(Frame(c, particles=parts)).n_rattlers == 3


def test_zero_force_contacts_are_explicit():
    n = np.tile([1.0, 0.0], (4, 1))
    c = from_arrays([0, 0, 1, 1], [1, 2, 2, 3], n, [1.0, 1.0, 1.0, 0.0])
    z = coordination(c)
    assert z.n_zero_force == 1 and z.n_force_bearing == 3
    assert z.z_geometric == pytest.approx(2.0)
    assert z.z == pytest.approx(1.5)
    np.testing.assert_array_equal(z.rattler_ids, [3])  # its only contact carries no force
    zt = coordination(c, force_tol=1.5)
    assert zt.n_force_bearing == 0 and zt.n_rattlers == 4


def test_coordination_errors():
    n = np.tile([1.0, 0.0], (2, 1))
    c = from_arrays([0, 1], [1, 7], n, [1.0, 1.0])
    with pytest.raises(ContactDataError, match="id2 = 7 is not among the 2 particles"):
        coordination(c, Particles(ids=[0, 1], position=np.zeros((2, 2))))
    with pytest.raises(InsufficientDataError, match="no particles"):
        coordination(ContactSet.empty(2))
    loop = ContactSet([3], [3], [[1.0, 0]], [[1.0, 0]], [[1.0, 0]], check_orientation=True)
    with pytest.raises(ContactDataError, match="joins particle 3 to itself"):
        coordination(loop)


@st.composite
def random_graphs(draw):
    n_nodes = draw(st.integers(2, 40))
    m = draw(st.integers(0, 80))
    i1 = np.array(draw(st.lists(st.integers(0, n_nodes - 1), min_size=m, max_size=m)), dtype=np.int64)
    off = np.array(draw(st.lists(st.integers(1, n_nodes - 1), min_size=m, max_size=m)), dtype=np.int64)
    i2 = (i1 + off) % n_nodes
    k = draw(st.integers(1, 4))
    seed = draw(st.integers(0, 2**31))
    return n_nodes, i1, i2, k, seed


@settings(max_examples=60, deadline=None)
@given(random_graphs())
def test_property_rattler_rule_idempotent_and_order_free(g):
    n_nodes, i1, i2, k, seed = g
    alive, deg, _ = remove_rattlers(i1, i2, n_nodes, k)
    # every survivor has >= k contacts among survivors
    keep = alive[i1] & alive[i2]
    d2 = np.bincount(i1[keep], minlength=n_nodes) + np.bincount(i2[keep], minlength=n_nodes)
    assert np.all(d2[alive] >= k)
    np.testing.assert_array_equal(deg[alive], d2[alive])
    # idempotent
    alive2, _, _ = remove_rattlers(i1[keep], i2[keep], n_nodes, k)
    np.testing.assert_array_equal(alive2, alive)  # same core: nobody else is removed
    # independent of particle labels and contact order
    rng = np.random.default_rng(seed)
    perm = rng.permutation(n_nodes)
    corder = rng.permutation(i1.size)
    alive3, _, _ = remove_rattlers(perm[i1][corder], perm[i2][corder], n_nodes, k)
    np.testing.assert_array_equal(alive3[perm], alive)


# ---------------------------------------------------------------- property tests
@st.composite
def contact_sets(draw):
    dim = draw(st.sampled_from([2, 3]))
    seed = draw(st.integers(0, 2**31))
    n = draw(st.integers(5, 300))
    a = draw(st.floats(0.0, 0.6))
    an = draw(st.floats(-0.4, 0.6))
    at = draw(st.floats(-0.3, 0.3))
    rng = np.random.default_rng(seed)
    if dim == 2:
        c = harmonic_contacts_2d(a, an, at, theta_b=draw(st.floats(0, np.pi)), n=n, rng=rng)
    else:
        c = harmonic_contacts_3d(a * 0.8, an * 0.8, at, n=n, rng=rng, axis=rng.standard_normal(3) + 0.1)
    xs = draw(st.lists(st.floats(0.0, 4.0), min_size=1, max_size=8))
    return c, np.array(xs), seed


def _direct(c, x, m_frame):
    sub = c.subset(c.f_n < x * c.f_n.mean())
    sig = love_weber_stress(sub, volume=c.volume) if len(sub) else np.zeros((c.dim, c.dim))
    return sub, sig


@settings(max_examples=40, deadline=None)
@given(contact_sets())
def test_property_one_pass_equals_direct_recomputation(data):
    c, xs, _ = data
    cur = xi_curve(c, xs)
    total = love_weber_stress(c)
    inv = invariants(total)
    vecs = inv.principal_directions
    k = 2 if c.dim == 2 else 3
    for j, x in enumerate(xs):
        sub, sig = _direct(c, x, vecs)
        s = 0.5 * (sig + sig.T)
        q = (vecs[:, 0] @ s @ vecs[:, 0] - vecs[:, -1] @ s @ vecs[:, -1]) / k
        assert cur.fraction[j] == len(sub) / len(c)
        np.testing.assert_allclose(cur.sigma[j], sig, atol=1e-9 * np.abs(total).max())
        assert cur.q_over_p[j] == pytest.approx(q / inv.p, abs=1e-9)
        if cur.defined[j] and len(sub) >= 1 and sub.f_n.sum() > 0:
            an = anisotropies(sub, direction=vecs[:, 0])
            assert cur.a[j] == pytest.approx(an.a_signed, abs=1e-7)
            assert cur.a_n[j] == pytest.approx(an.a_n_signed, rel=1e-6, abs=1e-6)
            assert cur.a_t[j] == pytest.approx(an.a_t_signed, rel=1e-6, abs=1e-6)


@settings(max_examples=40, deadline=None)
@given(contact_sets())
def test_property_monotone_additive_and_full_at_infinity(data):
    c, xs, _ = data
    grid = np.concatenate([np.sort(xs), [np.inf]])
    cur = xi_curve(c, grid)
    assert np.all(np.diff(cur.fraction) >= 0)
    assert np.all(np.diff(cur.n_contacts) >= 0)
    # S(xi) nested: masks are monotone
    masks = [subnetwork_mask(c, x) for x in grid]
    for m0, m1 in itertools.pairwise(masks):
        assert np.all(m1 | ~m0)
    total = love_weber_stress(c)
    np.testing.assert_allclose(cur.sigma[-1], total, atol=1e-12 * np.abs(total).max())
    assert cur.q_over_p[-1] == pytest.approx(invariants(total).q_over_p, abs=1e-10)
    # partial stresses add up: sigma(x2) - sigma(x1) is the stress of x1 <= f/<f> < x2
    r = c.f_n / c.f_n.mean()
    for j in range(len(grid) - 1):
        band = (r >= grid[j]) & (r < grid[j + 1])
        s = love_weber_stress(c.subset(band)) if band.any() else np.zeros((c.dim, c.dim))
        np.testing.assert_allclose(cur.sigma[j + 1] - cur.sigma[j], s, atol=1e-9 * np.abs(total).max())
    ws = weak_strong(c)
    np.testing.assert_allclose(ws.sigma_weak + ws.sigma_strong, total, atol=1e-12 * np.abs(total).max())
    assert ws.weak_fraction == pytest.approx(np.mean(r < 1))


# ---------------------------------------------------------------- PDFs
def test_force_pdf_exponential_and_uniform_fits():
    rng = np.random.default_rng(3)
    n = 40000
    # weak part uniform on (0, 1), strong part 1 + Exp(rate 2): mean = 0.5 * 0.5 + 0.5 * 1.5 = 1
    fn = np.where(rng.uniform(size=n) < 0.5, rng.uniform(0, 1, n), 1 + rng.exponential(0.5, n))
    nrm = np.tile([1.0, 0.0], (n, 1))
    c = ContactSet(np.zeros(n, int), np.ones(n, int), nrm, nrm, normal_force=fn)
    pdf = force_pdf(c, normalise=False)
    assert pdf.weak_exponent == pytest.approx(0.0, abs=0.05)
    assert pdf.strong_decay == pytest.approx(2.0, rel=0.05)
    assert pdf.weak_uniform_density == pytest.approx(0.5, abs=0.01)
    assert np.sum(pdf.density * np.diff(pdf.edges)) == pytest.approx(1.0)
    assert pdf.counts.sum() == n
    log = force_pdf(c, scale="log", bins=30)
    assert log.n_excluded == 0
    assert np.all(np.diff(np.log(log.edges)) == pytest.approx(np.log(log.edges[1] / log.edges[0])))
    df = log.to_dataframe()
    assert list(df.columns) == ["left", "right", "centre", "count", "density"]
    assert df.attrs["strong_decay"] == log.strong_decay
    assert force_pdf(c).moments["mean"] == pytest.approx(1.0)


def test_force_pdf_zero_forces_reported_in_log_bins():
    nrm = np.tile([1.0, 0.0], (4, 1))
    c = ContactSet([0, 0, 0, 0], [1, 2, 3, 4], nrm, nrm, normal_force=[0.0, 1.0, 2.0, 3.0])
    log = force_pdf(c, scale="log", bins=3)
    assert log.n_excluded == 1 and log.counts.sum() == 3
    lin = force_pdf(c, bins=3)
    assert lin.n_excluded == 0 and lin.moments["fraction_below_mean"] == 0.5
    with pytest.raises(MissingFieldError, match="tangential"):
        force_pdf(c, component="tangential")
    with pytest.raises(ValueError, match="scale must be"):
        force_pdf(c, scale="sqrt")


def test_force_pdf_tangential():
    c = harmonic_contacts_2d(0.2, 0.3, 0.2, n=500, rng=np.random.default_rng(0))
    pdf = force_pdf(c, component="tangential")
    assert pdf.moments["mean"] == pytest.approx(1.0)
    assert pdf.norm == pytest.approx(np.abs(c.f_t).mean())


# ---------------------------------------------------------------- sliding
def test_sliding_exact():
    n = np.tile([1.0, 0.0], (5, 1))
    # f_n, f_t with mu_s = 0.5: contacts 0 and 3 slide (|f_t| = 0.5 f_n), 4 carries no force
    c = from_arrays(np.arange(5), np.arange(5) + 10, n, [0.5, 1.0, 3.0, 0.8, 0.0], [0.25, 0.1, -1.0, -0.4, 0.0])
    s = sliding(c, mu_s=0.5)
    np.testing.assert_array_equal(s.mask, [True, False, False, True, False])
    assert (s.n_sliding, s.n_force_bearing, s.n_zero_force) == (2, 4, 1)
    assert s.fraction == pytest.approx(0.4)
    assert s.fraction_of_force_bearing == pytest.approx(0.5)
    # <f_n> = 1.06: weak = 0, 1, 3, 4; both sliders are weak
    assert s.weak_share == 1.0
    assert s.weak_sliding_fraction == pytest.approx(0.5)
    assert s.strong_sliding_fraction == 0.0
    np.testing.assert_allclose(s.mobilisation, [1.0, 0.2, 2 / 3, 1.0])
    # a contact just below the limit counts within the tolerance
    c2 = from_arrays([0], [1], n[:1], [1.0], [0.5 * (1 - 1e-9)])
    assert sliding(c2, mu_s=0.5).n_sliding == 1
    assert sliding(c2, mu_s=0.5, tol=0.0).n_sliding == 0
    # mu_s from the frame's metadata
    assert sliding(Frame(c, metadata={"mu_s": 0.5})).n_sliding == 2


def test_sliding_errors():
    c = square_lattice()
    with pytest.raises(MissingFieldError, match="mu_s"):
        sliding(c)
    with pytest.raises(InsufficientDataError, match="frictionless"):
        sliding(c, mu_s=0.0)
    with pytest.raises(InsufficientDataError, match="empty"):
        sliding(ContactSet.empty(2), mu_s=0.3)


# ---------------------------------------------------------------- degenerate input
def test_degenerate_inputs_raise():
    with pytest.raises(InsufficientDataError, match="contact set is empty"):
        xi_curve(ContactSet.empty(2, volume=1.0))
    with pytest.raises(InsufficientDataError, match="contact set is empty"):
        force_pdf(ContactSet.empty(3))
    with pytest.raises(InsufficientDataError, match="mean normal force"):
        weak_strong(triangle(f=-1.0))
    zero = triangle(f=0.0)
    with pytest.raises(InsufficientDataError, match="mean normal force is 0"):
        xi_curve(zero)
    with pytest.raises(ValueError, match="method must be"):
        xi_curve(triangle(), method="cubic")
    with pytest.raises(ValueError, match="mean_over"):
        xi_curve(triangle(), mean_over="some")
    with pytest.raises(ValueError, match="NaN threshold"):
        xi_curve(triangle(), [np.nan])


def test_normal_forces_only():
    c = square_lattice()
    nf = ContactSet(c.id1, c.id2, c.branch, c.normal, normal_force=c.f_n, volume=c.volume)
    cur = xi_curve(nf, [1.0, np.inf])
    assert cur.a_t is None and cur.q_t_over_p is None
    np.testing.assert_allclose(cur.q_over_p, [-0.25, 0.5])
    assert cur.to_dict()["a_t"] is None


def test_no_volume_gives_ratios_only():
    c = square_lattice()
    cur = xi_curve(c.with_volume(1.0), [np.inf])
    nov = ContactSet(c.id1, c.id2, c.branch, c.normal, c.force)
    cv = xi_curve(nov, [1.0, np.inf])
    assert cv.sigma is None and cv.p is None
    assert cv.q_over_p[-1] == pytest.approx(cur.q_over_p[0])
    ws = weak_strong(nov)
    assert ws.p_weak is None and ws.weak_p_share == pytest.approx(0.25)


def test_mean_over_force_bearing():
    n = np.tile([1.0, 0.0], (4, 1))
    c = from_arrays([0, 0, 1, 1], [1, 2, 2, 3], n, [1.0, 2.0, 3.0, 0.0])
    assert mean_normal_force(c) == 1.5
    assert mean_normal_force(c, mean_over="force-bearing") == 2.0
    assert weak_strong(c, mean_over="force-bearing").n_weak == 2
    assert weak_strong(c).n_weak == 2
    assert xi_curve(c, [1.0], mean_over="force-bearing").mean_over == "force-bearing"


@settings(max_examples=30, deadline=None)
@given(contact_sets(), st.integers(3, 60))
def test_property_default_uniform_grid_binning_equals_binary_search(data, num):
    c, _, _ = data
    auto = xi_curve(c, num=num)
    given_grid = xi_curve(c, np.array(auto.xi))  # explicit grid: binary search path
    np.testing.assert_array_equal(auto.n_contacts, given_grid.n_contacts)
    np.testing.assert_allclose(auto.q_over_p, given_grid.q_over_p, atol=1e-12)
    # the grid points themselves: f_n exactly at a threshold is not in S (strict inequality)
    r = c.f_n / c.f_n.mean()
    np.testing.assert_array_equal(auto.n_contacts, [(r < x).sum() for x in auto.xi])


def test_log_pdf_ignores_round_off_forces_loudly():
    """Solver round-off (1e-300) must not stretch the log bins into an overflow; such forces are counted as excluded."""
    from granfabric.networks import force_pdf

    rng = np.random.default_rng(4)
    n = 500
    nrm = rng.standard_normal((n, 2))
    nrm /= np.linalg.norm(nrm, axis=1)[:, None]
    fn = rng.exponential(1.0, n)
    fn[:3] = 1e-300
    cs = ContactSet(np.arange(n), np.arange(n) + n, nrm, nrm, fn[:, None] * nrm, volume=1.0)
    pdf = force_pdf(cs, scale="log")
    assert pdf.n_excluded == 3
    assert np.isfinite(pdf.density).all()
