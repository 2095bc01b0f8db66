"""``granfabric plot``: one of the seed's figures from a contact file (:mod:`granfabric.plot`).

The figure format follows the extension of ``-o`` (any format matplotlib writes: PNG, PDF, SVG, JPEG, ...);
matplotlib is imported (with the Agg backend) only when a figure is drawn.
"""

from __future__ import annotations

import argparse
import os
import sys
from typing import Any

from ..errors import GranfabricError, UsageError
from ._common import (
    add_bootstrap_arguments,
    add_reader_arguments,
    frame_total,
    positive,
    read_options,
    show_progress,
)

__all__ = ["EPILOG", "KINDS", "SUMMARY", "add_arguments", "run"]

SUMMARY = "write one of the seed's figures (any format matplotlib writes, by the extension of -o)"

EPILOG = """kinds:
  rose      polar roses of P(theta), <f_n>(theta), <f_t>(theta) with the harmonic fits (3D: on --plane)
  network   weak and strong normal forces, width ~ f_n, two grey levels (2D, needs particle centres)
  xi        q(xi)/p and a(xi), a_n(xi), a_t(xi) against the force threshold xi
  pdf       force PDFs on linear and log axes with the weak/strong fits
  lambert   3D contact-direction density, Lambert equal-area projection
  states    accessible-states domain a_max(z) with the file's (z, a) trajectory (all frames)
  series    q/p measured and predicted, a, a_n, a_t, z, solid fraction against strain (all frames): the
            test's own strain for granfabric simulate runs, else the cumulative shear strain

examples:
  granfabric plot rose reference_data/synthetic/contacts_2d.csv -o rose.png
  granfabric plot network reference_data/lammps/biax2d.atoms_full.dump.gz \\
      --contacts reference_data/lammps/biax2d.contacts_full.dump.gz -o network.pdf
  granfabric plot series reference_data/lammps/biax2d.atoms_frames.dump.gz \\
      --contacts reference_data/lammps/biax2d.contacts_frames.dump.gz --bootstrap 200 --seed 1 -o series.svg
  granfabric plot states reference_data/lammps/biax2d.atoms_frames.dump.gz \\
      --contacts reference_data/lammps/biax2d.contacts_frames.dump.gz --z-min 3 -o states.png
  granfabric plot lambert reference_data/lammps/shear3d_triclinic.atoms_full.dump.gz \\
      --contacts reference_data/lammps/shear3d_triclinic.contacts_full.dump.gz --axis major -o lambert.png
"""

