"""YADE's VTK exporters: legacy VTK of ``VTKExporter`` and XML ``.vtu`` of ``VTKRecorder``.

What is read
------------
* **Legacy VTK of ``VTKExporter``** (format ``yade-vtk``): ``exportSpheres``
  (POINTS, ``radius``, ``id``, ``vel``), ``exportInteractions`` (two points
  per interaction, ``normalForce``, ``shearForce``) and
  ``exportPeriodicCell`` (one hexahedron).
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
"""

from __future__ import annotations

import os
from collections.abc import Mapping

import numpy as np

from granfabric.contacts import Cell, ContactSet, Frame, Particles, WallContacts
from granfabric.errors import ContactDataError, FormatError, MissingFieldError, OptionError

from ._frames import particles_only
from ._text import finite_float, read_lines, unpack_head

__all__ = ["read_periodic_cell", "read_vtk", "read_vtu", "sniff_vtk", "sniff_vtu"]


# -------------------------------------------------------------- legacy VTK
def sniff_vtk(path: str, head: bytes) -> bool:
    """True for a legacy VTK file (``# vtk DataFile``)."""
    return unpack_head(head).lstrip().startswith(b"# vtk DataFile")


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
            out[i] = finite_float(tok, self.path, self.line, column=what)
        return out


def _parse_vtk(path) -> dict:
    lines = read_lines(path)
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

    Raises
    ------
    FormatError
        A malformed file, line ends that match no sphere or wall (naming the line).
    MissingFieldError
        An interaction file without ``spheres=``; wall contacts without ``shearForce``.
    OptionError
        ``wall_branch`` other than None or ``"wall_position"``.
    """
    path = os.fspath(path)
    if wall_branch not in (None, "wall_position"):
        raise OptionError(
            f"wall_branch must be one of None, 'wall_position' (no contact points in VTK); got {wall_branch!r}",
            option="wall_branch",
            value=wall_branch,
            choices=(None, "wall_position"),
        )
    v = _parse_vtk(path)
    ds = v.get("dataset")
    pdat, cdat = v["point_data"], v["cell_data"]
    if ds == "UNSTRUCTURED_GRID":
        c = read_periodic_cell(path)
        return particles_only(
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
    h = unpack_head(head)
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

    raw = "\n".join(read_lines(path))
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
    return particles_only(
        particles=particles,
        cell=_as_cell(cell),
        metadata={
            "source": "YADE VTKRecorder spheres",
            "path": path,
            "precision": "points Float32, other fields Float64",
        },
    )
