"""Boundary-driven shear tests of a compacted sample: :func:`biaxial` (2D) and :func:`triaxial` (3D).

The top wall (the last axis) moves down at a constant velocity; the upper
lateral walls carry a constant stress ``sigma3``; the lower walls are fixed.
Both are generators of :class:`~granfabric.Frame` objects.
"""

from __future__ import annotations

import dataclasses
import numbers
from collections.abc import Iterator
from typing import Any

import numpy as np

from ...contacts import Frame
from ...errors import InputTypeError, NSCDError
from .._checks import as_count, settings_from
from ..frames import frame_from_state
from ..solver import (
    _SOLVERS,
    StepInfo,
    _check_solver_in_cell,
    capped_share,
    check_on_nonconvergence,
    report_nonconvergence,
)
from ..walls import set_wall_stress, solid_fraction, wall_stress
from ._state import mean_coordination
from .compaction import CompactionResult

__all__ = ["ShearSettings", "SolverOverrides", "biaxial", "inertial_number", "triaxial"]


def inertial_number(strain_rate: float, d_mean: float, pressure: float, density: float) -> float:
    """Inertial number ``I = eps_dot <d> sqrt(rho / p)``."""
    return float(strain_rate * d_mean * np.sqrt(density / pressure))


@dataclasses.dataclass(frozen=True, kw_only=True)
class SolverOverrides:
    """The contact solver of a shear test, fields of :class:`ShearSettings` and :class:`SimpleShearSettings`.

    Keyword-only.  Each field that is not None replaces the prepared
    sample's setting (what the compaction left: NLGS, its ``tol`` and
    ``max_iter``) from the first step of the shear on; None keeps it.  A
    converged 3D run needs a larger cap than the compaction's: see the
    README's 3D validation, where 2,000 spheres need about 3,100-3,300 sweeps
    per step on average at LMGC90's tolerance.

    Raises
    ------
    NSCDError
        On construction, for an unknown ``solver``, a ``tol`` that is not a
        positive number or a count below 1; when the test starts, for a
        solver the sample cannot run (``"hybrid"`` or ``"apgd"`` in a
        periodic cell or for polygons).
    """

    solver: str | None = None
    """``"nlgs"``, ``"hybrid"`` or ``"apgd"`` (:attr:`granfabric.nscd.ContactDynamics.solver`)."""
    tol: float | None = None
    """Tolerance of the solver's convergence test (LMGC90's for the sweeps, the natural-map residual for APGD)."""
    max_iter: int | None = None
    """Cap on the sweeps (and APGD iterations) of one step's solve."""
    sweep_check_every: int | None = None
    """Sweeps between two convergence tests (:class:`~granfabric.nscd.ContactDynamics` ``check_every``; not the
    steps per window of :class:`~granfabric.nscd.protocols.CompactionSettings`): the test's sums cost about a
    quarter of a 3D sweep, and LMGC90 tests every ``gs_it1`` sweeps."""

    def __post_init__(self) -> None:
        self._check_solver_overrides()

    def _check_solver_overrides(self) -> None:
        if self.solver is not None and self.solver not in _SOLVERS:
            raise NSCDError(f"solver must be 'nlgs', 'hybrid' or 'apgd', got {self.solver!r}")
        real = isinstance(self.tol, numbers.Real) and not isinstance(self.tol, bool)
        if self.tol is not None and not (real and np.isfinite(self.tol) and self.tol > 0):
            raise NSCDError(f"tol must be a positive number, got {self.tol!r}")
        for name in ("max_iter", "sweep_check_every"):
            if getattr(self, name) is not None:
                as_count(name, getattr(self, name), 1)

    def check_solver(self, sim: Any) -> None:
        """Refuse a ``solver`` that ``sim`` cannot run (called when a test starts, before its first step)."""
        if self.solver is None or self.solver == "nlgs":
            return
        if not hasattr(type(sim), "solver"):
            raise NSCDError(f"solver={self.solver!r} is not available for polygons: their solver is NLGS")
        _check_solver_in_cell(self.solver, getattr(sim, "cell", None))

    def apply_solver(self, sim: Any) -> None:
        """Set the fields that are not None on ``sim`` (a ContactDynamics or a PolygonDynamics)."""
        self.check_solver(sim)
        if self.solver is not None and hasattr(type(sim), "solver"):
            sim.solver = self.solver
        if self.tol is not None:
            sim.tol = float(self.tol)
        if self.max_iter is not None:
            sim.max_iter = int(self.max_iter)
        if self.sweep_check_every is not None:
            sim.check_every = int(self.sweep_check_every)


