"""The neutral contact table (CSV) and the format table behind :func:`read`.

Neutral CSV (``granfabric-contacts`` format, version 1)::

    # granfabric-contacts 1
    # dim: 2
    # rows: 1
    # volume: 4.0
    id1,id2,lx,ly,nx,ny,fx,fy
    1,2,1.0,0.0,1.0,0.0,3.0,1.0

Leading lines starting with ``#`` hold ``key: value`` metadata (``dim``,
``rows``, ``volume``, ``units``, ``source`` and any other key, kept in the
metadata).  ``rows`` (written by :func:`write_contacts_csv`, optional when
reading) is the number of contact rows: a table cut short at a row boundary
is refused.  Lines are at most 1 MiB long.
Columns follow DESIGN.md: ``id1 id2 lx ly [lz] nx ny [nz] fx fy [fz]``,
optionally ``cx cy [cz]`` (contact point), or ``fn`` instead of the force
components when only normal forces are known, and the integer columns
``type`` (contact type codes, :data:`granfabric.contacts.CONTACT_TYPES`) and
``group`` (which rows are the points of one contact).  Values are written with
``repr`` precision (17 significant digits), so a round trip is exact.
"""

from __future__ import annotations

import dataclasses
import importlib
import io as _io
import os
from collections.abc import Callable, Iterator, Mapping
from typing import cast

import numpy as np

from .contacts import ContactSet, Frame
from .errors import ContactDataError, FormatError, OptionError, check_choice

__all__ = [
    "FORMATS",
    "MAX_LOVE_WEBER_SUM",
    "FileFormat",
    "check_force_range",
    "detect_format",
    "iter_frames",
    "read",
    "read_contacts_csv",
    "sniff_csv",
    "write_contacts_csv",
]

MAGIC = "# granfabric-contacts"

#: Bound of the reading rule on force magnitudes (:func:`check_force_range`).
MAX_LOVE_WEBER_SUM = 1e300


def _read_header(fh) -> tuple[dict, int, dict]:
    """The ``# key: value`` lines at the top of a neutral table (a binary stream).

    Returns the metadata, the number of header lines and the line of each key.
    """
    meta: dict = {}
    where: dict = {}
    n = 0
    for raw in fh:
        line = raw.decode("utf-8", errors="strict")
        if not line.startswith("#"):
            break
        n += 1
        body = line[1:].strip()
        if body.startswith("granfabric-contacts"):
            meta["format_version"] = body.split()[-1]
            continue
        if ":" in body:
            key, _, value = body.partition(":")
            meta[key.strip()] = value.strip()
            where[key.strip()] = n
    return meta, n, where


def _open_bounded(path: str):
    """The file's (decompressed) bytes as a buffered stream whose lines are checked against the bound."""
    from granfabric.adapters._strict import BoundedStream
    from granfabric.adapters._text import open_binary

    return _io.BufferedReader(BoundedStream(open_binary(path), path), buffer_size=1 << 22)


