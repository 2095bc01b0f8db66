"""Physics checks of the bundled NSCD solver (granfabric.nscd).

Each test compares the solver with a closed-form result of rigid-body
mechanics with Coulomb friction; see the docstrings for the formula.
"""

import numpy as np
import pytest

pytest.importorskip("numba")

from granfabric.nscd import ContactDynamics, Wall

G = 9.81


def _gravity(d):
    g = np.zeros(d)
    g[-1] = -G
    return g


@pytest.mark.parametrize("d", [2, 3])
def test_resting_particle_carries_its_weight(d):
    """A disk/sphere on a horizontal wall: wall force = m g, no motion."""
    x = np.zeros((1, d))
    x[0, -1] = 0.5
    n = np.zeros(d)
    n[-1] = 1.0
    sim = ContactDynamics(
        x, [0.5], dt=1e-3, density=2.0, walls=[Wall("bottom", np.zeros(d), n, mu=0.3)], gravity=_gravity(d)
    )
    sim.run(50)
    f = sim.wall_forces()[0]
    w = sim.m[0] * G
    assert f[-1] == pytest.approx(-w, rel=1e-12)
    assert np.abs(f[:-1]).max() < 1e-12 * w
    assert np.abs(sim.v).max() < 1e-12
    assert all(s.converged for s in sim.history)


def _incline(d, alpha, mu, *, lock, steps=200, dt=1e-3):
    """Particle of radius 1 resting on a plane through 0 inclined by alpha.

    Returns (velocity along the uphill direction s, angular speed, sim).
    """
    nrm = np.zeros(d)
    s = np.zeros(d)
    nrm[0], nrm[-1] = -np.sin(alpha), np.cos(alpha)
    s[0], s[-1] = np.cos(alpha), np.sin(alpha)
    x = nrm[None, :] * 1.0
    sim = ContactDynamics(
        x,
        [1.0],
        dt=dt,
        walls=[Wall("plane", np.zeros(d), nrm, mu=mu)],
        gravity=_gravity(d),
        lock_rotation=lock,
        tol=1e-8,
        max_iter=200,
    )
    sim.run(steps)
    t = sim.time
    return float(sim.v[0] @ s) / t, sim


@pytest.mark.parametrize("d", [2, 3])
@pytest.mark.parametrize("tan_a", [0.2, 0.29, 0.31, 0.6])
def test_locked_particle_on_incline(d, tan_a):
    """Rotation locked: sticks for tan(a) < mu, else a = g (sin a - mu cos a)."""
    mu = 0.3
    a = np.arctan(tan_a)
    acc, sim = _incline(d, a, mu, lock=True)
    expected = 0.0 if tan_a < mu else -G * (np.sin(a) - mu * np.cos(a))
    assert acc == pytest.approx(expected, abs=1e-9 * G)
    # the particle stays on the plane
    assert sim.max_overlap() < 1e-9


@pytest.mark.parametrize(
    "d,factor,ratio",
    [(2, 2.0 / 3.0, 3.0), (3, 5.0 / 7.0, 3.5)],
)
@pytest.mark.parametrize("frac", [0.5, 0.97, 1.05, 2.0])
def test_rolling_on_incline(d, factor, ratio, frac):
    """Rolling, then sliding, on an incline.

    Free disk: rolls at (2/3) g sin a while tan a <= 3 mu; sphere at
    (5/7) g sin a while tan a <= 7/2 mu; beyond, it slides with
    a = g (sin a - mu cos a).
    """
    mu = 0.2
    tan_a = frac * ratio * mu
    a = np.arctan(tan_a)
    acc, sim = _incline(d, a, mu, lock=False)
    if tan_a <= ratio * mu:
        expected = -factor * G * np.sin(a)
        # rolling without slip: contact point at rest, v = -omega x (R n)
        vs = sim.v[0]
        om = sim.w[0]
        nrm = sim.walls[0].normal
        arm = -nrm * 1.0
        if d == 2:
            vc = vs + om[0] * np.array([-arm[1], arm[0]])
        else:
            vc = vs + np.cross(om, arm)
        assert np.abs(vc).max() < 1e-9 * np.abs(vs).max()
    else:
        expected = -G * (np.sin(a) - mu * np.cos(a))
    assert acc == pytest.approx(expected, rel=1e-9)


def _stack(d, n, tol, steps):
    x = np.zeros((n, d))
    x[:, -1] = 0.5 + np.arange(n) * 1.0
    nrm = np.zeros(d)
    nrm[-1] = 1.0
    sim = ContactDynamics(
        x,
        np.full(n, 0.5),
        dt=1e-3,
        mu=0.5,
        walls=[Wall("bottom", np.zeros(d), nrm, mu=0.5)],
        gravity=_gravity(d),
        tol=tol,
        rng=np.random.default_rng(3),
    )
    fn = np.zeros((steps, n))
    for s in range(steps):
        sim.step()
        f = np.einsum("ij,ij->i", sim.contact_forces, sim.normal)
        for k in range(n):
            sel = (sim.c2 < 0) if k == 0 else ((sim.c1 == k - 1) & (sim.c2 == k))
            assert sel.sum() == 1
            fn[s, k] = f[sel][0]
    return sim, fn / (sim.m[0] * G)