@dataclasses.dataclass(frozen=True)
class ShearSettings(SolverOverrides):
    """Settings of :func:`biaxial` and :func:`triaxial`; every field is also a keyword of those functions.

    The contact solver's fields (``solver``, ``tol``, ``max_iter``,
    ``sweep_check_every``, keyword-only) are those of
    :class:`SolverOverrides`.

    Raises
    ------
    NSCDError
        On construction, for a non-positive ``sigma3``, ``inertial``,
        ``d_mean`` or ``density``, ``every < 1``, a negative ``max_steps`` or
        an unknown ``on_nonconvergence``, and as :class:`SolverOverrides`.
    """

    sigma3: float | None = None
    """Lateral stress; the mean wall stress of the prepared sample when None."""
    inertial: float = 1e-3
    """Nominal inertial number ``I``: the axial strain rate is ``eps_dot = I / (<d> sqrt(rho / sigma3))``."""
    max_strain: float = 0.3
    """Axial strain at which the test stops."""
    every: int = 100
    """Steps between frames."""
    d_mean: float | None = None
    """Mean diameter ``<d>`` in the strain rate and the inertial number; the sample's when None."""
    density: float = 1.0
    """Particle density ``rho`` in the strain rate and the inertial number."""
    on_nonconvergence: str = "warn"
    """``"warn"``, ``"raise"`` or ``"ignore"``: what to do at the end if a Gauss–Seidel solve stopped at its
    cap."""
    max_steps: int | None = None
    """Cap on the steps of the test; none when None."""
    cohesion: float = 0.0
    """Cohesion number ``eta = f_c / (sigma3 <d>^(d-1))``: the particle-particle adhesion force ``f_c`` of the
    cohesive law (:mod:`granfabric.nscd.laws`, constant rule), switched on at the start of the shear (the sample is
    prepared without it); 0: the plain law, bit for bit."""
    cohesion_range: float | None = None
    """Cohesion range of the shear (largest cohesive gap); ``1e-3 <d>`` when None, so that the tiny openings an
    inexact solve leaves do not break bonds."""

    def __post_init__(self) -> None:
        self._check_solver_overrides()
        if not (np.isfinite(self.cohesion) and self.cohesion >= 0):
            raise NSCDError(f"cohesion must be a finite number >= 0, got {self.cohesion!r}")
        if self.cohesion_range is not None and not self.cohesion_range >= 0:
            raise NSCDError(f"cohesion_range must be >= 0, got {self.cohesion_range!r}")
        for name in ("sigma3", "inertial", "d_mean", "density"):
            value = getattr(self, name)
            if value is not None and not value > 0:
                raise NSCDError(f"{name} must be positive, got {value!r}")
        as_count("every", self.every, 1)
        if self.max_steps is not None:
            as_count("max_steps", self.max_steps, 0)
        check_on_nonconvergence(self.on_nonconvergence)


def switch_on_cohesion(sim, eta: float, stress: float, d_mean: float, cohesion_range: float | None) -> float:
    """Switch the cohesive law on at the start of a test; returns ``f_c = eta * stress * <d>^(d-1)``.

    ``eta = 0`` leaves the simulation as it is (a cohesive preparation keeps
    its law); otherwise every particle pair adheres with the constant
    force ``f_c`` within the cohesion range (``1e-3 <d>`` when None).
    """
    f_c = eta * stress * d_mean ** (sim.dim - 1)
    if eta > 0:
        g_c = 1e-3 * d_mean if cohesion_range is None else cohesion_range
        sim.set_cohesion(f_c, cohesion_range=g_c)
    return f_c


