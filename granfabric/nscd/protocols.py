"""Sample preparation and boundary-driven tests in a box of plane walls.

* :func:`random_packing` – polydisperse disks/spheres on a jittered lattice
  (a loose "gas", no overlaps) in a box of walls.
* :func:`compact` – isotropic compaction by stress-controlled walls to a
  static state; ``route="dense"`` switches friction off while compacting,
  ``route="loose"`` keeps it on (the seed's dense and loose samples).
* :func:`biaxial` (2D) and :func:`triaxial` (3D) – the top wall moves down
  at constant velocity, the lateral walls carry a constant stress
  ``sigma3``; generators yielding a :class:`~granfabric.Frame` every ``every``
  steps.

Units: any consistent set; lengths are in the units of the radii.  The
inertial number is ``I = eps_dot <d> sqrt(rho / p)`` with ``<d>`` the mean
diameter, ``rho`` the particle density and ``p`` the mean wall stress.

Box walls are named ``left``/``right`` (axis x), ``back``/``front`` (axis y,
3D only) and ``bottom``/``top`` (the last axis, the axial direction).  The
wall at the lower end of each axis is fixed; the upper one is driven.
"""

from __future__ import annotations

import contextlib
import dataclasses
from collections.abc import Callable, Iterator

import numpy as np

from ..contacts import Frame
from .frames import frame_from_state
from .solver import ContactDynamics, NSCDError, Wall, report_nonconvergence

__all__ = [
    "Box",
    "CompactionResult",
    "biaxial",
    "compact",
    "inertial_number",
    "random_packing",
    "random_radii",
    "triaxial",
    "wall_stress",
]

_NAMES = {2: (("left", "right"), ("bottom", "top")), 3: (("left", "right"), ("back", "front"), ("bottom", "top"))}


@dataclasses.dataclass(frozen=True)
class Box:
    """Index of the walls bounding an axis-aligned box: ``pairs[a] = (lower, upper)``."""

    dim: int
    pairs: tuple

    @classmethod
    def standard(cls, dim: int) -> Box:
        return cls(dim, tuple((2 * a, 2 * a + 1) for a in range(dim)))

    def bounds(self, points: np.ndarray):
        """Lower and upper corners from the wall points, shape (d,) each."""
        lo = np.array([points[self.pairs[a][0], a] for a in range(self.dim)])
        hi = np.array([points[self.pairs[a][1], a] for a in range(self.dim)])
        return lo, hi

    def lengths(self, sim: ContactDynamics) -> np.ndarray:
        lo, hi = self.bounds(np.array([wl.point for wl in sim.walls]))
        return hi - lo

    def face_areas(self, sim: ContactDynamics) -> np.ndarray:
        """Area of the faces normal to each axis (a length in 2D)."""
        L = self.lengths(sim)
        return np.array([np.prod(np.delete(L, a)) for a in range(self.dim)])


def box_walls(lo, hi, *, mu_wall: float = 0.0) -> list[Wall]:
    """Walls of the box ``[lo, hi]`` (normals into the box), all fixed."""
    lo = np.asarray(lo, float)
    hi = np.asarray(hi, float)
    d = lo.size
    out = []
    for a in range(d):
        e = np.zeros(d)
        e[a] = 1.0
        out.append(Wall(_NAMES[d][a][0], lo.copy(), e, mu=mu_wall))
        out.append(Wall(_NAMES[d][a][1], hi.copy(), -e, mu=mu_wall))
    return out


def random_radii(
    n: int, rng: np.random.Generator, *, d_mean: float = 1.0, size_ratio: float = 2.0, distribution: str = "uniform"
) -> np.ndarray:
    """Random radii with ``r_max / r_min = size_ratio``.

    ``distribution="uniform"``: radii uniform in ``[r_min, r_max]``;
    ``"volume"``: uniform distribution of particle volume (area in 2D) over
    the size classes, i.e. a radius pdf proportional to ``r^-d`` (here with
    ``d = 2``, the usual choice of 2D CD studies).  The radii are rescaled so
    that their mean diameter is ``d_mean``.
    """
    if size_ratio < 1:
        raise NSCDError(f"size_ratio must be >= 1, got {size_ratio!r}")
    u = rng.random(n)
    if distribution == "uniform":
        r = 1.0 + (size_ratio - 1.0) * u
    elif distribution == "volume":
        # inverse CDF of pdf ~ r^-2 on [1, s]
        r = 1.0 / (1.0 - u * (1.0 - 1.0 / size_ratio)) if size_ratio > 1 else np.ones(n)
    else:
        raise NSCDError(f"distribution must be 'uniform' or 'volume', got {distribution!r}")
    return r * (0.5 * d_mean / r.mean())