def read_contacts_csv(path, *, dim: int | None = None, volume: float | None = None, step: int | None = None) -> Frame:
    """Read a neutral contact table.

    Parameters
    ----------
    path : str or path-like
    dim : {2, 3}, optional
        Checked against the file's ``# dim:`` line and columns if both exist.
    volume : float, optional
        Control volume; overrides nothing: if the file has ``# volume:`` and
        a different value is given, the call fails (pass the file's value or
        remove the line).
    step : int, optional
        Checked against the file's ``# step:`` line when given (one frame per file).

    Returns
    -------
    Frame
        ``frame.contacts`` is the contact set; ``frame.metadata`` holds the
        header keys.

    Raises
    ------
    FormatError
        Missing columns, non-numeric or empty cells, invalid contacts (with
        the file's line number), contradictory metadata, a ``# volume:`` that
        is not a normal positive float (``0``, ``1e-320``, ``inf``), a row
        count other than the header's ``# rows:``, a line longer than
        1 MiB (``/dev/zero``).

    Notes
    -----
    :func:`write_contacts_csv` writes ``# rows: N``; a file that has it and
    is cut short (even at a row boundary) or has rows added is refused.  A
    file without it (older tables, tables written by other programs) is
    read as it is: a cut at a row boundary cannot be told from a smaller
    table.
    """
    from granfabric.adapters._text import DECOMPRESSION_ERRORS

    path = os.fspath(path)
    with _open_bounded(path) as fh:
        try:
            meta, nhead, where = _read_header(fh)
        except UnicodeDecodeError as exc:
            raise FormatError(f"not a text file ({exc.reason})", path=path) from None
        except DECOMPRESSION_ERRORS as exc:
            raise FormatError(f"corrupt or truncated compressed data ({exc})", path=path) from None
    with _open_bounded(path) as fh:
        frame = _read_table(fh, path, meta, nhead, where, dim, volume, step)
    return frame


def _read_table(fh, path: str, meta: dict, nhead: int, where: dict, dim, volume, step) -> Frame:
    """The rows of a neutral table after its ``nhead`` header lines (see :func:`read_contacts_csv`)."""
    import sys

    import pandas as pd

    from granfabric.adapters._text import DECOMPRESSION_ERRORS

    from ._pandas import EXACT_FLOATS

    file_dim = meta.get("dim")
    if file_dim is not None:
        if file_dim not in ("2", "3"):
            raise FormatError(f"dim must be 2 or 3, got {file_dim!r}", path=path, line=where["dim"])
        file_dim = int(file_dim)
        if dim is not None and dim != file_dim:
            raise FormatError(f"dim={dim} given but the file says dim: {file_dim}", path=path, line=where["dim"])
        dim = file_dim
    file_vol = meta.get("volume")
    if file_vol is not None:
        from granfabric.adapters._strict import strict_float

        ln = where["volume"]
        file_vol = strict_float(file_vol, path, ln, column="volume")
        if not file_vol >= sys.float_info.min:
            raise FormatError(
                f"volume {file_vol!r} is not a normal positive number",
                path=path,
                line=ln,
                expected=f"a volume of at least {sys.float_info.min!r}",
            )
        if volume is not None and not np.isclose(volume, file_vol, rtol=1e-12, atol=0):
            raise FormatError(f"volume={volume:g} given but the file says volume: {file_vol:g}", path=path, line=ln)
        volume = file_vol
    nrows = meta.get("rows")
    if nrows is not None:
        if not (nrows.isascii() and nrows.isdigit()):
            raise FormatError(f"rows must be a row count, got {nrows!r}", path=path, line=where["rows"])
        nrows = int(nrows)
    try:
        df = pd.read_csv(fh, skiprows=nhead, skipinitialspace=True, encoding="utf-8", **EXACT_FLOATS)
    except pd.errors.EmptyDataError:
        raise FormatError(
            "no header line with column names", path=path, line=nhead + 1, expected="id1,id2,lx,ly,..."
        ) from None
    except (pd.errors.ParserError, UnicodeDecodeError) as exc:
        raise FormatError(f"cannot parse as CSV ({str(exc).strip()})", path=path) from None
    except DECOMPRESSION_ERRORS as exc:
        raise FormatError(f"corrupt or truncated compressed data ({exc})", path=path) from None
    first_data_line = nhead + 2
    if nrows is not None and len(df) != nrows:
        cut = len(df) < nrows
        raise FormatError(
            f"the header says '# rows: {nrows}' but the table has {len(df)} rows"
            + (" (file cut short?)" if cut else ""),
            path=path,
            line=first_data_line + min(len(df), nrows),
            expected=f"{nrows} rows",
        )
    for col in df.columns:
        if df[col].dtype.kind not in "iuf":
            conv = pd.to_numeric(df[col], errors="coerce")
            bad = conv.isna() & df[col].notna()
            if bad.any():
                i = int(np.flatnonzero(bad.to_numpy())[0])
                raise FormatError(
                    f"non-numeric value {df[col].iloc[i]!r}", path=path, line=first_data_line + i, column=col
                )
            df[col] = conv
        if df[col].isna().any():
            i = int(np.flatnonzero(df[col].isna().to_numpy())[0])
            raise FormatError("empty or NaN value", path=path, line=first_data_line + i, column=col)
    try:
        cs = ContactSet.from_dataframe(df, dim=dim, volume=volume)
    except ContactDataError as exc:
        line = None if exc.index is None else first_data_line + exc.index
        column = {"contact_type": "type", "contact_group": "group"}.get(exc.field or "", exc.field)
        raise FormatError(str(exc), path=path, line=line, column=column) from None
    if step is not None and str(step) != meta.get("step", str(step)):
        raise FormatError(f"step={step} given but the file holds step {meta['step']}", path=path, line=where["step"])
    meta.setdefault("source", "granfabric-contacts csv")
    meta["path"] = path
    return Frame(cs, metadata=meta)


