"""Isotropic compaction by stress-controlled walls to a static state (:func:`compact`).

A run has two stages.  The *approach* compresses the loose lattice of
:func:`~granfabric.nscd.protocols.random_packing` by kinetic damping with a
coarse, adaptive time step and a loose solver; the *relaxation* then runs
windows of ``check_every`` steps with the solver's own settings until the
static criterion holds at the end of a window (or ``max_steps`` is
reached).  Every stage drives the upper wall of each axis with the force
``pressure * A`` (``A`` the current face area); the lower walls are fixed.
"""

from __future__ import annotations

import contextlib
import dataclasses
from collections.abc import Callable, Iterator
from typing import Any, cast

import numpy as np

from ...errors import NSCDError
from .._checks import as_count, check_rng, settings_from
from ..solver import ContactDynamics, StepInfo, check_on_nonconvergence, report_nonconvergence
from ..walls import Box, Wall, box_walls, set_wall_stress, solid_fraction, wall_stress
from ._state import mean_coordination, quench, rms_velocity
from .packing import PackingSettings, random_packing

__all__ = ["SHAPES", "CompactionResult", "CompactionSettings", "compact"]

_ROUTES = ("dense", "loose")

#: Particle shapes of :func:`compact`: the number of sides of each regular polygon (0 for the disk or sphere).
SHAPES = {"disk": 0, "triangle": 3, "square": 4, "pentagon": 5, "hexagon": 6}


def _positive_or_none(name: str, value: float | None) -> None:
    if value is not None and not value > 0:
        raise NSCDError(f"{name} must be positive, got {value!r}")


