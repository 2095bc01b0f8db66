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
* **Legacy VTK of ``VTKExporter``** (``yade-vtk``): ``exportSpheres``
  (POINTS, ``radius``, ``id``, ``vel``), ``exportInteractions`` (two points
  per interaction, ``normalForce``, ``shearForce``) and
  ``exportPeriodicCell`` (one hexahedron).
* **XML VTK of ``VTKRecorder``** (``yade-vtu``, ``.vtu``): the ``spheres``
  recorder (``radii``, ``id``, ``linVelVec``, ``angVelVec``), read through
  meshio (optional extra ``granfabric[vtk]``).

Conventions (verified on ``reference_data/yade``, YADE 2023.02a; see its README)
-----------------------------------------------------------------------------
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
* YADE's own exporters print 6 significant digits; ``VTKExporter`` writes
  positions **wrapped** into the periodic cell and ``export.text``
  unwrapped ones.  The VTK interaction file has no ids: its line ends are
  the wrapped body 1 and the image of body 2 touching it, so ids are found
  by matching the ends to a sphere file of the same step (``spheres=``,
  with ``cell=`` for periodic scenes and ``wall_positions=`` for walls).
  Normals are ``l/|l|`` (the file has none).  No contact points, so wall
  contacts from VTK have no ``branch`` unless ``wall_branch="wall_position"``.
