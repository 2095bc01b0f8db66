"""LAMMPS text dumps: ``dump custom`` atoms and ``dump local`` contacts.

What is read
------------
* **Atom dumps** (``dump custom``; one or many frames; gzipped or not):
  ``id`` and positions as ``x y z`` (wrapped), ``xu yu zu`` (unwrapped),
  ``xs ys zs`` / ``xsu ysu zsu`` (scaled), with image flags ``ix iy iz``
  when present; ``radius`` or ``diameter``, ``mass``, ``vx vy vz``,
  ``omegax omegay omegaz``.  Orthogonal and triclinic boxes (``ITEM: BOX
  BOUNDS xy xz yz``, e.g. sheared by ``fix deform xy``) with their
  periodicity flags.
* **Contact dumps** (``dump local`` of ``compute pair/local`` and
  ``compute property/local patom1 patom2``): columns have generic names
  (``c_pl[2]``), so the caller says what each one means with a mapping
  (:data:`GRANULAR_PAIR_LOCAL` is the one for the recipe in the README).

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

2D: LAMMPS writes z columns in 2D too.  With ``dim=None`` a frame whose z
coordinates are all equal (and whose contact forces have no z component)
is read as 2D, and the control volume is the cell's area; pass ``dim=3``
to keep a flat 3D layer three-dimensional.
"""

from __future__ import annotations

import dataclasses
import gzip
import io
import os
import zlib
from contextlib import closing
from typing import Iterator, Mapping

import numpy as np

from granfabric.contacts import Cell, ContactSet, Frame, Particles
from granfabric.errors import ContactDataError, FormatError

