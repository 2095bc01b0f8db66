"""LAMMPS text dumps: ``dump custom`` atoms and ``dump local`` contacts.

What is read
------------
* **Atom dumps** (``dump custom``; one or many frames; plain or
  compressed): ``id`` and positions as ``x y z`` (wrapped), ``xu yu zu``
  (unwrapped), ``xs ys zs`` / ``xsu ysu zsu`` (scaled), with image flags
  ``ix iy iz`` when present; ``radius`` or ``diameter``, ``mass``, ``vx vy
  vz``, ``omegax omegay omegaz``.  Orthogonal and triclinic boxes (``ITEM:
  BOX BOUNDS xy xz yz``, e.g. sheared by ``fix deform xy``) with their
  periodicity flags.
* **Contact dumps** (``dump local`` of ``compute pair/local`` and
  ``compute property/local patom1 patom2``): columns have generic names
  (``c_pl[2]``), so the caller says what each one means with a mapping
  (:data:`GRANULAR_PAIR_LOCAL` is the one for the recipe in the README), or
  passes the input script (or log) that wrote the dump, ``columns_from=``,
  and the mapping is derived from its ``compute`` and ``dump local`` lines
  (:func:`column_map_from_script`).

Conventions, verified on the fixtures in ``reference_data/lammps`` (LAMMPS
29 Sep 2021, Debian): for granular pair styles ``compute pair/local fx fy
fz`` is the *normal* part of the force on atom ``patom1`` due to ``patom2``
and ``p1 p2 p3`` its tangential part, so the force exerted by particle 1 on
particle 2 is ``f = -(normal + tangential)``.  Branch vectors are rebuilt
from the atom positions with the minimum image of the (triclinic) cell;
normals are ``l/|l|`` (disks and spheres).  The resulting Love-Weber stress
equals ``compute pressure NULL virial`` with the branch index first
(``P_ab = (1/V) sum l_a f_b``, compression positive, kinetic part excluded)
to 3e-15 relative on full-precision dumps.

Why not ASE's ``lammps-dump-text`` reader: measured on the fixtures (ASE
3.22-3.30), it keeps only positions, momenta and types: it drops ``id`` (so
contacts cannot be paired with atoms), ``radius``, ``mass`` and ``omega``,
sorts the atoms by id, converts velocities from ``metal`` units and wraps
positions; and it parses 6-9x slower than this reader
(``benchmarks/bench_io.py``).  It fits none of granfabric's uses, so the
native parser is the only path.

Parsing: this module reads the dump's grammar (``ITEM:`` headers, box
bounds, column names) and leaves the rows of numbers to
:mod:`granfabric.adapters._table`: large frames are converted by a compiled
(numba) parser straight out of one reused read buffer, in threads, into one
array per frame, so memory holds the caller's frame and the one being read,
not their text.  Values are correctly rounded (what Python's ``float()``
gives, tested bit for bit).  Small frames, rows the compiled parser does not
take (``inf``, other separators) and installations without numba go through
pandas' C parser, and a failed parse is named by line and column by a slow
path.  numba is imported only when a frame takes the compiled parser.
:data:`NUMBA_MIN_VALUES` and :data:`PARSE_THREADS` set when and how.

What is refused (:class:`~granfabric.errors.FormatError` naming the file
and line): counts and timesteps that are not ASCII digits (``+5``, ``-0``,
``1_000``), header lines other than LAMMPS writes them, non-ASCII bytes in a
header, box headers other than ``[xy xz yz]`` and three flags of
:data:`BOUNDARY_FLAGS`, box bounds that are not finite decimal numbers or
give an edge of zero or negative length, rows beyond the header's count (by
:func:`read_frame` as by :func:`iter_frames`: the line after a frame's rows
is read before the frame is yielded) or fewer, lines longer than
``MAX_LINE_BYTES`` (1 MiB, :mod:`granfabric.adapters._text`), repeated atom
ids and contacts, a contact dump whose box or timestep is not the atom
dump's, and atoms outside the box (along a non-periodic axis, or any axis
for wrapped positions) by more than
:data:`~granfabric.adapters._dump.BOX_TOLERANCE` of its edge plus the
largest diameter.  No array is sized from a header count before the file
shows it can hold the rows.  A compressed stream cut inside a frame yields
the complete frames before it, then raises naming the frame's timestep.

2D: LAMMPS writes z columns in 2D too.  With ``dim=None`` a frame whose z
coordinates are all equal (and whose contact forces have no z component)
is read as 2D, and the control volume is the cell's area; pass ``dim=3``
to keep a flat 3D layer three-dimensional.
"""

from __future__ import annotations

import dataclasses
import os
import re
from collections.abc import Generator, Mapping
from contextlib import closing
from typing import Any

import numpy as np

from granfabric.contacts import Cell, ContactSet, Frame, Particles
from granfabric.errors import ContactDataError, FormatError, OptionError

from . import _dump, _lammps_input
from ._dump import (
    atom_particles,
    cell_of_dim,
    check_inside,
    check_same_box,
    check_touching,
    check_unique_pairs,
    detect_dim,
    integer_ids,
    sphere_contacts,
)
from ._lammps_input import column_map_from_script, local_dump_columns
from ._table import Lines, TableReader, thread_count
from ._text import open_binary, strict_float, strict_int, unpack_head