def random_packing(
    n: int,
    dim: int,
    rng: np.random.Generator,
    *,
    d_mean: float = 1.0,
    size_ratio: float = 2.0,
    distribution: str = "uniform",
    aspect: float = 1.0,
    spacing: float = 1.05,
):
    """Positions and radii of ``n`` non-overlapping particles in a box.

    Particles are put on a square/cubic lattice of pitch ``spacing * 2 r_max``
    in random order with random jitter inside their cell; ``aspect`` is the
    ratio of the box height (last axis) to its width.

    Returns
    -------
    position : ndarray, shape (n, dim)
    radius : ndarray, shape (n,)
    lo, hi : ndarray, shape (dim,)
        Box corners.
    """
    r = random_radii(n, rng, d_mean=d_mean, size_ratio=size_ratio, distribution=distribution)
    pitch = spacing * 2.0 * r.max()
    m_w = int(np.ceil((n / aspect) ** (1.0 / dim)))
    m_h = int(np.ceil(n / m_w ** (dim - 1)))
    counts = [m_w] * (dim - 1) + [m_h]
    grid = np.stack(np.meshgrid(*[np.arange(c) for c in counts], indexing="ij"), -1).reshape(-1, dim)
    grid = grid[np.argsort(grid[:, -1], kind="stable")][:n]  # fill from the bottom layer up
    centres = (grid + 0.5) * pitch
    slack = 0.5 * pitch - r
    x = centres + (rng.random((n, dim)) * 2 - 1) * slack[:, None]
    lo = np.zeros(dim)
    hi = np.array(counts, float) * pitch
    return x, r, lo, hi


def wall_stress(sim: ContactDynamics, box: Box) -> np.ndarray:
    """Principal stresses along the box axes from the wall forces.

    ``sigma_a = (|F_lower . e_a| + |F_upper . e_a|) / (2 A_a)`` with ``A_a``
    the current face area (a length in 2D); compression positive.
    """
    f = sim.wall_forces()
    A = box.face_areas(sim)
    s = np.empty(box.dim)
    for a, (lo, hi) in enumerate(box.pairs):
        s[a] = 0.5 * (abs(f[lo, a]) + abs(f[hi, a])) / A[a]
    return s


def inertial_number(strain_rate: float, d_mean: float, pressure: float, density: float) -> float:
    """``I = eps_dot <d> sqrt(rho / p)``."""
    return float(strain_rate * d_mean * np.sqrt(density / pressure))


@dataclasses.dataclass
class CompactionResult:
    """Outcome of :func:`compact`: the simulation, its box and whether it got static."""

    sim: ContactDynamics
    box: Box
    static: bool
    steps: int
    solid_fraction: float
    coordination: float
    stress: np.ndarray
    unconverged_steps: int
    approach_steps: int = 0


def _solid_fraction(sim, box):
    vol = np.pi * sim.r**2 if sim.dim == 2 else 4 / 3 * np.pi * sim.r**3
    return float(vol.sum() / np.prod(box.lengths(sim)))


def _coordination(sim):
    if sim.c1.size == 0:
        return 0.0
    pn = np.einsum("ij,ij->i", sim.P, sim.normal)
    pp = (pn > 0) & (sim.c2 >= 0)
    return 2.0 * pp.sum() / sim.n_particles


def _set_stress_walls(sim, box, stresses, driven_axes):
    A = box.face_areas(sim)
    for a in driven_axes:
        wl = sim.walls[box.pairs[a][1]]
        wl.force = float(stresses[a] * A[a])