def _shear(prep: CompactionResult, cfg: ShearSettings) -> Iterator[Frame]:
    sim, box = prep.sim, prep.box
    d = sim.dim
    ax = d - 1
    sigma3 = float(prep.stress.mean()) if cfg.sigma3 is None else cfg.sigma3
    d_mean = float(2 * sim.r.mean()) if cfg.d_mean is None else cfg.d_mean
    inertial, density, every = cfg.inertial, cfg.density, cfg.every
    rate = inertial / (d_mean * np.sqrt(density / sigma3))
    f_c = switch_on_cohesion(sim, cfg.cohesion, sigma3, d_mean, cfg.cohesion_range)
    cfg.apply_solver(sim)
    L0 = box.lengths(sim).copy()
    V0 = float(np.prod(L0))
    top = sim.walls[box.pairs[ax][1]]
    top.mode, top.velocity = "velocity", rate * L0[ax]
    for wl in sim.walls:
        if wl is not top and wl.mode == "velocity":
            wl.velocity = 0.0
    lateral = [a for a in range(d) if a != ax]
    stresses = np.full(d, sigma3)
    step0 = sim.step_count
    infos: list[StepInfo] = []
    window: list[StepInfo] = []
    s_sum = np.zeros(d)

    def make_frame() -> Frame:
        L = box.lengths(sim)
        s_now = wall_stress(sim, box)
        s = s_sum / max(len(window), 1) if window else s_now
        s_sum[:] = 0.0
        eps1 = float((L0[ax] - L[ax]) / L0[ax])
        eps_v = float((V0 - np.prod(L)) / V0)
        p = float(s.mean())
        if d == 2:
            q = 0.5 * (s[ax] - s[lateral[0]])
        else:
            q = (s[ax] - np.mean(s[lateral])) / 3.0
        its = [i.iterations for i in window]
        res = [i.residual for i in window if i.residual == i.residual]
        meta = {
            "test": "biaxial" if d == 2 else "triaxial",
            "axial_strain": eps1,
            "volumetric_strain": eps_v,
            "strain_rate": rate,
            "inertial_number": inertial_number(rate, d_mean, p if p > 0 else sigma3, density),
            "inertial_number_nominal": inertial,
            "sigma3": sigma3,
            "wall_stress": s_now.tolist(),
            "wall_stress_window": s.tolist(),
            "p_walls": p,
            "q_walls": float(q),
            "q_over_p_walls": float(q / p) if p > 0 else float("nan"),
            "solid_fraction": solid_fraction(sim, box),
            "coordination_all": mean_coordination(sim),
            "preparation_static": prep.static,
            "solver_mean_iterations": float(np.mean(its)) if its else 0.0,
            "solver_max_iterations": int(max(its)) if its else 0,
            "solver_unconverged_steps": int(sum(not i.converged for i in window)),
            "solver_capped_share": capped_share(window),
            "solver_apgd_share": float(np.mean([i.finished_by == "apgd" for i in window])) if window else 0.0,
            "solver_max_residual": float(max(res)) if res else float("nan"),
            "solver_steps_in_window": len(window),
            "density": density,
            "d_mean": d_mean,
            "mu_s": float(sim.mu),
            "cohesion_number": cfg.cohesion,
            "cohesion_force": f_c,
        }
        window.clear()
        return frame_from_state(sim, box=box, metadata=meta)

    strain = 0.0
    try:
        while strain < cfg.max_strain:
            if cfg.max_steps is not None and sim.step_count - step0 >= cfg.max_steps:
                break
            set_wall_stress(sim, box, stresses, lateral)
            info = sim.step()
            infos.append(info)
            window.append(info)
            s_sum += wall_stress(sim, box)
            L = box.lengths(sim)
            strain = (L0[ax] - L[ax]) / L0[ax]
            if (sim.step_count - step0) % every == 0:
                yield make_frame()
        if window:
            yield make_frame()
    finally:
        report_nonconvergence(infos, cfg.on_nonconvergence)