# constants of the private modules, documented here (Sphinx reads a constant's doc comment where it is assigned)

#: Integers above this (2**53) cannot all be represented in the float64 the parser reads: larger ids are refused.
MAX_ID = _dump.MAX_ID

#: The two atoms of a contact touch when ``|l| <= (r1 + r2) (1 + TOUCH_TOLERANCE) + ROUNDING_TOLERANCE B``,
#: ``B`` the largest absolute coordinate of the box's corners (``compute pair/local ... cutoff radius`` lists only
#: pairs with ``|l| < r1 + r2``); a contact between atoms farther apart is a FormatError.  LIGGGHTS too.
TOUCH_TOLERANCE = _dump.TOUCH_TOLERANCE

#: The round-off allowance of the touching rule (:data:`TOUCH_TOLERANCE`), a fraction of the box's largest
#: coordinate: coordinates printed with 6 significant digits are off by at most 5e-6 of their magnitude.
ROUNDING_TOLERANCE = _dump.ROUNDING_TOLERANCE

#: Pair styles whose ``compute pair/local`` ``fx fy fz`` is the normal part of the force and ``p1 p2 p3`` the
#: tangential part (accelerator suffixes such as ``/omp`` and ``/kk`` are stripped first).
GRANULAR_STYLES = _lammps_input.GRANULAR_STYLES

__all__ = [
    "BOUNDARY_FLAGS",
    "GRANULAR_PAIR_LOCAL",
    "GRANULAR_STYLES",
    "MAPPING_TOLERANCE",
    "MAX_ID",
    "NUMBA_MIN_VALUES",
    "PARSE_THREADS",
    "ROUNDING_TOLERANCE",
    "TOUCH_TOLERANCE",
    "DumpBlock",
    "box_flags",
    "box_matrix",
    "check_mapped_columns",
    "column_map_from_script",
    "iter_dump",
    "iter_frames",
    "read_frame",
    "sniff",
]

#: Column mapping of the contact recipe in the README:
#:   compute pl all pair/local dist fx fy fz p1 p2 p3 p4 cutoff radius
#:   compute pp all property/local patom1 patom2 cutoff radius
#:   dump    c  all local N contacts.dump index c_pp[1] c_pp[2] c_pl[1] c_pl[2] ... c_pl[8]
GRANULAR_PAIR_LOCAL: dict = {
    "id1": "c_pp[1]",
    "id2": "c_pp[2]",
    "force_normal": ("c_pl[2]", "c_pl[3]", "c_pl[4]"),
    "force_tangential": ("c_pl[5]", "c_pl[6]", "c_pl[7]"),
    "force_on": "id1",
}

_MAPPING_KEYS = {
    "id1",
    "id2",
    "force",
    "force_normal",
    "force_tangential",
    "force_on",
    "contact_point",
    "normal_force",
}

#: The hint of a column map that does not fit (the command line words it as ``--map KEY=COLUMN``).
MAP_HINT = (
    "pass the column mapping of its compute keywords (id1=, id2=, force_normal=, ...), or the input script "
    "that wrote the dump as columns_from="
)

#: Largest sine of the angle between the mapped ``force_normal`` columns and the branch vector, and
#: largest relative difference between ``|f.n|`` and a mapped ``normal_force`` column.  Round-off of
#: 6-digit dumps stays below 1e-3 for branch vectors longer than 1e-3 of the box edge; a column
#: shifted by one (``dist force fx fy fz ...`` read with the recipe's map) gives angles of order 1.
MAPPING_TOLERANCE = 0.02

#: What a contact between atoms that do not touch may mean (the end of the error's message).
NOT_TOUCHING_HINT = (
    "compute pair/local without 'cutoff radius' also lists neighbours that do not touch "
    "(add 'cutoff radius', as the README recipe does), or the id columns are misread"
)


@dataclasses.dataclass(frozen=True)
class DumpBlock:
    """One frame of a LAMMPS text dump, parsed but not interpreted.

    Attributes
    ----------
    path : str
    step : int
    kind : {"ATOMS", "ENTRIES"}
    box_header : str
        The words after ``ITEM: BOX BOUNDS``.
    bounds : ndarray (3, 2) or (3, 3)
        The three box lines as written (with tilt factors for triclinic boxes).
    columns : list of str
    data : pandas.DataFrame
        float64 columns (integer-valued columns are converted by the users).
    first_line : int
        1-based line number of the first data row.
    time : float or None
        From ``ITEM: TIME`` when present.
    units : str or None
        From ``ITEM: UNITS`` when present.
    step_line : int or None
        1-based line number of the timestep.
    box_line : int or None
        1-based line number of the first of the three box lines.
    """

    path: str
    step: int
    kind: str
    box_header: str
    bounds: np.ndarray
    columns: list
    data: Any
    first_line: int
    time: float | None = None
    units: str | None = None
    step_line: int | None = None
    box_line: int | None = None

    def cell(self) -> Cell:
        """The simulation cell (triclinic bounding box undone).

        Raises
        ------
        FormatError
            Periodicity flags other than three of those LAMMPS writes, a
            box edge of zero or negative length (naming its line).
        """
        periodic = box_flags(self.box_header, self.path, None if self.box_line is None else self.box_line - 1)
        origin, m = box_matrix(self.bounds, self.path, self.box_line)
        try:
            return Cell(m, origin=origin, periodic=periodic)
        except ContactDataError as exc:
            raise FormatError(str(exc), path=self.path, line=self.box_line) from None

    def column(self, name: str) -> np.ndarray:
        """Column ``name`` as a float64 array.

        Raises
        ------
        FormatError
            The dump has no such column (the message lists those it has).
        """
        if name not in self.data.columns:
            raise FormatError(
                f"no column {name!r} in this dump; it has {' '.join(self.columns)}",
                path=self.path,
                line=self.first_line - 1,
            )
        return self.data[name].to_numpy()


