"""Results converge as the time step and the Gauss-Seidel tolerance shrink.

The problem: three disks, two on a floor with a small gap between them and
one resting on both; under gravity the upper disk wedges the lower ones
apart while all three contacts persist (a smooth constrained motion after
t = 0, so the theta = 0.5 Moreau-Jean scheme should show its order).  The
positions at T = 0.3 are compared between successive halvings of the time
step (no external reference needed) and against a solve at tol = 1e-14.
"""

import itertools

import numpy as np
import pytest

pytest.importorskip("numba")

from granfabric.nscd import ContactDynamics, Wall


def wedge(dt, tol, *, mu=0.0, T=0.3):
    s = 2.02
    h = np.sqrt(4.0 - (s / 2) ** 2)
    x = [[-s / 2, 1.0], [s / 2, 1.0], [0.0, 1.0 + h]]
    sim = ContactDynamics(
        x,
        [1.0, 1.0, 1.0],
        dt=dt,
        mu=mu,
        walls=[Wall("bottom", [0, 0], [0, 1], mu=mu)],
        gravity=[0, -10.0],
        tol=tol,
        max_iter=100000,
        alert=0.2,
    )
    sim.run(round(T / dt), on_nonconvergence="raise")
    return sim.x.copy()


@pytest.mark.parametrize("mu, min_order", [(0.0, 1.8), (0.2, 1.8)])
def test_positions_converge_as_the_time_step_shrinks(mu, min_order):
    dts = [4e-3, 2e-3, 1e-3, 5e-4]
    xs = [wedge(dt, 1e-12, mu=mu) for dt in dts]
    diffs = np.array([np.abs(a - b).max() for a, b in itertools.pairwise(xs)])
    order = np.log2(diffs[:-1] / diffs[1:])
    print(f"mu={mu}: successive differences {diffs}, observed orders {order}")
    assert np.all(np.diff(diffs) < 0)
    assert order.min() > min_order
    # the motion is real (the lower disks are pushed apart)
    assert xs[-1][1, 0] - xs[-1][0, 0] > 2.05


def test_positions_converge_as_the_tolerance_shrinks():
    ref = wedge(1e-3, 1e-14)
    errs = np.array([np.abs(wedge(1e-3, tol) - ref).max() for tol in (1e-2, 1e-4, 1e-6)])
    print(f"errors at tol 1e-2, 1e-4, 1e-6: {errs}")
    assert errs[0] > errs[1] > errs[2]
    assert errs[2] < 1e-10
