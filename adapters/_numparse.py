"""Decimal text to float64, correctly rounded, compiled with numba (private).

:func:`parse_lines` converts rows of whitespace-separated numbers straight
out of a byte buffer into the rows of a float64 array, releasing the GIL so
that pieces of one buffer can be parsed in threads.  Every value is the one
Python's ``float()`` gives (correct rounding, signed zeros): Clinger's fast
path (at most 2**53 and ``|exponent| <= 22``: one exact IEEE product or
quotient), else the Eisel-Lemire algorithm with a 128-bit product, as in the
fast_float library.  Tokens beyond these (more than 19 significant digits,
subnormal or overflowing results) are listed for the caller to convert with
``float()``.

Importing this module imports numba; :mod:`granfabric.adapters._table`
imports it only when a table is large enough for the compiled parser.

The compiled parser is cached on disk (numba's ``cache=True``), never in
the installed package: in ``NUMBA_CACHE_DIR`` when it is set, else in the
user's cache directory (``$XDG_CACHE_HOME/granfabric/numba``, by default
``~/.cache/granfabric/numba``); where neither can be written it is
compiled in each process and not cached (:func:`cache_dir`).

References
----------
D. Lemire, "Number parsing at a gigabyte per second", Softw. Pract. Exp. 51
(2021).  N. Mushtak and D. Lemire, "Fast number parsing without fallback",
Softw. Pract. Exp. 53 (2023), which proves that the 128-bit product always
suffices.
"""

from __future__ import annotations

import math

import numpy as np

from granfabric._numba import cache_dir
from granfabric._numba import jit as _jit

from ._text import MAX_LINE_BYTES

__all__ = ["cache_dir", "compile_parser", "parse_lines"]


def _pow5_128():
    """5**q for q in [-342, 308] as 128-bit significands, split into high and low words.

    Truncated for q >= 0, rounded-up reciprocals for q < 0: fast_float's table.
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
def parse_lines(buf, start, stop, final, colmap, out, row0, nrows, slow, nslow):
    r"""Parse at most ``nrows`` lines of ``buf[start:stop]`` into ``out[:, row0:]``.

    The value of column ``c`` goes to row ``colmap[c]`` of ``out`` (nowhere
    when it is negative).  Fields are numbers
    ``[+-]digits[.digits][(e|E)[+-]digits]`` separated by runs of spaces or
    tabs (leading and trailing ones, and a CR before the LF, ignored); a line
    ends at b"\n", or at ``stop`` when ``final``.  An unfinished line is left unread.
    Tokens whose value is left to float() are listed in ``slow`` (row, column, start,
    end) from index ``nslow``.  Returns (next offset, lines read, nslow, first bad line
    or -1): a bad line (not exactly ``len(colmap)`` numbers, or longer than
    :data:`~granfabric.adapters._text.MAX_LINE_BYTES`) is still consumed.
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
        if i - line > MAX_LINE_BYTES:
            ok = False  # the caller's slow path names the line
        if (c != ncols or not ok) and bad < 0:
            bad = r
        r += 1
    return i, r, nslow, bad


def compile_parser() -> None:
    """Compile :func:`parse_lines` now (or load it from numba's on-disk cache)."""
    buf = np.frombuffer(b"1 2\n", np.uint8)
    parse_lines(buf, 0, 4, False, np.arange(2), np.empty((2, 1)), 0, 1, np.empty((1, 4), np.int64), 0)