#: The periodicity flags of a box dimension that LAMMPS writes (``Domain::boundary_string``): ``pp``
#: (periodic) or two of ``f`` (fixed), ``s`` (shrink-wrapped), ``m`` (shrink-wrapped with a minimum),
#: for the lower and the upper side.
BOUNDARY_FLAGS = ("pp", *(a + b for a in "fsm" for b in "fsm"))


def box_flags(box_header: str, path=None, line=None) -> tuple:
    """Periodicity per axis from the words after ``ITEM: BOX BOUNDS``.

    The header is ``[xy xz yz] f1 f2 f3`` with exactly three flags of
    :data:`BOUNDARY_FLAGS`.

    Raises
    ------
    FormatError
        Anything else (naming the header's line).
    """
    words = box_header.split()
    tilt = words[:3] == ["xy", "xz", "yz"]
    flags = words[3:] if tilt else words
    if len(flags) != 3 or any(f not in BOUNDARY_FLAGS for f in flags):
        raise FormatError(
            f"box header {box_header!r} is not [xy xz yz] and three boundary flags",
            path=path,
            line=line,
            expected="e.g. 'pp pp pp' or 'xy xz yz pp pp ff': each flag pp, or two of f, s, m",
        )
    return tuple(f == "pp" for f in flags)


def box_matrix(bounds: np.ndarray, path=None, line=None) -> tuple:
    """The origin and the cell matrix (rows a, b, c) of the three box lines of a dump header.

    Orthogonal: ``lo hi`` per axis.  Triclinic: ``xlo_bound xhi_bound xy``,
    ``ylo_bound yhi_bound xz``, ``zlo zhi yz`` (the bounding box, undone
    with the tilt factors as LAMMPS documents it).

    Raises
    ------
    FormatError
        A non-finite bound, or an edge of zero or negative length (``hi <=
        lo``, naming its line: ``line`` is the first box line).
    """
    b = np.asarray(bounds, dtype=np.float64)
    if not np.isfinite(b).all():
        r = int(np.flatnonzero(~np.isfinite(b).all(axis=1))[0])
        raise FormatError("non-finite box bound", path=path, line=None if line is None else line + r)
    if b.shape[1] == 3:
        (xlob, xhib, xy), (ylob, yhib, xz), (zlo, zhi, yz) = b
        xlo = xlob - min(0.0, xy, xz, xy + xz)
        xhi = xhib - max(0.0, xy, xz, xy + xz)
        ylo = ylob - min(0.0, yz)
        yhi = yhib - max(0.0, yz)
    else:
        (xlo, xhi), (ylo, yhi), (zlo, zhi) = b[:, :2]
        xy = xz = yz = 0.0
    for r, (axis, lo, hi) in enumerate((("x", xlo, xhi), ("y", ylo, yhi), ("z", zlo, zhi))):
        if not hi - lo > 0:
            raise FormatError(
                f"box edge along {axis} has length {hi - lo:g} (lo {float(lo)!r}, hi {float(hi)!r}"
                + (", after the tilt factors" if b.shape[1] == 3 else "")
                + ")",
                path=path,
                line=None if line is None else line + r,
                expected="hi > lo",
            )
    m = np.array([[xhi - xlo, 0.0, 0.0], [xy, yhi - ylo, 0.0], [xz, yz, zhi - zlo]])
    return np.array([xlo, ylo, zlo]), m


def sniff(path: str, head: bytes) -> bool:
    """True if the file looks like a LAMMPS (or LIGGGHTS) text dump.

    Parameters
    ----------
    path : str
        The file (unused: the content decides).
    head : bytes
        The file's first bytes, plain or compressed (gzip, xz).

    Returns
    -------
    bool
        Whether the (decompressed) head starts with ``ITEM: TIMESTEP``,
        ``ITEM: UNITS`` or ``ITEM: TIME``.
    """
    return unpack_head(head).lstrip().startswith((b"ITEM: TIMESTEP", b"ITEM: UNITS", b"ITEM: TIME"))


# ------------------------------------------------------------------ reading
#: Frames with fewer values than this are parsed by pandas (no compilation delay);
#: larger ones by the compiled parser when numba is installed.
NUMBA_MIN_VALUES = 1_000_000
#: Threads for parsing one large frame (None: the CPUs this process may use, at most 8).
PARSE_THREADS: int | None = None


