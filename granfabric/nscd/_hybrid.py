r"""``solver="hybrid"``: Gauss–Seidel (NLGS) sweeps that hand over to APGD when they stall.

Selected by ``ContactDynamics(..., solver="hybrid")``.  On frictional
hyperstatic sphere packings NLGS gets to a natural-map residual of order
10⁻⁴ fast and then wanders among the many static force solutions instead of
converging (``benchmarks/bench_nscd.py --study``); the accelerated projected
gradient of :mod:`granfabric.nscd._apgd` gets past that point, but is the
slower of the two wherever the sweeps do converge.  The hybrid runs the
sweeps first and the gradient only where the sweeps stall.

The NLGS stage
--------------
Exactly the ``"nlgs"`` solve: the same random order (one permutation drawn
from the simulation's ``rng``), the same sweeps and the same LMGC90
convergence test (``tol``, ``norm``, ``min_iter``, ``check_every``,
``relax``), run by :func:`granfabric.nscd._kernels.gauss_seidel` in chunks
of :func:`look_every` sweeps (the smallest multiple of ``check_every`` not
below :data:`LOOK`).  Between two chunks the sweeps are unchanged (the
kernel keeps no state but ``P`` and the velocities), so a step whose sweeps
meet LMGC90's test before the stall detector fires ends with the impulses,
velocities, sweep count and measures of ``solver="nlgs"``, bit for bit.

The stall detector
------------------
After every chunk the natural-map residual ``rho`` of the current impulses
(:func:`granfabric.nscd.delassus.natural_residual`, the measure apgd stops
on and :attr:`~granfabric.nscd.StepInfo.residual` records) is evaluated
(about one sweep's cost per chunk).  The sweeps have stalled when the
lowest ``rho`` seen so far is above ``stall_drop`` times the lowest one seen
``stall_sweeps`` sweeps earlier: the residual has not dropped by the factor
``1/stall_drop`` over the last ``stall_sweeps`` sweeps.

The APGD stage
--------------
At a stall the impulses of the sweeps are the warm start of
:func:`granfabric.nscd._apgd.apgd` (from the free velocities; with
cohesion through the shifted impulse, as ``solver="apgd"``), which stops
when ``rho <= tol``, checked every :data:`APGD_CHECK` iterations, or when the
step's budget is spent: ``max_iter`` bounds the sweeps and iterations
together.  Should the gradient end at a larger residual than the sweeps had
handed over (it is not monotone), the sweeps' impulses are kept.

Note that the two stages stop on different measures with the same ``tol``:
the sweeps on LMGC90's (relative changes between two sweeps), the gradient
on the natural-map residual (the distance to a solution of
Signorini–Coulomb).
"""

from __future__ import annotations

import bisect
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from . import _kernels as K

if TYPE_CHECKING:
    from .solver import ContactDynamics, _Candidates

#: the stall detector looks at the residual about every this many sweeps (rounded up to ``check_every``)
LOOK = 50
#: the APGD stage checks its natural-map residual every this many iterations
APGD_CHECK = 10


class HybridRecord(NamedTuple):
    """How a step's solve went: the method whose impulses were kept, and the work of each stage."""

    finished_by: str
    nlgs_sweeps: int
    apgd_iterations: int