"""

from __future__ import annotations

import gzip
import io
import math
import os
import zlib
from collections.abc import Mapping

import numpy as np

from granfabric.contacts import Cell, ContactSet, Frame, Particles, WallContacts, Walls
from granfabric.errors import ContactDataError, FormatError, MissingFieldError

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


# --------------------------------------------------------------------- files
def _gunzip_head(head: bytes) -> bytes:
    if head[:2] == b"\x1f\x8b":
        try:
            return zlib.decompressobj(16 + zlib.MAX_WBITS).decompress(head)
        except zlib.error:
            return b""
    return head


def _load(path) -> list[str]:
    """All lines of a (gzipped or plain) text file; I/O and gzip errors become FormatError with the line."""
    path = os.fspath(path)
    try:
        with open(path, "rb") as raw:
            magic = raw.read(2)
            raw.seek(0)
            fh = gzip.GzipFile(fileobj=raw, mode="rb") if magic == b"\x1f\x8b" else raw
            chunks, nl = [], 0
            try:
                while True:
                    b = fh.read(1 << 22)
                    if not b:
                        break
                    chunks.append(b)
                    nl += b.count(b"\n")
            except (OSError, EOFError, zlib.error, gzip.BadGzipFile) as exc:
                raise FormatError(f"corrupt or truncated gzip data ({exc})", path=path, line=nl + 1) from None
    except FileNotFoundError:
        raise FormatError("no such file", path=path) from None
    except IsADirectoryError:
        raise FormatError("is a directory, not a file", path=path) from None
    data = b"".join(chunks)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        raise FormatError(f"not a text file ({exc.reason})", path=path, line=line) from None
    return text.splitlines()


def _float(tok: str, path, line, column=None, *, allow_nan=False) -> float:
    try:
        v = float(tok)
    except ValueError:
        raise FormatError(f"non-numeric value {tok!r}", path=path, line=line, column=column) from None
    if not math.isfinite(v) and not (allow_nan and math.isnan(v)):
        raise FormatError(f"non-finite value {tok!r}", path=path, line=line, column=column)
    return v


def _table(lines: list[str], start: int, columns: list[str], path, *, str_cols=(), nan_ok=()) -> dict:
    """Parse whitespace-separated rows ``lines[start:]`` into float (or str) columns.

    Every row must have ``len(columns)`` fields; NaN is refused except in
    ``nan_ok`` columns.  Errors carry the 1-based line and the column name.
    """
    import pandas as pd

    rows = lines[start:]
    while rows and not rows[-1].strip():
        rows = rows[:-1]
    ncol = len(columns)
    if not rows:
        return {c: np.zeros(0) for c in columns}
    # counted fields per row: the cheap, exact check for truncated / extra values
    counts = np.fromiter((len(r.split()) for r in rows), dtype=np.int64, count=len(rows))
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
    df = pd.read_csv(
        io.StringIO("\n".join(r.strip() for r in rows)),
        sep=r"\s+",
        header=None,
        names=columns,
        dtype=str,
        keep_default_na=False,
        na_filter=False,
        engine="c",
    )
    out = {}
    for c in columns:
        s = df[c]
        if c in str_cols:
            out[c] = s.to_numpy()
            continue
        v = pd.to_numeric(s, errors="coerce").to_numpy(dtype=np.float64)
        lower = s.str.lower()
        isnan_lit = lower.isin(["nan", "-nan", "+nan"]).to_numpy()
        badnum = np.isnan(v) & ~isnan_lit
        if badnum.any():
            i = int(np.flatnonzero(badnum)[0])
            raise FormatError(f"non-numeric value {s.iloc[i]!r}", path=path, line=start + i + 1, column=c)
        nonfin = ~np.isfinite(v) & ~(isnan_lit if c in nan_ok else False)
        if nonfin.any():
            i = int(np.flatnonzero(nonfin)[0])
            raise FormatError(
                f"non-finite value {s.iloc[i]!r}",
                path=path,
                line=start + i + 1,
                column=c,
                expected="a finite number" + (" or nan (a body that is not a sphere)" if c in nan_ok else ""),
            )
        out[c] = v
    return out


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
    return _gunzip_head(head).startswith(MAGIC.encode())


_KINDS = (
    ("yade-interactions", "sniff_table", "read_frame"),
    ("yade-text", "sniff_text", "read_text"),
    ("yade-vtk", "sniff_vtk", "read_vtk"),
    ("yade-vtu", "sniff_vtu", "read_vtu"),
)


def kind_of(path, head: bytes | None = None) -> str | None:
    """Which YADE format a file is (``yade-interactions``, ``yade-text``, ``yade-vtk``, ``yade-vtu``), or None."""
    path = os.fspath(path)
    if head is None:
        with open(path, "rb") as fh:
            head = fh.read(256)
    for name, sn, _rd in _KINDS:
        if globals()[sn](path, head):
            return name
    return None


def sniff(path: str, head: bytes) -> bool:
    """True for any of the YADE files this module reads (format ``yade``, dispatched by :func:`read`)."""
    return kind_of(path, head) is not None


def read(path, **options) -> Frame:
    """Read any YADE file of this module, told apart by its first line (see :func:`kind_of`)."""
    path = os.fspath(path)
    try:
        kind = kind_of(path)
    except OSError as exc:
        raise FormatError(f"cannot read: {exc.strerror}", path=path) from None
    if kind is None:
        raise FormatError(
            "not a YADE file this reader knows",
            path=path,
            line=1,
            expected=f"'{MAGIC} 1', '#format x_y_z_r', '# vtk DataFile' or a VTK XML UnstructuredGrid",
        )
    return globals()[dict((k, r) for k, _s, r in _KINDS)[kind]](path, **options)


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
    meta: dict = {"kind": first[1].strip("()") if len(first) > 1 else "interactions", "bodies_header": {}}
    h = np.full((3, 3), np.nan)
    vg = np.full((3, 3), np.nan)
    k = 1
    columns = None
    while k < len(lines) and lines[k].startswith("#"):
        body = lines[k][1:].strip()
        ln = k + 1
        key, _, val = body.partition(":")
        key = key.strip()
        if key.startswith("hSize row ") or key.startswith("velGrad row "):
            r = int(key.split()[-1])
            vals = val.split()
            if len(vals) != 3 or r not in (0, 1, 2):
                raise FormatError(f"bad {key} line", path=path, line=ln, expected="three numbers")
            (h if key.startswith("hSize") else vg)[r] = [_float(x, path, ln) for x in vals]
        elif key in ("iter",):
            try:
                meta["iter"] = int(val)
            except ValueError:
                raise FormatError(f"iter is not an integer: {val.strip()!r}", path=path, line=ln) from None
        elif key in ("time", "dt"):
            meta[key] = _float(val.strip(), path, ln)
        elif key == "periodic":
            if val.strip() not in ("0", "1"):
                raise FormatError(f"periodic must be 0 or 1, got {val.strip()!r}", path=path, line=ln)
            meta["periodic"] = val.strip() == "1"
        elif key == "volume":
            tok = val.split()[0] if val.split() else ""
            meta["volume"] = _float(tok, path, ln, allow_nan=True)
        elif body.startswith("body "):
            parts = body.split()
            # body <id> <Shape> pos x y z
            if len(parts) != 7 or parts[3] != "pos":
                raise FormatError("bad body line", path=path, line=ln, expected="'# body <id> <Shape> pos x y z'")
            try:
                bid = int(parts[1])
            except ValueError:
                raise FormatError(f"body id {parts[1]!r} is not an integer", path=path, line=ln) from None
            meta["bodies_header"][bid] = (parts[2], np.array([_float(x, path, ln) for x in parts[4:7]]))
        elif key == "columns":
            columns = val.split()
            meta["columns_line"] = ln
        k += 1
    for need in ("iter", "periodic"):
        if need not in meta:
            raise FormatError(
                f"header has no '# {need}:' line", path=path, expected="the header of adapters/yade_export.py"
            )
    if columns is None:
        raise FormatError("header has no '# columns:' line", path=path, line=k, expected="'# columns: ...' last")
    meta["columns"] = columns
    if meta["periodic"]:
        if np.isnan(h).any():
            raise FormatError("periodic scene without the three '# hSize row' lines", path=path)
        meta["hSize"] = h
        meta["velGrad"] = vg
        vol = meta.get("volume", math.nan)
        det = abs(float(np.linalg.det(h)))
        if not math.isfinite(vol) or not math.isclose(vol, det, rel_tol=1e-9):
            raise FormatError(
                f"'# volume: {vol!r}' disagrees with |det hSize| = {det!r}", path=path, expected="O.cell.volume"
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
    lines = _load(path)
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
    xyz = np.column_stack([t["x"], t["y"], t["z"]])
    vel = np.column_stack([t["vx"], t["vy"], t["vz"]])
    ang = np.column_stack([t["wx"], t["wy"], t["wz"]])
    frc = np.column_stack([t["fx"], t["fy"], t["fz"]])
    particles = Particles(
        ids[sphere], xyz[sphere], radius=t["r"][sphere], velocity=vel[sphere], angular_velocity=ang[sphere]
    )
    walls = {int(i): (str(shapes[k]), xyz[k], frc[k]) for k, i in enumerate(ids) if not sphere[k]}
    md = {"source": "YADE export_bodies", "path": path, "walls": walls, "all_ids": ids, "all_positions": xyz}
    cell = Cell(meta["hSize"].T) if meta["periodic"] else None
    return _spheres_only(
        meta.get("volume") if meta["periodic"] else None,
        particles=particles,
        cell=cell,
        step=meta["iter"],
        time=meta.get("time"),
        metadata=md,
    )


def _spheres_only(volume=None, **frame) -> Frame:
    """A frame from a file without interactions (contacts unknown, not absent)."""
    return Frame(_no_contacts(volume), contacts_known=False, **frame)


def _no_contacts(volume=None) -> ContactSet:
    """An empty contact set *without force vectors*: a file without interactions gives a
    MissingFieldError('force') for the stress, never a zero.
    """
    z = np.zeros((0, 3))
    return ContactSet(
        np.zeros(0, np.int64),
        np.zeros(0, np.int64),
        z,
        z,
        normal_force=np.zeros(0),
        volume=volume if volume and math.isfinite(volume) else None,
        dim=3,
    )


def _box_from_walls(wall_pos: Mapping[int, np.ndarray], path) -> tuple[float, dict]:
    """Volume and inward normals of the box of six axis-aligned walls (paired by the one
    coordinate in which their positions differ).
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
    """
    path = os.fspath(path)
    if wall_branch not in _WALL_BRANCH:
        raise ValueError(f"wall_branch must be one of {', '.join(_WALL_BRANCH)}, got {wall_branch!r}")
    lines = _load(path)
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
                expected="files written at the same step",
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
            raise ValueError(f"volume must be a number or 'walls', got {volume!r}")
        if periodic:
            raise FormatError("volume='walls' in a periodic scene (its volume is the cell's)", path=path)
        vol, _normals = _box_from_walls(wall_pos, path)
    elif volume is not None and not periodic:
        vol = float(volume)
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
    """Walls (in body-id order) with inward normals: from the box rule when six walls form an
    axis-aligned box, else the mean contact normal; forces by the spheres on each wall.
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
    """Read a yade_export table: interactions (with ``bodies=``) or a bodies table alone."""
    path = os.fspath(path)
    with open(path, "rb") as fh:
        head = _gunzip_head(fh.read(256))
    if head.startswith((MAGIC + " 1 (bodies)").encode()):
        if bodies is not None or options:
            raise FormatError("a bodies table takes no bodies= or options", path=path)
        return read_bodies(path)
    return read_interactions(path, bodies, **options)