def iter_dump(path) -> Generator[DumpBlock, None, None]:
    """Iterate lazily over the frames of a LAMMPS text dump (atoms or local).

    Parameters
    ----------
    path : str or path-like
        The dump, plain or compressed (gzip, bz2, xz: told by its first bytes).

    Yields
    ------
    DumpBlock
        One per frame; memory holds one frame at a time.

    Raises
    ------
    FormatError
        Naming the line: a malformed header, a truncated frame, a row with
        the wrong number of values, a non-numeric or non-finite value, more
        rows than the header counts, or corrupt compressed data.  A
        compressed stream cut inside a frame yields every complete frame
        before it, then raises naming the frame's timestep; corrupt data
        (a failed CRC check included) raises before the frame it ends.
    """
    return _iter_dump(path)


def _ascii(line: bytes, path, lineno: int) -> str:
    """A header line as text: ASCII only (LAMMPS writes nothing else there)."""
    try:
        return line.decode("ascii")
    except UnicodeDecodeError as exc:
        raise FormatError(
            f"non-ASCII byte {line[exc.start : exc.start + 1]!r} in a header line", path=path, line=lineno, column=None
        ) from None


def _item(line: bytes) -> bytes:
    """A header line without its line end (LAMMPS writes ``ITEM: TIMESTEP`` etc. alone on their lines)."""
    return line.rstrip(b"\r\n")


def _box_numbers(line: bytes, path, lineno: int) -> list:
    return [strict_float(w, path, lineno) for w in line.split()]


def _iter_dump(path, keep=None) -> Generator[DumpBlock, None, None]:
    """:func:`iter_dump`; with ``keep`` (column names), the blocks' data may hold only those columns.

    Every column of the file is still parsed and checked.  After a frame's
    rows the next line that is not blank must be an ``ITEM:`` line or the
    end of the file, so that a count smaller than the rows is refused
    before the frame is yielded (by :func:`read_frame` as by
    :func:`iter_frames`).
    """
    path = os.fspath(path)
    fh = open_binary(path)
    rd = Lines(path, fh)
    table = TableReader(rd, threads=thread_count(PARSE_THREADS), compiled_min=NUMBA_MIN_VALUES)
    try:
        line = rd.next()
        prev = None
        while True:
            if line is None:
                return
            if not line.strip():
                line = rd.next()
                continue
            rd.where = f" after the frame at timestep {prev}" if prev is not None else " in the first frame header"
            units = time = None
            while _item(line) in (b"ITEM: UNITS", b"ITEM: TIME"):
                if _item(line) == b"ITEM: UNITS":
                    units = rd.value(lambda b: _ascii(b, path, rd.lineno).strip(), "units")
                else:
                    time = rd.value(lambda b: strict_float(b, path, rd.lineno), "time")
                line = rd.next()
                if line is None:
                    raise FormatError("file ends inside a frame header", path=path, line=rd.lineno + 1)
            if _item(line) != b"ITEM: TIMESTEP":
                raise FormatError(
                    f"unexpected line {line[:60].decode(errors='replace').strip()!r}",
                    path=path,
                    line=rd.lineno,
                    expected="ITEM: TIMESTEP",
                )
            step = rd.value(lambda b: strict_int(b, path, rd.lineno, "timestep"), "timestep")
            step_line = rd.lineno
            rd.where = f" in the frame at timestep {step}"
            hdr = _item(rd.expect(b"ITEM: NUMBER OF ", "ITEM: NUMBER OF ATOMS or ENTRIES"))
            if hdr not in (b"ITEM: NUMBER OF ATOMS", b"ITEM: NUMBER OF ENTRIES"):
                raise FormatError(
                    f"unexpected line {hdr[:60].decode(errors='replace')!r}",
                    path=path,
                    line=rd.lineno,
                    expected="ITEM: NUMBER OF ATOMS or ITEM: NUMBER OF ENTRIES",
                )
            n = rd.value(lambda b: strict_int(b, path, rd.lineno, "number of rows"), "number of rows")
            count_line = rd.lineno
            box = rd.expect(b"ITEM: BOX BOUNDS", "ITEM: BOX BOUNDS")
            box_header = _ascii(box, path, rd.lineno).split("BOUNDS", 1)[1].strip()
            box_flags(box_header, path, rd.lineno)
            ncol = 3 if box_header.split()[:1] == ["xy"] else 2
            box_line = rd.lineno + 1
            rows = []
            for _ in range(3):
                vals = rd.value(lambda b: _box_numbers(b, path, rd.lineno), "box bounds")
                if len(vals) != ncol:
                    raise FormatError(
                        f"box line has {len(vals)} numbers",
                        path=path,
                        line=rd.lineno,
                        expected=f"{ncol} numbers for BOX BOUNDS {box_header}",
                    )
                rows.append(vals)
            bounds = np.array(rows)
            box_matrix(bounds, path, box_line)
            item_line = rd.expect(b"ITEM: ", "ITEM: ATOMS ... or ITEM: ENTRIES ...")
            item = _ascii(item_line, path, rd.lineno).split()
            want = "ATOMS" if hdr.endswith(b"ATOMS") else "ENTRIES"
            kind = item[1] if len(item) > 1 else ""
            if kind != want:
                raise FormatError(f"ITEM: {kind} after NUMBER OF {want}", path=path, line=rd.lineno)
            columns = item[2:]
            if not columns:
                raise FormatError(f"ITEM: {kind} without column names", path=path, line=rd.lineno)
            if len(set(columns)) != len(columns):
                raise FormatError("repeated column names", path=path, line=rd.lineno, expected=" ".join(columns))
            first = rd.lineno + 1
            data, got = table.read(n, columns, keep)
            if data is None:
                raise FormatError(
                    f"frame at timestep {step} is truncated: {got} of {n} rows", path=path, line=rd.lineno + 1
                )
            # what follows the rows: blank lines, then the next frame's ITEM: line or the end
            # (a compressed stream cut there is raised after this complete frame is yielded;
            # corrupt data, such as a failed CRC check, before it)
            rd.where = f" after the frame at timestep {step}"
            pending = None
            try:
                line = rd.next()
                while line is not None and not line.strip():
                    line = rd.next()
            except FormatError as exc:
                if not isinstance(rd.error, EOFError):
                    raise
                pending, line = exc, None
            if line is not None and not line.startswith(b"ITEM:"):
                raise FormatError(
                    f"more rows than the {n} of the header (line {count_line}) in the frame at timestep {step}",
                    path=path,
                    line=rd.lineno,
                    expected="ITEM: TIMESTEP or the end of the file",
                )
            block = DumpBlock(
                path, step, kind, box_header, bounds, columns, data, first, time, units, step_line, box_line
            )
            del data
            prev = step
            yield block
            del block  # the caller's reference is the only one while the next frame is read
            if pending is not None:
                raise pending
    finally:
        table.close()
        fh.close()


