"""The Delassus operator ``W = H^T M^-1 H`` of the contacts between disks or spheres.

For disks and spheres the contact normal passes through both centres, so
the diagonal block ``W_kk`` of each contact is diagonal in its local frame
(:func:`diagonal_blocks`); the Gauss–Seidel kernels use only these blocks
and the body velocities.  :func:`delassus_problem` assembles the whole
operator of a step for comparison with other solvers.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np
import scipy.sparse as sp

from ..errors import NSCDError

if TYPE_CHECKING:
    from .solver import ContactDynamics

__all__ = ["FreeState", "delassus_problem", "diagonal_blocks"]


class FreeState(NamedTuple):
    """The free state and the local data of one step's contact problem.

    Kept by :meth:`ContactDynamics.step <granfabric.nscd.ContactDynamics.step>`
    (as ``sim._free``) before the warm start is applied, for
    :func:`delassus_problem`.
    """

    v: np.ndarray
    """Free particle velocities, shape (P, d)."""
    w: np.ndarray
    """Free angular velocities, shape (P, 1) in 2D, (P, 3) in 3D."""
    vw: np.ndarray
    """Free normal velocities of the walls, shape (max(W, 1),)."""
    goff: np.ndarray
    """Signorini offsets ``g~/h`` of the candidate contacts, shape (N,)."""
    mu: np.ndarray
    """Friction coefficients of the candidate contacts, shape (N,)."""
    imw: np.ndarray
    """Inverse wall masses (0 for velocity-controlled walls), shape (max(W, 1),)."""
    wall_normal: np.ndarray
    """Wall normals, shape (max(W, 1), d)."""


def diagonal_blocks(
    c1: np.ndarray,
    c2: np.ndarray,
    r1: np.ndarray,
    r2: np.ndarray,
    im: np.ndarray,
    ii: np.ndarray,
    imw: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Diagonal Delassus blocks ``W_NN``, ``W_TT`` of each contact.

    ``W_NN = 1/m_1 + 1/m_2`` and ``W_TT = W_NN + R_1^2/I_1 + R_2^2/I_2`` (a
    wall contributes ``1/M_w`` to ``W_NN`` only, as it translates along its
    normal).

    Parameters
    ----------
    c1, c2 : ndarray of int, shape (N,)
        Bodies of each contact (``c2 = -w - 1`` for wall ``w``).
    r1, r2 : ndarray, shape (N,)
        Lever arms (radii; 0 for a wall).
    im, ii : ndarray, shape (P,)
        Inverse masses and inverse moments of inertia of the particles (0 where
        the rotation is locked).
    imw : ndarray, shape (max(W, 1),)
        Inverse wall masses.

    Returns
    -------
    wnn, wtt : ndarray, shape (N,)
    """
    j = np.maximum(c2, 0)
    isw = c2 < 0
    im2 = np.where(isw, imw[np.where(isw, -c2 - 1, 0)], im[j])
    ii2 = np.where(isw, 0.0, ii[j])
    wnn = im[c1] + im2
    wtt = im[c1] + np.where(isw, 0.0, im[j]) + r1**2 * ii[c1] + r2**2 * ii2
    return wnn, wtt


def delassus_problem(sim: ContactDynamics) -> tuple[sp.csr_matrix, np.ndarray, np.ndarray, np.ndarray]:
    """The last step's contact problem as ``u = W r + q`` in local coordinates.

    Returns ``(W, q, mu, r)``: ``W`` a ``scipy.sparse.csr_matrix`` of shape
    ``(dN, dN)`` (``W = H^T M^-1 H``, blocks ordered ``[n, t]`` in 2D and
    ``[n, t1, t2]`` in 3D), ``q = H^T v_free`` plus the Signorini offset ``g~/h`` on the
    normal rows, the friction coefficients and the solver's impulses ``r``
    in the same local coordinates.  Signorini: ``u_N >= 0, r_N >= 0,
    u_N r_N = 0``; Coulomb ``|r_T| <= mu r_N`` (Siconos' convention).
    Velocity-controlled walls enter ``q`` only; force-controlled walls are
    degrees of freedom like particles.

    Raises
    ------
    NSCDError
        If ``sim`` has not taken a step yet.
    """
    d, p = sim.dim, sim.n_particles
    if sim._free is None:
        raise NSCDError("delassus_problem needs a simulation that has taken a step")
    v_free, w_free, vw_free, goff, mu, imw, wnorm = sim._free
    c1, c2, nrm, r1, r2 = sim.c1, sim.c2, sim.normal, sim._r1, sim._r2
    nc = c1.size
    rd = sim.rd
    nw = len(sim.walls)
    ndof = p * (d + rd) + nw
    # local bases: rows e_0 = n, e_1.. = tangents
    if d == 2:
        basis = np.stack([nrm, np.column_stack((-nrm[:, 1], nrm[:, 0]))], axis=1)
    else:
        a = np.where(np.abs(nrm[:, 0:1]) < 0.9, np.array([[1.0, 0, 0]]), np.array([[0, 1.0, 0]]))
        t1 = np.cross(nrm, a)
        t1 /= np.linalg.norm(t1, axis=1)[:, None]
        basis = np.stack([nrm, t1, np.cross(nrm, t1)], axis=1)
    rows, cols, vals = [], [], []

    def add(rr, cc, vv):
        rows.append(rr)
        cols.append(cc)
        vals.append(vv)

    ar = np.arange(nc)
    isw = c2 < 0
    for e in range(d):
        row = ar * d + e
        b = basis[:, e, :]
        for a_ in range(d):
            add(row, c1 * (d + rd) + a_, -b[:, a_])
            add(row[~isw], c2[~isw] * (d + rd) + a_, b[~isw, a_])
        # rotation: u += -r1 (w1 x n) - r2 (w2 x n);  e . (w x n) = w . (n x e)
        nxe = np.cross(nrm, b) if d == 3 else (nrm[:, 0] * b[:, 1] - nrm[:, 1] * b[:, 0])[:, None]
        for a_ in range(rd):
            add(row, c1 * (d + rd) + d + a_, -r1 * nxe[:, a_])
            add(row[~isw], c2[~isw] * (d + rd) + d + a_, -r2[~isw] * nxe[~isw, a_])
        wl = -c2[isw] - 1
        add(row[isw], p * (d + rd) + wl, np.einsum("ij,ij->i", b[isw], wnorm[wl]))
    Ht = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(nc * d, ndof))
    minv = np.concatenate(
        [np.column_stack([np.repeat(sim.im[:, None], d, 1), np.repeat(sim.ii[:, None], rd, 1)]).ravel(), imw[:nw]]
    )
    W = (Ht @ sp.diags(minv) @ Ht.T).tocsr()
    vfree = np.concatenate([np.column_stack([v_free, w_free]).ravel(), vw_free[:nw]])
    q = Ht @ vfree
    q[0::d] += goff
    r = np.einsum("kij,kj->ki", basis, sim.P).ravel()
    return W, q, mu.copy(), r