def compact(
    n: int = 400,
    dim: int = 2,
    *,
    pressure: float = 1.0,
    mu_s: float = 0.5,
    route: str = "dense",
    rng: np.random.Generator | None = None,
    d_mean: float = 1.0,
    size_ratio: float = 2.0,
    distribution: str = "uniform",
    density: float = 1.0,
    aspect: float = 1.0,
    dt: float | None = None,
    wall_mass: float | None = None,
    tol: float = 1.666e-4,
    max_iter: int = 1000,
    max_steps: int = 20000,
    static_velocity: float = 1e-3,
    static_stress: float = 2e-2,
    static_volume: float = 1e-4,
    check_every: int | None = None,
    quench: bool = True,
    approach: bool = True,
    approach_dt: float | None = None,
    approach_tol: float = 1e-3,
    approach_max_iter: int = 300,
    approach_stress: float = 0.1,
    approach_volume: float = 2e-5,
    approach_max_steps: int | None = None,
    damped_windows: int = 3,
    on_nonconvergence: str = "warn",
    progress: Callable | None = None,
) -> CompactionResult:
    """Isotropic compaction of a random packing by stress-controlled walls.

    The lower walls are fixed; each upper wall carries the force
    ``pressure * A`` (``A`` the current face area) and has mass
    ``wall_mass`` (default ``m_total / n^(1/d)``, the mass of about one
    row of particles).  No gravity.

    ``route="dense"``: particle friction 0 while the packing is
    compressed (then set to ``mu_s``); ``route="loose"``: friction ``mu_s``
    throughout.  Wall friction is 0.  The dense route stays frictionless
    until the static criterion is met: switching friction on earlier
    (tried, at the end of the approach) freezes a hypostatic packing
    (120 disks: z* 3.08 instead of the frictionless jammed ~3.6-3.8).

    Approach (``approach=True``, default).  The loose initial lattice is
    first compressed by *kinetic damping* (dynamic relaxation: every
    particle and wall velocity is zeroed whenever the total kinetic energy,
    walls included, has passed a maximum), with a coarser time step
    ``approach_dt`` (default ``5 dt``, at most ``0.1 t_ref`` unless ``dt`` is
    larger; lowered step by step so that nothing moves more than half the
    alert distance in one step; the alert distance is raised to at least
    ``0.25 r_min`` meanwhile) and a looser solver
    (``approach_tol``, ``approach_max_iter``), until over a window of
    ``5 t_ref`` (simulated time) the solid fraction changes by less than ``approach_volume``
    (relative, default 2e-5) and every wall stress averaged over the window lies within
    ``approach_stress * p`` of ``p``, or for at most ``approach_max_steps``
    steps (default half of ``max_steps``, so that the static criterion,
    never tested during the approach, always is afterwards).  Only then does
    the relaxation below start, with ``dt``, ``tol`` and ``max_iter``; its
    first ``damped_windows`` windows are run with kinetic damping and the
    ``"gap"`` Signorini law, which pushes apart the overlaps left by the
    approach's loose solves (up to a few 1e-3 <d>; the default IQS law never
    would), the later windows with the solver's own law.  On 2,000 disks
    (default settings, ``dt = 0.05 t_ref``, IQS law) the dense route met the
    static criterion after 4,383 steps (103 s on 2 cores, another run
    beside it) and the loose route after 2,294 steps (51 s); without the
    approach the dense packing was still at solid fraction 0.67 after 6,000
    steps (the wall re-accelerates from rest after every quench).
    ``approach=False`` gives the fixed-window relaxation from the start.

    Relaxation.  The run is cut into windows of ``check_every`` steps
    (default: the number of steps in ``t_ref = <d> sqrt(rho/p)``, at least
    10).  With ``quench=True`` (default) every particle and wall velocity is
    set to zero at the end of each window (kinetic-energy quenching, a
    standard way of draining energy when preparing rigid packings: rigid
    contacts are perfectly inelastic but frictionless sliding and the
    finite Gauss–Seidel accuracy otherwise keep the packing creeping).  The
    velocities measured at the end of a window have then grown from rest in
    ``check_every`` steps: they measure the residual force imbalance.

    Static criterion, tested at the end of every window, with
    ``v_ref = sqrt(p/rho)`` and ``m_ref`` the mean particle mass:

    * kinetic energy per particle ``< static_velocity**2 * m_ref v_ref**2 / 2``
      (default ``static_velocity = 1e-3``);
    * every driven wall slower than ``static_velocity * v_ref``;
    * every wall stress, averaged over the window, within
      ``static_stress * p`` of ``p`` (default 2%);
    * the solid fraction changed by less than ``static_volume`` (relative)
      over the window.

    With the approach on (and ``quench=True``), each checked window is
    preceded by ``damped_windows`` windows of kinetic damping (default 3;
    0 for none): the check itself stays as above, on velocities grown from
    rest over one window, and the solid-fraction change is taken over the
    checked window.  On 2,000 loose (frictional) disks the solid fraction rose 3-5x
    faster than quenching at the end of every window.

    If ``max_steps`` is reached first, ``static`` is False in the result
    (reported, not hidden); the run never takes more than ``max_steps``
    steps, and the criterion is only tested on whole windows.  At the end friction is set to ``mu_s`` and all
    velocities are zeroed.

    Returns
    -------
    CompactionResult
    """
    if route not in ("dense", "loose"):
        raise NSCDError(f"route must be 'dense' or 'loose', got {route!r}")
    rng = np.random.default_rng(0) if rng is None else rng
    x, r, lo, hi = random_packing(
        n, dim, rng, d_mean=d_mean, size_ratio=size_ratio, distribution=distribution, aspect=aspect
    )
    walls = box_walls(lo, hi)
    t_ref = d_mean * np.sqrt(density / pressure)
    sim = ContactDynamics(
        x,
        r,
        dt=0.02 * t_ref if dt is None else dt,
        density=density,
        mu=0.0 if route == "dense" else mu_s,
        walls=walls,
        tol=tol,
        max_iter=max_iter,
        rng=rng,
    )
    if check_every is None:
        check_every = max(10, int(round(t_ref / sim.dt)))
    box = Box.standard(dim)
    mw = float(sim.m.sum() / n ** (1.0 / dim)) if wall_mass is None else float(wall_mass)
    driven = [sim.walls[box.pairs[a][1]] for a in range(dim)]
    for wl in driven:
        wl.mode, wl.mass = "force", mw
    target = np.full(dim, pressure)
    v_ref = np.sqrt(pressure / density)
    ke_max = 0.5 * static_velocity**2 * float(sim.m.mean()) * v_ref**2
    static = False
    infos = []
    steps = 0
    phi_old = _solid_fraction(sim, box)
    approach_steps = 0
    if approach:
        approach_steps = _approach(
            sim,
            box,
            driven,
            target,
            t_ref,
            max_steps // 2 if approach_max_steps is None else min(int(approach_max_steps), max_steps),
            max(sim.dt, min(5.0 * sim.dt, 0.1 * t_ref)) if approach_dt is None else float(approach_dt),
            approach_tol,
            approach_max_iter,
            approach_stress,
            approach_volume,
            infos,
            progress,
            v_ref,
        )
        steps = approach_steps
        phi_old = _solid_fraction(sim, box)
    corrected = False
    while steps + check_every <= max_steps:  # only whole windows are checked
        if approach and quench and damped_windows > 0:
            # damped windows, leaving room for the checked one
            k = min(damped_windows * check_every, max_steps - steps - check_every)
            if k > 0:
                # the overlaps left by the approach's loose solves are pushed
                # apart in the first damped windows (gap law), the receding
                # velocities drained by the kinetic damping; every later
                # window uses sim's own law (the gap law in all of them kept
                # 2,000 frictionless disks creeping at rms v ~ 2e-3 v_ref)
                with _signorini_law(sim, sim.signorini if corrected else "gap"):
                    steps += _kinetic_damping(sim, box, driven, target, k, infos)[1]
                corrected = True
                _quench(sim)
                phi_old = _solid_fraction(sim, box)
        s = sum(_stress_controlled_step(sim, box, target, infos) for _ in range(check_every)) / check_every
        steps += check_every
        ke = sim.kinetic_energy() / n
        vwall = max(abs(wl.velocity) for wl in driven)
        phi = _solid_fraction(sim, box)
        dphi = abs(phi - phi_old) / phi
        phi_old = phi
        if progress is not None:
            progress(steps, _rms_velocity(sim) / v_ref, s)
        if (
            ke < ke_max
            and vwall < static_velocity * v_ref
            and dphi < static_volume
            and np.all(np.abs(s - pressure) < static_stress * pressure)
        ):
            static = True
            break
        if quench:
            _quench(sim)
    sim.mu = mu_s
    _quench(sim)
    bad = report_nonconvergence(infos, on_nonconvergence)
    return CompactionResult(
        sim,
        box,
        static,
        steps,
        _solid_fraction(sim, box),
        _coordination(sim),
        wall_stress(sim, box),
        bad,
        approach_steps,
    )