@dataclasses.dataclass(frozen=True)
class CompactionSettings:
    """Settings of :func:`compact`; every field is also a keyword of that function.

    The reference scales are ``t_ref = d_mean sqrt(density / pressure)`` and
    ``v_ref = sqrt(pressure / density)``.

    Raises
    ------
    NSCDError
        On construction, for an unknown ``route``, ``distribution`` or
        ``on_nonconvergence``, a non-positive ``pressure``, ``density``,
        ``d_mean``, ``aspect``, ``dt``, ``wall_mass``, ``approach_dt``,
        ``tol`` or ``approach_tol``, a ``size_ratio`` below 1, a negative
        ``cohesion`` or ``cohesion_range``, or counts (``max_iter``,
        ``check_every``, ...) out of range.
    """

    pressure: float = 1.0
    """Target isotropic stress ``p`` carried by every driven wall."""
    mu_s: float = 0.5
    """Particle friction coefficient of the prepared sample (set at the end of every route)."""
    route: str = "dense"
    """``"dense"``: particle friction 0 while compacting; ``"loose"``: ``mu_s`` throughout."""
    compaction_mu: float | None = None
    """Particle friction while compacting, instead of the route's (0 for ``"dense"``, ``mu_s`` for ``"loose"``):
    a small value tunes the dense sample's coordination down from the frictionless one, a large one (e.g. 1 or
    more) makes the loose sample looser than the one prepared with ``mu_s``."""
    d_mean: float = 1.0
    """Mean particle diameter (:class:`~granfabric.nscd.protocols.PackingSettings`)."""
    size_ratio: float = 2.0
    """``r_max / r_min`` of the radii."""
    distribution: str = "uniform"
    """Size distribution, ``"uniform"`` or ``"volume"`` (:func:`~granfabric.nscd.protocols.random_radii`)."""
    density: float = 1.0
    """Particle mass density."""
    aspect: float = 1.0
    """Ratio of the initial box height (last axis) to its width."""
    dt: float | None = None
    """Time step of the relaxation; ``0.02 t_ref`` when None."""
    wall_mass: float | None = None
    """Mass of each driven wall; ``m_total / n^(1/d)`` (about one row of particles) when None."""
    tol: float = 1.666e-4
    """Gauss–Seidel tolerance of the relaxation."""
    max_iter: int = 1000
    """Gauss–Seidel iteration cap of the relaxation."""
    max_steps: int = 20000
    """Cap on the steps of the whole run (approach included); the run never takes more."""
    static_velocity: float = 1e-3
    """Static criterion: kinetic energy per particle below ``static_velocity**2 m_ref v_ref**2 / 2`` (``m_ref`` the
    mean particle mass) and every driven wall slower than ``static_velocity * v_ref``."""
    static_stress: float = 2e-2
    """Static criterion: every wall stress, averaged over the window, within ``static_stress * pressure`` of
    ``pressure``."""
    static_volume: float = 1e-4
    """Static criterion: the relative change of the solid fraction over the window below this."""
    check_every: int | None = None
    """Steps per relaxation window; the number of steps in ``t_ref`` (at least 10) when None."""
    quench: bool = True
    """Zero every particle and wall velocity at the end of each unsuccessful window."""
    approach: bool = True
    """Run the kinetic-damping approach before the relaxation."""
    approach_dt: float | None = None
    """Largest time step of the approach; ``max(dt, min(5 dt, 0.1 t_ref))`` when None."""
    approach_tol: float = 1e-3
    """Gauss–Seidel tolerance of the approach."""
    approach_max_iter: int = 300
    """Gauss–Seidel iteration cap of the approach."""
    approach_stress: float = 0.1
    """The approach ends when every wall stress, averaged over a window of ``5 t_ref``, lies within
    ``approach_stress * pressure`` of ``pressure`` ..."""
    approach_volume: float = 2e-5
    """... and the solid fraction changed by less than this (relative) over the window."""
    approach_max_steps: int | None = None
    """Cap on the approach's steps; ``max_steps // 2`` when None (at most ``max_steps``)."""
    damped_windows: int = 3
    """Kinetic-damping windows before each checked window of the relaxation (with the approach and ``quench``
    on; 0 for none)."""
    on_nonconvergence: str = "warn"
    """``"warn"``, ``"raise"`` or ``"ignore"``: what to do at the end if a Gauss–Seidel solve stopped at its
    cap."""
    cohesion: float = 0.0
    """Cohesion number ``eta = f_c / (pressure <d>^(d-1))`` of a cohesive preparation: the particles adhere with
    the constant force ``f_c`` (:mod:`granfabric.nscd.laws`; ``<d>`` the sample's mean diameter, ``2 mean(r)``)
    from the first step of the compaction on, and the prepared sample keeps the law; 0: no adhesion, bit for
    bit the plain compaction."""
    cohesion_range: float | None = None
    """Cohesion range of a cohesive preparation (largest cohesive gap); ``1e-3 <d>`` when None, as in the shear
    tests."""

    shape: str = "disk"
    """Particle shape: ``"disk"`` (a :class:`~granfabric.nscd.solver.ContactDynamics` of disks or spheres) or, in
    2D only, a regular polygon (``"triangle"``, ``"square"``, ``"pentagon"``, ``"hexagon"``; a
    :class:`~granfabric.nscd.polygon_solver.PolygonDynamics`) whose circumscribed circle is the disk the packing
    draws (so ``d_mean`` and the size distribution are those of the circumscribed diameters, the seed's convention
    for its pentagons), in random orientations drawn from ``rng`` after the packing."""

    def __post_init__(self) -> None:
        if not (np.isfinite(self.cohesion) and self.cohesion >= 0):
            raise NSCDError(f"cohesion must be a finite number >= 0, got {self.cohesion!r}")
        if self.cohesion_range is not None and not (np.isfinite(self.cohesion_range) and self.cohesion_range >= 0):
            raise NSCDError(f"cohesion_range must be a finite number >= 0, got {self.cohesion_range!r}")
        if self.shape not in SHAPES:
            raise NSCDError(f"shape must be one of {', '.join(map(repr, SHAPES))}, got {self.shape!r}")
        if self.shape != "disk" and self.cohesion > 0:
            raise NSCDError(f"cohesion is not available for {self.shape}s (the polygon solver has no cohesive law)")
        if self.route not in _ROUTES:
            raise NSCDError(f"route must be 'dense' or 'loose', got {self.route!r}")
        if self.compaction_mu is not None and not (np.isfinite(self.compaction_mu) and self.compaction_mu >= 0):
            raise NSCDError(f"compaction_mu must be finite and >= 0, got {self.compaction_mu!r}")
        check_on_nonconvergence(self.on_nonconvergence)
        _packing(self)  # validates d_mean, size_ratio, distribution and aspect
        for name in ("pressure", "density", "tol", "approach_tol"):
            _positive_or_none(name, getattr(self, name))
        for name in ("dt", "wall_mass", "approach_dt"):
            _positive_or_none(name, getattr(self, name))
        as_count("max_iter", self.max_iter, 1)
        as_count("approach_max_iter", self.approach_max_iter, 1)
        as_count("max_steps", self.max_steps, 0)
        as_count("damped_windows", self.damped_windows, 0)
        if self.check_every is not None:
            as_count("check_every", self.check_every, 1)
        if self.approach_max_steps is not None:
            as_count("approach_max_steps", self.approach_max_steps, 0)

    @property
    def friction_while_compacting(self) -> float:
        """Particle friction during the compaction: ``compaction_mu``, else 0 (dense) or ``mu_s`` (loose)."""
        if self.compaction_mu is not None:
            return float(self.compaction_mu)
        return 0.0 if self.route == "dense" else float(self.mu_s)

    @property
    def packing(self) -> PackingSettings:
        """The settings of the initial :func:`~granfabric.nscd.protocols.random_packing`."""
        return _packing(self)


