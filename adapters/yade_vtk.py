"""YADE's VTK exporters: legacy VTK of ``VTKExporter`` and XML ``.vtu`` of ``VTKRecorder``.

What is read
------------
* **Legacy VTK of ``VTKExporter``** (format ``yade-vtk``): ``exportSpheres``
  (POINTS, ``radius``, ``id``, ``vel``), ``exportInteractions`` (two points
  per interaction, ``normalForce``, ``shearForce``) and
  ``exportPeriodicCell`` (one hexahedron).  An ``exportContactPoints`` file
  (``-cps-`` in its name, or points without ``radius`` and ``id``) is
  recognised and refused by name: it holds contact points only.
* **XML VTK of ``VTKRecorder``** (format ``yade-vtu``, ``.vtu``): the
  ``spheres`` recorder (``radii``, ``id``, ``linVelVec``, ``angVelVec``),
  read through meshio (optional extra ``granfabric[vtk]``).

Both are also read by :func:`granfabric.adapters.yade.read` (format
``yade``), which tells YADE's files apart by their content, and the
functions are re-exported by :mod:`granfabric.adapters.yade`.

Conventions (verified on ``reference_data/yade``, YADE 2023.02a; see its README)
--------------------------------------------------------------------------------
* YADE's own exporters print 6 significant digits; ``VTKExporter`` writes
  positions **wrapped** into the periodic cell.  The VTK interaction file
  has no ids: its line ends are the wrapped body 1 and the image of body 2
  touching it, so ids are found by matching the ends to a sphere file of
  the same step (``spheres=``, with ``cell=`` for periodic scenes and
  ``wall_positions=`` for walls).
* Branch vectors are ``second point - first point``, normals ``l/|l|``
  (the file has none), forces ``normalForce + shearForce``: the force **on
  body 2 by body 1**, granfabric's ``f`` as it stands.
* Sphere-wall interactions go to ``frame.wall_contacts`` as in
  :mod:`granfabric.adapters.yade`; the file has no contact points, so wall
  contacts from VTK have no ``branch`` unless ``wall_branch="wall_position"``.

Interaction files with ids
--------------------------
``exportInteractions(what=dict(id1='i.id1', id2='i.id2', ...))`` writes the
ids as CELL_DATA; with them the ids come from the file and no sphere file is
needed.  Optional arrays used when present: ``normal`` (``i.geom.normal``,
instead of ``l/|l|``), ``contactPoint`` (``i.geom.contactPoint``: the contact
points, and the branch of wall contacts, sphere centre -> contact point, the
default ``wall_branch="contact_point"``) and ``cellDist`` (integer image
shifts, counted in the metadata; the line ends already include them).  Walls
are the ids missing from ``spheres=`` when given, else the keys of
``wall_positions=``, else (with ``normal`` and ``contactPoint``) the bodies
whose line-end centre lies off the line of a contact point along its normal,
by more than :data:`ALIGN_TOLERANCE` (a sphere's centre is on it), else none
when ``cell=`` is given.  Wall centres are the line ends of the walls, so
``volume="walls"`` gives the box between six walls from the file alone.
Ids above :data:`MAX_VTK_ID` are refused (``%g`` prints 6 digits).
"""

from __future__ import annotations

import os
import re
from collections.abc import Mapping

import numpy as np

from granfabric.contacts import Cell, ContactSet, Frame, Particles, WallContacts
from granfabric.errors import ContactDataError, FormatError, MissingFieldError, OptionError

from ._frames import particles_only
from ._strict import MAX_COORDINATE, check_magnitude, parse_count, parse_floats, read_bounded
from ._text import unpack_head

_COUNT_RE = re.compile(r"[0-9]+", re.ASCII)
_INT_RE = re.compile(r"[+-]?[0-9]+", re.ASCII)

#: Longest line of a .vtu file (inline base64 arrays are one line each).
_VTU_MAX_LINE = 1 << 26
#: The periodic cell's eight vertices must agree to this fraction of its largest coordinate (6 digits).
_CELL_TOLERANCE = 1e-5
#: Sphere positions of a periodic scene must lie in the cell to this fraction of each edge
#: (VTKExporter writes them wrapped; 6 digits).
_WRAP_TOLERANCE = 1e-3

__all__ = ["ALIGN_TOLERANCE", "MAX_VTK_ID", "read_periodic_cell", "read_vtk", "read_vtu", "sniff_vtk", "sniff_vtu"]


# -------------------------------------------------------------- legacy VTK
def sniff_vtk(path: str, head: bytes) -> bool:
    """True for a legacy VTK file (``# vtk DataFile``)."""
    return unpack_head(head).lstrip().startswith(b"# vtk DataFile")


_WS = np.zeros(256, bool)
_WS[np.frombuffer(b" \t\n\r\x0b\x0c", np.uint8)] = True


class _Tokens:
    """The whitespace tokens of a legacy VTK file's body, each with its 1-based line, found without a loop."""

    def __init__(self, body: bytes, first_line: int, path: str) -> None:
        self.path = path
        arr = np.frombuffer(body, np.uint8)  # ASCII: checked over the whole file by _parse_vtk
        ws = _WS[arr]
        starts = np.flatnonzero(~ws & np.concatenate(([True], ws[:-1])))
        self.tokens = body.split()
        self.lines = first_line + np.searchsorted(np.flatnonzero(arr == 10), starts)
        self.end_line = first_line + body.count(b"\n")
        self.i = 0

    def keyword_line(self) -> tuple[list[str], int] | None:
        """The tokens of the line at the cursor (decoded) and its number, or None at the end."""
        if self.i >= len(self.tokens):
            return None
        ln = int(self.lines[self.i])
        end = int(np.searchsorted(self.lines, ln, side="right"))
        out = [t.decode("ascii") for t in self.tokens[self.i : end]]
        self.i = end
        return out, ln

    def numbers(self, count: int, what: str) -> tuple[np.ndarray, np.ndarray]:
        """The next ``count`` tokens as finite floats, and the line of each."""
        have = len(self.tokens) - self.i
        if have < count:
            raise FormatError(
                f"file ends inside {what}: {have} of {count} values",
                path=self.path,
                line=self.end_line + 1,
                expected=f"{count} values",
            )
        j = self.i
        toks = self.tokens[j : j + count]
        vals, bad, reason = parse_floats(toks)
        if bad is not None:
            raise FormatError(
                f"{reason} value {toks[bad].decode('ascii')!r}",
                path=self.path,
                line=int(self.lines[j + bad]),
                column=what,
            )
        self.i = j + count
        return vals, self.lines[j : j + count]