@pytest.mark.parametrize("d", [2, 3])
def test_vertical_stack_carries_cumulative_weight(d):
    """A stack's contact forces are the cumulative weights.

    N equal particles stacked on a wall: contact k (from the bottom)
    carries the weight of the n - k particles above it.

    With a tight tolerance this holds at every step; with LMGC90's default
    (Quad, 1.666e-4) the instantaneous forces fluctuate by a few per cent
    (the NLGS "effective elasticity" of chains), but their time average is
    the weight (momentum balance).
    """
    n = 6
    expected = n - np.arange(n)
    sim, fn = _stack(d, n, 1e-8, 100)
    np.testing.assert_allclose(fn[-1], expected, rtol=1e-5)
    assert sim.max_overlap() < 1e-8
    sim, fn = _stack(d, n, 1.666e-4, 400)
    np.testing.assert_allclose(fn[-200:].mean(0), expected, rtol=1e-2)
    assert np.abs(fn[-200:] - expected).max() < 0.1 * n
    assert sim.max_overlap() < 1e-4


@pytest.mark.parametrize("theta", [0.5, 0.75, 1.0])
@pytest.mark.parametrize("signorini", ["IQS", "gap"])
@pytest.mark.parametrize("d", [2, 3])
@pytest.mark.parametrize("speed", [0.1, 1.0])
def test_impact_on_a_wall_is_perfectly_inelastic(d, speed, signorini, theta):
    """An impact on a wall stops dead.

    A rigid particle thrown at a wall stops on it (restitution 0), for
    any phase of the impact within the step and any theta: the velocity
    Signorini law of contact dynamics (LMGC90's IQS_CLB / GAP_SGR_CLB: the
    gap enters as ``g/h``).  A ``g/(h theta)`` offset once made it rebound at
    up to (1 - theta)/theta of the impact speed (all of it at theta = 1/2).
    """
    n = np.zeros(d)
    n[-1] = 1.0
    h = 0.01
    for phase in np.linspace(0.05, 0.95, 7):
        x = np.zeros((1, d))
        x[0, -1] = 1.0 + (3 + phase) * speed * h
        v = np.zeros((1, d))
        v[0, -1] = -speed
        sim = ContactDynamics(
            x,
            [1.0],
            dt=h,
            walls=[Wall("bottom", np.zeros(d), n)],
            velocity=v,
            mu=0.0,
            signorini=signorini,
            tol=1e-10,
            theta=theta,
        )
        sim.run(12)
        assert sim.v[0, -1] == pytest.approx(0.0, abs=1e-12), phase
        assert sim.x[0, -1] == pytest.approx(1.0, abs=1e-12), phase


@pytest.mark.parametrize("d", [2, 3])
def test_overlap_correction_of_the_gap_law(d):
    """The gap law corrects an overlap, the IQS law keeps it.

    An initial overlap delta: the ``gap`` law (GAP_SGR_CLB) halves it in
    one step (theta = 1/2), leaving the particle receding at delta/h (the
    next step's predicted gap is zero); the ``IQS`` law leaves it in place.
    """
    n = np.zeros(d)
    n[-1] = 1.0
    h, delta = 0.01, 1e-3
    x = np.zeros((1, d))
    x[0, -1] = 1.0 - delta
    runs = {}
    for law in ("IQS", "gap"):
        sim = ContactDynamics(x, [1.0], dt=h, walls=[Wall("bottom", np.zeros(d), n)], mu=0.0, signorini=law, tol=1e-12)
        sim.step()
        runs[law] = (sim.x[0, -1], sim.v[0, -1])
    assert runs["IQS"] == pytest.approx((1.0 - delta, 0.0), abs=1e-15)
    assert runs["gap"][0] == pytest.approx(1.0 - delta / 2, abs=1e-14)
    assert runs["gap"][1] == pytest.approx(delta / h, rel=1e-12)


def test_signorini_law_is_validated():
    with pytest.raises(ValueError, match="signorini"):
        ContactDynamics(np.zeros((1, 2)), [1.0], dt=0.1, signorini="GAP_SGR")


# ---------------------------------------------------------------- bad arguments
def _cd(**kw):
    args = {"position": [[0.0, 0.0], [3.0, 0.0]], "radius": [1.0, 1.0], "dt": 0.1}
    args.update(kw)
    return ContactDynamics(args.pop("position"), args.pop("radius"), **args)


