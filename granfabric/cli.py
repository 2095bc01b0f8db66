"""The ``granfabric`` command.

One subcommand per task, each a pair of ``add_arguments(parser)`` and
``run(args)``.  Bad input gives exit code 2 and a one-line message on
stderr (``--traceback`` shows the Python traceback instead).
"""

from __future__ import annotations

import argparse
import json
import os
import sys

from .errors import GranfabricError, UsageError

__all__ = ["main"]

EPILOG_ANALYZE = """examples:
  granfabric analyze reference_data/synthetic/contacts_2d.csv
  granfabric analyze contacts.csv --dim 3 --volume 8.0 --json
  granfabric analyze dump.atoms.gz --contacts dump.contacts.gz
  granfabric analyze dump.atoms --contacts dump.local --map id1=c_pp[1] --map id2=c_pp[2] \\
      --map force=c_pl[2],c_pl[3],c_pl[4] --map force_on=id1
  granfabric analyze reference_data/synthetic/contacts_2d.csv --bootstrap 1000 --seed 1   # 95% intervals
  granfabric analyze reference_data/synthetic/contacts_2d.csv --csv > row.csv
"""


class _Analyze:
    help = "stress, anisotropies and the stress-force-fabric law of one contact table"

    @staticmethod
    def add_arguments(p: argparse.ArgumentParser) -> None:
        p.add_argument("file", help="contact file (neutral granfabric CSV, or a simulator format)")
        p.add_argument("--format", help="file format (default: detected)")
        p.add_argument("--dim", type=int, choices=(2, 3), help="dimension (checked against the file)")
        p.add_argument("--volume", type=float, help="control volume (area in 2D), if the file lacks it")
        p.add_argument(
            "--method",
            choices=("exact", "linear"),
            default="exact",
            help="inversion of the anisotropy moments (default: exact)",
        )
        p.add_argument("--contacts", help="contact file paired with an atom file (LAMMPS/LIGGGHTS dump local)")
        p.add_argument(
            "--walls", help="LIGGGHTS wall/gran/local dump paired with the atom file (--format liggghts-dump)"
        )
        p.add_argument("--step", type=int, help="timestep to read from a multi-frame file (default: the first)")
        p.add_argument(
            "--map",
            action="append",
            default=[],
            metavar="KEY=COLUMN[,COLUMN...]",
            help="what a contact column means (id1, id2, force, force_normal, force_tangential, force_on, ...)",
        )
        p.add_argument(
            "--xi-curve",
            action="store_true",
            help="partial stresses and anisotropies of S(xi) against the force threshold xi",
        )
        p.add_argument("--xi", help="comma-separated xi grid for --xi-curve (default: 201 points from 0 to max)")
        p.add_argument("--pdf", choices=("linear", "log"), help="force PDF of f_n/<f_n> with this binning")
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
        p.add_argument("--mu-s", type=float, help="interparticle friction coefficient (sliding statistics)")
        p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
        _add_bootstrap_arguments(p)
        out = p.add_mutually_exclusive_group()
        out.add_argument("--json", action="store_true", help="print JSON with stable keys")
        out.add_argument(
            "--csv",
            action="store_true",
            help="print CSV: one row (intervals as <name>_lo, <name>_hi), or the series table",
        )

    @staticmethod
    def run(args) -> int:
        from .analysis import analyze
        from .io import read

        opts = _read_options(args)
        if args.critical_state and not args.series:
            raise UsageError("--critical-state needs --series")
        if args.series:
            return _run_series(args, opts)
        frame = read(args.file, args.format, **opts)
        contacts = frame.contacts
        if contacts.volume is None and frame.volume is not None:
            contacts = contacts.with_volume(frame.volume)
        res = analyze(contacts, method=args.method).to_dict()
        from . import networks

        weak = networks.weak_strong(contacts, method=args.method).to_dict()
        res.update({k: weak[k] for k in ("weak_fraction", "weak_p_share", "p_weak", "q_weak_over_p")})
        intervals = None
        if args.bootstrap:
            from .uncertainty import bootstrap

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
            extra["xi_curve"] = networks.xi_curve(contacts, grid, method=args.method).to_dict()
        elif args.xi:
            raise UsageError("--xi needs --xi-curve")
        if args.pdf:
            extra["pdf"] = networks.force_pdf(contacts, scale=args.pdf).to_dict()
        if args.json:
            print(json.dumps({**res, **extra}, indent=2, default=_json_default))
        elif args.csv:
            if extra:
                raise UsageError("--csv prints one row; use --json with --xi-curve or --pdf")
            print(_csv_row(res), end="")
        else:
            plain = {k: v for k, v in res.items() if k not in ("intervals", "bootstrap")}
            print(_table(plain, intervals))
            if intervals:
                b = res["bootstrap"]
                print(
                    f"\n[{100 * b['confidence']:g}% percentile intervals: {b['n_boot']} bootstrap replicates "
                    f"over contacts (z over particles), seed {b['seed']}]"
                )
            for key, block in extra.items():
                print(f"\n[{key}]")
                print(_columns(block))
        return 0