def _approach(
    sim, box, driven, target, t_ref, max_steps, dt, tol, max_iter, stress_tol, volume_tol, infos, progress, v_ref
):
    """Kinetic-damping compression of :func:`compact`; returns the steps taken.

    The solver's ``dt``, ``tol`` and ``max_iter`` are restored on return.
    """
    saved = sim.dt, sim.tol, sim.max_iter, sim.alert
    sim.tol, sim.max_iter = float(tol), int(max_iter)
    sim.alert = max(sim.alert, 0.25 * float(sim.r.min()))
    window = 5.0 * t_ref
    pressure = float(target[0])

    steps = 0
    phi_old = _solid_fraction(sim, box)
    try:
        while steps < max_steps:
            s, k = _kinetic_damping(
                sim, box, driven, target, max_steps - steps, infos, dt_max=float(dt), duration=window
            )
            steps += k
            phi = _solid_fraction(sim, box)
            dphi = abs(phi - phi_old) / phi
            phi_old = phi
            if progress is not None:
                progress(steps, _rms_velocity(sim) / v_ref, s)
            if dphi < volume_tol and np.all(np.abs(s - pressure) < stress_tol * pressure):
                break
    finally:
        sim.dt, sim.tol, sim.max_iter, sim.alert = saved
        _quench(sim)
    return steps


