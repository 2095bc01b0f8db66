"""An independent strict parse of the fixtures' formats: the oracle of the fuzzer.

Written from the formats' descriptions (LAMMPS ``dump custom``/``dump local``,
LIGGGHTS ``pair/gran/local``, the neutral CSV, YADE ``export.text``), not from ``adapters/``: it
imports nothing from the readers.  For a set of files it returns a
:class:`Verdict`: the frames it accepts (each summarised by a
:class:`FrameAnswer`: step, dimension, particle ids, contact pairs, volume,
Love-Weber stress, wall contacts) and, when it refuses the rest of the input,
why.  It is strict: numbers are ASCII decimal floats (no ``_``, no ``inf``
or ``nan``, finite), counts are plain non-negative integers, every row has
every column, the box is non-degenerate, the periodic flags are LAMMPS' own,
contacts join atoms that touch (minimum-image distance at most the sum of
the radii) and what the files say twice must agree (LIGGGHTS' ``pos``
columns and periodic flag with the atom dump).  Departures that a reader may
reasonably accept or that the oracle cannot judge (tabs, CRLF line endings,
another CSV format version, a LAMMPS ``dist`` column that disagrees with the
positions, CSV normals not unit) do not make a file invalid but mark the
verdict ``doubtful``: a reader's answer then counts as a legitimate change
only if it equals the oracle's.
"""

from __future__ import annotations

import dataclasses
import functools
import re

import numpy as np

FLOAT = r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?"
FLOAT_RE = re.compile(FLOAT)
FLOATS_RE = re.compile(f"{FLOAT}(?:\x00{FLOAT})*")  # NUL-joined tokens (text with NUL is refused)
INT_RE = re.compile(r"(?:0|[1-9][0-9]*)")
NONPERIODIC = {a + b for a in "fsm" for b in "fsm"}


class Invalid(Exception):
    """The oracle refuses the input (the message says why)."""


@dataclasses.dataclass
class FrameAnswer:
    """What a reader must return for one frame."""

    step: int | None
    dim: int
    particle_ids: np.ndarray | None  # sorted
    pairs: np.ndarray  # (n, 2) sorted rows of (min id, max id), rows sorted
    volume: float | None  # None: the format has no volume (particles only)
    stress: np.ndarray | None  # (dim, dim), sum l (x) f / V
    wall_particles: np.ndarray | None = None  # sorted
    wall_force: np.ndarray | None = None  # sum of the forces of the particles on the walls
    particle_sums: np.ndarray | None = None  # sum of x, y, z, radius over the particles


@dataclasses.dataclass
class Verdict:
    """The oracle's answer for a set of files."""

    frames: list[FrameAnswer]
    error: str | None  # None: the whole input is valid
    doubtful: list[str] = dataclasses.field(default_factory=list)


# ---------------------------------------------------------------- text
def _text(data: bytes, doubtful: list[str]) -> list[str]:
    """ASCII lines of a file (CRLF accepted but doubtful); a final newline is required."""
    try:
        text = data.decode("ascii")
    except UnicodeDecodeError as exc:
        raise Invalid(f"non-ASCII byte at {exc.start}") from None
    if "\r\n" in text:
        doubtful.append("CRLF")
        text = text.replace("\r\n", "\n")
    if "\r" in text or "\0" in text:
        raise Invalid("stray CR or NUL")
    if not text.endswith("\n"):
        raise Invalid("no final newline (cut inside a line)")
    return text[:-1].split("\n")


def _floats(tokens: list[str], where: str) -> np.ndarray:
    if not tokens:
        return np.zeros(0)
    if not FLOATS_RE.fullmatch("\x00".join(tokens)):
        for t in tokens:
            if not FLOAT_RE.fullmatch(t):
                raise Invalid(f"{where}: not a number {t!r}")
        raise Invalid(f"{where}: empty")
    a = np.array(tokens, dtype=float)
    if not np.isfinite(a).all():
        raise Invalid(f"{where}: non-finite number")
    return a