#: Figure kinds, as listed in :data:`EPILOG`.
KINDS = ("rose", "network", "xi", "pdf", "lambert", "states", "series")
#: Extensions of ``-o`` that matplotlib writes here.


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the arguments of ``granfabric plot`` to ``p``."""
    p.add_argument("kind", choices=KINDS, help="figure type (see below)")
    p.add_argument("file", help="contact file (neutral CSV or a simulator format)")
    p.add_argument(
        "-o",
        "--output",
        required=True,
        help="output figure: any format matplotlib writes (.png, .pdf, .svg, .jpg, ...)",
    )
    add_reader_arguments(p, step_help="timestep of a multi-frame file, for the single-frame kinds (default: the first)")
    p.add_argument(
        "--xi", type=positive, default=1.0, help="network: weak/strong threshold in <f_n>, positive (default: 1)"
    )
    p.add_argument("--bins", type=int, help="rose/pdf: number of bins (default: rose 36 in 2D, 18 in 3D; pdf 40)")
    p.add_argument(
        "--quantity",
        choices=("P", "fn", "ft", "all"),
        default="all",
        help="rose: which function of theta (default: all)",
    )
    p.add_argument(
        "--plane",
        help="3D rose: two axis letters (xz) or a normal vector nx,ny,nz "
        "(default: the major-minor principal stress plane)",
    )
    p.add_argument("--axis", default="z", help="lambert: view axis x, y, z, major or nx,ny,nz (default: z)")
    p.add_argument(
        "--z-min", type=float, help="states: loosest isotropic z (default: the tightest domain holding the trajectory)"
    )
    p.add_argument(
        "--z-max",
        type=float,
        help="states: densest isotropic z (default: the tightest domain holding the trajectory)",
    )
    p.add_argument("--critical-state", action="store_true", help="series: shade the detected critical state")
    add_bootstrap_arguments(p)
    p.add_argument("--dpi", type=int, default=150, help="resolution of raster figures, dots per inch (default: 150)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar (default: a bar on a terminal)")


def run(args: argparse.Namespace) -> int:
    """Draw the figure and write it to ``-o``; returns 0.

    A ``ValueError``, ``KeyError`` or ``TypeError`` from outside granfabric
    while drawing (a bad column name, say) becomes a :class:`UsageError`
    unless ``--traceback`` is given.

    Raises
    ------
    UsageError
        A figure extension matplotlib does not write, ``--bins`` below 2, a bad direction.
    """
    out = args.output
    ext = os.path.splitext(out)[1].lower()
    if args.bins is not None and args.bins < 2:
        raise UsageError(f"--bins must be at least 2, got {args.bins}")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.backend_bases import FigureCanvasBase

    formats = sorted("." + k for k in FigureCanvasBase.get_supported_filetypes())
    if ext not in formats:
        raise UsageError(f"-o {out}: unknown figure format {ext or '(none)'!r}; use one of {', '.join(formats)}")

    opts = read_options(args)
    try:
        fig = _make_figure(args, opts, plt)
    except (ValueError, KeyError, TypeError) as exc:
        if isinstance(exc, GranfabricError) or args.traceback:
            raise
        raise UsageError(str(exc).strip("'\"")) from None
    fig.savefig(out, dpi=args.dpi)
    plt.close(fig)
    if not args.quiet:
        print(f"wrote {out}", file=sys.stderr)
    return 0


def _vector_or_name(text: str, names: tuple[str, ...]) -> str | list[float]:
    """``text`` if it is one of ``names``, else three comma-separated numbers."""
    if text in names:
        return text
    try:
        v = [float(x) for x in text.split(",")]
    except ValueError:
        raise UsageError(f"expected one of {', '.join(names)} or three comma-separated numbers, got {text!r}") from None
    if len(v) != 3:
        raise UsageError(f"a direction needs three components nx,ny,nz, got {text!r}")
    return v


def _make_figure(args: argparse.Namespace, opts: dict, plt: Any) -> Any:
    """The matplotlib Figure of ``args.kind``."""
    from .. import plot as figures
    from ..io import iter_frames, read

    kind = args.kind
    if kind in ("states", "series"):
        from ..series import analyze_series

        opts.pop("step", None)
        df = analyze_series(
            iter_frames(args.file, args.format, **opts),
            progress=show_progress(args),
            total=frame_total(args.file, args.format) if show_progress(args) else None,
        )
        if kind == "series":
            critical = None
            if args.bootstrap:
                from ..uncertainty import bootstrap_series

                bands = bootstrap_series(
                    iter_frames(args.file, args.format, **opts),
                    n_boot=args.bootstrap,
                    confidence=args.confidence,
                    seed=args.seed,
                )
                df = df.merge(bands, on="frame", how="left")
            if args.critical_state:
                from ..series import critical_state

                critical = critical_state(df)
            return figures.series_figure(df, critical=critical)
        import numpy as np

        from ..states import fit_accessible_states

        # bounds not given are fitted to the path (the tightest domain containing it), never assumed
        z_min, z_max = args.z_min, args.z_max
        if z_min is None or z_max is None:
            zz, aa = df["z"].to_numpy(float), df["a"].to_numpy(float)
            ok = np.isfinite(zz) & np.isfinite(aa) & (zz > 0)
            fit = fit_accessible_states(zz[ok], aa[ok], z_min=z_min, z_max=z_max, method="envelope")
            z_min, z_max = fit.z_min, fit.z_max
        ax = figures.accessible_states(z_min, z_max, [df], labels=[os.path.basename(args.file)])
        fitted = [name for name, v in (("z_min", args.z_min), ("z_max", args.z_max)) if v is None]
        if fitted:
            ax.set_title(f"{' and '.join(fitted)} fitted to the path (envelope)", fontsize=8)
        return ax.figure
    frame = read(args.file, args.format, **opts)
    if frame.contacts.volume is None and frame.volume is not None:
        from ..contacts import Frame

        frame = Frame(frame.contacts.with_volume(frame.volume), frame.particles, frame.cell, step=frame.step)
    c = frame.contacts
    if kind == "rose":
        kinds = ["P", "fn"] + (["ft"] if c.has_tangential else []) if args.quantity == "all" else [args.quantity]
        fig, axes = plt.subplots(
            1,
            len(kinds),
            subplot_kw={"projection": "polar"},
            figsize=(3.6 * len(kinds), 4.1),
            layout="constrained",
            squeeze=False,
        )
        plane = _vector_or_name(args.plane, ()) if args.plane and len(args.plane) != 2 else args.plane
        for ax, k in zip(axes[0], kinds, strict=True):
            figures.rose(c, kind=k, bins=args.bins or (36 if c.dim == 2 else 18), ax=ax, plane=plane)
        return fig
    if kind == "network":
        return figures.force_network(frame, xi=args.xi).figure
    if kind == "xi":
        return figures.xi_figure(c).figure
    if kind == "pdf":
        return figures.force_pdf_figure(c, bins=args.bins or 40)
    if kind == "lambert":
        return figures.direction_density(c, axis=_vector_or_name(args.axis, ("x", "y", "z", "major"))).figure
    raise UsageError(f"unknown kind {kind!r}")  # pragma: no cover - argparse choices