def write_contacts_csv(contacts: ContactSet, path, *, metadata: dict | None = None) -> None:
    """Write a contact set as a neutral CSV table (exact round trip).

    The header holds ``# rows: N``, the number of contact rows, which
    :func:`read_contacts_csv` checks: a copy cut short (even at a row
    boundary) is refused.  ``metadata`` keys ``dim``, ``volume``, ``rows``,
    ``format_version`` and ``path`` are the writer's and are skipped.
    """
    df = contacts.to_dataframe()
    lines = [f"{MAGIC} 1", f"# dim: {contacts.dim}", f"# rows: {len(df)}"]
    if contacts.volume is not None:
        lines.append(f"# volume: {contacts.volume!r}")
    for k, v in (metadata or {}).items():
        if k in ("dim", "volume", "rows", "format_version", "path"):
            continue
        lines.append(f"# {k}: {v}")
    buf = _io.StringIO()
    df.to_csv(buf, index=False, float_format="%.17g", lineterminator="\n")
    with open(path, "w", encoding="utf-8", newline="") as fh:
        fh.write("\n".join(lines) + "\n" + buf.getvalue())


# ---------------------------------------------------------------- format table
@dataclasses.dataclass(frozen=True)
class FileFormat:
    """One entry of the format table :data:`FORMATS`: where a format's reader lives and what it takes.

    Modules are imported only when their format is read or sniffed.

    Attributes
    ----------
    name : str
        The format's name (``format=`` of :func:`read`, ``--format`` of the CLI).
    module : str
        The module of its functions.
    reader : str
        Name of the function reading one frame: ``reader(path, **options) -> Frame``.
    iterator : str or None
        Name of the function iterating over the frames of a file, or None
        when a file holds one frame (:func:`iter_frames` then yields the
        reader's frame).  It takes the reader's options except ``step``.
    description : str
        One line for listings.
    options : tuple of str
        The keyword options the reader takes.
    extra_options : str or None
        What further keywords mean when the reader takes any (it checks
        their names itself), e.g. ``lammps-dump``'s column mapping keys;
        None when only ``options`` are taken.
    extensions : tuple of str
        File name endings (lower case) that tell the format when no content
        sniffing does.
    sniff : str or None
        Name of the module's function ``sniff(path, head) -> bool`` that
        recognises a file from its first bytes ``head`` (decompressed).
    """

    name: str
    module: str
    reader: str
    iterator: str | None
    description: str
    options: tuple[str, ...] = ()
    extra_options: str | None = None
    extensions: tuple[str, ...] = ()
    sniff: str | None = None

    def function(self, which: str) -> Callable | None:
        """The format's ``"reader"``, ``"iterator"`` or ``"sniff"`` function (its module imported now), or None."""
        check_choice("which", which, ("reader", "iterator", "sniff"))
        name = getattr(self, which)
        if name is None:
            return None
        return getattr(importlib.import_module(self.module), name)

    def check_options(self, options: Mapping, *, iterating: bool = False) -> None:
        """Refuse the options that the reader (or, with ``iterating``, the iterator) does not take.

        Raises
        ------
        OptionError
            Naming the unknown options and listing those the format takes.
        """
        if self.extra_options is not None:
            return
        takes = tuple(o for o in self.options if not (iterating and self.iterator is not None and o == "step"))
        bad = [k for k in options if k not in takes]
        if bad:
            what = "frame iterator" if iterating and self.iterator is not None else "reader"
            listed = ", ".join(repr(k) for k in bad)
            accepted = ", ".join(takes) if takes else "none"
            raise OptionError(
                f"the {self.name!r} {what} takes no option {listed}; options it takes: {accepted}",
                option=bad[0],
                value=options[bad[0]],
                choices=takes,
            )


