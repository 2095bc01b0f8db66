"""YADE: the complete interaction table of ``adapters/yade_export.py`` and YADE's own exporters.

What is read
------------
* **The complete per-interaction table** (format ``yade-interactions``),
  written inside YADE by :mod:`yade_export` (``adapters/yade_export.py``,
  plain Python, copied next to the YADE script)::

      from yade_export import export_interactions, export_bodies
      export_interactions("scene.interactions.txt.gz")
      export_bodies("scene.bodies.txt.gz")

  read with ``granfabric.read("scene.interactions.txt.gz",
  bodies="scene.bodies.txt.gz")``.  This is the only YADE file with body ids,
  periodic image shifts (``cellDist``), tangential force vectors and full
  precision.
* **``yade.export.text`` / ``textExt``** sphere files (``yade-text``):
  particles only (no interactions).  ``export.text`` has no ids: row ``k``
  is the ``k``-th *sphere* in body order, so the ids given are the row
  numbers plus ``first_id`` (with 6 walls created first, as in
  ``aabbWalls`` scenes, pass ``first_id=6``).  ``textExt`` with
  ``attrs=['b.id', ...]`` carries the ids.
* **Legacy VTK of ``VTKExporter``** (``yade-vtk``) and **XML VTK of
  ``VTKRecorder``** (``yade-vtu``): read by
  :mod:`granfabric.adapters.yade_vtk`, whose functions are re-exported
  here (:func:`read_vtk`, :func:`read_vtu`, :func:`read_periodic_cell`).

:func:`read` (format ``yade``, what format detection gives for every YADE
file) tells the four apart by their content.

Conventions (verified on ``reference_data/yade``, YADE 2023.02a; see its README)
--------------------------------------------------------------------------------
* ``Interaction.id1`` is particle 1 and ``id2`` particle 2.  ``State.pos``
  is not wrapped into the periodic cell; the branch vector is
  ``l = x2 + hSize . cellDist - x1``.  ``hSize``'s *columns* are the cell
  vectors, so ``frame.cell.matrix = hSize^T`` (granfabric's rows).
* ``normalForce + shearForce`` is the force **on body 2 by body 1**, i.e.
  granfabric's ``f`` as it stands; ``ScGeom.normal`` points from 1 to 2.
* YADE's ``utils.getStress()`` is ``-(1/V) sum f (x) l``: force index first,
  compression negative, so granfabric's ``sigma = -getStress^T``.
* Sphere-wall interactions (any body whose radius is ``nan``: ``Box``,
  ``Facet``, ``Wall``) are kept apart in ``frame.wall_contacts``: the
  particle is the sphere, ``normal`` points from the sphere to the wall,
  ``force`` is the force **by the sphere on the wall** (``-(fn + fs)`` when
  the wall is body 1), ``branch`` runs from the sphere centre to the
  contact point ``ScGeom.contactPoint`` (``wall_branch="contact_point"``,
  the Love-Weber stress of the volume between the walls) or to the wall's
  ``State.pos`` (``wall_branch="wall_position"``: the choice of YADE's
  ``getStress``, whose off-diagonal terms then carry the arbitrary
  tangential offsets of the face centres).
* ``walls_as_bodies=True`` gives YADE's own view instead: every real
  interaction is a contact (walls are particles with their ``State.pos`` as
  centre, no orientation check) and ``frame.particles`` holds every body
  (walls included, so without radii).  Then ``love_weber_stress`` equals
  ``-getStress^T``, ``fabric_tensor`` equals ``utils.fabricTensor()`` and
  ``coordination(frame).z_geometric`` equals ``utils.avgNumInteractions()``
  (``2 N_c / N_bodies``, walls counted in both).
* Control volume: the periodic cell's (``O.cell.volume``, checked against
  ``|det hSize|``).  Aperiodic scenes have none in the file: pass
  ``volume=`` (a number), or ``volume="walls"`` for the box between six
  axis-aligned walls (``aabbWalls``/``TriaxialStressController`` layout:
  walls paired by the one coordinate in which their positions differ; the
  volume is the product of the three separations, which is what
  ``TriaxialStressController`` uses).  YADE's ``getStress()`` without an
  argument divides by the product of ``utils.aabbDim()`` instead.
* YADE's own exporters print 6 significant digits; ``export.text``
  writes positions unwrapped (``VTKExporter`` wrapped ones, see
  :mod:`granfabric.adapters.yade_vtk`).
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Mapping

import numpy as np

from granfabric.contacts import Cell, ContactSet, Frame, Particles, WallContacts, Walls
from granfabric.errors import ContactDataError, FormatError, OptionError, check_choice

from ._frames import particles_only
from ._strict import parse_float_column, read_lines, strict_float
from ._text import read_head, unpack_head
from .yade_vtk import read_periodic_cell, read_vtk, read_vtu, sniff_vtk, sniff_vtu

__all__ = [
    "BODY_COLUMNS",
    "COLUMNS",
    "kind_of",
    "read",
    "read_bodies",
    "read_frame",
    "read_interactions",
    "read_periodic_cell",
    "read_text",
    "read_vtk",
    "read_vtu",
    "sniff",
    "sniff_table",
    "sniff_text",
    "sniff_vtk",
    "sniff_vtu",
]

MAGIC = "# format: granfabric-yade-interactions"

#: Columns of ``export_interactions`` (``adapters/yade_export.py``).
COLUMNS = ("id1 id2 x1 y1 z1 x2 y2 z2 cdx cdy cdz nx ny nz fnx fny fnz fsx fsy fsz cpx cpy cpz pen r1 r2").split()
#: Columns of ``export_bodies``.
BODY_COLUMNS = "id shape x y z r vx vy vz wx wy wz fx fy fz".split()

_WALL_BRANCH = ("contact_point", "wall_position")
_INT_RE = re.compile(r"[+-]?[0-9]+", re.ASCII)
#: Longest value of a table (17-digit floats take 24 characters).
_MAX_FIELD = 256
_WS = np.zeros(256, bool)
_WS[np.frombuffer(b" \t\n\r\x0b\x0c", np.uint8)] = True
_COUNT_RE = re.compile(r"[0-9]+", re.ASCII)


def _table(lines: list[str], start: int, columns: list[str], path, *, str_cols=(), nan_ok=()) -> dict:
    """Parse whitespace-separated rows ``lines[start:]`` into float (or str) columns.

    Every row must have ``len(columns)`` fields; NaN is refused except in
    ``nan_ok`` columns.  Errors carry the 1-based line and the column name.
    """
    rows = lines[start:]
    while rows and not rows[-1].strip():
        rows = rows[:-1]
    ncol = len(columns)
    if len(set(columns)) != ncol:
        dup = next(c for i, c in enumerate(columns) if c in columns[:i])
        raise FormatError(f"column {dup!r} appears twice", path=path, line=start, column=dup)
    if not rows:
        return {c: np.zeros(0) for c in columns}
    text = "\n".join(rows)
    if not text.isascii():
        i = next(k for k, r in enumerate(rows) if not r.isascii())  # error path only
        raise FormatError("non-ASCII character in a row", path=path, line=start + i + 1)
    data = text.encode("ascii")
    nul = data.find(b"\x00")
    if nul >= 0:  # numpy's fixed-width bytes would end the value there
        raise FormatError("NUL byte in a row", path=path, line=start + data.count(b"\n", 0, nul) + 1)
    # fields per row, counted without a loop: token starts and the row each falls in
    arr = np.frombuffer(data, np.uint8)
    ws = _WS[arr]
    starts = np.flatnonzero(~ws & np.concatenate(([True], ws[:-1])))
    newlines = np.flatnonzero(arr == 10)
    counts = np.bincount(np.searchsorted(newlines, starts), minlength=len(rows))
    bad = np.flatnonzero(counts != ncol)
    if bad.size:
        i = int(bad[0])
        what = "truncated line" if counts[i] < ncol else "too many values"
        raise FormatError(
            f"{what}: {counts[i]} values",
            path=path,
            line=start + i + 1,
            column=columns[counts[i]] if counts[i] < ncol else None,
            expected=f"{ncol} values: {' '.join(columns)}",
        )
    ends = np.flatnonzero(~ws & np.concatenate((ws[1:], [True])))
    long = np.flatnonzero(ends - starts >= _MAX_FIELD)
    if long.size:  # numpy's fixed-width array of the tokens would be as wide as the longest
        t = int(long[0])
        raise FormatError(
            f"a value of {int(ends[t] - starts[t]) + 1} characters",
            path=path,
            line=start + int(np.searchsorted(newlines, starts[t])) + 1,
            column=columns[t % ncol],
            expected=f"values of at most {_MAX_FIELD} characters",
        )
    tokens = np.array(data.split()).reshape(len(rows), ncol)
    out = {}
    for j, c in enumerate(columns):
        col = tokens[:, j]
        if c in str_cols:
            out[c] = col.astype(str)
            continue
        v, i, reason = parse_float_column(col, allow_nan=c in nan_ok)
        if i is not None:
            raise FormatError(
                f"{reason} value {col[i].decode('ascii')!r}",
                path=path,
                line=start + i + 1,
                column=c,
                expected=None
                if reason == "non-numeric"
                else "a finite number" + (" or nan (a body that is not a sphere)" if c in nan_ok else ""),
            )
        out[c] = v
    return out


def _second_of_duplicate(ids: np.ndarray) -> int | None:
    """Row of the first id that repeats an earlier one (the repeat), or None."""
    order = np.argsort(ids, kind="stable")
    same = np.flatnonzero(ids[order][1:] == ids[order][:-1])
    return None if same.size == 0 else int(order[same + 1].min())


def _check_rows(meta: dict, n: int, start: int, path) -> None:
    """The header's ``# rows: N`` (when present) against the ``n`` rows read.

    Checked after the rows themselves, so that a row cut in the middle or a
    duplicated row is reported as such.
    """
    nrows = meta.get("rows")
    if nrows is not None and n != nrows:
        cut = n < nrows
        raise FormatError(
            f"the header says '# rows: {nrows}' but the table has {n} rows" + (" (file cut short?)" if cut else ""),
            path=path,
            line=start + min(n, nrows) + 1,
            expected=f"{nrows} rows",
        )


def _int_col(arr: np.ndarray, name: str, path, start: int) -> np.ndarray:
    bad = (arr != np.round(arr)) | (np.abs(arr) > 2**53)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise FormatError(
            f"{float(arr[i])!r} is not an integer below 2**53", path=path, line=start + i + 1, column=name
        )
    return arr.astype(np.int64)


# ----------------------------------------------------- the granfabric table
def sniff_table(path: str, head: bytes) -> bool:
    """True for a table written by ``adapters/yade_export.py``."""
    return unpack_head(head).startswith(MAGIC.encode())


def _kinds() -> tuple:
    """(format name, sniff function, reader) of each YADE file, in the order they are tried."""
    return (
        ("yade-interactions", sniff_table, read_frame),
        ("yade-text", sniff_text, read_text),
        ("yade-vtk", sniff_vtk, read_vtk),
        ("yade-vtu", sniff_vtu, read_vtu),
    )


def kind_of(path, head: bytes | None = None) -> str | None:
    """Which YADE format a file is, told by its first bytes.

    Parameters
    ----------
    path : str or path-like
        The file (plain or compressed).
    head : bytes, optional
        Its first bytes (plain or compressed), when already read.

    Returns
    -------
    str or None
        ``"yade-interactions"``, ``"yade-text"``, ``"yade-vtk"``,
        ``"yade-vtu"``, or None for another file.

    Raises
    ------
    FormatError
        The file cannot be read.
    """
    path = os.fspath(path)
    if head is None:
        head = read_head(path)
    for name, sn, _rd in _kinds():
        if sn(path, head):
            return name
    return None


def sniff(path: str, head: bytes) -> bool:
    """True for any of the YADE files this module reads (format ``yade``, dispatched by :func:`read`)."""
    return kind_of(path, head) is not None


def read(path, **options) -> Frame:
    """Read any YADE file of this module, told apart by its first line (see :func:`kind_of`).

    Parameters
    ----------
    path : str or path-like
        A YADE file of any of the four formats.
    **options
        The options of that format's reader (``granfabric.io.FORMATS[kind].options``).

    Returns
    -------
    Frame

    Raises
    ------
    FormatError
        Not a YADE file this module reads, or the reader's errors.
    OptionError
        An option that the file's format does not take (the message lists those it takes).
    """
    from granfabric.io import FORMATS

    path = os.fspath(path)
    kind = kind_of(path)
    if kind is None:
        raise FormatError(
            "not a YADE file this reader knows",
            path=path,
            line=1,
            expected=f"'{MAGIC} 1', '#format x_y_z_r', '# vtk DataFile' or a VTK XML UnstructuredGrid",
        )
    FORMATS[kind].check_options(options)
    reader = {k: r for k, _s, r in _kinds()}[kind]
    return reader(path, **options)


def _header(lines: list[str], path) -> tuple[dict, int]:
    """Header of a yade_export table: (metadata, index of the first data line)."""
    if not lines or not lines[0].startswith(MAGIC):
        raise FormatError(
            "not a granfabric-yade table",
            path=path,
            line=1,
            expected=f"first line '{MAGIC} 1 (interactions)' (adapters/yade_export.py)",
        )
    first = lines[0][len(MAGIC) :].split()
    if not first or first[0] != "1":
        raise FormatError(f"unsupported table version {' '.join(first)!r}", path=path, line=1, expected="version 1")
    meta: dict = {
        "kind": first[1].strip("()") if len(first) > 1 else "interactions",
        "bodies_header": {},
        "key_lines": {},
    }
    h = np.full((3, 3), np.nan)
    vg = np.full((3, 3), np.nan)
    k = 1
    columns = None
    while k < len(lines) and lines[k].startswith("#"):
        body = lines[k][1:].strip()
        ln = k + 1
        key, _, val = body.partition(":")
        key = key.strip()
        if not body.startswith("body "):
            if (":" not in body or not key) and not key.startswith(("hSize row", "velGrad row")):
                raise FormatError(
                    "not a '# key: value' header line",
                    path=path,
                    line=ln,
                    expected="the header of adapters/yade_export.py",
                )
            if key in meta["key_lines"]:
                raise FormatError(
                    f"'# {key}:' appears twice (first on line {meta['key_lines'][key]})", path=path, line=ln
                )
        meta["key_lines"].setdefault(key, ln)
        if key.startswith(("hSize row", "velGrad row")):
            words = key.split()
            vals = val.split()
            if len(words) != 3 or words[2] not in ("0", "1", "2") or len(vals) != 3 or ":" not in body:
                raise FormatError(
                    f"bad {key} line", path=path, line=ln, expected=f"'# {words[0]} row <0, 1 or 2>: x y z'"
                )
            r = int(words[2])
            (h if key.startswith("hSize") else vg)[r] = [strict_float(x, path, ln) for x in vals]
        elif key in ("iter",):
            if not _INT_RE.fullmatch(val.strip()):
                raise FormatError(f"iter is not an integer: {val.strip()!r}", path=path, line=ln)
            meta["iter"] = int(val)
        elif key in ("time", "dt"):
            meta[key] = strict_float(val.strip(), path, ln)
        elif key == "periodic":
            if val.strip() not in ("0", "1"):
                raise FormatError(f"periodic must be 0 or 1, got {val.strip()!r}", path=path, line=ln)
            meta["periodic"] = val.strip() == "1"
        elif key == "volume":
            tok = val.split()[0] if val.split() else ""
            meta["volume"] = strict_float(tok, path, ln, allow_nan=True)
        elif body.startswith("body "):
            parts = body.split()
            # body <id> <Shape> pos x y z
            if len(parts) != 7 or parts[3] != "pos":
                raise FormatError("bad body line", path=path, line=ln, expected="'# body <id> <Shape> pos x y z'")
            if not _COUNT_RE.fullmatch(parts[1]):
                raise FormatError(f"body id {parts[1]!r} is not a non-negative integer", path=path, line=ln)
            bid = int(parts[1])
            if bid in meta["bodies_header"]:
                raise FormatError(f"'# body {bid}' appears twice", path=path, line=ln)
            meta["bodies_header"][bid] = (parts[2], np.array([strict_float(x, path, ln) for x in parts[4:7]]))
        elif key == "rows":
            if not _COUNT_RE.fullmatch(val.strip()):
                raise FormatError(f"rows is not a row count: {val.strip()!r}", path=path, line=ln)
            meta["rows"] = int(val)
        elif key == "columns":
            columns = val.split()
            meta["columns_line"] = ln
        k += 1
    for need in ("iter", "periodic"):
        if need not in meta:
            raise FormatError(
                f"header has no '# {need}:' line", path=path, line=k, expected="the header of adapters/yade_export.py"
            )
    if columns is None:
        raise FormatError("header has no '# columns:' line", path=path, line=k, expected="'# columns: ...' last")
    if meta["columns_line"] != k:
        raise FormatError(
            "the '# columns:' line is not the last header line",
            path=path,
            line=meta["columns_line"],
            expected="'# columns: ...' last (adapters/yade_export.py)",
        )
    meta["columns"] = columns
    if meta["periodic"]:
        if np.isnan(h).any():
            raise FormatError("periodic scene without the three '# hSize row' lines", path=path, line=k)
        meta["hSize"] = h
        meta["velGrad"] = vg
        vol = meta.get("volume", math.nan)
        det = abs(float(np.linalg.det(h)))
        if not math.isfinite(vol) or not math.isclose(vol, det, rel_tol=1e-9):
            raise FormatError(
                f"'# volume: {vol!r}' disagrees with |det hSize| = {det!r}",
                path=path,
                line=meta["key_lines"].get("volume", k),
                expected="O.cell.volume",
            )
        if not (math.isfinite(det) and det > 0):
            raise FormatError(
                f"hSize is singular (|det hSize| = {det!r})",
                path=path,
                line=meta["key_lines"].get("hSize row 0", k),
                expected="three independent cell vectors",
            )
    return meta, k


def _check_columns(meta, want, path):
    cols = meta["columns"]
    if cols != list(want):
        missing = [c for c in want if c not in cols]
        extra = [c for c in cols if c not in want]
        msg = "wrong columns"
        if missing:
            msg += f"; missing {' '.join(missing)}"
        if extra:
            msg += f"; unknown {' '.join(extra)}"
        raise FormatError(msg, path=path, line=meta["columns_line"], expected="# columns: " + " ".join(want))


def read_bodies(path) -> Frame:
    """Read an ``export_bodies`` table: a frame of particles (spheres), no contacts.

    The walls (bodies with radius ``nan``) are in ``frame.metadata["walls"]``
    as ``{id: (shape, position, force on the wall)}``.
    """
    path = os.fspath(path)
    lines = read_lines(path)
    meta, start = _header(lines, path)
    if meta["kind"] != "bodies":
        raise FormatError(
            f"this is a table of {meta['kind']}, not of bodies",
            path=path,
            line=1,
            expected="a file written by export_bodies",
        )
    _check_columns(meta, BODY_COLUMNS, path)
    t = _table(lines, start, BODY_COLUMNS, path, str_cols=("shape",), nan_ok=("r",))
    ids = _int_col(t["id"], "id", path, start)
    if len(ids):
        s, inv = np.unique(ids, return_counts=True)
        if (inv > 1).any():
            dup = s[inv > 1][0]
            i = int(np.flatnonzero(ids == dup)[1])
            raise FormatError(f"body id {dup} appears more than once", path=path, line=start + i + 1, column="id")
    sphere = np.isfinite(t["r"])
    shapes = t["shape"]
    badshape = sphere != (shapes == "Sphere")
    if badshape.any():
        i = int(np.flatnonzero(badshape)[0])
        raise FormatError(
            f"shape {shapes[i]} with radius {t['r'][i]!r}",
            path=path,
            line=start + i + 1,
            column="r",
            expected="a finite radius for a Sphere, nan otherwise",
        )
    if sphere.any() and (t["r"][sphere] <= 0).any():
        i = int(np.flatnonzero(sphere & (t["r"] <= 0))[0])
        raise FormatError(f"non-positive radius {t['r'][i]!r}", path=path, line=start + i + 1, column="r")
    _check_rows(meta, len(ids), start, path)
    xyz = np.column_stack([t["x"], t["y"], t["z"]])
    vel = np.column_stack([t["vx"], t["vy"], t["vz"]])
    ang = np.column_stack([t["wx"], t["wy"], t["wz"]])
    frc = np.column_stack([t["fx"], t["fy"], t["fz"]])
    particles = Particles(
        ids[sphere], xyz[sphere], radius=t["r"][sphere], velocity=vel[sphere], angular_velocity=ang[sphere]
    )
    walls = {int(i): (str(shapes[k]), xyz[k], frc[k]) for k, i in enumerate(ids) if not sphere[k]}
    md = {
        "source": "YADE export_bodies",
        "path": path,
        "walls": walls,
        "all_ids": ids,
        "all_positions": xyz,
        "iter_line": meta["key_lines"]["iter"],
        "periodic_line": meta["key_lines"]["periodic"],
    }
    cell = Cell(meta["hSize"].T) if meta["periodic"] else None
    return particles_only(
        meta.get("volume") if meta["periodic"] else None,
        particles=particles,
        cell=cell,
        step=meta["iter"],
        time=meta.get("time"),
        metadata=md,
    )


def _box_from_walls(wall_pos: Mapping[int, np.ndarray], path) -> tuple[float, dict]:
    """Volume and inward normals of the box of six axis-aligned walls.

    Walls are paired by the one coordinate in which their positions differ.
    """
    ids = sorted(wall_pos)
    if len(ids) != 6:
        raise FormatError(
            f"volume='walls' needs six walls, the file has {len(ids)} non-spherical bodies "
            f"({', '.join(map(str, ids)) or 'none'})",
            path=path,
            expected="pass volume= a number",
        )
    normals, seps, axes = {}, [], set()
    for a in ids:
        partners = []
        for b in ids:
            if b == a:
                continue
            d = wall_pos[b] - wall_pos[a]
            scale = max(1e-300, float(np.max(np.abs(wall_pos[a]) + np.abs(wall_pos[b]))))
            diff = np.abs(d) > 1e-12 * scale
            if diff.sum() == 1:
                partners.append((b, int(np.flatnonzero(diff)[0]), float(d[diff][0])))
        if len(partners) != 1:
            raise FormatError(
                f"wall {a} does not face exactly one other wall along one axis: the walls do not "
                "form an axis-aligned box",
                path=path,
                expected="pass volume= a number",
            )
        b, ax, d = partners[0]
        n = np.zeros(3)
        n[ax] = 1.0 if d > 0 else -1.0
        normals[a] = n
        if a < b:
            seps.append(abs(d))
            axes.add(ax)
    if axes != {0, 1, 2}:
        raise FormatError("the wall pairs do not span the three axes", path=path, expected="pass volume= a number")
    return float(np.prod(seps)), normals


def read_interactions(
    path, bodies=None, *, volume=None, wall_branch: str = "contact_point", walls_as_bodies: bool = False
) -> Frame:
    """Read the complete interaction table of ``adapters/yade_export.py``.

    Parameters
    ----------
    path : path-like
        ``export_interactions`` output (gzipped or not).
    bodies : path-like, optional
        ``export_bodies`` output of the same step: gives ``frame.particles``
        (every sphere, rattlers included, with radii and velocities) and
        ``frame.walls``; every id of the table must be in it and the
        positions must agree exactly.  Without it ``frame.particles`` is None.
    volume : float or "walls", optional
        Control volume of an aperiodic scene (periodic scenes use the cell's
        and refuse another).  ``"walls"``: the box between six axis-aligned
        walls.  Default None (the stress then raises MissingFieldError).
    wall_branch : {"contact_point", "wall_position"}
        End of the wall contacts' branch vector (from the sphere centre).
    walls_as_bodies : bool
        YADE's own view: every interaction is a contact and every body a
        particle (see the module docstring).

    Returns
    -------
    Frame
        ``contacts`` (sphere-sphere, or all with ``walls_as_bodies``),
        ``wall_contacts``, ``walls``, ``particles``, ``cell`` (periodic),
        ``step`` = ``O.iter``, ``time``.

    Raises
    ------
    FormatError
        With file, line and column: a wrong header or columns, a truncated
        row, non-numeric or NaN values, a non-integer or unknown body id,
        a duplicated interaction, a cellDist in an aperiodic scene, a
        wall-wall interaction, a bodies file of another step.
    OptionError
        ``wall_branch`` not one of its two values, ``volume`` a string other than ``"walls"``.
    """
    path = os.fspath(path)
    check_choice("wall_branch", wall_branch, _WALL_BRANCH)
    lines = read_lines(path)
    meta, start = _header(lines, path)
    if meta["kind"] == "bodies":
        raise FormatError(
            "this is an export_bodies table; pass the interactions file first and this one as bodies=",
            path=path,
            line=1,
        )
    _check_columns(meta, COLUMNS, path)
    t = _table(lines, start, COLUMNS, path, nan_ok=("r1", "r2"))
    line_of = lambda i: start + int(i) + 1  # noqa: E731
    n = len(t["id1"])
    id1 = _int_col(t["id1"], "id1", path, start)
    id2 = _int_col(t["id2"], "id2", path, start)
    cd = np.column_stack([_int_col(t[c], c, path, start) for c in ("cdx", "cdy", "cdz")]).astype(np.float64)
    vec = lambda a, b, c: np.column_stack([t[a], t[b], t[c]]) if n else np.zeros((0, 3))  # noqa: E731
    x1, x2 = vec("x1", "y1", "z1"), vec("x2", "y2", "z2")
    nrm = vec("nx", "ny", "nz")
    f = vec("fnx", "fny", "fnz") + vec("fsx", "fsy", "fsz")
    cp = vec("cpx", "cpy", "cpz")
    r1, r2 = t["r1"], t["r2"]
    if n:
        same = id1 == id2
        if same.any():
            i = np.flatnonzero(same)[0]
            raise FormatError(f"interaction of body {id1[i]} with itself", path=path, line=line_of(i), column="id2")
        key = np.minimum(id1, id2) * (int(max(id1.max(), id2.max())) + 1) + np.maximum(id1, id2)
        order = np.argsort(key, kind="stable")
        dup = np.flatnonzero(key[order][1:] == key[order][:-1])
        if dup.size:
            i = order[dup[0] + 1]
            raise FormatError(
                f"interaction {id1[i]}-{id2[i]} appears twice (first at line {line_of(order[dup[0]])})",
                path=path,
                line=line_of(i),
                column="id1",
            )
        for name, r, ids in (("r1", r1, id1), ("r2", r2, id2)):
            badr = np.isfinite(r) & (r <= 0)
            if badr.any():
                i = np.flatnonzero(badr)[0]
                raise FormatError(f"non-positive radius {r[i]!r}", path=path, line=line_of(i), column=name)
            wall = ~np.isfinite(r)
            unk = wall & ~np.isin(ids, list(meta["bodies_header"]))
            if unk.any():
                i = np.flatnonzero(unk)[0]
                raise FormatError(
                    f"body {ids[i]} has radius nan (not a sphere) but no '# body {ids[i]} ...' header line",
                    path=path,
                    line=line_of(i),
                    column=name,
                )
        both = ~np.isfinite(r1) & ~np.isfinite(r2)
        if both.any():
            i = np.flatnonzero(both)[0]
            raise FormatError(
                f"interaction between two non-spherical bodies {id1[i]} and {id2[i]} (not supported)",
                path=path,
                line=line_of(i),
            )
    periodic = meta["periodic"]
    if periodic:
        H = meta["hSize"]
        branch = x2 + cd @ H.T - x1
        cell = Cell(H.T)
        vol = meta["volume"]
        if isinstance(volume, str):
            raise FormatError(f"volume={volume!r} in a periodic scene (its volume is the cell's)", path=path)
        if volume is not None and not (isinstance(volume, (int, float)) and math.isclose(volume, vol, rel_tol=1e-12)):
            raise FormatError(f"volume={volume!r} given but the periodic cell's volume is {vol!r}", path=path)
    else:
        if n and (cd != 0).any():
            i = np.flatnonzero((cd != 0).any(axis=1))[0]
            raise FormatError("cellDist != 0 in an aperiodic scene", path=path, line=line_of(i), column="cdx")
        branch = x2 - x1
        cell = None
        vol = None
    # ---- bodies file: particles, walls, consistency
    particles = walls = None
    bmeta: dict = {}
    wall_pos = {bid: pos for bid, (_s, pos) in meta["bodies_header"].items()}
    wall_shape = {bid: s for bid, (s, _p) in meta["bodies_header"].items()}
    wall_force = {}
    if bodies is not None:
        bfr = read_bodies(bodies)
        bpath = bfr.metadata["path"]
        if bfr.step != meta["iter"]:
            raise FormatError(
                f"bodies file is of iteration {bfr.step}, the interactions of {meta['iter']}",
                path=bpath,
                line=bfr.metadata["iter_line"],
                expected="files written at the same step",
            )
        if (bfr.cell is not None) != periodic:
            raise FormatError(
                f"bodies file says periodic: {int(bfr.cell is not None)}, the interactions periodic: {int(periodic)}",
                path=bpath,
                line=bfr.metadata["periodic_line"],
                expected="files of the same scene",
            )
        all_ids, all_pos = bfr.metadata["all_ids"], bfr.metadata["all_positions"]
        order = np.argsort(all_ids)
        for name, ids, x in (("id1", id1, x1), ("id2", id2, x2)):
            pos = np.searchsorted(all_ids[order], ids)
            posc = np.minimum(pos, len(all_ids) - 1)
            ok = (pos < len(all_ids)) & (all_ids[order][posc] == ids) if len(all_ids) else np.zeros(n, bool)
            if not ok.all():
                i = np.flatnonzero(~ok)[0]
                raise FormatError(
                    f"unknown body id {ids[i]}: not in the bodies file {bpath}", path=path, line=line_of(i), column=name
                )
            row = order[posc]
            off = (all_pos[row] != x).any(axis=1)
            if off.any():
                i = np.flatnonzero(off)[0]
                raise FormatError(
                    f"position of body {ids[i]} differs from the bodies file {bpath} (another step?)",
                    path=path,
                    line=line_of(i),
                    column="x1" if name == "id1" else "x2",
                )
        particles = bfr.particles
        for bid, (shape, pos, frc) in bfr.metadata["walls"].items():
            wall_pos[bid], wall_shape[bid], wall_force[bid] = pos, shape, frc
        bmeta["bodies_path"] = bpath
        if periodic and bfr.cell is not None and not np.array_equal(bfr.cell.matrix, cell.matrix):
            raise FormatError("bodies file has another periodic cell", path=bpath)
    if isinstance(volume, str):
        if volume != "walls":
            raise OptionError(f"volume must be a number or 'walls'; got {volume!r}", option="volume", value=volume)
        if periodic:
            raise FormatError("volume='walls' in a periodic scene (its volume is the cell's)", path=path)
        vol, _normals = _box_from_walls(wall_pos, path)
    elif volume is not None and not periodic:
        vol = float(volume)
    _check_rows(meta, n, start, path)
    sphere12 = np.isfinite(r1) & np.isfinite(r2)
    md = {
        "source": "YADE interactions (adapters/yade_export.py)",
        "path": path,
        "iter": meta["iter"],
        "dt": meta.get("dt"),
        "periodic": periodic,
        "wall_branch": wall_branch,
        "walls_as_bodies": walls_as_bodies,
        **bmeta,
    }
    if periodic:
        md["velGrad"] = meta["velGrad"].tolist()

    def contact_set(mask, check):
        idx = np.flatnonzero(mask)
        try:
            return ContactSet(
                id1[idx],
                id2[idx],
                branch[idx],
                nrm[idx],
                f[idx],
                contact_point=cp[idx],
                volume=vol,
                dim=3,
                check_orientation=check,
            )
        except ContactDataError as exc:
            line = None if exc.index is None else line_of(idx[exc.index])
            raise FormatError(str(exc), path=path, line=line) from None

    if walls_as_bodies:
        cs = contact_set(np.ones(n, bool), check=bool(sphere12.all()))
        if particles is not None:
            all_ids = bfr.metadata["all_ids"]
            particles = Particles(all_ids, bfr.metadata["all_positions"])
            md["particles"] = "every body, walls included (no radii)"
        return Frame(cs, particles=particles, cell=cell, step=meta["iter"], time=meta.get("time"), metadata=md)
    cs = contact_set(sphere12, check=True)
    # ---- sphere-wall interactions
    w = np.flatnonzero(~sphere12)
    wall_contacts = None
    if len(w):
        wall_is_1 = ~np.isfinite(r1[w])
        pid = np.where(wall_is_1, id2[w], id1[w])
        wid = np.where(wall_is_1, id1[w], id2[w])
        s = np.where(wall_is_1, -1.0, 1.0)[:, None]  # force on the wall = -f if the wall is body 1
        xs = np.where(wall_is_1[:, None], x2[w], x1[w])
        xw = np.where(wall_is_1[:, None], x1[w], x2[w])
        b = (cp[w] - xs) if wall_branch == "contact_point" else (xw - xs)
        try:
            wall_contacts = WallContacts(particle=pid, wall=wid, normal=-s * nrm[w], force=s * f[w], branch=b)
        except ContactDataError as exc:
            line = None if exc.index is None else line_of(w[exc.index])
            raise FormatError(str(exc), path=path, line=line) from None
        md["wall_contacts"] = "wall = YADE body id; force by the sphere on the wall; branch sphere centre -> " + (
            "ScGeom.contactPoint" if wall_branch == "contact_point" else "wall State.pos"
        )
    walls = _walls(wall_pos, wall_shape, wall_force, wall_contacts, path) if wall_pos else None
    return Frame(
        cs,
        particles=particles,
        cell=cell,
        walls=walls,
        wall_contacts=wall_contacts,
        step=meta["iter"],
        time=meta.get("time"),
        metadata=md,
    )


def _walls(wall_pos, wall_shape, wall_force, wc, path) -> Walls | None:
    """Walls (in body-id order) with inward normals and the forces by the spheres on each wall.

    Normals come from the box rule when six walls form an axis-aligned box,
    else from the mean contact normal.
    """
    ids = sorted(wall_pos)
    try:
        _v, normals = _box_from_walls(wall_pos, path)
    except FormatError:
        normals = {}
        for bid in ids:
            if wc is None or not (wc.wall == bid).any():
                return None  # a wall without contacts and no box: its orientation is unknown
            m = -wc.normal[wc.wall == bid].mean(axis=0)
            normals[bid] = m / np.linalg.norm(m)
    force = np.zeros((len(ids), 3))
    if wc is not None:
        for k, bid in enumerate(ids):
            force[k] = wc.force[wc.wall == bid].sum(axis=0)
    return Walls(
        names=tuple(f"{wall_shape[b]} {b}" for b in ids),
        point=np.array([wall_pos[b] for b in ids]),
        normal=np.array([normals[b] for b in ids]),
        force=force,
    )


def read_frame(path, bodies=None, **options) -> Frame:
    """Read a yade_export table: interactions (with ``bodies=``) or a bodies table alone.

    Parameters
    ----------
    path : str or path-like
        An ``export_interactions`` or ``export_bodies`` table (plain or compressed).
    bodies : str or path-like, optional
        For an interaction table: the bodies table of the same step.
    **options
        For an interaction table: the options of :func:`read_interactions`.

    Returns
    -------
    Frame

    Raises
    ------
    FormatError
        A bodies table given ``bodies=`` or options, or the readers' errors.
    """
    path = os.fspath(path)
    head = read_head(path)
    if head.startswith((MAGIC + " 1 (bodies)").encode()):
        if bodies is not None or options:
            raise FormatError("a bodies table takes no bodies= or options", path=path)
        return read_bodies(path)
    return read_interactions(path, bodies, **options)


# -------------------------------------------------------- yade.export.text
def _check_tabs(lines: list[str], start: int, ncol: int, path) -> None:
    """Rows of ``export.text``/``textExt``: ``ncol`` values with one tab between each, no other blank.

    YADE writes them so; a tab or blank anywhere else (two tabs, a tab at
    either end, a space) means a damaged row, whose values a
    whitespace split would still read, shifted or shortened.
    """
    rows = lines[start:]
    while rows and not rows[-1]:
        rows = rows[:-1]
    if not rows:
        return
    data = "\n".join(rows).encode("utf-8", "surrogateescape")
    arr = np.frombuffer(data, np.uint8)
    newlines = np.flatnonzero(arr == 10)
    tabs = np.bincount(np.searchsorted(newlines, np.flatnonzero(arr == 9)), minlength=len(rows))
    blank = _WS[arr] & (arr != 9) & (arr != 10)
    bad = tabs != ncol - 1
    if blank.any():
        bad[np.searchsorted(newlines, np.flatnonzero(blank))] = True
    if not bad.any():
        lead = np.concatenate(([0], newlines + 1))
        tail = np.concatenate((newlines - 1, [len(arr) - 1]))
        double = np.flatnonzero((arr[:-1] == 9) & (arr[1:] == 9))
        bad = (arr[lead] == 9) | (arr[np.maximum(tail, 0)] == 9) | (lead > tail)
        if double.size:
            bad[np.searchsorted(newlines, double)] = True
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise FormatError(
            f"row {rows[i][:80]!r} is not {ncol} values separated by one tab each",
            path=path,
            line=start + i + 1,
            expected=f"{ncol} tab-separated values (as yade.export writes them)",
        )


#: ``export.textExt`` formats read, -> their columns (``x_y_z_r_attrs`` names its own in a column line).
TEXT_FORMATS = {
    "x_y_z_r": ("x", "y", "z", "r"),
    "x_y_z_r_matId": ("x", "y", "z", "r", "matId"),
    "id_x_y_z_r_matId": ("id", "x", "y", "z", "r", "matId"),
    "x_y_z_r_attrs": None,
}


def sniff_text(path: str, head: bytes) -> bool:
    """True for ``yade.export.text``/``textExt`` output (``#format x_y_z_r...`` or ``#format id_x_y_z_r_matId``)."""
    h = unpack_head(head)
    return h.startswith((b"#format x_y_z_r", b"#format id_x_y_z_r_matId"))


def read_text(path, *, first_id: int | None = None) -> Frame:
    """Read ``yade.export.text`` / ``export.textExt`` sphere output (particles only).

    Formats (the file's first line ``#format NAME``): ``x_y_z_r`` (what
    ``export.text`` writes), ``x_y_z_r_matId``, ``id_x_y_z_r_matId`` (the
    body ids in the first column) and ``x_y_z_r_attrs`` (a column line
    ``# x y z r attr...`` names the attributes; ``attrs=['b.id', ...]`` gives
    a column ``id``).  ``# ...`` comment lines after the format line are
    skipped.  Particles only (``frame.contacts`` is empty and has no
    forces: the stress raises MissingFieldError).  Positions are
    ``State.pos``, unwrapped, 6 significant digits; ``vx vy vz`` columns
    become velocities.

    Ids: a file with an ``id`` column (``id_x_y_z_r_matId``, or ``attrs``
    with ``b.id``) says them, and ``first_id`` must then not be given.
    Without one the file cannot say which bodies the rows are: YADE writes
    the spheres in body order and skips other bodies, so the ids given are
    ``first_id + row`` (``first_id`` 0 when not given; in a scene whose 6
    walls were created first, as ``aabbWalls`` scenes, pass
    ``first_id=6``, or export with ``format='id_x_y_z_r_matId'``).

    Rows are values separated by one tab each, and every line ends with a
    line end, as YADE writes them: a row with another separator (two tabs,
    a tab at an end, a space) and a file without a line end at its end (cut
    inside its last line, whose shortened last value would still read) are
    refused.  The format has no row count: a file cut at a row boundary
    reads as a smaller packing.  Prefer ``export_bodies`` of
    ``adapters/yade_export.py``, whose ``# rows:`` line is checked.

    Raises
    ------
    FormatError
        Naming the file and line: another ``#format``; a malformed column
        line; a row that is not its columns' tab-separated ASCII decimals;
        ids that are not unique integers; a radius that is not positive.
    OptionError
        ``first_id`` given for a file that carries the ids.
    """
    path = os.fspath(path)
    lines = read_lines(path, final_newline=True)
    head = lines[0].split() if lines else []
    if len(head) < 1 or head[0] != "#format":
        raise FormatError(
            "not a yade.export.text file", path=path, line=1, expected="'#format x_y_z_r' (or another textExt format)"
        )
    fmt = head[1] if len(head) > 1 else ""
    if fmt not in TEXT_FORMATS or len(head) > 2:
        raise FormatError(
            f"unsupported export.text format {' '.join(head[1:])!r}",
            path=path,
            line=1,
            expected=" or ".join(TEXT_FORMATS),
        )
    if fmt == "x_y_z_r_attrs":
        if len(lines) < 2 or not lines[1].startswith("#"):
            raise FormatError("textExt file without its column line", path=path, line=2, expected="'# x y z r attr...'")
        cols, start = lines[1][1:].split(), 2
        dup = [c for i, c in enumerate(cols) if c in cols[:i]]
        if dup:
            raise FormatError(f"column {dup[0]!r} appears twice", path=path, line=2, column=dup[0])
        if cols[:4] != ["x", "y", "z", "r"]:
            raise FormatError(f"columns {' '.join(cols)}", path=path, line=2, expected="x y z r first")
        if "id" not in cols:
            raise FormatError(
                "textExt columns without 'id': export with attrs=['b.id', ...]", path=path, line=2, column="id"
            )
    else:
        cols = list(TEXT_FORMATS[fmt] or ())
        start = 1
        while start < len(lines) and lines[start].startswith("#"):  # textExt(comment=...) lines
            start += 1
    if "id" in cols and first_id is not None:
        raise OptionError(
            f"first_id={first_id!r} given, but this {fmt} file carries the body ids (column 'id'): leave first_id out",
            option="first_id",
            value=first_id,
        )
    t = _table(lines, start, cols, path)
    _check_tabs(lines, start, len(cols), path)
    if "id" in cols:
        ids = _int_col(t["id"], "id", path, start)
        if (ids < 0).any():
            i = int(np.flatnonzero(ids < 0)[0])
            raise FormatError(
                f"body id {ids[i]} is negative",
                path=path,
                line=start + i + 1,
                column="id",
                expected="YADE ids 0, 1, ...",
            )
    else:
        ids = (first_id or 0) + np.arange(len(t["x"]), dtype=np.int64)
    if "matId" in cols:
        _int_col(t["matId"], "matId", path, start)
    vel = np.column_stack([t["vx"], t["vy"], t["vz"]]) if {"vx", "vy", "vz"} <= set(cols) else None
    dup = _second_of_duplicate(ids)
    if dup is not None:
        raise FormatError(f"id {ids[dup]} appears more than once", path=path, line=start + dup + 1, column="id")
    try:
        particles = Particles(ids, np.column_stack([t["x"], t["y"], t["z"]]), radius=t["r"], velocity=vel)
    except ContactDataError as exc:
        raise FormatError(
            str(exc), path=path, line=None if exc.index is None else start + exc.index + 1, column=exc.field
        ) from None
    md = {
        "source": f"yade.export.{'text' if fmt == 'x_y_z_r' else 'textExt'}",
        "format": fmt,
        "path": path,
        "precision": 6,
        "ids": "from the file" if "id" in cols else f"row number + {first_id or 0} (the file has no ids)",
        "columns": cols,
    }
    return particles_only(particles=particles, metadata=md)