def _packing(cfg: CompactionSettings) -> PackingSettings:
    return PackingSettings(
        d_mean=cfg.d_mean, size_ratio=cfg.size_ratio, distribution=cfg.distribution, aspect=cfg.aspect
    )


@dataclasses.dataclass
class CompactionResult:
    """Outcome of :func:`compact`: the simulation, its box and whether it got static.

    Attributes
    ----------
    sim : ContactDynamics
        The compacted sample, at rest, with friction ``mu_s``.
    box : Box
        Its walls.
    static : bool
        Whether the static criterion was met within ``max_steps``.
    steps : int
        Steps taken, approach included.
    solid_fraction : float
        Particle volume over box volume at the end.
    coordination : float
        ``2 N_c / P`` over the force-carrying particle-particle contacts (rattlers included).
    stress : ndarray, shape (d,)
        Wall stresses of the last step (:func:`~granfabric.nscd.walls.wall_stress`).
    unconverged_steps : int
        Steps whose Gauss–Seidel solve stopped at the cap.
    approach_steps : int
        Steps of the approach (0 without it).
    """

    sim: ContactDynamics
    box: Box
    static: bool
    steps: int
    solid_fraction: float
    coordination: float
    stress: np.ndarray
    unconverged_steps: int
    approach_steps: int = 0


@dataclasses.dataclass(frozen=True)
class _ApproachPlan:
    """The approach's solver settings and stopping rule, resolved from :class:`CompactionSettings`."""

    max_steps: int
    dt: float
    tol: float
    max_iter: int
    window: float
    stress_tol: float
    volume_tol: float


@dataclasses.dataclass(frozen=True)
class _StaticCriterion:
    """The relaxation's static criterion in absolute units."""

    ke_max: float
    wall_speed: float
    stress_tol: float
    volume_tol: float
    pressure: float

    def met(self, ke: float, wall_speed: float, dphi: float, stress: np.ndarray) -> bool:
        """Whether a window is static.

        ``ke`` is the kinetic energy per particle, ``wall_speed`` the fastest
        driven wall's, ``dphi`` the relative change of the solid fraction and
        ``stress`` the window-mean wall stresses.
        """
        return bool(
            ke < self.ke_max
            and wall_speed < self.wall_speed
            and dphi < self.volume_tol
            and np.all(np.abs(stress - self.pressure) < self.stress_tol)
        )