# ------------------------------------------------------------ interpretation
def _mapped(block: DumpBlock, mapping: Mapping, key: str):
    names = mapping[key]
    if isinstance(names, str):
        return block.column(names)
    return np.column_stack([block.column(c) for c in names])


def _force(block: DumpBlock, mapping: Mapping) -> np.ndarray:
    """The force columns of the mapping (``force``, or ``force_normal`` + ``force_tangential``).

    The three columns are filled one by one (no temporary (n, 3) arrays).
    """
    keys = ["force"] if "force" in mapping else [k for k in ("force_normal", "force_tangential") if k in mapping]
    if any(isinstance(mapping[k], str) or len(mapping[k]) != 3 for k in keys):
        f = _mapped(block, mapping, keys[0])
        for k in keys[1:]:
            f += _mapped(block, mapping, k)
        return f
    cols = [[block.column(c) for c in mapping[k]] for k in keys]  # views of the block's data
    f = np.empty((len(cols[0][0]), 3))
    for j in range(3):
        f[:, j] = cols[0][j]
        for more in cols[1:]:
            f[:, j] += more[j]
    return f


def _mapped_columns(mapping: Mapping) -> set | None:
    """The column names a contact mapping refers to.

    None (all columns) for a malformed mapping: its error is raised where it was.
    """
    out = set()
    for key, v in mapping.items():
        if key != "force_on":
            if isinstance(v, str):
                out.add(v)
            elif isinstance(v, (tuple, list)) and all(isinstance(c, str) for c in v):
                out.update(v)
            else:
                return None
    return out


def _check_mapping(mapping: Mapping, path: str) -> None:
    bad = set(mapping) - _MAPPING_KEYS
    if bad:
        raise FormatError(
            f"unknown mapping key(s) {', '.join(sorted(bad))}; valid keys: {', '.join(sorted(_MAPPING_KEYS))}",
            path=path,
        )
    for k in ("id1", "id2"):
        if k not in mapping:
            raise FormatError(f"the column mapping needs {k!r} (e.g. GRANULAR_PAIR_LOCAL)", path=path)
    if "force" not in mapping and "force_normal" not in mapping:
        raise FormatError("the column mapping needs 'force' or 'force_normal' (3 columns)", path=path)
    if mapping.get("force_on", "id1") not in ("id1", "id2"):
        raise FormatError("force_on must be 'id1' (force on particle id1 due to id2) or 'id2'", path=path)


def _check_layout(block: DumpBlock, mapping: Mapping) -> None:
    """A dump whose columns are one compute's ``c_X[1..K]`` is LIGGGHTS' pair/gran/local: say so.

    LAMMPS' granular recipe needs two computes (``property/local`` for the
    ids, ``pair/local`` for the forces); ``compute pair/gran/local`` writes
    ids, positions and forces from one.  Only when a mapped column is
    missing, so a map that fits is never second-guessed; other layouts
    missing a mapped column are named with the hint of :data:`MAP_HINT`.
    """
    cols = [c for c in block.columns if c != "index"]
    wanted = _mapped_columns(mapping) or set()
    if not cols or all(c in block.columns for c in wanted):
        return
    parts = [re.fullmatch(r"c_(\w+)\[(\d+)\]", c) for c in cols]
    if (
        not all(parts)
        or len({m.group(1) for m in parts if m}) != 1
        or [int(m.group(2)) for m in parts if m] != list(range(1, len(cols) + 1))
    ):
        missing = sorted(c for c in wanted if c not in block.columns)
        raise FormatError(
            f"no column {missing[0]!r} in this dump (the column map's); it has {' '.join(block.columns)}: {MAP_HINT}",
            path=block.path,
            line=block.first_line - 1,
        )
    raise FormatError(
        f"the {len(cols)} columns {cols[0]}..{cols[-1]} are one compute's, as LIGGGHTS' compute pair/gran/local "
        "writes them (a LAMMPS dump local of the README recipe has c_pp[1] c_pp[2] and c_pl[...]): "
        "pass format='liggghts-dump' (and keywords= if not the README recipe's), or a column mapping of these "
        "columns",
        path=block.path,
        line=block.first_line - 1,
    )


