"""Moreau–Jean non-smooth contact dynamics for rigid disks (2D) and spheres (3D).

The method (Moreau 1988, Jean 1999; as implemented in LMGC90)
----------------------------------------------------------------
Rigid bodies with velocities ``v`` (translational, ``d`` components) and
``omega`` (rotational: 1 in 2D, 3 in 3D) are advanced by the theta-method
(``0.5 <= theta <= 1``) with time step ``h``:

.. math::

    M (v_{i+1} - v_i) = h [(1-\\theta) F_i + \\theta F_{i+1}] + H P,
    \\qquad q_{i+1} = q_i + h [(1-\\theta) v_i + \\theta v_{i+1}].

The contact problem is posed in the intermediate configuration
``q_m = q_i + h (1 - theta) v_i`` so that ``q_{i+1} = q_m + h theta v_{i+1}``.
Contacts are detected on ``q_m`` (all pairs closer than an alert distance).
For each candidate contact the local relative velocity is
``U = U_free + W P`` (``W = H^T M^-1 H``, the Delassus operator) and the
impulses satisfy Signorini's condition in velocity, with the gap ``g_m`` of
``q_m`` entering as an offset ``g/h`` (LMGC90's ``covfreen``), and Coulomb's
law:

.. math::

    U_N + \\tilde g/h \\ge 0,\\quad P_N \\ge 0,\\quad
    (U_N + \\tilde g/h) P_N = 0;\\qquad
    |P_T| \\le \\mu P_N,\\ U_T = -\\lambda P_T,\\ \\lambda \\ge 0,\\
    \\lambda (\\mu P_N - |P_T|) = 0,

with ``g~ = max(g_m, 0)`` (``signorini="IQS"``, LMGC90's IQS_CLB, the
"inelastic quasi-shock": an open contact may close by its gap within the
step, an overlap is never pushed apart; the default) or ``g~ = g_m``
(``signorini="gap"``, LMGC90's GAP_SGR_CLB: the same for open contacts, and an
overlap ``delta`` is halved in one step (theta = 1/2) by a receding velocity
``delta/h``).  Both make impacts perfectly inelastic: with
``q_{i+1} = q_m + h theta v_{i+1}`` a contact that closes in a step ends it
with a gap ``(1 - theta) g_m`` and a predicted gap of zero at the next, where
``U_N >= 0`` stops it.  (An offset ``g_m/(h theta)``, which this solver
used at first, lands the contact on ``g = 0`` still approaching
and makes it rebound at up to the impact speed when theta = 1/2, which
agitated the sheared packings.)

The problem is solved by non-linear Gauss–Seidel (NLGS) over contacts in a
random order (drawn once per step from the caller's ``numpy`` Generator).
For disks and spheres the normal passes through both centres, so the local
block ``W_kk`` is diagonal with

.. math::

    W_{NN} = 1/m_1 + 1/m_2, \\qquad
    W_{TT} = W_{NN} + R_1^2/I_1 + R_2^2/I_2

(a wall contributes ``1/M_w`` to ``W_NN`` only, as it translates along its
normal), and the local solve is exact: with ``b = U - W_kk P_k`` (the
velocity without the contact's own impulse, plus ``g~/h`` on the
normal), ``P_N = max(0, -b_N/W_NN)``, ``P_T = -b_T/W_TT`` projected on the
disk ``|P_T| <= mu P_N``.  Only body velocities (i.e. the resultants
``M^-1 H P``) are stored, never ``W`` itself.  Impulses are warm-started
from the previous step, matched by contact pair.  Convergence is tested as
in LMGC90 (see :func:`granfabric.nscd._kernels.gauss_seidel`): "Quad"
(default) or "Maxm" norms with tolerance ``tol`` (default 1.666e-4).

Conventions
-----------
Contact ``k`` joins body 1 (a particle) and body 2 (a particle with a larger
index, or a wall).  Normal ``n``: from 1 to 2.  Impulse ``P``: exerted by 1
on 2, so ``P . n > 0`` is repulsive; the contact force is ``f = P / h``.
Walls are infinite planes with a unit normal pointing into the sample; each
translates along its normal only, either at a prescribed velocity or under
a prescribed force (with a finite mass).

References
----------
J. J. Moreau, Eur. J. Mech. A/Solids 13 (1994) 93; M. Jean, Comput. Methods
Appl. Mech. Engrg. 177 (1999) 235; F. Radjai & V. Richefeu, Mech. Mater. 41
(2009) 715; LMGC90 theory documentation (``nlgs`` solver).
"""