def _ints(vals: np.ndarray, lines: np.ndarray, path: str, what: str, *, low: int = -(2**53)) -> np.ndarray:
    """Values that must be exact integers in ``[low, 2**53]`` as int64."""
    bad = ~((vals == np.round(vals)) & (vals >= low) & (vals <= 2**53))
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise FormatError(
            f"{float(vals[i])!r} is not an integer in [{low}, 2**53]", path=path, line=int(lines[i]), column=what
        )
    return vals.astype(np.int64)


def _refuse_duplicate_pairs(b1: np.ndarray, b2: np.ndarray, path: str, line_of) -> None:
    """Refuse an interaction listed twice (the same two body ids, in either order), naming its second line."""
    if len(b1) < 2:
        return
    key = np.stack([np.minimum(b1, b2), np.maximum(b1, b2)], axis=1)
    _, first, counts = np.unique(key, axis=0, return_index=True, return_counts=True)
    if (counts == 1).all():
        return
    seen = np.zeros(len(b1), bool)
    seen[first] = True
    i = int(np.flatnonzero(~seen)[0])
    raise FormatError(
        f"duplicated interaction between bodies {key[i, 0]} and {key[i, 1]}",
        path=path,
        line=int(line_of(i)),
        expected="each interaction once",
    )


def _parse_vtk(path) -> dict:
    data = read_bounded(path)
    if not data.isascii():
        i = next(k for k, byte in enumerate(data) if byte > 127)
        raise FormatError(
            f"non-ASCII byte in a legacy VTK file (0x{data[i]:02x} at byte {i})",
            path=path,
            line=data[:i].count(b"\n") + 1,
            expected="an ASCII legacy VTK file",
        )
    if data and not data.endswith(b"\n"):
        raise FormatError(
            "the file ends inside a line (no line end after the last line): cut short?",
            path=path,
            line=data.count(b"\n") + 1,
            expected="a line end after every line, as VTKExporter writes",
        )
    parts = data.split(b"\n", 3)
    if not parts[0].lstrip().startswith(b"# vtk DataFile"):
        raise FormatError("not a legacy VTK file", path=path, line=1, expected="'# vtk DataFile Version ...'")
    if len(parts) < 4 or parts[2].strip() != b"ASCII":
        raise FormatError("only ASCII legacy VTK is read", path=path, line=3, expected="ASCII")
    tk = _Tokens(parts[3], 4, path)
    out: dict = {"point_data": {}, "cell_data": {}}
    section = None
    while True:
        got = tk.keyword_line()
        if got is None:
            break
        head, ln = got
        kw = head[0].upper()
        arg = head[1] if len(head) > 1 else None
        if kw == "DATASET":
            out["dataset"] = arg or ""
            out["dataset_line"] = ln
        elif kw == "POINTS":
            np_ = parse_count(arg, path, ln, "POINTS")
            if len(head) != 3:
                raise FormatError(
                    "POINTS line without its data type" if len(head) < 3 else "POINTS line with more than a type",
                    path=path,
                    line=ln,
                    expected="POINTS n double",
                )
            vals, lines = tk.numbers(3 * np_, "POINTS")
            out["points"] = vals.reshape(np_, 3)
            out["points_lines"] = lines[0::3]
            out["points_line"] = ln
        elif kw in ("LINES", "CELLS", "POLYGONS", "VERTICES"):
            nc = parse_count(arg, path, ln, kw)
            size = parse_count(head[2] if len(head) > 2 else None, path, ln, f"{kw} size")
            vals, lines = tk.numbers(size, kw)
            out[kw.lower()] = _ints(vals, lines, path, kw, low=0)
            out[kw.lower() + "_lines"] = lines
            out[kw.lower() + "_line"] = ln
            out[kw.lower() + "_n"] = nc
        elif kw == "CELL_TYPES":
            vals, lines = tk.numbers(parse_count(arg, path, ln, kw), kw)
            out["cell_types"] = _ints(vals, lines, path, kw, low=0)
            out["cell_types_line"] = ln
        elif kw in ("POINT_DATA", "CELL_DATA"):
            section = "point_data" if kw == "POINT_DATA" else "cell_data"
            out[section + "_n"] = parse_count(arg, path, ln, kw)
            out[section + "_line"] = ln
            _check_data_count(out, section, path)
        elif kw in ("SCALARS", "VECTORS"):
            if section is None:
                raise FormatError(f"{kw} before POINT_DATA/CELL_DATA", path=path, line=ln)
            if arg is None or len(head) < 3:
                raise FormatError(f"{kw} without a name and a type", path=path, line=ln, expected=f"{kw} name type")
            name = arg
            if name in out[section]:
                raise FormatError(f"{kw} {name!r} appears twice in {section.upper()}", path=path, line=ln)
            ncomp = 3
            if kw == "SCALARS":
                ncomp = parse_count(head[3], path, ln, f"SCALARS {name} components") if len(head) > 3 else 1
                if not 1 <= ncomp <= 4:
                    raise FormatError(
                        f"SCALARS {name} with {ncomp} components", path=path, line=ln, expected="1 to 4 components"
                    )
                got = tk.keyword_line()
                if got is None or got[0][0] != "LOOKUP_TABLE":
                    raise FormatError(
                        f"SCALARS {name} without LOOKUP_TABLE", path=path, line=ln + 1 if got is None else got[1]
                    )
            m = out[section + "_n"]
            vals, lines = tk.numbers(m * ncomp, name)
            out[section][name] = _Array(vals.reshape(m, ncomp) if ncomp > 1 else vals, lines[0::ncomp], kw, ncomp, ln)
        else:
            raise FormatError(
                f"unexpected keyword {head[0]!r}",
                path=path,
                line=ln,
                expected="DATASET, POINTS, LINES, CELLS, CELL_TYPES, POINT_DATA, CELL_DATA, SCALARS, VECTORS",
            )
    if "points" not in out:
        raise FormatError("no POINTS section", path=path, expected="POINTS n double")
    for section in ("point_data", "cell_data"):
        _check_data_count(out, section, path)
    return out


