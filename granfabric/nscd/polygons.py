r"""Convex polygon bodies of the 2D contact-dynamics solver: shapes, mass properties, contact detection.

A polygon body is a set of vertices in its body frame (counter-clockwise,
centroid at the origin), a centre ``x`` (its centre of mass) and an
orientation angle ``theta``: the world vertices are
``x + R(theta) v_body``.  Several polygons are held in compressed rows
(:class:`PolygonShapes`): the vertices of body ``p`` are
``vertices[offset[p]:offset[p + 1]]``.

Mass properties (uniform density ``rho``, per unit thickness)
--------------------------------------------------------------
For vertices ``p_k`` (``k = 0..n-1``, ``p_n = p_0``) with
``c_k = p_k x p_{k+1}`` (the 2D cross product):

.. math::

    A = \tfrac12 \sum_k c_k,\qquad
    \mathbf{x}_G = \frac{1}{6A} \sum_k c_k (\mathbf{p}_k + \mathbf{p}_{k+1}),\qquad
    J_O = \frac{\rho}{12} \sum_k c_k (|\mathbf{p}_k|^2 + \mathbf{p}_k\cdot\mathbf{p}_{k+1} + |\mathbf{p}_{k+1}|^2),

and ``I_G = J_O - m |x_G|^2`` with ``m = rho A``.  A regular ``n``-gon of
circumradius ``R`` has ``A = n R^2 sin(2 pi / n) / 2`` and
``I_G = m R^2 (1 + 2 cos^2(pi / n)) / 6`` (``m R^2 / 3`` for a square,
``m R^2 / 2`` as ``n -> inf``).

Contact detection
-----------------
Broad phase: pairs whose bounding circles (radius the largest vertex
distance from the centre) are closer than the alert distance, from a k-d
tree (``scipy.spatial.cKDTree``); a wall is a candidate of a polygon whose
bounding circle is within the alert distance of it.  Narrow phase
(:func:`granfabric.nscd._polygon_kernels.polygon_pairs`, compiled): the
separating axis of largest separation among both polygons' edge normals
gives the reference edge and the common normal; the incident edge of the
other polygon, clipped to the reference edge, gives one contact point
(vertex-edge) or two (edge-edge, side to side: the ends of the overlap
segment, with the same normal).  Against a wall the lowest vertex and, if
within the alert distance too, the lower of its neighbours
(:func:`~granfabric.nscd._polygon_kernels.polygon_walls`).  Each point
lies midway between the two boundaries, with the gap measured along the
normal.  The points of one pair share a group id (:data:`CandidatePoints.group`),
so the frames can record double contacts
(:data:`granfabric.contacts.CONTACT_TYPES`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from ..errors import NSCDError
from ._checks import as_float_array

__all__ = [
    "CandidatePoints",
    "PolygonShapes",
    "delassus_blocks",
    "polygon_candidates",
    "polygon_mass_properties",
    "regular_polygon",
    "world_vertices",
]


def regular_polygon(n: int, circumradius: float = 1.0, angle: float = 0.0) -> np.ndarray:
    """Vertices of a regular ``n``-gon centred at the origin, counter-clockwise, shape (n, 2).

    Vertex ``k`` is at angle ``angle + pi/2 + 2 pi k / n`` (with
    ``angle = 0`` a vertex points up, and an odd ``n``-gon stands on a
    flat side).

    Raises
    ------
    NSCDError
        If ``n < 3`` or the circumradius is not positive.
    """
    try:
        n = int(n)
        circumradius = float(circumradius)
        angle = float(angle)
    except (TypeError, ValueError) as exc:
        raise NSCDError(f"regular_polygon: expected an integer n and numbers, got {exc}") from exc
    if n < 3:
        raise NSCDError(f"regular_polygon: a polygon needs at least 3 vertices, got n={n}")
    if not circumradius > 0:
        raise NSCDError(f"regular_polygon: the circumradius must be positive, got {circumradius!r}")
    phi = angle + 0.5 * np.pi + 2.0 * np.pi * np.arange(n) / n
    return circumradius * np.column_stack([np.cos(phi), np.sin(phi)])


def polygon_mass_properties(vertices: ArrayLike, density: float = 1.0) -> tuple[float, float, np.ndarray, float]:
    """Area, mass, centroid and moment of inertia about the centroid of a uniform polygon.

    Parameters
    ----------
    vertices : array_like, shape (n, 2)
        A simple polygon's vertices in order (counter-clockwise or clockwise).
    density : float, default 1
        Mass per unit area (2D: per unit thickness).

    Returns
    -------
    area : float
        Positive area ``A``.
    mass : float
        ``rho A``.
    centroid : ndarray, shape (2,)
    inertia : float
        Polar moment of inertia about the centroid (formulas in the module docstring).

    Raises
    ------
    NSCDError
        For fewer than 3 vertices, a zero area or a non-positive density.
    """
    p = as_float_array("vertices", vertices)
    if p.ndim != 2 or p.shape[1] != 2 or p.shape[0] < 3:
        raise NSCDError(f"vertices: expected shape (n >= 3, 2), got {p.shape}")
    if not float(density) > 0:
        raise NSCDError(f"density must be positive, got {density!r}")
    q = np.roll(p, -1, axis=0)
    c = p[:, 0] * q[:, 1] - p[:, 1] * q[:, 0]
    a2 = c.sum()
    if not abs(a2) > 0:
        raise NSCDError("vertices: the polygon has zero area")
    area = 0.5 * a2
    centroid = (c[:, None] * (p + q)).sum(axis=0) / (3.0 * a2)
    j0 = (c * ((p * p).sum(1) + (p * q).sum(1) + (q * q).sum(1))).sum() / 12.0
    sign = 1.0 if area > 0 else -1.0
    area *= sign
    m = float(density) * area
    inertia = float(density) * sign * j0 - m * float(centroid @ centroid)
    return float(area), float(m), centroid, float(inertia)


@dataclasses.dataclass(frozen=True)
class PolygonShapes:
    """The body-frame vertices of ``P`` convex polygons, in compressed rows.

    Parameters
    ----------
    vertices : ndarray, shape (V, 2)
        All vertices, counter-clockwise for each polygon, centroid at the origin.
    offset : ndarray of int64, shape (P + 1,)
        Polygon ``p`` owns ``vertices[offset[p]:offset[p + 1]]``.
    area, bounding_radius : ndarray, shape (P,)
        Area and largest vertex distance from the centre.
    """

    vertices: np.ndarray
    offset: np.ndarray
    area: np.ndarray
    bounding_radius: np.ndarray

    @property
    def n_polygons(self) -> int:
        """Number of polygons ``P``."""
        return int(self.offset.size - 1)

    @property
    def n_vertices(self) -> np.ndarray:
        """Vertices of each polygon, shape (P,)."""
        return np.diff(self.offset)

    @classmethod
    def regular(cls, n_sides: int | ArrayLike, circumradius: ArrayLike) -> PolygonShapes:
        """Regular polygons of ``n_sides`` (one integer or one per body) and circumradii ``circumradius`` (P,).

        Raises
        ------
        NSCDError
            For a non-positive circumradius or fewer than 3 sides.
        """
        r = np.atleast_1d(as_float_array("circumradius", circumradius))
        try:
            ns = np.broadcast_to(np.asarray(n_sides, dtype=np.int64), r.shape)
        except (TypeError, ValueError) as exc:
            raise NSCDError(f"n_sides: expected an integer or {r.size} integers, got {n_sides!r}") from exc
        return cls.from_vertices([regular_polygon(int(n), float(rr)) for n, rr in zip(ns, r, strict=True)])

    @classmethod
    def from_vertices(cls, polygons: Sequence[ArrayLike]) -> PolygonShapes:
        """Shapes from one vertex array per polygon (any order of vertices, any position).

        Each polygon is translated to its centroid and put in
        counter-clockwise order.

        Raises
        ------
        NSCDError
            For a polygon with fewer than 3 vertices, zero area, or that is not convex.
        """
        verts = []
        for k, poly in enumerate(polygons):
            p = as_float_array(f"polygon {k}", poly)
            area, _, centroid, _ = polygon_mass_properties(p)
            p = p - centroid
            q = np.roll(p, -1, axis=0)
            if (p[:, 0] * q[:, 1] - p[:, 1] * q[:, 0]).sum() < 0:
                p = p[::-1].copy()
            e = np.roll(p, -1, axis=0) - p
            turn = e[:, 0] * np.roll(e, -1, axis=0)[:, 1] - e[:, 1] * np.roll(e, -1, axis=0)[:, 0]
            if not (turn > 0).all():
                raise NSCDError(f"polygon {k}: not strictly convex (every turn must be to the left)")
            verts.append(p)
        if not verts:
            raise NSCDError("polygons: expected at least one polygon")
        counts = np.array([v.shape[0] for v in verts], np.int64)
        offset = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
        allv = np.ascontiguousarray(np.concatenate(verts))
        area = np.array([polygon_mass_properties(v)[0] for v in verts])
        rb = np.array([np.sqrt((v * v).sum(1)).max() for v in verts])
        return cls(allv, offset, area, rb)

    def inertia(self, density: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
        """Masses and moments of inertia about the centres of the uniform polygons, shape (P,) each."""
        mi = [
            polygon_mass_properties(self.vertices[a:b], density)
            for a, b in zip(self.offset[:-1], self.offset[1:], strict=True)
        ]
        return np.array([t[1] for t in mi]), np.array([t[3] for t in mi])


def world_vertices(shapes: PolygonShapes, position: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """World coordinates ``x_p + R(theta_p) v`` of every vertex, shape (V, 2) (rows as in ``shapes``)."""
    owner = np.repeat(np.arange(shapes.n_polygons), shapes.n_vertices)
    c = np.cos(angle)[owner]
    s = np.sin(angle)[owner]
    v = shapes.vertices
    out = np.empty_like(v)
    out[:, 0] = position[owner, 0] + c * v[:, 0] - s * v[:, 1]
    out[:, 1] = position[owner, 1] + s * v[:, 0] + c * v[:, 1]
    return out


class CandidatePoints(NamedTuple):
    """Candidate contact points of one step, in increasing order of ``keys``.

    Attributes
    ----------
    c1, c2 : ndarray of int64, shape (N,)
        Body 1 (a polygon) and body 2 (a polygon of larger index, or
        ``-w - 1`` for wall ``w``).
    keys : ndarray of int64, shape (N,)
        ``2 * pair_key + slot`` (:func:`granfabric.nscd.detection.pair_keys`),
        unique per point; used to carry impulses from one step to the next.
    normal : ndarray, shape (N, 2)
        Unit normal from body 1 to body 2.
    gap : ndarray, shape (N,)
        Distance between the boundaries along the normal (negative: overlap).
    point : ndarray, shape (N, 2)
        Contact point, midway between the boundaries.
    group : ndarray of int64, shape (N,)
        The pair key: the points of one pair (edge-edge) share it.
    n_points : ndarray of int64, shape (N,)
        Points of the point's pair (1 vertex-edge, 2 edge-edge).
    """

    c1: np.ndarray
    c2: np.ndarray
    keys: np.ndarray
    normal: np.ndarray
    gap: np.ndarray
    point: np.ndarray
    group: np.ndarray
    n_points: np.ndarray


def polygon_candidates(
    shapes: PolygonShapes,
    position: np.ndarray,
    angle: np.ndarray,
    alert: float,
    wall_point: np.ndarray,
    wall_normal: np.ndarray,
    n_walls: int,
) -> CandidatePoints:
    """Candidate contact points of polygons at ``position``, ``angle`` (see the module docstring).

    Parameters
    ----------
    shapes : PolygonShapes
    position : ndarray, shape (P, 2)
    angle : ndarray, shape (P,)
    alert : float
        Largest gap of a candidate point.
    wall_point, wall_normal : ndarray, shape (max(W, 1), 2)
        A point and the unit normal (into the sample) of each wall
        (:func:`granfabric.nscd.walls.wall_arrays`).
    n_walls : int
        Number of walls ``W``.
    """
    from scipy.spatial import cKDTree

    from . import _polygon_kernels as PK
    from .detection import pair_keys

    p = position.shape[0]
    rb = shapes.bounding_radius
    wv = world_vertices(shapes, position, angle)
    pairs = cKDTree(position).query_pairs(2.0 * float(rb.max()) + alert, output_type="ndarray")
    if pairs.size:
        i = np.minimum(pairs[:, 0], pairs[:, 1]).astype(np.int64)
        j = np.maximum(pairs[:, 0], pairs[:, 1]).astype(np.int64)
        dist = np.linalg.norm(position[j] - position[i], axis=1)
        keep = dist - rb[i] - rb[j] <= alert
        i, j = np.ascontiguousarray(i[keep]), np.ascontiguousarray(j[keep])
    else:
        i = j = np.zeros(0, np.int64)
    wi, ww = [], []
    for k in range(n_walls):
        g = (position - wall_point[k]) @ wall_normal[k] - rb
        sel = np.flatnonzero(g <= alert).astype(np.int64)
        wi.append(sel)
        ww.append(np.full(sel.shape, k, np.int64))
    wc = np.concatenate(wi) if wi else np.zeros(0, np.int64)
    wk = np.concatenate(ww) if ww else np.zeros(0, np.int64)
    cap = 2 * (i.size + wc.size)
    c1 = np.empty(cap, np.int64)
    c2 = np.empty(cap, np.int64)
    nrm = np.empty((cap, 2))
    gap = np.empty(cap)
    pt = np.empty((cap, 2))
    slot = np.empty(cap, np.int64)
    off = shapes.offset
    m = PK.polygon_pairs(i, j, wv, off, alert, 1e-3 * alert, c1, c2, nrm, gap, pt, slot) if i.size else 0
    if wc.size:
        m += PK.polygon_walls(
            wc, wk, wv, off, wall_point, wall_normal, alert, c1[m:], c2[m:], nrm[m:], gap[m:], pt[m:], slot[m:]
        )
    c1, c2, nrm, gap, pt, slot = c1[:m], c2[:m], nrm[:m], gap[:m], pt[:m], slot[:m]
    group = pair_keys(c1, c2, p)
    keys = 2 * group + slot
    o = np.argsort(keys, kind="stable")
    c1, c2, keys, nrm, gap, pt, group = c1[o], c2[o], keys[o], nrm[o], gap[o], pt[o], group[o]
    # points per pair: neighbours in key order share the group
    same = np.zeros(m, bool)
    if m > 1:
        eq = group[1:] == group[:-1]
        same[1:] |= eq
        same[:-1] |= eq
    npts = np.where(same, 2, 1).astype(np.int64)
    return CandidatePoints(c1, c2, keys, nrm, gap, pt, group, npts)


def delassus_blocks(
    c1: np.ndarray,
    c2: np.ndarray,
    normal: np.ndarray,
    a1: np.ndarray,
    a2: np.ndarray,
    inv_mass: np.ndarray,
    inv_inertia: np.ndarray,
    wall_inv_mass: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    r"""The 2x2 diagonal blocks ``W_kk`` of the Delassus operator in the contact frames ``(n, t)``.

    With lever arms ``a_b`` from each body's centre to the contact point,
    ``s_b = (a_b \times n, a_b \cdot n)``:

    .. math::

        W_{kk} = (1/m_1 + 1/m_2)\, \mathbb{1} + s_1 s_1^T / I_1 + s_2 s_2^T / I_2,

    so ``W_NT = sum_b (a_b x n)(a_b . n)/I_b`` couples normal and tangential
    impulses unless the normal passes through both centres (disks:
    ``a_b x n = 0``).  A wall (``c2 < 0``) adds its inverse mass ``1/M_w``
    to ``W_NN`` only.

    Returns
    -------
    wnn, wnt, wtt : ndarray, shape (N,)
    """
    nx, ny = normal[:, 0], normal[:, 1]
    isp = c2 >= 0
    j = np.where(isp, c2, 0)
    cr1 = a1[:, 0] * ny - a1[:, 1] * nx
    dt1 = a1[:, 0] * nx + a1[:, 1] * ny
    cr2 = a2[:, 0] * ny - a2[:, 1] * nx
    dt2 = a2[:, 0] * nx + a2[:, 1] * ny
    ii1 = inv_inertia[c1]
    ii2 = np.where(isp, inv_inertia[j], 0.0)
    msum = inv_mass[c1] + np.where(isp, inv_mass[j], 0.0)
    wall = np.where(isp, 0.0, wall_inv_mass[np.where(isp, 0, -c2 - 1)])
    wnn = msum + ii1 * cr1 * cr1 + ii2 * cr2 * cr2 + wall
    wnt = ii1 * cr1 * dt1 + ii2 * cr2 * dt2
    wtt = msum + ii1 * dt1 * dt1 + ii2 * dt2 * dt2
    return wnn, wnt, wtt