@dataclasses.dataclass
class _Compaction:
    """One compaction run: the simulation, its stress-controlled walls and the steps' records."""

    sim: ContactDynamics
    box: Box
    driven: list[Wall]
    target: np.ndarray
    v_ref: float
    progress: Callable[[int, float, np.ndarray], Any] | None
    infos: list[StepInfo] = dataclasses.field(default_factory=list)

    def report(self, steps: int, stress: np.ndarray) -> None:
        if self.progress is not None:
            self.progress(steps, rms_velocity(self.sim) / self.v_ref, stress)

    def stress_controlled_step(self) -> np.ndarray:
        """One step with every driven wall carrying ``target * A``; returns the wall stresses after it."""
        sim = self.sim
        set_wall_stress(sim, self.box, self.target, range(sim.dim))
        self.infos.append(sim.step())
        return wall_stress(sim, self.box)

    def kinetic_damping(
        self, n_steps: int, dt_max: float | None = None, duration: float | None = None
    ) -> tuple[np.ndarray, int]:
        """Up to ``n_steps`` stress-controlled steps with kinetic damping.

        Every velocity is zeroed whenever the kinetic energy (particles and
        driven walls) has passed a maximum.  With ``dt_max`` the time step is chosen before every step as
        ``min(dt_max, alert / (2 v_max))``, ``v_max`` the largest particle or
        wall speed, so that nothing moves more than half the alert distance in
        a step (a contact missed by the detection becomes an overlap, which
        the IQS law keeps and the gap law pushes apart violently).  With
        ``duration`` the run stops early once that much simulated time has
        passed.  Returns the wall stresses averaged over the steps and the
        number of steps.
        """
        sim = self.sim
        s = np.zeros(sim.dim)
        e_old = 0.0
        t_end = None if duration is None else sim.time + duration
        k = 0
        while k < n_steps and (t_end is None or sim.time < t_end):
            k += 1
            if dt_max is not None:
                v_max = float(np.sqrt((sim.v**2).sum(1).max())) if sim.n_particles else 0.0
                v_max = max([v_max] + [abs(wl.velocity) for wl in self.driven])
                sim.dt = dt_max if v_max * dt_max <= 0.5 * sim.alert else 0.5 * sim.alert / v_max
            s += self.stress_controlled_step()
            e = sim.kinetic_energy() + 0.5 * sum(wl.mass * wl.velocity**2 for wl in self.driven)
            if e < e_old:
                quench(sim)
                e = 0.0
            e_old = e
        return s / max(k, 1), k

    def approach(self, plan: _ApproachPlan) -> int:
        """Kinetic-damping compression; returns the steps taken.

        Runs windows of ``plan.window`` simulated time until the solid
        fraction and the window-mean wall stresses are steady, with the plan's
        solver settings and the alert distance raised to at least
        ``0.25 r_min``; the solver's ``dt``, ``tol``, ``max_iter`` and
        ``alert`` are restored on return.
        """
        sim = self.sim
        saved = sim.dt, sim.tol, sim.max_iter, sim.alert
        sim.tol, sim.max_iter = float(plan.tol), int(plan.max_iter)
        sim.alert = max(sim.alert, 0.25 * float(sim.r.min()))
        pressure = float(self.target[0])
        steps = 0
        phi_old = solid_fraction(sim, self.box)
        try:
            while steps < plan.max_steps:
                s, k = self.kinetic_damping(plan.max_steps - steps, dt_max=float(plan.dt), duration=plan.window)
                steps += k
                phi = solid_fraction(sim, self.box)
                dphi = abs(phi - phi_old) / phi
                phi_old = phi
                self.report(steps, s)
                if dphi < plan.volume_tol and np.all(np.abs(s - pressure) < plan.stress_tol * pressure):
                    break
        finally:
            sim.dt, sim.tol, sim.max_iter, sim.alert = saved
            quench(sim)
        return steps

    def relax(
        self,
        *,
        window: int,
        max_steps: int,
        steps: int,
        damped_windows: int,
        quench_windows: bool,
        criterion: _StaticCriterion,
    ) -> tuple[bool, int]:
        """Windows of ``window`` steps until ``criterion`` holds at the end of one; returns (static, steps).

        ``steps`` counts the steps already taken; only whole windows are
        checked, and the run never passes ``max_steps``.  Each checked window
        is preceded by ``damped_windows`` windows of kinetic damping (the
        first of them with the ``"gap"`` Signorini law), and followed, when it
        fails and ``quench_windows`` is set, by zeroing every velocity.
        """
        sim, box = self.sim, self.box
        phi_old = solid_fraction(sim, box)
        corrected = False
        while steps + window <= max_steps:  # only whole windows are checked
            if damped_windows > 0:
                # damped windows, leaving room for the checked one
                k = min(damped_windows * window, max_steps - steps - window)
                if k > 0:
                    # the overlaps left by the approach's loose solves are pushed
                    # apart in the first damped windows (gap law), the receding
                    # velocities drained by the kinetic damping; every later
                    # window uses sim's own law (the gap law in all of them kept
                    # 2,000 frictionless disks creeping at rms v ~ 2e-3 v_ref)
                    with _signorini_law(sim, sim.signorini if corrected else "gap"):
                        steps += self.kinetic_damping(k)[1]
                    corrected = True
                    quench(sim)
                    phi_old = solid_fraction(sim, box)
            s = cast(np.ndarray, sum(self.stress_controlled_step() for _ in range(window))) / window
            steps += window
            ke = sim.kinetic_energy() / sim.n_particles
            vwall = max(abs(wl.velocity) for wl in self.driven)
            phi = solid_fraction(sim, box)
            dphi = abs(phi - phi_old) / phi
            phi_old = phi
            self.report(steps, s)
            if criterion.met(ke, vwall, dphi, s):
                return True, steps
            if quench_windows:
                quench(sim)
        return False, steps


