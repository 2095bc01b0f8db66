r"""Moreau–Jean non-smooth contact dynamics for rigid disks (2D) and spheres (3D).

The method (Moreau 1988, Jean 1999; as implemented in LMGC90)
----------------------------------------------------------------
Rigid bodies with velocities ``v`` (translational, ``d`` components) and
``omega`` (rotational: 1 in 2D, 3 in 3D) are advanced by the theta-method
(``0.5 <= theta <= 1``) with time step ``h``:

.. math::

    M (v_{i+1} - v_i) = h [(1-\theta) F_i + \theta F_{i+1}] + H P,
    \qquad q_{i+1} = q_i + h [(1-\theta) v_i + \theta v_{i+1}].

The contact problem is posed in the intermediate configuration
``q_m = q_i + h (1 - theta) v_i`` so that ``q_{i+1} = q_m + h theta v_{i+1}``.
Contacts are detected on ``q_m`` (all pairs closer than an alert distance).
For each candidate contact the local relative velocity is
``U = U_free + W P`` (``W = H^T M^-1 H``, the Delassus operator) and the
impulses satisfy Signorini's condition in velocity, with the gap ``g_m`` of
``q_m`` entering as an offset ``g/h`` (LMGC90's ``covfreen``), and Coulomb's
law:

.. math::

    U_N + \tilde g/h \ge 0,\quad P_N \ge 0,\quad
    (U_N + \tilde g/h) P_N = 0;\qquad
    |P_T| \le \mu P_N,\ U_T = -\lambda P_T,\ \lambda \ge 0,\
    \lambda (\mu P_N - |P_T|) = 0,

with ``g~ = max(g_m, 0)`` (``signorini="IQS"``, LMGC90's IQS_CLB, the
"inelastic quasi-shock": an open contact may close by its gap within the
step, an overlap is never pushed apart; the default) or ``g~ = g_m``
(``signorini="gap"``, LMGC90's GAP_SGR_CLB: the same for open contacts, and an
overlap ``delta`` is halved in one step (theta = 1/2) by a receding velocity
``delta/h``).  Both make impacts perfectly inelastic: with
``q_{i+1} = q_m + h theta v_{i+1}`` a contact that closes in a step ends it
with a gap ``(1 - theta) g_m`` and a predicted gap of zero at the next, where
``U_N >= 0`` stops it.  (An offset ``g_m/(h theta)`` would land the
contact on ``g = 0`` still approaching and make it rebound at up to the
impact speed when theta = 1/2.)

The problem is solved by non-linear Gauss–Seidel (NLGS) over contacts in a
random order (drawn once per step from the caller's ``numpy`` Generator).
For disks and spheres the normal passes through both centres, so the local
block ``W_kk`` is diagonal with

.. math::

    W_{NN} = 1/m_1 + 1/m_2, \qquad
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

Modules
-------
:mod:`~granfabric.nscd.bodies` (disks and spheres: mass, inertia),
:mod:`~granfabric.nscd.detection` (candidate contacts),
:mod:`~granfabric.nscd.laws` (Signorini offset, friction coefficients),
:mod:`~granfabric.nscd.delassus` (the operator ``W``),
:mod:`~granfabric.nscd.walls` (boundary conditions),
:mod:`granfabric.nscd._kernels` (the compiled Gauss–Seidel sweeps) and this
module, the time stepper :class:`ContactDynamics`.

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
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from ..errors import NSCDConvergenceWarning, NSCDError
from . import _kernels as K
from . import bodies
from ._checks import as_float, as_float_array, check_rng
from .delassus import FreeState, contact_velocities, delassus_problem, diagonal_blocks, natural_residual
from .detection import candidate_contacts
from .laws import (
    COHESION_RULES,
    SIGNORINI_LAWS,
    cohesion_impulse,
    contact_cohesion,
    contact_friction,
    signorini_offset,
)
from .walls import Wall, wall_arrays

if TYPE_CHECKING:
    from .cell import Cell

__all__ = [
    "ContactDynamics",
    "NSCDConvergenceWarning",
    "NSCDError",
    "StepInfo",
    "Wall",
    "capped_share",
    "delassus_problem",
    "report_nonconvergence",
]

_NORMS = ("Quad", "Maxm")
_SOLVERS = ("nlgs", "apgd", "hybrid")
_ON_NONCONVERGENCE = ("warn", "raise", "ignore")


@dataclasses.dataclass(frozen=True)
class StepInfo:
    """Solver record of one time step.

    Attributes
    ----------
    step : int
    n_candidates : int
        Contacts handed to the Gauss–Seidel solver (within the alert distance).
    n_active : int
        Force-carrying contacts (``P_N > 0``; ``P_N != 0`` under the
        cohesive law) at the last check.
    iterations : int
        Gauss–Seidel sweeps performed (iterations with ``solver="apgd"``;
        sweeps plus iterations with ``solver="hybrid"``).
    converged : bool
        False when the iteration cap was reached first.
    mean_dvor, quad_dv, quad_dvr, maxm_dv, maxm_dvr : float
        LMGC90 convergence measures at the last check (already divided by
        ``tol``: converged means below 1); NaN with ``solver="apgd"`` and
        when ``solver="hybrid"`` kept APGD's impulses.
    max_overlap : float
        Largest interpenetration ``max(0, -g)`` at the end of the step.
    residual : float
        Natural-map residual of the step's solution relative to the free
        velocities, ``|P - proj_K(P - U - mu |U_T| n)| / |q|`` over the
        candidate contacts
        (:func:`~granfabric.nscd.delassus.natural_residual`; the measure of
        ``benchmarks/bench_nscd.py`` and Siconos): unlike the LMGC90
        measures, which compare two sweeps, it is zero only at a solution of
        Signorini-Coulomb.  NaN for records made without it.
    finished_by : {"nlgs", "apgd"}
        The method whose impulses the step kept (with ``solver="hybrid"``:
        ``"apgd"`` after a handover, unless the gradient ended at a larger
        residual than the sweeps had, :mod:`granfabric.nscd._hybrid`).
    nlgs_sweeps, apgd_iterations : int
        The work of each method in the step (``iterations`` is their sum).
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
    residual: float = float("nan")
    finished_by: str = "nlgs"
    nlgs_sweeps: int = 0
    apgd_iterations: int = 0

    @classmethod
    def from_stats(
        cls,
        stats: np.ndarray,
        *,
        step: int,
        n_candidates: int,
        max_overlap: float,
        residual: float,
        solver: str = "nlgs",
        record: tuple[str, int, int] | None = None,
    ) -> StepInfo:
        """The record of a step from the kernel's convergence record ``stats`` (the ``STAT_*`` indices).

        ``record``: ``(finished_by, nlgs_sweeps, apgd_iterations)`` of a
        ``solver="hybrid"`` step; otherwise the one ``solver`` did all of
        ``stats``' iterations.
        """
        its = int(stats[K.STAT_ITER])
        if record is None:
            record = (solver, its, 0) if solver == "nlgs" else (solver, 0, its)
        return cls(
            step=step,
            n_candidates=n_candidates,
            n_active=int(stats[K.STAT_N_ACTIVE]),
            iterations=int(stats[K.STAT_ITER]),
            converged=bool(stats[K.STAT_CONVERGED]),
            mean_dvor=float(stats[K.STAT_MEAN_DVOR]),
            quad_dv=float(stats[K.STAT_QUAD_DV]),
            quad_dvr=float(stats[K.STAT_QUAD_DVR]),
            maxm_dv=float(stats[K.STAT_MAXM_DV]),
            maxm_dvr=float(stats[K.STAT_MAXM_DVR]),
            max_overlap=max_overlap,
            residual=residual,
            finished_by=record[0],
            nlgs_sweeps=int(record[1]),
            apgd_iterations=int(record[2]),
        )

    @property
    def capped(self) -> bool:
        """True when the solve stopped at the iteration cap (``not converged``)."""
        return not self.converged