def _index_table(particles: Particles):
    """A function ids -> (row indices, first unknown entry or None), as ``Particles.index_of``.

    Dense ids (the usual 1..P) use a direct lookup table instead of sorting
    the particle ids and binary-searching each contact id.
    """
    pid = particles.ids
    p = len(pid)
    if p and pid.min() >= 0 and pid.max() < 4 * p + 1024:
        top = int(pid.max())
        lut = np.full(top + 1, -1, np.intp)
        lut[pid] = np.arange(p)

        def dense(ids):
            inside = (ids >= 0) & (ids <= top)
            idx = lut[np.where(inside, ids, 0)]
            ok = inside & (idx >= 0)
            if not ok.all():
                return None, int(np.argmin(ok))
            return idx, None

        return dense

    def lookup(ids):
        try:
            return particles.index_of(ids), None
        except ContactDataError as exc:
            return None, exc.index

    return lookup


def _minimum_image(cell: Cell, dx: np.ndarray) -> np.ndarray:
    """``cell.minimum_image(dx)``, elementwise and in place on ``dx`` for a periodic orthogonal cell.

    The numbers are the same: the off-diagonal products are exact zeros.
    """
    H = cell.matrix
    if all(cell.periodic) and not np.count_nonzero(H - np.diag(np.diag(H))):
        inv = np.diag(np.linalg.inv(H))
        dx *= inv
        dx -= np.round(dx)
        dx *= np.diag(H)
        return dx
    return cell.minimum_image(dx)


def _contacts(
    block: DumpBlock, particles: Particles, cell: Cell, dim: int, mapping: Mapping, release: bool = False
) -> ContactSet:
    """The contact set of a dump local block.

    With ``release``, the block's data is dropped as soon as its columns are
    extracted (the block must then not be used again).
    """
    _check_mapping(mapping, block.path)
    _check_layout(block, mapping)
    id1, id2 = integer_ids(block, mapping["id1"]), integer_ids(block, mapping["id2"])
    n = len(id1)
    # every column is copied out before the checks, so that the block's data can go first
    f = _force(block, mapping)
    cp = _mapped(block, mapping, "contact_point")[:, :dim] if "contact_point" in mapping else None
    fn_cols = mapping.get("force_normal")
    fn = _mapped(block, mapping, "force_normal") if isinstance(fn_cols, (tuple, list)) and len(fn_cols) == 3 else None
    fn_mag = block.column(mapping["normal_force"]) if isinstance(mapping.get("normal_force"), str) else None
    if release:
        object.__setattr__(block, "data", None)
    check_unique_pairs(block, id1, id2)
    lookup = _index_table(particles)
    idx = []
    for name, ids in ((mapping["id1"], id1), (mapping["id2"], id2)):
        ix, bad = lookup(ids)
        if bad is not None:
            raise FormatError(
                f"contact names atom id {ids[bad]} that the atom dump lacks",
                path=block.path,
                line=block.first_line + bad,
                column=name,
            ) from None
        idx.append(ix)
    i1, i2 = idx
    del idx, lookup
    if mapping.get("force_on", "id1") == "id1":
        np.negative(f, out=f)  # force on 1 by 2 -> force exerted by 1 on 2
    if dim == 2:
        if n and np.abs(f[:, 2]).max() > 0:
            i = int(np.flatnonzero(f[:, 2])[0])
            raise FormatError(
                "read as 2D but contact forces have a z component; pass dim=3 if the sample is 3D, "
                f"else the column map does not fit this dump: {MAP_HINT}",
                path=block.path,
                line=block.first_line + i,
            )
        f = np.ascontiguousarray(f[:, :2])
    x = particles.position
    dx = x[i2]
    dx -= x[i1]
    pair = (i1, i2)
    del i1, i2
    branch = _minimum_image(cell, dx)
    del dx
    with np.errstate(over="ignore", invalid="ignore"):  # forces near 1e308: io.check_force_range refuses them
        check_mapped_columns(block, mapping, branch, f, fn, fn_mag)
    check_touching(block, branch, particles.radius, pair, cell, NOT_TOUCHING_HINT)
    return sphere_contacts(block, id1, id2, branch, f, cp, cell.volume, dim)