def _check_data_count(out: dict, section: str, path: str) -> None:
    """POINT_DATA must count the points, CELL_DATA the cells (when both are known)."""
    if section == "point_data":
        n = len(out["points"]) if "points" in out else None
    else:
        n = out.get("lines_n", out.get("cells_n"))
    if section + "_n" in out and n is not None and out[section + "_n"] != n:
        raise FormatError(
            f"{section.upper()} {out[section + '_n']} for {n} {'points' if section == 'point_data' else 'cells'}",
            path=path,
            line=out[section + "_line"],
            expected=f"{section.upper()} {n}",
        )


class _Array:
    """One SCALARS or VECTORS array of a legacy VTK file: values, line of each tuple, kind, components, header line."""

    def __init__(self, values, lines, kind, ncomp, line) -> None:
        self.values, self.lines, self.kind, self.ncomp, self.line = values, lines, kind, ncomp, line


def _field(v: dict, section: str, name: str, path: str, ncomp: int) -> _Array:
    """The array ``name`` of ``section``, which must have ``ncomp`` components."""
    arr = v[section][name]
    if arr.ncomp != ncomp:
        want = "SCALARS with one component" if ncomp == 1 else f"{ncomp} components (VECTORS)"
        raise FormatError(
            f"{arr.kind} {name!r} has {arr.ncomp} components", path=path, line=arr.line, column=name, expected=want
        )
    return arr


def read_periodic_cell(path) -> Cell:
    """The periodic cell of ``VTKExporter.exportPeriodicCell`` (one hexahedron, 6 digits)."""
    path = os.fspath(path)
    v = _parse_vtk(path)
    p = v["points"]
    if v.get("dataset") != "UNSTRUCTURED_GRID" or p.shape != (8, 3):
        raise FormatError(
            "not a periodic-cell file: expected one hexahedron of 8 points", path=path, line=v.get("points_line")
        )
    check_magnitude(p, path, lambda i: int(v["points_lines"][i]), "POINTS")
    cells = v.get("cells")
    if cells is None or v.get("cells_n") != 1 or cells.tolist() != [8, *range(8)]:
        raise FormatError(
            "not a periodic-cell file: CELLS is not the one hexahedron '8 0 1 2 3 4 5 6 7'",
            path=path,
            line=v.get("cells_line"),
            expected="CELLS 1 9 / 8 0 1 2 3 4 5 6 7",
        )
    types = v.get("cell_types")
    if types is None or types.tolist() != [12]:
        raise FormatError(
            "not a periodic-cell file: CELL_TYPES is not one hexahedron (12)",
            path=path,
            line=v.get("cell_types_line"),
            expected="CELL_TYPES 1 / 12",
        )
    # VTKExporter's vertex order: 4 = origin, 7 = a, 5 = b, 0 = c; the other four are sums of them
    o = p[4]
    m = np.array([p[7] - o, p[5] - o, p[0] - o])
    a, b, c = m
    corner = np.array([c, b + c, a + b + c, a + c, 0 * a, b, a + b, a]) + o
    off = np.abs(p - corner).max(axis=1)
    tol = _CELL_TOLERANCE * float(np.abs(p).max())
    if not (off <= tol).all():
        k = int(np.flatnonzero(~(off <= tol))[0])
        raise FormatError(
            f"vertex {k} of the periodic cell is {off[k]:.3g} from the corner the others give "
            f"(tolerance {tol:.3g}): the cell's points contradict each other",
            path=path,
            line=int(v["points_lines"][k]),
            column="POINTS",
        )
    try:
        return Cell(m, origin=o)
    except ContactDataError as exc:
        raise FormatError(f"not a periodic cell: {exc}", path=path, line=v["points_line"]) from None


def _as_cell(cell, dim=3):
    if cell is None or isinstance(cell, Cell):
        return cell
    return read_periodic_cell(cell)


