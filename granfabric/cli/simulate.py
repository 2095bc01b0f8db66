"""``granfabric simulate``: a biaxial (2D disks), triaxial (3D spheres) or periodic simple-shear test with the bundled solver.

The frames go to ``-o DIR`` as ``frame_<step>.npz`` (format "nscd", read
back by ``granfabric analyze DIR --series``).  The solver (numba) and tqdm
are imported only when the command runs.
"""

from __future__ import annotations

import argparse
import sys

from ..errors import UsageError
from ._common import check_simulation_args

__all__ = ["EPILOG", "SUMMARY", "add_arguments", "run"]

SUMMARY = (
    "run the bundled contact-dynamics solver: a biaxial (2D disks), triaxial (3D spheres) or periodic simple-shear test"
)

EPILOG = """examples:
  # times measured on 2 cores (the README says where)
  granfabric simulate shear --n 500 --strain 0.2 --inertial 4e-3 -o run4   # periodic cell, sigma_yy held: 113 s
  granfabric simulate biaxial -o run1                       # 500 disks, dense route, to 30% axial strain
  granfabric simulate biaxial --n 2000 --route loose --mu-s 0.5 --strain 0.3 --every 50 -o run2   # ~21 min
  granfabric simulate triaxial --n 500 --inertial 1e-3 -o run3
  granfabric simulate biaxial --n 2000 --mu-s 0.4 --size-distribution seed3 -o s2   # the seed's disks S2
  granfabric simulate biaxial --shape pentagon --n 2000 --mu-s 0.4 --size-distribution seed3 -o s1   # pentagons S1
  granfabric simulate shear --dim 3 --n 300 --strain 0.5 -o run5
  granfabric simulate biaxial --periodic --n 500 -o run6     # no walls: sigma_xx by the cell servo
  granfabric simulate biaxial --cohesion 0.5 -o run7        # adhesion f_c = 0.5 p <d>^(d-1) while shearing
  granfabric simulate shear --cohesion 0.5 --n 300 --strain 0.2 -o run8   # adhesion in a periodic cell
  granfabric simulate triaxial --n 2000 --inertial 2e-3 --dt 0.04 --max-iter 10000 --sweep-check-every 10 -o run9
                                                            # a converged 3D run (README: 3D validation)
  granfabric analyze run1 --series --critical-state       # the frames are format "nscd"
"""


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the arguments of ``granfabric simulate`` to ``p``."""
    p.add_argument(
        "test",
        choices=("biaxial", "triaxial", "shear"),
        help="biaxial: 2D disks; triaxial: 3D spheres; shear: simple shear in a periodic cell (no walls)",
    )
    p.add_argument("--dim", type=int, choices=(2, 3), default=2, help="shear only: 2 (disks, default) or 3 (spheres)")
    p.add_argument(
        "--periodic",
        action="store_true",
        help="biaxial/triaxial in a periodic cell (no walls; the lateral stress by the cell servo)",
    )
    p.add_argument("-o", "--output", required=True, help="directory for the frames (frame_<step>.npz)")
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="delete the frame_*.npz files of an earlier run in the output directory first (default: refuse)",
    )
    p.add_argument("--n", type=int, default=500, help="number of particles (default 500)")
    p.add_argument("--mu-s", type=float, default=0.5, help="interparticle friction coefficient (default 0.5)")
    p.add_argument(
        "--route",
        choices=("dense", "loose"),
        default="dense",
        help="preparation: dense = friction off while compacting, loose = friction on",
    )
    p.add_argument(
        "--strain", type=float, help="final axial strain (default 0.3); for shear the shear strain gamma (default 1)"
    )
    p.add_argument("--every", type=int, default=100, help="write a frame every K steps (default 100)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument(
        "--inertial", type=float, default=1e-3, help="inertial number I = eps_dot <d> sqrt(rho/p) (default 1e-3)"
    )
    p.add_argument(
        "--pressure", type=float, default=1.0, help="confining stress; for shear the normal stress (default 1)"
    )
    p.add_argument(
        "--size-distribution",
        choices=("uniform", "volume", "seed3"),
        default="uniform",
        help="particle sizes: uniform in radius over [r, 2r] (default), uniform in area, or seed3 = the seed's "
        "section 6 (diameters 2.5, 3.75, 5 in the ratios 50:34:16 by number)",
    )
    p.add_argument(
        "--shape",
        choices=("disk", "pentagon", "triangle", "square", "hexagon"),
        default="disk",
        help="biaxial only: disks (default) or regular polygons inscribed in the disks of the size distribution",
    )
    p.add_argument("--dt", type=float, help="time step (default 0.02 <d> sqrt(rho/p))")
    p.add_argument("--max-steps", type=int, help="stop shearing after this many steps")
    p.add_argument(
        "--cohesion",
        type=float,
        default=0.0,
        metavar="ETA",
        help="cohesion number eta = f_c / (p <d>^(d-1)) of the test, switched on when the shear starts (adhesion; "
        "default 0: none)",
    )
    p.add_argument(
        "--compaction-cohesion",
        type=float,
        default=0.0,
        metavar="ETA",
        help="walled tests of disks and spheres: a cohesive preparation, the particles adhering with this cohesion "
        "number while compacting (and in the shear, unless --cohesion sets another; default 0: none)",
    )
    p.add_argument(
        "--solver",
        choices=("nlgs", "hybrid", "apgd"),
        help="the shear's contact solver (default: nlgs, the compaction's); hybrid: NLGS sweeps that hand over "
        "to APGD when they stall (walled tests of disks and spheres)",
    )
    p.add_argument(
        "--tol", type=float, help="the shear's solver tolerance (default 1.666e-4, LMGC90's quadratic criterion)"
    )
    p.add_argument(
        "--max-iter",
        type=int,
        help="cap on the sweeps of one step's solve in the shear (default 1000; a converged 2,000-sphere "
        "triaxial needs about 3,100-3,300 on average, see the README)",
    )
    p.add_argument(
        "--sweep-check-every",
        type=int,
        metavar="K",
        help="test the shear's convergence every K sweeps (default 1; the test costs about a quarter of a 3D sweep)",
    )
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    """Run the test, write its frames and print a one-line summary of the last; returns 0.

    Raises
    ------
    UsageError
        An option out of its range (checked before the solver starts).
    """
    if args.strain is None:
        args.strain = 1.0 if args.test == "shear" else 0.3
    check_simulation_args(args)
    for flag, value in (("--cohesion", args.cohesion), ("--compaction-cohesion", args.compaction_cohesion)):
        if not (value >= 0 and value < float("inf")):
            raise UsageError(f"{flag} must be a finite number >= 0, got {value}")
    if args.compaction_cohesion and (args.test == "shear" or args.periodic):
        raise UsageError(
            "--compaction-cohesion is for the walled biaxial and triaxial tests (the periodic compaction has no "
            "cohesive preparation); --cohesion switches adhesion on in a periodic cell"
        )
    if args.shape != "disk" and (args.test != "biaxial" or args.periodic):
        raise UsageError(f"--shape {args.shape} is for the walled biaxial test only (2D polygons between walls)")
    if args.shape != "disk" and (args.cohesion or args.compaction_cohesion):
        raise UsageError("--cohesion and --compaction-cohesion are for disks and spheres only (not for polygons yet)")
    solver_settings = _solver_settings(args)
    _prepare_output(args.output, args.overwrite)  # after every argument check: nothing is deleted for a bad call
    from ._simulation import simulate_biaxial, simulate_shear, simulate_triaxial, tqdm_stages

    progress = None if args.quiet else tqdm_stages(args.strain, args.test, file=sys.stderr)
    extra: dict = {"cohesion": args.cohesion, "solver_settings": solver_settings}
    if args.test == "shear":
        sim = simulate_shear
        extra["dim"] = args.dim
    elif args.periodic:
        sim = simulate_shear
        extra.update(dim=2 if args.test == "biaxial" else 3, test=args.test)
    else:
        sim = simulate_biaxial if args.test == "biaxial" else simulate_triaxial
        extra["compaction_cohesion"] = args.compaction_cohesion
        if args.shape != "disk":
            extra["shape"] = args.shape
    last, count = None, 0
    try:
        for fr in sim(
            args.n,
            **extra,
            mu_s=args.mu_s,
            route=args.route,
            pressure=args.pressure,
            inertial=args.inertial,
            max_strain=args.strain,
            every=args.every,
            seed=args.seed,
            output=args.output,
            progress=progress,
            dt=args.dt,
            max_steps=args.max_steps,
            distribution=args.size_distribution,
            on_nonconvergence="ignore",
        ):
            last, count = fr, count + 1
    finally:
        if progress is not None:
            progress.close()
    assert last is not None  # the shear yields a frame every --every steps and at the end
    m = last.metadata
    if args.test == "shear":
        print(
            f"{count} frames in {args.output}: shear strain {m['shear_strain_test']:.4f}, q/p (cell) "
            f"{m['q_over_p_cell']:.4f}, sigma_yy/sigma_n {m['sigma_yy_window'] / m['sigma_n']:.4f} "
            f"(mean of the last {m['solver_steps_in_window']} steps), "
            f"inertial number {m['inertial_number']:.2e}, preparation static: {m['preparation_static']}"
        )
        return 0
    print(
        f"{count} frames in {args.output}: axial strain {m['axial_strain']:.4f}, q/p (walls) "
        f"{m['q_over_p_walls']:.4f}, inertial number {m['inertial_number']:.2e}, "
        f"preparation static: {m['preparation_static']}"
    )
    return 0


def _solver_settings(args: argparse.Namespace):
    """The shear's solver options as a SolverOverrides (None when none is given); checked before the run.

    Raises
    ------
    UsageError
        A value out of range, or a solver other than nlgs where the sample
        cannot run it (a periodic cell, polygons).
    """
    if args.tol is not None and not (args.tol > 0 and args.tol < float("inf")):
        raise UsageError(f"--tol must be a finite number > 0, got {args.tol}")
    for flag, value in (("--max-iter", args.max_iter), ("--sweep-check-every", args.sweep_check_every)):
        if value is not None and value < 1:
            raise UsageError(f"{flag} must be >= 1, got {value}")
    if args.solver not in (None, "nlgs") and (args.test == "shear" or args.periodic):
        raise UsageError(f"--solver {args.solver} is not available in a periodic cell (its sweeps are NLGS)")
    if args.solver not in (None, "nlgs") and args.shape != "disk":
        raise UsageError(f"--solver {args.solver} is not available for polygons (their solver is NLGS)")
    fields = {"solver": args.solver, "tol": args.tol, "max_iter": args.max_iter}
    fields["sweep_check_every"] = args.sweep_check_every
    if all(v is None for v in fields.values()):
        return None
    from ..nscd.protocols import SolverOverrides

    return SolverOverrides(**fields)


def _prepare_output(output: str, overwrite: bool) -> None:
    """Refuse an output directory holding another run's frames (a series would read both), or clear them.

    Raises
    ------
    UsageError
        The directory holds ``frame_*.npz`` files and ``overwrite`` is False.
    """
    import pathlib

    old = sorted(pathlib.Path(output).glob("frame_*.npz")) if pathlib.Path(output).is_dir() else []
    if old and not overwrite:
        raise UsageError(
            f"{output} already holds {len(old)} frame_*.npz files of another run (granfabric series would read them "
            "as one run): choose another -o or pass --overwrite to delete them first"
        )
    for f in old:
        f.unlink()