def _int(s: str, where: str) -> int:
    if not INT_RE.fullmatch(s):
        raise Invalid(f"{where}: not a non-negative integer {s!r}")
    return int(s)


def _split(line: str, doubtful: list[str]) -> list[str]:
    if "\t" in line:
        doubtful.append("tab")
    return line.split()


def _ids(col: np.ndarray, where: str) -> np.ndarray:
    if (col != np.round(col)).any() or (col < 0).any() or (col > 2**53).any():
        raise Invalid(f"{where}: ids must be non-negative integers")
    return col.astype(np.int64)


# ---------------------------------------------------------------- LAMMPS dump grammar
@dataclasses.dataclass
class Block:
    step: int
    kind: str  # ATOMS or ENTRIES
    lo: np.ndarray
    hi: np.ndarray
    tilt: np.ndarray
    periodic: tuple[bool, bool, bool]
    columns: list[str]
    data: np.ndarray

    def col(self, name: str) -> np.ndarray:
        if name not in self.columns:
            raise Invalid(f"no column {name!r}")
        return self.data[:, self.columns.index(name)]

    def matrix(self) -> tuple[np.ndarray, np.ndarray]:
        """Cell matrix (columns = edge vectors) and origin."""
        xy, xz, yz = self.tilt
        h = np.array(
            [[self.hi[0] - self.lo[0], xy, xz], [0, self.hi[1] - self.lo[1], yz], [0, 0, self.hi[2] - self.lo[2]]]
        )
        return h, self.lo.copy()


def parse_dump(data: bytes, doubtful: list[str]) -> tuple[list[Block], str | None]:
    """The blocks of a dump, and why the rest was refused (None when all is valid).

    A block counts only when the line after it is the next ``ITEM: TIMESTEP``
    or the end of the file.
    """
    blocks: list[Block] = []
    try:
        lines = _text(data, doubtful)
    except Invalid as exc:
        # the valid blocks before the damage still count: re-parse the prefix that decodes
        text = data.decode("ascii", errors="replace").replace("\r\n", "\n")
        cut = text.rfind("\nITEM: TIMESTEP\n", 0, max(text.find("\ufffd"), 0) if "\ufffd" in text else len(text))
        if cut > 0:
            sub, _ = parse_dump(text[: cut + 1].encode("ascii", errors="replace"), doubtful)
            return sub, str(exc)
        return [], str(exc)
    i = 0
    n = len(lines)
    try:
        while i < n:
            if lines[i] != "ITEM: TIMESTEP":
                raise Invalid(f"line {i + 1}: expected ITEM: TIMESTEP")
            step = _int(lines[i + 1].strip(), f"line {i + 2}")
            head = lines[i + 2].strip()
            if head not in ("ITEM: NUMBER OF ATOMS", "ITEM: NUMBER OF ENTRIES"):
                raise Invalid(f"line {i + 3}: expected ITEM: NUMBER OF ATOMS/ENTRIES")
            kind = head.split()[-1]
            count = _int(lines[i + 3].strip(), f"line {i + 4}")
            box = _split(lines[i + 4], doubtful)
            if box[:3] != ["ITEM:", "BOX", "BOUNDS"]:
                raise Invalid(f"line {i + 5}: expected ITEM: BOX BOUNDS")
            tilted = box[3:6] == ["xy", "xz", "yz"]
            flags = box[6:] if tilted else box[3:]
            if len(flags) != 3:
                raise Invalid(f"line {i + 5}: expected three periodicity flags")
            periodic = []
            for f in flags:
                if f == "pp":
                    periodic.append(True)
                elif f in NONPERIODIC:
                    periodic.append(False)
                else:
                    raise Invalid(f"line {i + 5}: bad periodicity flag {f!r}")
            rows = []
            for k in range(3):
                toks = _split(lines[i + 5 + k], doubtful)
                if len(toks) != (3 if tilted else 2):
                    raise Invalid(f"line {i + 6 + k}: box line needs {3 if tilted else 2} numbers")
                rows.append(_floats(toks, f"line {i + 6 + k}"))
            b = np.array(rows)
            tilt = b[:, 2] if tilted else np.zeros(3)
            xy, xz, yz = tilt
            lo = b[:, 0].copy()
            hi = b[:, 1].copy()
            if tilted:  # bounding box -> cell
                lo[0] -= min(0.0, xy, xz, xy + xz)
                hi[0] -= max(0.0, xy, xz, xy + xz)
                lo[1] -= min(0.0, yz)
                hi[1] -= max(0.0, yz)
            if not (hi > lo).all():
                raise Invalid(f"line {i + 6}: box edge of zero or negative length")
            cols = _split(lines[i + 8], doubtful)
            if cols[:2] != ["ITEM:", kind]:
                raise Invalid(f"line {i + 9}: expected ITEM: {kind}")
            cols = cols[2:]
            if not cols or len(set(cols)) != len(cols):
                raise Invalid(f"line {i + 9}: no or duplicated column names")
            first = i + 9
            if first + count > n:
                raise Invalid(f"line {n}: fewer rows than the count {count}")
            body = lines[first : first + count]
            toks: list[str] = []
            for k, ln in enumerate(body):
                t = _split(ln, doubtful)
                if len(t) != len(cols):
                    raise Invalid(f"line {first + k + 1}: {len(t)} values for {len(cols)} columns")
                toks.extend(t)
            arr = _floats(toks, f"rows from line {first + 1}").reshape(count, len(cols))
            i = first + count
            if i < n and lines[i] != "ITEM: TIMESTEP":
                raise Invalid(f"line {i + 1}: expected ITEM: TIMESTEP after {count} rows")
            blocks.append(Block(step, kind, lo, hi, tilt, (periodic[0], periodic[1], periodic[2]), cols, arr))
    except IndexError:
        return blocks, "file ends inside a header"
    except Invalid as exc:
        return blocks, str(exc)
    return blocks, None