def _parse_grid(text):
    if text is None:
        return None
    try:
        vals = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise UsageError(f"--xi expects comma-separated numbers, got {text!r}") from None
    if not vals:
        raise UsageError("--xi is empty")
    return vals


def _json_default(o):
    import numpy as np

    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, np.generic):
        return o.item()
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def _columns(block: dict) -> str:
    """Print the equal-length list entries of a dict as aligned columns, scalars as key/value."""
    lists = {
        k: v for k, v in block.items() if isinstance(v, (list, tuple)) and v and not isinstance(v[0], (list, dict))
    }
    scalars = {k: v for k, v in block.items() if k not in lists and not isinstance(v, (list, tuple, dict))}
    lines = [_table(scalars)] if scalars else []
    if lists:
        n = max(len(v) for v in lists.values())
        lists = {k: v for k, v in lists.items() if len(v) == n}
        keys = list(lists)
        w = [max(len(k), 10) for k in keys]
        lines.append("  ".join(f"{k:>{x}}" for k, x in zip(keys, w)))
        for i in range(n):
            lines.append("  ".join(f"{_fmt(lists[k][i]):>{x}}" for k, x in zip(keys, w)))
    return "\n".join(lines)


def _run_series(args, opts) -> int:
    from .io import iter_frames
    from .series import analyze_series, critical_state

    opts.pop("step", None)
    frames = iter_frames(args.file, args.format, **opts)
    df = analyze_series(frames, mu_s=args.mu_s, method=args.method, progress=not args.quiet)
    out = {"series": df}
    if args.bootstrap:
        from .uncertainty import bootstrap_series

        bands = bootstrap_series(
            iter_frames(args.file, args.format, **opts),
            n_boot=args.bootstrap,
            confidence=args.confidence,
            seed=args.seed,
            method=args.method,
        )
        df = df.merge(bands, on="frame", how="left")
        out["series"] = df
    if args.critical_state:
        cs = critical_state(df)
        out["critical_state"] = cs.to_dict()
        if args.bootstrap:
            from .uncertainty import critical_state_intervals

            ci = critical_state_intervals(df, cs, n_boot=args.bootstrap, confidence=args.confidence, seed=args.seed)
            out["critical_state"]["intervals"] = {k: list(v) for k, v in ci.intervals.items()}
            out["critical_state"]["bootstrap"] = {k: v for k, v in ci.to_dict().items() if k != "intervals"}
    if args.json:
        payload = {"series": json.loads(df.to_json(orient="records"))}
        if "critical_state" in out:
            payload["critical_state"] = out["critical_state"]
        print(json.dumps(payload, indent=2, default=_json_default))
    else:
        print(df.to_csv(index=False), end="")
        if "critical_state" in out:
            print("\n[critical_state]")
            print(_columns(out["critical_state"]))
    return 0


def _fmt(v) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