def check_mapped_columns(
    block: DumpBlock,
    mapping: Mapping,
    branch: np.ndarray,
    f: np.ndarray,
    fn: np.ndarray | None,
    fn_mag: np.ndarray | None,
) -> None:
    """Refuse a column map that does not fit the dump: a silent misread becomes a FormatError.

    ``dump local`` columns have generic names (``c_pl[2]``), so a dump laid
    out like the README recipe but written with other ``compute pair/local``
    keywords would be read with the wrong meaning.  Two checks of the
    mapped columns against the geometry, where the data allow them:

    * ``force_normal`` (three columns) parallel to the branch vector: the
      sine of their angle at most :data:`MAPPING_TOLERANCE` (rows with a
      zero normal force are skipped);
    * a scalar ``normal_force`` column equal to ``|f.n|`` of the total force,
      ``n = l/|l|``, within :data:`MAPPING_TOLERANCE` of the row's largest
      force.

    (The reader also refuses a contact whose atoms do not touch, within
    :data:`TOUCH_TOLERANCE` and :data:`ROUNDING_TOLERANCE`.)

    Parameters
    ----------
    block : DumpBlock
        The contact block (file and line of the error).
    mapping : mapping
        The column map (its names go into the message).
    branch : ndarray (n, dim)
        Branch vectors, centre 1 -> centre 2.
    f : ndarray (n, dim)
        Total force exerted by particle 1 on particle 2.
    fn : ndarray (n, 3) or None
        The mapped ``force_normal`` columns.
    fn_mag : ndarray (n,) or None
        The mapped ``normal_force`` column.

    Raises
    ------
    FormatError
        Naming the columns, the first row that disagrees (its line) and by how much.
    """
    n = len(f)
    if not n:
        return
    dim = branch.shape[1]
    ll = np.einsum("ij,ij->i", branch, branch)  # squared lengths: no square roots on the passing path
    where = {"path": block.path}

    def refuse(msg: str, bad: np.ndarray, cols: str) -> None:
        i = int(np.flatnonzero(bad)[0])
        raise FormatError(
            f"{msg} in {int(bad.sum())} of {n} contacts (columns {cols}): the column map does not fit this "
            f"dump (GRANULAR_PAIR_LOCAL is the README recipe's: pair/local dist fx fy fz p1 p2 p3 p4); {MAP_HINT}",
            line=block.first_line + i,
            **where,
        )

    tol2 = MAPPING_TOLERANCE**2
    if fn is not None:
        v = fn[:, :dim]
        vv = np.einsum("ij,ij->i", v, v)
        vl = np.einsum("ij,ij->i", v, branch)
        # sin^2 > tol^2  <=>  (v.l)^2 < (1 - tol^2) |v|^2 |l|^2; zero forces and coincident atoms pass here
        bad = vl * vl < (1.0 - tol2) * (vv * ll)
        if bad.any():
            live = (vv > 0) & (ll > 0)
            sin2 = 1.0 - vl[live] ** 2 / (vv[live] * ll[live])
            refuse(
                f"the normal force is not parallel to the branch vector (sin of the angle up to "
                f"{float(np.sqrt(max(float(sin2.max()), 0.0))):.3g}, tolerance {MAPPING_TOLERANCE})",
                bad,
                "force_normal=" + ",".join(mapping["force_normal"]),
            )
    if fn_mag is not None:
        ok_l = ll > 0
        lb = np.sqrt(ll)
        fdotn = np.abs(np.einsum("ij,ij->i", f, branch)) / np.where(ok_l, lb, 1.0)
        scale = np.maximum(np.sqrt(np.einsum("ij,ij->i", f, f)), np.abs(fn_mag))
        bad = ok_l & (np.abs(fdotn - np.abs(fn_mag)) > MAPPING_TOLERANCE * scale)
        if bad.any():
            refuse(
                "|f.n| of the mapped force differs from the normal_force column",
                bad,
                f"normal_force={mapping['normal_force']} against the force columns",
            )


def _frame(atoms: DumpBlock, contacts, dim, mapping, release: bool = False) -> Frame:
    """The frame of an atom block and its contact block.

    With ``release`` (blocks private to the caller), each block's data is
    dropped as soon as it has been converted.  ``contacts`` may be a function returning the contact block: it is then
    read once the particles are built (and, with ``release``, the atom
    block's data dropped), so that both blocks are never held at once.
    """
    if atoms.kind != "ATOMS":
        raise FormatError(
            "this is a dump local (ENTRIES); pass the atom dump first and this one as contacts=",
            path=atoms.path,
            line=atoms.first_line - 1,
        )
    cell3 = atoms.cell()
    d = detect_dim(atoms, cell3, dim)
    cell = cell_of_dim(cell3, d)
    particles = atom_particles(atoms, cell3, d)
    check_inside(atoms, cell3)
    if release:
        object.__setattr__(atoms, "data", None)
    meta: dict[str, Any] = {
        "source": "LAMMPS dump",
        "path": atoms.path,
        "dim_rule": "given" if dim else ("z constant" if d == 2 else "3D"),
    }
    if atoms.units:
        meta["units"] = atoms.units
    if callable(contacts):
        contacts = contacts()
    if contacts is None:
        cs = ContactSet.empty(d, volume=cell.volume)
        meta["contacts"] = "none (no contact dump given)"
    else:
        if contacts.kind != "ENTRIES":
            raise FormatError(
                "contacts= must be a dump local file (ITEM: ENTRIES)", path=contacts.path, line=contacts.first_line - 1
            )
        if contacts.step != atoms.step:
            raise FormatError(
                f"timestep {contacts.step} of the contact dump does not match timestep {atoms.step} "
                f"of the atom dump {atoms.path} (line {atoms.step_line})",
                path=contacts.path,
                line=contacts.step_line,
            )
        check_same_box(atoms, contacts)
        cs = _contacts(contacts, particles, cell, d, mapping or GRANULAR_PAIR_LOCAL, release=release)
        meta["contacts_path"] = contacts.path
        meta["mapping"] = dict(mapping or GRANULAR_PAIR_LOCAL)
    return Frame(
        cs,
        particles=particles,
        cell=cell,
        step=atoms.step,
        time=atoms.time,
        metadata=meta,
        contacts_known=contacts is not None,
    )