# ---------------------------------------------------------------- physics of a frame
def _min_image(d: np.ndarray, h: np.ndarray, periodic) -> np.ndarray:
    s = np.linalg.solve(h, d.T).T
    for k in range(h.shape[0]):
        if periodic[k]:
            s[:, k] -= np.round(s[:, k])
    return s @ h.T


def _pairs(id1: np.ndarray, id2: np.ndarray) -> np.ndarray:
    p = np.sort(np.stack([id1, id2], axis=1), axis=1)
    return p[np.lexsort((p[:, 1], p[:, 0]))] if len(p) else p.reshape(0, 2)


def _atoms(blk: Block) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    if blk.kind != "ATOMS":
        raise Invalid("atom file holds ENTRIES")
    ids = _ids(blk.col("id"), "atom id")
    if len(np.unique(ids)) != len(ids):
        raise Invalid("duplicated atom id")
    x = np.stack([blk.col(c) for c in ("x", "y", "z")], axis=1)
    r = blk.col("radius") if "radius" in blk.columns else None
    if r is not None and (r <= 0).any():
        raise Invalid("radius <= 0")
    return ids, x, r


def _dims(blk: Block, x: np.ndarray, fz_zero: bool) -> int:
    return 2 if (x[:, 2] == x[0, 2]).all() and fz_zero else 3


def _lookup(ids: np.ndarray, want: np.ndarray) -> np.ndarray:
    order = np.argsort(ids)
    pos = np.searchsorted(ids[order], want)
    pos = np.minimum(pos, len(ids) - 1)
    if len(want) and not (ids[order][pos] == want).all():
        raise Invalid("contact names an unknown atom")
    return order[pos]


def _same_cell(a: Block, c: Block) -> None:
    if a.step != c.step:
        raise Invalid("timesteps of the atom and contact frames differ")


def _geometry(a: Block, x, i1, i2, dim):
    h, _ = a.matrix()
    d = x[i2] - x[i1]
    l = _min_image(d, h, a.periodic)
    if dim == 2:
        vol = h[0, 0] * h[1, 1]
        return l[:, :2], vol, h
    return l, abs(np.linalg.det(h)), h