@pytest.mark.parametrize(
    "kw, match",
    [
        ({"position": "abc"}, r"position: expected numbers, got 'abc'"),
        ({"position": np.zeros((2, 4))}, r"position: expected shape \(P, 2\) or \(P, 3\), got \(2, 4\)"),
        ({"radius": [1.0, -1.0]}, r"radius: expected 2 positive radii"),
        ({"theta": 0.3}, r"theta must lie in \[0.5, 1\], got 0.3"),
        ({"theta": "half"}, r"theta: expected a number, got 'half'"),
        ({"norm": "L2"}, r"norm must be 'Quad' or 'Maxm', got 'L2'"),
        ({"relax": 0.0}, r"relax must lie in \(0, 1\], got 0.0"),
        ({"mu": -0.1}, r"mu must be >= 0, got -0.1"),
        ({"tol": 0.0}, r"tol must be positive, got 0.0"),
        ({"alert": -1.0}, r"alert must be positive, got -1.0"),
        ({"max_iter": 0}, r"max_iter and check_every must be >= 1, got 0 and 1"),
        ({"check_every": 0}, r"max_iter and check_every must be >= 1, got 2000 and 0"),
        ({"max_iter": "many"}, r"max_iter, min_iter, check_every: expected integers"),
        ({"damping": -1.0}, r"damping must be >= 0, got -1.0"),
        ({"density": 0.0}, r"density must be positive, got 0.0"),
        ({"mass": [1.0, 0.0]}, r"mass: expected 2 positive masses"),
        ({"velocity": np.zeros(3)}, r"velocity: expected shape \(2, 2\), got \(3,\)"),
        ({"angular_velocity": np.zeros((2, 3))}, r"angular_velocity: expected shape \(2, 1\), got \(2, 3\)"),
        ({"gravity": [0.0, -1.0, 0.0]}, r"gravity: expected shape \(2,\), got \(3,\)"),
        ({"lock_rotation": [True, False, True]}, r"lock_rotation: expected a bool or 2 bools"),
        ({"ids": [1, 2, 3]}, r"ids: expected 2 integers, got shape \(3,\)"),
        ({"ids": ["a", "b"]}, r"ids: expected 2 integers"),
        ({"walls": [Wall("w", [0, 0, 0], [0, 0, 1])]}, r"wall 'w': point and normal must have 2 components"),
    ],
)
def test_bad_solver_arguments_raise_nscd_error(kw, match):
    from granfabric.errors import GranfabricError, NSCDError

    with pytest.raises(NSCDError, match=match) as info:
        _cd(**kw)
    assert isinstance(info.value, GranfabricError) and isinstance(info.value, ValueError)


def test_rng_must_be_a_generator():
    from granfabric.errors import InputTypeError

    with pytest.raises(InputTypeError, match=r"rng must be a numpy.random.Generator .*got int"):
        _cd(rng=0)


@pytest.mark.parametrize(
    "kw, match",
    [
        ({"normal": [0.0, 0.0]}, r"wall 'w': zero normal"),
        ({"normal": "up"}, r"wall 'w': normal: expected numbers, got 'up'"),
        ({"point": [None, "x"]}, r"wall 'w': point: expected numbers"),
        ({"mode": "stress"}, r"wall 'w': mode must be 'velocity' or 'force', got 'stress'"),
        ({"mode": "force"}, r"wall 'w': a force-controlled wall needs a finite positive mass, got inf"),
        ({"mu": -0.5}, r"wall 'w': mu must be >= 0, got -0.5"),
        ({"damping": -2.0}, r"wall 'w': damping must be >= 0, got -2.0"),
    ],
)
def test_bad_wall_arguments_raise_nscd_error(kw, match):
    from granfabric.errors import NSCDError

    args = {"point": [0.0, 0.0], "normal": [0.0, 1.0]}
    args.update(kw)
    with pytest.raises(NSCDError, match=match):
        Wall("w", **args)


def test_on_nonconvergence_is_checked_before_running():
    from granfabric.errors import NSCDError
    from granfabric.nscd.solver import report_nonconvergence

    sim = _cd()
    with pytest.raises(NSCDError, match=r"on_nonconvergence must be 'warn', 'raise' or 'ignore', got 'loud'"):
        sim.run(3, on_nonconvergence="loud")
    assert sim.step_count == 0
    with pytest.raises(NSCDError, match=r"on_nonconvergence must be 'warn', 'raise' or 'ignore', got 'loud'"):
        report_nonconvergence([], "loud")


def test_delassus_problem_needs_a_step():
    from granfabric.errors import NSCDError
    from granfabric.nscd.solver import delassus_problem

    with pytest.raises(NSCDError, match="delassus_problem needs a simulation that has taken a step"):
        delassus_problem(_cd())