def _check_wrapped(x: np.ndarray, c: Cell, spheres) -> None:
    """Sphere positions of a periodic scene must lie in the cell (VTKExporter wraps them)."""
    s = np.linalg.solve(c.matrix.T, (x - c.origin).T).T
    inside = ((s >= -_WRAP_TOLERANCE) & (s <= 1 + _WRAP_TOLERANCE)).all(axis=1)
    if not inside.all():
        i = int(np.flatnonzero(~inside)[0])
        where = spheres if isinstance(spheres, (str, os.PathLike)) else None
        msg = (
            f"sphere {i} at {x[i].tolist()} is outside the periodic cell (fractional {s[i].round(4).tolist()}): "
            "VTKExporter writes positions wrapped into the cell, so the sphere file and the cell disagree"
        )
        if where is None:
            raise OptionError(msg, option="spheres", value=spheres)
        raise FormatError(msg, path=os.fspath(where), column="POINTS", expected="positions in the cell")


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
        *wrapped* positions and ids) of the same step.  Needed when the
        interaction file has no ids (``id1``/``id2`` CELL_DATA); with ids, it
        gives the particles and tells the walls (ids not among them).
    cell : Cell or path-like, optional
        The periodic cell (or the ``exportPeriodicCell`` file): needed for a
        periodic scene to wrap the image of body 2 back onto a sphere; its
        volume is the control volume.
    wall_positions : mapping id -> (3,), optional
        Positions of the walls (``State.pos``): line ends at one of them are
        sphere-wall interactions, read into ``frame.wall_contacts``.
    wall_branch : {None, "wall_position", "contact_point"}
        Without contact points in the file, wall contacts carry no branch
        vector (the stress with them raises MissingFieldError) unless
        ``"wall_position"`` (YADE's ``getStress`` choice).  A file with
        ``contactPoint`` takes ``"contact_point"`` by default.
    volume : float or "walls", optional
        Control volume of an aperiodic scene; ``"walls"``: the box between
        six axis-aligned walls, from the wall centres of a file with ids.
    tolerance : float
        Matching tolerance relative to the largest coordinate (the file has 6 digits).

    Notes
    -----
    Branch vectors are ``second point - first point`` (image-resolved by
    YADE), normals ``l/|l|``, forces ``normalForce + shearForce`` (on body
    2).  A file without ``shearForce`` gives normal forces only, and the
    quantities that need tangential forces raise MissingFieldError.

    Raises
    ------
    FormatError
        Naming the file and line: a malformed file; a count (``POINTS n``,
        ``POINT_DATA n``, ``SCALARS name type k``) that is not a
        non-negative ASCII integer or disagrees with the data; a value
        outside the ASCII decimal grammar (``1_000``, non-ASCII digits) or
        not finite; an id or a LINES index that is not an exact integer in
        range; an array with the wrong number of components; a coordinate
        beyond 1e100; a line longer than 1 MiB; line ends that match no
        sphere or wall; with ids: an id above :data:`MAX_VTK_ID`, ``id1``
        without ``id2``, a sphere-sphere branch not along its normal, a
        wall with two positions, an interaction between two walls.
    MissingFieldError
        An interaction file without ids and without ``spheres=``; one with
        ids but neither ``normal`` and ``contactPoint`` nor ``spheres=``,
        ``wall_positions=`` or ``cell=`` to tell the walls; wall contacts
        without ``shearForce``.
    OptionError
        ``wall_branch`` other than None or ``"wall_position"`` (or
        ``"contact_point"`` for a file with ``contactPoint``); ``spheres=``
        particles with positions beyond 1e100.
    """
    path = os.fspath(path)

    def bad_branch():
        return OptionError(
            f"wall_branch must be one of None, 'wall_position' (no contact points in VTK); got {wall_branch!r}",
            option="wall_branch",
            value=wall_branch,
            choices=(None, "wall_position"),
        )

    if wall_branch not in (None, "wall_position", "contact_point"):
        raise bad_branch()
    v = _parse_vtk(path)
    ds = v.get("dataset")
    pdat, cdat = v["point_data"], v["cell_data"]
    if ds == "UNSTRUCTURED_GRID":
        c = read_periodic_cell(path)
        return particles_only(
            c.volume, cell=c, metadata={"source": "YADE VTKExporter.exportPeriodicCell", "path": path, "precision": 6}
        )
    if ds != "POLYDATA":
        raise FormatError(
            f"DATASET {ds}",
            path=path,
            line=v.get("dataset_line"),
            expected="POLYDATA (exportSpheres, exportInteractions)",
        )
    if "lines" not in v and "radius" not in pdat and ("-cps-" in os.path.basename(path) or "id" not in pdat):
        raise FormatError(
            f"a contact-point file (VTKExporter.exportContactPoints: {len(v['points'])} points, "
            f"POINT_DATA {', '.join(sorted(pdat)) or 'none'}): it has no bodies, ids or forces to read; "
            "read the interactions file (exportInteractions) with spheres=, or yade_export's files",
            path=path,
            expected="exportSpheres or exportInteractions output",
        )
    if "lines" not in v:  # spheres
        for need in ("radius", "id"):
            if need not in pdat:
                raise FormatError(
                    f"sphere file without POINT_DATA {need!r}",
                    path=path,
                    column=need,
                    expected="exportSpheres(what=dict(id='b.id', ...)) for ids",
                )
        ida = _field(v, "point_data", "id", path, 1)
        ids = _ints(ida.values, ida.lines, path, "id")
        order = np.argsort(ids, kind="stable")
        same = np.flatnonzero(ids[order][1:] == ids[order][:-1])
        if same.size:
            i = int(order[same + 1].min())
            raise FormatError(f"id {ids[i]} appears more than once", path=path, line=int(ida.lines[i]), column="id")
        rad = _field(v, "point_data", "radius", path, 1)
        vel = _field(v, "point_data", "vel", path, 3).values if "vel" in pdat else None
        check_magnitude(v["points"], path, lambda i: int(v["points_lines"][i]), "POINTS")
        try:
            particles = Particles(ids, v["points"], radius=rad.values, velocity=vel)
        except ContactDataError as exc:
            rows = {"radius": rad.lines, "ids": ida.lines}.get(exc.field or "", v["points_lines"])
            line = None if exc.index is None else int(rows[exc.index])
            raise FormatError(str(exc), path=path, line=line, column=exc.field) from None
        c = _as_cell(cell)
        return particles_only(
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
        bad = np.flatnonzero(conn[0::3] != 2)
        line = int(v["lines_lines"][3 * bad[0]]) if bad.size else v["lines_line"]
        raise FormatError("LINES are not all two-point lines", path=path, line=line, expected="'2 a b' per line")
    a, b = conn[1::3], conn[2::3]
    pts = v["points"]
    out_of_range = (a >= len(pts)) | (b >= len(pts))
    if out_of_range.any():
        i = int(np.flatnonzero(out_of_range)[0])
        raise FormatError(
            f"LINES name a point that does not exist ({len(pts)} points)",
            path=path,
            line=int(v["lines_lines"][3 * i]),
            column="LINES",
        )
    if "normalForce" not in cdat:
        raise FormatError(
            "interaction file without CELL_DATA normalForce",
            path=path,
            column="normalForce",
            expected="exportInteractions(what=dict(normalForce='i.phys.normalForce', ...))",
        )
    fn = _field(v, "cell_data", "normalForce", path, 3).values
    fs = _field(v, "cell_data", "shearForce", path, 3).values if "shearForce" in cdat else None
    check_magnitude(pts, path, lambda i: int(v["points_lines"][i]), "POINTS")
    if wall_branch == "contact_point" and "contactPoint" not in cdat:
        raise bad_branch()
    p1, p2 = pts[a], pts[b]
    if "id1" in cdat or "id2" in cdat:
        return _read_with_ids(
            v, path, p1, p2, fn, fs, spheres, cell, wall_positions, wall_branch, volume, v["points_lines"][0::2]
        )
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
    elif not (np.abs(sp.position) <= MAX_COORDINATE).all():
        raise OptionError(
            f"spheres= has positions beyond {MAX_COORDINATE:g} (distances would overflow)",
            option="spheres",
            value=spheres,
        )
    c = _as_cell(cell)
    if c is not None and len(sp):
        _check_wrapped(sp.position, c, spheres)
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
        both = (ids >= 0) & (wall >= 0)
        if both.any():
            i = int(np.flatnonzero(both)[0])
            raise FormatError(
                f"line end {x[i].tolist()} matches both sphere {ids[i]} and wall {wall[i]} (tolerance {tol:g}, "
                "from the largest sphere coordinate): the positions do not tell them apart",
                path=path,
                line=int(v["points_lines"][2 * i + which]),
            )
        bad = (ids < 0) & (wall < 0)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            hint = "pass cell= (the periodic cell) " if c is None else ""
            raise FormatError(
                f"line end {x[i].tolist()} matches no sphere of spheres= and no wall; "
                f"{hint}or wall_positions= for walls",
                path=path,
                line=int(v["points_lines"][2 * i + which]),
                expected=f"a sphere centre within {tol:g}",
            )
        return ids, wall

    i1, w1 = match(p1, 0)
    i2, w2 = match(p2, 1)
    _refuse_duplicate_pairs(
        np.where(w1 >= 0, w1, i1), np.where(w2 >= 0, w2, i2), path, lambda i: v["points_lines"][2 * i]
    )
    ww = (w1 >= 0) & (w2 >= 0)
    if ww.any():
        i = int(np.flatnonzero(ww)[0])
        raise FormatError(
            f"interaction between two walls ({w1[i]} and {w2[i]})",
            path=path,
            line=int(v["points_lines"][2 * i]),
            expected="sphere-sphere or sphere-wall interactions",
        )
    f = fn + fs if fs is not None else None
    isw = (w1 >= 0) | (w2 >= 0)
    ss = ~isw
    vol = c.volume if c is not None else volume
    lb = np.linalg.norm(branch, axis=1)
    n = branch / np.where(lb > 0, lb, 1.0)[:, None]
    bw = None
    wall_is_1 = w1[isw] >= 0
    if isw.any() and wall_branch == "wall_position":
        bw = np.where(wall_is_1[:, None], p1[isw], p2[isw]) - np.where(wall_is_1[:, None], p2[isw], p1[isw])
    cs, wc = _contact_sets(
        i1, i2, branch, n, f, fn, None, vol, ss, isw, wall_is_1, np.where(wall_is_1, w1[isw], w2[isw]), bw, path,
        lambda i: v["points_lines"][2 * i],
    )  # fmt: skip
    md = {
        "source": "YADE VTKExporter.exportInteractions",
        "path": path,
        "precision": 6,
        "ids": "matched to the sphere file by position",
        "normal": "l/|l| (no normal in the file)",
        "wall_branch": wall_branch,
    }
    return Frame(cs, particles=sp, cell=c, wall_contacts=wc, metadata=md)


def _contact_sets(id1, id2, branch, n, f, fn, cp, vol, ss, isw, wall_is_1, wid, bw, path, line_of):
    """The sphere-sphere ContactSet (rows ``ss``) and the WallContacts (rows ``isw``) of a VTK interaction file.

    ``f`` is the total force on body 2 (None without ``shearForce``: then
    only the normal forces ``fn``, and wall contacts are refused), ``n`` the
    unit normals, ``wall_is_1`` which end of each wall row is the wall,
    ``wid`` the wall ids, ``bw`` the wall contacts' branch vectors (or
    None); ``line_of(i)`` is the file line of row ``i``, named by a refused
    contact.
    """
    try:
        cs = ContactSet(
            id1[ss],
            id2[ss],
            branch[ss],
            n[ss],
            force=None if f is None else f[ss],
            normal_force=None if f is not None else np.einsum("ij,ij->i", fn[ss], n[ss]),
            contact_point=None if cp is None else cp[ss],
            volume=vol,
            dim=3,
            normalize=True,
        )
    except ContactDataError as exc:
        line = None if exc.index is None else int(line_of(int(np.flatnonzero(ss)[exc.index])))
        raise FormatError(str(exc), path=path, line=line) from None
    if not isw.any():
        return cs, None
    if f is None:
        raise MissingFieldError("shearForce", "the wall contacts", "export shearForce in the interaction file")
    s = np.where(wall_is_1, -1.0, 1.0)[:, None]
    wc = WallContacts(
        particle=np.where(wall_is_1, id2[isw], id1[isw]), wall=wid, normal=-s * n[isw], force=s * f[isw], branch=bw
    )
    return cs, wc


#: Largest sine of the angle between the branch vector and the normal of a sphere-sphere interaction in
#: a VTK file (6 significant digits), and between ``contactPoint - centre`` and the normal for the
#: sphere of a sphere-wall interaction.  A wall's centre is off that line unless the sphere sits in front
#: of it within this angle.
ALIGN_TOLERANCE = 1e-3

#: VTKExporter prints every number with ``%g`` (6 significant digits): ids from 10**6 on cannot be told apart.
MAX_VTK_ID = 999_999


def _sin2(u: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Squared sine of the angle between the rows of u and w (0 for zero rows)."""
    uu, ww, uw = (np.einsum("ij,ij->i", x, y) for x, y in ((u, u), (w, w), (u, w)))
    den = uu * ww
    return np.where(den > 0, 1.0 - uw * uw / np.where(den > 0, den, 1.0), 0.0)