#: Format name -> :class:`FileFormat`.  Detection tries each format's ``sniff``
#: in this order, then the ``extensions``.
FORMATS: dict[str, FileFormat] = {
    f.name: f
    for f in (
        FileFormat(
            "csv",
            "granfabric.io",
            "read_contacts_csv",
            None,
            "granfabric neutral contact table",
            options=("dim", "volume", "step"),
            extensions=(".csv",),
            sniff="sniff_csv",
        ),
        FileFormat(
            "lammps-dump",
            "granfabric.adapters.lammps",
            "read_frame",
            "iter_frames",
            "LAMMPS text dump: dump custom atoms (+ contacts= dump local)",
            options=("contacts", "dim", "step", "mapping", "columns_from"),
            extra_options="column mapping keys (id1, id2, force, force_normal, force_tangential, force_on, contact_point, normal_force)",
            sniff="sniff",
        ),
        FileFormat(
            "liggghts-dump",
            "granfabric.adapters.liggghts",
            "read_frame",
            "iter_frames",
            "LIGGGHTS text dumps: atoms + contacts= pair/gran/local (+ walls= wall/gran/local)",
            options=("contacts", "walls", "keywords", "wall_keywords", "dim", "cell", "step"),
        ),
        FileFormat(
            "yade",
            "granfabric.adapters.yade",
            "read",
            None,
            "any YADE file below, told apart by its content (the name detection gives)",
            options=(
                "bodies",
                "volume",
                "wall_branch",
                "walls_as_bodies",
                "first_id",
                "spheres",
                "cell",
                "wall_positions",
                "tolerance",
            ),
            sniff="sniff",
        ),
        FileFormat(
            "yade-interactions",
            "granfabric.adapters.yade",
            "read_frame",
            None,
            "YADE interaction table of adapters/yade_export.py (+ bodies= its bodies table)",
            options=("bodies", "volume", "wall_branch", "walls_as_bodies"),
        ),
        FileFormat(
            "yade-text",
            "granfabric.adapters.yade",
            "read_text",
            None,
            "YADE yade.export.text / textExt sphere file (particles only)",
            options=("first_id",),
        ),
        FileFormat(
            "yade-vtk",
            "granfabric.adapters.yade_vtk",
            "read_vtk",
            None,
            "YADE VTKExporter legacy VTK: spheres, interactions (spheres=, cell=), periodic cell",
            options=("spheres", "cell", "wall_positions", "wall_branch", "volume", "tolerance"),
        ),
        FileFormat(
            "yade-vtu",
            "granfabric.adapters.yade_vtk",
            "read_vtu",
            None,
            "YADE VTKRecorder XML .vtu spheres (needs granfabric[vtk]: meshio)",
            options=("cell",),
        ),
        FileFormat(
            "nscd",
            "granfabric.adapters.nscd",
            "read_frame",
            "read_frames",
            "frames of granfabric's NSCD solver (run directory of frame_*.npz)",
            options=("step",),
            sniff="sniff",
        ),
    )
}


