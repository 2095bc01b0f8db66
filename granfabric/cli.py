"""The ``granfabric`` command.

One subcommand per task, each a pair of ``add_arguments(parser)`` and
``run(args)``.  Bad input gives exit code 2 and a one-line message on
stderr (``--traceback`` shows the Python traceback instead).
"""

from __future__ import annotations

import argparse
import json
import sys

from .errors import GranfabricError

class UsageError(ValueError, GranfabricError):
    """A command-line argument that does not make sense (exit code 2)."""


__all__ = ["main"]

EPILOG_ANALYZE = """examples:
  granfabric analyze reference_data/synthetic/contacts_2d.csv
  granfabric analyze contacts.csv --dim 3 --volume 8.0 --json
  granfabric analyze dump.atoms.gz --contacts dump.contacts.gz
  granfabric analyze dump.atoms --contacts dump.local --map id1=c_pp[1] --map id2=c_pp[2] \\
      --map force=c_pl[2],c_pl[3],c_pl[4] --map force_on=id1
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
            "--method", choices=("exact", "linear"), default="exact",
            help="inversion of the anisotropy moments (default: exact)",
        )
        p.add_argument("--contacts", help="contact file paired with an atom file (LAMMPS/LIGGGHTS dump local)")
        p.add_argument("--step", type=int, help="timestep to read from a multi-frame file (default: the first)")
        p.add_argument(
            "--map", action="append", default=[], metavar="KEY=COLUMN[,COLUMN...]",
            help="what a contact column means (id1, id2, force, force_normal, force_tangential, force_on, ...)",
        )
        p.add_argument("--xi-curve", action="store_true",
                       help="partial stresses and anisotropies of S(xi) against the force threshold xi")
        p.add_argument("--xi", help="comma-separated xi grid for --xi-curve (default: 201 points from 0 to max)")
        p.add_argument("--pdf", choices=("linear", "log"), help="force PDF of f_n/<f_n> with this binning")
        p.add_argument("--series", action="store_true",
                       help="every frame of a multi-frame file -> one table (CSV, or JSON with --json)")
        p.add_argument("--critical-state", action="store_true",
                       help="with --series: detect the stationary window and print its means")
        p.add_argument("--mu-s", type=float, help="interparticle friction coefficient (sliding statistics)")
        p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
        p.add_argument("--json", action="store_true", help="print JSON with stable keys")

    @staticmethod
    def run(args) -> int:
        from .analysis import analyze
        from .io import read

        opts = {k: v for k, v in (("dim", args.dim), ("volume", args.volume), ("contacts", args.contacts),
                                  ("step", args.step)) if v is not None}
        for item in args.map:
            key, sep, value = item.partition("=")
            if not sep or not key or not value:
                raise UsageError(f"--map expects KEY=COLUMN[,COLUMN...], got {item!r}")
            cols = value.split(",")
            opts[key] = cols[0] if len(cols) == 1 else tuple(cols)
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
        else:
            print(_table(res))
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
    lists = {k: v for k, v in block.items() if isinstance(v, (list, tuple)) and v and not isinstance(v[0], (list, dict))}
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
    if args.critical_state:
        out["critical_state"] = critical_state(df).to_dict()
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


def _table(d: dict) -> str:
    labels = {
        "theta_sigma": "theta_sigma (rad)", "theta_b": "theta_b (rad)", "theta_n": "theta_n (rad)",
        "theta_t": "theta_t (rad)", "theta_l": "theta_l (rad)", "phi_deg": "phi (deg)",
    }
    rows = [(labels.get(k, k), _fmt(v)) for k, v in d.items()]
    w = max(len(k) for k, _ in rows)
    return "\n".join(f"{k:<{w}}  {v}" for k, v in rows)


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
        p.add_argument("--seed-sign", action="store_true",
                       help="use the seed's printed sign of the <f_t> form (gives -a_t)")
        p.add_argument("--json", action="store_true", help="print JSON {text, latex}")

    @staticmethod
    def run(args) -> int:
        import sympy as sp

        from . import symbolic

        if args.relation == "qp":
            if args.angles and args.dim == 3:
                raise UsageError("--angles is 2D only")
            expr = symbolic.stress_fabric_relation(
                dim=args.dim, exact=args.exact, angles=args.angles,
                tangential_sign="seed" if args.seed_sign else "granfabric",
            )
            out = {"q/p": expr}
        else:
            env = symbolic.accessible_states_envelope()
            out = {"a_max (seed eq. amax, printed)": env["seed"], "a_max (pointwise bound of E)": env["pointwise"],
                   "z_c": env["z_c"], "a_c (seed eq. ac)": env["a_c_seed"]}
        if args.json:
            print(json.dumps({k: {"text": sp.sstr(v), "latex": sp.latex(v)} for k, v in out.items()}, indent=2))
        else:
            for k, v in out.items():
                print(f"{k} = {sp.sstr(v)}")
                print(f"  LaTeX: {sp.latex(v)}")
        return 0


COMMANDS = {"analyze": (_Analyze, EPILOG_ANALYZE), "derive": (_Derive, EPILOG_DERIVE)}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="granfabric",
        description="Particle-scale origins of shear strength: stress, fabric and force anisotropies of contact data.",
    )
    parser.add_argument("--traceback", action="store_true", help="show the full traceback on errors")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (cmd, epilog) in COMMANDS.items():
        p = sub.add_parser(name, help=cmd.help, description=cmd.help, epilog=epilog,
                           formatter_class=argparse.RawDescriptionHelpFormatter)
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
