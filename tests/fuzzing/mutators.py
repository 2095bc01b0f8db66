"""Seeded mutations of a fixture's decompressed text or of its gzip stream.

Each mutator takes the text (bytes) and a ``numpy.random.Generator`` and
returns ``(new_bytes, note, cut)``: ``note`` says what was done (for the
examples of the outcome table), ``cut`` is True when the mutation removed the
end of the file inside a line (the file is then known to be incomplete).
Stream mutators (``gzip_cut``, ``gzip_corrupt``) act on the compressed bytes.
"""

from __future__ import annotations

import re
from collections.abc import Callable

NUMBER = re.compile(rb"(?<![\w.+-])[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?(?![\w.])")

#: What a number may be replaced with.
REPLACEMENTS = (
    b"abc",
    b"nan",
    b"NaN",
    b"-nan",
    b"inf",
    b"-inf",
    b"1e400",
    b"-1e400",
    b"",
    b"1_000",
    "\u0661\u0662".encode(),
    b"0x10",
    b"1e20",
    b"1.7e308",
    b"-0",
    b"1e-320",
    b"1,5",
    b'"',
)

#: Header count replacements: (kind of change, function of the old count).
COUNTS: tuple[tuple[str, Callable[[int], bytes]], ...] = (
    ("minus1", lambda n: str(n - 1).encode()),
    ("minus3", lambda n: str(max(n - 3, 0)).encode()),
    ("plus1", lambda n: str(n + 1).encode()),
    ("zero", lambda n: b"0"),
    ("huge", lambda n: b"9000000000000000"),
    ("big", lambda n: b"400000000"),
    ("negative", lambda n: str(-n).encode()),
    ("minus_zero", lambda n: b"-0"),
    ("underscore", lambda n: f"{n // 1000}_{n % 1000:03d}".encode() if n >= 1000 else f"0_{n}".encode()),
    ("float", lambda n: f"{n}.0".encode()),
    ("text", lambda n: b"many"),
    ("empty", lambda n: b""),
)

FLAGS = (b"pp", b"ff", b"fs", b"fm", b"ss", b"mm", b"0p", b"p", b"xx", b"pf", b"PP", b"p p")


def _lines(data: bytes) -> list[bytes]:
    return data.splitlines(keepends=True)


def _pick_line(lines: list[bytes], rng, *, data_only: bool = False) -> int:
    if data_only:
        idx = [i for i, ln in enumerate(lines) if ln[:1] not in (b"#", b"I") and NUMBER.match(ln.lstrip())]
        if idx:
            return int(rng.choice(idx))
    return int(rng.integers(len(lines)))


def delete_line(data, rng):
    lines = _lines(data)
    i = _pick_line(lines, rng)
    note = f"line {i + 1} deleted"
    del lines[i]
    return b"".join(lines), note, False


def duplicate_line(data, rng):
    lines = _lines(data)
    i = _pick_line(lines, rng, data_only=rng.random() < 0.7)
    lines.insert(i, lines[i])
    return b"".join(lines), f"line {i + 1} duplicated", False


def swap_lines(data, rng):
    lines = _lines(data)
    if rng.random() < 0.5:
        i = int(rng.integers(min(len(lines), 12)))
        j = int(rng.integers(min(len(lines), 12)))
    else:
        i, j = (int(k) for k in rng.integers(len(lines), size=2))
    lines[i], lines[j] = lines[j], lines[i]
    return b"".join(lines), f"lines {i + 1} and {j + 1} swapped", False


def truncate_line(data, rng):
    lines = _lines(data)
    i = _pick_line(lines, rng)
    ln = lines[i].rstrip(b"\r\n")
    k = int(rng.integers(len(ln) + 1)) if ln else 0
    lines[i] = ln[:k] + lines[i][len(ln) :]
    return b"".join(lines), f"line {i + 1} cut to {k} characters", False


def flip_byte(data, rng):
    b = bytearray(data)
    i = int(rng.integers(len(b)))
    old = b[i]
    b[i] = (old ^ int(rng.integers(1, 256))) if rng.random() < 0.7 else int(rng.choice([0x80, 0xE9, 0xFF, 0x00, 0x09]))
    return bytes(b), f"byte {i} {old:#04x} -> {b[i]:#04x}", False


