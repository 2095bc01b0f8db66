"""Opening the readers' files: compression told by magic bytes, heads for sniffing (private).

Every adapter opens its files here, so that gzip, bz2 and xz files are
read the same way everywhere, whatever their names: the compression is
decided by the first bytes of the file, never by its extension.  Errors
become :class:`~granfabric.errors.FormatError` naming the file (and the
line, where a reader knows it).
"""

from __future__ import annotations

import bz2
import gzip
import lzma
import math
import os
import zlib
from typing import BinaryIO

from granfabric.errors import FormatError

__all__ = [
    "DECOMPRESSION_ERRORS",
    "HEAD_BYTES",
    "compression",
    "compression_of",
    "finite_float",
    "open_binary",
    "read_head",
    "read_lines",
    "unpack_head",
]

#: Magic bytes of the compressed formats the readers open, and their names.
_MAGIC = ((b"\x1f\x8b", "gzip"), (b"BZh", "bz2"), (b"\xfd7zXZ\x00", "xz"))
_OPENERS = {"gzip": gzip.GzipFile, "bz2": bz2.BZ2File, "xz": lzma.LZMAFile}

#: What reading a (compressed) stream may raise on corrupt or truncated data.
DECOMPRESSION_ERRORS = (OSError, EOFError, zlib.error, lzma.LZMAError)

#: Bytes of a file that format detection reads (after decompression).
HEAD_BYTES = 256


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


def read_lines(path) -> list[str]:
    """All lines of a (compressed or plain) UTF-8 text file, without their line ends.

    Raises
    ------
    FormatError
        The file cannot be opened; corrupt or truncated compressed data
        (``corrupt or truncated gzip data``, with the line where it breaks);
        bytes that are not UTF-8 (``not a text file``, with the line).
    """
    path = os.fspath(path)
    with open_binary(path) as fh:
        kind = compression(fh) or "compressed"
        chunks, nl = [], 0
        try:
            while True:
                b = fh.read(1 << 22)
                if not b:
                    break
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
    return text.splitlines()


def finite_float(tok: str, path, line, column=None, *, allow_nan: bool = False) -> float:
    """A text token as a finite float (NaN too with ``allow_nan``).

    Raises
    ------
    FormatError
        ``non-numeric value`` or ``non-finite value``, naming the file, line and column.
    """
    try:
        v = float(tok)
    except ValueError:
        raise FormatError(f"non-numeric value {tok!r}", path=path, line=line, column=column) from None
    if not math.isfinite(v) and not (allow_nan and math.isnan(v)):
        raise FormatError(f"non-finite value {tok!r}", path=path, line=line, column=column)
    return v