def sniff_csv(path, head: bytes) -> bool:
    """True for a neutral contact table: its (decompressed) first bytes are ``# granfabric-contacts``."""
    from granfabric.adapters._text import unpack_head

    return unpack_head(head).startswith(MAGIC.encode())


def detect_format(path) -> str:
    """Guess a file's format: by its content (each format's sniff, in table order), then by its name.

    Parameters
    ----------
    path : str or path-like
        A file (plain or compressed: gzip, bz2, xz) or a directory.

    Returns
    -------
    str
        A key of :data:`FORMATS`.

    Raises
    ------
    FormatError
        When nothing matches (the message lists the known formats), or the file cannot be read.
    """
    from granfabric.adapters._text import read_head

    path = os.fspath(path)
    head = read_head(path)
    for fmt in FORMATS.values():
        sniff = fmt.function("sniff")
        if sniff is not None and sniff(path, head):
            return fmt.name
    if os.path.isdir(path):
        raise FormatError(
            "cannot tell the format: a directory without frame_*.npz files; give a contact file, or a run "
            "directory written by granfabric simulate",
            path=path,
        )
    low = path.lower()
    for fmt in FORMATS.values():
        if fmt.extensions and low.endswith(fmt.extensions):
            return fmt.name
    raise FormatError(
        "cannot tell the format from the content or the name; pass format= one of " + ", ".join(sorted(FORMATS)),
        path=path,
    )


def _format(fmt: str) -> FileFormat:
    check_choice("format", fmt, sorted(FORMATS))
    return FORMATS[fmt]


def read(path, format: str | None = None, **options) -> Frame:
    """Read one frame from a file in any known format.

    Parameters
    ----------
    path : str or path-like
        The file (or an ``nscd`` run directory).
    format : str, optional
        A key of :data:`FORMATS`; detected from the content and name if omitted.
    **options
        Passed to the format's reader (e.g. ``dim``, ``volume``, column
        mappings); ``FORMATS[format].options`` lists those it takes.

    Returns
    -------
    Frame

    Raises
    ------
    OptionError
        An unknown format name (the message lists the known formats), or an
        option the format's reader does not take (the message lists those it takes).
    FormatError
        The format cannot be detected, or the file is not what its reader expects.
    """
    fmt = _format(format) if format else FORMATS[detect_format(path)]
    fmt.check_options(options)
    reader = cast("Callable[..., Frame]", fmt.function("reader"))
    return check_force_range(reader(path, **options), **_force_files(path, options))


def iter_frames(path, format: str | None = None, **options) -> Iterator[Frame]:
    """Iterate lazily over the frames of a (multi-frame) file.

    Parameters
    ----------
    path : str or path-like
        The file (or an ``nscd`` run directory).
    format : str, optional
        A key of :data:`FORMATS`; detected from the content and name if omitted.
    **options
        Passed to the format's frame iterator: the reader's options except
        ``step``.  A format without an iterator yields its reader's one frame.

    Yields
    ------
    Frame

    Raises
    ------
    OptionError
        An unknown format name, or an option the format does not take.
    FormatError
        The format cannot be detected, or the file is not what its reader expects.
    """
    fmt = _format(format) if format else FORMATS[detect_format(path)]
    it = fmt.function("iterator")
    if it is None:
        yield read(path, fmt.name, **options)
        return
    fmt.check_options(options, iterating=True)
    files = _force_files(path, options)
    for k, frame in enumerate(it(path, **options)):
        yield check_force_range(frame, **files, frame_index=k)


def _force_files(path, options: Mapping) -> dict:
    """The files that hold the contact and the wall forces (for the error of :func:`check_force_range`)."""
    contacts = options.get("contacts")
    walls = options.get("walls")
    c = contacts if isinstance(contacts, (str, os.PathLike)) else path
    return {"path": c, "walls_path": walls if isinstance(walls, (str, os.PathLike)) else c}


