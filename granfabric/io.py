"""The neutral contact table (CSV) and the format table behind :func:`read`.

Neutral CSV (``granfabric-contacts`` format, version 1)::

    # granfabric-contacts 1
    # dim: 2
    # volume: 4.0
    id1,id2,lx,ly,nx,ny,fx,fy
    1,2,1.0,0.0,1.0,0.0,3.0,1.0

Leading lines starting with ``#`` hold ``key: value`` metadata (``dim``,
``volume``, ``units``, ``source`` and any other key, kept in the metadata).
Columns follow DESIGN.md: ``id1 id2 lx ly [lz] nx ny [nz] fx fy [fz]``,
optionally ``cx cy [cz]`` (contact point), or ``fn`` instead of the force
components when only normal forces are known.  Values are written with
``repr`` precision (17 significant digits), so a round trip is exact.
"""

from __future__ import annotations

import importlib
import io as _io
import os
from collections.abc import Iterator

import numpy as np

from ._pandas import EXACT_FLOATS
from .contacts import ContactSet, Frame
from .errors import ContactDataError, FormatError

__all__ = ["FORMATS", "detect_format", "iter_frames", "read", "read_contacts_csv", "write_contacts_csv"]

MAGIC = "# granfabric-contacts"


def _read_header(path) -> tuple[dict, int]:
    meta: dict = {}
    n = 0
    with open(path, encoding="utf-8", errors="strict") as fh:
        for line in fh:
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
    return meta, n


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
        the file's line number), contradictory metadata.
    """
    import pandas as pd

    path = os.fspath(path)
    try:
        meta, nhead = _read_header(path)
    except UnicodeDecodeError as exc:
        raise FormatError(f"not a text file ({exc.reason})", path=path) from None
    except OSError as exc:
        raise FormatError(f"cannot read: {exc.strerror}", path=path) from None
    file_dim = meta.get("dim")
    if file_dim is not None:
        try:
            file_dim = int(file_dim)
        except ValueError:
            raise FormatError(f"dim must be 2 or 3, got {file_dim!r}", path=path, line=None) from None
        if dim is not None and dim != file_dim:
            raise FormatError(f"dim={dim} given but the file says dim: {file_dim}", path=path)
        dim = file_dim
    file_vol = meta.get("volume")
    if file_vol is not None:
        try:
            file_vol = float(file_vol)
        except ValueError:
            raise FormatError(f"volume must be a number, got {file_vol!r}", path=path) from None
        if volume is not None and not np.isclose(volume, file_vol, rtol=1e-12, atol=0):
            raise FormatError(f"volume={volume:g} given but the file says volume: {file_vol:g}", path=path)
        volume = file_vol
    try:
        df = pd.read_csv(path, skiprows=nhead, skipinitialspace=True, **EXACT_FLOATS)
    except pd.errors.EmptyDataError:
        raise FormatError(
            "no header line with column names", path=path, line=nhead + 1, expected="id1,id2,lx,ly,..."
        ) from None
    except (pd.errors.ParserError, UnicodeDecodeError) as exc:
        raise FormatError(f"cannot parse as CSV ({str(exc).strip()})", path=path) from None
    first_data_line = nhead + 2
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
        raise FormatError(str(exc), path=path, line=line, column=exc.field) from None
    if step is not None and str(step) != meta.get("step", str(step)):
        raise FormatError(f"step={step} given but the file holds step {meta['step']}", path=path)
    meta.setdefault("source", "granfabric-contacts csv")
    meta["path"] = path
    return Frame(cs, metadata=meta)


def write_contacts_csv(contacts: ContactSet, path, *, metadata: dict | None = None) -> None:
    """Write a contact set as a neutral CSV table (exact round trip)."""
    df = contacts.to_dataframe()
    lines = [f"{MAGIC} 1", f"# dim: {contacts.dim}"]
    if contacts.volume is not None:
        lines.append(f"# volume: {contacts.volume!r}")
    for k, v in (metadata or {}).items():
        if k in ("dim", "volume", "format_version", "path"):
            continue
        lines.append(f"# {k}: {v}")
    buf = _io.StringIO()
    df.to_csv(buf, index=False, float_format="%.17g", lineterminator="\n")
    with open(path, "w", encoding="utf-8", newline="") as fh:
        fh.write("\n".join(lines) + "\n" + buf.getvalue())


# ---------------------------------------------------------------- format table
#: Format name -> (module, reader function, iterator function or None, description).
#: Modules are imported lazily; adapters register their formats here.
FORMATS: dict[str, tuple[str, str, str | None, str]] = {
    "csv": ("granfabric.io", "read_contacts_csv", None, "granfabric neutral contact table"),
    "lammps-dump": (
        "granfabric.adapters.lammps",
        "read_frame",
        "iter_frames",
        "LAMMPS text dump: dump custom atoms (+ contacts= dump local)",
    ),
    "liggghts-dump": (
        "granfabric.adapters.liggghts",
        "read_frame",
        "iter_frames",
        "LIGGGHTS text dumps: atoms + contacts= pair/gran/local (+ walls= wall/gran/local)",
    ),
    "yade": (
        "granfabric.adapters.yade",
        "read",
        None,
        "any YADE file below, told apart by its content (the name detection gives)",
    ),
    "yade-interactions": (
        "granfabric.adapters.yade",
        "read_frame",
        None,
        "YADE interaction table of adapters/yade_export.py (+ bodies= its bodies table)",
    ),
    "yade-text": (
        "granfabric.adapters.yade",
        "read_text",
        None,
        "YADE yade.export.text / textExt sphere file (particles only)",
    ),
    "yade-vtk": (
        "granfabric.adapters.yade",
        "read_vtk",
        None,
        "YADE VTKExporter legacy VTK: spheres, interactions (spheres=, cell=), periodic cell",
    ),
    "yade-vtu": (
        "granfabric.adapters.yade",
        "read_vtu",
        None,
        "YADE VTKRecorder XML .vtu spheres (needs granfabric[vtk]: meshio)",
    ),
    "nscd": (
        "granfabric.nscd.frames",
        "read_frame",
        "read_frames",
        "frames of granfabric's NSCD solver (run directory of frame_*.npz)",
    ),
}


def detect_format(path) -> str:
    """Guess a file's format: by magic first line, then by extension.

    Raises
    ------
    FormatError
        When nothing matches; the message lists the known formats.
    """
    path = os.fspath(path)
    if os.path.isdir(path):
        head = b""
    else:
        try:
            with open(path, "rb") as fh:
                head = fh.read(256)
        except OSError as exc:
            raise FormatError(f"cannot read: {exc.strerror}", path=path) from None
    if head.startswith(MAGIC.encode()):
        return "csv"
    for name, (module, *_rest) in FORMATS.items():
        if module == "granfabric.io":
            continue
        mod = importlib.import_module(module)
        sniff = getattr(mod, "sniff", None)
        if sniff is not None and sniff(path, head):
            return name
    if path.lower().endswith(".csv"):
        return "csv"
    raise FormatError(
        "cannot tell the format from the content or the name; pass format= one of " + ", ".join(sorted(FORMATS)),
        path=path,
    )


def _reader(fmt: str, which: int):
    if fmt not in FORMATS:
        raise FormatError(f"unknown format {fmt!r}; known formats: {', '.join(sorted(FORMATS))}")
    entry = FORMATS[fmt]
    name = entry[which]
    if name is None:
        return None
    return getattr(importlib.import_module(entry[0]), name)


def read(path, format: str | None = None, **options) -> Frame:
    """Read one frame from a file in any known format.

    Parameters
    ----------
    path : str or path-like
    format : str, optional
        A key of :data:`FORMATS`; detected from the content and name if omitted.
    **options
        Passed to the format's reader (e.g. ``dim``, ``volume``, column
        mappings).
    """
    fmt = format or detect_format(path)
    reader = _reader(fmt, 1)
    try:
        return reader(path, **options)
    except TypeError as exc:
        if "unexpected keyword" in str(exc):
            raise FormatError(
                f"the {fmt!r} reader does not take {str(exc).split('argument')[-1].strip()}", path=os.fspath(path)
            ) from None
        raise


def iter_frames(path, format: str | None = None, **options) -> Iterator[Frame]:
    """Iterate lazily over the frames of a (multi-frame) file."""
    fmt = format or detect_format(path)
    it = _reader(fmt, 2)
    if it is None:
        yield read(path, fmt, **options)
        return
    yield from it(path, **options)
