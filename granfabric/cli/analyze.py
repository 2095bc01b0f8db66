"""``granfabric analyze``: stress, anisotropies and the stress-force-fabric law of one contact table.

With ``--series``, every frame of a multi-frame file becomes one row of a
table (:func:`granfabric.series.analyze_series`); ``--bootstrap`` adds
percentile intervals, ``--xi-curve`` and ``--pdf`` the force-network
statistics.  The output is a plain-text table, JSON (``--json``) or CSV
(``--csv``).
"""

from __future__ import annotations

import argparse
import json
import sys

from ..errors import InsufficientDataError, UsageError
from ._common import (
    add_bootstrap_arguments,
    add_reader_arguments,
    columns,
    csv_row,
    frame_total,
    json_default,
    read_options,
    show_progress,
    table,
)

__all__ = ["EPILOG", "SUMMARY", "add_arguments", "run"]

SUMMARY = "stress, anisotropies and the stress-force-fabric law of one contact table"

EPILOG = """examples:
  # the reference_data/ paths run from a checkout of the repository; the others stand for your files
  granfabric analyze reference_data/synthetic/contacts_2d.csv
  granfabric analyze reference_data/synthetic/contacts_2d.csv --bootstrap 1000 --seed 1   # 95% intervals
  granfabric analyze reference_data/synthetic/contacts_2d.csv --csv > row.csv
  granfabric analyze reference_data/lammps/biax2d.atoms_full.dump.gz \\
      --contacts reference_data/lammps/biax2d.contacts_full.dump.gz \\
      --lammps-input reference_data/lammps/in.biax2d             # column map from the input script
  granfabric analyze reference_data/yade/walls3d_triax.interactions.txt.gz \\
      --bodies reference_data/yade/walls3d_triax.bodies.txt.gz --volume walls   # + p_walls, q_over_p_walls
  granfabric analyze reference_data/yade/vtk_ids.walls-intrs-00000000.vtk.gz --volume walls   # YADE VTK with ids
  granfabric analyze reference_data/lammps/shear3d_triclinic.atoms_full.dump.gz --from-particles 1e-6   # no contacts
  granfabric analyze contacts.csv --dim 3 --volume 8.0 --json
  granfabric analyze dump.atoms --contacts dump.local --map id1=c_pp[1] --map id2=c_pp[2] \\
      --map force=c_pl[2],c_pl[3],c_pl[4] --map force_on=id1
  granfabric analyze polygons.csv --both-frames --by-type --count contacts   # non-circular particles
"""


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the arguments of ``granfabric analyze`` (and ``granfabric series``) to ``p``."""
    p.add_argument("file", help="contact file (neutral granfabric CSV, or a simulator format)")
    add_reader_arguments(p, step_help="timestep to read from a multi-frame file (default: the first)")
    p.add_argument(
        "--method",
        choices=("exact", "linear"),
        default="exact",
        help="inversion of the anisotropy moments (default: exact)",
    )
    p.add_argument(
        "--xi-curve",
        action="store_true",
        help="partial stresses and anisotropies of S(xi) against the force threshold xi",
    )
    p.add_argument(
        "--xi",
        help="comma-separated positive xi grid for --xi-curve (default: 201 points from 0 to just above "
        "the largest f_n/<f_n>; anisotropies of an empty S(xi) print as -)",
    )
    p.add_argument("--pdf", choices=("linear", "log"), help="force PDF of f_n/<f_n> with this binning (default: none)")
    p.add_argument(
        "--both-frames",
        action="store_true",
        help="anisotropies in the normal and the branch frame, with the q/p each predicts (non-circular particles)",
    )
    p.add_argument(
        "--by-type",
        action="store_true",
        help="statistics per contact type (needs a 'type' column): number, weak/strong, p and q shares, anisotropies",
    )
    p.add_argument(
        "--count",
        choices=("points", "contacts"),
        help="with --by-type: count every contact point (default), or merge each contact group into one contact",
    )
    p.add_argument(
        "--series",
        action="store_true",
        help="every frame of a multi-frame file -> one table (CSV, or JSON with --json)",
    )
    p.add_argument(
        "--critical-state",
        action="store_true",
        help="with --series: detect the stationary window and print its means",
    )
    p.add_argument(
        "--tol",
        type=float,
        default=0.02,
        help="with --critical-state: largest relative drift of the window's means (default: 0.02)",
    )
    p.add_argument(
        "--mu-s",
        type=float,
        help="interparticle friction coefficient, for the sliding statistics (default: the frames' metadata, else none)",
    )
    p.add_argument(
        "--from-particles",
        type=float,
        metavar="GAP",
        help="for a file with particles but no contacts: geometric contacts from the positions and radii, "
        "centre distance <= (1 + GAP)(r1 + r2) (e.g. 1e-6); prints the coordination and the fabric (no forces)",
    )
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar (default: a bar on a terminal)")
    add_bootstrap_arguments(p)
    out = p.add_mutually_exclusive_group()
    out.add_argument("--json", action="store_true", help="print JSON with stable keys")
    out.add_argument(
        "--csv",
        action="store_true",
        help="print CSV: one row (intervals as <name>_lo, <name>_hi), or the series table",
    )


def run(args: argparse.Namespace) -> int:
    """Analyse one frame (or, with ``--series``, every frame) and print the result; returns 0.

    Raises
    ------
    UsageError
        Options that do not go together (``--critical-state`` without
        ``--series``, ``--xi`` without ``--xi-curve``, ``--count`` without
        ``--by-type``, ``--csv`` with ``--xi-curve``, ``--pdf``,
        ``--both-frames`` or ``--by-type``) or a bad ``--xi`` grid.
    """
    from .. import networks
    from ..analysis import analyze
    from ..io import read

    opts = read_options(args)
    if args.critical_state and not args.series:
        raise UsageError("--critical-state needs --series")
    if args.series:
        one_frame = [f for f, on in (("--step", args.step is not None), ("--xi-curve", args.xi_curve),
                                     ("--xi", args.xi is not None), ("--pdf", args.pdf is not None),
                                     ("--both-frames", args.both_frames), ("--by-type", args.by_type)) if on]  # fmt: skip
        if one_frame:
            raise UsageError(
                f"{', '.join(one_frame)}: options for one frame, not for the series of every frame; "
                "drop them, or use granfabric analyze without --series"
            )
    if not (args.tol > 0 and args.tol < 1):
        raise UsageError(f"--tol must be in (0, 1), got {args.tol}")
    if args.from_particles is not None:
        return _run_geometric(args, opts)
    if args.series:
        return _run_series(args, opts)
    frame = read(args.file, args.format, **opts)
    _check_not_empty(args, frame)
    _say_which_frame(args, frame)
    contacts = frame.contacts
    if contacts.volume is None and frame.volume is not None:
        contacts = contacts.with_volume(frame.volume)
    res = analyze(contacts, method=args.method).to_dict()
    res.update(_with_walls(frame, contacts))
    weak = networks.weak_strong(contacts, method=args.method).to_dict()
    res.update({k: weak[k] for k in ("weak_fraction", "weak_p_share", "p_weak", "q_weak_over_p")})
    intervals = None
    if args.bootstrap:
        from ..uncertainty import bootstrap

        bs = bootstrap(
            frame
            if frame.contacts is contacts
            else type(frame)(contacts, frame.particles, frame.cell, step=frame.step),
            n_boot=args.bootstrap,
            confidence=args.confidence,
            seed=args.seed,
            method=args.method,
        )
        intervals = bs.intervals
        if "z" in bs.estimates:
            res.setdefault("z", bs.estimates["z"])
        res["intervals"] = {k: list(v) for k, v in intervals.items()}
        res["bootstrap"] = {k: v for k, v in bs.to_dict().items() if k not in ("intervals",)}
    extra = {}
    if args.xi_curve:
        grid = _parse_grid(args.xi)
        extra["xi_curve"] = _xi_block(networks.xi_curve(contacts, grid, method=args.method))
    elif args.xi:
        raise UsageError("--xi needs --xi-curve")
    if args.pdf:
        extra["pdf"] = networks.force_pdf(contacts, scale=args.pdf).to_dict()
    if args.count is not None and not args.by_type:
        raise UsageError("--count needs --by-type")
    if args.both_frames or args.by_type:
        from .. import shapes

        if args.both_frames:
            extra["both_frames"] = shapes.both_frames(contacts, method=args.method).to_dict()
        if args.by_type:
            st = shapes.by_type(contacts, count=args.count or "points", method=args.method)
            extra["by_type"] = st.to_dict()
    if args.json:
        print(json.dumps({**res, **extra}, indent=2, default=json_default))
    elif args.csv:
        if extra:
            raise UsageError("--csv prints one row; use --json with --xi-curve or --pdf")
        print(csv_row(res), end="")
    else:
        plain = {k: v for k, v in res.items() if k not in ("intervals", "bootstrap")}
        print(table(plain, intervals))
        if intervals:
            b = res["bootstrap"]
            print(
                f"\n[{100 * b['confidence']:g}% percentile intervals: {b['n_boot']} bootstrap replicates "
                f"over contacts (z over particles), seed {b['seed']}]"
            )
        for key, block in extra.items():
            print(f"\n[{key}]")
            print(columns(block))
    return 0


def _run_geometric(args: argparse.Namespace, opts: dict) -> int:
    """``--from-particles GAP``: the coordination and fabric of the contacts found from the particles alone.

    Raises
    ------
    UsageError
        With ``--series`` or an option that needs forces or contacts from
        the file (``--bootstrap``, ``--xi-curve``, ``--pdf``,
        ``--both-frames``, ``--by-type``, ``--csv``); for a file that has
        contacts already.
    """
    from ..contacts import from_particles
    from ..fabric import fabric_anisotropy
    from ..io import read
    from ..networks import coordination

    bad = [f for f, on in (("--series", args.series), ("--bootstrap", args.bootstrap), ("--xi-curve", args.xi_curve),
                           ("--pdf", args.pdf is not None), ("--both-frames", args.both_frames),
                           ("--by-type", args.by_type), ("--csv", args.csv)) if on]  # fmt: skip
    if bad:
        raise UsageError(
            f"--from-particles gives force-less contacts of one frame: not with {', '.join(bad)} "
            "(in Python: granfabric.contacts.from_particles on each frame)"
        )
    frame = read(args.file, args.format, **opts)
    if len(frame.contacts):
        raise UsageError(
            f"--from-particles finds contacts from the particles, but {args.file} has {len(frame.contacts)} "
            "contacts of its own: drop --from-particles to analyse them"
        )
    _say_which_frame(args, frame)
    cs = from_particles(frame, gap=args.from_particles)
    co = coordination(cs, frame.particles)
    fa = fabric_anisotropy(cs) if len(cs) else None
    res = {
        "dim": cs.dim,
        "contacts": "geometric (from the particles' positions and radii; no forces)",
        "gap": args.from_particles,
        "n_particles": co.n_particles,
        "n_contacts": len(cs),
        "z": co.z_geometric,
        "z_nonrattler": co.z_nonrattler,
        "rattler_fraction": co.rattler_fraction,
        "a": None if fa is None else fa.a,
        "theta_b": None if fa is None else fa.theta_b,
    }
    if args.json:
        print(json.dumps(res, indent=2, default=json_default))
    else:
        print(table(res))
    return 0


def _with_walls(frame: object, contacts: object) -> dict:
    """With particle-wall contacts: the stress of the volume between the walls, walls included.

    The other quantities (anisotropies, predicted q/p) are those of the
    particle-particle contacts; ``p_walls``, ``q_walls`` and
    ``q_over_p_walls`` add the wall contacts' ``b (x) f`` to the
    Love-Weber sum (:func:`granfabric.stress.love_weber_stress` with
    ``wall_contacts``), which is the stress of the walled sample.
    """
    wc = frame.wall_contacts  # type: ignore[attr-defined]
    if wc is None or not len(wc) or wc.branch is None:
        return {}
    from ..stress import invariants, love_weber_stress

    inv = invariants(love_weber_stress(contacts, wall_contacts=wc))  # type: ignore[arg-type]
    return {"n_wall_contacts": len(wc), "p_walls": inv.p, "q_walls": inv.q, "q_over_p_walls": inv.q_over_p}


def _check_not_empty(args: argparse.Namespace, frame: object) -> None:
    """Refuse a frame without contacts with a message naming the file and what it lacks.

    Raises
    ------
    InsufficientDataError
        ``frame.contacts`` is empty: an atom dump read without
        ``--contacts``, a particle-only file, or a table without rows.
    """
    if len(frame.contacts):  # type: ignore[attr-defined]
        return
    parts = frame.particles  # type: ignore[attr-defined]
    n = len(parts.ids) if parts is not None else 0
    if n and args.contacts is None:
        from ..io import detect_format

        fmt = args.format or detect_format(args.file)
        hint = (
            "give the contact file (its dump local) with --contacts, or --from-particles GAP for geometric "
            "contacts (no forces)"
            if fmt in ("lammps-dump", "liggghts-dump")
            else "read the simulator's contact or interaction file instead, or give --from-particles GAP for "
            "geometric, force-less contacts (granfabric.contacts.from_particles in Python)"
        )
        raise InsufficientDataError(
            f"{args.file}: {n} particles and no contacts: this {fmt} file holds the particles only; {hint}"
        )
    if n:
        raise InsufficientDataError(f"{args.contacts}: no contact rows for the {n} particles of {args.file}")
    raise InsufficientDataError(
        f"{args.file}: no contact rows (the header is there, the table below it is empty); nothing to analyse"
    )


def _say_which_frame(args: argparse.Namespace, frame: object) -> None:
    """``analyze DIR`` on a run directory: tell (on stderr) which of its frames was analysed."""
    import pathlib

    d = pathlib.Path(args.file)
    if not d.is_dir():
        return
    files = sorted(d.glob("frame_*.npz"))
    step = frame.step  # type: ignore[attr-defined]
    which = "the first" if args.step is None else f"--step {args.step}"
    print(
        f"granfabric: {d} holds {len(files)} frames; analysing {which}, step {step}"
        + (f" ({files[0].name})" if args.step is None and files else "")
        + "; --step N picks another, granfabric series reads them all",
        file=sys.stderr,
    )


def _parse_grid(text: str | None) -> list[float] | None:
    if text is None:
        return None
    try:
        vals = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise UsageError(f"--xi expects comma-separated numbers, got {text!r}") from None
    if not vals:
        raise UsageError("--xi is empty")
    bad = [v for v in vals if not v > 0]  # NaN too
    if bad:
        raise UsageError(
            f"--xi thresholds must be positive (S(xi) = {{f_n < xi <f_n>}} is empty for xi <= 0, "
            f"so nothing is defined there), got {', '.join(f'{v:g}' for v in bad)}"
        )
    return vals


#: Columns of the xi-curve that are undefined (printed as ``-``, JSON null) where ``defined`` is False.
_XI_UNDEFINED = ("a", "a_n", "a_t", "a_abs", "a_n_abs", "a_t_abs", "theta_b", "theta_n", "theta_t")


def _xi_block(curve: object) -> dict:
    """``XiCurve.to_dict()`` with the anisotropies of empty or force-less subnetworks as None, not 0."""
    out = curve.to_dict()  # type: ignore[attr-defined]
    ok = out["defined"]
    for k in _XI_UNDEFINED:
        if out.get(k) is not None:
            out[k] = [v if d else None for v, d in zip(out[k], ok, strict=True)]
    return out


def _run_series(args: argparse.Namespace, opts: dict) -> int:
    """Every frame -> one table (CSV or JSON), with bootstrap bands and the critical state when asked."""
    from ..io import iter_frames
    from ..series import analyze_series, critical_state

    opts.pop("step", None)
    frames = iter_frames(args.file, args.format, **opts)
    progress = show_progress(args)
    total = frame_total(args.file, args.format) if progress else None  # a pass over the file only for the bar
    df = analyze_series(frames, mu_s=args.mu_s, method=args.method, progress=progress, total=total)
    out = {"series": df}
    if args.bootstrap:
        from ..uncertainty import bootstrap_series

        bands = bootstrap_series(
            iter_frames(args.file, args.format, **opts),
            n_boot=args.bootstrap,
            confidence=args.confidence,
            seed=args.seed,
            method=args.method,
        )
        df = df.merge(bands, on="frame", how="left")
        out["series"] = df
    cs = None
    if args.critical_state:
        try:
            cs = critical_state(df, tol=args.tol)
        except InsufficientDataError as exc:  # no window: the series is still the answer, with the reason
            out["critical_state"] = {"found": False, "reason": str(exc)}
            print(f"granfabric: no critical state: {exc}", file=sys.stderr)
    if cs is not None:
        out["critical_state"] = {"found": True, **cs.to_dict()}
        if args.bootstrap:
            from ..uncertainty import critical_state_intervals

            ci = critical_state_intervals(df, cs, n_boot=args.bootstrap, confidence=args.confidence, seed=args.seed)
            out["critical_state"]["intervals"] = {k: list(v) for k, v in ci.intervals.items()}
            out["critical_state"]["bootstrap"] = {k: v for k, v in ci.to_dict().items() if k != "intervals"}
    if args.json:
        payload = {"series": json.loads(df.to_json(orient="records"))}
        if "critical_state" in out:
            payload["critical_state"] = out["critical_state"]
        print(json.dumps(payload, indent=2, default=json_default))
    else:
        print(df.to_csv(index=False), end="")
        if "critical_state" in out:
            print("\n[critical_state]")
            print(columns(out["critical_state"]))
    return 0