def _table(d: dict, intervals: dict | None = None) -> str:
    labels = {
        "theta_sigma": "theta_sigma (rad)",
        "theta_b": "theta_b (rad)",
        "theta_n": "theta_n (rad)",
        "theta_t": "theta_t (rad)",
        "theta_l": "theta_l (rad)",
        "phi_deg": "phi (deg)",
    }
    rows = [(labels.get(k, k), _fmt(v)) for k, v in d.items()]
    w = max(len(k) for k, _ in rows)
    if not intervals:
        return "\n".join(f"{k:<{w}}  {v}" for k, v in rows)
    wv = max(len(v) for _, v in rows)
    lines = []
    for key, (k, v) in zip(d, rows):
        ci = intervals.get(key)
        tail = f"  [{_fmt(float(ci[0]))}, {_fmt(float(ci[1]))}]" if ci is not None else ""
        lines.append(f"{k:<{w}}  {v:<{wv}}{tail}".rstrip())
    return "\n".join(lines)


def _csv_row(res: dict) -> str:
    """One CSV row of the scalar results; intervals as ``<name>_lo``, ``<name>_hi``."""
    import csv
    import io

    row = {k: v for k, v in res.items() if k not in ("intervals", "bootstrap")}
    for k, (lo, hi) in res.get("intervals", {}).items():
        row[f"{k}_lo"], row[f"{k}_hi"] = lo, hi
    if "bootstrap" in res:
        row["n_boot"], row["confidence"] = res["bootstrap"]["n_boot"], res["bootstrap"]["confidence"]
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(row), lineterminator="\n")
    w.writeheader()
    w.writerow({k: ("" if v is None else repr(v) if isinstance(v, float) else v) for k, v in row.items()})
    return buf.getvalue()


def _add_bootstrap_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--bootstrap",
        type=_positive_int,
        metavar="N",
        default=0,
        help="N bootstrap replicates: percentile intervals of p, q, q/p, a, a_n, a_t, z "
        "(with --series --critical-state: block bootstrap of the critical-state means)",
    )
    p.add_argument("--seed", type=int, help="seed of the bootstrap (default: fresh entropy)")
    p.add_argument("--confidence", type=_fraction, default=0.95, help="interval level (default 0.95)")


def _positive_int(text):
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if v < 2:
        raise argparse.ArgumentTypeError(f"needs at least 2 replicates, got {v}")
    return v


def _fraction(text):
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number in (0, 1), got {text!r}") from None
    if not 0 < v < 1:
        raise argparse.ArgumentTypeError(f"expected a number in (0, 1), got {text!r}")
    return v


EPILOG_DERIVE = """examples:
  granfabric derive qp --dim 2 --exact      # (a + a_n + a_t)/(a*a_n + 2)
  granfabric derive qp --dim 3              # 2*(a + a_n + a_t)/5, seed eq. qcp3D
  granfabric derive qp --dim 2 --angles     # seed eq. qa
  granfabric derive amax                    # accessible-states envelope, seed eqs. amax/ac
"""


class _Derive:
    help = "print a relation derived with sympy (plain text and LaTeX)"

    @staticmethod
    def add_arguments(p: argparse.ArgumentParser) -> None:
        p.add_argument("relation", choices=("qp", "amax"), help="qp: q/p from the anisotropies; amax: a_max(z)")
        p.add_argument("--dim", type=int, choices=(2, 3), default=2)
        p.add_argument("--exact", action="store_true", help="keep the cross terms (default: first order)")
        p.add_argument("--angles", action="store_true", help="2D: general privileged directions (seed eq. qa)")
        p.add_argument(
            "--seed-sign", action="store_true", help="use the seed's printed sign of the <f_t> form (gives -a_t)"
        )
        p.add_argument("--json", action="store_true", help="print JSON {text, latex}")

    @staticmethod
    def run(args) -> int:
        import sympy as sp

        from . import symbolic

        if args.relation == "qp":
            if args.angles and args.dim == 3:
                raise UsageError("--angles is 2D only")
            expr = symbolic.stress_fabric_relation(
                dim=args.dim,
                exact=args.exact,
                angles=args.angles,
                tangential_sign="seed" if args.seed_sign else "granfabric",
            )
            out = {"q/p": expr}
        else:
            env = symbolic.accessible_states_envelope()
            out = {
                "a_max (seed eq. amax, printed)": env["seed"],
                "a_max (pointwise bound of E)": env["pointwise"],
                "z_c": env["z_c"],
                "a_c (seed eq. ac)": env["a_c_seed"],
            }
        if args.json:
            print(json.dumps({k: {"text": sp.sstr(v), "latex": sp.latex(v)} for k, v in out.items()}, indent=2))
        else:
            for k, v in out.items():
                print(f"{k} = {sp.sstr(v)}")
                print(f"  LaTeX: {sp.latex(v)}")
        return 0


