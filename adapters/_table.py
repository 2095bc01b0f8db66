"""Numeric text tables read fast: one reused buffer, a compiled parser, threads (private).

:class:`Lines` reads a binary stream line by line through one preallocated
buffer that is reused for the whole file.  :class:`TableReader` converts the
next ``n`` rows of numbers of that stream into float64 columns:

* large tables (at least ``compiled_min`` values, numba installed) by the
  compiled parser of :mod:`granfabric.adapters._numparse`, straight out of
  the read buffer, in threads, into one array, so memory holds the array
  and the buffer, never the table's text;
* small tables, and rows the compiled parser does not take (``inf``, other
  separators), by pandas' C parser, in threads for large tables, the text
  freed while it is parsed;
* a failed parse by a slow path that names the first bad line and column.

Values are correctly rounded (what Python's ``float()`` gives) on every
path.  The file's grammar (headers, column names, what the numbers mean)
belongs to the caller.
"""

from __future__ import annotations

import functools
import importlib.util
import io
import itertools
import os
from typing import TYPE_CHECKING

import numpy as np

from granfabric.errors import FormatError

if TYPE_CHECKING:
    from concurrent.futures import ThreadPoolExecutor

from ._text import (
    DECOMPRESSION_ERRORS,
    MAX_LINE_BYTES,
    bytes_left,
    bytes_left_estimate,
    check_line_lengths,
    compression,
    open_binary,
)

__all__ = ["CHUNK", "MIN_PIECE", "Lines", "TableReader", "check_finite", "reread", "thread_count"]

CHUNK = 1 << 23  # bytes of the reusable read buffer (grown only for a longer line)
PIECE_READ = 1 << 20  # bytes asked of a compressed stream at a time (its data up to a break is kept)
SLOW = 4096  # tokens per buffer left to float(); more make the block take the pandas path
MIN_PIECE = 1 << 20  # bytes of text per parsing thread, at least


@functools.cache
def numba_available() -> bool:
    """Whether numba can be imported (looked up once, without importing it)."""
    return importlib.util.find_spec("numba") is not None