def lammps_frame(a: Block, c: Block | None, doubtful: list[str]) -> FrameAnswer:
    """The frame granfabric must build from a LAMMPS atom block and its contact block (README recipe mapping)."""
    ids, x, r = _atoms(a)
    if c is None:
        dim = _dims(a, x, True)
        h, _ = a.matrix()
        vol = h[0, 0] * h[1, 1] if dim == 2 else abs(np.linalg.det(h))
        return FrameAnswer(a.step, dim, np.sort(ids), np.zeros((0, 2), np.int64), vol, np.zeros((dim, dim)))
    if c.kind != "ENTRIES":
        raise Invalid("contact file holds ATOMS")
    _same_cell(a, c)
    id1 = _ids(c.col("c_pp[1]"), "id1")
    id2 = _ids(c.col("c_pp[2]"), "id2")
    fn = np.stack([c.col(f"c_pl[{k}]") for k in (2, 3, 4)], axis=1)
    ft = np.stack([c.col(f"c_pl[{k}]") for k in (5, 6, 7)], axis=1)
    f = -(fn + ft)
    dim = _dims(a, x, bool((f[:, 2] == 0).all()))
    if (x[:, 2] == x[0, 2]).all() and dim == 3:
        raise Invalid("flat layer with out-of-plane forces")
    i1, i2 = _lookup(ids, id1), _lookup(ids, id2)
    if (id1 == id2).any():
        raise Invalid("self contact")
    p = _pairs(id1, id2)
    if len(p) > 1 and (np.diff(p, axis=0) == 0).all(axis=1).any():
        raise Invalid("duplicated contact")
    l, vol, _ = _geometry(a, x, i1, i2, dim)
    dist = c.col("c_pl[1]")
    norm = np.linalg.norm(l, axis=1)
    if not np.allclose(norm, dist, rtol=2e-3, atol=0):
        doubtful.append("dist column disagrees with the atoms' minimum-image distance")
    if r is not None and (norm > (r[i1] + r[i2]) * (1 + 1e-3)).any():
        raise Invalid("contact between atoms that do not touch")
    if (norm == 0).any():
        raise Invalid("zero branch vector")
    sig = l.T @ f[:, :dim] / vol
    if not np.isfinite(sig).all():
        raise Invalid("non-finite stress")
    return FrameAnswer(a.step, dim, np.sort(ids), p, vol, sig)


def liggghts_frame(a: Block, c: Block, w: Block | None) -> FrameAnswer:
    """The frame granfabric must build from LIGGGHTS atoms, pair/gran/local (README keywords) and wall/gran/local."""
    ids, x, r = _atoms(a)
    if c.kind != "ENTRIES" or len(c.columns) != 22:
        raise Invalid("pair/gran/local needs 22 columns")
    _same_cell(a, c)
    d = c.data
    id1, id2 = _ids(d[:, 6], "id1"), _ids(d[:, 7], "id2")
    flag = d[:, 8]
    if not np.isin(flag, (0, 1)).all():
        raise Invalid("periodic flag not 0 or 1")
    i1, i2 = _lookup(ids, id1), _lookup(ids, id2)
    if (id1 == id2).any():
        raise Invalid("self contact")
    p = _pairs(id1, id2)
    if len(p) > 1 and (np.diff(p, axis=0) == 0).all(axis=1).any():
        raise Invalid("duplicated contact")
    h, _ = a.matrix()
    scale = np.abs(h).max()
    if not (
        np.allclose(d[:, 0:3], x[i1], rtol=2e-5, atol=1e-6 * scale)
        and np.allclose(d[:, 3:6], x[i2], rtol=2e-5, atol=1e-6 * scale)
    ):
        raise Invalid("pos columns disagree with the atom dump")
    raw = x[i2] - x[i1]
    l = _min_image(raw, h, a.periodic)
    crossed = ~np.isclose(l, raw, rtol=0, atol=1e-9 * scale).all(axis=1)
    if (crossed != (flag == 1)).any():
        raise Invalid("periodic flag disagrees with the minimum image")
    if r is not None and (np.linalg.norm(l, axis=1) > (r[i1] + r[i2]) * (1 + 1e-3)).any():
        raise Invalid("contact between atoms that do not touch")
    f = -d[:, 9:12]
    vol = abs(np.linalg.det(h))
    sig = l.T @ f / vol
    if not np.isfinite(sig).all():
        raise Invalid("non-finite stress")
    ans = FrameAnswer(a.step, 3, np.sort(ids), p, vol, sig)
    if w is not None:
        if w.kind != "ENTRIES" or len(w.columns) != 22:
            raise Invalid("wall/gran/local needs 22 columns")
        _same_cell(a, w)
        wd = w.data
        wp = _ids(wd[:, 8], "wall particle id")
        _lookup(ids, wp)
        ans.wall_particles = np.sort(wp)
        ans.wall_force = -wd[:, 9:12].sum(axis=0)
    return ans