def _start(prep: object, dim: int, caller: str, settings: ShearSettings | None, overrides: dict) -> Iterator[Frame]:
    cfg = settings_from(ShearSettings, settings, overrides, caller)
    if not isinstance(prep, CompactionResult):
        raise InputTypeError(
            f"{caller}: prep must be a CompactionResult (from compact), got {type(prep).__name__}", option="prep"
        )
    if prep.sim.dim != dim:
        other = "use triaxial for spheres" if dim == 2 else "use biaxial for disks"
        raise NSCDError(f"{caller} needs a {dim}D sample; {other}")
    if cfg.cohesion > 0 and getattr(prep.sim, "shapes", None) is not None:
        raise NSCDError(f"{caller}: cohesion is not available for polygons yet (only for disks and spheres)")
    if cfg.sigma3 is None and not prep.stress.mean() > 0:
        raise NSCDError(f"{caller}: the prepared sample carries no wall stress; give sigma3")
    cfg.check_solver(prep.sim)
    return _shear(prep, cfg)


def biaxial(prep: CompactionResult, *, settings: ShearSettings | None = None, **overrides: Any) -> Iterator[Frame]:
    """2D biaxial compression of a compacted sample; yields frames.

    The top wall moves down at ``eps_dot L_y0`` with
    ``eps_dot = I / (<d> sqrt(rho / sigma3))``; the right wall carries
    ``sigma3 * L_y`` (the current height), left and bottom are fixed.  A
    frame (:func:`~granfabric.nscd.frames.frame_from_state`) is yielded every
    ``every`` steps and at the end; its metadata hold the axial and
    volumetric strains, wall stresses (``wall_stress``: at the frame's
    step; ``wall_stress_window``: averaged over the steps since the previous
    frame), ``p_walls``, ``q_walls`` and ``q_over_p_walls`` from the window
    average (``p = (s1+s2)/2``, ``q = (s1-s2)/2``; rigid-particle wall
    forces fluctuate strongly from step to step), the inertial number and the
    solver statistics since the previous frame.  Stops at ``max_strain``
    (axial) or ``max_steps``.

    Parameters
    ----------
    prep : CompactionResult
        A 2D sample from :func:`~granfabric.nscd.protocols.compact`; its
        simulation is advanced in place.
    settings : ShearSettings, optional
        The settings; the defaults of :class:`ShearSettings` when omitted.
    **overrides
        Fields of :class:`ShearSettings` (``sigma3``, ``inertial``,
        ``max_strain``, ``every``, ``d_mean``, ``density``,
        ``on_nonconvergence``, ``max_steps``, ``cohesion``,
        ``cohesion_range``, and the solver's ``solver``, ``tol``,
        ``max_iter``, ``sweep_check_every``: :class:`SolverOverrides`)
        replacing those of ``settings``.  With
        ``cohesion = eta > 0`` the particles adhere with
        ``f_c = eta sigma3 <d>^(d-1)`` from the first step of the shear on
        (frames then keep tensile contacts; metadata ``cohesion_number``,
        ``cohesion_force``).

    Returns
    -------
    iterator of Frame

    Raises
    ------
    NSCDError
        For a bad setting or a 3D sample (raised on the call, before the
        first frame); with ``on_nonconvergence="raise"``, at the end if a
        Gauss–Seidel solve did not converge.
    InputTypeError
        For an unknown keyword or a ``prep`` that is not a CompactionResult.
    """
    return _start(prep, 2, "biaxial", settings, overrides)


def triaxial(prep: CompactionResult, *, settings: ShearSettings | None = None, **overrides: Any) -> Iterator[Frame]:
    """3D triaxial compression (axial = z); lateral walls at constant ``sigma3``.

    As :func:`biaxial`, with ``p = (s1+s2+s3)/3`` and ``q = (s1 - s3)/3``
    (the seed's 3D deviator; ``s3`` the mean lateral stress).

    Parameters
    ----------
    prep : CompactionResult
        A 3D sample from :func:`~granfabric.nscd.protocols.compact`.
    settings : ShearSettings, optional
        The settings; the defaults of :class:`ShearSettings` when omitted.
    **overrides
        Fields of :class:`ShearSettings` replacing those of ``settings``.

    Returns
    -------
    iterator of Frame

    Raises
    ------
    NSCDError
        For a bad setting or a 2D sample; with ``on_nonconvergence="raise"``,
        at the end if a Gauss–Seidel solve did not converge.
    InputTypeError
        For an unknown keyword or a ``prep`` that is not a CompactionResult.
    """
    return _start(prep, 3, "triaxial", settings, overrides)