from __future__ import annotations

import dataclasses
import warnings
from collections.abc import Sequence

import numpy as np
from scipy.spatial import cKDTree

from ..errors import NSCDConvergenceWarning, NSCDError
from . import _kernels as K

__all__ = [
    "ContactDynamics",
    "NSCDConvergenceWarning",
    "NSCDError",
    "StepInfo",
    "Wall",
]


@dataclasses.dataclass
class Wall:
    """A rigid plane wall that translates along its own normal.

    Parameters
    ----------
    name : str
    point : array_like, shape (d,)
        A point of the plane (moves with the wall).
    normal : array_like, shape (d,)
        Unit normal pointing into the sample (normalised on construction).
    mu : float, default 0
        Particle-wall friction coefficient.
    mode : {"velocity", "force"}
        ``"velocity"``: the wall moves at ``velocity`` (along ``normal``).
        ``"force"``: a force ``force`` (along ``normal``, positive pushing
        into the sample) is applied to a wall of mass ``mass``.
    velocity : float, default 0
        Normal velocity (prescribed, or the current one in force mode).
    force : float, default 0
        Applied normal force in force mode (units of force; in 2D force per
        unit thickness).
    mass : float, default inf
        Wall mass in force mode.
    damping : float, default 0
        Viscous damping rate ``c`` (1/time) of a force-controlled wall:
        ``M dv/dt = F + F_contacts - c M v``, integrated implicitly.
    """

    name: str
    point: np.ndarray
    normal: np.ndarray
    mu: float = 0.0
    mode: str = "velocity"
    velocity: float = 0.0
    force: float = 0.0
    mass: float = np.inf
    damping: float = 0.0

    def __post_init__(self):
        self.point = np.array(self.point, dtype=np.float64)
        n = np.array(self.normal, dtype=np.float64)
        ln = np.linalg.norm(n)
        if not ln > 0:
            raise NSCDError(f"wall {self.name!r}: zero normal")
        self.normal = n / ln
        if self.mode not in ("velocity", "force"):
            raise NSCDError(f"wall {self.name!r}: mode must be 'velocity' or 'force', got {self.mode!r}")
        if self.mode == "force" and not (np.isfinite(self.mass) and self.mass > 0):
            raise NSCDError(
                f"wall {self.name!r}: a force-controlled wall needs a finite positive mass, got {self.mass!r}"
            )


@dataclasses.dataclass(frozen=True)
class StepInfo:
    """Solver record of one time step.

    Attributes
    ----------
    step : int
    n_candidates : int
        Contacts handed to the Gauss–Seidel solver (within the alert distance).
    n_active : int
        Force-carrying contacts (``P_N > 0``) at the last check.
    iterations : int
        Gauss–Seidel sweeps performed.
    converged : bool
        False when the iteration cap was reached first.
    mean_dvor, quad_dv, quad_dvr, maxm_dv, maxm_dvr : float
        LMGC90 convergence measures at the last check (already divided by
        ``tol``: converged means below 1).
    max_overlap : float
        Largest interpenetration ``max(0, -g)`` at the end of the step.
    """

    step: int
    n_candidates: int
    n_active: int
    iterations: int
    converged: bool
    mean_dvor: float
    quad_dv: float
    quad_dvr: float
    maxm_dv: float
    maxm_dvr: float
    max_overlap: float


def _pair_keys(c1: np.ndarray, c2: np.ndarray, n_particles: int) -> np.ndarray:
    # walls (c2 < 0) map to n_particles + wall index
    j = np.where(c2 >= 0, c2, n_particles - c2 - 1)
    return c1.astype(np.int64) * (n_particles + 1_000_000) + j