def _no_frames():
    yield from ()


def iter_frames(
    path,
    contacts=None,
    *,
    dim: int | None = None,
    mapping: Mapping | None = None,
    columns_from=None,
    **mapping_kw,
) -> Generator[Frame, None, None]:
    """Iterate over the frames of an atom dump, paired by timestep with a contact dump.

    Parameters
    ----------
    path : path-like
        ``dump custom`` atom file (one or many frames, gzipped or not).
    contacts : path-like, optional
        ``dump local`` contact file written at the same timesteps.
    dim : {2, 3}, optional
        Default: 2 when all z coordinates are equal, else 3.
    mapping : mapping, optional
        What the contact columns mean: ``id1``, ``id2`` (column names);
        ``force`` or ``force_normal`` [+ ``force_tangential``] (three column
        names each, summed); ``force_on``: ``"id1"`` when the columns are
        the force on particle id1 due to id2 (``compute pair/local``), or
        ``"id2"``; ``contact_point`` (three names).  Default:
        :data:`GRANULAR_PAIR_LOCAL`.  Keywords (``id1="c_pp[1]"``) update it.
    columns_from : path-like, optional
        The LAMMPS input script (or log) that wrote the contact dump: the
        mapping is derived from its ``compute property/local``, ``compute
        pair/local`` and ``dump local`` lines by
        :func:`column_map_from_script`, taking the ``dump local`` line whose
        columns are the contact dump's header.  Not with ``mapping``;
        keywords still update the derived map.

    Yields
    ------
    Frame
        One per frame of the atom dump, with its particles, cell, step,
        time and (with ``contacts``) contacts.

    Raises
    ------
    FormatError
        Mismatched timesteps, unknown atom ids, duplicated contacts, bad
        rows, missing columns, unknown mapping keys.
        With ``columns_from``: what :func:`column_map_from_script` raises.
    OptionError
        ``dim`` other than None, 2 or 3; ``columns_from`` with ``mapping``
        or without ``contacts``.
    """
    if columns_from is not None:
        mapping = _script_mapping(columns_from, contacts, mapping)
    if mapping_kw:
        mapping = {**(mapping or GRANULAR_PAIR_LOCAL), **mapping_kw}
    used = _mapped_columns(mapping or GRANULAR_PAIR_LOCAL)  # the contact columns are parsed, only these kept
    with (
        closing(iter_dump(path)) as atoms_it,
        closing(_iter_dump(contacts, used) if contacts is not None else _no_frames()) as contacts_it,
    ):
        # no reference to a frame's blocks or to the frame yielded before is kept while the
        # next one is read: memory holds the caller's frame and the one being built
        while True:
            atoms = next(atoms_it, None)
            if atoms is None:
                break

            def cblock(step=atoms.step):
                blk = next(contacts_it, None)
                if blk is None:
                    raise FormatError(f"the contact dump has no frame for timestep {step}", path=os.fspath(contacts))
                return blk

            # the contact block is read after the particles are built from the atom block
            fr = _frame(atoms, cblock if contacts is not None else None, dim, mapping, release=True)
            del atoms, cblock
            yield fr
            del fr
        extra = next(contacts_it, None) if contacts is not None else None
        if extra is not None:
            raise FormatError(
                f"the contact dump has more frames than the atom dump (timestep {extra.step})",
                path=os.fspath(contacts),
                line=extra.step_line,
            )


def _script_mapping(columns_from, contacts, mapping) -> dict:
    """The column map of ``contacts`` from the input script ``columns_from`` (see :func:`iter_frames`)."""
    if mapping is not None:
        raise OptionError(
            "give either mapping= or columns_from= (the input script the map is derived from), not both",
            option="columns_from",
            value=columns_from,
        )
    if contacts is None:
        raise OptionError(
            "columns_from= (the input script) maps the columns of a contact dump: pass contacts= too",
            option="columns_from",
            value=columns_from,
        )
    return column_map_from_script(columns_from, local_dump_columns(contacts))


def read_frame(
    path,
    contacts=None,
    *,
    dim: int | None = None,
    step: int | None = None,
    mapping: Mapping | None = None,
    columns_from=None,
    **mapping_kw,
) -> Frame:
    """Read one frame (the first, or the one at ``step``); see :func:`iter_frames`."""
    with closing(
        iter_frames(path, contacts, dim=dim, mapping=mapping, columns_from=columns_from, **mapping_kw)
    ) as frames:
        for fr in frames:
            if step is None or fr.step == step:
                return fr
    raise FormatError(
        f"no frame at timestep {step}" if step is not None else "no frame in this file", path=os.fspath(path)
    )
