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

Why not ASE's reader: the issue suggested ASE's ``lammps-dump-text`` reader
"where it fits".  Measured on the fixtures (ASE 3.22-3.30), it keeps only
positions, momenta and types: it drops ``id`` (so contacts cannot be paired
with atoms), ``radius``, ``mass`` and ``omega``, sorts the atoms by id,
converts velocities from ``metal`` units and wraps positions; and it parses
6-9x slower than this reader (``benchmarks/bench_io.py``).  It fits none of
granfabric's uses, so the native parser is the only path.

Parsing: large frames are converted by a compiled (numba) parser straight
out of one reused read buffer, in threads, into one array per frame, so
memory holds the caller's frame and the one being read, not their text.
Values are correctly rounded (what Python's ``float()`` gives, tested bit
for bit).  Small frames, rows the compiled parser does not take (``inf``,
other separators) and installations without numba go through pandas' C
parser, and a failed parse is named by line and column by a slow path.

2D: LAMMPS writes z columns in 2D too.  With ``dim=None`` a frame whose z
coordinates are all equal (and whose contact forces have no z component)
is read as 2D, and the control volume is the cell's area; pass ``dim=3``
to keep a flat 3D layer three-dimensional.
"""

from __future__ import annotations

import dataclasses
import gzip
import io
import math
import os
import zlib
from collections.abc import Iterator, Mapping
from contextlib import closing

import numpy as np

from granfabric._pandas import EXACT_FLOATS
from granfabric.contacts import Cell, ContactSet, Frame, Particles, _rowdot
from granfabric.errors import ContactDataError, FormatError

__all__ = [
    "GRANULAR_PAIR_LOCAL",
    "DumpBlock",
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
                path=self.path,
                line=self.first_line - 1,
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


_CHUNK = 1 << 23  # bytes of the reusable read buffer (grown only for a longer line)


class _Lines:
    """Line reader over a binary stream that counts lines and turns I/O errors into FormatError.

    The stream is read with ``readinto`` into one preallocated buffer that
    is reused for the whole file (the unread tail is moved to its front
    before each read), so reading a frame allocates no text: the compiled
    parser (:func:`_stream_parse`) converts rows straight out of the buffer.
    :meth:`block` copies a frame's text out of it for the pandas path.
    """

    def __init__(self, path, fh, size=None):
        self.path, self.fh, self.lineno = path, fh, 0
        self._alloc(size or _CHUNK)
        self.pos = self.end = 0
        self.eof = False
        self.consumed = 0  # bytes read from the (decompressed) stream so far

    def _alloc(self, size, keep=b""):
        buf = bytearray(size)
        buf[: len(keep)] = keep
        self.buf, self.arr, self.mv = buf, np.frombuffer(buf, np.uint8), memoryview(buf)

    def _guard(self, fn):
        try:
            return fn()
        except (OSError, EOFError, zlib.error, gzip.BadGzipFile) as exc:
            raise FormatError(
                f"corrupt or truncated compressed data ({exc})", path=self.path, line=self.lineno + 1
            ) from None

    def fill(self) -> int:
        """Move the unread bytes to the front of the buffer and read more after them
        (growing the buffer only when it is full of one unfinished line); 0 at end of file.
        """
        if self.eof:
            return 0
        k = self.end - self.pos
        if self.pos:
            self.arr[:k] = self.arr[self.pos : self.end]  # numpy copes with the overlap
        self.pos, self.end = 0, k
        if k == len(self.buf):
            self._alloc(2 * len(self.buf), self.mv[:k])
        mv = self.mv[k:]
        got = self._guard(lambda: self.fh.readinto(mv)) or 0
        mv.release()
        self.consumed += got
        self.end += got
        self.eof = got == 0
        return got

    def offset(self) -> int:
        """Offset of the next unread byte in the (decompressed) stream."""
        return self.consumed - (self.end - self.pos)

    def next(self) -> bytes | None:
        while True:
            i = self.buf.find(b"\n", self.pos, self.end)
            if i >= 0:
                line = self.mv[self.pos : i + 1].tobytes()
                self.pos = i + 1
                self.lineno += 1
                return line
            if not self.fill():
                if self.pos == self.end:
                    return None
                line = self.mv[self.pos : self.end].tobytes()  # unterminated last line
                self.pos = self.end
                self.lineno += 1
                return line

    def expect(self, prefix: bytes, what: str) -> bytes:
        line = self.next()
        if line is None:
            raise FormatError(
                f"file ends inside a frame header (expected {what})", path=self.path, line=self.lineno + 1
            )
        if not line.startswith(prefix):
            raise FormatError(
                f"unexpected line {line[:60].decode(errors='replace').strip()!r}",
                path=self.path,
                line=self.lineno,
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
        """The next ``n`` lines as a list of bytes pieces (copied out of the buffer, not joined),
        and how many lines they hold (fewer at end of file).
        """
        parts = []
        need = n
        while need:
            if self.pos == self.end and not self.fill():
                break  # an error names the block's first line, as before
            c = _count_newlines(self.arr, self.pos, self.end)
            if c >= need:
                end = _nth_newline(self.buf, self.arr, self.pos, self.end, need)
                parts.append(self.mv[self.pos : end].tobytes())
                self.pos, need = end, 0
                break
            parts.append(self.mv[self.pos : self.end].tobytes())
            need -= c
            self.pos = self.end
        # as iterating over the file would, count an unterminated last line
        got = n - need + (1 if need and parts and not parts[-1].endswith(b"\n") else 0)
        self.lineno += got
        return parts, got


def _count_newlines(arr, pos: int, end: int) -> int:
    """Number of b"\\n" in ``arr[pos:end]`` (numpy's vectorised compare)."""
    return int(np.count_nonzero(arr[pos:end] == 10))


def _nth_newline(buf, arr, pos: int, end: int, k: int) -> int:
    """Offset just after the k-th newline of ``buf`` from ``pos`` (there are at least k before ``end``)."""
    if k <= 64:
        for _ in range(k):
            pos = buf.index(b"\n", pos, end) + 1
        return pos
    nl = np.flatnonzero(arr[pos:end] == 10)
    return pos + int(nl[k - 1]) + 1


# ---------------------------------------------------------- compiled parser
# Decimal text -> float64, correctly rounded (the value Python's float() gives): Clinger's
# fast path (at most 2**53 and |exponent| <= 22: one exact IEEE product or quotient), else
# the Eisel-Lemire algorithm (D. Lemire, "Number parsing at a gigabyte per second",
# Softw. Pract. Exp. 51, 2021; N. Mushtak & D. Lemire, "Fast number parsing without
# fallback", ibid. 53, 2023, which proves the 128-bit product always suffices), as in the
# fast_float library that CPython-independent parsers use.  Tokens beyond these (more than
# 19 significant digits, subnormal, overflowing) are left to float().
try:  # numba is a runtime dependency; without it the pandas path below is used
    import numba as _nb
except ImportError:  # pragma: no cover
    _nb = None

#: Blocks with fewer values than this are parsed by pandas (no compilation delay).
NUMBA_MIN_VALUES = 1_000_000
_SLOW = 4096  # tokens per buffer left to float(); more make the block take the pandas path
_MIN_PIECE = 1 << 20  # bytes of text per parsing thread, at least


def _pow5_128():
    """5**q for q in [-342, 308] as the 128-bit truncated (q >= 0) or rounded-up reciprocal
    (q < 0) significands of fast_float's table, split into high and low words.
    """
    hi, lo = np.empty(651, np.uint64), np.empty(651, np.uint64)
    for k, q in enumerate(range(-342, 309)):
        if q < 0:
            p5 = 5**-q
            z = (p5 - 1).bit_length()  # smallest z with 2**z >= 5**-q
            c = (1 << (z + 127 if q >= -27 else 2 * z + 128)) // p5 + 1
            c >>= max(0, c.bit_length() - 128)
        else:
            c = 5**q
            c = c << (128 - c.bit_length()) if c.bit_length() < 128 else c >> (c.bit_length() - 128)
        hi[k], lo[k] = c >> 64, c & ((1 << 64) - 1)
    return hi, lo


def _jit(**kw):
    """numba.njit (with the on-disk cache when numba can place one), or nothing without numba."""
    if _nb is None:  # pragma: no cover
        return lambda f: f
    try:
        return _nb.njit(**kw)
    except RuntimeError:  # pragma: no cover - no writable cache location
        kw.pop("cache", None)
        return _nb.njit(**kw)


_P5_HI, _P5_LO = _pow5_128()
_P10 = np.array([10.0**k for k in range(23)])  # exact doubles
_U32, _M32, _ONE, _MASK9, _TWO53 = (
    np.uint64(32),
    np.uint64(0xFFFFFFFF),
    np.uint64(1),
    np.uint64(0x1FF),
    np.uint64(1 << 53),
)


@_jit(inline="always")
def _mul128(a, b):
    a0, a1, b0, b1 = a & _M32, a >> _U32, b & _M32, b >> _U32
    p0, p1, p2, p3 = a0 * b0, a0 * b1, a1 * b0, a1 * b1
    mid = (p0 >> _U32) + (p1 & _M32) + (p2 & _M32)
    return p3 + (p1 >> _U32) + (p2 >> _U32) + (mid >> _U32), (p0 & _M32) | (mid << _U32)


@_jit(inline="always")
def _clz(w):
    n = 0
    for s in (32, 16, 8, 4, 2, 1):
        if (w >> np.uint64(64 - s)) == np.uint64(0):
            w = w << np.uint64(s)
            n += s
    return n


@_jit(inline="always")
def _to_double(w, q):
    """W * 10**q correctly rounded, for 0 < w < 10**19; NaN when left to float()."""
    if q >= -22 and q <= 22 and w <= _TWO53:
        v = float(w)
        return v * _P10[q] if q >= 0 else v / _P10[-q]
    if q < -342 or q > 308:
        return np.nan
    lz = _clz(w)
    w = w << np.uint64(lz)
    hi, lo = _mul128(w, _P5_HI[q + 342])
    if (hi & _MASK9) == _MASK9:
        h2, _ = _mul128(w, _P5_LO[q + 342])
        lo = lo + h2
        if h2 > lo:
            hi = hi + _ONE
    upper = np.int64(hi >> np.uint64(63))
    shift = np.uint64(upper + 9)
    mant = hi >> shift
    power2 = (((152170 + 65536) * q) >> 16) + 63 + upper - lz + 1023
    if power2 <= 0:
        return np.nan  # subnormal
    if lo <= _ONE and q >= -4 and q <= 23 and (mant & np.uint64(3)) == _ONE and (mant << shift) == hi:
        mant = mant & ~_ONE  # exactly halfway: round to even
    mant = (mant + (mant & _ONE)) >> _ONE
    if mant >= np.uint64(2 << 52):
        mant = np.uint64(1 << 52)
        power2 += 1
    if power2 >= 0x7FF:
        return np.nan  # overflow
    return math.ldexp(float(mant), power2 - 1075)


@_jit(nogil=True, cache=True)
def _parse_lines(buf, start, stop, final, colmap, out, row0, nrows, slow, nslow):
    """Parse at most ``nrows`` lines of ``buf[start:stop]`` into ``out[:, row0:]``: the value
    of column ``c`` goes to row ``colmap[c]`` of ``out`` (nowhere when it is negative).

    Fields are numbers ``[+-]digits[.digits][(e|E)[+-]digits]`` separated by runs of
    spaces or tabs (leading and trailing ones, and a CR before the LF, ignored); a line
    ends at b"\\n", or at ``stop`` when ``final``.  An unfinished line is left unread.
    Tokens whose value is left to float() are listed in ``slow`` (row, column, start,
    end) from index ``nslow``.  Returns (next offset, lines read, nslow, first bad line
    or -1): a bad line (not exactly ``len(colmap)`` numbers) is still consumed.
    """
    ncols = colmap.shape[0]
    cap = slow.shape[0]
    i = start
    r = 0
    bad = -1
    while r < nrows and i < stop:
        line, ns_line = i, nslow
        c = 0
        ok = True
        eol = False
        while True:
            while i < stop and (buf[i] == 32 or buf[i] == 9):
                i += 1
            if i >= stop:
                eol = final
                break
            ch = buf[i]
            if ch == 10:
                i += 1
                eol = True
                break
            if ch == 13 and i + 1 < stop and buf[i + 1] == 10:
                i += 2
                eol = True
                break
            t0 = i
            neg = ch == 45
            if ch == 45 or ch == 43:
                i += 1
            w = np.uint64(0)
            m0 = i
            while i < stop and buf[i] == 48:  # leading zeros
                i += 1
            s = i
            while i < stop:
                d = np.int64(buf[i]) - 48
                if d < 0 or d > 9:
                    break
                w = w * np.uint64(10) + np.uint64(d)
                i += 1
            nd = i - s  # significant digits (w wraps beyond 19: left to float())
            q = 0
            anyd = i > m0
            if i < stop and buf[i] == 46:
                i += 1
                f = i
                if nd == 0:
                    while i < stop and buf[i] == 48:
                        i += 1
                s = i
                while i < stop:
                    d = np.int64(buf[i]) - 48
                    if d < 0 or d > 9:
                        break
                    w = w * np.uint64(10) + np.uint64(d)
                    i += 1
                nd += i - s
                q = f - i
                anyd = anyd or i > f
            good = anyd
            if good and i < stop and (buf[i] == 101 or buf[i] == 69):
                i += 1
                eneg = False
                if i < stop and (buf[i] == 45 or buf[i] == 43):
                    eneg = buf[i] == 45
                    i += 1
                if i < stop and buf[i] >= 48 and buf[i] <= 57:
                    ex = 0
                    while i < stop and buf[i] >= 48 and buf[i] <= 57:
                        if ex < 100000000:  # saturates far beyond any |q| a line can offset
                            ex = ex * 10 + (buf[i] - 48)
                        i += 1
                    q += -ex if eneg else ex
                else:
                    good = False
            if i < stop:
                ch = buf[i]
                if not (ch == 32 or ch == 9 or ch == 10 or (ch == 13 and i + 1 < stop and buf[i + 1] == 10)):
                    good = False
            elif not final:
                break  # the token may go on in the next read
            if not good or c >= ncols:
                ok = False
                while i < stop and buf[i] != 10:
                    i += 1
                if i < stop:
                    i += 1
                    eol = True
                else:
                    eol = final
                break
            v = 0.0
            if nd > 19:
                v = np.nan
            elif w != 0:
                v = _to_double(w, q)
            if np.isnan(v):
                if nslow < cap:
                    slow[nslow, 0] = row0 + r
                    slow[nslow, 1] = colmap[c]
                    slow[nslow, 2] = t0
                    slow[nslow, 3] = i
                    nslow += 1
                else:
                    ok = False
            elif neg:
                v = -v
            k = colmap[c]
            if k >= 0:
                out[k, row0 + r] = v
            c += 1
        if not eol:
            i, nslow = line, ns_line
            break
        if (c != ncols or not ok) and bad < 0:
            bad = r
        r += 1
    return i, r, nslow, bad


def _compile() -> None:
    """Compile the line parser now (or load it from numba's cache); nothing without numba."""
    if _nb is not None:
        buf = np.frombuffer(b"1 2\n", np.uint8)
        _parse_lines(buf, 0, 4, False, np.arange(2), np.empty((2, 1)), 0, 1, np.empty((1, 4), np.int64), 0)


def _use_numba(n: int, ncols: int) -> bool:
    return _nb is not None and n * ncols >= NUMBA_MIN_VALUES


def _stream_parse(rd: _Lines, n: int, colmap: np.ndarray, nthreads: int, pool, scratch: dict):
    """Parse the next ``n`` rows straight out of ``rd``'s read buffer into a (kept columns, n)
    array (column ``c`` of the text is row ``colmap[c]``, or dropped when it is negative).

    The buffer is refilled as rows are consumed, so the frame's text is
    never held whole.  With ``nthreads`` > 1 each buffer is cut at line
    starts into pieces parsed at once (the compiled parser releases the
    GIL): the first into the array, the others into scratch arrays copied
    in once the row counts before them are known (a piece that cannot be
    placed is parsed again in the next round).  Returns (array, rows read,
    whether every row gave exactly ``len(colmap)`` numbers).
    """
    parse = _parse_lines  # compiled (or loaded from numba's cache) on first use
    ncols, nkeep = len(colmap), int((colmap >= 0).sum())
    out = np.empty((nkeep, n))
    slow = scratch.setdefault("slow", np.empty((_SLOW, 4), np.int64))
    row, clean = 0, True

    def fix(buf, sl, ns, row_shift):
        # tokens the compiled parser leaves to float(): rare (subnormals, > 19 digits, overflow)
        for r, c, a, b in sl[:ns].tolist():
            if c >= 0:
                out[c, r + row_shift] = float(buf[a:b])

    while row < n:
        if rd.eof:
            if rd.pos == rd.end:
                break
            stop, final = rd.end, True
        else:
            last = rd.buf.rfind(b"\n", rd.pos, rd.end)
            if last < 0:
                rd.fill()
                continue
            stop, final = last + 1, False
        start, left = rd.pos, n - row
        k = 1 if final else max(1, min(nthreads, (stop - start) // _MIN_PIECE))
        cuts = [start]
        for t in range(1, k):
            c = rd.buf.find(b"\n", start + (stop - start) * t // k, stop) + 1
            if c > cuts[-1] and c < stop:
                cuts.append(c)
        cuts.append(stop)
        futures = []
        for j in range(1, len(cuts) - 1):
            a, b = cuts[j], cuts[j + 1]
            cap = (b - a) // (2 * ncols) + 1  # a row of ncols numbers takes 2 * ncols bytes at least
            tmp = scratch.get(("tmp", j, nkeep))
            if tmp is None or tmp.shape[1] < cap:
                tmp = scratch[("tmp", j, nkeep)] = np.empty((nkeep, cap * 5 // 4 + 1))
            sl = scratch.setdefault(("slow", j), np.empty((_SLOW, 4), np.int64))
            fut = pool.submit(parse, rd.arr, a, b, False, colmap, tmp, 0, min(left, tmp.shape[1]), sl, 0)
            futures.append((a, b, tmp, sl, fut))
        pos, got, ns, bad = parse(rd.arr, start, cuts[1], final, colmap, out, row, left, slow, 0)
        fix(rd.buf, slow, ns, 0)
        clean &= bad < 0
        row += got
        ok = pos == cuts[1]
        rd.pos = pos
        for a, b, tmp, sl, fut in futures:
            p, g, ns, bad = fut.result()
            if ok and p == b and g <= n - row:
                out[:, row : row + g] = tmp[:, :g]
                fix(rd.buf, sl, ns, row)
                clean &= bad < 0
                row += g
                rd.pos = p
            else:
                ok = False  # parsed again from rd.pos in the next round
    rd.lineno += row
    return out, row, clean


def _split_lines(data: bytes) -> list:
    """The rows as the file iterator gave them (split at b"\\n" only)."""
    lines = data.split(b"\n")
    if lines[-1] == b"":
        lines.pop()
    return lines


class _SpanReader(io.RawIOBase):
    """A read-only stream over spans ``[bytes, start, end]`` of a list, read without joining them.

    Each span is dropped from the list as soon as it has been read, so that
    the text of a block is freed while the parser consumes it (the list must
    hold the only references to the bytes objects).
    """

    def __init__(self, spans):
        self.spans, self.i, self.pos = spans, 0, 0

    def readable(self):
        return True

    def readinto(self, b):
        spans = self.spans
        while self.i < len(spans):
            data, start, end = spans[self.i]
            k = min(len(b), end - start - self.pos)
            if k > 0:
                a = start + self.pos
                b[:k] = memoryview(data)[a : a + k]
                self.pos += k
                return k
            spans[self.i] = None  # consumed: free the text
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
    """Split the text in ``parts`` at line starts into at most ``nthreads`` lists of spans
    ``(bytes, start, end)``.  ``parts`` is emptied: the spans then hold the only references.
    """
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
    bounds = [(0, 0)] + cuts + [(len(parts) - 1, len(parts[-1]))]
    out = []
    for (k0, o0), (k1, o1) in zip(bounds[:-1], bounds[1:]):
        if (k1, o1) <= (k0, o0):
            continue
        spans = [[parts[k], o0 if k == k0 else 0, o1 if k == k1 else len(parts[k])] for k in range(k0, k1 + 1)]
        spans = [sp for sp in spans if sp[2] > sp[1]]
        if spans:
            out.append(spans)
    parts.clear()
    return out


_ROWS = 1 << 16  # rows per pandas chunk: the parsed rows are copied into the frame's array chunk by chunk


def _span_rows(spans, last):
    """Rows in a list of spans: its newlines, plus an unterminated last line of the block."""
    k = 0
    for data, s, e in spans:
        k += int(np.count_nonzero(np.frombuffer(data, np.uint8, count=e - s, offset=s) == 10))
    if last:
        data, s, e = spans[-1]
        k += data[e - 1] != 10
    return k


def _fast_parse(parts, n, columns):
    """Parse rows of values separated by single spaces, as LAMMPS writes them; None if they are not.

    ``parts`` (a list of bytes pieces) is consumed: the text is freed while
    it is parsed, so a None result means the caller must read it again.
    Dump local rows end with one space: an extra column then must be empty
    on every row.  The result is returned only when every row gave exactly
    len(columns) non-NaN numbers, which is then exactly what the whitespace
    parse of :func:`_parse_rows` gives too.  Large blocks are cut at line
    starts and parsed in threads (pandas' C parser releases the GIL).  Each
    piece is read by pandas in chunks of rows copied straight into one
    (ncols, n) array, so memory holds that array, a chunk and the text not
    yet parsed (no DataFrame consolidation copy, no join copy).
    """
    import pandas as pd

    head = parts[0][: parts[0].find(b"\n")]
    trailing = head.endswith(b" ")
    names = list(columns) + [_TRAIL] if trailing else list(columns)
    kw = {"sep": " ", "header": None, "names": names, "engine": "c", **EXACT_FLOATS}
    if trailing:
        kw.update(
            dtype={**dict.fromkeys(columns, np.float64), _TRAIL: object},
            keep_default_na=False,
            na_values={_TRAIL: [""]},
        )
    else:
        kw["dtype"] = np.float64
    total = sum(len(p) for p in parts)
    nthreads = max(1, min(_n_threads(), total // _PIECE))
    pieces = _pieces(parts, nthreads)
    rows = [_span_rows(sp, i == len(pieces) - 1) for i, sp in enumerate(pieces)]
    if sum(rows) != n:
        return None
    starts = np.concatenate([[0], np.cumsum(rows)]).tolist()
    out = np.empty((len(columns), n))

    def parse(k):
        spans = pieces[k]
        pieces[k] = None
        r, r1 = starts[k], starts[k + 1]
        try:
            with pd.read_csv(_SpanReader(spans), chunksize=_ROWS, **kw) as reader:
                for df in reader:
                    if not isinstance(df.index, pd.RangeIndex):
                        return False
                    if trailing and not df[_TRAIL].isna().all():
                        return False
                    m = len(df)
                    if r + m > r1:
                        return False
                    for j, c in enumerate(columns):
                        out[j, r : r + m] = df[c].to_numpy()
                    if np.isnan(out[:, r : r + m]).any():
                        return False
                    r += m
        except (ValueError, pd.errors.ParserError):
            return False
        finally:
            spans.clear()
        return r == r1

    if len(pieces) == 1:
        ok = [parse(0)]
    else:
        from concurrent.futures import ThreadPoolExecutor

        with ThreadPoolExecutor(len(pieces)) as ex:
            ok = list(ex.map(parse, range(len(pieces))))
    if not all(ok):
        return None
    return _frame_table(out, columns)


def _frame_table(out, columns):
    """The (ncols, n) array as a DataFrame of its rows' columns (no copy)."""
    import pandas as pd

    return pd.DataFrame(out.T, columns=list(columns), copy=False)


def _parse_rows(path, holder, n, columns, first_line, reread=None):
    """Parse the n rows held by ``holder.pop()`` (a list of bytes pieces; the caller's
    only reference, so the text is freed as soon as it is parsed).

    ``reread()``, when given, returns the block's text again (from the file)
    for the slow path; without it the text is kept until the fast parse is
    done.  Returns (DataFrame, whether the fast parse failed).
    """
    import pandas as pd

    parts = holder.pop()
    if n == 0:
        return pd.DataFrame({c: np.zeros(0) for c in columns}), False
    if reread is None:
        df = _fast_parse(list(parts), n, columns)
    else:
        df = _fast_parse(parts, n, columns)
        parts = None
    if df is not None:
        return df, False
    data = b"".join(parts) if parts is not None else reread()
    del parts
    try:
        df = pd.read_csv(
            io.BytesIO(data), sep=r"\s+", header=None, names=columns, dtype=np.float64, engine="c", **EXACT_FLOATS
        )
    except (ValueError, pd.errors.ParserError):
        df = None
    if df is None or len(df) != n or df.isna().to_numpy().any():
        _locate_bad_row(path, _split_lines(data), columns, first_line)
    return df, True


def _reread(path, offset, size):
    """``size`` bytes at ``offset`` of the (decompressed) file, read again."""
    fh, raw = _open_binary(path)
    try:
        if fh is raw:
            raw.seek(offset)
        else:
            left = offset
            while left > 0:
                chunk = fh.read(min(left, _CHUNK))
                if not chunk:
                    break
                left -= len(chunk)
        data = fh.read(size)
    except (OSError, EOFError, zlib.error, gzip.BadGzipFile) as exc:
        raise FormatError(f"corrupt or truncated compressed data ({exc})", path=path) from None
    finally:
        fh.close()
        raw.close()
    if len(data) != size:
        raise FormatError("the file changed while it was read", path=path)
    return data


def _locate_bad_row(path, lines, columns, first_line):
    """Slow path, only after a failed parse: name the first bad line and column."""
    k = len(columns)
    for i, raw in enumerate(lines):
        words = raw.split()
        if len(words) != k:
            raise FormatError(
                f"row has {len(words)} values, the header names {k} columns",
                path=path,
                line=first_line + i,
                expected=" ".join(columns),
            )
        for c, w in zip(columns, words):
            try:
                if b"_" in w:  # float() takes "1_000"; no parser of dump text does
                    raise ValueError(w)
                v = float(w)
            except ValueError:
                raise FormatError(
                    f"non-numeric value {w.decode(errors='replace')!r}", path=path, line=first_line + i, column=c
                ) from None
            if not np.isfinite(v):
                raise FormatError(f"non-finite value {w.decode()!r}", path=path, line=first_line + i, column=c)
    raise FormatError("cannot parse the rows of this frame", path=path, line=first_line)  # pragma: no cover


def _check_finite(data, path, first_line) -> None:
    """Raise FormatError at the first NaN or infinite value of a parsed frame
    (both parsers take "nan" and "inf" tokens; a dump holding one is broken).
    """
    for c in data.columns:
        col = data[c].to_numpy()
        if col.dtype.kind == "f" and not np.isfinite(col).all():
            r = int(np.flatnonzero(~np.isfinite(col))[0])
            raise FormatError(f"non-finite value {float(col[r])!r}", path=path, line=first_line + r, column=c)


def iter_dump(path) -> Iterator[DumpBlock]:
    """Iterate lazily over the frames of a LAMMPS text dump (atoms or local).

    Memory holds one frame at a time.  Raises :class:`FormatError` naming
    the line on a malformed header, a truncated frame, a row with the wrong
    number of values, a non-numeric or non-finite value, or corrupt gzip data.
    """
    return _iter_dump(path)


def _iter_dump(path, keep=None) -> Iterator[DumpBlock]:
    """:func:`iter_dump`; with ``keep`` (column names), the blocks' data may hold only those
    of the file's columns (every column is still checked).
    """
    path = os.fspath(path)
    fh, raw = _open_binary(path)
    rd = _Lines(path, fh)
    keep_text = False
    nthreads, pool, scratch = _n_threads(), None, {}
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
                raise FormatError(
                    f"unexpected line {line[:60].decode(errors='replace').strip()!r}",
                    path=path,
                    line=rd.lineno,
                    expected="ITEM: TIMESTEP",
                )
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
                    raise FormatError(
                        f"box line has {len(vals)} numbers",
                        path=path,
                        line=rd.lineno,
                        expected=f"{ncol} numbers for BOX BOUNDS {box_header}",
                    )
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
            offset = rd.offset()
            if n and not keep_text and _use_numba(n, len(columns)):
                if pool is None and nthreads > 1:
                    from concurrent.futures import ThreadPoolExecutor

                    pool = ThreadPoolExecutor(nthreads - 1)
                kept = [c for c in columns if keep is None or c in keep]
                colmap = np.full(len(columns), -1, np.int64)
                colmap[[columns.index(c) for c in kept]] = np.arange(len(kept))
                arr, got, clean = _stream_parse(rd, n, colmap, nthreads, pool, scratch)
                if got < n:
                    raise FormatError(
                        f"frame at timestep {step} is truncated: {got} of {n} rows", path=path, line=rd.lineno + 1
                    )
                if clean:
                    data = _frame_table(arr, kept)
                # no reference to the array stays here (the caller may release the block's data)
                del arr
                if not clean:
                    # a row the compiled parser does not take: read the text again and
                    # parse it with pandas, naming the bad row (then keep the text)
                    text = _reread(path, offset, rd.offset() - offset)
                    data, _ = _parse_rows(path, [[text]], n, columns, first, None)
                    del text
                    keep_text = True
            else:
                text, got = rd.block(n)
                if got < n:
                    raise FormatError(
                        f"frame at timestep {step} is truncated: {got} of {n} rows",
                        path=path,
                        line=rd.lineno + 1,
                    )
                holder = [text]
                size = sum(len(t) for t in text)
                del text
                # the text is freed while it is parsed; on a failed fast parse it is read
                # again from the file (after one failure, kept for the rest of the file)
                reread = None if keep_text else (lambda o=offset, s=size: _reread(path, o, s))
                data, failed = _parse_rows(path, holder, n, columns, first, reread)
                keep_text = keep_text or failed
            _check_finite(data, path, first)
            block = DumpBlock(path, step, kind, box_header, np.array(rows), columns, data, first, time, units)
            del data
            yield block
            del block  # the caller's reference is the only one while the next frame is read
    finally:
        if pool is not None:
            pool.shutdown()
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
        raise FormatError(
            f"id {float(v[i])!r} is not an integer below 2**53", path=block.path, line=block.first_line + i, column=name
        )
    return v.astype(np.int64)


def _positions(block: DumpBlock, cell: Cell) -> np.ndarray:
    cols = set(block.columns)
    H = cell.matrix
    for names, scaled in (
        (("x", "y", "z"), False),
        (("xu", "yu", "zu"), False),
        (("xs", "ys", "zs"), True),
        (("xsu", "ysu", "zsu"), True),
    ):
        if set(names) <= cols:
            r = np.column_stack([block.column(c) for c in names])
            if scaled:
                r = cell.origin + r @ H
            return r
    raise FormatError(
        "no atom positions (x y z, xu yu zu, xs ys zs or xsu ysu zsu)",
        path=block.path,
        line=block.first_line - 1,
        expected="position columns",
    )


def _particles(block: DumpBlock, cell: Cell, dim: int) -> Particles:
    cols = set(block.columns)
    pos = _positions(block, cell)[:, :dim]
    radius = None
    if "radius" in cols:
        radius = block.column("radius")
    elif "diameter" in cols:
        radius = 0.5 * block.column("diameter")
    vel = (
        np.column_stack([block.column(c) for c in ("vx", "vy", "vz")])[:, :dim] if {"vx", "vy", "vz"} <= cols else None
    )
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


def _force(block: DumpBlock, mapping: Mapping) -> np.ndarray:
    """The force columns of the mapping (``force``, or ``force_normal`` + ``force_tangential``),
    three columns filled one by one (no temporary (n, 3) arrays).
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


def _mapped_columns(mapping: Mapping) -> set:
    """The column names a contact mapping refers to (None, all columns, for a malformed one:
    its error is raised where it was).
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

        def lookup(ids):
            inside = (ids >= 0) & (ids <= top)
            idx = lut[np.where(inside, ids, 0)]
            ok = inside & (idx >= 0)
            if not ok.all():
                return None, int(np.argmin(ok))
            return idx, None

        return lookup

    def lookup(ids):
        try:
            return particles.index_of(ids), None
        except ContactDataError as exc:
            return None, exc.index

    return lookup


def _minimum_image(cell: Cell, dx: np.ndarray) -> np.ndarray:
    """``cell.minimum_image(dx)``, elementwise for a periodic orthogonal cell (the same numbers:
    the off-diagonal products are exact zeros), in place on ``dx``.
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
    """The contact set of a dump local block; with ``release``, the block's data is dropped
    as soon as its columns are extracted (the block must then not be used again).
    """
    _check_mapping(mapping, block.path)
    id1, id2 = _ids(block, mapping["id1"]), _ids(block, mapping["id2"])
    n = len(id1)
    # every column is copied out before the checks, so that the block's data can go first
    f = _force(block, mapping)
    cp = _mapped(block, mapping, "contact_point")[:, :dim] if "contact_point" in mapping else None
    if release:
        object.__setattr__(block, "data", None)
    if n:
        a, b = np.minimum(id1, id2), np.maximum(id1, id2)
        key = a * (int(b.max()) + 1) + b
        import pandas as pd

        if not pd.Index(key).is_unique:  # a hash table: O(n), no sort unless there are duplicates
            key = np.sort(key)
            dup = key[1:] == key[:-1]
            k = key[1:][dup][0]
            i = int(np.flatnonzero(a * (int(b.max()) + 1) + b == k)[1])
            raise FormatError(
                f"duplicated contact between atoms {a[i]} and {b[i]}", path=block.path, line=block.first_line + i
            )
        del a, b, key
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
            raise FormatError("read as 2D but contact forces have a z component; pass dim=3", path=block.path)
        f = np.ascontiguousarray(f[:, :2])
    x = particles.position
    dx = x[i2]
    dx -= x[i1]
    del i1, i2
    branch = _minimum_image(cell, dx)
    del dx
    return _sphere_contacts(block, id1, id2, branch, f, cp, cell.volume, dim)


def _row_norms(a: np.ndarray, rows: int = 1 << 16) -> np.ndarray:
    """``np.linalg.norm(a, axis=1)`` (the same numbers), by chunks of rows: no (n, d) temporary."""
    out = np.empty(len(a))
    for s in range(0, len(a), rows):
        out[s : s + rows] = np.linalg.norm(a[s : s + rows], axis=1)
    return out


def _sphere_contacts(block: DumpBlock, id1, id2, branch, f, cp, volume, dim) -> ContactSet:
    """Contacts of disks/spheres (normal = l/|l|); errors name the dump line of the contact."""
    n = len(id1)
    lb = _row_norms(branch)
    if n and (lb == 0).any():
        i = int(np.flatnonzero(lb == 0)[0])
        raise FormatError("contact between coincident atoms", path=block.path, line=block.first_line + i)
    normal, normalize = (branch / lb[:, None], True) if n else (branch, True)
    del lb
    if n:
        # what ContactSet(normalize=True) would do to l/|l|, done in place (one (n, d) array less)
        ln = np.sqrt(_rowdot(normal, normal))
        if np.isfinite(ln).all() and (ln > 0).all():
            np.divide(normal, ln[:, None], out=normal)
            normalize = False
        del ln
    try:
        return ContactSet(
            id1, id2, branch, normal, f, contact_point=cp, volume=volume, dim=dim, normalize=normalize, copy=False
        )
    except ContactDataError as exc:
        line = None if exc.index is None else block.first_line + exc.index
        raise FormatError(str(exc), path=block.path, line=line) from None


def _frame(atoms: DumpBlock, contacts, dim, mapping, release: bool = False) -> Frame:
    """The frame of an atom block and its contact block; with ``release`` (blocks private to
    the caller), each block's data is dropped as soon as it has been converted.

    ``contacts`` may be a function returning the contact block: it is then
    read once the particles are built (and, with ``release``, the atom
    block's data dropped), so that both blocks are never held at once.
    """
    if atoms.kind != "ATOMS":
        raise FormatError(
            "this is a dump local (ENTRIES); pass the atom dump first and this one as contacts=", path=atoms.path
        )
    cell3 = atoms.cell()
    d = _detect_dim(atoms, cell3, dim)
    cell = _cell_dim(cell3, d)
    particles = _particles(atoms, cell3, d)
    if release:
        object.__setattr__(atoms, "data", None)
    meta = {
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
            raise FormatError("contacts= must be a dump local file (ITEM: ENTRIES)", path=contacts.path)
        if contacts.step != atoms.step:
            raise FormatError(
                f"timestep {contacts.step} of the contact dump does not match timestep {atoms.step} "
                f"of the atom dump {atoms.path}",
                path=contacts.path,
                line=None,
            )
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
    path, contacts=None, *, dim: int | None = None, mapping: Mapping | None = None, **mapping_kw
) -> Iterator[Frame]:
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
        if contacts is not None and next(contacts_it, None) is not None:
            raise FormatError("the contact dump has more frames than the atom dump", path=os.fspath(contacts))


def read_frame(
    path,
    contacts=None,
    *,
    dim: int | None = None,
    step: int | None = None,
    mapping: Mapping | None = None,
    **mapping_kw,
) -> Frame:
    """Read one frame (the first, or the one at ``step``); see :func:`iter_frames`."""
    with closing(iter_frames(path, contacts, dim=dim, mapping=mapping, **mapping_kw)) as frames:
        for fr in frames:
            if step is None or fr.step == step:
                return fr
    raise FormatError(
        f"no frame at timestep {step}" if step is not None else "no frame in this file", path=os.fspath(path)
    )