class ContactDynamics:
    """A Moreau–Jean contact-dynamics simulation of disks (2D) or spheres (3D).

    Parameters
    ----------
    position : array_like, shape (P, d)
        Centres, d = 2 (disks) or 3 (spheres).
    radius : array_like, shape (P,)
    dt : float
        Time step ``h``.
    density : float, default 1
        Mass density: disk mass ``rho pi R^2`` (per unit thickness), sphere
        mass ``rho 4/3 pi R^3``; moments of inertia ``m R^2/2`` (disk) and
        ``2 m R^2/5`` (sphere).  Ignored where ``mass`` is given.
    mass : array_like, shape (P,), optional
    mu : float, default 0.5
        Particle-particle friction coefficient (may be changed between steps).
    walls : sequence of Wall, optional
    gravity : array_like, shape (d,), optional
    theta : float, default 0.5
    alert : float, optional
        Alert distance for detection; default 0.1 of the smallest radius.
        It must exceed the largest relative approach in one step,
        ``h |U_N|``: a pair closer than that is not a candidate, and the
        overlap it then makes stays with the IQS law (the gap law pushes it
        apart at ``delta/h``).  :func:`granfabric.nscd.protocols.compact`
        chooses its approach steps so that nothing moves more than half of
        it.
    tol : float, default 1.666e-4
    norm : {"Quad", "Maxm"}, default "Quad"
    max_iter : int, default 2000
        Iteration cap of one Gauss–Seidel solve.
    min_iter : int, default 1
    check_every : int, default 1
        Convergence is checked on sweeps that are multiples of this.
    relax : float, default 1
        Relaxation factor in (0, 1].
    rng : numpy.random.Generator, optional
        Source of the random contact orders; ``np.random.default_rng(0)``
        when omitted (never the global RNG).
    lock_rotation : bool or array_like of bool, default False
        Particles whose rotation is locked (infinite moment of inertia).
    velocity, angular_velocity : array_like, optional
        Initial velocities; zero by default.
    ids : array_like of int, optional
        Particle ids written into frames; ``0..P-1`` by default.
    damping : float, default 0
        Viscous damping rate ``c`` (1/time) acting on the particles'
        translational and rotational velocities, ``m dv/dt = F - c m v``,
        integrated implicitly (free velocity ``(v + h F/m) / (1 + h c)``).
        Used to drain kinetic energy during sample preparation only; keep 0
        for the physics.
    signorini : {"IQS", "gap"}, default "IQS"
        How the gap enters Signorini's condition (see the module docstring):
        ``"IQS"`` (LMGC90 IQS_CLB, its usual law for granular media) never
        pushes overlaps apart; ``"gap"`` (GAP_SGR_CLB) also corrects the
        overlaps left by unconverged solves, at the price of receding
        velocities ``delta/h`` that keep a packing creeping (2,000 disks,
        frictionless compaction with the gap law throughout: not static
        after 6,000 steps; with IQS throughout: static in 2,943 steps).
        Both make impacts perfectly inelastic, for any theta.
    """

    def __init__(
        self,
        position,
        radius,
        *,
        dt: float,
        density: float = 1.0,
        mass=None,
        mu: float = 0.5,
        walls: Sequence[Wall] = (),
        gravity=None,
        theta: float = 0.5,
        alert: float | None = None,
        tol: float = 1.666e-4,
        norm: str = "Quad",
        max_iter: int = 2000,
        min_iter: int = 1,
        check_every: int = 1,
        relax: float = 1.0,
        rng: np.random.Generator | None = None,
        lock_rotation=False,
        velocity=None,
        angular_velocity=None,
        ids=None,
        damping: float = 0.0,
        signorini: str = "IQS",
    ):
        x = np.array(position, dtype=np.float64, order="C")
        if x.ndim != 2 or x.shape[1] not in (2, 3):
            raise NSCDError(f"position: expected shape (P, 2) or (P, 3), got {x.shape}")
        p, d = x.shape
        self.dim = d
        self.rd = 1 if d == 2 else 3
        r = np.array(radius, dtype=np.float64)
        if r.shape != (p,) or not (r > 0).all():
            raise NSCDError(f"radius: expected {p} positive radii, got shape {r.shape}")
        if not 0.5 <= theta <= 1.0:
            raise NSCDError(f"theta must lie in [0.5, 1], got {theta!r}")
        if norm not in ("Quad", "Maxm"):
            raise NSCDError(f"norm must be 'Quad' or 'Maxm', got {norm!r}")
        if not 0 < relax <= 1:
            raise NSCDError(f"relax must lie in (0, 1], got {relax!r}")
        if signorini not in ("IQS", "gap"):
            raise NSCDError(f"signorini must be 'IQS' or 'gap', got {signorini!r}")
        self.signorini = signorini
        self.x = x
        self.r = r
        if mass is None:
            m = density * (np.pi * r**2 if d == 2 else 4.0 / 3.0 * np.pi * r**3)
        else:
            m = np.array(mass, dtype=np.float64)
            if m.shape != (p,) or not (m > 0).all():
                raise NSCDError(f"mass: expected {p} positive masses")
        self.m = m
        self.inertia = (0.5 if d == 2 else 0.4) * m * r**2
        self.im = 1.0 / m
        lock = np.broadcast_to(np.asarray(lock_rotation, dtype=bool), (p,))
        self.ii = np.where(lock, 0.0, 1.0 / self.inertia)
        self.v = np.zeros((p, d)) if velocity is None else np.array(velocity, dtype=np.float64).reshape(p, d)
        self.w = (
            np.zeros((p, self.rd))
            if angular_velocity is None
            else np.array(angular_velocity, dtype=np.float64).reshape(p, self.rd)
        )
        self.ids = np.arange(p, dtype=np.int64) if ids is None else np.asarray(ids, dtype=np.int64)
        self.walls = list(walls)
        for wl in self.walls:
            if wl.point.shape != (d,) or wl.normal.shape != (d,):
                raise NSCDError(f"wall {wl.name!r}: point and normal must have {d} components")
        self.gravity = np.zeros(d) if gravity is None else np.array(gravity, dtype=np.float64)
        self.dt = float(dt)
        self.theta = float(theta)
        self.alert = 0.1 * float(r.min()) if alert is None else float(alert)
        self.mu = float(mu)
        self.tol = float(tol)
        self.norm = norm
        self.max_iter = int(max_iter)
        self.min_iter = int(min_iter)
        self.check_every = int(check_every)
        self.relax = float(relax)
        if not damping >= 0:
            raise NSCDError(f"damping must be >= 0, got {damping!r}")
        self.damping = float(damping)
        self.rng = np.random.default_rng(0) if rng is None else rng
        self.step_count = 0
        self.time = 0.0
        self.history: list[StepInfo] = []
        # contact state of the last step
        e = np.zeros(0, np.int64)
        self.c1, self.c2 = e, e.copy()
        self.P = np.zeros((0, d))
        self.normal = np.zeros((0, d))
        self.gap = np.zeros(0)
        self._keys = np.zeros(0, np.int64)
        self._r1 = self._r2 = np.zeros(0)
        self._xm = self.x.copy()
        self._ptm = np.array([wl.point for wl in self.walls]).reshape(len(self.walls), d)
        self.last: StepInfo | None = None

    # ------------------------------------------------------------ helpers
    @property
    def dt(self) -> float:
        """Time step ``h``.  Changing it rescales the stored impulses of the
        last step by ``h_new / h_old``, so that :meth:`contact_forces`,
        :meth:`wall_forces` and the next warm start keep the last step's
        forces (the impulses are forces times ``h``).
        """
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
        return self.x.shape[0]

    def _wall_arrays(self):
        nw = len(self.walls)
        d = self.dim
        pt = np.zeros((max(nw, 1), d))
        nm = np.zeros((max(nw, 1), d))
        vw = np.zeros(max(nw, 1))
        imw = np.zeros(max(nw, 1))
        for k, wl in enumerate(self.walls):
            pt[k] = wl.point
            nm[k] = wl.normal
            vw[k] = wl.velocity
            imw[k] = 1.0 / wl.mass if wl.mode == "force" else 0.0
        return pt, nm, vw, imw

    def detect(self, x: np.ndarray, wall_point: np.ndarray):
        """Candidate contacts at positions ``x``: pairs and particle-wall pairs
        whose gap is at most the alert distance (cKDTree, linear in P).
        """
        rmax = float(self.r.max())
        tree = cKDTree(x)
        pairs = tree.query_pairs(2.0 * rmax + self.alert, output_type="ndarray")
        if pairs.size:
            i, j = pairs[:, 0].astype(np.int64), pairs[:, 1].astype(np.int64)
            i, j = np.minimum(i, j), np.maximum(i, j)
            dist = np.linalg.norm(x[j] - x[i], axis=1)
            keep = dist - self.r[i] - self.r[j] <= self.alert
            i, j = i[keep], j[keep]
        else:
            i = j = np.zeros(0, np.int64)
        ci, cj = [i], [j]
        for k, wl in enumerate(self.walls):
            g = (x - wall_point[k]) @ wl.normal - self.r
            sel = np.flatnonzero(g <= self.alert).astype(np.int64)
            ci.append(sel)
            cj.append(np.full(sel.shape, -k - 1, np.int64))
        c1 = np.ascontiguousarray(np.concatenate(ci))
        c2 = np.ascontiguousarray(np.concatenate(cj))
        # canonical order (deterministic, independent of the tree)
        keys = _pair_keys(c1, c2, self.n_particles)
        o = np.argsort(keys, kind="stable")
        return c1[o], c2[o], keys[o]

    # --------------------------------------------------------------- step
    def step(self) -> StepInfo:
        """Advance one time step ``h``; returns (and records) its :class:`StepInfo`."""
        h, th, d = self.dt, self.theta, self.dim
        # free velocities (external forces constant over the step)
        v_old = self.v
        w_old = self.w
        pt, nm, vw_old, imw = self._wall_arrays()
        v = v_old + h * self.gravity[None, :]
        w = w_old.copy()
        if self.damping > 0:
            v /= 1.0 + h * self.damping
            w /= 1.0 + h * self.damping
        vw = vw_old.copy()
        for k, wl in enumerate(self.walls):
            if wl.mode == "force":
                vw[k] = (vw_old[k] + h * wl.force / wl.mass) / (1.0 + h * wl.damping)
        # intermediate configuration
        xm = self.x + h * (1.0 - th) * v_old
        ptm = pt + h * (1.0 - th) * vw_old[:, None] * nm
        c1, c2, keys = self.detect(xm, ptm)
        nc = c1.shape[0]
        nrm = np.empty((nc, d))
        gap = np.empty(nc)
        r1 = np.empty(nc)
        r2 = np.empty(nc)
        K.contact_geometry(d, c1, c2, xm, self.r, ptm, nm, nrm, gap, r1, r2)
        # diagonal Delassus blocks
        j = np.maximum(c2, 0)
        isw = c2 < 0
        im2 = np.where(isw, imw[np.where(isw, -c2 - 1, 0)], self.im[j])
        ii2 = np.where(isw, 0.0, self.ii[j])
        wnn = self.im[c1] + im2
        wtt = self.im[c1] + np.where(isw, 0.0, self.im[j]) + r1**2 * self.ii[c1] + r2**2 * ii2
        wall_mu = np.array([wl.mu for wl in self.walls] or [0.0])
        mu = np.where(isw, wall_mu[np.where(isw, -c2 - 1, 0)], self.mu)
        # Signorini offset on the normal velocity (LMGC90's covfreen): IQS_CLB
        # lets an open contact close by its gap over one step but never
        # pushes an overlap apart; GAP_SGR_CLB also corrects overlaps.
        goff = (np.maximum(gap, 0.0) if self.signorini == "IQS" else gap) / h
        # warm start: previous impulses matched by pair key
        P = np.zeros((nc, d))
        if self._keys.size and nc:
            pos = np.searchsorted(self._keys, keys)
            posc = np.minimum(pos, self._keys.size - 1)
            hit = self._keys[posc] == keys
            P[hit] = self.P[posc[hit]]
        # the local problem of this step, kept for export (see delassus_problem)
        self._free = (v.copy(), w.copy(), vw.copy(), goff, mu, imw, nm)
        if nc:
            K.apply_all(d, c1, c2, nrm, r1, r2, v, w, vw, self.im, self.ii, imw, nm, P)
        order = self.rng.permutation(nc).astype(np.int64)
        stats = K.gauss_seidel(
            d,
            order,
            c1,
            c2,
            nrm,
            goff,
            r1,
            r2,
            wnn,
            wtt,
            mu,
            P,
            v,
            w,
            vw,
            self.im,
            self.ii,
            imw,
            nm,
            self.relax,
            self.tol,
            self.min_iter,
            self.max_iter,
            self.check_every,
            0 if self.norm == "Quad" else 1,
        )
        # positions
        self.x = xm + h * th * v
        self.v = v
        self.w = w
        for k, wl in enumerate(self.walls):
            if wl.mode == "force":
                wl.velocity = float(vw[k])
            wl.point = ptm[k] + h * th * wl.velocity * wl.normal
        self.c1, self.c2, self._keys, self.P = c1, c2, keys, P
        self.normal, self.gap, self._r1, self._r2 = nrm, gap, r1, r2
        self._xm = xm
        self._ptm = ptm[: len(self.walls)]
        self.step_count += 1
        self.time += h
        ov = self.max_overlap()
        info = StepInfo(
            step=self.step_count,
            n_candidates=nc,
            n_active=int(stats[K.STAT_N_ACTIVE]),
            iterations=int(stats[K.STAT_ITER]),
            converged=bool(stats[K.STAT_CONVERGED]),
            mean_dvor=float(stats[K.STAT_MEAN_DVOR]),
            quad_dv=float(stats[K.STAT_QUAD_DV]),
            quad_dvr=float(stats[K.STAT_QUAD_DVR]),
            maxm_dv=float(stats[K.STAT_MAXM_DV]),
            maxm_dvr=float(stats[K.STAT_MAXM_DVR]),
            max_overlap=ov,
        )
        self.last = info
        self.history.append(info)
        return info

    def run(self, n_steps: int, *, on_nonconvergence: str = "warn") -> list[StepInfo]:
        """Advance ``n_steps`` steps; warn (or raise, or ignore) once if any
        step did not converge.  Returns the steps' records.
        """
        out = [self.step() for _ in range(int(n_steps))]
        report_nonconvergence(out, on_nonconvergence)
        return out

    # --------------------------------------------------------- diagnostics
    def max_overlap(self) -> float:
        """Largest interpenetration at the current positions among the last
        step's candidate contacts (0 when none overlap).
        """
        if self.c1.size == 0:
            return 0.0
        nc = self.c1.size
        nrm = np.empty((nc, self.dim))
        gap = np.empty(nc)
        r1 = np.empty(nc)
        r2 = np.empty(nc)
        pt, nm, _, _ = self._wall_arrays()
        K.contact_geometry(self.dim, self.c1, self.c2, self.x, self.r, pt, nm, nrm, gap, r1, r2)
        return float(max(0.0, -gap.min()))

    @property
    def contact_forces(self) -> np.ndarray:
        """Contact forces ``f = P / h`` of the last step, shape (N, d), by body 1 on body 2."""
        return self.P / self.dt

    def wall_forces(self) -> np.ndarray:
        """Total force exerted by the particles on each wall, shape (W, d)."""
        f = np.zeros((len(self.walls), self.dim))
        isw = self.c2 < 0
        if isw.any():
            np.add.at(f, -self.c2[isw] - 1, self.P[isw] / self.dt)
        return f

    def kinetic_energy(self) -> float:
        """Translational plus rotational kinetic energy of the particles."""
        rot = self.inertia[:, None] * self.w**2
        rot = np.where(self.ii[:, None] > 0, rot, 0.0)
        return float(0.5 * (self.m[:, None] * self.v**2).sum() + 0.5 * rot.sum())


