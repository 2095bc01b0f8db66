r"""Geometric contacts from particle positions and radii (no contact file needed).

Many outputs carry positions and radii but no contacts (YADE ``export.text``,
a LAMMPS atom dump without ``dump local``, an extxyz file).
:func:`from_particles` finds the touching (or nearly touching) pairs and
returns a *geometric* :class:`~granfabric.ContactSet`: branch vectors and
normals, no forces.  The fabric (:func:`~granfabric.fabric.fabric_tensor`,
:func:`~granfabric.fabric.fabric_anisotropy`), the coordination numbers and
P(k) (:func:`~granfabric.networks.coordination`) and the accessible states
work on it; every quantity that needs forces raises
:class:`~granfabric.MissingFieldError`.

The criterion
-------------
Spheres (disks) ``i`` and ``j`` with centre distance ``d_ij`` (the nearest
periodic image) touch when

.. math:: d_{ij} \le (1 + \text{gap})\,(r_i + r_j),

so ``gap = 0`` takes contacts and overlaps (``d <= r_i + r_j``), a small
positive ``gap`` also near contacts within that fraction of the sum of the
radii (contacts of a solver's output often sit a round-off away from
touching), and a negative ``gap`` only overlaps deeper than ``-gap (r_i +
r_j)``.

The search
----------
A k-d tree (:class:`scipy.spatial.cKDTree`) over the positions, the pairs
within ``(1 + gap) 2 r_max``, then the exact criterion per pair.  In a
periodic cell (orthogonal or triclinic, any subset of periodic edges) the
positions are wrapped into the cell and the particles near each periodic
face are copied across it (ghost images, at most ``3^d - 1`` shifts, taken
only for particles within the search distance of the faces), so every pair
is found once with the branch vector of its nearest image; the cell must
be at least twice the search distance thick across every periodic edge.
Cost ``O(P log P)``, no Python loop per particle.
"""

from __future__ import annotations

import itertools

import numpy as np

from .contacts import Cell, ContactSet, Frame, Particles
from .errors import InputTypeError, InsufficientDataError, MissingFieldError, OptionError

__all__ = ["from_particles"]


def _wrap_and_ghosts(x: np.ndarray, cell: Cell, cut: float):
    """Wrapped positions, and the ghost images: (point positions, owner index, integer shift) of every point."""
    d = x.shape[1]
    H = cell.matrix
    Hinv = np.linalg.inv(H)
    s = (x - cell.origin) @ Hinv
    per = np.array(cell.periodic, bool)
    s[:, per] -= np.floor(s[:, per])
    xw = cell.origin + s @ H
    delta = cut * np.linalg.norm(Hinv, axis=0)  # fractional search distance across each edge's faces
    if np.any(delta[per] >= 0.5):
        k = int(np.flatnonzero(per & (delta >= 0.5))[0])
        raise InsufficientDataError(
            f"from_particles: the cell is {1 / np.linalg.norm(Hinv[:, k]):g} thick across periodic edge {k}, "
            f"less than twice the search distance {cut:g} ((1 + gap) x the largest diameter): "
            "a particle could touch several images of another"
        )
    points, owner, shifts = [xw], [np.arange(len(x))], [np.zeros((len(x), d), np.int64)]
    axes = [(-1, 0, 1) if p else (0,) for p in per]
    for combo in itertools.product(*axes):
        t = np.array(combo, dtype=np.int64)
        if not t.any():
            continue
        keep = np.ones(len(x), bool)
        for axis in np.flatnonzero(t):
            keep &= s[:, axis] < delta[axis] if t[axis] > 0 else s[:, axis] >= 1 - delta[axis]
        idx = np.flatnonzero(keep)
        if idx.size:
            points.append(xw[idx] + t @ H)
            owner.append(idx)
            shifts.append(np.broadcast_to(t, (idx.size, d)))
    return xw, np.concatenate(points), np.concatenate(owner), np.concatenate(shifts)