def look_every(check_every: int) -> int:
    """Sweeps between two looks of the stall detector: the smallest multiple of ``check_every`` >= :data:`LOOK`."""
    return check_every * -(-LOOK // check_every)


def _last_check(done: int, n: int, check_every: int, min_iter: int) -> bool:
    """Whether a sweep of ``done + 1 .. done + n`` is one where the kernel checks convergence."""
    last = (done + n) // check_every * check_every
    return last > done and last >= min_iter


def hybrid_solve(
    sim: ContactDynamics,
    cand: _Candidates,
    P: np.ndarray,
    pc: np.ndarray | None,
    v: np.ndarray,
    w: np.ndarray,
    vw: np.ndarray,
    wnn: np.ndarray,
    wtt: np.ndarray,
    goff: np.ndarray,
    mu: np.ndarray,
    imw: np.ndarray,
    nm: np.ndarray,
    order: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, float, HybridRecord]:
    """Solve one step's contact problem by NLGS, then APGD if the sweeps stall (see the module docstring).

    Called by :meth:`ContactDynamics._solve` with the warm start ``P`` and
    the free velocities ``v, w, vw`` (updated in place to the end-of-step
    velocities).  Returns the impulses, the convergence record (the
    ``STAT_*`` indices of :mod:`~granfabric.nscd._kernels`; the LMGC90
    measures NaN when APGD's impulses are kept), the natural-map residual
    and the :class:`HybridRecord`.  ``order``: the sweep order (drawn from
    ``sim.rng`` as ``solver="nlgs"`` does when None; the benchmark passes
    a captured one).
    """
    d = sim.dim
    c1, c2, _, nrm, _, r1, r2 = cand
    nc = c1.shape[0]
    if nc:
        K.apply_all(d, c1, c2, nrm, r1, r2, v, w, vw, sim.im, sim.ii, imw, nm, P)
    if order is None:
        order = sim.rng.permutation(nc).astype(np.int64)
    stats = np.zeros(K.N_STATS)
    if nc == 0:
        stats[K.STAT_CONVERGED] = 1.0
        return P, stats, 0.0, HybridRecord("nlgs", 0, 0)
    no_cell = np.zeros((d, d))
    pcv = np.zeros(nc) if pc is None else pc
    norm = 0 if sim.norm == "Quad" else 1
    chunk = look_every(sim.check_every)
    done = 0
    best = np.inf
    looks: list[int] = []  # sweeps done at each look
    bests: list[float] = []  # the lowest residual up to that look
    stalled = False
    while done < sim.max_iter:
        n = min(chunk, sim.max_iter - done)
        out = K.gauss_seidel(
            d, order, c1, c2, nrm, goff, r1, r2, wnn, wtt, mu, P, v, w, vw, sim.im, sim.ii, imw, nm,
            sim.relax, sim.tol, sim.min_iter - done, n, sim.check_every, norm, pcv, False, np.zeros((1, d)),
            no_cell, no_cell,
        )  # fmt: skip
        if _last_check(done, n, sim.check_every, sim.min_iter):
            stats[:] = out  # the measures of this chunk's last check (else those of an earlier one stay)
        done += int(out[K.STAT_ITER])
        stats[K.STAT_ITER] = done
        if out[K.STAT_CONVERGED] or done >= sim.max_iter:
            break
        best = min(best, sim._residual(cand, P, v, w, vw, goff, mu, nm))
        looks.append(done)
        bests.append(best)
        j = bisect.bisect_right(looks, done - sim.stall_sweeps) - 1
        if j >= 0 and best > sim.stall_drop * bests[j]:
            stalled = True
            break
    if not stalled:
        return P, stats, sim._residual(cand, P, v, w, vw, goff, mu, nm), HybridRecord("nlgs", done, 0)
    # hand over: the sweeps' state is kept in case the gradient ends worse
    res_nlgs = sim._residual(cand, P, v, w, vw, goff, mu, nm)
    kept = (P.copy(), v.copy(), w.copy(), vw.copy(), stats.copy())
    f = sim._free
    assert f is not None
    v[...], w[...], vw[...] = f.v, f.w, f.vw
    P, a_stats, res = sim._solve_apgd(
        cand, P, pc, v, w, vw, wnn, wtt, goff, mu, imw, nm, max_iter=sim.max_iter - done, check_every=APGD_CHECK
    )
    iters = int(a_stats[K.STAT_ITER])
    if res > res_nlgs:
        P, v[...], w[...], vw[...], stats = kept[0], kept[1], kept[2], kept[3], kept[4]
        stats[K.STAT_ITER] = done + iters
        stats[K.STAT_CONVERGED] = 0.0
        return P, stats, res_nlgs, HybridRecord("nlgs", done, iters)
    a_stats[K.STAT_ITER] = done + iters
    return P, a_stats, res, HybridRecord("apgd", done, iters)