def delassus_problem(sim: ContactDynamics):
    """The last step's contact problem as ``u = W r + q`` in local coordinates.

    Returns ``(W, q, mu, r)``: ``W`` a ``scipy.sparse.csr_matrix`` of shape
    ``(dN, dN)`` (``W = H^T M^-1 H``, blocks ordered ``[n, t]`` in 2D and
    ``[n, t1, t2]`` in 3D), ``q = H^T v_free`` plus the Signorini offset ``g~/h`` on the
    normal rows, the friction coefficients and the solver's impulses ``r``
    in the same local coordinates.  Signorini: ``u_N >= 0, r_N >= 0,
    u_N r_N = 0``; Coulomb ``|r_T| <= mu r_N`` (Siconos' convention).
    Velocity-controlled walls enter ``q`` only; force-controlled walls are
    degrees of freedom like particles.
    """
    import scipy.sparse as sp

    d, p = sim.dim, sim.n_particles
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


def report_nonconvergence(steps: Sequence[StepInfo], mode: str = "warn") -> int:
    """Count unconverged steps; warn, raise or stay silent according to ``mode``.

    Returns the number of unconverged steps.
    """
    bad = [s.step for s in steps if not s.converged]
    if bad and mode != "ignore":
        msg = (
            f"{len(bad)} of {len(steps)} time steps stopped at the Gauss-Seidel iteration cap "
            f"without converging (first: step {bad[0]}); raise max_iter or loosen tol"
        )
        if mode == "raise":
            raise NSCDError(msg)
        if mode != "warn":
            raise NSCDError(f"on_nonconvergence must be 'warn', 'raise' or 'ignore', got {mode!r}")
        warnings.warn(msg, NSCDConvergenceWarning, stacklevel=3)
    return len(bad)