def from_particles(frame: Frame | Particles, *, cell: Cell | None = None, gap: float = 0.0) -> ContactSet:
    """Geometric contacts of spheres (3D) or disks (2D) from their positions and radii.

    Parameters
    ----------
    frame : Frame or Particles
        Needs particle radii.  A Frame supplies its cell.
    cell : Cell, optional
        The periodic cell or box (overrides the frame's); without one, no
        periodic images and no volume.
    gap : float
        Relative tolerance of the contact criterion ``d <= (1 + gap)(r_i + r_j)``
        (module docstring); ``gap > -1``.

    Returns
    -------
    ContactSet
        ``geometric=True``: ``id1 < id2`` for each pair, branch vectors from
        particle 1 to the nearest image of particle 2, unit normals along
        them, contact points midway between the two surfaces, and the cell
        volume as control volume when there is a cell.

    Raises
    ------
    InputTypeError
        ``frame`` is neither a Frame nor Particles.
    MissingFieldError
        No particles, or no radii.
    OptionError
        ``gap <= -1`` or not finite.
    InsufficientDataError
        A periodic cell thinner than twice the search distance.
    ContactDataError
        Two particles at the same position (their normal is undefined).
    """
    if isinstance(frame, Frame):
        p = frame.particles
        cell = frame.cell if cell is None else cell
        if p is None:
            raise MissingFieldError("particles", "from_particles", "this frame has no particle data")
    elif isinstance(frame, Particles):
        p = frame
    else:
        raise InputTypeError(
            f"from_particles: expected a Frame or Particles, got {type(frame).__name__}", option="frame"
        )
    if p.radius is None:
        raise MissingFieldError("radius", "the geometric contacts (from_particles)", "the particles carry no radii")
    g = float(gap)
    if not (np.isfinite(g) and g > -1):
        raise OptionError(f"gap must be finite and greater than -1, got {gap!r}", option="gap", value=gap)
    d = p.dim
    x, r = p.position, p.radius
    if cell is not None and cell.dim != d:
        raise OptionError(f"cell is {cell.dim}D but the particles are {d}D", option="cell")
    empty = np.zeros((0, d))
    if len(p) < 2:
        none = np.zeros(0, np.int64)
        return ContactSet(none, none, empty, empty, volume=None if cell is None else cell.volume, dim=d, geometric=True)
    from scipy.spatial import cKDTree

    cut = (1 + g) * 2 * float(r.max())
    if cell is not None and any(cell.periodic):
        xw, pts, owner, shift = _wrap_and_ghosts(x, cell, cut)
    else:
        xw, pts, owner, shift = x, x, np.arange(len(x)), np.zeros((len(x), d), np.int64)
    pairs = cKDTree(pts).query_pairs(cut, output_type="ndarray")
    a, b = owner[pairs[:, 0]], owner[pairs[:, 1]]
    t = shift[pairs[:, 1]] - shift[pairs[:, 0]]
    flip = a > b
    a, b = np.where(flip, b, a), np.where(flip, a, b)
    t = np.where(flip[:, None], -t, t)
    keep = a != b  # a particle and its own image: impossible in a cell thicker than the search distance
    rows = np.unique(np.column_stack([a[keep], b[keep], t[keep]]), axis=0)
    a, b, t = rows[:, 0], rows[:, 1], rows[:, 2:]
    H = cell.matrix if cell is not None else np.zeros((d, d))
    branch = xw[b] + t @ H - xw[a]
    dist = np.sqrt(np.einsum("ij,ij->i", branch, branch))
    touch = dist <= (1 + g) * (r[a] + r[b])
    a, b, branch, dist = a[touch], b[touch], branch[touch], dist[touch]
    if np.any(dist == 0):
        k = int(np.flatnonzero(dist == 0)[0])
        from .errors import ContactDataError

        raise ContactDataError(
            f"from_particles: particles {int(p.ids[a[k]])} and {int(p.ids[b[k]])} are at the same position",
            field="position",
        )
    normal = branch / dist[:, None]
    ids = p.ids
    swap = ids[a] > ids[b]  # id1 < id2, the branch from id1 to id2
    a, b = np.where(swap, b, a), np.where(swap, a, b)
    branch = np.where(swap[:, None], -branch, branch)
    normal = np.where(swap[:, None], -normal, normal)
    # midway between the two surfaces along the branch
    point = xw[a] + normal * (0.5 * (dist + r[a] - r[b]))[:, None]
    order = np.lexsort((ids[b], ids[a]))
    return ContactSet(
        ids[a][order],
        ids[b][order],
        branch[order],
        normal[order],
        contact_point=point[order],
        volume=None if cell is None else cell.volume,
        dim=d,
        geometric=True,
    )