def _read_with_ids(v, path, p1, p2, fn, fs, spheres, cell, wall_positions, wall_branch, volume, rows) -> Frame:
    """An exportInteractions file with ``id1``/``id2`` (and optionally ``normal``, ``contactPoint``, ``cellDist``).

    ``rows``: the line of each interaction's first point, for the messages.
    """
    cdat = v["cell_data"]
    for name in ("id1", "id2"):
        if name not in cdat:
            raise FormatError(
                f"interaction file with {'id2' if name == 'id1' else 'id1'} but without CELL_DATA {name!r}",
                path=path,
                column=name,
                expected="exportInteractions(what=dict(id1='i.id1', id2='i.id2', ...))",
            )
    arr = {k: _field(v, "cell_data", k, path, 1) for k in ("id1", "id2")}
    ids = {k: _ints(a.values, a.lines, path, k, low=0) for k, a in arr.items()}
    for k, x in ids.items():
        if len(x) and int(x.max()) > MAX_VTK_ID:
            i = int(np.argmax(x))
            raise FormatError(
                f"id {int(x[i])} of 10**6 or more: VTKExporter prints ids with 6 significant digits, so ids from "
                "10**6 on cannot be told apart; read yade_export's interaction table instead",
                path=path,
                line=int(arr[k].lines[i]),
                column=k,
            )
    id1, id2 = ids["id1"], ids["id2"]
    _refuse_duplicate_pairs(id1, id2, path, lambda i: rows[i])
    branch = p2 - p1
    nf = _field(v, "cell_data", "normal", path, 3) if "normal" in cdat else None
    cpf = _field(v, "cell_data", "contactPoint", path, 3) if "contactPoint" in cdat else None
    cdf = _field(v, "cell_data", "cellDist", path, 3) if "cellDist" in cdat else None
    cell_dist = _ints(cdf.values.ravel(), np.repeat(cdf.lines, 3), path, "cellDist").reshape(-1, 3) if cdf else None
    c = _as_cell(cell)
    sp = None
    if spheres is not None:
        sp = spheres.particles if isinstance(spheres, Frame) else spheres
        if not isinstance(sp, Particles):
            sp = read_vtk(spheres).particles
    # ---- which bodies are walls
    how: str
    if sp is not None:
        wall = {k: ~np.isin(x, sp.ids) for k, x in (("id1", id1), ("id2", id2))}
        how = "ids not among the spheres of spheres="
    elif wall_positions:
        keys = np.array(sorted(wall_positions), dtype=np.int64)
        wall = {"id1": np.isin(id1, keys), "id2": np.isin(id2, keys)}
        how = "the ids of wall_positions="
    elif c is not None:
        wall = {"id1": np.zeros(len(id1), bool), "id2": np.zeros(len(id2), bool)}
        how = "none (a periodic scene)"
    elif nf is not None and cpf is not None:
        # a sphere's centre lies on the line of the contact point along the normal, a wall's centre does not
        n = nf.values
        off = _sin2(cpf.values - p1, n) > ALIGN_TOLERANCE**2
        off2 = _sin2(cpf.values - p2, n) > ALIGN_TOLERANCE**2
        walls = np.union1d(id1[off], id2[off2])
        wall = {"id1": np.isin(id1, walls), "id2": np.isin(id2, walls)}
        how = "bodies whose centre is off the line of a contact point along its normal"
    else:
        raise MissingFieldError(
            "normal, contactPoint",
            "telling walls from spheres in a VTK interaction file",
            "export normal='i.geom.normal' and contactPoint='i.geom.contactPoint' too, or pass spheres= (the "
            "exportSpheres file) or wall_positions=",
        )
    both = wall["id1"] & wall["id2"]
    if both.any():
        i = int(np.flatnonzero(both)[0])
        raise FormatError(
            f"interaction between bodies {id1[i]} and {id2[i]}, neither of which is a sphere ({how})",
            path=path,
            line=int(rows[i]),
        )
    isw = wall["id1"] | wall["id2"]
    ss = ~isw
    # ---- wall centres from the line ends (every line end of a body is that body's State.pos)
    wall_pos: dict[int, np.ndarray] = {}
    for w_ids, w_mask, pts in ((id1, wall["id1"], p1), (id2, wall["id2"], p2)):
        for k in np.flatnonzero(w_mask):
            wid = int(w_ids[k])
            if wid not in wall_pos:
                wall_pos[wid] = pts[k]
            elif not np.array_equal(wall_pos[wid], pts[k]):
                raise FormatError(
                    f"wall {wid} has two positions, {wall_pos[wid].tolist()} and {pts[k].tolist()}",
                    path=path,
                    line=int(rows[k]),
                )
    if wall_positions:
        wall_pos = {int(k): np.asarray(x, float) for k, x in wall_positions.items()} | {
            k: x for k, x in wall_pos.items() if k not in wall_positions
        }
    # ---- volume
    if isinstance(volume, str):
        if volume != "walls":
            raise OptionError(f"volume must be a number or 'walls'; got {volume!r}", option="volume", value=volume)
        if c is not None:
            raise FormatError("volume='walls' in a periodic scene (its volume is the cell's)", path=path)
        from .yade import _box_from_walls

        vol, _normals = _box_from_walls(wall_pos, path)
    else:
        vol = c.volume if c is not None else volume
    # ---- normals: the file's (unit to 6 digits), else l/|l|
    lb = np.linalg.norm(branch, axis=1)
    n = nf.values / np.linalg.norm(nf.values, axis=1)[:, None] if nf is not None else branch / lb[:, None]
    if nf is not None:
        off = ss & (_sin2(branch, n) > ALIGN_TOLERANCE**2)
        if off.any():
            i = int(np.flatnonzero(off)[0])
            hint = "" if cell_dist is None else f" (cellDist {cell_dist[i].tolist()})"
            raise FormatError(
                f"sphere-sphere interaction {id1[i]}-{id2[i]}: the branch vector between its line ends is not "
                f"along its normal{hint}; are walls among the bodies? ({how})",
                path=path,
                line=int(rows[i]),
            )
    f = fn + fs if fs is not None else None
    cp = cpf.values if cpf is not None else None
    branch_rule = wall_branch or ("contact_point" if cp is not None else None)
    wall_is_1 = wall["id1"][isw]
    wid = np.where(wall_is_1, id1[isw], id2[isw])
    xs = np.where(wall_is_1[:, None], p2[isw], p1[isw])
    bw = None
    if branch_rule == "contact_point" and cp is not None:
        bw = cp[isw] - xs
    elif branch_rule == "wall_position":
        bw = np.array([wall_pos[int(k)] for k in wid]).reshape(-1, 3) - xs
    cs, wc = _contact_sets(id1, id2, branch, n, f, fn, cp, vol, ss, isw, wall_is_1, wid, bw, path, lambda i: rows[i])
    if sp is not None:
        missing = ~np.isin(np.concatenate([cs.id1, cs.id2]), sp.ids)
        if missing.any():  # cannot happen: non-sphere ids are walls; kept as a guard of the rule above
            raise FormatError("a contact names a body missing from spheres=", path=path)
    md = {
        "source": "YADE VTKExporter.exportInteractions",
        "path": path,
        "precision": 6,
        "ids": "id1, id2 of the file",
        "normal": "the file's normal" if nf is not None else "l/|l| (no normal in the file)",
        "walls": how,
        "wall_positions": {k: x.tolist() for k, x in sorted(wall_pos.items())},
        "wall_branch": branch_rule if isw.any() else wall_branch,
    }
    if cell_dist is not None:
        md["cell_dist_nonzero"] = int(np.count_nonzero(cell_dist[ss].any(axis=1)))
    return Frame(cs, particles=sp, cell=c, wall_contacts=wc, metadata=md)