class _Candidates(NamedTuple):
    """Candidate contacts of one step and their geometry at ``q_m``."""

    c1: np.ndarray
    c2: np.ndarray
    keys: np.ndarray
    normal: np.ndarray
    gap: np.ndarray
    r1: np.ndarray
    r2: np.ndarray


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
        Particle masses, instead of the density's.
    mu : float, default 0.5
        Particle-particle friction coefficient (may be changed between steps).
    walls : sequence of Wall, optional
        Plane walls (:class:`~granfabric.nscd.walls.Wall`).
    gravity : array_like, shape (d,), optional
        Acceleration of gravity; none by default.
    theta : float, default 0.5
        The theta of the time integration, in [0.5, 1].
    alert : float, optional
        Alert distance for detection; default 0.1 of the smallest radius.
        It must exceed the largest relative approach in one step,
        ``h |U_N|``: a pair closer than that is not a candidate, and the
        overlap it then makes stays with the IQS law (the gap law pushes it
        apart at ``delta/h``).  :func:`granfabric.nscd.protocols.compact`
        chooses its approach steps so that nothing moves more than half of
        it.
    tol : float, default 1.666e-4
        Gauss–Seidel tolerance (LMGC90's).
    norm : {"Quad", "Maxm"}, default "Quad"
        Convergence norm (see :func:`granfabric.nscd._kernels.gauss_seidel`).
    max_iter : int, default 2000
        Iteration cap of one Gauss–Seidel solve.
    min_iter : int, default 1
        Sweeps before the first convergence check.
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
    cell : granfabric.nscd.cell.Cell, optional
        A periodic cell (no walls then): contacts through the nearest
        periodic images, the velocities ``velocity`` are fluctuations about
        the cell's mean flow ``L (x - origin)``, and the cell deforms with
        ``L`` under its stress servo (:mod:`granfabric.nscd.cell`).  The
        cell object is advanced in place.  Without one, the wall path is
        unchanged.
    solver : {"nlgs", "apgd"}, default "nlgs"
        The contact solver.  ``"nlgs"``: the Gauss–Seidel sweeps above,
        with LMGC90's convergence test (``tol``, ``norm``, ``min_iter``,
        ``check_every``, ``relax``).  ``"apgd"``: the accelerated projected
        gradient with De Saxcé's fixed point of
        :mod:`granfabric.nscd._apgd` (block-Jacobi preconditioned, ``W``
        applied through the body resultants); it stops when the
        natural-map residual (:attr:`StepInfo.residual`) is at most
        ``tol``, checked every ``check_every`` iterations, at most
        ``max_iter`` iterations (``norm``, ``min_iter`` and ``relax`` are
        not used, and the LMGC90 measures of its :class:`StepInfo` are
        NaN).  It draws nothing from ``rng``.  Not available with a
        ``cell`` (the periodic sweeps are Gauss–Seidel).  ``"hybrid"``
        (:mod:`granfabric.nscd._hybrid`): the ``"nlgs"`` solve, bit for bit
        where its sweeps meet LMGC90's test, but when the natural-map
        residual has not dropped by ``1/stall_drop`` over ``stall_sweeps``
        sweeps the sweeps hand their impulses to ``"apgd"``, which stops on
        the natural-map residual at ``tol``; ``max_iter`` bounds sweeps and
        iterations together, and :class:`StepInfo` says which method
        finished and the work of each.  Not available with a ``cell``
        either.
    stall_sweeps : int, default 500
        ``solver="hybrid"``: the span, in sweeps, over which the residual
        must drop by ``1/stall_drop`` for the sweeps to go on.
    stall_drop : float, default 0.5
        ``solver="hybrid"``: that factor, in (0, 1).
    cohesion : float, optional
        Adhesion between particles (the cohesive law of
        :mod:`granfabric.nscd.laws`, LMGC90's IQS_WET_DS_CLB): with
        ``cohesion_rule="constant"`` the adhesion force ``f_c >= 0`` (units of
        force, per unit thickness in 2D); with ``"scaled"`` the strength ``c``
        of ``f_c = c (4 R*)^(d-1)``, ``R* = R_1 R_2/(R_1 + R_2)``
        (:func:`~granfabric.nscd.laws.contact_cohesion`).  A contact within
        the cohesion range then obeys Signorini on ``P_N + h f_c`` and
        Coulomb on ``|P_T| <= mu (P_N + h f_c)``: it holds tension down to
        ``f_n = -f_c``.  None or 0 (with ``wall_cohesion`` 0): the plain law,
        through exactly the code (and results) of a run without cohesion.
    cohesion_rule : {"constant", "scaled"}, default "constant"
    wall_cohesion : float, default 0
        Adhesion force ``f_c`` of particle-wall contacts.
    cohesion_range : float, default 0
        Largest gap ``g_m`` (at the intermediate configuration) at which a
        contact is cohesive: 0 for touching contacts only.  At most the
        alert distance (a pair beyond it is not a candidate contact).  The
        gap is that of ``q_m``, where a contact receding at ``v`` appears
        ``h (1 - theta) v`` further apart than at the start of the step, and
        an inexact solve leaves openings of the order of its tolerance: a
        range of 0 breaks bonds on such round-off; take it larger than
        both (the shear protocols use ``1e-3 <d>``).
    cohesion_breakable : bool, default False
        False: the reversible law (IQS_WET_DS_CLB), every contact within the
        range is cohesive.  True: LMGC90's xQS_WET_DS_CLB, bonds that break
        stay broken: the contacts within the range at the first step with
        cohesion are bonded, a bond breaks when its contact leaves the
        range, and no new bond forms (:attr:`bonds`).  The law holds with
        walls and in a periodic cell (one Gauss–Seidel kernel for both,
        :func:`granfabric.nscd._kernels.gauss_seidel`) and with
        ``solver="apgd"`` (through the shifted impulse ``P + P_c n``).

    Raises
    ------
    NSCDError
        For arrays of the wrong shape or not numeric, non-positive radii,
        masses, density, ``dt``, ``alert`` or ``tol``, a negative ``mu`` or
        ``damping``, ``theta``, ``relax``, ``max_iter`` or ``check_every``
        out of range, an unknown ``norm``, ``signorini`` or ``solver``,
        ``stall_sweeps`` below 1 or ``stall_drop`` outside (0, 1), walls
        of another dimension, a ``cell`` that is not a
        :class:`~granfabric.nscd.cell.Cell` of the particles' dimension,
        has a non-periodic axis or comes with walls, ``solver="apgd"`` or
        ``"hybrid"`` with a ``cell``, a negative or non-finite ``cohesion``,
        ``wall_cohesion`` or ``cohesion_range``, a ``cohesion_range`` beyond
        the alert distance, or an unknown ``cohesion_rule``.
    InputTypeError
        If ``rng`` is not a :class:`numpy.random.Generator`.

    Attributes
    ----------
    x, v, w : ndarray
        Positions (P, d), velocities (P, d) and angular velocities (P, 1)
        in 2D or (P, 3) in 3D, at the end of the last step.
    r, m, inertia : ndarray, shape (P,)
        Radii, masses and moments of inertia.
    c1, c2, P, normal, gap : ndarray
        The last step's candidate contacts: bodies, impulses (N, d),
        normals (N, d) and gaps (N,) at the intermediate configuration.
    history : list of StepInfo
        One record per step.
    last : StepInfo or None
        The last step's record.
    """

    def __init__(
        self,
        position: ArrayLike,
        radius: ArrayLike,
        *,
        dt: float,
        density: float = 1.0,
        mass: ArrayLike | None = None,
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
        cell: Cell | None = None,
        solver: str = "nlgs",
        stall_sweeps: int = 500,
        stall_drop: float = 0.5,
        cohesion: float | None = None,
        cohesion_rule: str = "constant",
        wall_cohesion: float = 0.0,
        cohesion_range: float = 0.0,
        cohesion_breakable: bool = False,
    ) -> None:
        x = as_float_array("position", position)
        if x.ndim != 2 or x.shape[1] not in (2, 3):
            raise NSCDError(f"position: expected shape (P, 2) or (P, 3), got {x.shape}")
        p, d = x.shape
        self.dim = d
        self.rd = bodies.rotational_dofs(d)
        r = as_float_array("radius", radius)
        if r.shape != (p,) or not (r > 0).all():
            raise NSCDError(f"radius: expected {p} positive radii, got shape {r.shape}")
        theta, relax, mu, tol, damping = (
            as_float(name, value)
            for name, value in (("theta", theta), ("relax", relax), ("mu", mu), ("tol", tol), ("damping", damping))
        )
        alert = None if alert is None else as_float("alert", alert)
        if not 0.5 <= theta <= 1.0:
            raise NSCDError(f"theta must lie in [0.5, 1], got {theta!r}")
        if norm not in _NORMS:
            raise NSCDError(f"norm must be 'Quad' or 'Maxm', got {norm!r}")
        if not 0 < relax <= 1:
            raise NSCDError(f"relax must lie in (0, 1], got {relax!r}")
        if solver not in _SOLVERS:
            raise NSCDError(f"solver must be 'nlgs', 'apgd' or 'hybrid', got {solver!r}")
        if signorini not in SIGNORINI_LAWS:
            raise NSCDError(f"signorini must be 'IQS' or 'gap', got {signorini!r}")
        if not mu >= 0:
            raise NSCDError(f"mu must be >= 0, got {mu!r}")
        if not tol > 0:
            raise NSCDError(f"tol must be positive, got {tol!r}")
        if alert is not None and not alert > 0:
            raise NSCDError(f"alert must be positive, got {alert!r}")
        try:
            max_iter, min_iter, check_every = int(max_iter), int(min_iter), int(check_every)
        except (TypeError, ValueError) as exc:
            raise NSCDError(f"max_iter, min_iter, check_every: expected integers, got {exc}") from exc
        if not (max_iter >= 1 and check_every >= 1):
            raise NSCDError(f"max_iter and check_every must be >= 1, got {max_iter!r} and {check_every!r}")
        if not damping >= 0:
            raise NSCDError(f"damping must be >= 0, got {damping!r}")
        self._stall_sweeps, self._stall_drop = _check_stall(stall_sweeps, stall_drop)
        self.signorini = signorini
        self._solver = solver
        self.x = x
        self.r = r
        if mass is None:
            density = as_float("density", density)
            if not density > 0:
                raise NSCDError(f"density must be positive, got {density!r}")
            m = bodies.mass(r, d, density)
        else:
            m = as_float_array("mass", mass)
            if m.shape != (p,) or not (m > 0).all():
                raise NSCDError(f"mass: expected {p} positive masses")
        self.m = m
        self.inertia = bodies.moment_of_inertia(m, r, d)
        self.im = 1.0 / m
        try:
            lock = np.broadcast_to(np.asarray(lock_rotation, dtype=bool), (p,))
        except ValueError as exc:
            raise NSCDError(f"lock_rotation: expected a bool or {p} bools, got {lock_rotation!r}") from exc
        self.ii = np.where(lock, 0.0, 1.0 / self.inertia)
        self.v = np.zeros((p, d)) if velocity is None else as_float_array("velocity", velocity, (p, d))
        self.w = (
            np.zeros((p, self.rd))
            if angular_velocity is None
            else as_float_array("angular_velocity", angular_velocity, (p, self.rd))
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
            if wl.point.shape != (d,) or wl.normal.shape != (d,):
                raise NSCDError(f"wall {wl.name!r}: point and normal must have {d} components")
        self.gravity = np.zeros(d) if gravity is None else as_float_array("gravity", gravity, (d,))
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
        self.damping = float(damping)
        self.rng = check_rng(rng)
        self.set_cohesion(
            cohesion,
            rule=cohesion_rule,
            wall_cohesion=wall_cohesion,
            cohesion_range=cohesion_range,
            breakable=cohesion_breakable,
        )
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
        self._free: FreeState | None = None
        self._pc: np.ndarray | None = None
        self._record: tuple[str, int, int] | None = None  # the hybrid solver's (finished_by, sweeps, iterations)
        self.last: StepInfo | None = None
        self.cell = _check_cell(cell, self) if cell is not None else None
        _check_solver_in_cell(solver, self.cell)

    @property
    def solver(self) -> str:
        """The contact solver, ``"nlgs"``, ``"apgd"`` or ``"hybrid"``; set it to switch (checked as in the constructor)."""
        return self._solver

    @solver.setter
    def solver(self, value: str) -> None:
        if value not in _SOLVERS:
            raise NSCDError(f"solver must be 'nlgs', 'apgd' or 'hybrid', got {value!r}")
        _check_solver_in_cell(value, self.cell)
        self._solver = value

    @property
    def stall_sweeps(self) -> int:
        """The hybrid solver's stall window in sweeps (checked when set)."""
        return self._stall_sweeps

    @stall_sweeps.setter
    def stall_sweeps(self, value: int) -> None:
        self._stall_sweeps, _ = _check_stall(value, self._stall_drop)

    @property
    def stall_drop(self) -> float:
        """The factor the hybrid's residual must drop by over ``stall_sweeps`` (checked when set)."""
        return self._stall_drop

    @stall_drop.setter
    def stall_drop(self, value: float) -> None:
        _, self._stall_drop = _check_stall(self._stall_sweeps, value)

    def __setstate__(self, state: dict) -> None:
        # simulations pickled before solver and the stall settings became checked properties
        for name in ("solver", "stall_sweeps", "stall_drop"):
            if name in state:
                state[f"_{name}"] = state.pop(name)
        state.setdefault("_stall_sweeps", 500)
        state.setdefault("_stall_drop", 0.5)
        self.__dict__.update(state)

    def set_cohesion(
        self,
        cohesion: float | None,
        *,
        rule: str = "constant",
        wall_cohesion: float = 0.0,
        cohesion_range: float = 0.0,
        breakable: bool = False,
    ) -> None:
        """Set the cohesive law's parameters (the ``cohesion*`` arguments of the class), from the next step on.

        With ``breakable`` the bonds are (re)made at the next step: every
        contact then within the range.

        Raises
        ------
        NSCDError
            For a negative or non-finite value, an unknown ``rule`` or a
            ``cohesion_range`` beyond the alert distance.
        """
        fc = 0.0 if cohesion is None else as_float("cohesion", cohesion)
        fw = as_float("wall_cohesion", wall_cohesion)
        gc = as_float("cohesion_range", cohesion_range)
        for name, value in (("cohesion", fc), ("wall_cohesion", fw), ("cohesion_range", gc)):
            if not (np.isfinite(value) and value >= 0):
                raise NSCDError(f"{name} must be a finite number >= 0, got {value!r}")
        if rule not in COHESION_RULES:
            raise NSCDError(f"cohesion_rule must be 'constant' or 'scaled', got {rule!r}")
        if gc > self.alert:
            raise NSCDError(
                f"cohesion_range ({gc!r}) exceeds the alert distance ({self.alert!r}): "
                "pairs that far apart are not candidate contacts; raise alert"
            )
        self.cohesion = None if cohesion is None else fc
        self.cohesion_rule = rule
        self.wall_cohesion = fw
        self.cohesion_range = gc
        self.cohesion_breakable = bool(breakable)
        self._bonds: np.ndarray | None = None

    @property
    def cohesive(self) -> bool:
        """True when the cohesive law is in force (``cohesion`` or ``wall_cohesion`` non-zero)."""
        return bool(self.cohesion) or self.wall_cohesion > 0

    @property
    def bonds(self) -> np.ndarray | None:
        """Pair keys of the intact bonds after the last step (breakable cohesion only; None otherwise)."""
        return self._bonds if self.cohesion_breakable else None

    @property
    def cohesion_impulses(self) -> np.ndarray:
        """The last step's cohesion impulses ``P_c = h f_c`` (0 outside the range), shape (N,).

        Zeros without cohesion.
        """
        return np.zeros(self.c1.shape[0]) if self._pc is None else self._pc

    # ------------------------------------------------------------ helpers
    @property
    def dt(self) -> float:
        """Time step ``h``.

        Changing it rescales the stored impulses of the last step by
        ``h_new / h_old``, so that :meth:`contact_forces`, :meth:`wall_forces`
        and the next warm start keep the last step's forces (the impulses are
        forces times ``h``).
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
        """Number of particles ``P``."""
        return self.x.shape[0]

    def detect(self, x: np.ndarray, wall_point: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Candidate contacts at positions ``x`` and wall points ``wall_point``.

        Pairs and particle-wall pairs whose gap is at most the alert
        distance, as ``(c1, c2, keys)``
        (:func:`granfabric.nscd.detection.candidate_contacts`).
        """
        return candidate_contacts(x, self.r, self.alert, wall_point, [wl.normal for wl in self.walls])

    # --------------------------------------------------------------- step
    def step(self) -> StepInfo:
        """Advance one time step ``h``; returns (and records) its :class:`StepInfo`."""
        if self.cell is not None:
            return _periodic_step(self)
        h, th = self.dt, self.theta
        pt, nm, vw_old, imw = wall_arrays(self.walls, self.dim)
        v, w, vw = self._free_velocities(vw_old)
        # intermediate configuration q_m = q_i + h (1 - theta) v_i
        xm = self.x + h * (1.0 - th) * self.v
        ptm = pt + h * (1.0 - th) * vw_old[:, None] * nm
        cand = self._candidates(xm, ptm, nm)
        self._record = None
        P, stats, residual = self._solve(cand, v, w, vw, imw, nm)
        # q_{i+1} = q_m + h theta v_{i+1}
        self.x = xm + h * th * v
        self.v = v
        self.w = w
        for k, wl in enumerate(self.walls):
            if wl.mode == "force":
                wl.velocity = float(vw[k])
            wl.point = ptm[k] + h * th * wl.velocity * wl.normal
        self.c1, self.c2, self._keys, self.P = cand.c1, cand.c2, cand.keys, P
        self.normal, self.gap, self._r1, self._r2 = cand.normal, cand.gap, cand.r1, cand.r2
        self._xm = xm
        self._ptm = ptm[: len(self.walls)]
        self.step_count += 1
        self.time += h
        info = StepInfo.from_stats(
            stats,
            step=self.step_count,
            n_candidates=cand.c1.shape[0],
            max_overlap=self.max_overlap(),
            residual=residual,
            solver="apgd" if self.solver == "apgd" else "nlgs",
            record=self._record,
        )
        self.last = info
        self.history.append(info)
        return info

    def _free_velocities(self, vw_old: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Velocities at the end of the step without contact impulses (gravity, damping, wall forces)."""
        h = self.dt
        v = self.v + h * self.gravity[None, :]
        w = self.w.copy()
        if self.damping > 0:
            v /= 1.0 + h * self.damping
            w /= 1.0 + h * self.damping
        vw = vw_old.copy()
        for k, wl in enumerate(self.walls):
            if wl.mode == "force":
                vw[k] = (vw_old[k] + h * wl.force / wl.mass) / (1.0 + h * wl.damping)
        return v, w, vw

    def _candidates(self, xm: np.ndarray, ptm: np.ndarray, nm: np.ndarray) -> _Candidates:
        """Detection and contact geometry at the intermediate configuration."""
        c1, c2, keys = self.detect(xm, ptm)
        nc = c1.shape[0]
        nrm = np.empty((nc, self.dim))
        gap = np.empty(nc)
        r1 = np.empty(nc)
        r2 = np.empty(nc)
        K.contact_geometry(self.dim, c1, c2, xm, self.r, ptm, nm, nrm, gap, r1, r2)
        return _Candidates(c1, c2, keys, nrm, gap, r1, r2)

    def _warm_start(self, keys: np.ndarray) -> np.ndarray:
        """The previous step's impulses of the contacts that persist (matched by pair key), zero elsewhere."""
        nc = keys.shape[0]
        P = np.zeros((nc, self.dim))
        if self._keys.size and nc:
            pos = np.searchsorted(self._keys, keys)
            posc = np.minimum(pos, self._keys.size - 1)
            hit = self._keys[posc] == keys
            P[hit] = self.P[posc[hit]]
        return P

    def _solve(
        self, cand: _Candidates, v: np.ndarray, w: np.ndarray, vw: np.ndarray, imw: np.ndarray, nm: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, float]:
        """Solve the step's contact problem from the free velocities (updated in place).

        Returns the impulses, the Gauss–Seidel statistics and the natural-map
        residual of the solution.
        """
        d = self.dim
        c1, c2, _, nrm, gap, r1, r2 = cand
        nc = c1.shape[0]
        wnn, wtt = diagonal_blocks(c1, c2, r1, r2, self.im, self.ii, imw)
        mu = contact_friction(c2, self.mu, np.array([wl.mu for wl in self.walls] or [0.0]))
        goff = signorini_offset(gap, self.dt, self.signorini)
        P = self._warm_start(cand.keys)
        # the local problem of this step, kept for export (see delassus_problem)
        self._free = FreeState(v.copy(), w.copy(), vw.copy(), goff, mu, imw, nm)
        pc = self._cohesion_impulses(cand.keys, gap, c2, r1, r2)
        if self.solver == "apgd":
            return self._solve_apgd(cand, P, pc, v, w, vw, wnn, wtt, goff, mu, imw, nm)
        if self.solver == "hybrid":
            from ._hybrid import hybrid_solve

            P, stats, residual, self._record = hybrid_solve(self, cand, P, pc, v, w, vw, wnn, wtt, goff, mu, imw, nm)
            return P, stats, residual
        if nc:
            K.apply_all(d, c1, c2, nrm, r1, r2, v, w, vw, self.im, self.ii, imw, nm, P)
        order = self.rng.permutation(nc).astype(np.int64)
        no_cell = np.zeros((d, d))
        stats = K.gauss_seidel(
            d, order, c1, c2, nrm, goff, r1, r2, wnn, wtt, mu, P, v, w, vw, self.im, self.ii, imw, nm,
            self.relax, self.tol, self.min_iter, self.max_iter, self.check_every, 0 if self.norm == "Quad" else 1,
            np.zeros(nc) if pc is None else pc, False, np.zeros((1, d)), no_cell, no_cell,
        )  # fmt: skip
        return P, stats, self._residual(cand, P, v, w, vw, goff, mu, nm)

    def _cohesion_impulses(
        self, keys: np.ndarray, gap: np.ndarray, c2: np.ndarray, r1: np.ndarray, r2: np.ndarray
    ) -> np.ndarray | None:
        """The step's cohesion impulses ``P_c = h f_c`` of the candidates (None without cohesion).

        Kept as ``self._pc`` for the residual and the frames; with breakable
        bonds, the bonds that survive (within the range and still intact) are
        kept in ``self._bonds``.
        """
        if not self.cohesive:
            self._pc = None
            return None
        fc = contact_cohesion(c2, r1, r2, self.dim, self.cohesion or 0.0, self.cohesion_rule, self.wall_cohesion)
        pc = cohesion_impulse(gap, fc, self.dt, self.cohesion_range)
        if self.cohesion_breakable:
            within = gap <= self.cohesion_range
            if self._bonds is not None and self._bonds.size:
                pos = np.minimum(np.searchsorted(self._bonds, keys), self._bonds.size - 1)
                within &= self._bonds[pos] == keys
            elif self._bonds is not None:
                within[:] = False  # every bond has broken
            self._bonds = keys[within]
            pc = np.where(within, pc, 0.0)
        self._pc = pc
        return pc

    def _solve_apgd(
        self,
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
        *,
        max_iter: int | None = None,
        check_every: int | None = None,
    ) -> tuple[np.ndarray, np.ndarray, float]:
        """``solver="apgd"``; the cohesive law through the shifted impulse.

        ``max_iter`` and ``check_every`` default to the simulation's (the
        hybrid solver passes its own).

        With cohesion impulses ``P_c`` the cohesive law is the plain one in
        ``Q = P + P_c n`` (:mod:`granfabric.nscd.laws`): the solver is given
        the free velocities with the impulses ``-P_c n`` applied and the warm
        start ``Q``, and ``P = Q - P_c n`` is returned.  The natural-map
        residual it stops on is then the shifted one exactly.
        """
        from . import _apgd

        d = self.dim
        c1, c2, _, nrm, _, r1, r2 = cand
        shift = None
        tol = self.tol
        if pc is not None and pc.any():
            geo = (c1, c2, nrm, r1, r2)
            off = goff[:, None] * nrm
            q_free = float(np.linalg.norm(contact_velocities(*geo, v, w, vw, nm) + off))
            shift = pc[:, None] * nrm
            K.apply_all(d, c1, c2, nrm, r1, r2, v, w, vw, self.im, self.ii, imw, nm, -shift)
            P += shift
            # apgd normalises its residual by the free velocities it is given: keep the tolerance on the true ones
            q_shifted = float(np.linalg.norm(contact_velocities(*geo, v, w, vw, nm) + off))
            if q_shifted > 0:
                tol *= q_free / q_shifted
        stats = _apgd.apgd(
            d, c1, c2, nrm, goff, r1, r2, wnn, wtt, mu, P, v, w, vw, self.im, self.ii, imw, nm,
            tol, self.max_iter if max_iter is None else max_iter,
            self.check_every if check_every is None else check_every, _apgd.INNER,
        )  # fmt: skip
        if shift is not None:
            P -= shift
            stats[K.STAT_N_ACTIVE] = float(np.count_nonzero(np.einsum("ij,ij->i", P, nrm)))  # tensile ones too
        return P, stats, self._residual(cand, P, v, w, vw, goff, mu, nm)

    def _residual(
        self,
        cand: _Candidates,
        P: np.ndarray,
        v: np.ndarray,
        w: np.ndarray,
        vw: np.ndarray,
        goff: np.ndarray,
        mu: np.ndarray,
        nm: np.ndarray,
    ) -> float:
        """Natural-map residual of the impulses ``P`` with the end-of-solve velocities ``v, w, vw``."""
        if cand.c1.shape[0] == 0 or self._free is None:
            return 0.0
        geo = (cand.c1, cand.c2, cand.normal, cand.r1, cand.r2)
        off = goff[:, None] * cand.normal
        f = self._free
        q = contact_velocities(*geo, f.v, f.w, f.vw, nm) + off
        u = contact_velocities(*geo, v, w, vw, nm) + off
        return natural_residual(cand.normal, u, P, mu, float(np.linalg.norm(q)), shift=self._pc)

    def run(self, n_steps: int, *, on_nonconvergence: str = "warn") -> list[StepInfo]:
        """Advance ``n_steps`` steps and report the steps that did not converge.

        Parameters
        ----------
        n_steps : int
        on_nonconvergence : {"warn", "raise", "ignore"}, default "warn"
            What to do, once, if any step stopped at the iteration cap: emit
            an :class:`~granfabric.errors.NSCDConvergenceWarning`, raise
            :class:`~granfabric.errors.NSCDError`, or nothing.

        Returns
        -------
        list of StepInfo
            The steps' records.
        """
        check_on_nonconvergence(on_nonconvergence)
        out = [self.step() for _ in range(int(n_steps))]
        report_nonconvergence(out, on_nonconvergence)
        return out

    # --------------------------------------------------------- diagnostics
    def max_overlap(self) -> float:
        """Largest interpenetration at the current positions among the last step's candidate contacts.

        0 when none overlap.
        """
        if self.cell is not None:
            return self._max_overlap_cell
        if self.c1.size == 0:
            return 0.0
        nc = self.c1.size
        nrm = np.empty((nc, self.dim))
        gap = np.empty(nc)
        r1 = np.empty(nc)
        r2 = np.empty(nc)
        pt, nm, _, _ = wall_arrays(self.walls, self.dim)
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


def _check_cell(cell: object, sim: ContactDynamics) -> Cell:
    """The periodic ``cell`` of ``sim`` after checking it (see :class:`ContactDynamics`); positions wrapped into it."""
    from .cell import Cell

    if not isinstance(cell, Cell):
        raise NSCDError(f"cell: expected a granfabric.nscd.cell.Cell, got {type(cell).__name__}")
    if cell.dim != sim.dim:
        raise NSCDError(f"cell: a {cell.dim}D cell for {sim.dim}D particles")
    if not all(cell.periodic):
        raise NSCDError(f"cell: every axis must be periodic (walls with a cell are not supported), got {cell.periodic}")
    if sim.walls:
        raise NSCDError("cell: walls and a periodic cell together are not supported")
    sim.x = cell.wrap(sim.x)
    sim._xm = sim.x.copy()
    sim._shift = np.zeros((0, sim.dim), np.int64)
    sim._branch = np.zeros((0, sim.dim))
    sim._hm = cell.h.copy()
    sim._vm = cell.volume
    sim._max_overlap_cell = 0.0
    return cell


def _periodic_step(sim: ContactDynamics) -> StepInfo:
    """One time step of ``sim`` in its periodic cell (:func:`granfabric.nscd._periodic.periodic_step`)."""
    from ._periodic import periodic_step as step

    return step(sim)


def _check_solver_in_cell(solver: str, cell: object) -> None:
    """Refuse a solver that the periodic cell's step does not run (its sweeps are NLGS with the cell servo)."""
    if cell is not None and solver == "hybrid":
        raise NSCDError(
            "solver='hybrid' is not available in a periodic cell: its APGD stage has no cell servo "
            "or mean flow; use 'nlgs'"
        )
    if cell is not None and solver != "nlgs":
        raise NSCDError(f"solver={solver!r} is not available in a periodic cell: its sweeps are Gauss-Seidel")


def _check_stall(stall_sweeps: object, stall_drop: object) -> tuple[int, float]:
    """The hybrid solver's stall detector settings, checked (see :class:`ContactDynamics`)."""
    if isinstance(stall_sweeps, bool) or not isinstance(stall_sweeps, (int, np.integer)) or stall_sweeps < 1:
        raise NSCDError(f"stall_sweeps must be an integer >= 1, got {stall_sweeps!r}")
    drop = as_float("stall_drop", stall_drop)
    if not 0.0 < drop < 1.0:
        raise NSCDError(f"stall_drop must lie in (0, 1), got {stall_drop!r}")
    return int(stall_sweeps), drop


def check_on_nonconvergence(mode: str) -> None:
    """Raise :class:`~granfabric.errors.NSCDError` unless ``mode`` is ``"warn"``, ``"raise"`` or ``"ignore"``."""
    if mode not in _ON_NONCONVERGENCE:
        raise NSCDError(f"on_nonconvergence must be 'warn', 'raise' or 'ignore', got {mode!r}")


def capped_share(steps: Sequence[StepInfo]) -> float:
    """Share of the steps whose Gauss–Seidel solve stopped at the iteration cap (0 for no steps)."""
    return sum(s.capped for s in steps) / len(steps) if steps else 0.0


def report_nonconvergence(steps: Sequence[StepInfo], mode: str = "warn", loud_share: float = 0.05) -> int:
    """Count unconverged steps; warn, raise or stay silent according to ``mode``.

    The message names the number and the share of the steps that stopped
    at the iteration cap and the largest natural-map residual among them;
    when the share exceeds ``loud_share`` it says so, since forces of
    unconverged solves make rigid grains behave as if they were elastic.

    Parameters
    ----------
    steps : sequence of StepInfo
    mode : {"warn", "raise", "ignore"}, default "warn"
        Checked first, whether or not a step failed.
    loud_share : float, default 0.05
        Share of capped steps above which the message says that the run's
        contact forces are not converged.

    Returns
    -------
    int
        The number of unconverged steps.

    Raises
    ------
    NSCDError
        For an unknown ``mode``, or with ``mode="raise"`` if a step did not converge.
    """
    check_on_nonconvergence(mode)
    bad = [s for s in steps if s.capped]
    if bad and mode != "ignore":
        share = len(bad) / len(steps)
        res = [s.residual for s in bad if s.residual == s.residual]
        worst = f"; largest natural-map residual {max(res):.2e}" if res else ""
        msg = (
            f"{len(bad)} of {len(steps)} time steps ({100 * share:.1f}%) stopped at the Gauss-Seidel iteration cap "
            f"without converging (first: step {bad[0].step}{worst})"
        )
        if share > loud_share:
            msg += (
                f"; more than {100 * loud_share:g}% of the steps: the run's contact forces are not converged "
                "(grains behave as if elastic)"
            )
        msg += "; raise max_iter or loosen tol"
        if mode == "raise":
            raise NSCDError(msg)
        warnings.warn(msg, NSCDConvergenceWarning, stacklevel=3)
    return len(bad)
