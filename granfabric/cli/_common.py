"""Helpers shared by the subcommands: argument types, reader options, JSON, tables and CSV rows.

Imports only the standard library at module level, so that building the
parser stays cheap.
"""

from __future__ import annotations

import argparse
import csv
import io
import re
from typing import Any

from ..errors import UsageError

__all__ = [
    "FORMAT_NAMES",
    "add_bootstrap_arguments",
    "add_reader_arguments",
    "check_simulation_args",
    "cli_wording",
    "columns",
    "csv_row",
    "fmt",
    "fraction",
    "frame_total",
    "json_default",
    "positive",
    "read_options",
    "replicates",
    "show_progress",
    "table",
    "volume",
]

#: The keys of :data:`granfabric.io.FORMATS`, listed in ``--help`` without importing the readers
#: (a test keeps the two equal).
FORMAT_NAMES = (
    "csv",
    "lammps-dump",
    "liggghts-dump",
    "nscd",
    "yade",
    "yade-interactions",
    "yade-text",
    "yade-vtk",
    "yade-vtu",
)

#: Row labels of the plain-text table that carry a unit.
_LABELS = {
    "theta_sigma": "theta_sigma (rad)",
    "theta_b": "theta_b (rad)",
    "theta_n": "theta_n (rad)",
    "theta_t": "theta_t (rad)",
    "theta_l": "theta_l (rad)",
    "phi_deg": "phi (deg)",
}


# ----------------------------------------------------------------- arguments
def replicates(text: str) -> int:
    """Argument type of ``--bootstrap``: an integer of at least 2."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if v < 2:
        raise argparse.ArgumentTypeError(f"needs at least 2 replicates, got {v}")
    return v


def fraction(text: str) -> float:
    """Argument type of ``--confidence``: a number in the open interval (0, 1)."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number in (0, 1), got {text!r}") from None
    if not 0 < v < 1:
        raise argparse.ArgumentTypeError(f"expected a number in (0, 1), got {text!r}")
    return v