# ---------------------------------------------------------------- XML VTK
def sniff_vtu(path: str, head: bytes) -> bool:
    """True for an XML VTK UnstructuredGrid (``VTKRecorder``)."""
    h = unpack_head(head)
    return h.lstrip().startswith(b"<?xml") and b"<VTKFile" in h and b"UnstructuredGrid" in h


def _xml_error(raw: bytes) -> tuple[int | None, str]:
    """The line and message of the XML error in ``raw`` (meshio's ReadError drops them), or (None, "")."""
    import xml.etree.ElementTree as ET

    try:
        ET.fromstring(raw)
    except ET.ParseError as exc:
        return exc.position[0], str(exc).split(": line")[0]
    return None, ""


_VTU_INT_RANGE = {
    "Int8": (-(2**7), 2**7 - 1),
    "UInt8": (0, 2**8 - 1),
    "Int16": (-(2**15), 2**15 - 1),
    "UInt16": (0, 2**16 - 1),
    "Int32": (-(2**31), 2**31 - 1),
    "UInt32": (0, 2**32 - 1),
    "Int64": (-(2**63), 2**63 - 1),
    "UInt64": (0, 2**64 - 1),
}
_VTU_FLOAT_TYPES = {"Float32": np.float32, "Float64": np.float64}


def _check_vtu_ascii(raw: bytes, path: str) -> None:
    """Check the inline ASCII arrays of a .vtu file before meshio reads it (meshio takes Python's numbers).

    The ``Piece`` counts and ``NumberOfComponents`` must be ASCII integers;
    every ``format="ascii"`` DataArray must hold exactly its number of
    tuples (``NumberOfPoints`` for ``PointData`` and ``Points``,
    ``NumberOfCells`` for ``CellData``, ``offsets`` and ``types``, the last
    offset for ``connectivity``) times its components, each an ASCII decimal
    of the declared type, finite in it (a Float32 value beyond float32 is
    refused); offsets must increase and connectivity name existing points.
    Binary and appended arrays are left to meshio.
    """
    import xml.etree.ElementTree as ET

    try:
        root = ET.fromstring(raw)
    except ET.ParseError as exc:
        raise FormatError(f"malformed XML: {str(exc).split(': line')[0]}", path=path, line=exc.position[0]) from None

    def line_of(el) -> int | None:
        name = el.get("Name")
        if name is None and el.tag != "Piece":
            return None
        k = raw.find(b"<Piece" if name is None else f'Name="{name}"'.encode())
        return raw.count(b"\n", 0, k) + 1 if k >= 0 else None

    def count(el, key: str, low: int = 0) -> int:
        v = el.get(key, "1" if key == "NumberOfComponents" else None)
        if v is None or not _COUNT_RE.fullmatch(v) or int(v) < low:
            raise FormatError(
                f"{el.tag} {key}={v!r} is not an integer of at least {low}",
                path=path,
                line=line_of(el),
                expected=f'{key}="<integer>"',
            )
        return int(v)

    def values(el, tuples: int, what: str) -> np.ndarray | None:
        if el.get("format") != "ascii":
            return None
        k = count(el, "NumberOfComponents", 1)
        toks = (el.text or "").split()
        if len(toks) != tuples * k:
            raise FormatError(
                f"{what} has {len(toks)} values for {tuples} tuples of {k} component(s)",
                path=path,
                line=line_of(el),
                column=el.get("Name"),
                expected=f"{tuples * k} values",
            )
        typ = el.get("type")
        enc = [t.encode("utf-8") for t in toks]
        if typ in _VTU_FLOAT_TYPES:
            vals, bad, reason = parse_floats(enc)
            if bad is None:
                with np.errstate(over="ignore"):
                    cast = vals.astype(_VTU_FLOAT_TYPES[typ])
                if not np.isfinite(cast).all():
                    bad, reason = int(np.flatnonzero(~np.isfinite(cast))[0]), f"beyond {typ}"
        elif typ in _VTU_INT_RANGE:
            lo, hi = _VTU_INT_RANGE[typ]
            bad = next((i for i, t in enumerate(toks) if not _INT_RE.fullmatch(t)), None)
            reason = "non-integer"
            if bad is None:
                iv = [int(t) for t in toks]
                bad = next((i for i, t in enumerate(iv) if not lo <= t <= hi), None)
                reason = f"beyond {typ}"
                vals = np.array(iv, dtype=np.float64)
        else:
            raise FormatError(f"{what} of type {typ!r}", path=path, line=line_of(el), column=el.get("Name"))
        if bad is not None:
            raise FormatError(
                f"{what}: {reason} value {toks[bad]!r}", path=path, line=line_of(el), column=el.get("Name")
            )
        return vals

    for piece in root.iter("Piece"):
        n, m = count(piece, "NumberOfPoints"), count(piece, "NumberOfCells")
        for sec, tuples in (("PointData", n), ("CellData", m), ("Points", n)):
            for part in piece.findall(sec):
                for el in part.findall("DataArray"):
                    values(el, tuples, f"{sec} {el.get('Name')!r}")
        for cells in piece.findall("Cells"):
            arrs = {el.get("Name"): el for el in cells.findall("DataArray")}
            off = values(arrs["offsets"], m, "offsets") if "offsets" in arrs else None
            if "types" in arrs:
                values(arrs["types"], m, "types")
            if off is not None and "connectivity" in arrs:
                if m and not ((np.diff(off) > 0).all() and off[0] > 0):
                    raise FormatError("offsets do not increase", path=path, line=line_of(arrs["offsets"]))
                conn = values(arrs["connectivity"], int(off[-1]) if m else 0, "connectivity")
                if conn is not None and len(conn) and not ((conn >= 0) & (conn < n)).all():
                    raise FormatError(
                        f"connectivity names a point that does not exist ({n} points)",
                        path=path,
                        line=line_of(arrs["connectivity"]),
                    )