EPILOG_PLOT = """kinds:
  rose      polar roses of P(theta), <f_n>(theta), <f_t>(theta) with the harmonic fits (3D: on --plane)
  network   weak and strong normal forces, width ~ f_n, two grey levels (2D, needs particle centres)
  xi        q(xi)/p and a(xi), a_n(xi), a_t(xi) against the force threshold xi
  pdf       force PDFs on linear and log axes with the weak/strong fits
  lambert   3D contact-direction density, Lambert equal-area projection
  states    accessible-states domain a_max(z) with the file's (z, a) trajectory (all frames)
  series    q/p measured and predicted, a, a_n, a_t, z, solid fraction against shear strain (all frames)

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

PLOT_KINDS = ("rose", "network", "xi", "pdf", "lambert", "states", "series")
FIGURE_FORMATS = (".png", ".pdf", ".svg")


class _Plot:
    help = "write one of the seed's figures (PNG, PDF or SVG by the extension of -o)"

    @staticmethod
    def add_arguments(p: argparse.ArgumentParser) -> None:
        p.add_argument("kind", choices=PLOT_KINDS, help="figure type (see below)")
        p.add_argument("file", help="contact file (neutral CSV or a simulator format)")
        p.add_argument("-o", "--output", required=True, help="output figure: .png, .pdf or .svg")
        p.add_argument("--format", help="file format (default: detected)")
        p.add_argument("--contacts", help="contact file paired with an atom file (LAMMPS/LIGGGHTS dump local)")
        p.add_argument(
            "--walls", help="LIGGGHTS wall/gran/local dump paired with the atom file (--format liggghts-dump)"
        )
        p.add_argument("--dim", type=int, choices=(2, 3), help="dimension (checked against the file)")
        p.add_argument("--volume", type=float, help="control volume (area in 2D), if the file lacks it")
        p.add_argument("--step", type=int, help="timestep of a multi-frame file (single-frame kinds)")
        p.add_argument(
            "--map",
            action="append",
            default=[],
            metavar="KEY=COLUMN[,COLUMN...]",
            help="what a contact column means (as for analyze)",
        )
        p.add_argument("--xi", type=float, default=1.0, help="network: weak/strong threshold in <f_n> (default 1)")
        p.add_argument("--bins", type=int, help="rose/pdf: number of bins")
        p.add_argument(
            "--quantity",
            choices=("P", "fn", "ft", "all"),
            default="all",
            help="rose: which function of theta (default all)",
        )
        p.add_argument(
            "--plane",
            help="3D rose: two axis letters (xz) or a normal vector nx,ny,nz "
            "(default: the major-minor principal stress plane)",
        )
        p.add_argument("--axis", default="z", help="lambert: view axis x, y, z, major or nx,ny,nz (default z)")
        p.add_argument("--z-min", type=float, help="states: loosest isotropic z (default 3 in 2D, 4 in 3D)")
        p.add_argument(
            "--z-max",
            type=float,
            help="states: densest isotropic z (default: the tightest domain holding the trajectory)",
        )
        p.add_argument("--critical-state", action="store_true", help="series: shade the detected critical state")
        _add_bootstrap_arguments(p)
        p.add_argument("--dpi", type=int, default=150, help="PNG resolution (default 150)")
        p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")

    @staticmethod
    def run(args) -> int:
        import os

        out = args.output
        ext = os.path.splitext(out)[1].lower()
        if ext not in FIGURE_FORMATS:
            raise UsageError(
                f"-o {out}: unknown figure format {ext or '(none)'!r}; use one of {', '.join(FIGURE_FORMATS)}"
            )
        if args.bins is not None and args.bins < 2:
            raise UsageError(f"--bins must be at least 2, got {args.bins}")
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        opts = _read_options(args)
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


def _read_options(args) -> dict:
    opts = {
        k: v
        for k, v in (
            ("dim", args.dim),
            ("volume", args.volume),
            ("contacts", args.contacts),
            ("walls", args.walls),
            ("step", getattr(args, "step", None)),
        )
        if v is not None
    }
    for item in args.map:
        key, sep, value = item.partition("=")
        if not sep or not key or not value:
            raise UsageError(f"--map expects KEY=COLUMN[,COLUMN...], got {item!r}")
        cols = value.split(",")
        opts[key] = cols[0] if len(cols) == 1 else tuple(cols)
    return opts


def _vector_or_name(text, names):
    if text is None or text in names:
        return text
    try:
        v = [float(x) for x in text.split(",")]
    except ValueError:
        raise UsageError(f"expected one of {', '.join(names)} or three comma-separated numbers, got {text!r}") from None
    if len(v) != 3:
        raise UsageError(f"a direction needs three components nx,ny,nz, got {text!r}")
    return v


def _make_figure(args, opts, plt):
    from . import plot
    from .io import iter_frames, read

    kind = args.kind
    if kind in ("states", "series"):
        from .series import analyze_series

        opts.pop("step", None)
        df = analyze_series(iter_frames(args.file, args.format, **opts), progress=not args.quiet)
        if kind == "series":
            critical = None
            if args.bootstrap:
                from .uncertainty import bootstrap_series

                bands = bootstrap_series(
                    iter_frames(args.file, args.format, **opts),
                    n_boot=args.bootstrap,
                    confidence=args.confidence,
                    seed=args.seed,
                )
                df = df.merge(bands, on="frame", how="left")
            if args.critical_state:
                from .series import critical_state

                critical = critical_state(df)
            return plot.series_figure(df, critical=critical)
        from .states import fit_accessible_states

        dim = df.attrs.get("dim", 2)
        z_min = args.z_min if args.z_min is not None else (3.0 if dim == 2 else 4.0)
        z_max = args.z_max
        if z_max is None:
            z_max = fit_accessible_states(df["z"], df["a"], z_min=z_min, method="envelope").z_max
        return plot.accessible_states(z_min, z_max, [df], labels=[os.path.basename(args.file)]).figure
    frame = read(args.file, args.format, **opts)
    if frame.contacts.volume is None and frame.volume is not None:
        from .contacts import Frame

        frame = Frame(frame.contacts.with_volume(frame.volume), frame.particles, frame.cell, step=frame.step)
    c = frame.contacts
    if kind == "rose":
        kinds = ["P", "fn"] + (["ft"] if c.has_tangential else []) if args.quantity == "all" else [args.quantity]
        fig, axes = plt.subplots(
            1,
            len(kinds),
            subplot_kw={"projection": "polar"},
            figsize=(3.6 * len(kinds), 3.8),
            layout="constrained",
            squeeze=False,
        )
        plane = _vector_or_name(args.plane, ()) if args.plane and len(args.plane) != 2 else args.plane
        for ax, k in zip(axes[0], kinds):
            plot.rose(c, kind=k, bins=args.bins or (36 if c.dim == 2 else 18), ax=ax, plane=plane)
        return fig
    if kind == "network":
        return plot.force_network(frame, xi=args.xi).figure
    if kind == "xi":
        return plot.xi_figure(c).figure
    if kind == "pdf":
        return plot.force_pdf_figure(c, bins=args.bins or 40)
    if kind == "lambert":
        return plot.direction_density(c, axis=_vector_or_name(args.axis, ("x", "y", "z", "major"))).figure
    raise UsageError(f"unknown kind {kind!r}")  # pragma: no cover - argparse choices


EPILOG_SIMULATE = """examples:
  granfabric simulate biaxial -o run1                       # 500 disks, dense route, to 30% axial strain
  granfabric simulate biaxial --n 2000 --route loose --mu-s 0.5 --strain 0.3 --every 50 -o run2
  granfabric simulate triaxial --n 500 --inertial 1e-3 -o run3
  granfabric analyze run1 --series --critical-state       # the frames are format "nscd"