def _love_weber_bound(branch, force) -> float:
    """``sum_c max|l_c| max|f_c|``: a bound on every entry of ``sum_c l_c (x) f_c``, whatever the order of the sum."""
    if branch is None or force is None or not len(force):
        return 0.0
    with np.errstate(over="ignore", invalid="ignore"):
        return float(np.sum(np.max(np.abs(branch), axis=1) * np.max(np.abs(force), axis=1)))


def check_force_range(frame: Frame, path, *, walls_path=None, frame_index: int | None = None) -> Frame:
    """The reading rule on force magnitudes: refuse a frame whose stress would overflow.

    With ``S = sum_c max|l_c| max|f_c|`` over the particle contacts (largest
    branch and force components of each contact), a bound on every entry of
    ``sum_c l_c (x) f_c`` in any order of summation, a frame is refused when
    ``S`` or ``S / V`` (``V`` its control volume, when known) exceeds
    :data:`MAX_LOVE_WEBER_SUM` (1e300), or when the wall forces sum, in the
    same bound, ``sum_w max|f_w|`` (and ``sum_w max|b_w| max|f_w|`` where
    the wall contacts have branch vectors), beyond it.  Below the bound the
    Love-Weber stress (with or without the wall contacts) is finite and, up
    to round-off, independent of the order of the sum; above it, it would
    be infinite or depend on that order.  :func:`read` and
    :func:`iter_frames` apply it to every frame they return.

    Parameters
    ----------
    frame : Frame
    path : path-like
        The file that holds the contact forces (named by the error).
    walls_path : path-like, optional
        The file that holds the wall forces (default ``path``).
    frame_index : int, optional
        The frame's index in a multi-frame file (named by the error).

    Returns
    -------
    Frame
        ``frame`` itself.

    Raises
    ------
    FormatError
        Naming the file (and the frame of a multi-frame file): the bound
        exceeded, with the contact of the largest term.
    """
    cs = frame.contacts
    where = "" if frame_index is None else f"frame {frame_index}: "

    def refuse(what: str, terms, path=path) -> None:
        with np.errstate(invalid="ignore"):
            k = int(np.nanargmax(np.where(np.isnan(terms), np.inf, terms))) if len(terms) else 0
        raise FormatError(
            f"{where}{what} exceeds {MAX_LOVE_WEBER_SUM:g} (largest term: contact {k} of the frame): the "
            "forces or branch vectors are too large for a finite stress",
            path=os.fspath(path),
            expected=f"sum over contacts of max|l| max|f| (and it over the volume) at most {MAX_LOVE_WEBER_SUM:g}",
        )

    force = getattr(cs, "force", None)
    if force is not None and len(force):
        with np.errstate(over="ignore", invalid="ignore"):
            terms = np.max(np.abs(cs.branch), axis=1) * np.max(np.abs(force), axis=1)
        s = _love_weber_bound(cs.branch, force)
        vol = cs.volume
        with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
            over_v = s / vol if vol else 0.0
        if not (s <= MAX_LOVE_WEBER_SUM and over_v <= MAX_LOVE_WEBER_SUM):
            refuse(
                "the Love-Weber sum of max|l| max|f| over the contacts" + (" (or it over the volume)" if vol else ""),
                terms,
            )
    wc = frame.wall_contacts
    if wc is not None and len(wc.force):
        with np.errstate(over="ignore", invalid="ignore"):
            fw = np.max(np.abs(wc.force), axis=1)
            s = float(np.sum(fw))
            sb = _love_weber_bound(wc.branch, wc.force)
        if not (s <= MAX_LOVE_WEBER_SUM and sb <= MAX_LOVE_WEBER_SUM):
            refuse("the sum of the wall forces' max|f| (or of max|b| max|f|)", fw, walls_path or path)
    return frame
