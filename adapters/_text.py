"""Opening the readers' files: compression told by magic bytes, heads for sniffing (private).

Every adapter opens its files here, so that gzip, bz2 and xz files are
read the same way everywhere, whatever their names: the compression is
decided by the first bytes of the file, never by its extension.  Errors
become :class:`~granfabric.errors.FormatError` naming the file (and the
line, where a reader knows it).

Resource bounds: no line of a text file may be longer than
:data:`MAX_LINE_BYTES` (the readers' line readers check it, so that a file
without line ends, such as ``/dev/zero``, fails at once instead of filling
memory), and :func:`bytes_left` bounds what a header count may claim.
Numbers in headers are read by :func:`strict_float` and :func:`strict_int`,
which take the decimal notation simulators write and nothing else of what
Python's ``float()`` and ``int()`` accept (``1_000``, non-ASCII digits,
``infinity``, surrounding spaces in a count).
"""

from __future__ import annotations

import bz2
import gzip
import lzma
import math
import os
import re
import stat
import zlib
from typing import BinaryIO

from granfabric.errors import FormatError

__all__ = [
    "DECOMPRESSION_ERRORS",
    "HEAD_BYTES",
    "MAX_LINE_BYTES",
    "bytes_left",
    "bytes_left_estimate",
    "check_line_lengths",
    "compression",
    "compression_of",
    "finite_float",
    "open_binary",
    "read_head",
    "read_lines",
    "strict_float",
    "strict_int",
    "unpack_head",
]

#: Magic bytes of the compressed formats the readers open, and their names.
_MAGIC = ((b"\x1f\x8b", "gzip"), (b"BZh", "bz2"), (b"\xfd7zXZ\x00", "xz"))
_OPENERS = {"gzip": gzip.GzipFile, "bz2": bz2.BZ2File, "xz": lzma.LZMAFile}

#: What reading a (compressed) stream may raise on corrupt or truncated data.
DECOMPRESSION_ERRORS = (OSError, EOFError, zlib.error, lzma.LZMAError)

#: Bytes of a file that format detection reads (after decompression).
HEAD_BYTES = 256

#: The longest line (bytes, line end included) any reader accepts: 1 MiB.  A
#: longer line is a FormatError naming it; no simulator output comes near.
MAX_LINE_BYTES = 1 << 20