__all__ = [
    "GRANULAR_PAIR_LOCAL",
    "DumpBlock",
    "iter_dump",
    "read_frame",
    "iter_frames",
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

_MAPPING_KEYS = {"id1", "id2", "force", "force_normal", "force_tangential", "force_on", "contact_point"}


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
    """

    path: str
    step: int
    kind: str
    box_header: str
    bounds: np.ndarray
    columns: list
    data: object
    first_line: int
    time: float | None = None
    units: str | None = None

    def cell(self) -> Cell:
        """The simulation cell (triclinic bounding box undone)."""
        b = self.bounds
        words = self.box_header.split()
        flags = [w for w in words if w not in ("xy", "xz", "yz")]
        periodic = tuple(f == "pp" for f in flags) if len(flags) == 3 else (True, True, True)
        if "xy" in words:
            (xlob, xhib, xy), (ylob, yhib, xz), (zlo, zhi, yz) = b
            xlo = xlob - min(0.0, xy, xz, xy + xz)
            xhi = xhib - max(0.0, xy, xz, xy + xz)
            ylo = ylob - min(0.0, yz)
            yhi = yhib - max(0.0, yz)
        else:
            (xlo, xhi), (ylo, yhi), (zlo, zhi) = b[:, :2]
            xy = xz = yz = 0.0
        m = np.array([[xhi - xlo, 0.0, 0.0], [xy, yhi - ylo, 0.0], [xz, yz, zhi - zlo]])
        return Cell(m, origin=[xlo, ylo, zlo], periodic=periodic)

    def column(self, name: str) -> np.ndarray:
        if name not in self.data.columns:
            raise FormatError(
                f"no column {name!r} in this dump; it has {' '.join(self.columns)}",
                path=self.path, line=self.first_line - 1,
            )
        return self.data[name].to_numpy()


# ------------------------------------------------------------------ reading
def _open_binary(path: str):
    """(stream, raw file): a gzip stream over the file when it starts with gzip's magic bytes."""
    try:
        raw = open(path, "rb")
    except OSError as exc:
        raise FormatError(f"cannot read: {exc.strerror}", path=path) from None
    magic = raw.read(2)
    raw.seek(0)
    if magic == b"\x1f\x8b":
        return gzip.GzipFile(fileobj=raw, mode="rb"), raw
    return raw, raw


def sniff(path: str, head: bytes) -> bool:
    """True if the file looks like a LAMMPS (or LIGGGHTS) text dump."""
    if head[:2] == b"\x1f\x8b":
        try:
            head = zlib.decompressobj(16 + zlib.MAX_WBITS).decompress(head)
        except zlib.error:
            return False
    return head.lstrip().startswith((b"ITEM: TIMESTEP", b"ITEM: UNITS", b"ITEM: TIME"))


_CHUNK = 1 << 22  # bytes asked of the (decompressed) stream per read


class _Lines:
    """Line reader over a binary stream that counts lines and turns I/O errors into FormatError.

    It keeps its own buffer so that a frame's data block comes out as one
    bytes object (:meth:`block`) instead of a list of line objects.
    """

    def __init__(self, path, fh):
        self.path, self.fh, self.lineno = path, fh, 0
        self.buf, self.pos = b"", 0
        self._read1 = getattr(fh, "read1", fh.read)

    def _guard(self, fn):
        try:
            return fn()
        except (OSError, EOFError, zlib.error, gzip.BadGzipFile) as exc:
            raise FormatError(f"corrupt or truncated compressed data ({exc})", path=self.path, line=self.lineno + 1) from None

    def _read(self) -> bytes:
        return self._guard(lambda: self._read1(_CHUNK))

    def next(self) -> bytes | None:
        buf, pos = self.buf, self.pos
        i = buf.find(b"\n", pos)
        if i >= 0:
            self.pos = i + 1
            self.lineno += 1
            return buf[pos:i + 1]
        parts = [buf[pos:]]
        while True:
            chunk = self._read()
            if not chunk:
                self.buf, self.pos = b"", 0
                line = b"".join(parts)
                if not line:
                    return None
                self.lineno += 1
                return line
            i = chunk.find(b"\n")
            if i >= 0:
                parts.append(chunk[:i + 1])
                self.buf, self.pos = chunk, i + 1
                self.lineno += 1
                return b"".join(parts)
            parts.append(chunk)

    def expect(self, prefix: bytes, what: str) -> bytes:
        line = self.next()
        if line is None:
            raise FormatError(f"file ends inside a frame header (expected {what})", path=self.path, line=self.lineno + 1)
        if not line.startswith(prefix):
            raise FormatError(
                f"unexpected line {line[:60].decode(errors='replace').strip()!r}", path=self.path, line=self.lineno,
                expected=what,
            )
        return line

    def value(self, conv, what: str):
        line = self.next()
        if line is None:
            raise FormatError(f"file ends before the {what}", path=self.path, line=self.lineno + 1)
        try:
            return conv(line.decode().strip())
        except (ValueError, UnicodeDecodeError):
            raise FormatError(f"cannot read the {what} from {line[:40]!r}", path=self.path, line=self.lineno) from None

    def block(self, n: int) -> tuple:
        """The next ``n`` lines as a list of bytes pieces (not copied into one), and how many
        lines they hold (fewer at end of file)."""
        if n == 0:
            return [], 0
        buf, pos = self.buf, self.pos
        parts = []
        need = n
        while True:
            c = buf.count(b"\n", pos)
            if c >= need:
                end = _nth_newline(buf, pos, need)
                parts.append(buf[pos:end])
                self.buf, self.pos = buf, end
                got = n
                break
            if pos < len(buf):
                parts.append(buf[pos:])
            need -= c
            buf, pos = self._read(), 0  # an error names the block's first line, as before
            if not buf:
                # as iterating over the file would, count an unterminated last line
                got = n - need + (1 if parts and not parts[-1].endswith(b"\n") else 0)
                self.buf, self.pos = b"", 0
                break
        self.lineno += got
        return parts, got


def _nth_newline(buf: bytes, pos: int, k: int) -> int:
    """Offset just after the k-th newline of ``buf`` from ``pos`` (there are at least k)."""
    if k <= 64:
        for _ in range(k):
            pos = buf.index(b"\n", pos) + 1
        return pos
    nl = np.flatnonzero(np.frombuffer(buf, np.uint8, offset=pos) == 10)
    return pos + int(nl[k - 1]) + 1


def _split_lines(data: bytes) -> list:
    """The rows as the file iterator gave them (split at b"\\n" only)."""
    lines = data.split(b"\n")
    if lines[-1] == b"":
        lines.pop()
    return lines


class _SpanReader(io.RawIOBase):
    """A read-only stream over spans of bytes objects, read without joining them."""

    def __init__(self, spans):
        self.spans, self.i, self.pos = spans, 0, 0

    def readable(self):
        return True

    def readinto(self, b):
        while self.i < len(self.spans):
            mv, start, end = self.spans[self.i]
            k = min(len(b), end - start - self.pos)
            if k > 0:
                b[:k] = mv[start + self.pos:start + self.pos + k]
                self.pos += k
                return k
            self.i, self.pos = self.i + 1, 0
        return 0


_TRAIL = "\0trailing space"
_PIECE = 1 << 23  # parse in parallel threads blocks of more than 2 such pieces
#: Threads for parsing one large frame (None: the CPUs this process may use, at most 8).
PARSE_THREADS: int | None = None


def _n_threads() -> int:
    if PARSE_THREADS is not None:
        return max(1, int(PARSE_THREADS))
    try:
        return min(8, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return min(8, os.cpu_count() or 1)


def _pieces(parts, nthreads):
    """Split the text in ``parts`` at line starts into at most ``nthreads`` lists of spans."""
    total = sum(len(p) for p in parts)
    cuts = []  # (part index, offset) where a piece starts
    acc, j = 0, 0
    for t in range(1, nthreads):
        target = total * t // nthreads
        while j < len(parts) and acc + len(parts[j]) <= target:
            acc += len(parts[j])
            j += 1
        k, off, base = j, target - acc, acc
        while k < len(parts):
            q = parts[k].find(b"\n", off)
            if q >= 0:
                cuts.append((k, q + 1))
                break
            base += len(parts[k])
            k, off = k + 1, 0
    mvs = [memoryview(p) for p in parts]
    bounds = [(0, 0)] + [c for c in cuts] + [(len(parts) - 1, len(parts[-1]))]
    out = []
    for (k0, o0), (k1, o1) in zip(bounds[:-1], bounds[1:]):
        if (k1, o1) <= (k0, o0):
            continue
        spans = [(mvs[k], o0 if k == k0 else 0, o1 if k == k1 else len(parts[k])) for k in range(k0, k1 + 1)]
        out.append([sp for sp in spans if sp[2] > sp[1]])
    return [sp for sp in out if sp]


def _fast_parse(parts, n, columns):
    """Parse rows of values separated by single spaces, as LAMMPS writes them; None if they are not.

    Dump local rows end with one space: an extra column then must be empty
    on every row.  The result is returned only when every row gave exactly
    len(columns) non-NaN numbers, which is then exactly what the whitespace
    parse of :func:`_parse_rows` gives too.  Large blocks are cut at line
    starts and parsed in threads (pandas' C parser releases the GIL).
    """
    import pandas as pd

    head = parts[0][:parts[0].find(b"\n")]
    trailing = head.endswith(b" ")
    names = list(columns) + [_TRAIL] if trailing else list(columns)
    kw = {"sep": " ", "header": None, "names": names, "engine": "c"}
    if trailing:
        kw.update(dtype={**{c: np.float64 for c in columns}, _TRAIL: object}, keep_default_na=False,
                  na_values={_TRAIL: [""]})
    else:
        kw["dtype"] = np.float64
    total = sum(len(p) for p in parts)
    nthreads = max(1, min(_n_threads(), total // _PIECE))
    pieces = _pieces(parts, nthreads)

    def parse(spans):
        try:
            df = pd.read_csv(_SpanReader(spans), **kw)
        except (ValueError, pd.errors.ParserError):
            return None
        if not isinstance(df.index, pd.RangeIndex):
            return None
        if trailing:
            if not df[_TRAIL].isna().all():
                return None
            df = df.drop(columns=_TRAIL)
        return df

    if len(pieces) == 1:
        got = [parse(pieces[0])]
    else:
        from concurrent.futures import ThreadPoolExecutor

        with ThreadPoolExecutor(len(pieces)) as ex:
            got = list(ex.map(parse, pieces))
    if any(g is None for g in got) or sum(len(g) for g in got) != n:
        return None
    if len(got) == 1:
        df = got[0]
        out = df.to_numpy()
    else:
        out = np.empty((len(columns), n))
        r = 0
        for g in got:
            m = len(g)
            for j, c in enumerate(columns):
                out[j, r:r + m] = g[c].to_numpy()
            r += m
        out = out.T
        df = None
    del got
    if np.isnan(out).any():
        return None
    return df if df is not None else pd.DataFrame(out, columns=list(columns), copy=False)


def _parse_rows(path, holder, n, columns, first_line):
    """Parse the n rows held by ``holder.pop()`` (a list of bytes pieces; the caller's
    only reference, so the text is freed as soon as it is parsed)."""
    import pandas as pd

    parts = holder.pop()
    if n == 0:
        return pd.DataFrame({c: np.zeros(0) for c in columns})
    df = _fast_parse(parts, n, columns)
    if df is not None:
        return df
    data = b"".join(parts)
    del parts
    try:
        df = pd.read_csv(io.BytesIO(data), sep=r"\s+", header=None, names=columns,
                         dtype=np.float64, engine="c")
    except (ValueError, pd.errors.ParserError):
        df = None
    if df is None or len(df) != n or df.isna().to_numpy().any():
        _locate_bad_row(path, _split_lines(data), columns, first_line)
    return df


def _locate_bad_row(path, lines, columns, first_line):
    """Slow path, only after a failed parse: name the first bad line and column."""
    k = len(columns)
    for i, raw in enumerate(lines):
        words = raw.split()
        if len(words) != k:
            raise FormatError(f"row has {len(words)} values, the header names {k} columns",
                              path=path, line=first_line + i, expected=" ".join(columns))
        for c, w in zip(columns, words):
            try:
                v = float(w)
            except ValueError:
                raise FormatError(f"non-numeric value {w.decode(errors='replace')!r}", path=path,
                                  line=first_line + i, column=c) from None
            if not np.isfinite(v):
                raise FormatError(f"non-finite value {w.decode()!r}", path=path, line=first_line + i, column=c)
    raise FormatError("cannot parse the rows of this frame", path=path, line=first_line)  # pragma: no cover


def iter_dump(path) -> Iterator[DumpBlock]:
    """Iterate lazily over the frames of a LAMMPS text dump (atoms or local).

    Memory holds one frame at a time.  Raises :class:`FormatError` naming
    the line on a malformed header, a truncated frame, a row with the wrong
    number of values, a non-numeric or non-finite value, or corrupt gzip data.
    """
    path = os.fspath(path)
    fh, raw = _open_binary(path)
    rd = _Lines(path, fh)
    try:
        while True:
            line = rd.next()
            if line is None:
                return
            if not line.strip():
                continue
            units = time = None
            while line.startswith((b"ITEM: UNITS", b"ITEM: TIME")) and not line.startswith(b"ITEM: TIMESTEP"):
                if line.startswith(b"ITEM: UNITS"):
                    units = rd.value(str, "units")
                else:
                    time = rd.value(float, "time")
                line = rd.next()
                if line is None:
                    raise FormatError("file ends inside a frame header", path=path, line=rd.lineno + 1)
            if not line.startswith(b"ITEM: TIMESTEP"):
                raise FormatError(f"unexpected line {line[:60].decode(errors='replace').strip()!r}",
                                  path=path, line=rd.lineno, expected="ITEM: TIMESTEP")
            step = rd.value(int, "timestep")
            hdr = rd.expect(b"ITEM: NUMBER OF ", "ITEM: NUMBER OF ATOMS or ENTRIES")
            n = rd.value(int, "number of rows")
            if n < 0:
                raise FormatError(f"negative number of rows {n}", path=path, line=rd.lineno)
            box = rd.expect(b"ITEM: BOX BOUNDS", "ITEM: BOX BOUNDS")
            box_header = box.decode().split("BOUNDS", 1)[1].strip()
            ncol = 3 if "xy" in box_header.split() else 2
            rows = []
            for _ in range(3):
                vals = rd.value(lambda s: [float(v) for v in s.split()], "box bounds")
                if len(vals) != ncol:
                    raise FormatError(f"box line has {len(vals)} numbers", path=path, line=rd.lineno,
                                      expected=f"{ncol} numbers for BOX BOUNDS {box_header}")
                rows.append(vals)
            item = rd.expect(b"ITEM: ", "ITEM: ATOMS ... or ITEM: ENTRIES ...").decode().split()
            kind = item[1]
            want = "ATOMS" if b"ATOMS" in hdr else "ENTRIES"
            if kind != want:
                raise FormatError(f"ITEM: {kind} after NUMBER OF {want}", path=path, line=rd.lineno)
            columns = item[2:]
            if len(set(columns)) != len(columns):
                raise FormatError("repeated column names", path=path, line=rd.lineno, expected=" ".join(columns))
            first = rd.lineno + 1
            text, got = rd.block(n)
            if got < n:
                raise FormatError(
                    f"frame at timestep {step} is truncated: {got} of {n} rows", path=path,
                    line=rd.lineno + 1,
                )
            holder = [text]
            del text
            data = _parse_rows(path, holder, n, columns, first)
            yield DumpBlock(path, step, kind, box_header, np.array(rows), columns, data, first, time, units)
    finally:
        fh.close()
        raw.close()


# ------------------------------------------------------------ interpretation
#: Integers above this cannot all be represented in the float64 the parser reads.
MAX_ID = 2**53


def _ids(block: DumpBlock, name: str) -> np.ndarray:
    v = block.column(name)
    bad = (v != np.round(v)) | (np.abs(v) > MAX_ID)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise FormatError(f"id {float(v[i])!r} is not an integer below 2**53", path=block.path,
                          line=block.first_line + i, column=name)
    return v.astype(np.int64)


def _positions(block: DumpBlock, cell: Cell) -> np.ndarray:
    cols = set(block.columns)
    H = cell.matrix
    for names, scaled in ((("x", "y", "z"), False), (("xu", "yu", "zu"), False),
                          (("xs", "ys", "zs"), True), (("xsu", "ysu", "zsu"), True)):
        if set(names) <= cols:
            r = np.column_stack([block.column(c) for c in names])
            if scaled:
                r = cell.origin + r @ H
            return r
    raise FormatError("no atom positions (x y z, xu yu zu, xs ys zs or xsu ysu zsu)",
                      path=block.path, line=block.first_line - 1, expected="position columns")


def _particles(block: DumpBlock, cell: Cell, dim: int) -> Particles:
    cols = set(block.columns)
    pos = _positions(block, cell)[:, :dim]
    radius = None
    if "radius" in cols:
        radius = block.column("radius")
    elif "diameter" in cols:
        radius = 0.5 * block.column("diameter")
    vel = np.column_stack([block.column(c) for c in ("vx", "vy", "vz")])[:, :dim] if {"vx", "vy", "vz"} <= cols else None
    om = None
    if {"omegax", "omegay", "omegaz"} <= cols:
        om = np.column_stack([block.column(c) for c in ("omegax", "omegay", "omegaz")])
        om = om[:, 2] if dim == 2 else om
    mass = block.column("mass") if "mass" in cols else None
    try:
        return Particles(_ids(block, "id"), pos, radius=radius, velocity=vel, angular_velocity=om, mass=mass)
    except ContactDataError as exc:
        line = None if exc.index is None else block.first_line + exc.index
        raise FormatError(str(exc), path=block.path, line=line) from None


def _detect_dim(block: DumpBlock, cell: Cell, dim: int | None) -> int:
    if dim is not None:
        if dim not in (2, 3):
            raise ValueError(f"dim must be 2 or 3, got {dim!r}")
        if dim == 2:
            z = _positions(block, cell)[:, 2]
            if z.size and np.ptp(z) > 0:
                raise FormatError(f"dim=2 but the z coordinates vary (range {np.ptp(z):g})", path=block.path)
        return dim
    z = _positions(block, cell)[:, 2]
    return 2 if z.size and np.ptp(z) == 0 else 3


def _cell_dim(cell: Cell, dim: int) -> Cell:
    if dim == 3:
        return cell
    return Cell(cell.matrix[:2, :2], origin=cell.origin[:2], periodic=cell.periodic[:2])


def _mapped(block: DumpBlock, mapping: Mapping, key: str):
    names = mapping[key]
    if isinstance(names, str):
        return block.column(names)
    return np.column_stack([block.column(c) for c in names])


def _check_mapping(mapping: Mapping, path: str) -> None:
    bad = set(mapping) - _MAPPING_KEYS
    if bad:
        raise FormatError(f"unknown mapping key(s) {', '.join(sorted(bad))}; valid keys: {', '.join(sorted(_MAPPING_KEYS))}",
                          path=path)
    for k in ("id1", "id2"):
        if k not in mapping:
            raise FormatError(f"the column mapping needs {k!r} (e.g. GRANULAR_PAIR_LOCAL)", path=path)
    if "force" not in mapping and "force_normal" not in mapping:
        raise FormatError("the column mapping needs 'force' or 'force_normal' (3 columns)", path=path)
    if mapping.get("force_on", "id1") not in ("id1", "id2"):
        raise FormatError("force_on must be 'id1' (force on particle id1 due to id2) or 'id2'", path=path)


def _contacts(block: DumpBlock, particles: Particles, cell: Cell, dim: int, mapping: Mapping) -> ContactSet:
    _check_mapping(mapping, block.path)
    id1, id2 = _ids(block, mapping["id1"]), _ids(block, mapping["id2"])
    n = len(id1)
    if n:
        a, b = np.minimum(id1, id2), np.maximum(id1, id2)
        key = np.sort(a * (int(b.max()) + 1) + b)
        dup = key[1:] == key[:-1]
        if dup.any():
            k = key[1:][dup][0]
            i = int(np.flatnonzero(a * (int(b.max()) + 1) + b == k)[1])
            raise FormatError(f"duplicated contact between atoms {a[i]} and {b[i]}", path=block.path,
                              line=block.first_line + i)
    idx = []
    for name, ids in ((mapping["id1"], id1), (mapping["id2"], id2)):
        try:
            idx.append(particles.index_of(ids))
        except ContactDataError as exc:
            raise FormatError(f"contact names atom id {ids[exc.index]} that the atom dump lacks",
                              path=block.path, line=block.first_line + exc.index, column=name) from None
    i1, i2 = idx
    x = particles.position
    branch = cell.minimum_image(x[i2] - x[i1])
    if "force" in mapping:
        f = _mapped(block, mapping, "force")
    else:
        f = _mapped(block, mapping, "force_normal")
        if "force_tangential" in mapping:
            f = f + _mapped(block, mapping, "force_tangential")
    if mapping.get("force_on", "id1") == "id1":
        f = -f  # force on 1 by 2 -> force exerted by 1 on 2
    if dim == 2:
        if n and np.abs(f[:, 2]).max() > 0:
            raise FormatError("read as 2D but contact forces have a z component; pass dim=3", path=block.path)
        f = f[:, :2]
    cp = _mapped(block, mapping, "contact_point")[:, :dim] if "contact_point" in mapping else None
    lb = np.linalg.norm(branch, axis=1) if n else np.zeros(0)
    if n and (lb == 0).any():
        i = int(np.flatnonzero(lb == 0)[0])
        raise FormatError("contact between coincident atoms", path=block.path, line=block.first_line + i)
    try:
        return ContactSet(id1, id2, branch, branch / lb[:, None] if n else branch, f, contact_point=cp,
                          volume=cell.volume, dim=dim, normalize=True, copy=False)
    except ContactDataError as exc:
        line = None if exc.index is None else block.first_line + exc.index
        raise FormatError(str(exc), path=block.path, line=line) from None


def _frame(atoms: DumpBlock, contacts: DumpBlock | None, dim, mapping) -> Frame:
    if atoms.kind != "ATOMS":
        raise FormatError("this is a dump local (ENTRIES); pass the atom dump first and this one as contacts=",
                          path=atoms.path)
    cell3 = atoms.cell()
    d = _detect_dim(atoms, cell3, dim)
    cell = _cell_dim(cell3, d)
    particles = _particles(atoms, cell3, d)
    meta = {"source": "LAMMPS dump", "path": atoms.path, "dim_rule": "given" if dim else ("z constant" if d == 2 else "3D")}
    if atoms.units:
        meta["units"] = atoms.units
    if contacts is None:
        cs = ContactSet.empty(d, volume=cell.volume)
        meta["contacts"] = "none (no contact dump given)"
    else:
        if contacts.kind != "ENTRIES":
            raise FormatError("contacts= must be a dump local file (ITEM: ENTRIES)", path=contacts.path)
        if contacts.step != atoms.step:
            raise FormatError(f"timestep {contacts.step} of the contact dump does not match timestep {atoms.step} "
                              f"of the atom dump {atoms.path}", path=contacts.path, line=None)
        cs = _contacts(contacts, particles, cell, d, mapping or GRANULAR_PAIR_LOCAL)
        meta["contacts_path"] = contacts.path
        meta["mapping"] = dict(mapping or GRANULAR_PAIR_LOCAL)
    return Frame(cs, particles=particles, cell=cell, step=atoms.step, time=atoms.time, metadata=meta)


def _no_frames():
    yield from ()


def iter_frames(path, contacts=None, *, dim: int | None = None, mapping: Mapping | None = None,
                **mapping_kw) -> Iterator[Frame]:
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

    Raises
    ------
    FormatError
        Mismatched timesteps, unknown atom ids, duplicated contacts, bad
        rows, missing columns, unknown mapping keys.
    """
    if mapping_kw:
        mapping = {**(mapping or GRANULAR_PAIR_LOCAL), **mapping_kw}
    with closing(iter_dump(path)) as atoms_it, closing(iter_dump(contacts) if contacts is not None else _no_frames()) as contacts_it:
        for atoms in atoms_it:
            cblock = None
            if contacts is not None:
                cblock = next(contacts_it, None)
                if cblock is None:
                    raise FormatError(f"the contact dump has no frame for timestep {atoms.step}",
                                      path=os.fspath(contacts))
            yield _frame(atoms, cblock, dim, mapping)
        if contacts is not None and next(contacts_it, None) is not None:
            raise FormatError("the contact dump has more frames than the atom dump", path=os.fspath(contacts))


def read_frame(path, contacts=None, *, dim: int | None = None, step: int | None = None,
               mapping: Mapping | None = None, **mapping_kw) -> Frame:
    """Read one frame (the first, or the one at ``step``); see :func:`iter_frames`."""
    with closing(iter_frames(path, contacts, dim=dim, mapping=mapping, **mapping_kw)) as frames:
        for fr in frames:
            if step is None or fr.step == step:
                return fr
    raise FormatError(f"no frame at timestep {step}" if step is not None else "no frame in this file",
                      path=os.fspath(path))