def number_to_text(data, rng):
    # half in the first 2 kB (headers, box, metadata), half anywhere: the first number after a random byte
    top = min(len(data), 2048) if rng.random() < 0.5 else len(data)
    m = NUMBER.search(data, int(rng.integers(top)))
    if m is None:
        m = NUMBER.search(data)
    if m is None:
        return data, "no number", False
    s, e = m.span()
    new = REPLACEMENTS[int(rng.integers(len(REPLACEMENTS)))]
    return data[:s] + new + data[e:], f"number {data[s:e].decode()!r} at byte {s} -> {new.decode()!r}", False


def header_count(data, rng):
    """Change the count after an ``ITEM: NUMBER OF ...`` line (dumps), or a VTK count; a number elsewhere."""
    lines = _lines(data)
    idx = [i + 1 for i, ln in enumerate(lines[:-1]) if ln.startswith(b"ITEM: NUMBER OF")]
    if not idx:
        return _vtk_count(data, rng)
    i = int(rng.choice(idx))
    try:
        n = int(lines[i])
    except ValueError:
        n = 10
    name, fn = COUNTS[int(rng.integers(len(COUNTS)))]
    lines[i] = fn(n) + b"\n"
    return b"".join(lines), f"count on line {i + 1}: {n} -> {lines[i].strip().decode()!r} ({name})", False


_VTK_COUNT = re.compile(
    rb"^(?:POINTS|LINES|CELLS|CELL_TYPES|POINT_DATA|CELL_DATA) ([0-9]+)|^(?:LINES|CELLS) [0-9]+ ([0-9]+)"
    rb"|Number(?:OfPoints|OfCells|OfComponents)=\"([0-9]+)\"|^SCALARS \S+ \S+ ([0-9]+)",
    re.M,
)


def _vtk_count(data, rng):
    """Change a count of a VTK file (``POINTS n``, ``LINES n size``, ``POINT_DATA n``, ``NumberOfPoints="n"``, ...)."""
    spans = [(m.start(g), m.end(g)) for m in _VTK_COUNT.finditer(data) for g in range(1, 5) if m.start(g) >= 0]
    if not spans:
        return number_to_text(data, rng)
    s, e = spans[int(rng.integers(len(spans)))]
    n = int(data[s:e])
    name, fn = COUNTS[int(rng.integers(len(COUNTS)))]
    new = fn(n)
    return data[:s] + new + data[e:], f"count at byte {s}: {n} -> {new.decode()!r} ({name})", False


def box_bounds(data, rng):
    """Change one box line of a dump (or a number in a ``#`` header line of a table)."""
    lines = _lines(data)
    idx = [i for i, ln in enumerate(lines) if ln.startswith(b"ITEM: BOX BOUNDS")]
    if not idx:
        hidx = [i for i, ln in enumerate(lines[:40]) if ln.startswith(b"#") and NUMBER.search(ln)]
        if not hidx:
            return number_to_text(data, rng)
        i = int(rng.choice(hidx))
        toks = lines[i].split(b" ")
        num = [k for k, t in enumerate(toks) if NUMBER.fullmatch(t.strip())]
        if not num:
            return number_to_text(data, rng)
        k = int(rng.choice(num))
        toks[k] = [b"0", b"-1", b"1e-320", b"abc", b"nan", b"1e400"][int(rng.integers(6))] + (
            b"\n" if toks[k].endswith(b"\n") else b""
        )
        lines[i] = b" ".join(toks)
        return b"".join(lines), f"header line {i + 1} value {k} changed", False
    b0 = int(rng.choice(idx))
    what = int(rng.integers(5))
    i = b0 + 1 + int(rng.integers(3))
    toks = lines[i].split()
    if what == 0:  # lo and hi swapped
        toks[0], toks[1] = toks[1], toks[0]
        note = "lo/hi swapped"
    elif what == 1:  # hi = lo
        toks[1] = toks[0]
        note = "hi = lo"
    elif what == 2:  # two box lines swapped
        j = b0 + 1 + (i - b0) % 3
        lines[i], lines[j] = lines[j], lines[i]
        return b"".join(lines), f"box lines {i + 1} and {j + 1} swapped", False
    elif what == 3 and len(toks) == 3:  # tilt changed
        toks[2] = [b"0", b"-5", b"100", b"1e400"][int(rng.integers(4))]
        note = "tilt changed"
    else:  # a bound scaled
        k = int(rng.integers(2))
        toks[k] = repr(float(toks[k]) * float(rng.choice([0.5, 2.0, -1.0])) + 1.0).encode()
        note = f"bound {k} changed"
    lines[i] = b" ".join(toks) + b"\n"
    return b"".join(lines), f"box line {i + 1}: {note}", False