# -------------------------------------------------------- yade.export.text
def sniff_text(path: str, head: bytes) -> bool:
    """True for ``yade.export.text``/``textExt`` output (first line ``#format x_y_z_r...``)."""
    return _gunzip_head(head).startswith(b"#format x_y_z_r")


def read_text(path, *, first_id: int = 0) -> Frame:
    """Read ``yade.export.text`` (``#format x_y_z_r``) or ``textExt`` (``x_y_z_r_attrs``) output.

    Particles only (``frame.contacts`` is empty and has no forces: the stress
    raises MissingFieldError).  Positions are ``State.pos``, unwrapped, 6
    significant digits.  Without ids in the file (``export.text``) the ids
    are ``first_id + row``; ``textExt`` must carry a column named ``id``
    (``attrs=['b.id', ...]``); ``vx vy vz`` columns become velocities.
    """
    path = os.fspath(path)
    lines = _load(path)
    if not lines or not lines[0].startswith("#format x_y_z_r"):
        raise FormatError("not a yade.export.text file", path=path, line=1, expected="'#format x_y_z_r'")
    fmt = lines[0].split()[1] if len(lines[0].split()) > 1 else ""
    if fmt == "x_y_z_r":
        cols, start = ["x", "y", "z", "r"], 1
    elif fmt == "x_y_z_r_attrs":
        if len(lines) < 2 or not lines[1].startswith("#"):
            raise FormatError("textExt file without its column line", path=path, line=2, expected="'# x y z r attr...'")
        cols, start = lines[1][1:].split(), 2
        if cols[:4] != ["x", "y", "z", "r"]:
            raise FormatError(f"columns {' '.join(cols)}", path=path, line=2, expected="x y z r first")
        if "id" not in cols:
            raise FormatError(
                "textExt columns without 'id': export with attrs=['b.id', ...]", path=path, line=2, column="id"
            )
    else:
        raise FormatError(
            f"unsupported export.text format {fmt!r}", path=path, line=1, expected="x_y_z_r or x_y_z_r_attrs"
        )
    t = _table(lines, start, cols, path)
    if "id" in cols:
        ids = _int_col(t["id"], "id", path, start)
    else:
        ids = first_id + np.arange(len(t["x"]), dtype=np.int64)
    vel = np.column_stack([t["vx"], t["vy"], t["vz"]]) if {"vx", "vy", "vz"} <= set(cols) else None
    try:
        particles = Particles(ids, np.column_stack([t["x"], t["y"], t["z"]]), radius=t["r"], velocity=vel)
    except ContactDataError as exc:
        raise FormatError(
            str(exc), path=path, line=None if exc.index is None else start + exc.index + 1, column=exc.field
        ) from None
    md = {
        "source": f"yade.export.{'text' if fmt == 'x_y_z_r' else 'textExt'}",
        "path": path,
        "precision": 6,
        "ids": "from the file" if "id" in cols else f"row number + {first_id} (export.text has no ids)",
        "columns": cols,
    }
    return _spheres_only(particles=particles, metadata=md)


