"""Strict numbers, bounded lines and header counts for the YADE and neutral-table readers (private).

Python's ``float()`` and ``int()`` take more than a number in a file:
``1_000``, non-ASCII digits (``"١٢"``), surrounding blanks.  The readers of
this package's YADE formats and of the neutral table take only the ASCII
decimal grammar below, and read lines no longer than :data:`MAX_LINE_BYTES`
(a file without line ends, ``/dev/zero``, fails after one chunk).

The line bound lives here until the shared text layer (``_text.py``) has one
of its own.
"""

from __future__ import annotations

import io
import math
import os
import re
from collections.abc import Sequence

import numpy as np

from granfabric.errors import FormatError

from ._text import DECOMPRESSION_ERRORS, compression, open_binary

__all__ = [
    "MAX_COORDINATE",
    "MAX_LINE_BYTES",
    "BoundedLines",
    "BoundedStream",
    "check_magnitude",
    "parse_count",
    "parse_float_column",
    "parse_floats",
    "read_bounded",
    "read_lines",
    "strict_float",
]

#: Longest line (bytes, line end excluded) the readers of this module accept.
MAX_LINE_BYTES = 1 << 20

#: Largest absolute coordinate accepted where a reader computes distances
#: (its square and sums of squares stay finite).
MAX_COORDINATE = 1e100

_CHUNK = 1 << 22
_NUM = r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?"
_NUM_RE = re.compile(_NUM, re.ASCII)
_NUM_BRE = re.compile(_NUM.encode())
_NUM_BYTES = np.zeros(256, bool)
_NUM_BYTES[np.frombuffer(b"0123456789+-.eE", np.uint8)] = True
_NUM_BYTES0 = _NUM_BYTES.copy()
_NUM_BYTES0[0] = True  # the padding of numpy's fixed-width bytes
_NAN_RE = re.compile(r"[+-]?nan", re.ASCII | re.IGNORECASE)
_COUNT_RE = re.compile(r"[0-9]+", re.ASCII)


class BoundedLines:
    """Checks that the lines of a byte stream, fed chunk by chunk, are at most ``max_line`` bytes long."""

    def __init__(self, path: str, max_line: int = MAX_LINE_BYTES) -> None:
        self.path, self.max_line = path, max_line
        self.run = 0  # bytes since the last line end
        self.lines = 0  # line ends seen

    def feed(self, chunk) -> None:
        """Account for the next chunk; raise FormatError at the first line longer than the bound."""
        arr = np.frombuffer(chunk, np.uint8)
        ends = np.flatnonzero(arr == 10)
        if ends.size == 0:
            self.run += arr.size
            if self.run > self.max_line:
                self._raise(self.lines + 1)
            return
        lengths = np.diff(ends, prepend=-1) - 1
        lengths[0] += self.run
        long = np.flatnonzero(lengths > self.max_line)
        if long.size:
            self._raise(self.lines + int(long[0]) + 1)
        self.lines += int(ends.size)
        self.run = int(arr.size - ends[-1] - 1)
        if self.run > self.max_line:
            self._raise(self.lines + 1)

    def _raise(self, line: int) -> None:
        raise FormatError(
            f"line longer than {self.max_line} bytes (not a text table of this format?)",
            path=self.path,
            line=line,
            expected=f"lines of at most {self.max_line} bytes",
        )


def read_bounded(path, max_line: int = MAX_LINE_BYTES) -> bytes:
    """The whole (decompressed) content of a file, refusing a line longer than ``max_line`` bytes.

    Raises
    ------
    FormatError
        The file cannot be opened; a line too long (with its number);
        corrupt or truncated compressed data (with the line where it breaks).
    """
    path = os.fspath(path)
    check = BoundedLines(path, max_line)
    with open_binary(path) as fh:
        kind = compression(fh) or "compressed"
        chunks = []
        try:
            while True:
                b = fh.read(_CHUNK)
                if not b:
                    break
                check.feed(b)
                chunks.append(b)
        except DECOMPRESSION_ERRORS as exc:
            raise FormatError(f"corrupt or truncated {kind} data ({exc})", path=path, line=check.lines + 1) from None
    return b"".join(chunks)


def read_lines(path, max_line: int = MAX_LINE_BYTES) -> list[str]:
    """All lines of a (compressed or plain) UTF-8 text file, without line ends, each at most ``max_line`` bytes.

    Raises
    ------
    FormatError
        As :func:`read_bounded`, and bytes that are not UTF-8 (``not a text file``, with the line).
    """
    path = os.fspath(path)
    data = read_bounded(path, max_line)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        raise FormatError(f"not a text file ({exc.reason})", path=path, line=line) from None
    return text.splitlines()


def strict_float(tok: str, path, line, column=None, *, allow_nan: bool = False) -> float:
    """One token as a finite float of the ASCII decimal grammar (``nan`` too with ``allow_nan``).

    Raises
    ------
    FormatError
        ``non-numeric value`` (anything outside ``[+-]digits[.digits][e[+-]digits]``,
        such as ``1_000`` or non-ASCII digits) or ``non-finite value`` (``1e400``),
        naming the file, line and column.
    """
    if allow_nan and _NAN_RE.fullmatch(tok):
        return math.nan
    if not _NUM_RE.fullmatch(tok):
        kind = "non-finite" if _is_special(tok) else "non-numeric"
        raise FormatError(f"{kind} value {tok!r}", path=path, line=line, column=column)
    v = float(tok)
    if not math.isfinite(v):
        raise FormatError(f"non-finite value {tok!r}", path=path, line=line, column=column)
    return v