@functools.lru_cache(maxsize=8)
def _parse_cached(data: bytes) -> tuple[list[Block], str | None, tuple[str, ...]]:
    """:func:`parse_dump` of a file, remembered (the files a case leaves alone are parsed once)."""
    doubtful: list[str] = []
    blocks, err = parse_dump(data, doubtful)
    return blocks, err, tuple(doubtful)


def pair_frames(kind: str, files: dict[str, bytes], doubtful: list[str]) -> Verdict:
    """Frames of an atom dump paired with its contact (and wall) dumps, in order."""
    parsed = {}
    for role, b in files.items():
        blocks, err, doubts = _parse_cached(b)
        parsed[role] = (blocks, err)
        doubtful.extend(doubts)
    atoms = parsed["atoms"][0]
    others = {role: parsed[role][0] for role in parsed if role != "atoms"}
    errors = [e for _, e in parsed.values() if e is not None]
    frames: list[FrameAnswer] = []
    for k, a in enumerate(atoms):
        if any(k >= len(v) for v in others.values()):
            return Verdict(frames, errors[0] if errors else "a contact file has fewer frames", doubtful)
        try:
            if kind == "lammps":
                frames.append(lammps_frame(a, others["contacts"][k] if "contacts" in others else None, doubtful))
            else:
                frames.append(
                    liggghts_frame(a, others["contacts"][k], others["walls"][k] if "walls" in others else None)
                )
        except Invalid as exc:
            return Verdict(frames, f"frame {k}: {exc}", doubtful)
    if errors:
        return Verdict(frames, errors[0], doubtful)
    if any(len(v) != len(atoms) for v in others.values()):
        return Verdict(frames, "a contact file has more frames", doubtful)
    if not atoms:
        return Verdict(frames, "no frame", doubtful)
    return Verdict(frames, None, doubtful)


# ---------------------------------------------------------------- neutral CSV
CSV_COLS = {
    2: ("id1", "id2", "lx", "ly", "nx", "ny", "fx", "fy"),
    3: ("id1", "id2", "lx", "ly", "lz", "nx", "ny", "nz", "fx", "fy", "fz"),
}