class Lines:
    """Line reader over a binary stream that counts lines and turns I/O errors into FormatError.

    The stream is read with ``readinto`` into one preallocated buffer that
    is reused for the whole file (the unread tail is moved to its front
    before each read), so reading a frame allocates no text: the compiled
    parser (:func:`stream_parse`) converts rows straight out of the buffer.
    :meth:`block` copies a frame's text out of it for the pandas path.

    Compressed streams are read piece by piece: when the data is corrupt or
    cut, everything before the break is still delivered, and the error is
    raised (:meth:`broken`) only when a reader needs bytes beyond it, naming
    the line it breaks in and :attr:`where` (set by the caller, e.g. the
    frame being read).  A line longer than
    :data:`~granfabric.adapters._text.MAX_LINE_BYTES` is a FormatError.
    """

    def __init__(self, path, fh, size=None):
        self.path, self.fh, self.lineno = path, fh, 0
        self._alloc(size or CHUNK)
        self.pos = self.end = 0
        self.eof = False
        self.error: BaseException | None = None  # a decompression error, raised when its bytes are needed
        self.kind = compression(fh)
        self.where = ""  # e.g. " in the frame at timestep 100", for the error messages
        self.consumed = 0  # bytes read from the (decompressed) stream so far

    def _alloc(self, size, keep=b""):
        buf = bytearray(size)
        buf[: len(keep)] = keep
        self.buf, self.arr, self.mv = buf, np.frombuffer(buf, np.uint8), memoryview(buf)

    def broken(self, line: int) -> FormatError:
        """The FormatError for the decompression error met at ``line``."""
        return FormatError(
            f"corrupt or truncated compressed data{self.where} ({self.kind or 'stream'}: {self.error})",
            path=self.path,
            line=line,
        )

    def _read_into(self, k: int) -> int:
        """Read after byte ``k`` of the buffer, as much as fits; keep a decompression error for later."""
        if self.error is not None:
            return 0  # nothing is read after a break (the first error is the one reported)
        if self.kind is None:
            mv = self.mv[k:]
            try:
                return self.fh.readinto(mv) or 0
            except DECOMPRESSION_ERRORS as exc:
                self.error = exc
                return 0
            finally:
                mv.release()
        got, room = 0, len(self.buf) - k
        while got < room:
            try:
                b = self.fh.read1(min(PIECE_READ, room - got))
            except DECOMPRESSION_ERRORS as exc:
                self.error = exc
                break
            if not b:
                break
            self.buf[k + got : k + got + len(b)] = b
            got += len(b)
        return got

    def fill(self, line: int | None = None) -> int:
        """Move the unread bytes to the front of the buffer and read more after them; 0 at end of file.

        ``line`` is the number of the unfinished line the unread bytes hold
        (default the line after :attr:`lineno`).  The buffer grows only when
        it is full of one unfinished line.

        Raises
        ------
        FormatError
            The unfinished line is already longer than ``MAX_LINE_BYTES``.
        """
        if self.eof:
            return 0
        k = self.end - self.pos
        if k > MAX_LINE_BYTES:
            check_line_lengths(self.mv[self.pos : self.end], self.path, self.lineno + 1 if line is None else line)
        if self.pos:
            self.arr[:k] = self.arr[self.pos : self.end]  # numpy copes with the overlap
        self.pos, self.end = 0, k
        if k == len(self.buf):
            self._alloc(2 * len(self.buf), self.mv[:k])
        got = self._read_into(k)
        self.consumed += got
        self.end += got
        self.eof = got == 0
        return got

    def left(self) -> int | None:
        """An upper bound on the bytes left to read (None when unknown: compressed or not a regular file)."""
        raw = bytes_left(self.fh)
        return None if raw is None else raw + self.end - self.pos

    def left_estimate(self) -> int | None:
        """An estimate of the bytes left (see :func:`~granfabric.adapters._text.bytes_left_estimate`)."""
        raw = bytes_left_estimate(self.fh, self.consumed)
        return None if raw is None else raw + self.end - self.pos

    def offset(self) -> int:
        """Offset of the next unread byte in the (decompressed) stream."""
        return self.consumed - (self.end - self.pos)

    def next(self) -> bytes | None:
        """The next line (with its line end), or None at the end of the file.

        Raises
        ------
        FormatError
            Corrupt or cut compressed data; a line longer than ``MAX_LINE_BYTES``.
        """
        while True:
            i = self.buf.find(b"\n", self.pos, self.end)
            if i >= 0:
                if i + 1 - self.pos > MAX_LINE_BYTES:
                    check_line_lengths(self.mv[self.pos : i + 1], self.path, self.lineno + 1)
                line = self.mv[self.pos : i + 1].tobytes()
                self.pos = i + 1
                self.lineno += 1
                return line
            if not self.fill():
                if self.error is not None:
                    raise self.broken(self.lineno + 1)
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
        """The next line converted by ``conv`` (bytes -> value; FormatError or ValueError if it cannot)."""
        line = self.next()
        if line is None:
            raise FormatError(f"file ends before the {what}", path=self.path, line=self.lineno + 1)
        try:
            return conv(line)
        except FormatError:
            raise
        except ValueError:
            raise FormatError(f"cannot read the {what} from {line[:40]!r}", path=self.path, line=self.lineno) from None

    def block(self, n: int) -> tuple:
        """The next ``n`` lines as a list of bytes pieces, and how many lines they hold.

        The pieces are copied out of the buffer, not joined; fewer than ``n``
        lines at end of file.
        """
        parts = []
        need = n
        run = 0  # length of the line the previous piece ended in
        while need:
            if self.pos == self.end and not self.fill():
                if self.error is not None:
                    raise self.broken(self.lineno + n - need + 1)
                break  # an error names the block's first line, as before
            c = _count_newlines(self.arr, self.pos, self.end)
            end = _nth_newline(self.buf, self.arr, self.pos, self.end, need) if c >= need else self.end
            run = check_line_lengths(self.mv[self.pos : end], self.path, self.lineno + n - need + 1, run=run)
            parts.append(self.mv[self.pos : end].tobytes())
            if c >= need:
                self.pos, need = end, 0
                break
            need -= c
            self.pos = self.end
        # as iterating over the file would, count an unterminated last line
        got = n - need + (1 if need and parts and not parts[-1].endswith(b"\n") else 0)
        self.lineno += got
        return parts, got


def _count_newlines(arr, pos: int, end: int) -> int:
    r"""Number of b"\n" in ``arr[pos:end]`` (numpy's vectorised compare)."""
    return int(np.count_nonzero(arr[pos:end] == 10))


def _nth_newline(buf, arr, pos: int, end: int, k: int) -> int:
    """Offset just after the k-th newline of ``buf`` from ``pos`` (there are at least k before ``end``)."""
    if k <= 64:
        for _ in range(k):
            pos = buf.index(b"\n", pos, end) + 1
        return pos
    nl = np.flatnonzero(arr[pos:end] == 10)
    return pos + int(nl[k - 1]) + 1


