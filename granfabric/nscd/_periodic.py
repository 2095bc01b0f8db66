r"""The time step of :class:`~granfabric.nscd.ContactDynamics` in a periodic cell.

The theta-method of :mod:`granfabric.nscd.solver` with the mean flow of
:mod:`granfabric.nscd.cell`: with ``o`` the cell origin and ``L_i`` the
velocity gradient at the start of the step,

.. math::

    x_m = x_i + h(1-\theta)\,[v'_i + L_i (x_i - o)],\qquad
    h_m = h_i + h(1-\theta)\,L_i h_i,

detection by the minimum image in the cell ``h_m``
(:func:`~granfabric.nscd.detection.periodic_candidates`), the contact
problem with the offsets ``L l`` (and the servo's components of ``L`` as
unknowns, the ``cell`` case of :func:`granfabric.nscd._kernels.gauss_seidel`),
then

.. math::

    x_{i+1} = x_m + h\theta\,[v'_{i+1} + L_{i+1} (x_m - o)],\qquad
    h_{i+1} = h_m + h\theta\,L_{i+1} h_m,

and the positions are wrapped into the new cell.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from . import _kernels as K
from .delassus import contact_velocities, diagonal_blocks, natural_residual
from .detection import periodic_candidates
from .laws import contact_friction, signorini_offset

if TYPE_CHECKING:
    from .solver import ContactDynamics, StepInfo

__all__ = ["periodic_step"]


def periodic_step(sim: ContactDynamics) -> StepInfo:
    """Advance ``sim`` (which has a cell) by one step; records and returns its StepInfo."""
    from .solver import StepInfo

    cell = sim.cell
    assert cell is not None
    h, th, d = sim.dt, sim.theta, sim.dim
    o = cell.origin
    L_old = cell.velocity_gradient
    v, w, _ = sim._free_velocities(np.zeros(0))
    xm = sim.x + h * (1.0 - th) * (sim.v + (sim.x - o) @ L_old.T)
    hm = cell.h + h * (1.0 - th) * (L_old @ cell.h)
    vm = float(np.linalg.det(hm))
    c1, c2, shift, keys = periodic_candidates(xm, sim.r, sim.alert, hm, o)
    nc = c1.shape[0]
    branch = np.ascontiguousarray(xm[c2] + shift @ hm.T - xm[c1])
    dist = np.sqrt(np.einsum("ij,ij->i", branch, branch))
    nrm = np.ascontiguousarray(branch / dist[:, None]) if nc else np.zeros((0, d))
    r1, r2 = sim.r[c1], sim.r[c2]
    gap = dist - r1 - r2
    wnn, wtt = diagonal_blocks(c1, c2, r1, r2, sim.im, sim.ii, np.zeros(1))
    mu = contact_friction(c2, sim.mu, np.zeros(1))
    goff = signorini_offset(gap, h, sim.signorini)
    P = sim._warm_start(keys)
    # the mean flow at the end of the step: prescribed components, servoed ones from their free state
    L = L_old.copy()
    imc = cell.inverse_mass
    for a in cell.stress_control:
        L[a, a] = (L_old[a, a] - h * vm * cell.target_stress[a] * imc[a, a]) / (1.0 + h * cell.damping)
    imc_step = imc / (1.0 + h * cell.damping)
    v_free, w_free, L_free = v.copy(), w.copy(), L.copy()
    pc = sim._cohesion_impulses(keys, gap, c2, r1, r2)
    no_wall = (np.zeros(1), np.zeros(1), np.zeros((1, d)))  # vw, imw, wall normals: no walls in a cell
    if nc:
        K.apply_all(d, c1, c2, nrm, r1, r2, v, w, no_wall[0], sim.im, sim.ii, no_wall[1], no_wall[2], P)
        K.apply_cell_servo(d, P, branch, L, imc_step)
    order = sim.rng.permutation(nc).astype(np.int64)
    stats = K.gauss_seidel(
        d, order, c1, c2, nrm, goff, r1, r2, wnn, wtt, mu, P, v, w, no_wall[0], sim.im, sim.ii, no_wall[1],
        no_wall[2], sim.relax, sim.tol, sim.min_iter, sim.max_iter, sim.check_every, 0 if sim.norm == "Quad" else 1,
        np.zeros(nc) if pc is None else pc, True, branch, L, imc_step,
    )  # fmt: skip
    residual = 0.0
    if nc:
        geo = (c1, c2, nrm, r1, r2)
        off = goff[:, None] * nrm
        q = contact_velocities(*geo, v_free, w_free, no_wall[0], no_wall[2]) + off + branch @ L_free.T
        u = contact_velocities(*geo, v, w, no_wall[0], no_wall[2]) + off + branch @ L.T
        residual = natural_residual(nrm, u, P, mu, float(np.linalg.norm(q)), shift=pc)
    x_new = xm + h * th * (v + (xm - o) @ L.T)
    h_new = hm + h * th * (L @ hm)
    overlap = 0.0
    if nc:
        b_end = x_new[c2] + shift @ h_new.T - x_new[c1]
        g_end = np.sqrt(np.einsum("ij,ij->i", b_end, b_end)) - r1 - r2
        overlap = float(max(0.0, -g_end.min()))
    cell.strain += h * ((1.0 - th) * L_old + th * L)
    cell.h = h_new
    cell.velocity_gradient = L
    sim.x = cell.wrap(x_new)
    sim.v, sim.w = v, w
    sim.c1, sim.c2, sim._keys, sim.P = c1, c2, keys, P
    sim.normal, sim.gap, sim._r1, sim._r2 = nrm, gap, r1, r2
    sim._xm, sim._shift, sim._branch, sim._hm, sim._vm = xm, shift, branch, hm, vm
    sim._ptm = np.zeros((0, d))
    sim._free = None
    sim._max_overlap_cell = overlap
    sim.step_count += 1
    sim.time += h
    info = StepInfo.from_stats(stats, step=sim.step_count, n_candidates=nc, max_overlap=overlap, residual=residual)
    sim.last = info
    sim.history.append(info)
    return info
