"""Entry points for the ``granfabric simulate`` command line.

:func:`simulate_biaxial` and :func:`simulate_triaxial` prepare a sample by
isotropic compaction (:func:`~granfabric.nscd.protocols.compact`), shear it
(:func:`~granfabric.nscd.protocols.biaxial` / ``triaxial``) and, when
``output`` is given, write every frame to ``output/frame_<step>.npz``
(readable with :func:`granfabric.nscd.read_frames`).  They are generators of
frames, so the caller can stream them into an analysis; ``progress`` (for
instance :func:`tqdm_progress`) is called with each frame.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator

import numpy as np

from ..contacts import Frame
from .frames import write_frames
from .protocols import biaxial, compact, triaxial

__all__ = ["simulate_biaxial", "simulate_triaxial", "tqdm_progress"]


def tqdm_progress(max_strain: float, **tqdm_kwargs) -> Callable[[Frame], None]:
    """A progress callback showing axial strain, q/p and solver convergence.

    The bar advances in per cent of axial strain up to ``max_strain``.
    Needs ``tqdm``; call ``.close()`` on the returned callback's ``bar``.
    """
    from tqdm import tqdm

    bar = tqdm(total=round(100 * max_strain, 2), unit="% strain", **tqdm_kwargs)

    def cb(frame: Frame) -> None:
        m = frame.metadata
        target = min(round(100 * m["axial_strain"], 2), bar.total)
        bar.update(max(0.0, target - bar.n))
        bar.set_postfix(
            q_p=f"{m['q_over_p_walls']:.3f}",
            it=f"{m['solver_mean_iterations']:.0f}",
            unconv=m["solver_unconverged_steps"],
            I=f"{m['inertial_number']:.1e}",
        )

    cb.bar = bar
    return cb


def _simulate(
    dim,
    shear,
    *,
    n,
    mu_s,
    route,
    pressure,
    inertial,
    max_strain,
    every,
    seed,
    output,
    progress,
    size_ratio,
    dt,
    max_steps,
    on_nonconvergence,
) -> Iterator[Frame]:
    rng = np.random.default_rng(seed)
    prep = compact(
        n,
        dim,
        pressure=pressure,
        mu_s=mu_s,
        route=route,
        rng=rng,
        size_ratio=size_ratio,
        dt=dt,
        on_nonconvergence=on_nonconvergence,
    )
    frames = shear(
        prep,
        sigma3=pressure,
        inertial=inertial,
        max_strain=max_strain,
        every=every,
        on_nonconvergence=on_nonconvergence,
        max_steps=max_steps,
    )
    if output is not None:
        frames = write_frames(frames, output)
    for fr in frames:
        if progress is not None:
            progress(fr)
        yield fr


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
    output=None,
    progress: Callable | None = None,
    size_ratio: float = 2.0,
    dt: float | None = None,
    max_steps: int | None = None,
    on_nonconvergence: str = "warn",
) -> Iterator[Frame]:
    """2D biaxial test of ``n`` disks; yields frames (see module docstring).

    ``pressure`` is both the compaction pressure and the lateral stress
    ``sigma3``; ``inertial`` the inertial number ``I = eps_dot <d> sqrt(rho/p)``.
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
        dt=dt,
        max_steps=max_steps,
        on_nonconvergence=on_nonconvergence,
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
    output=None,
    progress: Callable | None = None,
    size_ratio: float = 2.0,
    dt: float | None = None,
    max_steps: int | None = None,
    on_nonconvergence: str = "warn",
) -> Iterator[Frame]:
    """3D triaxial test of ``n`` spheres; as :func:`simulate_biaxial`."""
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
        dt=dt,
        max_steps=max_steps,
        on_nonconvergence=on_nonconvergence,
    )