#: A decimal number as simulators print it (``%g``, ``%e``, ``%f``): ASCII digits only.
_NUMBER = re.compile(rb"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_NONFINITE = re.compile(rb"[+-]?(?:nan|inf|infinity)", re.IGNORECASE)
_COUNT = re.compile(rb"[0-9]+")
_SPACE = b" \t\r\n\f\v"


def compression_of(head: bytes) -> str | None:
    """The compression (``"gzip"``, ``"bz2"``, ``"xz"``) that a file's first bytes announce, or None."""
    for magic, name in _MAGIC:
        if head.startswith(magic):
            return name
    return None


def compression(stream) -> str | None:
    """The compression of a stream returned by :func:`open_binary` (None for a plain file)."""
    for name, cls in _OPENERS.items():
        if isinstance(stream, cls):
            return name
    return None


def _cannot_read(exc: OSError, path: str) -> FormatError:
    return FormatError(f"cannot read: {exc.strerror or exc}", path=path)


def open_binary(path) -> BinaryIO:
    """Open a file for reading bytes, decompressed when its first bytes are gzip, bz2 or xz magic.

    Parameters
    ----------
    path : str or path-like
        The file.

    Returns
    -------
    binary stream
        The file itself, or a :class:`gzip.GzipFile`, :class:`bz2.BZ2File`
        or :class:`lzma.LZMAFile` over it; closing it closes the file.

    Raises
    ------
    FormatError
        The file cannot be opened (``cannot read:`` and the system's reason).
    """
    path = os.fspath(path)
    try:
        raw = open(path, "rb")  # returned to the caller, who closes it
        magic = raw.read(6)
    except OSError as exc:
        raise _cannot_read(exc, path) from None
    kind = compression_of(magic)
    if kind is None:
        raw.seek(0)
        return raw
    raw.close()
    try:
        return _OPENERS[kind](path, "rb")
    except OSError as exc:
        raise _cannot_read(exc, path) from None


def read_head(path, size: int = HEAD_BYTES) -> bytes:
    """The first ``size`` bytes of a file's (decompressed) content, for sniffing its format.

    A directory gives ``b""``.  Corrupt or truncated compressed data ends the
    head where it breaks (sniffing then decides on what could be read).

    Raises
    ------
    FormatError
        The file cannot be opened.
    """
    path = os.fspath(path)
    if os.path.isdir(path):
        return b""
    out = b""
    with open_binary(path) as fh:
        try:
            while len(out) < size:
                chunk = fh.read(size - len(out))
                if not chunk:
                    break
                out += chunk
        except DECOMPRESSION_ERRORS:
            pass
    return out


def unpack_head(head: bytes) -> bytes:
    """The decompressed start of a file from its first bytes ``head`` (as far as they go).

    gzip and xz prefixes are decompressed as far as they go (``b""`` when
    they are corrupt); bz2 compresses whole blocks, so a short bz2 prefix
    gives ``b""`` (:func:`read_head` reads a bz2 file's head in full).
    Plain bytes are returned as they are.
    """
    kind = compression_of(head)
    try:
        if kind == "gzip":
            return zlib.decompressobj(16 + zlib.MAX_WBITS).decompress(head)
        if kind == "xz":
            return lzma.LZMADecompressor().decompress(head)
        if kind == "bz2":
            return bz2.BZ2Decompressor().decompress(head)
    except (zlib.error, lzma.LZMAError, OSError, EOFError):
        return b""
    return head


def bytes_left(stream) -> int | None:
    """An upper bound on the bytes left to read in a plain file opened by :func:`open_binary`.

    None when it is not known: a compressed stream, or not a regular file
    (a pipe, a device such as ``/dev/zero``).  Header counts are checked
    against it (a row of ``k`` numbers takes at least ``2 k`` bytes).
    """
    if compression(stream) is not None:
        return None
    try:
        st = os.fstat(stream.fileno())
        if not stat.S_ISREG(st.st_mode):
            return None
        return max(0, st.st_size - stream.tell())
    except (OSError, AttributeError, ValueError):
        return None


def bytes_left_estimate(stream, consumed: int) -> int | None:
    """An estimate (not a bound) of the bytes left in a stream of :func:`open_binary`.

    A plain file: :func:`bytes_left`.  A compressed one: the compressed
    bytes left times the compression ratio so far (``consumed``
    decompressed bytes read), doubled; None when the underlying file cannot
    be measured.  Used to size an array before a table is read, never to
    refuse a count.
    """
    if compression(stream) is None:
        return bytes_left(stream)
    raw = getattr(stream, "fileobj", None) or getattr(stream, "_fp", None)
    try:
        size = os.fstat(raw.fileno()).st_size
        pos = raw.tell()
    except (OSError, AttributeError, ValueError):
        return None
    if pos <= 0:
        return None
    return int(2 * max(size - pos, 0) * max(consumed / pos, 1.0)) + (1 << 20)


def _too_long(path, line: int, max_line: int = MAX_LINE_BYTES) -> FormatError:
    bound = " (MAX_LINE_BYTES)" if max_line == MAX_LINE_BYTES else ""
    return FormatError(
        f"line longer than {max_line} bytes{bound}: not a text file of this format",
        path=path,
        line=line,
    )


def check_line_lengths(data, path, first_line: int, *, run: int = 0, max_line: int = MAX_LINE_BYTES) -> int:
    """Raise FormatError if a line of ``data`` (bytes) is longer than ``max_line`` (:data:`MAX_LINE_BYTES`).

    ``run`` is the length of the unfinished line before ``data`` (a
    previous chunk's tail); ``first_line`` the number of the line that
    ``data`` starts in.  Returns the length of ``data``'s own unfinished last
    line (plus ``run`` when ``data`` has no line end), for the next chunk.
    One vectorised pass: no Python loop per line.
    """
    import numpy as np

    arr = np.frombuffer(data, np.uint8)
    nl = np.flatnonzero(arr == 10)
    if not len(nl):
        run += len(arr)
        if run > max_line:
            raise _too_long(path, first_line, max_line)
        return run
    lengths = np.diff(nl, prepend=-1)
    lengths[0] += run
    long = np.flatnonzero(lengths > max_line)
    if len(long):
        raise _too_long(path, first_line + int(long[0]), max_line)
    tail = len(arr) - int(nl[-1]) - 1
    if tail > max_line:
        raise _too_long(path, first_line + len(nl), max_line)
    return tail


def read_lines(path, *, final_newline: bool = False) -> list[str]:
    """All lines of a (compressed or plain) UTF-8 text file, without their line ends.

    With ``final_newline``, a non-empty file must end with a line end: for
    formats whose writers end every line, a file without one was cut inside
    its last line (the shorter last value would read as a number).

    Raises
    ------
    FormatError
        The file cannot be opened; corrupt or truncated compressed data
        (``corrupt or truncated gzip data``, with the line where it breaks);
        bytes that are not UTF-8 (``not a text file``, with the line); a
        line longer than :data:`MAX_LINE_BYTES` (checked while reading, so
        a file without line ends fails at once); with ``final_newline``, no
        line end at the end.
    """
    path = os.fspath(path)
    with open_binary(path) as fh:
        kind = compression(fh) or "compressed"
        chunks, nl, run = [], 0, 0
        try:
            while True:
                b = fh.read(1 << 22)
                if not b:
                    break
                run = check_line_lengths(b, path, nl + 1, run=run)
                chunks.append(b)
                nl += b.count(b"\n")
        except DECOMPRESSION_ERRORS as exc:
            raise FormatError(f"corrupt or truncated {kind} data ({exc})", path=path, line=nl + 1) from None
    data = b"".join(chunks)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        raise FormatError(f"not a text file ({exc.reason})", path=path, line=line) from None
    if final_newline and data and not data.endswith(b"\n"):
        raise FormatError(
            "the file ends inside a line (no line end after the last line): cut short?",
            path=path,
            line=nl + 1,
            expected="a line end after every line, as the writer puts",
        )
    return text.splitlines()


def strict_float(tok, path, line, column=None, *, allow_nan: bool = False) -> float:
    """A text token (str or bytes) as a finite float, in the decimal notation simulators write.

    The token, without surrounding whitespace, must be
    ``[+-]digits[.digits][(e|E)[+-]digits]`` in ASCII digits (``.5`` and
    ``5.`` too): ``1_000``, non-ASCII digits, hexadecimal and the words
    Python's ``float()`` also takes are not numbers of any format read
    here.  ``nan`` is taken with ``allow_nan``.

    Raises
    ------
    FormatError
        ``non-numeric value`` or ``non-finite value`` (``inf``, ``nan``,
        or a number beyond the float range such as ``1e400``), naming the
        file, line and column.
    """
    raw = tok.encode("utf-8", "replace") if isinstance(tok, str) else bytes(tok)
    raw = raw.strip(_SPACE)
    if _NUMBER.fullmatch(raw):
        v = float(raw)
        if math.isfinite(v):
            return v
    elif _NONFINITE.fullmatch(raw):
        v = float(raw)
        if allow_nan and math.isnan(v):
            return v
    else:
        shown = raw.decode("utf-8", "replace")
        raise FormatError(f"non-numeric value {shown!r}", path=path, line=line, column=column)
    raise FormatError(f"non-finite value {raw.decode()!r}", path=path, line=line, column=column)


def finite_float(tok: str, path, line, column=None, *, allow_nan: bool = False) -> float:
    """A text token as a finite float (NaN too with ``allow_nan``): :func:`strict_float`.

    Raises
    ------
    FormatError
        ``non-numeric value`` or ``non-finite value``, naming the file, line and column.
    """
    return strict_float(tok, path, line, column, allow_nan=allow_nan)


def strict_int(tok, path, line, what: str) -> int:
    """A non-negative count or step (str or bytes) written as ASCII digits, as simulators print ``%ld``.

    Only the line end may follow the digits; ``+5``, ``-0``, ``1_000``,
    `` 1e3`` and non-ASCII digits are refused.

    Raises
    ------
    FormatError
        ``cannot read the <what>``, naming the file and line.
    """
    raw = tok.encode("utf-8", "replace") if isinstance(tok, str) else bytes(tok)
    raw = raw.rstrip(b"\r\n")
    if not _COUNT.fullmatch(raw):
        raise FormatError(
            f"cannot read the {what} from {raw[:40]!r}",
            path=path,
            line=line,
            expected="a non-negative integer in ASCII digits",
        )
    return int(raw)