@contextlib.contextmanager
def _signorini_law(sim: ContactDynamics, law: str) -> Iterator[None]:
    """Run the enclosed steps with Signorini law ``law``; restore sim's own after."""
    saved, sim.signorini = sim.signorini, law
    try:
        yield
    finally:
        sim.signorini = saved


def _cohesive(sim: ContactDynamics, cfg: CompactionSettings, dim: int) -> None:
    """Switch the cohesive law on for a cohesive preparation (``cfg.cohesion > 0``)."""
    d_mean = float(2 * sim.r.mean())
    g_c = 1e-3 * d_mean if cfg.cohesion_range is None else float(cfg.cohesion_range)
    sim.set_cohesion(cfg.cohesion * cfg.pressure * d_mean ** (dim - 1), cohesion_range=g_c)


def compact(
    n: int = 400,
    dim: int = 2,
    *,
    rng: np.random.Generator | None = None,
    progress: Callable[[int, float, np.ndarray], Any] | None = None,
    settings: CompactionSettings | None = None,
    **overrides: Any,
) -> CompactionResult:
    """Isotropic compaction of a random packing by stress-controlled walls.

    The sample is :func:`~granfabric.nscd.protocols.random_packing` in a box
    of frictionless walls (:func:`~granfabric.nscd.walls.box_walls`).  The
    lower walls are fixed; each upper wall carries the force
    ``pressure * A`` (``A`` the current face area) and has mass
    ``wall_mass``.  No gravity.  With ``shape="pentagon"`` (or another
    regular polygon, :data:`SHAPES`) the particles are polygons inscribed in
    the packing's disks (:class:`CompactionSettings`), simulated by
    :class:`~granfabric.nscd.polygon_solver.PolygonDynamics`; the rest of the
    protocol is the same.

    Parameters
    ----------
    n : int, default 400
        Number of particles.
    dim : {2, 3}, default 2
        Disks or spheres.
    rng : numpy.random.Generator, optional
        Source of the packing and of the solver's contact orders;
        ``np.random.default_rng(0)`` when omitted.
    progress : callable, optional
        Called after every approach window and every relaxation window as
        ``progress(steps, v_rms / v_ref, wall_stresses)``.
    settings : CompactionSettings, optional
        The settings; the defaults of :class:`CompactionSettings` when omitted.
    **overrides
        Fields of :class:`CompactionSettings` (``pressure``, ``mu_s``,
        ``route``, ``dt``, ``max_steps``, ...) replacing those of ``settings``.

    Returns
    -------
    CompactionResult
        ``static`` is False if ``max_steps`` was reached first (reported, not
        hidden).  At the end friction is set to ``mu_s`` and all velocities
        are zeroed.

    Raises
    ------
    NSCDError
        For a bad setting, ``n < 1``, a ``dim`` other than 2 or 3, or a
        polygon ``shape`` with ``dim=3``; with
        ``on_nonconvergence="raise"``, if a Gauss–Seidel solve did not converge.
    InputTypeError
        For an unknown keyword, or an ``rng`` that is not a Generator.

    Notes
    -----
    Routes.  ``route="dense"``: particle friction 0 while the packing is
    compressed (then set to ``mu_s``); ``route="loose"``: friction ``mu_s``
    throughout; ``compaction_mu`` replaces either friction while compacting
    (the friction is ``mu_s`` at the end whatever the route).  Wall friction is 0.  The dense route stays frictionless
    until the static criterion is met: switching friction on at the end of
    the approach freezes a hypostatic packing (120 disks: z* 3.08 instead of
    the frictionless jammed ~3.6-3.8).

    Approach (``approach=True``, default).  The loose initial lattice is
    first compressed by *kinetic damping* (dynamic relaxation: every
    particle and wall velocity is zeroed whenever the total kinetic energy,
    walls included, has passed a maximum), with a coarser time step
    ``approach_dt`` (lowered step by step so that nothing moves more than
    half the alert distance in one step; the alert distance is raised to at
    least ``0.25 r_min`` meanwhile) and a looser solver (``approach_tol``,
    ``approach_max_iter``), until over a window of ``5 t_ref`` (simulated
    time) the solid fraction changes by less than ``approach_volume``
    (relative) and every wall stress averaged over the window lies within
    ``approach_stress * p`` of ``p``, or for at most ``approach_max_steps``
    steps (default half of ``max_steps``, so that the static criterion,
    never tested during the approach, always is afterwards).  Only then does
    the relaxation below start, with ``dt``, ``tol`` and ``max_iter``.  On
    2,000 disks (default settings, ``dt = 0.05 t_ref``, IQS law) the dense
    route met the static criterion after 4,383 steps (103 s on 2 cores,
    another run beside it) and the loose route after 2,294 steps (51 s);
    without the approach the dense packing was still at solid fraction 0.67
    after 6,000 steps (the wall re-accelerates from rest after every
    quench).  ``approach=False`` gives the fixed-window relaxation from the
    start.

    Cohesive preparation (``cohesion = eta > 0``).  The particles adhere
    (the cohesive law of :class:`~granfabric.nscd.ContactDynamics`,
    reversible, constant ``f_c = eta * pressure * <d>^(d-1)``, cohesion
    range ``cohesion_range``, no wall adhesion) through the approach and
    the relaxation, and the returned sample keeps the law
    (``result.sim.cohesion``); the static criterion is the same.  Adhesion
    resists the opening of contacts but, with ``mu = 0`` while compacting
    (the dense route), not their sliding (the shifted Coulomb threshold
    ``mu (f_n + f_c)`` is 0).  A
    shear test then replaces the law with its own
    (:func:`~granfabric.nscd.protocols.biaxial` with ``cohesion > 0``) or
    keeps the sample's (``cohesion = 0`` there).

    Relaxation.  The run is cut into windows of ``check_every`` steps.  With
    ``quench=True`` (default) every particle and wall velocity is set to
    zero at the end of each window (kinetic-energy quenching, a standard way
    of draining energy when preparing rigid packings: rigid contacts are
    perfectly inelastic but frictionless sliding and the finite Gauss–Seidel
    accuracy otherwise keep the packing creeping).  The velocities measured
    at the end of a window have then grown from rest in ``check_every``
    steps: they measure the residual force imbalance.  With the approach on
    (and ``quench=True``), each checked window is preceded by
    ``damped_windows`` windows of kinetic damping: the first of them run
    with the ``"gap"`` Signorini law, which pushes apart the overlaps left
    by the approach's loose solves (up to a few 1e-3 <d>; the default IQS
    law never would), the later ones with the solver's own law; the check
    itself stays on velocities grown from rest over one window, and the
    solid-fraction change is taken over the checked window.  On 2,000 loose
    (frictional) disks the solid fraction rose 3-5x faster than with
    quenching at the end of every window alone.

    Static criterion, tested at the end of every checked window: kinetic
    energy per particle below ``static_velocity**2 m_ref v_ref**2 / 2``;
    every driven wall slower than ``static_velocity * v_ref``; every wall
    stress, averaged over the window, within ``static_stress * p`` of
    ``p``; the solid fraction changed by less than ``static_volume``
    (relative) over the window.  The run never takes more than
    ``max_steps`` steps, and the criterion is only tested on whole windows.
    """
    cfg = settings_from(CompactionSettings, settings, overrides, "compact")
    n = as_count("n", n, 1)
    if cfg.shape != "disk" and dim != 2:
        raise NSCDError(f"shape={cfg.shape!r} is a 2D shape; compact it with dim=2 (3D polyhedra are not available)")
    rng = check_rng(rng)
    x, r, lo, hi = random_packing(n, dim, rng, settings=cfg.packing)
    walls = box_walls(lo, hi)
    t_ref = cfg.d_mean * np.sqrt(cfg.density / cfg.pressure)
    common: dict[str, Any] = {
        "dt": 0.02 * t_ref if cfg.dt is None else cfg.dt,
        "density": cfg.density,
        "mu": cfg.friction_while_compacting,
        "walls": walls,
        "tol": cfg.tol,
        "max_iter": cfg.max_iter,
        "rng": rng,
    }
    sim: Any
    if cfg.shape == "disk":
        sim = ContactDynamics(x, r, **common)
    else:
        sim = _polygon_sample(x, r, SHAPES[cfg.shape], rng, common)
    if cfg.cohesion > 0:
        _cohesive(sim, cfg, dim)
    window = max(10, round(t_ref / sim.dt)) if cfg.check_every is None else cfg.check_every
    box = Box.standard(dim)
    mw = float(sim.m.sum() / n ** (1.0 / dim)) if cfg.wall_mass is None else float(cfg.wall_mass)
    driven = [sim.walls[box.pairs[a][1]] for a in range(dim)]
    for wl in driven:
        wl.mode, wl.mass = "force", mw
    v_ref = np.sqrt(cfg.pressure / cfg.density)
    run = _Compaction(sim, box, driven, np.full(dim, cfg.pressure), v_ref, progress)
    approach_steps = 0
    if cfg.approach:
        plan = _ApproachPlan(
            max_steps=(
                cfg.max_steps // 2
                if cfg.approach_max_steps is None
                else min(int(cfg.approach_max_steps), cfg.max_steps)
            ),
            dt=max(sim.dt, min(5.0 * sim.dt, 0.1 * t_ref)) if cfg.approach_dt is None else float(cfg.approach_dt),
            tol=cfg.approach_tol,
            max_iter=cfg.approach_max_iter,
            window=5.0 * t_ref,
            stress_tol=cfg.approach_stress,
            volume_tol=cfg.approach_volume,
        )
        approach_steps = run.approach(plan)
    static, steps = run.relax(
        window=window,
        max_steps=cfg.max_steps,
        steps=approach_steps,
        damped_windows=cfg.damped_windows if cfg.approach and cfg.quench else 0,
        quench_windows=cfg.quench,
        criterion=_StaticCriterion(
            ke_max=0.5 * cfg.static_velocity**2 * float(sim.m.mean()) * v_ref**2,
            wall_speed=cfg.static_velocity * v_ref,
            stress_tol=cfg.static_stress * cfg.pressure,
            volume_tol=cfg.static_volume,
            pressure=cfg.pressure,
        ),
    )
    sim.mu = cfg.mu_s
    quench(sim)
    bad = report_nonconvergence(run.infos, cfg.on_nonconvergence)
    return CompactionResult(
        sim,
        box,
        static,
        steps,
        solid_fraction(sim, box),
        mean_coordination(sim),
        wall_stress(sim, box),
        bad,
        approach_steps,
    )


def _polygon_sample(x: np.ndarray, r: np.ndarray, n_sides: int, rng: np.random.Generator, common: dict) -> Any:
    """Regular ``n_sides``-gons inscribed in the packing's disks ``(x, r)``, in random orientations from ``rng``."""
    from ..polygon_solver import PolygonDynamics
    from ..polygons import PolygonShapes

    angle = rng.uniform(0.0, 2.0 * np.pi, x.shape[0])
    return PolygonDynamics(x, PolygonShapes.regular(n_sides, r), angle=angle, **common)