# -------------------------------------------------------------- legacy VTK
def sniff_vtk(path: str, head: bytes) -> bool:
    """True for a legacy VTK file (``# vtk DataFile``)."""
    return _gunzip_head(head).lstrip().startswith(b"# vtk DataFile")


class _Tokens:
    """Whitespace tokens of a legacy VTK file, with their line numbers."""

    def __init__(self, lines, path):
        self.lines, self.path, self.k = lines, path, 4  # after the 4 header lines
        self.buf: list[str] = []
        self.line = 4

    def _fill(self):
        while not self.buf:
            if self.k >= len(self.lines):
                return False
            self.buf = self.lines[self.k].split()[::-1]
            self.k += 1
            self.line = self.k
        return True

    def word(self):
        return self.buf.pop() if self._fill() else None

    def keyword_line(self):
        """The rest of the current keyword line."""
        if not self._fill():
            return None
        out = self.buf[::-1]
        self.buf = []
        return out

    def numbers(self, count, what):
        out = np.empty(count)
        for i in range(count):
            if not self._fill():
                raise FormatError(
                    f"file ends inside {what}: {i} of {count} values",
                    path=self.path,
                    line=len(self.lines) + 1,
                    expected=f"{count} values",
                )
            tok = self.buf.pop()
            out[i] = _float(tok, self.path, self.line, column=what)
        return out