def positive(text: str) -> float:
    """Argument type of a positive finite number (``plot --xi``); argparse names the flag in its message."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}") from None
    if not (v > 0 and v < float("inf")):
        raise argparse.ArgumentTypeError(f"must be a positive finite number, got {text!r}")
    return v


def add_reader_arguments(p: argparse.ArgumentParser, *, step_help: str) -> None:
    """``--format``, ``--contacts``, ``--walls``, ``--dim``, ``--volume``, ``--step``, ``--lammps-input`` and ``--map``.

    For analyze, series and plot.

    The formats are not ``choices`` (a reader added to :data:`granfabric.io.FORMATS` works at
    once, and an unknown name is refused by :func:`granfabric.io.read` with the list); the help
    lists them.
    """
    p.add_argument(
        "--format",
        metavar="FORMAT",
        help=f"file format, one of {', '.join(FORMAT_NAMES)} (default: detected from the content, then the name)",
    )
    p.add_argument("--contacts", help="contact file paired with an atom file (LAMMPS/LIGGGHTS dump local)")
    p.add_argument("--walls", help="LIGGGHTS wall/gran/local dump paired with the atom file (--format liggghts-dump)")
    p.add_argument("--dim", type=int, choices=(2, 3), help="dimension, checked against the file (default: the file's)")
    p.add_argument(
        "--volume",
        type=volume,
        help="control volume (area in 2D), or 'walls' for the box between six walls (YADE) (default: the "
        "file's, e.g. its periodic box; needed if it has none)",
    )
    p.add_argument(
        "--bodies",
        help="YADE: the bodies file written by yade_export.export_bodies, paired with its interactions file",
    )
    p.add_argument("--step", type=int, help=step_help)
    p.add_argument(
        "--lammps-input",
        metavar="FILE",
        help="LAMMPS: the input script (or log) that wrote the --contacts dump; the column map is derived "
        "from its compute property/local, compute pair/local and dump local lines (default: the README "
        "recipe's map, or --map)",
    )
    p.add_argument(
        "--map",
        action="append",
        default=[],
        metavar="KEY=COLUMN[,COLUMN...]",
        help="what a contact column means (id1, id2, force, force_normal, force_tangential, force_on, "
        "contact_point, normal_force; liggghts-dump: keywords=KW,...), or a reader option (yade-vtk: "
        "spheres=FILE, cell=FILE) (default: the README recipe's)",
    )


def volume(text: str) -> float | str:
    """Argument type of ``--volume``: a positive finite number, or ``walls``."""
    if text == "walls":
        return text
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive number or 'walls', got {text!r}") from None
    if not (v > 0 and v < float("inf")):
        raise argparse.ArgumentTypeError(f"must be a positive finite number or 'walls', got {text!r}")
    return v


def add_bootstrap_arguments(p: argparse.ArgumentParser) -> None:
    """``--bootstrap N``, ``--seed`` and ``--confidence`` (analyze, series, plot)."""
    p.add_argument(
        "--bootstrap",
        type=replicates,
        metavar="N",
        default=0,
        help="N bootstrap replicates: percentile intervals of p, q, q/p, a, a_n, a_t, z "
        "(with --series --critical-state: block bootstrap of the critical-state means)",
    )
    p.add_argument("--seed", type=int, help="seed of the bootstrap (default: fresh entropy)")
    p.add_argument("--confidence", type=fraction, default=0.95, help="interval level (default: 0.95)")


def read_options(args: argparse.Namespace) -> dict[str, Any]:
    """Keyword options of :func:`granfabric.io.read` from the parsed arguments.

    ``--dim``, ``--volume``, ``--contacts``, ``--walls``, ``--bodies`` and ``--step`` when
    given, ``--lammps-input`` as ``columns_from``, and each ``--map KEY=COLUMN[,COLUMN...]`` as ``KEY=COLUMN`` (one
    column) or ``KEY=(COLUMN, ...)``.

    Raises
    ------
    UsageError
        A ``--map`` item without ``=``, key or value; ``--volume walls`` for
        a file that is not a YADE interactions file; ``--lammps-input`` for a
        file that is not a LAMMPS dump, or without ``--contacts``.
    """
    opts = {
        k: v
        for k, v in (
            ("dim", args.dim),
            ("volume", args.volume),
            ("contacts", args.contacts),
            ("walls", args.walls),
            ("bodies", getattr(args, "bodies", None)),
            ("step", getattr(args, "step", None)),
        )
        if v is not None
    }
    if opts.get("volume") == "walls":
        from ..io import detect_format

        fmt = args.format or detect_format(args.file)
        if fmt not in ("yade", "yade-vtk"):
            raise UsageError(
                f"--volume walls is the box between the six walls of a YADE scene (the yade_export "
                f"interactions file with --bodies, or a VTK interaction file with ids); {args.file} is {fmt}: "
                "give --volume a number"
            )
    script = getattr(args, "lammps_input", None)
    if script is not None:
        from ..io import detect_format

        fmt = args.format or detect_format(args.file)
        if fmt != "lammps-dump":
            raise UsageError(
                f"--lammps-input maps the columns of a LAMMPS dump local (--contacts); {args.file} is {fmt}"
            )
        if args.contacts is None:
            raise UsageError("--lammps-input maps the columns of the contact dump: give --contacts FILE too")
        opts["columns_from"] = script
    for item in args.map:
        key, sep, value = item.partition("=")
        if not sep or not key or not value:
            raise UsageError(f"--map expects KEY=COLUMN[,COLUMN...], got {item!r}")
        cols = value.split(",")
        opts[key] = cols[0] if len(cols) == 1 else tuple(cols)
    return opts


def check_simulation_args(args: argparse.Namespace) -> None:
    """Range checks of the solver options of ``simulate`` and ``demo``, before any work starts.

    Raises
    ------
    UsageError
        The first option out of its range.
    """
    if getattr(args, "test", None) == "shear":
        if not 0 < args.strain <= 10:
            raise UsageError(f"--strain (the shear strain of simple shear) must lie in (0, 10], got {args.strain}")
    elif not 0 < args.strain < 1:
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


def show_progress(args: argparse.Namespace) -> bool:
    """Whether to draw a progress bar: not with ``-q``, not when ``TQDM_DISABLE`` is set, only on a terminal.

    A bar written to a file or a pipe is a stream of carriage-return frames,
    so stderr must be a terminal; ``TQDM_DISABLE`` (any value but empty,
    ``0`` or ``false``) is honoured like tqdm's own setting.
    """
    import os
    import sys

    if getattr(args, "quiet", False):
        return False
    if os.environ.get("TQDM_DISABLE", "").strip().lower() not in ("", "0", "false"):
        return False
    return bool(getattr(sys.stderr, "isatty", lambda: False)())


#: Bytes read at a time by :func:`frame_total`.
COUNT_CHUNK = 1 << 22


def frame_total(path: str, format: str | None = None) -> int | None:
    """The number of frames of a file or run directory, for the progress bar; None when it cannot be told cheaply.

    A run directory: its ``frame_*.npz`` files.  A LAMMPS or LIGGGHTS dump
    (``format``, or detected): its ``ITEM: TIMESTEP`` lines, counted in one
    pass over the (decompressed) bytes without parsing.  Any other file, or
    one that cannot be read: None (the reader then names the problem).
    """
    import pathlib

    d = pathlib.Path(path)
    if d.is_dir():
        return len(list(d.glob("frame_*.npz"))) or None
    from ..errors import FormatError

    try:
        if format is None:
            from ..io import detect_format

            format = detect_format(path)
        if format not in ("lammps-dump", "liggghts-dump"):
            return None
        from granfabric.adapters._text import open_binary

        key, count, tail = b"ITEM: TIMESTEP", 0, b""
        with open_binary(path) as fh:
            while chunk := fh.read(COUNT_CHUNK):
                buf = tail + chunk
                count += buf.count(key)
                tail = buf[-(len(key) - 1) :]  # too short to hold a key: none is counted twice
        return count or None
    except (FormatError, OSError, EOFError, ValueError):
        return None


# ------------------------------------------------------------------ messages
#: Keyword of the Python API -> the command-line flag that sets it (``analyze``, ``series``, ``plot``).
FLAGS = {
    "format": "--format",
    "volume": "--volume",
    "dim": "--dim",
    "contacts": "--contacts",
    "walls": "--walls",
    "step": "--step",
    "mu_s": "--mu-s",
    "method": "--method",
    "bodies": "--bodies",
    "columns_from": "--lammps-input",
}

#: Reader options without a flag of their own, given on the command line as ``--map KEY=FILE``.
MAP_OPTIONS = ("spheres", "cell")

#: Whole Python-worded hints and their command-line wording (tried before the generic rule).
_PHRASES = (
    (
        "pass volume= when building the contact set",
        "give --volume: the control volume, an area in 2D (YADE with six walls: --volume walls)",
    ),
    ("pass dim=2 or dim=3", "give --dim 2 or --dim 3"),
    ("pass format= one of", "give --format, one of"),
    ("volume='walls'", "--volume walls"),
    (
        "pass format='liggghts-dump' (and keywords= if not the README recipe's), or a column mapping of these columns",
        "give --format liggghts-dump (and --map keywords=KW,... if not the README recipe's), or --map "
        "KEY=COLUMN for these columns",
    ),
    (
        "pass the column mapping of its compute keywords (id1=, id2=, force_normal=, ...), or the input script "
        "that wrote the dump as columns_from=",
        "give --map KEY=COLUMN for what each column means (id1, id2, force_normal, ...), or --lammps-input "
        "with the input script that wrote the dump",
    ),
)
# not inside a repr such as "ContactSet(N=3, dim=2, volume=1.0)": no "(" or ", " just before the keyword
_KEYWORD = re.compile(r"(?<!\()(?<!, )\b(?P<verb>pass )?(?P<key>[a-z_]+)=(?P<value>[0-9A-Za-z_.+-]+)?(?=[\s,;:)]|$)")


def cli_wording(message: str) -> str:
    """An error message of the Python API in the command line's words.

    The library's hints name keyword arguments (``pass format= one of ...``,
    ``pass volume= when building the contact set``, ``pass dim=3``); under
    the command line the user sets them with flags.  Known phrases are
    replaced whole; otherwise ``pass KEY=VALUE`` becomes ``give --flag VALUE``
    for every keyword in :data:`FLAGS`, ``pass spheres=`` and ``pass cell=``
    become ``give --map spheres=FILE`` (:data:`MAP_OPTIONS`: ``--map`` passes
    any reader option), and other keywords (``first_id=``, ...) are left as
    they are.  The mapping
    lives here, beside the parser, so the library's messages stay in its
    own (Python) terms: each error already names its option or field
    (``OptionError.option``, ``MissingFieldError.field``), and only the
    command line knows which flag sets it.

    Parameters
    ----------
    message : str
        ``str(exc)`` of a :class:`~granfabric.errors.GranfabricError`.

    Returns
    -------
    str
    """
    for old, new in _PHRASES:
        message = message.replace(old, new)

    def flag(m: re.Match) -> str:
        key = m.group("key")
        if key in MAP_OPTIONS and m.group("verb") and not m.group("value"):
            return f"give --map {key}=FILE"
        if key not in FLAGS:
            return m.group(0)
        verb = "give " if m.group("verb") else ""
        value = m.group("value")
        return f"{verb}{FLAGS[key]}" + (f" {value}" if value else "")

    return _KEYWORD.sub(flag, message)


# -------------------------------------------------------------------- output
def json_default(o: object) -> Any:
    """``json.dumps(default=...)``: numpy arrays as lists, numpy scalars as Python numbers."""
    import numpy as np

    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, np.generic):
        return o.item()
    # builtin-raise: json.dumps' default= hook must raise TypeError for what it cannot encode
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def fmt(v: object) -> str:
    """A table cell: ``-`` for None, six significant digits for floats."""
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.6g}"
    return str(v)


def table(d: dict, intervals: dict | None = None) -> str:
    """Key/value rows, aligned; with ``intervals``, ``[lo, hi]`` after the values that have one."""
    rows = [(_LABELS.get(k, k), fmt(v)) for k, v in d.items()]
    w = max(len(k) for k, _ in rows)
    if not intervals:
        return "\n".join(f"{k:<{w}}  {v}" for k, v in rows)
    wv = max(len(v) for _, v in rows)
    lines = []
    for key, (k, v) in zip(d, rows, strict=True):
        ci = intervals.get(key)
        tail = f"  [{fmt(float(ci[0]))}, {fmt(float(ci[1]))}]" if ci is not None else ""
        lines.append(f"{k:<{w}}  {v:<{wv}}{tail}".rstrip())
    return "\n".join(lines)


def columns(block: dict) -> str:
    """The equal-length list entries of a dict as aligned columns, its scalars as key/value rows."""
    lists = {
        k: v for k, v in block.items() if isinstance(v, (list, tuple)) and v and not isinstance(v[0], (list, dict))
    }
    scalars = {k: v for k, v in block.items() if k not in lists and not isinstance(v, (list, tuple, dict))}
    lines = [table(scalars)] if scalars else []
    if lists:
        n = max(len(v) for v in lists.values())
        lists = {k: v for k, v in lists.items() if len(v) == n}
        keys = list(lists)
        w = [max(len(k), 10) for k in keys]
        lines.append("  ".join(f"{k:>{x}}" for k, x in zip(keys, w, strict=True)))
        for i in range(n):
            lines.append("  ".join(f"{fmt(lists[k][i]):>{x}}" for k, x in zip(keys, w, strict=True)))
    return "\n".join(lines)


def csv_row(res: dict) -> str:
    """A header and one CSV row of the scalar results; intervals as ``<name>_lo``, ``<name>_hi``."""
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
