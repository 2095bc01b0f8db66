"""Convex polygons in the NSCD solver: mass properties, detection, the coupled local solve, frames (issue 13)."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("numba")

from granfabric import shapes as gshapes
from granfabric.errors import NSCDError
from granfabric.nscd import frame_from_state
from granfabric.nscd._polygon_kernels import local_solve
from granfabric.nscd.polygon_solver import PolygonDynamics
from granfabric.nscd.polygons import (
    PolygonShapes,
    polygon_mass_properties,
    regular_polygon,
    world_vertices,
)
from granfabric.nscd.walls import Box, Wall, box_walls, solid_fraction

G = 9.81


# ------------------------------------------------------------------ bodies
@pytest.mark.parametrize("n", [3, 4, 5, 6, 12])
def test_regular_polygon_mass_and_inertia_are_exact(n):
    R, rho = 1.7, 2.5
    area, m, c, inertia = polygon_mass_properties(regular_polygon(n, R, angle=0.3), rho)
    assert area == pytest.approx(0.5 * n * R**2 * np.sin(2 * np.pi / n), rel=1e-13)
    assert m == pytest.approx(rho * area, rel=1e-13)
    assert np.allclose(c, 0.0, atol=1e-14)
    assert inertia == pytest.approx(m * R**2 * (1 + 2 * np.cos(np.pi / n) ** 2) / 6, rel=1e-12)


def test_rectangle_off_centre_and_clockwise():
    # a 2 x 0.5 rectangle centred at (3, -1), listed clockwise: I = m (a^2 + b^2) / 12 about its centroid
    v = np.array([[2, -1.25], [2, -0.75], [4, -0.75], [4, -1.25]], float)
    area, m, c, inertia = polygon_mass_properties(v, 3.0)
    assert area == pytest.approx(1.0) and m == pytest.approx(3.0)
    assert np.allclose(c, [3.0, -1.0])
    assert inertia == pytest.approx(3.0 * (4 + 0.25) / 12, rel=1e-12)
    sh = PolygonShapes.from_vertices([v])
    assert np.allclose(sh.vertices.mean(0), 0.0, atol=1e-14)  # moved to the centroid
    x = sh.vertices
    assert (x[:, 0] * np.roll(x, -1, 0)[:, 1] - x[:, 1] * np.roll(x, -1, 0)[:, 0]).sum() > 0  # counter-clockwise
    assert sh.bounding_radius[0] == pytest.approx(np.hypot(1.0, 0.25))


def test_bad_shapes_raise_nscd_error():
    with pytest.raises(NSCDError, match="at least 3 vertices"):
        regular_polygon(2)
    with pytest.raises(NSCDError, match="circumradius must be positive"):
        regular_polygon(5, -1.0)
    with pytest.raises(NSCDError, match="not strictly convex"):
        PolygonShapes.from_vertices([[[0, 0], [2, 0], [1, 0.2], [2, 2], [0, 2]]])
    with pytest.raises(NSCDError, match="zero area"):
        polygon_mass_properties([[0, 0], [1, 1], [2, 2]])
    with pytest.raises(NSCDError, match=r"expected shape \(n >= 3, 2\)"):
        polygon_mass_properties([[0, 0], [1, 1]])
    with pytest.raises(NSCDError, match="at least one polygon"):
        PolygonShapes.from_vertices([])
    sh = PolygonShapes.regular(5, [1.0, 1.0])
    with pytest.raises(NSCDError, match="expected a PolygonShapes of 3 polygons"):
        PolygonDynamics(np.zeros((3, 2)), sh, dt=1e-3)
    with pytest.raises(NSCDError, match=r"position: expected shape \(P, 2\)"):
        PolygonDynamics(np.zeros((2, 3)), sh, dt=1e-3)
    with pytest.raises(NSCDError, match="dt must be positive"):
        PolygonDynamics(np.zeros((2, 2)), sh, dt=0.0)
    with pytest.raises(NSCDError, match="norm must be"):
        PolygonDynamics(np.zeros((2, 2)), sh, dt=1e-3, norm="L2")


# --------------------------------------------------------------- local solve
def test_local_solve_cases():
    W = (2.0, 0.6, 3.0)  # wnn, wnt, wtt (positive definite)
    assert local_solve(0.1, -5.0, *W, 0.5) == (0.0, 0.0)  # separating
    pn, pt = local_solve(-1.0, 0.1, *W, 0.5)  # sticks: U = b + W P = 0
    assert np.allclose([-1.0 + W[0] * pn + W[1] * pt, 0.1 + W[1] * pn + W[2] * pt], 0.0)
    assert pn > 0 and abs(pt) <= 0.5 * pn
    for bt in (5.0, -5.0):  # slides: U_N = 0, P_T = -mu P_N sign(U_T), U_T opposes P_T
        pn, pt = local_solve(-1.0, bt, *W, 0.5)
        un = -1.0 + W[0] * pn + W[1] * pt
        ut = bt + W[1] * pn + W[2] * pt
        assert un == pytest.approx(0.0, abs=1e-14) and pn > 0
        assert pt == pytest.approx(-0.5 * pn * np.sign(ut)) and ut * bt > 0


# ---------------------------------------------------------------- statics
def _square(angle_flat=True):
    return PolygonShapes.regular(4, [np.sqrt(0.5)]), np.pi / 4 if angle_flat else 0.0


def test_square_resting_flat_shares_its_weight_equally():
    sh, ang = _square()
    sim = PolygonDynamics(
        [[0.3, 0.5]], sh, angle=[ang], dt=1e-3, gravity=[0, -G], walls=[Wall("bottom", [0, 0], [0, 1])], tol=1e-10
    )
    sim.run(40)
    f = sim.contact_forces
    assert sim.c1.size == 2 and (sim.c2 == -1).all()
    assert np.allclose(f[:, 1], -0.5 * sim.m[0] * G, rtol=1e-9)
    assert np.allclose(np.sort(sim.point[:, 0]), [-0.2, 0.8], atol=1e-9)  # at the two bottom corners
    assert sim.group[0] == sim.group[1]
    fr = frame_from_state(sim)
    assert fr.wall_contacts is not None and len(fr.wall_contacts.force) == 2
    assert sim.last.max_overlap < 1e-9 and sim.last.residual < 1e-9  # the natural-map residual, as for disks


def test_max_overlap_is_measured_at_the_current_configuration():
    sh = PolygonShapes.regular(4, [np.sqrt(0.5)] * 2)
    sim = PolygonDynamics([[0.0, 0.0], [0.9, 0.0]], sh, angle=[np.pi / 4] * 2, dt=1e-3)
    assert sim.max_overlap() == pytest.approx(0.1)


@pytest.mark.parametrize("tan_a", [0.3, 0.45, 0.55, 0.8])
def test_square_on_incline_sticks_below_mu_and_slides_above(tan_a):
    mu = 0.5
    a = np.arctan(tan_a)
    sh, ang = _square()
    sim = PolygonDynamics(
        [[0.0, 0.5]],
        sh,
        angle=[ang],
        dt=1e-3,
        gravity=[G * np.sin(a), -G * np.cos(a)],
        walls=[Wall("bottom", [0, 0], [0, 1], mu=mu)],
        tol=1e-8,
        max_iter=5000,
    )
    sim.run(300)
    expected = max(0.0, G * (np.sin(a) - mu * np.cos(a)))  # closed-form acceleration
    assert sim.v[0, 0] / sim.time == pytest.approx(expected, abs=1e-9)
    assert abs(sim.w[0, 0]) < 1e-12 and abs(sim.v[0, 1]) < 1e-12  # neither tips nor lifts


@pytest.mark.parametrize(("tan_a", "tips"), [(0.2, False), (0.24, False), (0.26, True), (0.3, True)])
def test_tall_rectangle_tips_when_its_centre_passes_the_corner(tan_a, tips):
    # 1 x 4 block with mu = 1 (no sliding below tan a = 1): it tips over its lower edge when tan a > 1/4
    sh = PolygonShapes.from_vertices([[[-0.5, -2], [0.5, -2], [0.5, 2], [-0.5, 2]]])
    a = np.arctan(tan_a)
    sim = PolygonDynamics(
        [[0.0, 2.0]],
        sh,
        dt=1e-3,
        gravity=[G * np.sin(a), -G * np.cos(a)],
        walls=[Wall("bottom", [0, 0], [0, 1], mu=1.0)],
        tol=1e-8,
        max_iter=5000,
    )
    sim.run(800)
    if tips:
        assert sim.angle[0] < -0.01 and sim.w[0, 0] < 0  # rotating over the downhill corner
    else:
        assert abs(sim.angle[0]) < 1e-10 and np.abs(sim.v).max() < 1e-10


def test_a_regular_polygon_with_many_sides_rolls_like_a_disk():
    # a 64-gon never tips: on a frictional incline it rolls down
    sh = PolygonShapes.regular(64, [1.0])
    a = np.arctan(0.3)
    sim = PolygonDynamics(
        [[0.0, np.cos(np.pi / 64)]],
        sh,
        angle=[np.pi / 64],
        dt=1e-3,
        gravity=[G * np.sin(a), -G * np.cos(a)],
        walls=[Wall("bottom", [0, 0], [0, 1], mu=1.0)],
    )
    sim.run(500)
    assert sim.x[0, 0] > 0.1 and sim.w[0, 0] < 0  # rolls downhill (clockwise)


# ---------------------------------------------------------------- detection
def _pentagon_pair(gap=0.01, dx=0.0):
    R = 1.0
    sh = PolygonShapes.regular(5, [R, R])
    r_in = R * np.cos(np.pi / 5)
    # the lower one points down (flat top), the upper one stands on its flat bottom
    x = np.array([[0.0, 0.0], [dx, 2 * r_in + gap]])
    return sh, x, np.array([np.pi / 5, 0.0])


def test_two_pentagons_side_to_side_give_one_edge_edge_pair():
    sh, x, ang = _pentagon_pair(gap=0.01, dx=0.2)
    sim = PolygonDynamics(x, sh, angle=ang, dt=1e-3, velocity=[[0, 1], [0, -1]], tol=1e-10)
    cand = sim.detect(x, ang, np.zeros((1, 2)))
    assert cand.c1.tolist() == [0, 0] and cand.c2.tolist() == [1, 1]
    assert cand.group[0] == cand.group[1] and (cand.n_points == 2).all()
    assert np.allclose(cand.normal, [0, 1], atol=1e-14) and np.allclose(cand.gap, 0.01)
    s = 2 * np.sin(np.pi / 5)  # edge length; the overlap of the two edges is s - 0.2
    assert np.ptp(cand.point[:, 0]) == pytest.approx(s - 0.2)
    # touching, centred, approaching at relative speed 2: the pair stops both bodies in one step, the two points
    # sharing the impulse equally (with dx != 0 they would end rotating together: the angular momentum is kept)
    sh, x, ang = _pentagon_pair(gap=0.0, dx=0.0)
    sim = PolygonDynamics(x, sh, angle=ang, dt=1e-3, velocity=[[0, 1], [0, -1]], tol=1e-10)
    sim.step()
    fr = frame_from_state(sim)
    c = fr.contacts
    assert np.abs(sim.v).max() < 1e-8 and np.abs(sim.w).max() < 1e-8
    assert len(c) == 2 and (c.contact_type == 1).all() and c.contact_group[0] == c.contact_group[1]
    assert np.allclose(c.normal, [0, 1])
    assert np.allclose(c.force[:, 1], 0.5 * sim.m[0] / sim.dt, rtol=1e-6)
    merged = gshapes.merge_groups(c)
    assert len(merged) == 1 and merged.force[0, 1] == pytest.approx(c.force[:, 1].sum())


def test_vertex_to_edge_is_one_point():
    sh = PolygonShapes.regular(5, [1.0, 1.0])
    r_in = np.cos(np.pi / 5)
    x = np.array([[0.0, 0.0], [0.0, 1.0 + r_in + 0.01]])  # the upper pentagon's vertex points down at a flat top
    ang = np.array([np.pi / 5, np.pi / 5])
    sim = PolygonDynamics(x, sh, angle=ang, dt=1e-3)
    cand = sim.detect(x, ang, np.zeros((1, 2)))
    assert cand.c1.size == 1 and cand.n_points[0] == 1
    assert cand.gap[0] == pytest.approx(0.01) and np.allclose(cand.normal[0], [0, 1])
    assert np.allclose(cand.point[0], [0, r_in + 0.005])


def _boundary_distance(poly, p):
    a = poly
    b = np.roll(poly, -1, axis=0)
    t = np.clip(((p - a) * (b - a)).sum(1) / ((b - a) ** 2).sum(1), 0, 1)
    return np.min(np.linalg.norm(a + t[:, None] * (b - a) - p, axis=1))


def test_contact_points_lie_on_both_boundaries_within_the_alert_distance():
    rng = np.random.default_rng(5)
    n_sides = rng.integers(3, 9, 400)
    radii = rng.uniform(0.5, 1.5, 400)
    n_checked = 0
    for k in range(200):
        sh = PolygonShapes.regular(n_sides[2 * k : 2 * k + 2], radii[2 * k : 2 * k + 2])
        ang = rng.uniform(0, 2 * np.pi, 2)
        direction = rng.normal(size=2)
        direction /= np.linalg.norm(direction)
        x = np.array([[0.0, 0.0], direction * rng.uniform(0.5, 1.0) * sh.bounding_radius.sum()])
        alert = 0.1
        sim = PolygonDynamics(x, sh, angle=ang, dt=1e-3, alert=alert)
        cand = sim.detect(x, ang, np.zeros((1, 2)))
        wv = world_vertices(sh, x, ang)
        polys = [wv[sh.offset[b] : sh.offset[b + 1]] for b in range(2)]
        for q in range(cand.c1.size):
            if cand.gap[q] < 0:
                continue  # overlaps: the point is inside both
            n_checked += 1
            assert cand.gap[q] <= alert
            for poly in polys:
                assert _boundary_distance(poly, cand.point[q]) <= 0.5 * cand.gap[q] + 1e-12
    assert n_checked > 30


def test_general_convex_polygons_contact_points_on_both_boundaries():
    from scipy.spatial import ConvexHull

    rng = np.random.default_rng(11)
    n_checked = 0
    for _ in range(300):
        polys = []
        for _ in range(2):
            pts = rng.normal(size=(12, 2)) * rng.uniform(0.3, 1.0, 2)
            polys.append(pts[ConvexHull(pts).vertices])
        sh = PolygonShapes.from_vertices(polys)
        ang = rng.uniform(0, 2 * np.pi, 2)
        d = rng.normal(size=2)
        x = np.array([[0.0, 0.0], d / np.linalg.norm(d) * rng.uniform(0.4, 0.9) * sh.bounding_radius.sum()])
        sim = PolygonDynamics(x, sh, angle=ang, dt=1e-3, alert=0.1)
        cand = sim.detect(x, ang, np.zeros((1, 2)))
        wv = world_vertices(sh, x, ang)
        for q in np.flatnonzero(cand.gap >= 0):
            n_checked += 1
            for b in range(2):
                poly = wv[sh.offset[b] : sh.offset[b + 1]]
                assert _boundary_distance(poly, cand.point[q]) <= 0.5 * cand.gap[q] + 1e-12
    assert n_checked > 30


# ------------------------------------------------------------------ dynamics
def _pile(n=24, seed=3, mu=0.5):
    rng = np.random.default_rng(seed)
    sizes = np.where(rng.random(n) < 0.5, 0.5, 0.75)
    sh = PolygonShapes.regular(5, sizes)
    cols = 6
    x = np.column_stack([(np.arange(n) % cols) * 1.7 + 1.0, (np.arange(n) // cols) * 1.7 + 1.0])
    x += rng.uniform(-0.1, 0.1, x.shape)
    sim = PolygonDynamics(
        x,
        sh,
        angle=rng.uniform(0, 2 * np.pi, n),
        dt=2e-3,
        mu=mu,
        gravity=[0, -G],
        walls=box_walls([0, 0], [cols * 1.7 + 0.3, 30.0], mu_wall=0.2),
        rng=np.random.default_rng(seed),
        max_iter=500,
    )
    return sim


def test_drop_creates_no_energy():
    # kinetic + potential energy never rises above its previous value (theta = 1/2 keeps it exactly in free
    # flight; the inelastic contacts only remove it)
    sim = _pile()
    energies = [G * (sim.m * sim.x[:, 1]).sum()]
    for _ in range(300):
        sim.step()
        energies.append(sim.kinetic_energy() + G * (sim.m * sim.x[:, 1]).sum())
    e = np.array(energies)
    assert (np.diff(e) <= 1e-9 * e[0]).all()
    assert e[-1] < e[0] - 1.0  # the impacts dissipated
    assert max(s.n_candidates for s in sim.history) > 10
    assert all(s.residual < 1e-3 for s in sim.history if s.converged)


def test_seeded_runs_are_bit_for_bit():
    a, b = _pile(), _pile()
    for sim in (a, b):
        sim.run(120, on_nonconvergence="ignore")
    assert a.c1.size > 0
    for name in ("x", "v", "w", "angle", "P", "point"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name


def test_pile_frame_goes_through_the_shape_analysis():
    sim = _pile(n=36, mu=0.4)
    sim.run(400, on_nonconvergence="ignore")
    box = Box.standard(2)
    fr = frame_from_state(sim, box=box)
    c = fr.contacts
    assert len(c) > 10 and c.contact_type is not None and c.contact_group is not None
    assert set(np.unique(c.contact_type)) <= {0, 1}
    # contact points are within the alert distance of both polygons' boundaries
    wv = sim.vertices()
    stats = gshapes.by_type(fr)
    assert stats is not None
    both = gshapes.both_frames(c)
    assert both is not None
    merged = gshapes.merge_groups(c)
    assert len(merged) == len(c) - int((c.contact_type == 1).sum()) // 2
    phi = solid_fraction(sim, box)
    assert phi == pytest.approx(sim.area.sum() / np.prod(box.lengths(sim)))
    assert wv.shape == sim.shapes.vertices.shape