"""


class _Simulate:
    help = "run the bundled contact-dynamics solver: a biaxial (2D disks) or triaxial (3D spheres) test"

    @staticmethod
    def add_arguments(p: argparse.ArgumentParser) -> None:
        p.add_argument("test", choices=("biaxial", "triaxial"), help="biaxial: 2D disks; triaxial: 3D spheres")
        p.add_argument("-o", "--output", required=True, help="directory for the frames (frame_<step>.npz)")
        p.add_argument("--n", type=int, default=500, help="number of particles (default 500)")
        p.add_argument("--mu-s", type=float, default=0.5, help="interparticle friction coefficient (default 0.5)")
        p.add_argument(
            "--route",
            choices=("dense", "loose"),
            default="dense",
            help="preparation: dense = friction off while compacting, loose = friction on",
        )
        p.add_argument("--strain", type=float, default=0.3, help="final axial strain (default 0.3)")
        p.add_argument("--every", type=int, default=100, help="write a frame every K steps (default 100)")
        p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
        p.add_argument(
            "--inertial", type=float, default=1e-3, help="inertial number I = eps_dot <d> sqrt(rho/p) (default 1e-3)"
        )
        p.add_argument("--pressure", type=float, default=1.0, help="confining stress (default 1)")
        p.add_argument("--dt", type=float, help="time step (default 0.02 <d> sqrt(rho/p))")
        p.add_argument("--max-steps", type=int, help="stop shearing after this many steps")
        p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")

    @staticmethod
    def run(args) -> int:
        from .nscd.cli_support import simulate_biaxial, simulate_triaxial, tqdm_progress

        _check_simulation_args(args)
        progress = None if args.quiet else tqdm_progress(args.strain, desc=args.test, file=sys.stderr)
        sim = simulate_biaxial if args.test == "biaxial" else simulate_triaxial
        last, count = None, 0
        try:
            for fr in sim(
                args.n,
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
                on_nonconvergence="ignore",
            ):
                last, count = fr, count + 1
        finally:
            if progress is not None:
                progress.bar.close()
        m = last.metadata
        print(
            f"{count} frames in {args.output}: axial strain {m['axial_strain']:.4f}, q/p (walls) "
            f"{m['q_over_p_walls']:.4f}, inertial number {m['inertial_number']:.2e}, "
            f"preparation static: {m['preparation_static']}"
        )
        return 0


def _check_simulation_args(args) -> None:
    if not 0 < args.strain < 1:
        raise UsageError(f"--strain must lie in (0, 1), got {args.strain}")
    if not args.inertial > 0:
        raise UsageError(f"--inertial must be positive, got {args.inertial}")
    if args.mu_s < 0:
        raise UsageError(f"--mu-s must be >= 0, got {args.mu_s}")
    if getattr(args, "pressure", 1.0) <= 0:
        raise UsageError(f"--pressure must be positive, got {args.pressure}")
    if getattr(args, "dt", None) is not None and not args.dt > 0:
        raise UsageError(f"--dt must be positive, got {args.dt}")
    if args.n < 4:
        raise UsageError(f"--n must be at least 4 particles, got {args.n}")
    if args.every < 1:
        raise UsageError(f"--every must be a positive number of steps, got {args.every}")
    if getattr(args, "max_steps", None) is not None and args.max_steps < 1:
        raise UsageError(f"--max-steps must be positive, got {args.max_steps}")


EPILOG_DEMO = """examples:
  granfabric demo                      # 120 disks, about a minute; writes granfabric-demo/
  granfabric demo -o demo --n 400      # larger, slower, closer to a critical state