def _parse_vtk(path) -> dict:
    lines = _load(path)
    if not lines or not lines[0].lstrip().startswith("# vtk DataFile"):
        raise FormatError("not a legacy VTK file", path=path, line=1, expected="'# vtk DataFile Version ...'")
    if len(lines) < 4 or lines[2].strip() != "ASCII":
        raise FormatError("only ASCII legacy VTK is read", path=path, line=3, expected="ASCII")
    tk = _Tokens(lines, path)
    out: dict = {"point_data": {}, "cell_data": {}}
    section = None
    while True:
        head = tk.keyword_line()
        if head is None:
            break
        kw, ln = head[0].upper(), tk.line
        if kw == "DATASET":
            out["dataset"] = head[1] if len(head) > 1 else ""
        elif kw == "POINTS":
            np_ = int(head[1])
            out["points"] = tk.numbers(3 * np_, "POINTS").reshape(np_, 3)
            out["points_line"] = ln + 1
        elif kw in ("LINES", "CELLS", "POLYGONS", "VERTICES"):
            nc, size = int(head[1]), int(head[2])
            out[kw.lower()] = tk.numbers(size, kw).astype(np.int64)
            out[kw.lower() + "_line"] = ln + 1
            out[kw.lower() + "_n"] = nc
        elif kw == "CELL_TYPES":
            out["cell_types"] = tk.numbers(int(head[1]), kw)
        elif kw in ("POINT_DATA", "CELL_DATA"):
            section = "point_data" if kw == "POINT_DATA" else "cell_data"
            out[section + "_n"] = int(head[1])
        elif kw in ("SCALARS", "VECTORS"):
            if section is None:
                raise FormatError(f"{kw} before POINT_DATA/CELL_DATA", path=path, line=ln)
            name = head[1]
            ncomp = 3 if kw == "VECTORS" else (int(head[3]) if len(head) > 3 else 1)
            if kw == "SCALARS":
                lt = tk.keyword_line()
                if not lt or lt[0] != "LOOKUP_TABLE":
                    raise FormatError(f"SCALARS {name} without LOOKUP_TABLE", path=path, line=tk.line)
            m = out[section + "_n"]
            vals = tk.numbers(m * ncomp, name)
            out[section][name] = (vals.reshape(m, ncomp) if ncomp > 1 else vals, tk.line)
        else:
            raise FormatError(
                f"unexpected keyword {head[0]!r}",
                path=path,
                line=ln,
                expected="DATASET, POINTS, LINES, CELLS, CELL_TYPES, POINT_DATA, CELL_DATA, SCALARS, VECTORS",
            )
    if "points" not in out:
        raise FormatError("no POINTS section", path=path, expected="POINTS n double")
    return out


