"""Strict numbers, bounded lines and header counts for the YADE and neutral-table readers (private).

Python's ``float()`` and ``int()`` take more than a number in a file:
``1_000``, non-ASCII digits (``"١٢"``), surrounding blanks.  The readers of
this package's YADE formats and of the neutral table take only the ASCII
decimal grammar below, and read lines no longer than :data:`MAX_LINE_BYTES`
(a file without line ends, ``/dev/zero``, fails after one chunk).

The line bound, the line reader and the strict float of one token are those of
the shared text layer (:mod:`._text`), re-exported here.
"""

from __future__ import annotations

import io
import os
import re
from collections.abc import Sequence

import numpy as np

from granfabric.errors import FormatError

from ._text import (
    DECOMPRESSION_ERRORS,
    MAX_LINE_BYTES,
    check_line_lengths,
    compression,
    open_binary,
    read_lines,
    strict_float,
)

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
        self.run = check_line_lengths(chunk, self.path, self.lines + 1, run=self.run, max_line=self.max_line)
        self.lines += int(np.count_nonzero(np.frombuffer(chunk, np.uint8) == 10))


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