def _kinetic_damping(sim, box, driven, target, n_steps, infos, dt_max=None, duration=None):
    """``n_steps`` steps with stress-controlled walls, zeroing every velocity
    whenever the kinetic energy (particles and driven walls) has passed a
    maximum; returns the wall stresses averaged over the steps.

    With ``dt_max`` the time step is chosen before every step as
    ``min(dt_max, alert / (2 v_max))``, ``v_max`` the largest particle or wall
    speed, so that nothing moves more than half the alert distance in a step
    (a contact missed by the detection becomes an overlap, which the IQS
    law keeps and the gap law pushes apart violently: seen with a fixed
    ``0.1 t_ref`` on 2,000 disks and the earlier g/(h theta) law, rms
    velocity 9 v_ref).  With ``duration``
    the run stops early once that much simulated time has passed.
    """
    s = np.zeros(sim.dim)
    e_old = 0.0
    t_end = None if duration is None else sim.time + duration
    k = 0
    while k < n_steps and (t_end is None or sim.time < t_end):
        k += 1
        if dt_max is not None:
            v_max = float(np.sqrt((sim.v**2).sum(1).max())) if sim.n_particles else 0.0
            v_max = max([v_max] + [abs(wl.velocity) for wl in driven])
            sim.dt = dt_max if v_max * dt_max <= 0.5 * sim.alert else 0.5 * sim.alert / v_max
        s += _stress_controlled_step(sim, box, target, infos)
        e = sim.kinetic_energy() + 0.5 * sum(wl.mass * wl.velocity**2 for wl in driven)
        if e < e_old:
            _quench(sim)
            e = 0.0
        e_old = e
    return s / max(k, 1), k


@contextlib.contextmanager
def _signorini_law(sim, law: str):
    """Run the enclosed steps with Signorini law ``law``; restore sim's own after."""
    saved, sim.signorini = sim.signorini, law
    try:
        yield
    finally:
        sim.signorini = saved


