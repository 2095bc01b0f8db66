r"""Moreau–Jean contact dynamics of rigid convex polygons (2D).

The time stepping, the Signorini laws (``"IQS"``, ``"gap"``), Coulomb's
law, the random-order non-linear Gauss–Seidel and LMGC90's convergence
test are those of :class:`granfabric.nscd.solver.ContactDynamics` (see its
module docstring); what changes with polygons is the geometry and the
local problem.

* The bodies are convex polygons (:mod:`granfabric.nscd.polygons`) with a
  centre of mass ``x``, an orientation ``theta`` and their exact mass and
  moment of inertia; ``theta`` is advanced like the positions,
  ``theta_{i+1} = theta_m + h theta_int omega_{i+1}``.
* A contact is a point (vertex-edge), or two points with the same normal
  (edge-edge, side to side), each a contact of the Gauss–Seidel loop; the
  points of one pair share a ``group``.
* The normal does not pass through the centres: the lever arms ``a_1``,
  ``a_2`` (centre to contact point) are vectors, and the local block
  ``W_kk`` (:func:`~granfabric.nscd.polygons.delassus_blocks`) is a full
  2x2 matrix coupling normal and tangential impulses.  Each contact's
  Signorini–Coulomb problem with that block is solved exactly
  (:func:`granfabric.nscd._polygon_kernels.local_solve`: separation,
  sticking, or sliding with the consistent sign).

Conventions: contact ``k`` joins body 1 (a polygon) and body 2 (a polygon
of larger index, or a wall, ``c2 = -w - 1``); the normal points from 1 to
2 and the impulse ``P`` is exerted by 1 on 2.  Walls are the
:class:`~granfabric.nscd.walls.Wall` planes of the disk solver.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from ..errors import NSCDError
from ._checks import as_float, as_float_array, check_rng
from .delassus import natural_residual
from .laws import SIGNORINI_LAWS, contact_friction, signorini_offset
from .polygons import CandidatePoints, PolygonShapes, delassus_blocks, polygon_candidates
from .solver import StepInfo, check_on_nonconvergence, report_nonconvergence
from .walls import Wall, wall_arrays

__all__ = ["PolygonDynamics", "polygon_frame"]

_NORMS = ("Quad", "Maxm")


class PolygonDynamics:
    """A Moreau–Jean contact-dynamics simulation of rigid convex polygons in 2D.

    Parameters
    ----------
    position : array_like, shape (P, 2)
        Centres of mass.
    shapes : PolygonShapes
        Body-frame vertices of every polygon
        (:meth:`PolygonShapes.regular <granfabric.nscd.polygons.PolygonShapes.regular>`
        for regular ``n``-gons).
    dt : float
        Time step ``h``.
    angle : array_like, shape (P,), optional
        Orientations ``theta`` (radians, counter-clockwise); zero by default.
    density : float, default 1
        Mass per unit area: masses ``rho A`` and the exact moments of inertia
        of uniform polygons (:func:`~granfabric.nscd.polygons.polygon_mass_properties`).
    mu : float, default 0.5
        Polygon-polygon friction coefficient (may be changed between steps).
    walls : sequence of Wall, optional
    gravity : array_like, shape (2,), optional
    theta : float, default 0.5
        The theta of the time integration, in [0.5, 1].
    alert : float, optional
        Alert distance: the largest gap of a candidate point; default 0.1 of
        the smallest bounding radius.
    tol, norm, max_iter, min_iter, check_every, relax, rng, damping, signorini
        As in :class:`granfabric.nscd.solver.ContactDynamics`.
    lock_rotation : bool or array_like of bool, default False
        Bodies whose rotation is locked.
    velocity : array_like, shape (P, 2), optional
    angular_velocity : array_like, shape (P,), optional
    ids : array_like of int, optional
        Body ids written into frames; ``0..P-1`` by default.

    Raises
    ------
    NSCDError
        For arrays of the wrong shape, ``shapes`` that is not a
        :class:`~granfabric.nscd.polygons.PolygonShapes` of ``P`` polygons,
        non-positive ``dt``, ``alert``, ``tol`` or density, a negative
        ``mu`` or ``damping``, ``theta`` or ``relax`` out of range, an
        unknown ``norm`` or ``signorini``, or walls that are not 2D.
    InputTypeError
        If ``rng`` is not a :class:`numpy.random.Generator`.

    Attributes
    ----------
    x, v : ndarray, shape (P, 2)
    angle : ndarray, shape (P,)
    w : ndarray, shape (P, 1)
        Angular velocities (the layout of the disk solver's 2D ``w``).
    m, inertia, area : ndarray, shape (P,)
    c1, c2, P, normal, gap, point, group : ndarray
        The last step's candidate points at the intermediate configuration
        (:class:`~granfabric.nscd.polygons.CandidatePoints`) and their impulses.
    history : list of StepInfo
    last : StepInfo or None
    """

    dim = 2

    def __init__(
        self,
        position: ArrayLike,
        shapes: PolygonShapes,
        *,
        dt: float,
        angle: ArrayLike | None = None,
        density: float = 1.0,
        mu: float = 0.5,
        walls: Sequence[Wall] = (),
        gravity: ArrayLike | None = None,
        theta: float = 0.5,
        alert: float | None = None,
        tol: float = 1.666e-4,
        norm: str = "Quad",
        max_iter: int = 2000,
        min_iter: int = 1,
        check_every: int = 1,
        relax: float = 1.0,
        rng: np.random.Generator | None = None,
        lock_rotation: bool | ArrayLike = False,
        velocity: ArrayLike | None = None,
        angular_velocity: ArrayLike | None = None,
        ids: ArrayLike | None = None,
        damping: float = 0.0,
        signorini: str = "IQS",
    ) -> None:
        x = as_float_array("position", position)
        if x.ndim != 2 or x.shape[1] != 2:
            raise NSCDError(f"position: expected shape (P, 2), got {x.shape}")
        p = x.shape[0]
        if not isinstance(shapes, PolygonShapes) or shapes.n_polygons != p:
            raise NSCDError(f"shapes: expected a PolygonShapes of {p} polygons, got {shapes!r:.80}")
        theta, relax, mu, tol, damping, density = (
            as_float(name, value)
            for name, value in (
                ("theta", theta),
                ("relax", relax),
                ("mu", mu),
                ("tol", tol),
                ("damping", damping),
                ("density", density),
            )
        )
        if not 0.5 <= theta <= 1.0:
            raise NSCDError(f"theta must lie in [0.5, 1], got {theta!r}")
        if norm not in _NORMS:
            raise NSCDError(f"norm must be 'Quad' or 'Maxm', got {norm!r}")
        if not 0 < relax <= 1:
            raise NSCDError(f"relax must lie in (0, 1], got {relax!r}")
        if signorini not in SIGNORINI_LAWS:
            raise NSCDError(f"signorini must be 'IQS' or 'gap', got {signorini!r}")
        if not mu >= 0:
            raise NSCDError(f"mu must be >= 0, got {mu!r}")
        if not tol > 0:
            raise NSCDError(f"tol must be positive, got {tol!r}")
        if not damping >= 0:
            raise NSCDError(f"damping must be >= 0, got {damping!r}")
        if not density > 0:
            raise NSCDError(f"density must be positive, got {density!r}")
        self.max_iter, self.min_iter, self.check_every = int(max_iter), int(min_iter), int(check_every)
        if not (self.max_iter >= 1 and self.check_every >= 1):
            raise NSCDError(f"max_iter and check_every must be >= 1, got {max_iter!r} and {check_every!r}")
        self.shapes = shapes
        self.x = x
        self.angle = np.zeros(p) if angle is None else as_float_array("angle", angle, (p,))
        self.m, self.inertia = shapes.inertia(density)
        self.area = shapes.area.copy()
        self.r = shapes.bounding_radius
        self.im = 1.0 / self.m
        try:
            lock = np.broadcast_to(np.asarray(lock_rotation, dtype=bool), (p,))
        except ValueError as exc:
            raise NSCDError(f"lock_rotation: expected a bool or {p} bools, got {lock_rotation!r}") from exc
        self.ii = np.where(lock, 0.0, 1.0 / self.inertia)
        self.v = np.zeros((p, 2)) if velocity is None else as_float_array("velocity", velocity, (p, 2))
        self.w = (
            np.zeros((p, 1))
            if angular_velocity is None
            else as_float_array("angular_velocity", angular_velocity, (p, 1))
        )
        if ids is None:
            self.ids = np.arange(p, dtype=np.int64)
        else:
            try:
                self.ids = np.asarray(ids, dtype=np.int64)
            except (TypeError, ValueError) as exc:
                raise NSCDError(f"ids: expected {p} integers, got {ids!r}") from exc
            if self.ids.shape != (p,):
                raise NSCDError(f"ids: expected {p} integers, got shape {self.ids.shape}")
        self.walls = list(walls)
        for wl in self.walls:
            if wl.point.shape != (2,) or wl.normal.shape != (2,):
                raise NSCDError(f"wall {wl.name!r}: point and normal must have 2 components")
        self.gravity = np.zeros(2) if gravity is None else as_float_array("gravity", gravity, (2,))
        self.alert = 0.1 * float(self.r.min()) if alert is None else as_float("alert", alert)
        if not self.alert > 0:
            raise NSCDError(f"alert must be positive, got {alert!r}")
        self.dt = float(dt)
        self.theta = theta
        self.mu = mu
        self.tol = tol
        self.norm = norm
        self.relax = relax
        self.damping = damping
        self.signorini = signorini
        self.rng = check_rng(rng)
        self.step_count = 0
        self.time = 0.0
        self.history: list[StepInfo] = []
        self.last: StepInfo | None = None
        e = np.zeros(0, np.int64)
        self.c1, self.c2, self.group, self._keys = e, e.copy(), e.copy(), e.copy()
        self.n_points = e.copy()
        self.P = np.zeros((0, 2))
        self.normal = np.zeros((0, 2))
        self.point = np.zeros((0, 2))
        self.gap = np.zeros(0)
        self._xm = self.x.copy()
        self._ptm = np.array([wl.point for wl in self.walls]).reshape(len(self.walls), 2)
        self._pc = None

    # ---------------------------------------------------------- geometry
    @property
    def dt(self) -> float:
        """Time step ``h``; changing it rescales the stored impulses by ``h_new / h_old`` (as the disk solver)."""
        return self._dt

    @dt.setter
    def dt(self, value: float) -> None:
        value = float(value)
        if not value > 0:
            raise NSCDError(f"dt must be positive, got {value!r}")
        old = getattr(self, "_dt", None)
        if old is not None and value != old and getattr(self, "P", None) is not None:
            self.P = self.P * (value / old)
        self._dt = value

    @property
    def n_particles(self) -> int:
        """Number of polygons ``P``."""
        return self.x.shape[0]

    def detect(self, x: np.ndarray, angle: np.ndarray, wall_point: np.ndarray) -> CandidatePoints:
        """Candidate contact points at positions ``x``, orientations ``angle`` and wall points ``wall_point``."""
        _, nm, _, _ = wall_arrays(self.walls, 2)
        pt = np.zeros_like(nm)
        pt[: len(self.walls)] = wall_point[: len(self.walls)]
        return polygon_candidates(self.shapes, x, angle, self.alert, pt, nm, len(self.walls))

    # -------------------------------------------------------------- step
    def step(self) -> StepInfo:
        """Advance one time step ``h``; returns (and records) its :class:`~granfabric.nscd.solver.StepInfo`."""
        from . import _polygon_kernels as PK

        h, th = self.dt, self.theta
        pt, nm, vw_old, imw = wall_arrays(self.walls, 2)
        v = self.v + h * self.gravity[None, :]
        w = self.w.copy()
        if self.damping > 0:
            v /= 1.0 + h * self.damping
            w /= 1.0 + h * self.damping
        vw = vw_old.copy()
        for k, wl in enumerate(self.walls):
            if wl.mode == "force":
                vw[k] = (vw_old[k] + h * wl.force / wl.mass) / (1.0 + h * wl.damping)
        xm = self.x + h * (1.0 - th) * self.v
        am = self.angle + h * (1.0 - th) * self.w[:, 0]
        ptm = pt + h * (1.0 - th) * vw_old[:, None] * nm
        cand = self.detect(xm, am, ptm)
        c1, c2 = cand.c1, cand.c2
        nc = c1.shape[0]
        a1 = cand.point - xm[c1]
        a2 = np.where((c2 >= 0)[:, None], cand.point - xm[np.maximum(c2, 0)], 0.0)
        wnn, wnt, wtt = delassus_blocks(c1, c2, cand.normal, a1, a2, self.im, self.ii, imw)
        mu = contact_friction(c2, self.mu, np.array([wl.mu for wl in self.walls] or [0.0]))
        goff = signorini_offset(cand.gap, h, self.signorini)
        P = np.zeros((nc, 2))
        if self._keys.size and nc:
            pos = np.minimum(np.searchsorted(self._keys, cand.keys), self._keys.size - 1)
            hit = self._keys[pos] == cand.keys
            P[hit] = self.P[pos[hit]]
        if nc:
            PK.apply_all(c1, c2, a1, a2, v, w, vw, self.im, self.ii, imw, nm, P)
        order = self.rng.permutation(nc).astype(np.int64)
        v_free, w_free, vw_free = v.copy(), w.copy(), vw.copy()
        if nc:  # the free velocities are those before the warm start's impulses
            PK.apply_all(c1, c2, a1, a2, v_free, w_free, vw_free, self.im, self.ii, imw, nm, -P)
        stats = PK.gauss_seidel_polygons(
            order, c1, c2, cand.normal, goff, a1, a2, wnn, wnt, wtt, mu, P, v, w, vw, self.im, self.ii, imw, nm,
            self.relax, self.tol, self.min_iter, self.max_iter, self.check_every, 0 if self.norm == "Quad" else 1,
        )  # fmt: skip
        residual = 0.0
        if nc:
            off = goff[:, None] * cand.normal
            geo = (c1, c2, a1, a2, nm)
            q = _point_velocities(*geo, v_free, w_free, vw_free) + off
            u = _point_velocities(*geo, v, w, vw) + off
            residual = natural_residual(cand.normal, u, P, mu, float(np.linalg.norm(q)))
        self.x = xm + h * th * v
        self.angle = am + h * th * w[:, 0]
        self.v = v
        self.w = w
        for k, wl in enumerate(self.walls):
            if wl.mode == "force":
                wl.velocity = float(vw[k])
            wl.point = ptm[k] + h * th * wl.velocity * wl.normal
        self.c1, self.c2, self._keys, self.P = c1, c2, cand.keys, P
        self.normal, self.gap, self.point, self.group, self.n_points = (
            cand.normal,
            cand.gap,
            cand.point,
            cand.group,
            cand.n_points,
        )
        self._xm = xm
        self._am = am
        self._ptm = ptm[: len(self.walls)]
        self.step_count += 1
        self.time += h
        info = StepInfo.from_stats(
            stats, step=self.step_count, n_candidates=nc, max_overlap=self.max_overlap(), residual=residual
        )
        self.last = info
        self.history.append(info)
        return info

    def run(self, n_steps: int, *, on_nonconvergence: str = "warn") -> list[StepInfo]:
        """Advance ``n_steps`` steps (as :meth:`granfabric.nscd.solver.ContactDynamics.run`)."""
        check_on_nonconvergence(on_nonconvergence)
        out = [self.step() for _ in range(int(n_steps))]
        report_nonconvergence(out, on_nonconvergence)
        return out

    # ------------------------------------------------------- diagnostics
    def max_overlap(self) -> float:
        """Largest interpenetration ``max(0, -g)`` at the current configuration (a fresh detection); 0 when none."""
        pt = np.array([wl.point for wl in self.walls]).reshape(len(self.walls), 2)
        gap = self.detect(self.x, self.angle, pt).gap
        return float(max(0.0, -gap.min())) if gap.size else 0.0

    @property
    def contact_forces(self) -> np.ndarray:
        """Contact forces ``f = P / h`` of the last step's candidate points, shape (N, 2), by body 1 on body 2."""
        return self.P / self.dt

    def wall_forces(self) -> np.ndarray:
        """Total force exerted by the polygons on each wall, shape (W, 2)."""
        f = np.zeros((len(self.walls), 2))
        isw = self.c2 < 0
        if isw.any():
            np.add.at(f, -self.c2[isw] - 1, self.P[isw] / self.dt)
        return f

    def kinetic_energy(self) -> float:
        """Translational plus rotational kinetic energy."""
        rot = np.where(self.ii > 0, self.inertia * self.w[:, 0] ** 2, 0.0)
        return float(0.5 * (self.m[:, None] * self.v**2).sum() + 0.5 * rot.sum())

    def vertices(self) -> np.ndarray:
        """World vertices at the current configuration, shape (V, 2) (rows of ``shapes``)."""
        from .polygons import world_vertices

        return world_vertices(self.shapes, self.x, self.angle)


def _point_velocities(c1, c2, a1, a2, wall_normal, v, w, vw) -> np.ndarray:
    """Relative velocities ``U = v_2 + w_2 perp(a_2) - v_1 - w_1 perp(a_1)`` at the contact points, shape (N, 2)."""
    isp = c2 >= 0
    j = np.maximum(c2, 0)
    w1 = w[c1, 0][:, None]
    u = -(v[c1] + w1 * np.column_stack([-a1[:, 1], a1[:, 0]]))
    w2 = w[j, 0][:, None]
    body2 = v[j] + w2 * np.column_stack([-a2[:, 1], a2[:, 0]])
    wl = np.where(isp, 0, -c2 - 1)
    wall = vw[wl][:, None] * wall_normal[wl]
    return u + np.where(isp[:, None], body2, wall)


def polygon_frame(sim: PolygonDynamics, *, box=None, metadata=None):
    """A :class:`~granfabric.Frame` of the last step of a polygon simulation.

    Contacts are the force-carrying candidate points (``f . n > 0``), with
    the geometry of the configuration ``q_m`` where the contact problem was
    solved: the contact point (midway between the boundaries), the common
    normal, the branch vector centre to centre (which differs from the
    normal direction), the force ``P / h``, and

    * ``contact_group``: the pair key, shared by the two points of an
      edge-edge contact;
    * ``contact_type``: 1 (double, :data:`granfabric.contacts.CONTACT_TYPES`)
      for a point whose pair has two force-carrying points (side to side),
      0 (simple) otherwise (vertex to edge, or an edge-edge candidate that
      carries force at one end only).

    The particles' ``radius`` is that of the disk of equal area
    ``sqrt(A / pi)`` (so that solid fractions from radii are right); the
    metadata give ``shape="polygon"``, the number of vertices of the first
    polygon and the bounding radii range.  Wall contacts are points too,
    with the branch vector from the centre to the contact point.
    ``box`` and ``metadata`` are as in :func:`granfabric.nscd.frames.frame_from_state`.
    """
    from ..contacts import Cell, ContactSet, Frame, Particles, WallContacts

    h = sim.dt
    xm = sim._xm
    c1, c2, P, nrm = sim.c1, sim.c2, sim.P, sim.normal
    pn = np.einsum("ij,ij->i", P, nrm) if len(c1) else np.zeros(0)
    act = pn > 0
    grp = sim.group
    # force-carrying points per group
    na = np.zeros(len(c1), np.int64)
    if act.any():
        _, inv, cnt = np.unique(grp[act], return_inverse=True, return_counts=True)
        na[np.flatnonzero(act)] = cnt[inv]
    ctype = np.where(na >= 2, 1, 0).astype(np.int64)
    pp = act & (c2 >= 0)
    i, j = c1[pp], c2[pp]
    volume = None
    cell = None
    if box is not None:
        lo, hi = box.bounds(sim._ptm)
        volume = float(np.prod(hi - lo))
        cell = Cell(matrix=np.diag(hi - lo), origin=lo, periodic=(False, False))
    contacts = ContactSet(
        id1=sim.ids[i],
        id2=sim.ids[j],
        branch=xm[j] - xm[i],
        normal=nrm[pp],
        force=P[pp] / h,
        contact_point=sim.point[pp],
        volume=volume,
        dim=2,
        normalize=True,
        contact_type=ctype[pp],
        contact_group=grp[pp],
    )
    particles = Particles(
        ids=sim.ids,
        position=sim.x,
        radius=np.sqrt(sim.area / np.pi),
        velocity=sim.v,
        angular_velocity=sim.w[:, 0],
        mass=sim.m,
    )
    from .frames import frame_walls, solver_metadata

    walls = frame_walls(sim)
    wcs = None
    if sim.walls:
        pw = act & (c2 < 0)
        wcs = WallContacts(
            particle=sim.ids[c1[pw]],
            wall=-c2[pw] - 1,
            normal=nrm[pw],
            force=P[pw] / h,
            branch=sim.point[pw] - xm[c1[pw]],
        )
    nv = sim.shapes.n_vertices
    meta = solver_metadata(sim)
    meta.update(
        shape="polygon",
        n_vertices=int(nv[0]) if np.all(nv == nv[0]) else -1,
        bounding_radius_min=float(sim.r.min()),
        bounding_radius_max=float(sim.r.max()),
        contacts="force-carrying points (f.n > 0), geometry at q_m; edge-edge pairs are two points of one group",
        radius="of the disk of equal area",
    )
    if metadata:
        meta.update(metadata)
    return Frame(
        contacts=contacts,
        particles=particles,
        cell=cell,
        walls=walls,
        wall_contacts=wcs,
        step=sim.step_count,
        time=sim.time,
        metadata=meta,
    )