"""


class _Demo:
    help = "simulate a small biaxial test, analyse it and write the seed-style figures and a table"

    @staticmethod
    def add_arguments(p: argparse.ArgumentParser) -> None:
        p.add_argument("-o", "--output", default="granfabric-demo", help="output directory (default granfabric-demo)")
        p.add_argument("--n", type=int, default=120, help="number of disks (default 120)")
        p.add_argument("--strain", type=float, default=0.25, help="final axial strain (default 0.25)")
        p.add_argument("--mu-s", type=float, default=0.5, help="interparticle friction coefficient (default 0.5)")
        p.add_argument("--route", choices=("dense", "loose"), default="dense", help="preparation route")
        p.add_argument("--inertial", type=float, default=2e-3, help="inertial number (default 2e-3)")
        p.add_argument("--every", type=int, default=40, help="a frame every K steps (default 40)")
        p.add_argument("--seed", type=int, default=0)
        p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")

    @staticmethod
    def run(args) -> int:
        from .nscd.cli_support import tqdm_progress
        from .nscd.demo import run_demo

        _check_simulation_args(args)
        progress = None if args.quiet else tqdm_progress(args.strain, desc="demo", file=sys.stderr)
        try:
            s = run_demo(
                args.output,
                n=args.n,
                strain=args.strain,
                mu_s=args.mu_s,
                route=args.route,
                inertial=args.inertial,
                every=args.every,
                seed=args.seed,
                progress=progress,
            )
        finally:
            if progress is not None:
                progress.bar.close()

        def f(v):
            return "n/a" if v is None else f"{v:.3f}"

        print(
            f"demo: {s['n']} disks, mu_s = {s['mu_s']}, {s['route']} route, {s['frames']} frames to axial strain "
            f"{s['final_axial_strain']:.3f} ({s['seconds_simulation']:.0f} s)"
        )
        print(
            f"  prepared: solid fraction {f(s['solid_fraction_0'])}, z0 (non-rattler) {f(s['z0_nonrattler'])}, "
            f"static: {s['preparation_static']}"
        )
        if s["critical_state_found"]:
            print(f"  critical state from strain_q = {f(s['critical_window_start_strain'])}:")
        else:
            print(f"  no critical-state window ({s['critical_state_note']}); values over the last 30% of the frames:")
        print(
            f"  q/p = {f(s['q_over_p'])}, 1/2(a + a_n + a_t) = {f(s['half_sum_anisotropies'])}; "
            f"z = {f(s['z'])}, a = {f(s['a'])}, a_n = {f(s['a_n'])}, a_t = {f(s['a_t'])}"
        )
        print(
            f"  weak network: {f(s['weak_fraction'])} of the contacts, {f(s['weak_p_share'])} of p; "
            f"sliding {f(s['sliding_fraction'])}; q_t/q = {f(s['q_t_over_q'])}"
        )
        print(f"  wrote {args.output}/: frames/, series.csv, summary.csv, summary.json, " + ", ".join(s["figures"]))
        return 0


EPILOG_SERIES = """examples:
  granfabric series run/ --critical-state            # frames written by granfabric simulate
  granfabric series atoms.dump.gz --contacts contacts.dump.gz --json > series.json