def _capacity(rd: Lines, n: int, ncols: int) -> int:
    """Rows to allocate before reading a table of ``n`` rows: ``n``, unless the file cannot hold them.

    A header count is never trusted for an allocation: the rows are
    estimated from the bytes left in the file (the compression ratio so far
    for a compressed one) and the length of the rows in the read buffer,
    with a margin of two; the array grows if the estimate is short.
    """
    if rd.end == rd.pos:
        rd.fill()
    est = rd.left_estimate()
    if est is None:
        return min(n, 1 << 16)
    sample = rd.buf.find(b"\n", rd.pos, min(rd.end, rd.pos + 64 * 4096))
    row_bytes = max(2 * ncols, (sample - rd.pos + 1) if sample >= 0 else 2 * ncols)
    rows = 2 * est // row_bytes + 1024
    hard = rd.left()  # a plain file: every row takes at least 2 bytes per column
    if hard is not None:
        rows = min(rows, (hard + 1) // (2 * ncols))
    return max(1, min(n, rows))


def stream_parse(rd: Lines, n: int, colmap: np.ndarray, nthreads: int, pool, scratch: dict):
    """Parse the next ``n`` rows straight out of ``rd``'s read buffer into a (kept columns, n) array.

    Column ``c`` of the text is row ``colmap[c]``, or dropped when it is
    negative.  The buffer is refilled as rows are consumed, so the frame's text is
    never held whole.  With ``nthreads`` > 1 each buffer is cut at line
    starts into pieces parsed at once (the compiled parser releases the
    GIL): the first into the array, the others into scratch arrays copied
    in once the row counts before them are known (a piece that cannot be
    placed is parsed again in the next round).  The array is sized by
    :func:`_capacity` (``n`` for a file that can hold ``n`` rows) and grown
    if needed.  Returns (array, rows read, whether every row gave exactly
    ``len(colmap)`` numbers and no line was longer than ``MAX_LINE_BYTES``).

    Raises
    ------
    FormatError
        The compressed data breaks before ``n`` rows (naming the line).
    """
    from ._numparse import parse_lines as parse  # imports numba; compiled (or loaded from its cache) on first use

    ncols, nkeep = len(colmap), int((colmap >= 0).sum())
    cap = _capacity(rd, n, ncols)
    out = np.empty((nkeep, cap))
    slow = scratch.setdefault("slow", np.empty((SLOW, 4), np.int64))
    row, clean = 0, True

    def fix(buf, sl, ns, row_shift):
        # tokens the compiled parser leaves to float(): rare (subnormals, > 19 digits, overflow)
        for r, c, a, b in sl[:ns].tolist():
            if c >= 0:
                out[c, r + row_shift] = float(buf[a:b])

    while row < n:
        if row == cap:
            cap = min(n, 2 * cap)
            grown = np.empty((nkeep, cap))
            grown[:, :row] = out[:, :row]
            out = grown
            del grown
        if rd.eof:
            if rd.error is not None:
                raise rd.broken(rd.lineno + row + 1)
            if rd.pos == rd.end:
                break
            stop, final = rd.end, True
        else:
            last = rd.buf.rfind(b"\n", rd.pos, rd.end)
            if last < 0:
                rd.fill(rd.lineno + row + 1)
                continue
            stop, final = last + 1, False
        start, left = rd.pos, cap - row
        k = 1 if final else max(1, min(nthreads, (stop - start) // MIN_PIECE))
        cuts = [start]
        for t in range(1, k):
            c = rd.buf.find(b"\n", start + (stop - start) * t // k, stop) + 1
            if c > cuts[-1] and c < stop:
                cuts.append(c)
        cuts.append(stop)
        futures = []
        for j in range(1, len(cuts) - 1):
            a, b = cuts[j], cuts[j + 1]
            cap_j = (b - a) // (2 * ncols) + 1  # a row of ncols numbers takes 2 * ncols bytes at least
            tmp = scratch.get(("tmp", j, nkeep))
            if tmp is None or tmp.shape[1] < cap_j:
                tmp = scratch[("tmp", j, nkeep)] = np.empty((nkeep, cap_j * 5 // 4 + 1))
            sl = scratch.setdefault(("slow", j), np.empty((SLOW, 4), np.int64))
            fut = pool.submit(parse, rd.arr, a, b, False, colmap, tmp, 0, min(left, tmp.shape[1]), sl, 0)
            futures.append((a, b, tmp, sl, fut))
        pos, got, ns, bad = parse(rd.arr, start, cuts[1], final, colmap, out, row, left, slow, 0)
        fix(rd.buf, slow, ns, 0)
        clean &= bad < 0
        row += got
        ok = pos == cuts[1]
        rd.pos = pos
        for _a, b, tmp, sl, fut in futures:
            p, g, ns, bad = fut.result()
            if ok and p == b and g <= cap - row:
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
    r"""The rows as the file iterator gave them (split at b"\n" only)."""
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
PIECE = 1 << 23  # parse in parallel threads blocks of more than 2 such pieces


def thread_count(setting: int | None) -> int:
    """Threads for one large table: ``setting``, or the CPUs this process may use (at most 8) when None."""
    if setting is not None:
        return max(1, int(setting))
    try:
        return min(8, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return min(8, os.cpu_count() or 1)


def _pieces(parts, nthreads):
    """Split the text in ``parts`` at line starts into at most ``nthreads`` lists of spans ``(bytes, start, end)``.

    ``parts`` is emptied: the spans then hold the only references.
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
    bounds = [(0, 0), *cuts, (len(parts) - 1, len(parts[-1]))]
    out = []
    for (k0, o0), (k1, o1) in itertools.pairwise(bounds):
        if (k1, o1) <= (k0, o0):
            continue
        spans = [[parts[k], o0 if k == k0 else 0, o1 if k == k1 else len(parts[k])] for k in range(k0, k1 + 1)]
        spans = [sp for sp in spans if sp[2] > sp[1]]
        if spans:
            out.append(spans)
    parts.clear()
    return out


ROWS = 1 << 16  # rows per pandas chunk: the parsed rows are copied into the frame's array chunk by chunk


def _span_rows(spans, last):
    """Rows in a list of spans: its newlines, plus an unterminated last line of the block."""
    k = 0
    for data, s, e in spans:
        k += int(np.count_nonzero(np.frombuffer(data, np.uint8, count=e - s, offset=s) == 10))
    if last:
        data, s, e = spans[-1]
        k += data[e - 1] != 10
    return k


def _fast_parse(parts, n, columns, threads):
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

    from granfabric._pandas import EXACT_FLOATS

    head = parts[0][: parts[0].find(b"\n")]
    trailing = head.endswith(b" ")
    names = [*columns, _TRAIL] if trailing else list(columns)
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
    nthreads = max(1, min(threads, total // PIECE))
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
            with pd.read_csv(_SpanReader(spans), chunksize=ROWS, **kw) as reader:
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


def _parse_rows(path, holder, n, columns, first_line, threads, reread=None):
    """Parse the n rows held by ``holder.pop()``, a list of bytes pieces.

    The holder has the caller's only reference, so the text is freed as
    soon as it is parsed.  ``reread()``, when given, returns the block's text again (from the file)
    for the slow path; without it the text is kept until the fast parse is
    done.  Returns (DataFrame, whether the fast parse failed).
    """
    import pandas as pd

    from granfabric._pandas import EXACT_FLOATS

    parts = holder.pop()
    if n == 0:
        return pd.DataFrame({c: np.zeros(0) for c in columns}), False
    if reread is None:
        df = _fast_parse(list(parts), n, columns, threads)
    else:
        df = _fast_parse(parts, n, columns, threads)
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


def reread(path: str, offset: int, size: int) -> bytes:
    """``size`` bytes at ``offset`` of the (decompressed) file, read again."""
    with open_binary(path) as fh:
        try:
            if compression(fh) is None:
                fh.seek(offset)
            else:
                left = offset
                while left > 0:
                    chunk = fh.read(min(left, CHUNK))
                    if not chunk:
                        break
                    left -= len(chunk)
            data = fh.read(size)
        except DECOMPRESSION_ERRORS as exc:
            raise FormatError(f"corrupt or truncated compressed data ({exc})", path=path) from None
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
        for c, w in zip(columns, words, strict=True):
            v = None
            if b"_" not in w:  # float() takes "1_000"; no parser of dump text does
                try:
                    v = float(w)
                except ValueError:
                    pass
            if v is None:
                raise FormatError(
                    f"non-numeric value {w.decode(errors='replace')!r}", path=path, line=first_line + i, column=c
                )
            if not np.isfinite(v):
                raise FormatError(f"non-finite value {w.decode()!r}", path=path, line=first_line + i, column=c)
    raise FormatError("cannot parse the rows of this frame", path=path, line=first_line)  # pragma: no cover


def check_finite(data, path, first_line) -> None:
    """Raise FormatError at the first NaN or infinite value of a parsed table.

    Both parsers take "nan" and "inf" tokens; a dump holding one is broken.
    """
    for c in data.columns:
        col = data[c].to_numpy()
        if col.dtype.kind == "f" and not np.isfinite(col).all():
            r = int(np.flatnonzero(~np.isfinite(col))[0])
            raise FormatError(f"non-finite value {float(col[r])!r}", path=path, line=first_line + r, column=c)


class TableReader:
    """Reads tables of numbers, one after the other, from a :class:`Lines` stream.

    Parameters
    ----------
    lines : Lines
        The stream, positioned at a table's first row by the caller.
    threads : int
        Parsing threads for one large table (see :func:`thread_count`).
    compiled_min : int
        Tables of at least this many values take the compiled parser (when
        numba is installed); smaller ones pandas'.

    Notes
    -----
    After a table with a row the compiled parser does not take, the rest of
    the file goes through pandas with its text kept (a failed parse then
    needs no second read of the file).  Call :meth:`close` when done.
    """

    def __init__(self, lines: Lines, *, threads: int, compiled_min: int):
        self.lines, self.threads, self.compiled_min = lines, threads, compiled_min
        self.pool: ThreadPoolExecutor | None = None
        self.scratch: dict = {}
        self.keep_text = False

    def _compiled(self, n: int, ncols: int) -> bool:
        return n * ncols >= self.compiled_min and numba_available()

    def read(self, n: int, columns: list, keep=None):
        """The next ``n`` rows, of ``len(columns)`` numbers each, as float64 columns.

        Parameters
        ----------
        n : int
            Rows to read.
        columns : list of str
            The names of the row's numbers.
        keep : set of str, optional
            The only columns the result needs to hold (every column is still
            parsed and checked); default all.

        Returns
        -------
        data : pandas.DataFrame or None
            The columns (None when the file ends before ``n`` rows).
        got : int
            Rows read (``n`` unless the file ends first).

        Raises
        ------
        FormatError
            A row with the wrong number of values, a non-numeric or
            non-finite value (naming the line and column), corrupt
            compressed data, a line longer than ``MAX_LINE_BYTES``.  A count
            ``n`` larger than the rows left gives ``(None, rows read)``: no
            array is sized from ``n`` before the file shows it can hold the
            rows (see :func:`_capacity`).
        """
        rd = self.lines
        path = rd.path
        first = rd.lineno + 1
        if not columns:
            raise FormatError("no column names", path=path, line=rd.lineno, expected="column names after ITEM:")
        offset = rd.offset()
        if n and not self.keep_text and self._compiled(n, len(columns)):
            if self.pool is None and self.threads > 1:
                from concurrent.futures import ThreadPoolExecutor

                self.pool = ThreadPoolExecutor(self.threads - 1)
            kept = [c for c in columns if keep is None or c in keep]
            colmap = np.full(len(columns), -1, np.int64)
            colmap[[columns.index(c) for c in kept]] = np.arange(len(kept))
            arr, got, clean = stream_parse(rd, n, colmap, self.threads, self.pool, self.scratch)
            if got < n:
                return None, got
            if clean:
                data = _frame_table(arr, kept)
            # no reference to the array stays here (the caller may release the data)
            del arr
            if not clean:
                # a row the compiled parser does not take: read the text again and
                # parse it with pandas, naming the bad row (then keep the text)
                text = reread(path, offset, rd.offset() - offset)
                check_line_lengths(text, path, first)
                data, _ = _parse_rows(path, [[text]], n, columns, first, self.threads, None)
                del text
                self.keep_text = True
        else:
            text, got = rd.block(n)
            if got < n:
                return None, got
            holder = [text]
            size = sum(len(t) for t in text)
            del text
            # the text is freed while it is parsed; on a failed fast parse it is read
            # again from the file (after one failure, kept for the rest of the file)
            again = None if self.keep_text else (lambda o=offset, s=size: reread(path, o, s))
            data, failed = _parse_rows(path, holder, n, columns, first, self.threads, again)
            self.keep_text = self.keep_text or failed
        check_finite(data, path, first)
        return data, n

    def close(self) -> None:
        """Stop the parsing threads."""
        if self.pool is not None:
            self.pool.shutdown()
            self.pool = None