def csv_frame(data: bytes, doubtful: list[str]) -> Verdict:
    """The neutral table: magic line, ``# key: value`` lines, column names, rows."""
    try:
        lines = _text(data, doubtful)
        meta = {}
        i = 0
        while i < len(lines) and lines[i].startswith("#"):
            if lines[i].startswith("# granfabric-contacts"):
                if i != 0 or lines[i] != "# granfabric-contacts 1":
                    doubtful.append("magic line not first or another format version")
                i += 1
                continue
            key, sep, value = lines[i][1:].partition(":")
            if not sep:
                raise Invalid(f"line {i + 1}: no key: value")
            if key.strip() in meta:
                raise Invalid(f"line {i + 1}: repeated key")
            meta[key.strip()] = value.strip()
            i += 1
        if not lines[0].startswith("#") or not any(ln.startswith("# granfabric-contacts") for ln in lines[:i]):
            raise Invalid("no magic line")
        dim = int(meta["dim"]) if meta.get("dim") in ("2", "3") else None
        if dim is None:
            raise Invalid("dim must be 2 or 3")
        vt = meta.get("volume", "")
        if not FLOAT_RE.fullmatch(vt):
            raise Invalid("volume not a number")
        vol = float(vt)
        if not (np.isfinite(vol) and vol > 0):
            raise Invalid("volume not positive and finite")
        cols = [c.strip() for c in lines[i].split(",")]
        if tuple(cols) != CSV_COLS[dim]:
            raise Invalid(f"line {i + 1}: columns are not {','.join(CSV_COLS[dim])}")
        body = lines[i + 1 :]
        toks: list[str] = []
        for k, ln in enumerate(body):
            t = [s.strip() for s in ln.split(",")]
            if len(t) != len(cols):
                raise Invalid(f"line {i + 2 + k}: {len(t)} values")
            toks.extend(t)
        a = _floats(toks, "rows").reshape(len(body), len(cols))
        id1, id2 = _ids(a[:, 0], "id1"), _ids(a[:, 1], "id2")
        l = a[:, 2 : 2 + dim]
        nrm = a[:, 2 + dim : 2 + 2 * dim]
        f = a[:, 2 + 2 * dim : 2 + 3 * dim]
        if len(a) == 0:
            raise Invalid("no contacts")
        if not np.allclose(np.linalg.norm(nrm, axis=1), 1, rtol=0, atol=1e-6):
            doubtful.append("normal not unit")
        sig = l.T @ f / vol
        if not np.isfinite(sig).all():
            raise Invalid("non-finite stress")
        p = _pairs(id1, id2)
        return Verdict([FrameAnswer(None, dim, None, p, vol, sig)], None, doubtful)
    except (Invalid, IndexError, KeyError, ValueError) as exc:
        return Verdict([], f"{type(exc).__name__}: {exc}", doubtful)


# ---------------------------------------------------------------- YADE export.text / textExt
def yade_text_frame(data: bytes, doubtful: list[str]) -> Verdict:
    """``yade.export.text``: ``#format x_y_z_r`` (ids 0, 1, ...) or ``x_y_z_r_attrs`` with a column line and ``id``."""
    try:
        lines = _text(data, doubtful)
        if lines[0] == "#format x_y_z_r":
            cols, start = ["x", "y", "z", "r"], 1
        elif lines[0] == "#format x_y_z_r_attrs":
            if not lines[1].startswith("# "):
                raise Invalid("line 2: no column line")
            cols, start = lines[1][2:].split(" "), 2
            if cols[:4] != ["x", "y", "z", "r"] or "id" not in cols or len(set(cols)) != len(cols):
                raise Invalid("line 2: columns must start x y z r, hold id, and be unique")
        else:
            raise Invalid("line 1: not #format x_y_z_r[_attrs]")
        body = lines[start:]
        if not body:
            raise Invalid("no particles")
        toks: list[str] = []
        for k, ln in enumerate(body):
            t = ln.split("\t")
            if len(t) != len(cols):
                raise Invalid(f"line {start + k + 1}: {len(t)} tab-separated values for {len(cols)} columns")
            toks.extend(t)
        a = _floats(toks, "rows").reshape(len(body), len(cols))
        ids = _ids(a[:, cols.index("id")], "id") if "id" in cols else np.arange(len(body), dtype=np.int64)
        if len(np.unique(ids)) != len(ids):
            raise Invalid("duplicated id")
        if (a[:, 3] <= 0).any():
            raise Invalid("radius <= 0")
        sums = a[:, :4].sum(axis=0)
        fa = FrameAnswer(None, 3, np.sort(ids), np.zeros((0, 2), np.int64), None, None, particle_sums=sums)
        return Verdict([fa], None, doubtful)
    except (Invalid, IndexError) as exc:
        return Verdict([], f"{type(exc).__name__}: {exc}", doubtful)


__all__ = ["FrameAnswer", "Invalid", "Verdict", "csv_frame", "pair_frames", "parse_dump", "yade_text_frame"]
