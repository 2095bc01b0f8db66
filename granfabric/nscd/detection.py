"""Contact detection of the contact-dynamics solver: candidate pairs within the alert distance.

Candidates are particle pairs whose gap ``|x_j - x_i| - R_i - R_j`` and
particle-wall pairs whose gap ``(x_i - p) . m - R_i`` is at most the alert
distance.  Pairs come from a k-d tree (``scipy.spatial.cKDTree``, linear in
the number of particles); the contact geometry (normals, gaps, lever arms)
of the candidates is computed by
:func:`granfabric.nscd._kernels.contact_geometry`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.spatial import cKDTree

__all__ = ["candidate_contacts", "pair_keys"]


def pair_keys(c1: np.ndarray, c2: np.ndarray, n_particles: int) -> np.ndarray:
    """Integer key of each contact, unique per pair of bodies and increasing with ``(c1, c2)``.

    A wall ``w`` (``c2 = -w - 1``) counts as body ``n_particles + w``.  The
    keys match the impulses of one step to the next (warm start).
    """
    j = np.where(c2 >= 0, c2, n_particles - c2 - 1)
    return c1.astype(np.int64) * (n_particles + 1_000_000) + j


def candidate_contacts(
    x: np.ndarray,
    radius: np.ndarray,
    alert: float,
    wall_point: np.ndarray,
    wall_normal: Sequence[np.ndarray],
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Candidate contacts at positions ``x``, in the canonical order of their keys.

    Parameters
    ----------
    x : ndarray, shape (P, d)
        Particle centres.
    radius : ndarray, shape (P,)
    alert : float
        Alert distance: the largest gap of a candidate.
    wall_point : ndarray, shape (W, d) or longer
        A point of each wall.
    wall_normal : sequence of W ndarrays of shape (d,)
        Unit normal of each wall, into the sample.

    Returns
    -------
    c1, c2 : ndarray of int64, shape (N,)
        Body 1 (a particle) and body 2 (a particle with a larger index, or
        ``-w - 1`` for wall ``w``) of each candidate.
    keys : ndarray of int64, shape (N,)
        :func:`pair_keys` of the candidates, increasing.
    """
    rmax = float(radius.max())
    tree = cKDTree(x)
    pairs = tree.query_pairs(2.0 * rmax + alert, output_type="ndarray")
    if pairs.size:
        i, j = pairs[:, 0].astype(np.int64), pairs[:, 1].astype(np.int64)
        i, j = np.minimum(i, j), np.maximum(i, j)
        dist = np.linalg.norm(x[j] - x[i], axis=1)
        keep = dist - radius[i] - radius[j] <= alert
        i, j = i[keep], j[keep]
    else:
        i = j = np.zeros(0, np.int64)
    ci, cj = [i], [j]
    for k, normal in enumerate(wall_normal):
        g = (x - wall_point[k]) @ normal - radius
        sel = np.flatnonzero(g <= alert).astype(np.int64)
        ci.append(sel)
        cj.append(np.full(sel.shape, -k - 1, np.int64))
    c1 = np.ascontiguousarray(np.concatenate(ci))
    c2 = np.ascontiguousarray(np.concatenate(cj))
    # canonical order (deterministic, independent of the tree)
    keys = pair_keys(c1, c2, x.shape[0])
    o = np.argsort(keys, kind="stable")
    return c1[o], c2[o], keys[o]