def read_periodic_cell(path) -> Cell:
    """The periodic cell of ``VTKExporter.exportPeriodicCell`` (one hexahedron, 6 digits)."""
    path = os.fspath(path)
    v = _parse_vtk(path)
    p = v["points"]
    if v.get("dataset") != "UNSTRUCTURED_GRID" or p.shape != (8, 3):
        raise FormatError("not a periodic-cell file: expected one hexahedron of 8 points", path=path)
    # VTKExporter's vertex order: 4 = origin, 7 = a, 5 = b, 0 = c
    o = p[4]
    m = np.array([p[7] - o, p[5] - o, p[0] - o])
    return Cell(m, origin=o)


def _as_cell(cell, dim=3):
    if cell is None or isinstance(cell, Cell):
        return cell
    return read_periodic_cell(cell)


def read_vtk(
    path,
    *,
    spheres=None,
    cell=None,
    wall_positions: Mapping[int, object] | None = None,
    wall_branch: str | None = None,
    volume: float | None = None,
    tolerance: float = 2e-5,
) -> Frame:
    """Read a legacy VTK file of ``VTKExporter`` (spheres, interactions or periodic cell).

    Parameters
    ----------
    path : path-like
    spheres : path-like or Particles, optional
        For an interaction file: the ``exportSpheres`` file (or particles with
        *wrapped* positions and ids) of the same step.  Needed, since the
        interaction file has no ids.
    cell : Cell or path-like, optional
        The periodic cell (or the ``exportPeriodicCell`` file): needed for a
        periodic scene to wrap the image of body 2 back onto a sphere; its
        volume is the control volume.
    wall_positions : mapping id -> (3,), optional
        Positions of the walls (``State.pos``): line ends at one of them are
        sphere-wall interactions, read into ``frame.wall_contacts``.
    wall_branch : {None, "wall_position"}
        The file has no contact points, so wall contacts carry no branch
        vector (the stress with them raises MissingFieldError) unless
        ``"wall_position"`` (YADE's ``getStress`` choice).
    volume : float, optional
        Control volume of an aperiodic scene.
    tolerance : float
        Matching tolerance relative to the largest coordinate (the file has 6 digits).

    Notes
    -----
    Branch vectors are ``second point - first point`` (image-resolved by
    YADE), normals ``l/|l|``, forces ``normalForce + shearForce`` (on body
    2).  A file without ``shearForce`` gives normal forces only, and the
    quantities that need tangential forces raise MissingFieldError.
    """
    path = os.fspath(path)
    if wall_branch not in (None, "wall_position"):
        raise ValueError(f"wall_branch must be None or 'wall_position' (no contact points in VTK), got {wall_branch!r}")
    v = _parse_vtk(path)
    ds = v.get("dataset")
    pdat, cdat = v["point_data"], v["cell_data"]
    if ds == "UNSTRUCTURED_GRID":
        c = read_periodic_cell(path)
        return _spheres_only(
            c.volume, cell=c, metadata={"source": "YADE VTKExporter.exportPeriodicCell", "path": path, "precision": 6}
        )
    if ds != "POLYDATA":
        raise FormatError(f"DATASET {ds}", path=path, expected="POLYDATA (exportSpheres, exportInteractions)")
    if "lines" not in v:  # spheres
        for need in ("radius", "id"):
            if need not in pdat:
                raise FormatError(
                    f"sphere file without POINT_DATA {need!r}",
                    path=path,
                    column=need,
                    expected="exportSpheres(what=dict(id='b.id', ...)) for ids",
                )
        ids = pdat["id"][0]
        if (ids != np.round(ids)).any():
            i = int(np.flatnonzero(ids != np.round(ids))[0])
            raise FormatError(f"id {float(ids[i])!r} is not an integer", path=path, line=pdat["id"][1], column="id")
        vel = pdat["vel"][0] if "vel" in pdat else None
        try:
            particles = Particles(ids.astype(np.int64), v["points"], radius=pdat["radius"][0], velocity=vel)
        except ContactDataError as exc:
            raise FormatError(str(exc), path=path, column=exc.field) from None
        c = _as_cell(cell)
        return _spheres_only(
            particles=particles,
            cell=c,
            metadata={
                "source": "YADE VTKExporter.exportSpheres",
                "path": path,
                "precision": 6,
                "positions": "wrapped into the periodic cell",
            },
        )
    # interactions
    conn = v["lines"]
    nl = v["lines_n"]
    if conn.size != 3 * nl or (conn[0::3] != 2).any():
        raise FormatError(
            "LINES are not all two-point lines", path=path, line=v["lines_line"], expected="'2 a b' per line"
        )
    a, b = conn[1::3], conn[2::3]
    pts = v["points"]
    if a.size and (max(a.max(), b.max()) >= len(pts) or min(a.min(), b.min()) < 0):
        raise FormatError("LINES name a point that does not exist", path=path, line=v["lines_line"])
    if "normalForce" not in cdat:
        raise FormatError(
            "interaction file without CELL_DATA normalForce",
            path=path,
            column="normalForce",
            expected="exportInteractions(what=dict(normalForce='i.phys.normalForce', ...))",
        )
    fn = cdat["normalForce"][0]
    fs = cdat["shearForce"][0] if "shearForce" in cdat else None
    p1, p2 = pts[a], pts[b]
    branch = p2 - p1
    if spheres is None:
        raise MissingFieldError(
            "id1, id2",
            "matching VTK interactions to bodies",
            "the VTK interaction file has no ids: pass spheres= the exportSpheres file of the "
            "same step (and cell= in a periodic scene)",
        )
    sp = spheres.particles if isinstance(spheres, Frame) else spheres
    if not isinstance(sp, Particles):
        sp = read_vtk(spheres).particles
    c = _as_cell(cell)
    scale = float(np.max(np.abs(sp.position))) if len(sp) else 1.0
    tol = tolerance * scale
    wall_ids = np.array(sorted(wall_positions or {}), dtype=np.int64)
    wall_xyz = np.array([np.asarray(wall_positions[k], float) for k in wall_ids]).reshape(-1, 3)
    from scipy.spatial import cKDTree

    if c is not None:
        inv = np.linalg.inv(c.matrix)

        def frac(x):
            s = np.mod((x - c.origin) @ inv, 1.0)
            return np.where(s >= 1.0, 0.0, s)

        tree = cKDTree(frac(sp.position), boxsize=1.0)
        ftol = tol / float(np.min(np.linalg.norm(c.matrix, axis=1)))
        q = lambda x: tree.query(frac(x), distance_upper_bound=ftol)  # noqa: E731
    else:
        tree = cKDTree(sp.position)
        q = lambda x: tree.query(x, distance_upper_bound=tol)  # noqa: E731

    def match(x, which):
        d, k = q(x)
        hit = np.isfinite(d)
        ids = np.full(len(x), -1, np.int64)
        ids[hit] = sp.ids[k[hit]]
        wall = np.full(len(x), -1, np.int64)
        if len(wall_ids):
            dw = np.linalg.norm(x[:, None, :] - wall_xyz[None, :, :], axis=2)
            kw = np.argmin(dw, axis=1)
            isw = dw[np.arange(len(x)), kw] <= tol
            wall[isw] = wall_ids[kw[isw]]
        bad = (ids < 0) & (wall < 0)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            hint = "pass cell= (the periodic cell) " if c is None else ""
            raise FormatError(
                f"line end {x[i].tolist()} matches no sphere of spheres= and no wall; "
                f"{hint}or wall_positions= for walls",
                path=path,
                line=v["points_line"] + 2 * i + which,
                expected=f"a sphere centre within {tol:g}",
            )
        return ids, wall

    i1, w1 = match(p1, 0)
    i2, w2 = match(p2, 1)
    f = fn + fs if fs is not None else None
    isw = (w1 >= 0) | (w2 >= 0)
    ss = ~isw
    vol = c.volume if c is not None else volume
    lb = np.linalg.norm(branch, axis=1)
    n = branch / np.where(lb > 0, lb, 1.0)[:, None]
    try:
        cs = ContactSet(
            i1[ss],
            i2[ss],
            branch[ss],
            n[ss],
            force=None if f is None else f[ss],
            normal_force=None if f is not None else np.einsum("ij,ij->i", fn[ss], n[ss]),
            volume=vol,
            dim=3,
            normalize=True,
        )
    except ContactDataError as exc:
        raise FormatError(
            str(exc),
            path=path,
            line=None if exc.index is None else v["points_line"] + 2 * int(np.flatnonzero(ss)[exc.index]),
        ) from None
    wc = None
    if isw.any():
        if f is None:
            raise MissingFieldError("shearForce", "the wall contacts", "export shearForce in the interaction file")
        wall_is_1 = w1[isw] >= 0
        s = np.where(wall_is_1, -1.0, 1.0)[:, None]
        xs = np.where(wall_is_1[:, None], p2[isw], p1[isw])
        xw = np.where(wall_is_1[:, None], p1[isw], p2[isw])
        bw = (xw - xs) if wall_branch == "wall_position" else None
        wc = WallContacts(
            particle=np.where(wall_is_1, i2[isw], i1[isw]),
            wall=np.where(wall_is_1, w1[isw], w2[isw]),
            normal=-s * n[isw],
            force=s * f[isw],
            branch=bw,
        )
    md = {
        "source": "YADE VTKExporter.exportInteractions",
        "path": path,
        "precision": 6,
        "ids": "matched to the sphere file by position",
        "normal": "l/|l| (no normal in the file)",
        "wall_branch": wall_branch,
    }
    return Frame(cs, particles=sp, cell=c, wall_contacts=wc, metadata=md)