"""


class _Series(_Analyze):
    help = "every frame of a multi-frame file -> one table (same as analyze --series)"

    @staticmethod
    def add_arguments(p: argparse.ArgumentParser) -> None:
        _Analyze.add_arguments(p)
        p.set_defaults(series=True)


COMMANDS = {
    "analyze": (_Analyze, EPILOG_ANALYZE),
    "series": (_Series, EPILOG_SERIES),
    "plot": (_Plot, EPILOG_PLOT),
    "derive": (_Derive, EPILOG_DERIVE),
    "simulate": (_Simulate, EPILOG_SIMULATE),
    "demo": (_Demo, EPILOG_DEMO),
}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="granfabric",
        description="Particle-scale origins of shear strength: stress, fabric and force anisotropies of contact data.",
    )
    parser.add_argument("--traceback", action="store_true", help="show the full traceback on errors")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (cmd, epilog) in COMMANDS.items():
        p = sub.add_parser(
            name,
            help=cmd.help,
            description=cmd.help,
            epilog=epilog,
            formatter_class=argparse.RawDescriptionHelpFormatter,
        )
        cmd.add_arguments(p)
        p.set_defaults(_run=cmd.run)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    try:
        return args._run(args)
    except BrokenPipeError:  # output piped into `head` and the like
        sys.stderr.close()
        return 0
    except (GranfabricError, OSError) as exc:
        if args.traceback:
            raise
        msg = str(exc).replace("\n", " ")
        print(f"granfabric: error: {msg}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
