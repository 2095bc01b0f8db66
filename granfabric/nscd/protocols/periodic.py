r"""Tests in a periodic cell: isotropic compaction by the cell servo and simple shear at constant normal stress.

* :func:`compact_periodic` – a loose lattice of disks/spheres in a periodic
  box is compressed by the stress servo of :mod:`granfabric.nscd.cell` on
  every axis (target ``pressure``) with kinetic damping, then relaxed until
  static; ``route="dense"`` switches friction off while compacting,
  ``route="loose"`` keeps it on, as :func:`~granfabric.nscd.protocols.compact`.
* :func:`simple_shear` – the prepared cell is sheared along x with the
  gradient along y, ``L[0, 1] = gamma_dot``, at a rate set from an inertial
  number, ``gamma_dot = I / t_p`` with ``t_p = <d> sqrt(rho / sigma_n)``; the
  normal stress ``sigma_yy`` is held at ``sigma_n`` by the servo of axis y
  (the other axes keep their lengths).  A generator of frames.
* :func:`periodic_biaxial` (2D) and :func:`periodic_triaxial` (3D) – the
  cell is compressed along its last axis at the constant strain rate
  ``L[-1, -1] = -I / t_p``, the other axes under the servo at ``sigma3``:
  the walled :func:`~granfabric.nscd.protocols.biaxial` /
  ``triaxial`` without walls.

Reference scales: ``t_p = <d> sqrt(rho / p)``, ``v_p = sqrt(p / rho)``.  The
servo's mass is :func:`~granfabric.nscd.cell.servo_mass` with the servo
inertial number ``servo_inertial`` (its gain and drift are derived in
:mod:`granfabric.nscd.cell`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np

from ...contacts import Frame
from ...errors import InputTypeError, NSCDError
from .._checks import as_count, check_rng, settings_from
from ..cell import Cell, cell_stress, servo_mass
from ..frames import frame_from_state
from ..solver import ContactDynamics, StepInfo, capped_share, check_on_nonconvergence, report_nonconvergence
from ._state import mean_coordination, quench, rms_velocity
from .packing import _check_size_distribution, random_packing
from .shear import ShearSettings, SolverOverrides, switch_on_cohesion

__all__ = [
    "PeriodicCompaction",
    "PeriodicCompactionSettings",
    "SimpleShearSettings",
    "cell_solid_fraction",
    "compact_periodic",
    "periodic_biaxial",
    "periodic_triaxial",
    "simple_shear",
    "stress_invariants",
]

_ROUTES = ("dense", "loose")

#: relative tolerance of the simple-shear stop test ``gamma >= max_strain``: far above the round-off of a sum of
#: ``max_strain / (rate dt)`` equal steps (about 1e-12 for 10^4 steps), far below one step (above 1e-7 in practice)
_STRAIN_ROUNDOFF = 1e-9


def cell_solid_fraction(sim: ContactDynamics) -> float:
    """Solid fraction: particle volume (area in 2D) over the cell volume."""
    assert sim.cell is not None
    r = sim.r
    vol = np.pi * r**2 if sim.dim == 2 else 4.0 / 3.0 * np.pi * r**3
    return float(vol.sum() / sim.cell.volume)


def stress_invariants(sigma: np.ndarray) -> tuple[float, float]:
    """``(p, q)`` of a stress tensor: 2D ``((s1+s2)/2, (s1-s2)/2)``; 3D ``((s1+s2+s3)/3, (s1-s3)/3)``.

    Principal values of the symmetric part, compression positive (the seed's
    definitions, as in the README's conventions).
    """
    s = np.linalg.eigvalsh(0.5 * (sigma + sigma.T))[::-1]
    if sigma.shape[0] == 2:
        return float(0.5 * (s[0] + s[1])), float(0.5 * (s[0] - s[1]))
    return float(s.mean()), float((s[0] - s[2]) / 3.0)


@dataclasses.dataclass(frozen=True)
class PeriodicCompactionSettings:
    """Settings of :func:`compact_periodic`; every field is also a keyword of that function.

    Raises
    ------
    NSCDError
        On construction, for an unknown ``route`` or ``on_nonconvergence``,
        a non-positive ``pressure``, ``density``, ``d_mean``, ``dt``,
        ``servo_inertial`` or tolerance, a ``size_ratio`` below 1, or counts
        out of range.
    """

    pressure: float = 1.0
    """Target isotropic stress ``p`` of the servo on every axis."""
    mu_s: float = 0.5
    """Particle friction coefficient of the prepared sample."""
    route: str = "dense"
    """``"dense"``: friction 0 while compacting; ``"loose"``: ``mu_s`` throughout."""
    d_mean: float = 1.0
    """Mean particle diameter."""
    size_ratio: float = 2.0
    """``r_max / r_min``."""
    distribution: str = "uniform"
    """Size distribution (:func:`~granfabric.nscd.protocols.random_radii`)."""
    compaction_mu: float | None = None
    """Particle friction while compacting instead of the route's (0 dense, ``mu_s`` loose), as in
    :class:`~granfabric.nscd.protocols.CompactionSettings`."""
    density: float = 1.0
    """Particle mass density ``rho``."""
    dt: float | None = None
    """Time step; ``0.02 t_p`` when None."""
    servo_inertial: float = 0.05
    """Servo inertial number ``I_c`` of the compaction (:func:`~granfabric.nscd.cell.servo_mass`)."""
    cell_damping: float = 1.0
    """Cell damping in units of ``1/t_p``: bounds the compression rate by about ``I_c / t_p``."""
    damping: float = 0.5
    """Particle damping in units of ``1/t_p`` while compacting (set to 0 at the end)."""
    tol: float = 1.666e-4
    """Gauss–Seidel tolerance."""
    max_iter: int = 1000
    """Gauss–Seidel iteration cap."""
    max_steps: int = 20000
    """Cap on the steps of the whole run."""
    check_every: int = 50
    """Steps per window of the static test."""
    static_velocity: float = 1e-3
    """Static: rms particle velocity below ``static_velocity * v_p`` and ``|L_aa| t_p`` below it."""
    static_stress: float = 1e-2
    """Static: every diagonal cell stress, averaged over the window, within ``static_stress * pressure`` of
    ``pressure``."""
    on_nonconvergence: str = "warn"
    """``"warn"``, ``"raise"`` or ``"ignore"``."""

    def __post_init__(self) -> None:
        if self.route not in _ROUTES:
            raise NSCDError(f"route must be 'dense' or 'loose', got {self.route!r}")
        check_on_nonconvergence(self.on_nonconvergence)
        for name in ("pressure", "density", "d_mean", "servo_inertial", "tol", "static_velocity", "static_stress"):
            if not getattr(self, name) > 0:
                raise NSCDError(f"{name} must be positive, got {getattr(self, name)!r}")
        for name in ("cell_damping", "damping", "mu_s"):
            if not getattr(self, name) >= 0:
                raise NSCDError(f"{name} must be >= 0, got {getattr(self, name)!r}")
        if self.dt is not None and not self.dt > 0:
            raise NSCDError(f"dt must be positive, got {self.dt!r}")
        if not self.size_ratio >= 1:
            raise NSCDError(f"size_ratio must be >= 1, got {self.size_ratio!r}")
        _check_size_distribution(self.size_ratio, self.distribution)
        if self.compaction_mu is not None and not (np.isfinite(self.compaction_mu) and self.compaction_mu >= 0):
            raise NSCDError(f"compaction_mu must be finite and >= 0, got {self.compaction_mu!r}")
        as_count("max_iter", self.max_iter, 1)
        as_count("max_steps", self.max_steps, 0)
        as_count("check_every", self.check_every, 1)


@dataclasses.dataclass
class PeriodicCompaction:
    """A sample compacted in a periodic cell by :func:`compact_periodic`.

    Attributes
    ----------
    sim : ContactDynamics
        The simulation (with its :class:`~granfabric.nscd.cell.Cell`), ready to shear.
    static : bool
        Whether the static criterion held at the end.
    steps : int
        Steps taken.
    stress : ndarray, shape (d, d)
        Love–Weber cell stress averaged over the last window.
    solid_fraction : float
    settings : PeriodicCompactionSettings
    """

    sim: ContactDynamics
    static: bool
    steps: int
    stress: np.ndarray
    solid_fraction: float
    settings: PeriodicCompactionSettings


def _window(sim: ContactDynamics, n: int, infos: list[StepInfo]) -> np.ndarray:
    """Run ``n`` steps; the mean cell stress over them."""
    acc = np.zeros((sim.dim, sim.dim))
    for _ in range(n):
        infos.append(sim.step())
        acc += cell_stress(sim)
    return acc / max(n, 1)


def compact_periodic(
    n: int,
    dim: int,
    *,
    rng: np.random.Generator | None = None,
    settings: PeriodicCompactionSettings | None = None,
    progress: Callable[[int, float, np.ndarray], Any] | None = None,
    **overrides: Any,
) -> PeriodicCompaction:
    """Isotropic compaction of ``n`` disks (``dim=2``) or spheres (``dim=3``) in a periodic cell.

    The particles start on the jittered lattice of
    :func:`~granfabric.nscd.protocols.random_packing` (pitch ``1.05 * 2
    r_max``) inside a periodic box of the lattice's size.  The cell servo
    drives every axis to ``pressure`` with the mass
    ``servo_mass(V_0, rho, <d>, servo_inertial)`` and the damping
    ``cell_damping / t_p``, the particles carry the damping ``damping /
    t_p``; windows of ``check_every`` steps run until the window is static
    (rms velocity below ``static_velocity v_p``, every ``|L_aa| t_p`` below
    ``static_velocity``, the window-mean diagonal cell stress within
    ``static_stress`` of ``pressure``), after which the particle velocities
    are zeroed.  On the dense route friction is 0 until that point, then
    ``mu_s`` is set and the sample relaxed again to the same criterion.
    The particle damping is 0 and the cell damping stays at the end.

    Parameters
    ----------
    n : int
        Number of particles.
    dim : {2, 3}
    rng : numpy.random.Generator, optional
        Radii, lattice order, jitter and contact orders; ``default_rng(0)`` when omitted.
    settings : PeriodicCompactionSettings, optional
    progress : callable, optional
        Called after every window as ``progress(steps, v_rms / v_p,
        diagonal of the window-mean cell stress)`` (as
        :func:`~granfabric.nscd.protocols.compact`'s).
    **overrides
        Fields of :class:`PeriodicCompactionSettings`.

    Returns
    -------
    PeriodicCompaction

    Raises
    ------
    NSCDError
        For a bad setting, ``n < 1`` or a ``dim`` other than 2 or 3; with
        ``on_nonconvergence="raise"``, at the end if a solve did not converge.
    InputTypeError
        For an unknown keyword or an ``rng`` that is not a Generator.
    """
    cfg = settings_from(PeriodicCompactionSettings, settings, overrides, "compact_periodic")
    rng = check_rng(np.random.default_rng(0) if rng is None else rng)
    x, r, lo, hi = random_packing(
        n, dim, rng, d_mean=cfg.d_mean, size_ratio=cfg.size_ratio, distribution=cfg.distribution
    )
    mu_compact = (0.0 if cfg.route == "dense" else cfg.mu_s) if cfg.compaction_mu is None else cfg.compaction_mu
    t_p = cfg.d_mean * np.sqrt(cfg.density / cfg.pressure)
    v_p = np.sqrt(cfg.pressure / cfg.density)
    dt = 0.02 * t_p if cfg.dt is None else cfg.dt
    V0 = float(np.prod(hi - lo))
    cell = Cell.box(
        hi - lo,
        origin=lo,
        stress_control=tuple(range(dim)),
        target_stress=np.full(dim, cfg.pressure),
        mass=servo_mass(V0, cfg.density, cfg.d_mean, cfg.servo_inertial),
        damping=cfg.cell_damping / t_p,
    )
    sim = ContactDynamics(
        x,
        r,
        dt=dt,
        density=cfg.density,
        mu=mu_compact,
        tol=cfg.tol,
        max_iter=cfg.max_iter,
        rng=rng,
        damping=cfg.damping / t_p,
        cell=cell,
    )
    infos: list[StepInfo] = []
    steps = 0
    stress = np.zeros((dim, dim))

    def relax() -> bool:
        nonlocal steps, stress
        while steps < cfg.max_steps:
            k = min(cfg.check_every, cfg.max_steps - steps)
            stress = _window(sim, k, infos)
            steps += k
            if progress is not None:
                progress(steps, rms_velocity(sim) / v_p, np.diag(stress))
            L = cell.velocity_gradient
            ok = (
                rms_velocity(sim) < cfg.static_velocity * v_p
                and float(np.abs(np.diag(L)).max()) * t_p < cfg.static_velocity
                and float(np.abs(np.diag(stress) - cfg.pressure).max()) < cfg.static_stress * cfg.pressure
            )
            if ok:
                quench(sim)
                return True
        return False

    static = relax()
    if mu_compact != cfg.mu_s:
        sim.mu = cfg.mu_s
        static = relax() and static
    sim.damping = 0.0
    report_nonconvergence(infos, cfg.on_nonconvergence)
    return PeriodicCompaction(sim, static, steps, stress, cell_solid_fraction(sim), cfg)


@dataclasses.dataclass(frozen=True)
class SimpleShearSettings(SolverOverrides):
    """Settings of :func:`simple_shear`; every field is also a keyword of that function.

    The contact solver's fields (``solver``, ``tol``, ``max_iter``,
    ``sweep_check_every``, keyword-only) are those of
    :class:`~granfabric.nscd.protocols.SolverOverrides`; the periodic cell
    runs NLGS only.

    Raises
    ------
    NSCDError
        On construction, for a non-positive ``sigma_n``, ``inertial``,
        ``servo_inertial``, ``d_mean`` or ``density``, a negative
        ``max_strain`` or ``cell_damping``, ``every < 1``, a negative
        ``max_steps`` or an unknown ``on_nonconvergence``, and as
        :class:`~granfabric.nscd.protocols.SolverOverrides`.
    """

    sigma_n: float | None = None
    """Normal stress ``sigma_yy``; the prepared sample's pressure when None."""
    inertial: float = 1e-3
    """Inertial number ``I``: ``gamma_dot = I / (<d> sqrt(rho / sigma_n))``."""
    max_strain: float = 1.0
    """Shear strain ``gamma`` at which the test stops."""
    every: int = 100
    """Steps between frames."""
    servo_inertial: float | None = None
    """Servo inertial number ``I_c`` of the normal-stress servo; ``inertial`` when None."""
    cell_damping: float = 0.0
    """Damping of the servo in units of ``1/t_p`` (adds a drift ``cell_damping * L_yy t_p / I_c`` relative)."""
    d_mean: float | None = None
    """Mean diameter in ``t_p``; the sample's when None."""
    density: float | None = None
    """Particle density in ``t_p``; the preparation's when None."""
    on_nonconvergence: str = "warn"
    """``"warn"``, ``"raise"`` or ``"ignore"``."""
    max_steps: int | None = None
    """Cap on the steps of the test."""
    cohesion: float = 0.0
    """Cohesion number ``eta = f_c / (sigma_n <d>^(d-1))``: the adhesion force ``f_c`` of the cohesive law
    (:mod:`granfabric.nscd.laws`, constant rule), switched on at the start of the shear; 0: the plain law (or the
    preparation's), bit for bit."""
    cohesion_range: float | None = None
    """Cohesion range (largest cohesive gap); ``1e-3 <d>`` when None."""

    def __post_init__(self) -> None:
        self._check_solver_overrides()
        if not (np.isfinite(self.cohesion) and self.cohesion >= 0):
            raise NSCDError(f"cohesion must be a finite number >= 0, got {self.cohesion!r}")
        if self.cohesion_range is not None and not self.cohesion_range >= 0:
            raise NSCDError(f"cohesion_range must be >= 0, got {self.cohesion_range!r}")
        for name in ("sigma_n", "inertial", "servo_inertial", "d_mean", "density"):
            value = getattr(self, name)
            if value is not None and not value > 0:
                raise NSCDError(f"{name} must be positive, got {value!r}")
        for name in ("max_strain", "cell_damping"):
            if not getattr(self, name) >= 0:
                raise NSCDError(f"{name} must be >= 0, got {getattr(self, name)!r}")
        as_count("every", self.every, 1)
        if self.max_steps is not None:
            as_count("max_steps", self.max_steps, 0)
        check_on_nonconvergence(self.on_nonconvergence)


def simple_shear(
    prep: PeriodicCompaction, *, settings: SimpleShearSettings | None = None, **overrides: Any
) -> Iterator[Frame]:
    """Simple shear of a periodic sample at constant normal stress; yields frames.

    ``L[0, 1] = gamma_dot = I / t_p`` (x velocity increasing with y),
    ``t_p = <d> sqrt(rho / sigma_n)``; axis y is under the cell servo with
    target ``sigma_n`` and mass ``servo_mass(V, rho, <d>, servo_inertial)``;
    every other component of ``L`` is 0 (the cell keeps its x and z
    lengths).  A frame (:func:`~granfabric.nscd.frames.frame_from_state`,
    with the cell) every ``every`` steps and at the end; its metadata hold
    ``shear_strain``, the Love–Weber cell stress at the frame's step
    (``cell_stress``) and averaged over the steps since the previous frame
    (``cell_stress_window``), ``p_cell``, ``q_cell``, ``q_over_p_cell`` and
    ``sigma_yy_window`` from the window mean, ``solid_fraction``, the
    inertial numbers and the solver statistics of the window
    (``solver_steps_in_window``: the last frame's window is shorter when
    ``max_strain`` is not reached on a multiple of ``every`` steps).  The
    test stops at the first step whose shear strain reaches ``max_strain``
    (to a relative ``1e-9``, so that the round-off of the summed strain
    adds no step when ``max_strain`` is a whole number of steps
    ``gamma_dot dt``), or after ``max_steps``.  With ``cohesion = eta > 0``
    the particles adhere from the first step on with the constant force
    ``f_c = eta sigma_n <d>^(d-1)`` (:func:`~granfabric.nscd.protocols.biaxial`'s
    law; across the periodic faces too); the frames keep their tensile
    contacts and the metadata ``cohesion_number`` and ``cohesion_force``.

    Parameters
    ----------
    prep : PeriodicCompaction
        From :func:`compact_periodic`; its simulation is advanced in place.
    settings : SimpleShearSettings, optional
    **overrides
        Fields of :class:`SimpleShearSettings`.

    Returns
    -------
    iterator of Frame

    Raises
    ------
    NSCDError
        For a bad setting (on the call); when the sheared cell becomes
        thinner than twice the search distance; with
        ``on_nonconvergence="raise"``, at the end if a solve did not converge.
    InputTypeError
        For an unknown keyword or a ``prep`` that is not a PeriodicCompaction.
    """
    cfg = settings_from(SimpleShearSettings, settings, overrides, "simple_shear")
    if not isinstance(prep, PeriodicCompaction):
        raise InputTypeError(
            f"simple_shear: prep must be a PeriodicCompaction (from compact_periodic), got {type(prep).__name__}",
            option="prep",
        )
    cfg.check_solver(prep.sim)
    return _simple_shear(prep, cfg)


def _simple_shear(prep: PeriodicCompaction, cfg: SimpleShearSettings) -> Iterator[Frame]:
    sim = prep.sim
    cell = sim.cell
    assert cell is not None
    d = sim.dim
    sigma_n = prep.settings.pressure if cfg.sigma_n is None else cfg.sigma_n
    d_mean = float(2 * sim.r.mean()) if cfg.d_mean is None else cfg.d_mean
    density = prep.settings.density if cfg.density is None else cfg.density
    t_p = d_mean * np.sqrt(density / sigma_n)
    rate = cfg.inertial / t_p
    i_c = cfg.inertial if cfg.servo_inertial is None else cfg.servo_inertial
    f_c = switch_on_cohesion(sim, cfg.cohesion, sigma_n, d_mean, cfg.cohesion_range)
    cfg.apply_solver(sim)
    L = np.zeros((d, d))
    L[0, 1] = rate
    cell.velocity_gradient = L
    cell.stress_control = (1,)
    cell.target_stress = np.full(d, sigma_n)
    cell.mass = servo_mass(cell.volume, density, d_mean, i_c)
    cell.damping = cfg.cell_damping / t_p
    gamma0 = cell.shear_strain
    step0 = sim.step_count
    infos: list[StepInfo] = []
    window: list[StepInfo] = []
    s_sum = np.zeros((d, d))
    phi0 = cell_solid_fraction(sim)

    def make_frame() -> Frame:
        s_now = cell_stress(sim)
        s = s_sum / max(len(window), 1) if window else s_now
        s_sum[:] = 0.0
        p, q = stress_invariants(s)
        its = [i.iterations for i in window]
        res = [i.residual for i in window if i.residual == i.residual]
        meta = {
            "test": "simple_shear",
            "shear_strain_test": cell.shear_strain - gamma0,
            "strain_rate": rate,
            "inertial_number_nominal": cfg.inertial,
            "inertial_number": rate * d_mean * np.sqrt(density / p) if p > 0 else float("nan"),
            "servo_inertial": i_c,
            "cell_inertial_number": abs(float(cell.velocity_gradient[1, 1])) * t_p,
            "sigma_n": sigma_n,
            "cell_stress": s_now.tolist(),
            "cell_stress_window": s.tolist(),
            "sigma_yy_window": float(s[1, 1]),
            "p_cell": p,
            "q_cell": q,
            "q_over_p_cell": q / p if p > 0 else float("nan"),
            "shear_over_normal": float(0.5 * (s[0, 1] + s[1, 0]) / s[1, 1]) if s[1, 1] > 0 else float("nan"),
            "solid_fraction": cell_solid_fraction(sim),
            "volumetric_strain": float(np.log(cell_solid_fraction(sim) / phi0)),
            "coordination_all": mean_coordination(sim),
            "preparation_static": prep.static,
            "solver_mean_iterations": float(np.mean(its)) if its else 0.0,
            "solver_max_iterations": int(max(its)) if its else 0,
            "solver_unconverged_steps": int(sum(not i.converged for i in window)),
            "solver_capped_share": capped_share(window),
            "solver_max_residual": float(max(res)) if res else float("nan"),
            "solver_steps_in_window": len(window),
            "density": density,
            "d_mean": d_mean,
            "mu_s": float(sim.mu),
            "cohesion_number": cfg.cohesion,
            "cohesion_force": f_c,
        }
        window.clear()
        return frame_from_state(sim, metadata=meta)

    # the shear strain is a sum of steps rate * dt; its round-off must not add one more step (and a final frame
    # whose window holds that one step alone) when max_strain is a whole number of steps
    end = cfg.max_strain * (1.0 - _STRAIN_ROUNDOFF)
    try:
        while cell.shear_strain - gamma0 < end:
            if cfg.max_steps is not None and sim.step_count - step0 >= cfg.max_steps:
                break
            info = sim.step()
            infos.append(info)
            window.append(info)
            s_sum += cell_stress(sim)
            if (sim.step_count - step0) % cfg.every == 0:
                yield make_frame()
        if window:
            yield make_frame()
    finally:
        report_nonconvergence(infos, cfg.on_nonconvergence)


def _axial(prep: PeriodicCompaction, cfg: ShearSettings, caller: str) -> Iterator[Frame]:
    sim = prep.sim
    cell = sim.cell
    assert cell is not None
    d = sim.dim
    ax = d - 1
    sigma3 = prep.settings.pressure if cfg.sigma3 is None else cfg.sigma3
    d_mean = float(2 * sim.r.mean()) if cfg.d_mean is None else cfg.d_mean
    density = cfg.density
    t_p = d_mean * np.sqrt(density / sigma3)
    rate = cfg.inertial / t_p
    f_c = switch_on_cohesion(sim, cfg.cohesion, sigma3, d_mean, cfg.cohesion_range)
    cfg.apply_solver(sim)
    L = np.full(d, rate / (d - 1))  # the lateral servo starts from the isochoric rate (it need not accelerate to it)
    L[ax] = -rate
    cell.velocity_gradient = np.diag(L)
    cell.stress_control = tuple(range(ax))
    cell.target_stress = np.full(d, sigma3)
    cell.mass = servo_mass(cell.volume, density, d_mean, cfg.inertial)
    cell.damping = 0.0
    e0 = cell.strain.copy()
    step0 = sim.step_count
    infos: list[StepInfo] = []
    window: list[StepInfo] = []
    s_sum = np.zeros((d, d))

    def axial_strain() -> float:
        return float(1.0 - np.exp(cell.strain[ax, ax] - e0[ax, ax]))

    def make_frame() -> Frame:
        s_now = cell_stress(sim)
        s = s_sum / max(len(window), 1) if window else s_now
        s_sum[:] = 0.0
        diag = np.diag(s)
        p = float(diag.mean())
        q = 0.5 * (diag[ax] - diag[0]) if d == 2 else (diag[ax] - diag[:ax].mean()) / 3.0
        its = [i.iterations for i in window]
        meta = {
            "test": caller,
            "axial_strain": axial_strain(),
            "volumetric_strain": float(-np.trace(cell.strain - e0)),
            "strain_rate": rate,
            "inertial_number_nominal": cfg.inertial,
            "inertial_number": rate * d_mean * np.sqrt(density / p) if p > 0 else float("nan"),
            "sigma3": sigma3,
            "cell_stress": s_now.tolist(),
            "cell_stress_window": s.tolist(),
            "p_cell": p,
            "q_cell": float(q),
            "q_over_p_cell": float(q / p) if p > 0 else float("nan"),
            "q_over_p_walls": float(q / p) if p > 0 else float("nan"),
            "solid_fraction": cell_solid_fraction(sim),
            "coordination_all": mean_coordination(sim),
            "preparation_static": prep.static,
            "solver_mean_iterations": float(np.mean(its)) if its else 0.0,
            "solver_unconverged_steps": int(sum(not i.converged for i in window)),
            "solver_capped_share": capped_share(window),
            "solver_steps_in_window": len(window),
            "density": density,
            "d_mean": d_mean,
            "mu_s": float(sim.mu),
            "cohesion_number": cfg.cohesion,
            "cohesion_force": f_c,
        }
        window.clear()
        return frame_from_state(sim, metadata=meta)

    try:
        while axial_strain() < cfg.max_strain:
            if cfg.max_steps is not None and sim.step_count - step0 >= cfg.max_steps:
                break
            info = sim.step()
            infos.append(info)
            window.append(info)
            s_sum += cell_stress(sim)
            if (sim.step_count - step0) % cfg.every == 0:
                yield make_frame()
        if window:
            yield make_frame()
    finally:
        report_nonconvergence(infos, cfg.on_nonconvergence)


def _start_axial(prep: object, dim: int, caller: str, settings: ShearSettings | None, overrides: dict):
    cfg = settings_from(ShearSettings, settings, overrides, caller)
    if not isinstance(prep, PeriodicCompaction):
        raise InputTypeError(
            f"{caller}: prep must be a PeriodicCompaction (from compact_periodic), got {type(prep).__name__}",
            option="prep",
        )
    if prep.sim.dim != dim:
        other = "use periodic_triaxial for spheres" if dim == 2 else "use periodic_biaxial for disks"
        raise NSCDError(f"{caller} needs a {dim}D sample; {other}")
    cfg.check_solver(prep.sim)
    return _axial(prep, cfg, caller)


def periodic_biaxial(
    prep: PeriodicCompaction, *, settings: ShearSettings | None = None, **overrides: Any
) -> Iterator[Frame]:
    """2D biaxial compression in a periodic cell: ``L_yy = -I / t_p``, ``sigma_xx = sigma3`` by the servo; frames.

    The settings are those of the walled test
    (:class:`~granfabric.nscd.protocols.ShearSettings`: ``sigma3`` (the
    preparation's pressure when None), ``inertial``, ``max_strain`` (axial,
    engineering: ``1 - h_yy / h_yy0``), ``every``, ``d_mean``, ``density``,
    ``on_nonconvergence``, ``max_steps``, ``cohesion``, ``cohesion_range``:
    the cohesive law switched on at the start as in the walled test); the strain rate is constant (the
    walled test moves its wall at a constant velocity), the servo's
    inertial number is ``inertial`` and the lateral rates start at the
    isochoric ``I / t_p / (d - 1)``.  The frames carry the cell; their
    metadata hold ``axial_strain``, ``volumetric_strain``, the window-mean
    Love–Weber cell stress and ``p_cell``, ``q_cell = (s_yy - s_xx)/2``,
    ``q_over_p_cell`` (also as ``q_over_p_walls``, the key of the walled
    test), and the solver statistics.

    Parameters
    ----------
    prep : PeriodicCompaction
        A 2D sample from :func:`compact_periodic`; advanced in place.
    settings : ShearSettings, optional
    **overrides
        Fields of :class:`~granfabric.nscd.protocols.ShearSettings`.

    Returns
    -------
    iterator of Frame

    Raises
    ------
    NSCDError
        For a bad setting or a 3D sample.
    InputTypeError
        For an unknown keyword or a ``prep`` that is not a PeriodicCompaction.
    """
    return _start_axial(prep, 2, "periodic_biaxial", settings, overrides)


def periodic_triaxial(
    prep: PeriodicCompaction, *, settings: ShearSettings | None = None, **overrides: Any
) -> Iterator[Frame]:
    """3D triaxial compression in a periodic cell: ``L_zz = -I / t_p``, ``sigma_xx = sigma_yy = sigma3``; frames.

    As :func:`periodic_biaxial`, with ``q = (s_zz - (s_xx + s_yy)/2)/3``.

    Parameters
    ----------
    prep : PeriodicCompaction
        A 3D sample from :func:`compact_periodic`.
    settings : ShearSettings, optional
    **overrides
        Fields of :class:`~granfabric.nscd.protocols.ShearSettings`.

    Returns
    -------
    iterator of Frame

    Raises
    ------
    NSCDError
        For a bad setting or a 2D sample.
    InputTypeError
        For an unknown keyword or a ``prep`` that is not a PeriodicCompaction.
    """
    return _start_axial(prep, 3, "periodic_triaxial", settings, overrides)