def _is_special(tok: str) -> bool:
    return tok.strip().lower().lstrip("+-") in ("nan", "inf", "infinity")


def parse_floats(tokens: Sequence[bytes]) -> tuple[np.ndarray, int | None, str]:
    """ASCII tokens as finite float64 values of the decimal grammar, checked without a loop per token.

    Every byte must be a digit, a sign, ``.``, ``e`` or ``E`` (no ``_``, no
    letters, no non-ASCII digits); numpy then refuses the malformed ones
    (``1e``, ``1.2.3``) and overflow gives a non-finite value.

    Returns
    -------
    values : ndarray
        The values (meaningless when a token is bad).
    bad : int or None
        Index of the first token that is not a finite number, or None.
    reason : str
        ``"non-numeric"`` or ``"non-finite"`` for the bad token.
    """
    if not tokens:
        return np.zeros(0), None, ""
    ok = _NUM_BYTES[np.frombuffer(b"".join(tokens), np.uint8)].all()
    vals = None
    if ok:
        try:
            vals = np.array(tokens, dtype=np.float64)
        except ValueError:
            pass
    if vals is None:
        for i, tok in enumerate(tokens):  # error path only
            if not _NUM_BRE.fullmatch(tok):
                text = tok.decode("ascii", "replace")
                return np.zeros(0), i, "non-finite" if _is_special(text) else "non-numeric"
        return np.zeros(0), 0, "non-numeric"  # pragma: no cover (every token matched the grammar)
    nonfin = ~np.isfinite(vals)
    if nonfin.any():
        return vals, int(np.flatnonzero(nonfin)[0]), "non-finite"
    return vals, None, ""


def parse_float_column(tokens: np.ndarray, *, allow_nan: bool = False) -> tuple[np.ndarray, int | None, str]:
    """A column of ASCII tokens (a numpy ``S`` array) as float64, checked without a loop per token.

    As :func:`parse_floats`; ``nan``, ``+nan``, ``-nan`` (any case) are NaN
    with ``allow_nan`` and non-finite otherwise.
    """
    if tokens.size == 0:
        return np.zeros(0), None, ""
    isnan = np.zeros(tokens.shape, bool)
    work = tokens
    plain = _NUM_BYTES0[np.frombuffer(tokens.tobytes(), np.uint8)].all()
    if not plain:  # letters somewhere: NaN literals, or an error
        low = np.char.lower(tokens)
        isnan = (low == b"nan") | (low == b"+nan") | (low == b"-nan")
        work = np.where(isnan, np.bytes_(b"0"), tokens)
        plain = _NUM_BYTES0[np.frombuffer(work.tobytes(), np.uint8)].all()
    vals = None
    if plain:
        try:
            vals = work.astype(np.float64)
        except ValueError:
            pass
    if vals is None:
        for i, tok in enumerate(work.tolist()):  # error path only
            if not _NUM_BRE.fullmatch(tok):
                return np.zeros(0), i, "non-finite" if _is_special(tok.decode("ascii")) else "non-numeric"
        return np.zeros(0), 0, "non-numeric"  # pragma: no cover (every token matched the grammar)
    nonfin = ~np.isfinite(vals) if allow_nan else ~np.isfinite(vals) | isnan
    if nonfin.any():
        return vals, int(np.flatnonzero(nonfin)[0]), "non-finite"
    vals[isnan] = np.nan
    return vals, None, ""


def parse_count(tok: str | None, path, line, what: str, *, limit: int | None = None) -> int:
    """A header count: ASCII digits only, at most ``limit`` (what the rest of the file can hold).

    Raises
    ------
    FormatError
        A missing count, one that is not a non-negative integer (``1500.0``, ``-1``,
        ``1e3``, ``1_000``), or one larger than ``limit``.
    """
    if tok is None:
        raise FormatError(f"{what} without a count", path=path, line=line, expected=f"{what} <non-negative integer>")
    if not _COUNT_RE.fullmatch(tok):
        raise FormatError(
            f"{what} count {tok!r} is not a non-negative integer",
            path=path,
            line=line,
            expected=f"{what} <non-negative integer>",
        )
    n = int(tok)
    if limit is not None and n > limit:
        raise FormatError(
            f"{what} count {n} is more than the rest of the file can hold ({limit})", path=path, line=line
        )
    return n


def check_magnitude(x: np.ndarray, path, line_of, what: str) -> None:
    """Refuse coordinates beyond :data:`MAX_COORDINATE` (distances would overflow).

    ``line_of(i)`` gives the line of row ``i`` (or None).
    """
    big = ~(np.abs(x) <= MAX_COORDINATE)
    if big.any():
        i = int(np.flatnonzero(big.reshape(len(x), -1).any(axis=1))[0])
        raise FormatError(
            f"coordinate {np.asarray(x[i]).tolist()} is beyond {MAX_COORDINATE:g}",
            path=path,
            line=line_of(i),
            column=what,
            expected=f"coordinates of magnitude at most {MAX_COORDINATE:g}",
        )


class BoundedStream(io.RawIOBase):
    """A raw binary stream over another, checking line lengths as it is read (for pandas)."""

    def __init__(self, raw, path: str, max_line: int = MAX_LINE_BYTES) -> None:
        super().__init__()
        self._raw = raw
        self.check = BoundedLines(path, max_line)

    def readable(self) -> bool:
        return True

    def close(self) -> None:
        if not self.closed:
            self._raw.close()
        super().close()

    def readinto(self, b) -> int:
        n = self._raw.readinto(b)
        if n:
            self.check.feed(memoryview(b)[:n])
        return n