def read_vtu(path, *, cell=None) -> Frame:
    """Read ``VTKRecorder`` sphere output (``.vtu``, gzipped or not) through meshio.

    Particles only: ``Points`` (Float32, wrapped in the periodic cell),
    ``radii``, ``id``, ``linVelVec``, ``angVelVec``.  Needs the optional extra
    ``granfabric[vtk]`` (meshio).

    meshio's ``vtu`` reader is called directly (``meshio.read`` would call
    ``sys.exit`` on a broken file) with what it prints captured: nothing is
    printed.

    Raises
    ------
    FormatError
        Naming the file: malformed XML (with its line); an inline ASCII
        array whose count, numbers or type disagree with the file's own
        declarations (``NumberOfPoints``, ``NumberOfComponents``, the
        ``offsets``; ``1_000``, non-ASCII digits, NaN or a Float32 value
        beyond float32 are refused, with the array's line); anything meshio
        refuses or reports (an array it would drop with "Skipping"), a point
        array of another length than the points, a missing ``radii`` or
        ``id``, an id that is not an exact integer below 2**53, a line longer
        than 64 MiB.
    ImportError
        meshio is not installed.
    """
    path = os.fspath(path)
    try:
        import meshio
    except ImportError:
        raise ImportError("reading VTKRecorder .vtu files needs meshio: pip install 'granfabric[vtk]'") from None
    import contextlib
    import io
    import tempfile

    import meshio.vtu

    raw = read_bounded(path, _VTU_MAX_LINE)
    _check_vtu_ascii(raw, path)
    said = io.StringIO()
    with tempfile.TemporaryDirectory() as tmp:
        plain = os.path.join(tmp, "recorder.vtu")
        with open(plain, "wb") as fh:
            fh.write(raw)
        # meshio.read would print and sys.exit on a broken file: call the vtu reader itself,
        # with what it prints captured (it prints "... Skipping." for an array it drops).
        try:
            with contextlib.redirect_stdout(said), contextlib.redirect_stderr(said):
                mesh = meshio.vtu.read(plain)
        except (Exception, SystemExit) as exc:  # meshio raises assorted types on malformed XML
            detail = str(exc).replace(plain, path) or "no detail: not the layout of a .vtu file meshio reads"
            msg = f"{type(exc).__name__}: {detail}"
            line, xml = _xml_error(raw)
            what = f"malformed XML: {xml}" if xml else f"meshio cannot read it ({msg})"
            raise FormatError(what, path=path, line=line, expected="a VTKRecorder .vtu file") from None
    if said.getvalue().strip():
        msg = " ".join(said.getvalue().replace(plain, path).split())
        raise FormatError(f"meshio reports: {msg}", path=path, expected="a VTKRecorder .vtu file meshio reads whole")
    pd_ = mesh.point_data
    npts = len(mesh.points)
    for need in ("radii", "id"):
        if need not in pd_:
            raise FormatError(
                f"no point data {need!r} (is this the 'spheres' recorder with 'id'?)",
                path=path,
                column=need,
                expected="VTKRecorder(recorders=['spheres', 'id', ...])",
            )
    for name, arr in pd_.items():
        if len(arr) != npts:
            raise FormatError(f"point data {name!r} has {len(arr)} values for {npts} points", path=path, column=name)
    ids = np.asarray(pd_["id"], float).ravel()
    bad = ~((ids == np.round(ids)) & (np.abs(ids) <= 2**53))
    if bad.any() or ids.size != npts:
        i = int(np.flatnonzero(bad)[0]) if bad.any() else 0
        what = f"id {float(ids[i])!r} is not an integer below 2**53" if bad.any() else "id has several components"
        raise FormatError(what, path=path, column="id")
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
    return particles_only(
        particles=particles,
        cell=_as_cell(cell),
        metadata={
            "source": "YADE VTKRecorder spheres",
            "path": path,
            "precision": "points Float32, other fields Float64",
        },
    )
