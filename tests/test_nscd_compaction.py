"""Isotropic compaction reaches a static state.

The dense route (friction off while compacting) is denser and better
connected than the loose one.

The seed's 2D samples have z_0 ~ 3.7 (dense) and 3.1 (loose); small
samples bounded by walls sit lower (particles at the walls lose particle
contacts), so only the order and the static criterion are pinned here.
"""

import numpy as np
import pytest

pytest.importorskip("numba")

from granfabric.networks import coordination
from granfabric.nscd.frames import frame_from_state
from granfabric.nscd.protocols import compact, wall_stress

N = 120


@pytest.fixture(scope="module")
def routes():
    out = {}
    for route in ("dense", "loose"):
        res = compact(
            N,
            2,
            route=route,
            mu_s=0.5,
            rng=np.random.default_rng(3),
            dt=0.05,
            max_steps=6000,
            on_nonconvergence="ignore",
        )
        out[route] = (res, coordination(frame_from_state(res.sim, box=res.box)))
    return out


@pytest.mark.parametrize("route", ["dense", "loose"])
def test_compaction_is_static(routes, route):
    res, _ = routes[route]
    assert res.static, f"{route} route did not reach the static criterion in {res.steps} steps"
    sim = res.sim
    assert sim.mu == 0.5  # friction restored for shearing
    assert sim.kinetic_energy() == 0.0  # quenched on exit
    # stress: window-mean within 2% at the last check; the last step's own
    # wall stress within 10% (rigid contacts: step-to-step noise)
    np.testing.assert_allclose(wall_stress(sim, res.box), 1.0, rtol=0.1)


def test_a_static_packing_stays_put(routes):
    """A static packing stays put.

    Restarted from rest with the same wall forces, the packing keeps its
    solid fraction and gains no kinetic energy to speak of.
    """
    from granfabric.nscd.walls import set_wall_stress, solid_fraction

    res, _ = routes["dense"]
    sim, box = res.sim, res.box
    sim.mu = 0.0
    phi0 = solid_fraction(sim, box)
    for _ in range(20):
        set_wall_stress(sim, box, np.ones(2), range(2))
        sim.step()
    assert abs(solid_fraction(sim, box) - phi0) / phi0 < 1e-4
    assert np.sqrt(2 * sim.kinetic_energy() / sim.m.sum()) < 3e-3
    sim.mu = 0.5


def test_dense_route_is_denser_and_better_connected(routes):
    (d, cd), (lo, cl) = routes["dense"], routes["loose"]
    print(
        f"dense: phi={d.solid_fraction:.4f} z*={cd.z_nonrattler:.3f}; loose: phi={lo.solid_fraction:.4f} "
        f"z*={cl.z_nonrattler:.3f}"
    )
    assert d.solid_fraction > lo.solid_fraction + 0.01
    assert cd.z_nonrattler > cl.z_nonrattler + 0.3
    assert 3.0 < cd.z_nonrattler < 4.2
    assert 2.3 < cl.z_nonrattler < 3.4


def test_kinetic_damping_approach_is_gentle():
    """The kinetic-damping approach is gentle.

    The approach (kinetic damping, adaptive step) reaches the static
    criterion and never lets a particle jump through a contact (overlaps
    stay near the solver's tolerance instead of the alert distance).

    It is there for large samples: 2,000 disks, dense route, with the IQS
    law throughout got static in 2,943 steps (42 s) with it (4,383 steps /
    103 s with the overlap-correcting damped windows) and were still at solid
    fraction 0.67 after 6,000 quenched windowed steps without it; on 60
    disks both routes are short (1,422 / 600 steps).
    """
    res = compact(
        60, 2, route="dense", mu_s=0.5, rng=np.random.default_rng(4), dt=0.05, on_nonconvergence="ignore", approach=True
    )
    assert res.static
    assert 0 < res.approach_steps < res.steps
    r_min = float(res.sim.r.min())
    assert max(i.max_overlap for i in res.sim.history) < 0.05 * r_min
    assert res.sim.dt == 0.05 and res.sim.tol == 1.666e-4  # solver settings restored
    plain = compact(
        60,
        2,
        route="dense",
        mu_s=0.5,
        rng=np.random.default_rng(4),
        dt=0.05,
        on_nonconvergence="ignore",
        approach=False,
    )
    assert plain.static and plain.approach_steps == 0


def test_approach_leaves_room_for_the_static_check():
    """The approach leaves room for the static check.

    By default the approach takes at most half of ``max_steps``, so the
    static criterion is always tested; a run that is cut short says so.
    """
    res = compact(
        60, 2, route="loose", mu_s=0.5, rng=np.random.default_rng(4), dt=0.05, max_steps=60, on_nonconvergence="ignore"
    )
    assert res.approach_steps <= 30 and res.steps <= 60
    assert not res.static


@pytest.mark.parametrize("max_steps", [80, 101, 130])
def test_step_cap_is_kept_and_a_window_is_checked(max_steps):
    """The run keeps its step cap and checks at least one window.

    Found in review: the run could overshoot max_steps, and damped
    windows could eat the whole remainder so that no window was checked.
    """
    res = compact(
        60,
        2,
        route="dense",
        mu_s=0.5,
        rng=np.random.default_rng(4),
        dt=0.05,
        max_steps=max_steps,
        on_nonconvergence="ignore",
    )
    check_every = 20  # t_ref / dt
    assert res.steps <= max_steps and res.sim.step_count == res.steps
    assert res.approach_steps <= max_steps // 2
    assert res.steps - res.approach_steps >= check_every  # at least one checked window
    assert res.sim.dt == 0.05


def test_changing_dt_keeps_the_last_forces():
    """Changing dt keeps the last forces.

    Impulses are forces times dt: a new dt rescales the stored impulses
    (found in review: the compaction's stress was off by the approach's
    step ratio).
    """
    from granfabric.nscd import ContactDynamics
    from granfabric.nscd.protocols import box_walls

    sim = ContactDynamics([[0.0, 0.5]], [0.5], dt=0.01, gravity=[0, -1.0], walls=box_walls([-1, 0], [1, 2]))
    for _ in range(3):
        sim.step()
    f0 = sim.wall_forces().copy()
    np.testing.assert_allclose(np.abs(f0).sum(), sim.m[0] * 1.0, rtol=1e-9)  # the weight
    sim.dt = 0.04
    np.testing.assert_allclose(sim.wall_forces(), f0, rtol=1e-12)
    sim.step()
    np.testing.assert_allclose(np.abs(sim.wall_forces()).sum(), sim.m[0], rtol=1e-9)


def test_non_positive_dt_is_refused():
    from granfabric.nscd import ContactDynamics, NSCDError

    with pytest.raises(NSCDError, match="dt must be positive"):
        ContactDynamics([[0.0, 0.5]], [0.5], dt=0.0)
    sim = ContactDynamics([[0.0, 0.5]], [0.5], dt=0.01)
    with pytest.raises(NSCDError, match="dt must be positive"):
        sim.dt = -1.0
    assert sim.dt == 0.01
