"""The simulations behind ``granfabric simulate`` and ``granfabric demo``.

:func:`simulate_biaxial` and :func:`simulate_triaxial` prepare a sample by
isotropic compaction (:func:`~granfabric.nscd.protocols.compact`), shear it
(:func:`~granfabric.nscd.protocols.biaxial` / ``triaxial``) and, when
``output`` is given, write every frame to ``output/frame_<step>.npz``
(readable with :func:`granfabric.nscd.read_frames`).  They are generators of
frames, so the caller can stream them into an analysis; ``progress`` (for
instance :func:`tqdm_progress`) is called with each frame, and its
``compaction`` method, when it has one (:func:`tqdm_stages`), with each
window of the compaction.

Imports the solver (numba) at module level: the subcommands import this
module inside their ``run``.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np

from ..contacts import Frame
from ..errors import InputTypeError
from ..nscd.frames import write_frames
from ..nscd.protocols import (
    SolverOverrides,
    biaxial,
    compact,
    compact_periodic,
    periodic_biaxial,
    periodic_triaxial,
    simple_shear,
    triaxial,
)

__all__ = ["simulate_biaxial", "simulate_shear", "simulate_triaxial", "tqdm_progress", "tqdm_stages"]


class _TqdmProgress:
    """Progress callback over a tqdm bar (see :func:`tqdm_progress`)."""

    def __init__(self, bar: Any):
        self.bar = bar

    def __call__(self, frame: Frame) -> None:
        bar, m = self.bar, frame.metadata
        strain = m["shear_strain_test"] if "shear_strain_test" in m else m["axial_strain"]
        target = min(round(100 * strain, 2), bar.total)
        bar.update(max(0.0, target - bar.n))
        bar.set_postfix(
            q_p=f"{m['q_over_p_cell'] if 'q_over_p_cell' in m else m['q_over_p_walls']:.3f}",
            it=f"{m['solver_mean_iterations']:.0f}",
            unconv=m["solver_unconverged_steps"],
            I=f"{m['inertial_number']:.1e}",
        )

    def close(self) -> None:
        """Close the bar."""
        self.bar.close()


class _StageProgress:
    """A compaction bar (steps, rms velocity, stress), then the strain bar of :func:`tqdm_progress`."""

    def __init__(self, max_strain: float, desc: str, tqdm_kwargs: dict):
        from tqdm import tqdm

        self._tqdm, self._kw, self._max_strain, self._desc = tqdm, tqdm_kwargs, max_strain, desc
        self.stage_bar: Any = tqdm(desc=f"{desc}: compaction", unit=" steps", total=None, **tqdm_kwargs)
        self.shear: _TqdmProgress | None = None

    def compaction(self, steps: int, velocity: float, stress: np.ndarray) -> None:
        """The callback of :func:`~granfabric.nscd.protocols.compact` (and ``compact_periodic``)."""
        bar = self.stage_bar
        bar.update(max(0, int(steps) - bar.n))
        bar.set_postfix(v_rms=f"{velocity:.1e}", stress=f"{float(np.mean(stress)):.3g}")

    def __call__(self, frame: Frame) -> None:
        if self.shear is None:  # the first frame of the test: the compaction is over
            self.stage_bar.close()
            kw = {**self._kw, "desc": f"{self._desc}: shear"}
            self.shear = _TqdmProgress(self._tqdm(total=round(100 * self._max_strain, 2), unit="% strain", **kw))
        self.shear(frame)

    @property
    def bar(self) -> Any:
        """The bar of the current stage."""
        return self.stage_bar if self.shear is None else self.shear.bar

    def close(self) -> None:
        """Close both bars."""
        self.stage_bar.close()
        if self.shear is not None:
            self.shear.close()


def tqdm_stages(max_strain: float, desc: str, **tqdm_kwargs: Any) -> _StageProgress:
    """Progress of a whole run: a compaction bar, then the strain bar of :func:`tqdm_progress`.

    Parameters
    ----------
    max_strain : float
        Final strain of the test: the second bar advances in per cent of it.
    desc : str
        The run's name: the bars read ``desc: compaction`` (steps so far,
        rms velocity in units of the reference velocity, mean stress of the
        last window) and ``desc: shear``.
    **tqdm_kwargs
        Passed to ``tqdm.tqdm`` (``file``, ...).  As in :func:`tqdm_progress`
        the bars show only on a terminal unless ``disable`` is given or
        ``TQDM_DISABLE`` decides: no carriage-return frames go into files.

    Returns
    -------
    callable
        Called with each frame of the test; its ``compaction`` method is the
        ``progress`` callback of the compaction.  Call ``close()`` when done.
    """
    import os

    if "TQDM_DISABLE" not in os.environ:
        tqdm_kwargs.setdefault("disable", None)
    return _StageProgress(max_strain, desc, tqdm_kwargs)


def tqdm_progress(max_strain: float, **tqdm_kwargs: Any) -> _TqdmProgress:
    """A progress callback showing axial strain, q/p and solver convergence.

    Parameters
    ----------
    max_strain : float
        Final axial strain: the bar advances in per cent of it.
    **tqdm_kwargs
        Passed to ``tqdm.tqdm`` (``desc``, ``file``, ...).  The bar shows
        only on a terminal (``disable=None``) unless ``disable`` is given or
        the ``TQDM_DISABLE`` environment variable decides, so no carriage-return
        frames go into log files.

    Returns
    -------
    callable
        Called with each frame; shows the frame's ``q_over_p_walls``,
        ``solver_mean_iterations``, ``solver_unconverged_steps`` and
        ``inertial_number`` metadata.  Its ``bar`` attribute is the tqdm bar:
        call ``bar.close()`` when done.
    """
    import os

    from tqdm import tqdm

    if "TQDM_DISABLE" not in os.environ:
        tqdm_kwargs.setdefault("disable", None)  # None: off when the stream is not a terminal
    return _TqdmProgress(tqdm(total=round(100 * max_strain, 2), unit="% strain", **tqdm_kwargs))


def _simulate(
    dim: int,
    shear: Callable[..., Iterator[Frame]],
    *,
    n: int,
    mu_s: float,
    route: str,
    pressure: float,
    inertial: float,
    max_strain: float,
    every: int,
    seed: int,
    output: str | os.PathLike | None,
    progress: Callable[[Frame], Any] | None,
    size_ratio: float,
    distribution: str,
    dt: float | None,
    max_steps: int | None,
    on_nonconvergence: str,
    cohesion: float = 0.0,
    shape: str = "disk",
    compaction_cohesion: float = 0.0,
    solver_settings: SolverOverrides | None = None,
) -> Iterator[Frame]:
    rng = np.random.default_rng(seed)
    prep = compact(
        n,
        dim,
        shape=shape,
        cohesion=compaction_cohesion,
        pressure=pressure,
        mu_s=mu_s,
        route=route,
        rng=rng,
        size_ratio=size_ratio,
        distribution=distribution,
        dt=dt,
        on_nonconvergence=on_nonconvergence,
        progress=getattr(progress, "compaction", None),
    )
    frames = shear(
        prep,
        sigma3=pressure,
        inertial=inertial,
        max_strain=max_strain,
        every=every,
        on_nonconvergence=on_nonconvergence,
        max_steps=max_steps,
        cohesion=cohesion,
        **_solver_fields(solver_settings),
    )
    if output is not None:
        frames = write_frames(frames, output)
    for fr in frames:
        if progress is not None:
            progress(fr)
        yield fr


def _solver_fields(solver_settings: SolverOverrides | None) -> dict:
    """The fields of ``solver_settings`` as keywords of a shear test (none when None)."""
    if solver_settings is None:
        return {}
    if type(solver_settings) is not SolverOverrides:  # a ShearSettings would lose its other fields here
        raise InputTypeError(
            f"solver_settings must be a SolverOverrides, got {type(solver_settings).__name__}",
            option="solver_settings",
        )
    return {f.name: getattr(solver_settings, f.name) for f in dataclasses.fields(SolverOverrides)}


def simulate_biaxial(
    n: int = 500,
    *,
    mu_s: float = 0.5,
    route: str = "dense",
    pressure: float = 1.0,
    inertial: float = 1e-3,
    max_strain: float = 0.3,
    every: int = 100,
    seed: int = 0,
    output: str | os.PathLike | None = None,
    progress: Callable[[Frame], Any] | None = None,
    size_ratio: float = 2.0,
    distribution: str = "uniform",
    dt: float | None = None,
    max_steps: int | None = None,
    on_nonconvergence: str = "warn",
    cohesion: float = 0.0,
    shape: str = "disk",
    compaction_cohesion: float = 0.0,
    solver_settings: SolverOverrides | None = None,
) -> Iterator[Frame]:
    """2D biaxial test of ``n`` polydisperse disks (or polygons): compaction, then shear at constant lateral stress.

    Parameters
    ----------
    n : int
        Number of disks.
    mu_s : float
        Interparticle friction coefficient.
    route : {"dense", "loose"}
        Preparation: ``"dense"`` compacts without friction, ``"loose"`` with it.
    pressure : float
        The compaction pressure and the lateral stress ``sigma3``.
    inertial : float
        Inertial number ``I = eps_dot <d> sqrt(rho/p)`` of the shear.
    max_strain : float
        Final axial strain.
    every : int
        A frame every ``every`` time steps.
    seed : int
        Seed of ``numpy.random.default_rng`` for the initial packing.
    output : path, optional
        Directory to write every frame to, as ``frame_<step>.npz``.
    progress : callable, optional
        Called with each frame (e.g. :func:`tqdm_progress`).
    size_ratio : float
        Ratio of the largest to the smallest diameter.
    distribution : {"uniform", "volume", "seed3"}
        Size distribution (:func:`~granfabric.nscd.protocols.random_radii`);
        ``"seed3"`` is the seed's three sizes (section 6), with ``size_ratio`` 2.
    dt : float, optional
        Time step (default: that of :func:`~granfabric.nscd.protocols.compact`).
    max_steps : int, optional
        Stop shearing after this many steps.
    on_nonconvergence : {"warn", "raise", "ignore"}
        What the solver does when a Gauss-Seidel solve stops unconverged.
    cohesion : float
        Cohesion number ``eta = f_c / (p <d>^(d-1))`` of the shear
        (:class:`~granfabric.nscd.protocols.ShearSettings`); 0: no adhesion
        (or the preparation's, with ``compaction_cohesion``).
    compaction_cohesion : float
        Cohesion number of a cohesive preparation
        (:class:`~granfabric.nscd.protocols.CompactionSettings` ``cohesion``:
        the particles adhere while compacting and keep their law into the
        shear unless ``cohesion`` sets another); 0: none.
    shape : {"disk", "pentagon", "triangle", "square", "hexagon"}
        Particle shape (:class:`~granfabric.nscd.protocols.CompactionSettings`):
        a polygon is inscribed in the disk of the size distribution, so the
        sizes are circumscribed diameters.
    solver_settings : SolverOverrides, optional
        The shear's contact solver (``solver``, ``tol``, ``max_iter``,
        ``sweep_check_every``; :class:`~granfabric.nscd.protocols.SolverOverrides`);
        None: the compaction's (NLGS, ``tol`` 1.666e-4, ``max_iter`` 1000).

    Yields
    ------
    Frame
        One per output step, with the run's metadata (``axial_strain``,
        ``q_over_p_walls``, ``inertial_number``, ``preparation_static``, ...).
    """
    return _simulate(
        2,
        biaxial,
        n=n,
        mu_s=mu_s,
        route=route,
        pressure=pressure,
        inertial=inertial,
        max_strain=max_strain,
        every=every,
        seed=seed,
        output=output,
        progress=progress,
        size_ratio=size_ratio,
        distribution=distribution,
        dt=dt,
        max_steps=max_steps,
        on_nonconvergence=on_nonconvergence,
        cohesion=cohesion,
        shape=shape,
        compaction_cohesion=compaction_cohesion,
        solver_settings=solver_settings,
    )


def simulate_triaxial(
    n: int = 500,
    *,
    mu_s: float = 0.5,
    route: str = "dense",
    pressure: float = 1.0,
    inertial: float = 1e-3,
    max_strain: float = 0.3,
    every: int = 100,
    seed: int = 0,
    output: str | os.PathLike | None = None,
    progress: Callable[[Frame], Any] | None = None,
    size_ratio: float = 2.0,
    distribution: str = "uniform",
    dt: float | None = None,
    max_steps: int | None = None,
    on_nonconvergence: str = "warn",
    cohesion: float = 0.0,
    compaction_cohesion: float = 0.0,
    solver_settings: SolverOverrides | None = None,
) -> Iterator[Frame]:
    """3D triaxial test of ``n`` polydisperse spheres: compaction, then shear at constant lateral stress.

    The parameters and the frames yielded are those of :func:`simulate_biaxial`.
    """
    return _simulate(
        3,
        triaxial,
        n=n,
        mu_s=mu_s,
        route=route,
        pressure=pressure,
        inertial=inertial,
        max_strain=max_strain,
        every=every,
        seed=seed,
        output=output,
        progress=progress,
        size_ratio=size_ratio,
        distribution=distribution,
        dt=dt,
        max_steps=max_steps,
        on_nonconvergence=on_nonconvergence,
        cohesion=cohesion,
        compaction_cohesion=compaction_cohesion,
        solver_settings=solver_settings,
    )


def simulate_shear(
    n: int = 500,
    *,
    dim: int = 2,
    mu_s: float = 0.5,
    route: str = "dense",
    pressure: float = 1.0,
    inertial: float = 1e-3,
    max_strain: float = 1.0,
    every: int = 100,
    seed: int = 0,
    output: str | os.PathLike | None = None,
    progress: Callable[[Frame], Any] | None = None,
    size_ratio: float = 2.0,
    dt: float | None = None,
    max_steps: int | None = None,
    on_nonconvergence: str = "warn",
    test: str = "shear",
    distribution: str = "uniform",
    cohesion: float = 0.0,
    solver_settings: SolverOverrides | None = None,
) -> Iterator[Frame]:
    """Simple shear of ``n`` disks (``dim=2``) or spheres (``dim=3``) in a periodic cell at constant normal stress.

    Compaction by the cell servo
    (:func:`~granfabric.nscd.protocols.compact_periodic`), then
    :func:`~granfabric.nscd.protocols.simple_shear` with ``sigma_n =
    pressure`` to the shear strain ``max_strain``.  The other parameters are
    those of :func:`simulate_biaxial`; the frames carry the periodic cell and
    the metadata ``shear_strain_test``, ``q_over_p_cell``,
    ``sigma_yy_window``, ``inertial_number``, ``preparation_static``, ...
    With ``test="biaxial"`` (2D) or ``"triaxial"`` (3D) the prepared cell is
    compressed axially instead (:func:`~granfabric.nscd.protocols.periodic_biaxial`,
    ``periodic_triaxial``: ``sigma3 = pressure``, ``max_strain`` axial), with
    the metadata of the walled tests (``axial_strain``, ``q_over_p_walls``, ...).
    ``cohesion`` is the cohesion number ``eta = f_c / (p <d>^(d-1))`` of the
    test (the cohesive law switched on at its start, across the periodic
    faces too); 0: no adhesion.  ``solver_settings``: as for
    :func:`simulate_biaxial` (NLGS only in a periodic cell).
    """
    fields = _solver_fields(solver_settings)
    rng = np.random.default_rng(seed)
    prep = compact_periodic(
        n,
        dim,
        pressure=pressure,
        mu_s=mu_s,
        route=route,
        rng=rng,
        size_ratio=size_ratio,
        distribution=distribution,
        dt=dt,
        on_nonconvergence=on_nonconvergence,
        progress=getattr(progress, "compaction", None),
    )
    if test != "shear":
        axial = periodic_biaxial if test == "biaxial" else periodic_triaxial
        frames = axial(
            prep,
            sigma3=pressure,
            inertial=inertial,
            max_strain=max_strain,
            every=every,
            on_nonconvergence=on_nonconvergence,
            max_steps=max_steps,
            cohesion=cohesion,
            **fields,
        )
    else:
        frames = simple_shear(
            prep,
            sigma_n=pressure,
            inertial=inertial,
            max_strain=max_strain,
            every=every,
            on_nonconvergence=on_nonconvergence,
            max_steps=max_steps,
            cohesion=cohesion,
            **fields,
        )
    if output is not None:
        frames = write_frames(frames, output)
    for fr in frames:
        if progress is not None:
            progress(fr)
        yield fr