def periodic_flags(data, rng):
    lines = _lines(data)
    idx = [i for i, ln in enumerate(lines) if ln.startswith(b"ITEM: BOX BOUNDS")]
    if not idx:
        hidx = [i for i, ln in enumerate(lines[:40]) if ln.lower().startswith((b"# periodic", b"# cell"))]
        if not hidx:
            return number_to_text(data, rng)
        i = int(rng.choice(hidx))
        lines[i] = lines[i].split(b":")[0] + b": " + [b"0", b"2", b"yes", b"", b"-1"][int(rng.integers(5))] + b"\n"
        return b"".join(lines), f"line {i + 1} periodic value changed", False
    i = int(rng.choice(idx))
    toks = lines[i].split()
    tilt = b"xy" in toks
    flags = toks[6:] if tilt else toks[3:]
    if rng.random() < 0.2 and flags:
        del flags[int(rng.integers(len(flags)))]
    else:
        flags[int(rng.integers(len(flags)))] = FLAGS[int(rng.integers(len(FLAGS)))]
    lines[i] = b" ".join(toks[: 6 if tilt else 3] + flags) + b"\n"
    return b"".join(lines), f"flags -> {lines[i].strip().decode()!r}", False


def add_column(data, rng):
    lines = _lines(data)
    extra = [b"0", b"1.5", b"x", b"nan"][int(rng.integers(4))]
    if rng.random() < 0.5:  # one line
        i = _pick_line(lines, rng, data_only=True)
        lines[i] = lines[i].rstrip(b"\r\n") + (b"," if b"," in lines[i] else b" ") + extra + b"\n"
        return b"".join(lines), f"value {extra.decode()!r} added to line {i + 1}", False
    out = [
        ln.rstrip(b"\r\n") + (b"," if b"," in ln else b" ") + extra + b"\n" if NUMBER.match(ln.lstrip()) else ln
        for ln in lines
    ]
    return b"".join(out), f"value {extra.decode()!r} added to every data line", False


def remove_column(data, rng):
    lines = _lines(data)

    def drop(ln: bytes) -> bytes:
        sep = b"," if b"," in ln else None
        toks = ln.rstrip(b"\r\n").split(sep)
        toks = [t for t in toks if t != b""] if sep is None else toks
        if len(toks) > 1:
            del toks[-1]
        return (sep or b" ").join(toks) + b"\n"

    if rng.random() < 0.5:
        i = _pick_line(lines, rng, data_only=True)
        lines[i] = drop(lines[i])
        return b"".join(lines), f"last value of line {i + 1} removed", False
    out = [drop(ln) if NUMBER.match(ln.lstrip()) else ln for ln in lines]
    return b"".join(out), "last value of every data line removed", False


def crlf(data, rng):
    return data.replace(b"\n", b"\r\n"), "CRLF line endings", False


def truncate_file(data, rng):
    k = int(rng.integers(1, len(data)))
    if rng.random() < 0.5:  # at a line end
        j = data.rfind(b"\n", 0, k)
        k = j + 1 if j > 0 else k
    mid = data[k - 1 : k] != b"\n"
    return data[:k], f"cut at byte {k} of {len(data)}" + (" (inside a line)" if mid else " (line end)"), True


#: name -> mutator of the decompressed text
TEXT_MUTATORS = {
    "delete_line": delete_line,
    "duplicate_line": duplicate_line,
    "swap_lines": swap_lines,
    "truncate_line": truncate_line,
    "flip_byte": flip_byte,
    "number": number_to_text,
    "header_count": header_count,
    "box_bounds": box_bounds,
    "periodic_flags": periodic_flags,
    "add_column": add_column,
    "remove_column": remove_column,
    "crlf": crlf,
    "truncate_file": truncate_file,
}

#: mutators of the gzip stream itself (compressed fixtures only)
STREAM_MUTATORS = ("gzip_cut", "gzip_corrupt")

KINDS = (*TEXT_MUTATORS, *STREAM_MUTATORS)


def mutate_stream(kind: str, gz: bytes, rng) -> tuple[bytes, str]:
    """Cut or corrupt a compressed stream."""
    b = bytearray(gz)
    if kind == "gzip_cut":
        k = int(rng.integers(1, len(b)))
        return bytes(b[:k]), f"gzip stream cut at byte {k} of {len(b)}"
    i = int(rng.integers(len(b)))
    b[i] ^= int(rng.integers(1, 256))
    return bytes(b), f"gzip byte {i} of {len(b)} corrupted"


__all__ = ["KINDS", "STREAM_MUTATORS", "TEXT_MUTATORS", "mutate_stream"]