def _stress_controlled_step(sim, box, target, infos) -> np.ndarray:
    """One step with every driven wall carrying ``target * A``; returns the
    wall stresses after it.
    """
    _set_stress_walls(sim, box, target, range(sim.dim))
    infos.append(sim.step())
    return wall_stress(sim, box)


def _rms_velocity(sim) -> float:
    """``sqrt(2 KE / (P <m>))``: the particles' rms velocity, rotation included."""
    return float(np.sqrt(2 * sim.kinetic_energy() / sim.n_particles / sim.m.mean()))


def _quench(sim):
    sim.v[:] = 0.0
    sim.w[:] = 0.0
    for wl in sim.walls:
        if wl.mode == "force":
            wl.velocity = 0.0


def _shear(
    prep: CompactionResult,
    *,
    sigma3: float | None,
    inertial: float,
    max_strain: float,
    every: int,
    d_mean: float | None,
    density: float,
    on_nonconvergence: str,
    max_steps: int | None,
) -> Iterator[Frame]:
    sim, box = prep.sim, prep.box
    d = sim.dim
    ax = d - 1
    if sigma3 is None:
        sigma3 = float(prep.stress.mean())
    if d_mean is None:
        d_mean = float(2 * sim.r.mean())
    rate = inertial / (d_mean * np.sqrt(density / sigma3))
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
    infos = []
    window = []
    s_sum = np.zeros(d)

    def make_frame():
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
            "solid_fraction": _solid_fraction(sim, box),
            "coordination_all": _coordination(sim),
            "preparation_static": prep.static,
            "solver_mean_iterations": float(np.mean(its)) if its else 0.0,
            "solver_max_iterations": int(max(its)) if its else 0,
            "solver_unconverged_steps": int(sum(not i.converged for i in window)),
            "solver_steps_in_window": len(window),
            "density": density,
            "d_mean": d_mean,
            "mu_s": float(sim.mu),
        }
        window.clear()
        return frame_from_state(sim, box=box, metadata=meta)

    strain = 0.0
    try:
        while strain < max_strain:
            if max_steps is not None and sim.step_count - step0 >= max_steps:
                break
            A = box.face_areas(sim)
            for a in lateral:
                sim.walls[box.pairs[a][1]].force = float(stresses[a] * A[a])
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
        report_nonconvergence(infos, on_nonconvergence)


def biaxial(
    prep: CompactionResult,
    *,
    sigma3: float | None = None,
    inertial: float = 1e-3,
    max_strain: float = 0.3,
    every: int = 100,
    d_mean: float | None = None,
    density: float = 1.0,
    on_nonconvergence: str = "warn",
    max_steps: int | None = None,
) -> Iterator[Frame]:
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
    """
    if prep.sim.dim != 2:
        raise NSCDError("biaxial needs a 2D sample; use triaxial for spheres")
    return _shear(
        prep,
        sigma3=sigma3,
        inertial=inertial,
        max_strain=max_strain,
        every=every,
        d_mean=d_mean,
        density=density,
        on_nonconvergence=on_nonconvergence,
        max_steps=max_steps,
    )


def triaxial(
    prep: CompactionResult,
    *,
    sigma3: float | None = None,
    inertial: float = 1e-3,
    max_strain: float = 0.3,
    every: int = 100,
    d_mean: float | None = None,
    density: float = 1.0,
    on_nonconvergence: str = "warn",
    max_steps: int | None = None,
) -> Iterator[Frame]:
    """3D triaxial compression (axial = z); lateral walls at constant ``sigma3``.

    As :func:`biaxial`, with ``p = (s1+s2+s3)/3`` and ``q = (s1 - s3)/3``
    (the seed's 3D deviator; ``s3`` the mean lateral stress).
    """
    if prep.sim.dim != 3:
        raise NSCDError("triaxial needs a 3D sample; use biaxial for disks")
    return _shear(
        prep,
        sigma3=sigma3,
        inertial=inertial,
        max_strain=max_strain,
        every=every,
        d_mean=d_mean,
        density=density,
        on_nonconvergence=on_nonconvergence,
        max_steps=max_steps,
    )