# ---------------------------------------------------------------- XML VTK
def sniff_vtu(path: str, head: bytes) -> bool:
    """True for an XML VTK UnstructuredGrid (``VTKRecorder``)."""
    h = _gunzip_head(head)
    return h.lstrip().startswith(b"<?xml") and b"<VTKFile" in h and b"UnstructuredGrid" in h


def read_vtu(path, *, cell=None) -> Frame:
    """Read ``VTKRecorder`` sphere output (``.vtu``, gzipped or not) through meshio.

    Particles only: ``Points`` (Float32, wrapped in the periodic cell),
    ``radii``, ``id``, ``linVelVec``, ``angVelVec``.  Needs the optional extra
    ``granfabric[vtk]`` (meshio).
    """
    path = os.fspath(path)
    try:
        import meshio
    except ImportError:
        raise ImportError("reading VTKRecorder .vtu files needs meshio: pip install 'granfabric[vtk]'") from None
    import tempfile

    raw = "\n".join(_load(path))
    with tempfile.TemporaryDirectory() as tmp:
        plain = os.path.join(tmp, "recorder.vtu")
        with open(plain, "w", encoding="utf-8") as fh:
            fh.write(raw)
        try:
            mesh = meshio.read(plain, file_format="vtu")
        except Exception as exc:  # meshio raises assorted types on malformed XML
            raise FormatError(
                f"meshio cannot read it ({type(exc).__name__}: {exc})", path=path, expected="a VTKRecorder .vtu file"
            ) from None
    pd_ = mesh.point_data
    for need in ("radii", "id"):
        if need not in pd_:
            raise FormatError(
                f"no point data {need!r} (is this the 'spheres' recorder with 'id'?)",
                path=path,
                column=need,
                expected="VTKRecorder(recorders=['spheres', 'id', ...])",
            )
    ids = np.asarray(pd_["id"], float).ravel()
    if (ids != np.round(ids)).any():
        raise FormatError("non-integer id", path=path, column="id")
    get = lambda k: np.asarray(pd_[k], np.float64) if k in pd_ else None  # noqa: E731
    try:
        particles = Particles(
            ids.astype(np.int64),
            np.asarray(mesh.points, np.float64),
            radius=np.asarray(pd_["radii"], np.float64).ravel(),
            velocity=get("linVelVec"),
            angular_velocity=get("angVelVec"),
        )
    except ContactDataError as exc:
        raise FormatError(str(exc), path=path, column=exc.field) from None
    return _spheres_only(
        particles=particles,
        cell=_as_cell(cell),
        metadata={
            "source": "YADE VTKRecorder spheres",
            "path": path,
            "precision": "points Float32, other fields Float64",
        },
    )
