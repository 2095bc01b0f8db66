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
#: The documented reading rules on magnitudes (README, "Reading simulator output"): coordinates beyond
#: 1e100 are refused, and so is a frame whose sum over contacts of (largest branch component) x (largest
#: force component), or that sum over the volume, exceeds 1e300 (its stress would overflow or depend on
#: the order of the sum); wall forces likewise.
MAX_COORDINATE = 1e100
MAX_SUM = 1e300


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
def _bound(l: np.ndarray, f: np.ndarray) -> float:
    if not len(l):
        return 0.0
    with np.errstate(over="ignore", invalid="ignore"):
        return float(np.sum(np.abs(l).max(axis=1) * np.abs(f).max(axis=1)))


def _stress(l: np.ndarray, f: np.ndarray, vol: float) -> np.ndarray:
    """The stress sum l (x) f / V, refused beyond the magnitude rule (an order-independent bound on every entry)."""
    s = _bound(l, f)
    if not (s <= MAX_SUM and s / vol <= MAX_SUM):
        raise Invalid("stress beyond the magnitude rule")
    return l.T @ f / vol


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
    if not (np.abs(x) <= MAX_COORDINATE).all():
        raise Invalid("coordinate beyond 1e100")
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


def _touching(a: Block, norm: np.ndarray, r: np.ndarray | None, i1, i2, dim: int) -> None:
    """The README's rule: |l| <= (r1 + r2)(1 + 1e-3) + 2e-5 of the largest absolute box corner coordinate."""
    if r is None:
        return
    h, o = a.matrix()
    corners = np.array([o + h @ np.array([i, j, k]) for i in (0, 1) for j in (0, 1) for k in (0, 1)])
    big = np.abs(corners[:, :dim]).max()
    if not (norm <= (r[i1] + r[i2]) * (1 + 1e-3) + 2e-5 * big).all():
        raise Invalid("contact between atoms that do not touch")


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
    norm = np.linalg.norm(l, axis=1)
    if "c_pl[1]" in c.columns and not np.allclose(norm, c.col("c_pl[1]"), rtol=2e-3, atol=0):
        doubtful.append("dist column disagrees with the atoms' minimum-image distance")
    _touching(a, norm, r, i1, i2, dim)
    if (norm == 0).any():
        raise Invalid("zero branch vector")
    sig = _stress(l, f[:, :dim], vol)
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
    # the README's rule: pos within 2e-5 of the longest box edge of the atoms' position (or an image)
    edge = np.linalg.norm(h, axis=0).max()
    for cols, xi in ((d[:, 0:3], x[i1]), (d[:, 3:6], x[i2])):
        off = cols - xi
        if not (np.abs(off) <= 1.5 * edge).all():
            raise Invalid("pos columns disagree with the atom dump")
        if not (np.abs(_min_image(off, h, a.periodic)) <= 2e-5 * edge).all():
            raise Invalid("pos columns disagree with the atom dump")
    raw = x[i2] - x[i1]
    l = _min_image(raw, h, a.periodic)
    crossed = ~np.isclose(l, raw, rtol=0, atol=1e-9 * scale).all(axis=1)
    if (crossed != (flag == 1)).any():
        raise Invalid("periodic flag disagrees with the minimum image")
    _touching(a, np.linalg.norm(l, axis=1), r, i1, i2, 3)
    f = -d[:, 9:12]
    vol = abs(np.linalg.det(h))
    sig = _stress(l, f, vol)
    ans = FrameAnswer(a.step, 3, np.sort(ids), p, vol, sig)
    if w is not None:
        if w.kind != "ENTRIES" or len(w.columns) != 22:
            raise Invalid("wall/gran/local needs 22 columns")
        _same_cell(a, w)
        wd = w.data
        wp = _ids(wd[:, 8], "wall particle id")
        iw = _lookup(ids, wp)
        fw = wd[:, 9:12]
        with np.errstate(over="ignore", invalid="ignore"):
            g = float(np.sum(np.abs(fw).max(axis=1))) if len(fw) else 0.0
        if not (g <= MAX_SUM and _bound(wd[:, 0:3] - x[iw], fw) <= MAX_SUM):  # branch: contact point - centre
            raise Invalid("wall forces beyond the magnitude rule")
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
        sig = _stress(l, f, vol)
        p = _pairs(id1, id2)
        return Verdict([FrameAnswer(None, dim, None, p, vol, sig)], None, doubtful)
    except (Invalid, IndexError, KeyError, ValueError) as exc:
        return Verdict([], f"{type(exc).__name__}: {exc}", doubtful)


# ---------------------------------------------------------------- YADE export.text / textExt
def yade_text_frame(data: bytes, doubtful: list[str]) -> Verdict:
    """``yade.export.text``/``textExt`` sphere files.

    ``#format x_y_z_r`` (ids 0, 1, ...), ``x_y_z_r_matId``,
    ``id_x_y_z_r_matId`` (ids in the first column), each perhaps followed by ``# comment`` lines, or
    ``x_y_z_r_attrs`` with a column line holding ``id``; rows tab-separated (what YADE's ``textExt`` writes).
    """
    fixed = {
        "#format x_y_z_r": ["x", "y", "z", "r"],
        "#format x_y_z_r_matId": ["x", "y", "z", "r", "matId"],
        "#format id_x_y_z_r_matId": ["id", "x", "y", "z", "r", "matId"],
    }
    try:
        lines = _text(data, doubtful)
        if lines[0] in fixed:
            cols, start = fixed[lines[0]], 1
            while start < len(lines) and lines[start].startswith("#"):
                start += 1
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
        if "matId" in cols:
            m = a[:, cols.index("matId")]
            if (m != np.round(m)).any() or (np.abs(m) > 2**53).any():
                raise Invalid("matId not an integer")
        xyzr = a[:, [cols.index(c) for c in ("x", "y", "z", "r")]]
        if len(np.unique(ids)) != len(ids):
            raise Invalid("duplicated id")
        if (xyzr[:, 3] <= 0).any():
            raise Invalid("radius <= 0")
        sums = xyzr.sum(axis=0)
        fa = FrameAnswer(None, 3, np.sort(ids), np.zeros((0, 2), np.int64), None, None, particle_sums=sums)
        return Verdict([fa], None, doubtful)
    except (Invalid, IndexError) as exc:
        return Verdict([], f"{type(exc).__name__}: {exc}", doubtful)


# ---------------------------------------------------------------- legacy VTK (YADE VTKExporter)
VTK_TYPES = {
    "bit",
    "unsigned_char",
    "char",
    "unsigned_short",
    "short",
    "unsigned_int",
    "int",
    "unsigned_long",
    "long",
    "float",
    "double",
    "vtkidtype",
}


@dataclasses.dataclass
class VtkFile:
    dataset: str
    points: np.ndarray
    cells: dict  # keyword (LINES, CELLS) -> (count, flat int values)
    cell_types: np.ndarray | None
    point_data: dict  # name -> (n, k) float array
    cell_data: dict


def _vtk_ints(a: np.ndarray, what: str) -> np.ndarray:
    if (a != np.round(a)).any() or (a < 0).any() or (a > 2**53).any():
        raise Invalid(f"{what}: not non-negative integers")
    return a.astype(np.int64)


def parse_vtk(data: bytes, doubtful: list[str]) -> VtkFile:
    """A legacy VTK ASCII file (the subset VTKExporter writes), from the VTK file-format description.

    Three header lines (identifier, title, ``ASCII``), then ``DATASET``,
    ``POINTS n type``, cell sections (``LINES``/``CELLS``/... ``n size``,
    ``CELL_TYPES n``), attribute sections (``POINT_DATA n``/``CELL_DATA n``)
    of ``SCALARS name type [k]`` + ``LOOKUP_TABLE name`` and ``VECTORS name
    type``.  Keywords are case-insensitive and data free-format (any blank
    layout): a layout other than the canonical one (keyword lines alone on
    their line, upper case) is doubtful, not invalid.  Counts must be plain
    integers and every value a finite ASCII decimal.
    """
    lines = _text(data, doubtful)
    if len(lines) < 4:
        raise Invalid("fewer than four lines")
    if not lines[0].startswith("# vtk DataFile"):
        raise Invalid("line 1: not '# vtk DataFile Version x.x'")
    if not re.fullmatch(r"# vtk DataFile Version [0-9]+\.[0-9]+\.?", lines[0]):
        doubtful.append("identifier line")
    if lines[2].strip() != "ASCII":
        raise Invalid("line 3: not ASCII")
    toks: list[str] = []
    first: list[bool] = []  # token starts its line
    for ln in lines[3:]:
        t = _split(ln, doubtful)
        toks.extend(t)
        first.extend([True] + [False] * (len(t) - 1) if t else [])
    if "\t" in "".join(lines[3:]) or any(ln != ln.strip() or "  " in ln for ln in lines[3:] if ln):
        doubtful.append("blank layout")
    pos = 0

    def take(n: int, what: str) -> list[str]:
        nonlocal pos
        if pos + n > len(toks):
            raise Invalid(f"{what}: file ends early")
        out = toks[pos : pos + n]
        pos += n
        return out

    def keyword(k: int) -> list[str]:
        """A keyword and its k arguments; doubtful unless they make a line of their own."""
        nonlocal pos
        head = take(1 + k, "keyword")
        start = pos - 1 - k
        canon = first[start] and not any(first[start + 1 : pos]) and (pos >= len(toks) or first[pos])
        if not canon or head[0] != head[0].upper():
            doubtful.append("keyword layout")
        return head

    def count(s: str, what: str) -> int:
        return _int(s, what)

    dataset = None
    points = None
    cells: dict = {}
    cell_types = None
    pdata: dict = {}
    cdata: dict = {}
    section = None
    n_section = 0
    while pos < len(toks):
        kw = toks[pos].upper()
        if kw == "DATASET":
            _, dataset = keyword(1)
            if dataset.upper() != dataset:
                doubtful.append("dataset case")
            dataset = dataset.upper()
        elif kw == "POINTS":
            _, n, typ = keyword(2)
            if typ.lower() not in VTK_TYPES:
                doubtful.append("points type")
            m = count(n, "POINTS")
            points = _floats(take(3 * m, "POINTS"), "POINTS").reshape(m, 3)
        elif kw in ("LINES", "CELLS", "POLYGONS", "VERTICES", "TRIANGLE_STRIPS"):
            _, n, size = keyword(2)
            m, sz = count(n, kw), count(size, kw)
            vals = _vtk_ints(_floats(take(sz, kw), kw), kw)
            k, j = 0, 0
            while j < sz:  # each cell: its point count, then the points
                j += 1 + int(vals[j])
                k += 1
            if j != sz or k != m:
                raise Invalid(f"{kw}: {k} cells in {sz} values for a count of {m}")
            cells[kw] = (m, vals)
        elif kw == "CELL_TYPES":
            _, n = keyword(1)
            cell_types = _vtk_ints(_floats(take(count(n, kw), kw), kw), kw)
        elif kw in ("POINT_DATA", "CELL_DATA"):
            _, n = keyword(1)
            section, n_section = kw, count(n, kw)
        elif kw in ("SCALARS", "VECTORS"):
            if section is None:
                raise Invalid(f"{kw} outside POINT_DATA/CELL_DATA")
            if kw == "SCALARS":
                # the optional component count is on the keyword's line
                j = pos + 3
                k = 1
                if j < len(toks) and not first[j] and INT_RE.fullmatch(toks[j]):
                    _, name, typ, kk = keyword(3)
                    k = int(kk)
                    if not 1 <= k <= 4:
                        raise Invalid("SCALARS components not 1 to 4")
                else:
                    _, name, typ = keyword(2)
                lut = keyword(1)
                if lut[0].upper() != "LOOKUP_TABLE":
                    raise Invalid("SCALARS without LOOKUP_TABLE")
            else:
                _, name, typ = keyword(2)
                k = 3
            if typ.lower() not in VTK_TYPES:
                doubtful.append("data type")
            target = pdata if section == "POINT_DATA" else cdata
            if name in target:
                raise Invalid(f"{kw} {name} twice")
            target[name] = _floats(take(n_section * k, name), name).reshape(n_section, k)
        else:
            raise Invalid(f"unknown keyword {toks[pos]!r}")
    if points is None or dataset is None:
        raise Invalid("no DATASET or POINTS")
    if pdata and any(len(v) != len(points) for v in pdata.values()):
        raise Invalid("POINT_DATA count is not the number of points")
    ncell = sum(m for m, _ in cells.values())
    if cdata and any(len(v) != ncell for v in cdata.values()):
        raise Invalid("CELL_DATA count is not the number of cells")
    if cell_types is not None and len(cell_types) != ncell:
        raise Invalid("CELL_TYPES count is not the number of cells")
    return VtkFile(dataset, points, cells, cell_types, pdata, cdata)


@functools.lru_cache(maxsize=8)
def _vtk_cached(data: bytes) -> tuple[VtkFile | None, str | None, tuple[str, ...]]:
    doubtful: list[str] = []
    try:
        return parse_vtk(data, doubtful), None, tuple(doubtful)
    except Invalid as exc:
        return None, str(exc), tuple(doubtful)


def _vtk(data: bytes, what: str, doubtful: list[str]) -> VtkFile:
    v, err, doubts = _vtk_cached(data)
    doubtful.extend(doubts)
    if v is None:
        raise Invalid(f"{what}: {err}")
    return v


def _vtk_cell(v: VtkFile) -> np.ndarray:
    """exportPeriodicCell: one hexahedron (VTK type 12); vertex 4 is the origin, 7 = o+a, 5 = o+b, 0 = o+c.

    Returns the matrix whose rows are a, b, c; every vertex must be the
    corner it stands for (6 printed digits).
    """
    if v.dataset != "UNSTRUCTURED_GRID" or v.points.shape != (8, 3):
        raise Invalid("cell file: not one hexahedron of 8 points")
    if set(v.cells) != {"CELLS"} or v.cells["CELLS"][0] != 1 or list(v.cells["CELLS"][1]) != [8, *range(8)]:
        raise Invalid("cell file: CELLS is not '8 0 1 2 3 4 5 6 7'")
    if v.cell_types is None or list(v.cell_types) != [12]:
        raise Invalid("cell file: CELL_TYPES is not one hexahedron (12)")
    p = v.points
    o = p[4]
    a, b, c = p[7] - o, p[5] - o, p[0] - o
    corners = {0: c, 1: b + c, 2: a + b + c, 3: a + c, 4: 0 * a, 5: b, 6: a + b, 7: a}
    scale = np.abs(p).max()
    for k, d in corners.items():
        if not np.allclose(p[k], o + d, rtol=0, atol=2e-5 * scale):
            raise Invalid(f"cell file: vertex {k} is not its corner")
    h = np.array([a, b, c])
    if not abs(np.linalg.det(h)) > 0:
        raise Invalid("cell file: degenerate cell")
    return h


def vtk_frame(files: dict[str, bytes], wall_positions: dict | None, volume: float | None, tolerance: float = 2e-5):
    """``read_vtk(intrs, spheres=, cell=, wall_positions=, volume=)``: ids by matching the line ends to spheres.

    Each line end must lie within ``tolerance`` (relative to the largest
    sphere coordinate; the files have 6 digits) of a sphere centre (nearest
    periodic image in a periodic cell) or of a wall position.  The oracle
    accepts up to 4 times that distance (a reader refusing a match between
    1 and 4 tolerances is a documented error, not a wrong answer).  Forces
    are ``normalForce + shearForce``, on body 2; a wall contact's force is
    that by the sphere on the wall.  A contact between spheres farther
    apart than their radii is doubtful (YADE keeps interactions beyond
    contact with an interaction radius factor).
    """
    doubtful: list[str] = []
    try:
        it = _vtk(files["path"], "interactions", doubtful)
        sp = _vtk(files["spheres"], "spheres", doubtful)
        h = _vtk_cell(_vtk(files["cell"], "cell", doubtful)) if "cell" in files else None
        if sp.dataset != "POLYDATA" or sp.cells or "radius" not in sp.point_data or "id" not in sp.point_data:
            raise Invalid("spheres: not an exportSpheres file with radius and id")
        if sp.point_data["radius"].shape[1] != 1 or sp.point_data["id"].shape[1] != 1:
            raise Invalid("spheres: radius or id with several components")
        if "vel" in sp.point_data and sp.point_data["vel"].shape[1] != 3:
            raise Invalid("spheres: vel not a vector")
        x = sp.points
        if not (np.abs(x) <= MAX_COORDINATE).all():
            raise Invalid("spheres: coordinate beyond 1e100")
        ids = sp.point_data["id"][:, 0]
        if (ids != np.round(ids)).any() or (np.abs(ids) > 2**53).any():
            raise Invalid("spheres: id not an integer")
        ids = ids.astype(np.int64)
        if len(np.unique(ids)) != len(ids):
            raise Invalid("spheres: duplicated id")
        r = sp.point_data["radius"][:, 0]
        if not (r > 0).all():
            raise Invalid("spheres: radius <= 0")
        if it.dataset != "POLYDATA" or set(it.cells) != {"LINES"}:
            raise Invalid("interactions: not POLYDATA with LINES")
        m, conn = it.cells["LINES"]
        if len(conn) != 3 * m or (conn[0::3] != 2).any():
            raise Invalid("interactions: LINES not all two-point")
        ia, ib = conn[1::3], conn[2::3]
        p = it.points
        if ((ia >= len(p)) | (ib >= len(p))).any():
            raise Invalid("interactions: LINES index beyond the points")
        for need in ("normalForce", "shearForce"):
            if need not in it.cell_data or it.cell_data[need].shape[1] != 3:
                raise Invalid(f"interactions: no vector {need}")
        if not (np.abs(p) <= MAX_COORDINATE).all():
            raise Invalid("interactions: coordinate beyond 1e100")
        f = it.cell_data["normalForce"] + it.cell_data["shearForce"]
        p1, p2 = p[ia], p[ib]
        tol = tolerance * (np.abs(x).max() if len(x) else 1.0)
        wid = np.array(sorted(wall_positions or {}), dtype=np.int64)
        wxyz = np.array([wall_positions[k] for k in wid], float).reshape(-1, 3) if len(wid) else np.zeros((0, 3))

        def nearest(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            best = np.full(len(q), np.inf)
            who = np.full(len(q), -1, np.int64)
            for k0 in range(0, len(x), 100):
                d = q[:, None, :] - x[None, k0 : k0 + 100, :]
                if h is not None:  # nearest periodic image: fractional differences to [-1/2, 1/2]
                    s = d @ np.linalg.inv(h)
                    s -= np.round(s)
                    d = s @ h
                dist = np.sqrt((d * d).sum(axis=2))
                j = dist.argmin(axis=1)
                dj = dist[np.arange(len(q)), j]
                better = dj < best
                best[better] = dj[better]
                who[better] = k0 + j[better]
            return best, who

        def match(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            d, k = nearest(q)
            sid = np.where(d <= 4 * tol, ids[np.maximum(k, 0)], -1)
            wall = np.full(len(q), -1, np.int64)
            if len(wid):
                dw = np.sqrt(((q[:, None, :] - wxyz[None]) ** 2).sum(axis=2))
                kw = dw.argmin(axis=1)
                wall = np.where(dw[np.arange(len(q)), kw] <= 4 * tol, wid[kw], -1)
            if ((sid >= 0) & (wall >= 0)).any():
                raise Invalid("line end matches both a sphere and a wall")
            if ((sid < 0) & (wall < 0)).any():
                raise Invalid("line end matches no sphere and no wall")
            return sid, wall

        s1, w1 = match(p1)
        s2, w2 = match(p2)
        isw = (w1 >= 0) | (w2 >= 0)
        if ((w1 >= 0) & (w2 >= 0)).any():
            raise Invalid("wall-wall interaction")
        ss = ~isw
        id1, id2 = s1[ss], s2[ss]
        if (id1 == id2).any():
            raise Invalid("self contact")
        pairs = _pairs(id1, id2)
        if len(pairs) > 1 and (np.diff(pairs, axis=0) == 0).all(axis=1).any():
            raise Invalid("duplicated contact")
        l = (p2 - p1)[ss]
        if (np.linalg.norm(l, axis=1) == 0).any():
            raise Invalid("zero branch vector")
        rid = dict(zip(ids.tolist(), r.tolist(), strict=True))
        rr = np.array([rid[a] + rid[b] for a, b in zip(id1.tolist(), id2.tolist(), strict=True)])
        if len(rr) and (np.linalg.norm(l, axis=1) > rr * (1 + 1e-3)).any():
            doubtful.append("contact between spheres that do not touch")
        vol = abs(float(np.linalg.det(h))) if h is not None else volume
        ans = FrameAnswer(None, 3, np.sort(ids), pairs, vol, None)
        ans.particle_sums = np.concatenate([x.sum(axis=0), [r.sum()]])
        if vol is not None:
            ans.stress = _stress(l, f[ss], vol)
        if isw.any():
            wall_is_1 = w1[isw] >= 0
            sign = np.where(wall_is_1, -1.0, 1.0)[:, None]
            fw = sign * f[isw]
            with np.errstate(over="ignore", invalid="ignore"):
                g = float(np.sum(np.abs(fw).max(axis=1)))
            if not g <= MAX_SUM:
                raise Invalid("wall forces beyond the magnitude rule")
            ans.wall_particles = np.sort(np.where(wall_is_1, s2[isw], s1[isw]))
            ans.wall_force = fw.sum(axis=0)
        return Verdict([ans], None, doubtful)
    except (Invalid, IndexError, KeyError) as exc:
        return Verdict([], f"{type(exc).__name__}: {exc}", doubtful)


# ---------------------------------------------------------------- XML VTK .vtu (YADE VTKRecorder spheres)
VTU_FLOAT = {"Float32": np.float32, "Float64": np.float64}
VTU_INT = {
    "Int8": (-(2**7), 2**7 - 1),
    "UInt8": (0, 2**8 - 1),
    "Int16": (-(2**15), 2**15 - 1),
    "UInt16": (0, 2**16 - 1),
    "Int32": (-(2**31), 2**31 - 1),
    "UInt32": (0, 2**32 - 1),
    "Int64": (-(2**63), 2**63 - 1),
    "UInt64": (0, 2**64 - 1),
}


def _vtu_array(el, n_tuples: int, what: str) -> np.ndarray:
    """An inline ASCII DataArray of ``n_tuples`` tuples, as its declared type."""
    typ = el.get("type")
    if el.get("format") != "ascii":
        raise Invalid(f"{what}: not an ascii DataArray")
    k = el.get("NumberOfComponents", "1")
    if not INT_RE.fullmatch(k) or int(k) < 1:
        raise Invalid(f"{what}: NumberOfComponents {k!r}")
    k = int(k)
    toks = (el.text or "").split()
    if len(toks) != n_tuples * k:
        raise Invalid(f"{what}: {len(toks)} values for {n_tuples} tuples of {k}")
    if typ in VTU_FLOAT:
        a = _floats(toks, what).astype(VTU_FLOAT[typ]).astype(np.float64)
        if not np.isfinite(a).all():
            raise Invalid(f"{what}: value beyond {typ}")
    elif typ in VTU_INT:
        if not all(re.fullmatch(r"[+-]?[0-9]+", t) for t in toks):
            raise Invalid(f"{what}: not integers")
        lo, hi = VTU_INT[typ]
        iv = [int(t) for t in toks]
        if iv and (min(iv) < lo or max(iv) > hi):
            raise Invalid(f"{what}: beyond {typ}")
        a = np.array(iv, dtype=np.float64)
    else:
        raise Invalid(f"{what}: type {typ!r}")
    return a.reshape(n_tuples, k)


def vtu_frame(data: bytes) -> Verdict:
    """``read_vtu``: a VTKRecorder ``spheres`` UnstructuredGrid, from the VTK XML format description.

    One ``Piece`` with ``NumberOfPoints`` and ``NumberOfCells``; every
    DataArray inline ASCII with the declared number of tuples and
    components, values of its declared type (Float32 values are float32);
    ``Points`` of 3 components; ``Cells`` with ``connectivity`` (indices of
    existing points), ``offsets`` (increasing, the last one the length of
    connectivity) and ``types``; ``radii`` (> 0) and ``id`` (integers,
    unique) in ``PointData``.  The answer: the ids and the sums of the
    positions and radii.
    """
    import xml.etree.ElementTree as ET

    doubtful: list[str] = []
    try:
        try:  # XML is UTF-8 text (attribute values such as RangeMin are free text; the arrays are checked below)
            data.decode("utf-8")
        except UnicodeDecodeError:
            raise Invalid("not UTF-8") from None
        try:
            root = ET.fromstring(data)
        except ET.ParseError as exc:
            raise Invalid(f"XML: {exc}") from None
        if root.tag != "VTKFile" or root.get("type") != "UnstructuredGrid":
            raise Invalid("not a VTKFile of type UnstructuredGrid")
        grids = root.findall("UnstructuredGrid")
        if len(grids) != 1 or len(grids[0].findall("Piece")) != 1:
            raise Invalid("not one UnstructuredGrid with one Piece")
        piece = grids[0].find("Piece")
        assert piece is not None
        np_, nc = piece.get("NumberOfPoints", ""), piece.get("NumberOfCells", "")
        if not (INT_RE.fullmatch(np_) and INT_RE.fullmatch(nc)):
            raise Invalid("NumberOfPoints/NumberOfCells not counts")
        n, m = int(np_), int(nc)
        pd = {}
        for sec in piece.findall("PointData"):
            for el in sec.findall("DataArray"):
                name = el.get("Name")
                if name in pd or name is None:
                    raise Invalid(f"PointData {name!r} twice or unnamed")
                pd[name] = _vtu_array(el, n, f"PointData {name}")
        for sec in piece.findall("CellData"):
            for el in sec.findall("DataArray"):
                _vtu_array(el, m, f"CellData {el.get('Name')}")
        pts = piece.findall("Points")
        if len(pts) != 1 or len(pts[0].findall("DataArray")) != 1:
            raise Invalid("not one Points DataArray")
        x = _vtu_array(pts[0].find("DataArray"), n, "Points")
        if x.shape[1] != 3:
            raise Invalid("Points not of 3 components")
        cells = piece.findall("Cells")
        if len(cells) != 1:
            raise Invalid("not one Cells")
        arrs = {el.get("Name"): el for el in cells[0].findall("DataArray")}
        if set(arrs) != {"connectivity", "offsets", "types"}:
            raise Invalid("Cells arrays are not connectivity, offsets, types")
        off = _vtu_array(arrs["offsets"], m, "offsets")[:, 0]
        if (np.diff(off) <= 0).any() or (m and off[0] <= 0):
            raise Invalid("offsets not increasing")
        conn_len = int(off[-1]) if m else 0
        conn = _vtu_array(arrs["connectivity"], conn_len, "connectivity")[:, 0]
        if len(conn) and (conn.min() < 0 or conn.max() >= n):
            raise Invalid("connectivity names a point that does not exist")
        _vtu_array(arrs["types"], m, "types")
        for need in ("radii", "id"):
            if need not in pd or pd[need].shape[1] != 1:
                raise Invalid(f"no one-component PointData {need}")
        ids = pd["id"][:, 0]
        if (ids != np.round(ids)).any() or (np.abs(ids) > 2**53).any():
            raise Invalid("id not an integer")
        if len(np.unique(ids)) != len(ids):
            raise Invalid("duplicated id")
        r = pd["radii"][:, 0]
        if not (r > 0).all():
            raise Invalid("radius <= 0")
        for name in ("linVelVec", "angVelVec"):
            if name in pd and pd[name].shape[1] != 3:
                raise Invalid(f"{name} not of 3 components")
        sums = np.concatenate([x.sum(axis=0), [r.sum()]])
        fa = FrameAnswer(None, 3, np.sort(ids.astype(np.int64)), np.zeros((0, 2), np.int64), None, None)
        fa.particle_sums = sums
        return Verdict([fa], None, doubtful)
    except (Invalid, IndexError) as exc:
        return Verdict([], f"{type(exc).__name__}: {exc}", doubtful)


# ---------------------------------------------------------------- YADE tables of adapters/yade_export.py
YI_COLUMNS = "id1 id2 x1 y1 z1 x2 y2 z2 cdx cdy cdz nx ny nz fnx fny fnz fsx fsy fsz cpx cpy cpz pen r1 r2".split()
YB_COLUMNS = "id shape x y z r vx vy vz wx wy wz fx fy fz".split()


def _yade_table(data: bytes, kind: str, columns: list[str], doubtful: list[str]) -> tuple[dict, list[list[str]]]:
    """Header and rows of an ``export_interactions``/``export_bodies`` table (the module docstring's layout).

    Line 1 ``# format: granfabric-yade-interactions 1 (KIND)``; ``# key: value`` lines (``rows``,
    ``iter``, ``time``, ``dt``, ``periodic``, ``hSize row k``, ``velGrad row k``, ``volume``),
    ``# body ID SHAPE pos x y z`` lines, ``# columns: ...`` last; then the rows, blank-separated.
    """
    lines = _text(data, doubtful)
    if lines[0] != f"# format: granfabric-yade-interactions 1 ({kind})":
        raise Invalid(f"{kind}: line 1")
    head: dict = {"bodies": {}}
    k = 1
    while k < len(lines) and lines[k].startswith("#"):
        body = lines[k][1:].strip()
        key, sep, val = body.partition(":")
        key, val = key.strip(), val.strip()
        if body.startswith("body ") and not sep:
            w = body.split()
            if len(w) != 7 or w[3] != "pos" or not re.fullmatch(r"[0-9]+", w[1]) or int(w[1]) in head["bodies"]:
                raise Invalid(f"{kind}: line {k + 1}: bad body line")
            head["bodies"][int(w[1])] = (w[2], _floats(w[4:], f"line {k + 1}"))
        elif not sep or key in head:
            raise Invalid(f"{kind}: line {k + 1}: not a new 'key: value'")
        elif key == "columns":
            head[key] = val.split(" ")
        elif key in ("rows", "iter"):
            head[key] = _int(val, f"line {k + 1}")
        elif key == "periodic":
            if val not in ("0", "1"):
                raise Invalid(f"{kind}: periodic not 0 or 1")
            head[key] = val == "1"
        elif key in ("time", "dt"):
            head[key] = float(_floats([val], f"line {k + 1}")[0])
        elif key == "volume":
            v = val.split(" ")[0]
            head[key] = float("nan") if v == "nan" else float(_floats([v], f"line {k + 1}")[0])
        elif re.fullmatch(r"(hSize|velGrad) row [012]", key):
            head[key] = _floats(val.split(" "), f"line {k + 1}")
            if len(head[key]) != 3:
                raise Invalid(f"{kind}: line {k + 1}: three numbers")
        else:
            doubtful.append(f"unknown header key {key!r}")
        k += 1
    for need in ("rows", "iter", "periodic", "columns"):
        if need not in head:
            raise Invalid(f"{kind}: no '# {need}:'")
    if head["columns"] != columns or not lines[k - 1].startswith("# columns:"):
        raise Invalid(f"{kind}: columns not last or not {' '.join(columns)}")
    rows = [_split(ln, doubtful) for ln in lines[k:]]
    if len(rows) != head["rows"]:
        raise Invalid(f"{kind}: {len(rows)} rows for '# rows: {head['rows']}'")
    if any(len(r) != len(columns) for r in rows):
        raise Invalid(f"{kind}: a row without {len(columns)} values")
    if head["periodic"]:
        h = np.array([head.get(f"hSize row {r}", np.full(3, np.nan)) for r in range(3)])
        if np.isnan(h).any() or any(f"velGrad row {r}" not in head for r in range(3)):
            raise Invalid(f"{kind}: periodic without hSize/velGrad rows")
        det = abs(float(np.linalg.det(h)))
        vol = head.get("volume", np.nan)
        if not (det > 0 and np.isfinite(det) and abs(vol - det) <= 1e-9 * det):
            raise Invalid(f"{kind}: volume is not |det hSize|")
        head["h"] = h
    return head, rows


def _nan_floats(tokens: list[str], where: str, doubtful: list[str]) -> np.ndarray:
    """Finite decimals, or ``nan`` (a radius of a body that is not a sphere)."""
    out = np.empty(len(tokens))
    isnan = np.array([t == "nan" for t in tokens], bool)
    other = [t for t in tokens if t.lower().lstrip("+-") == "nan" and t != "nan"]
    if other:
        doubtful.append("nan spelled otherwise")
        isnan |= np.array([t.lower().lstrip("+-") == "nan" for t in tokens], bool)
    out[isnan] = np.nan
    out[~isnan] = _floats([t for t, n in zip(tokens, isnan, strict=True) if not n], where)
    return out


def yade_interactions_frame(files: dict[str, bytes], volume) -> Verdict:
    """``read(interactions, bodies=, volume=)`` of the tables written by ``adapters/yade_export.py``.

    Branch ``l = x2 + hSize . cellDist - x1`` (``hSize`` rows as written; cellDist 0 in an aperiodic
    scene), force ``fn + fs`` on body 2; a body with radius ``nan`` is a wall (with a ``# body`` line),
    and its interaction a wall contact whose force by the sphere on the wall is ``-f`` when the wall is
    body 1; the bodies file of the same iteration holds every body, at the very same positions (and
    cell); ``volume="walls"``: the box of six walls paired by the one coordinate their positions
    differ in, the product of the three separations.
    """
    doubtful: list[str] = []
    try:
        head, rows = _yade_table(files["path"], "interactions", YI_COLUMNS, doubtful)
        bh, brows = _yade_table(files["bodies"], "bodies", YB_COLUMNS, doubtful)
        n = len(rows)
        num = [c for c in YI_COLUMNS if c not in ("r1", "r2")]
        a = {}
        for j, c in enumerate(YI_COLUMNS):
            col = [r[j] for r in rows]
            a[c] = _nan_floats(col, c, doubtful) if c in ("r1", "r2") else (_floats(col, c) if col else np.zeros(0))
        del num
        ints = {}
        for c in ("id1", "id2", "cdx", "cdy", "cdz"):
            v = a[c]
            if (v != np.round(v)).any() or (np.abs(v) > 2**53).any():
                raise Invalid(f"{c}: not integers")
            ints[c] = v.astype(np.int64)
        id1, id2 = ints["id1"], ints["id2"]
        if (id1 < 0).any() or (id2 < 0).any():
            doubtful.append("negative body id")
        if (id1 == id2).any():
            raise Invalid("interaction of a body with itself")
        pairs = _pairs(id1, id2)
        if n > 1 and (np.diff(pairs, axis=0) == 0).all(axis=1).any():
            raise Invalid("interaction twice")
        v3 = lambda p: np.stack([a[p + q] for q in "xyz"], axis=1) if n else np.zeros((0, 3))  # noqa: E731
        x1 = np.stack([a["x1"], a["y1"], a["z1"]], axis=1) if n else np.zeros((0, 3))
        x2 = np.stack([a["x2"], a["y2"], a["z2"]], axis=1) if n else np.zeros((0, 3))
        cd = np.stack([ints["cdx"], ints["cdy"], ints["cdz"]], axis=1).astype(float) if n else np.zeros((0, 3))
        f = v3("fn") + v3("fs")
        cp = v3("cp")
        r1, r2 = a["r1"], a["r2"]
        if ((np.isfinite(r1) & (r1 <= 0)) | (np.isfinite(r2) & (r2 <= 0))).any():
            raise Invalid("radius <= 0")
        w1, w2 = np.isnan(r1), np.isnan(r2)
        if (w1 & w2).any():
            raise Invalid("wall-wall interaction")
        walls_in_head = set(head["bodies"])
        if any(int(i) not in walls_in_head for i in np.concatenate([id1[w1], id2[w2]])):
            raise Invalid("a nan radius without a '# body' line")
        # bodies
        if bh["iter"] != head["iter"] or bh["periodic"] != head["periodic"]:
            raise Invalid("bodies of another iteration or scene")
        if head["periodic"] and not np.array_equal(bh["h"], head["h"]):
            raise Invalid("bodies with another cell")
        bid = _floats([r[0] for r in brows], "id") if brows else np.zeros(0)
        if (bid != np.round(bid)).any() or (np.abs(bid) > 2**53).any():
            raise Invalid("body id not an integer")
        bid = bid.astype(np.int64)
        if len(np.unique(bid)) != len(bid):
            raise Invalid("body id twice")
        shape = [r[1] for r in brows]
        bnum = np.array([[*r[:1], *r[2:]] for r in brows]) if brows else np.zeros((0, 14))
        br = _nan_floats(list(bnum[:, 4]), "r", doubtful) if len(bnum) else np.zeros(0)
        other = np.delete(bnum, [0, 4], axis=1)
        _floats(list(other.ravel()), "bodies values")
        bx = _floats(list(bnum[:, 1:4].ravel()), "bodies x").reshape(-1, 3)
        sphere = np.isfinite(br)
        if any((s == "Sphere") != bool(k) for s, k in zip(shape, sphere, strict=True)):
            raise Invalid("shape and radius disagree")
        if (br[sphere] <= 0).any():
            raise Invalid("body radius <= 0")
        where = {int(i): k for k, i in enumerate(bid)}
        for ids, x in ((id1, x1), (id2, x2)):
            if any(int(i) not in where for i in ids):
                raise Invalid("interaction names a body the bodies file lacks")
            rows_of = np.array([where[int(i)] for i in ids], np.int64)
            if len(rows_of) and not np.array_equal(bx[rows_of], x):
                raise Invalid("positions differ from the bodies file")
        wall_ids = [int(i) for i, s in zip(bid, sphere, strict=True) if not s]
        # the answer
        if head["periodic"]:
            l = x2 + cd @ head["h"].T - x1  # hSize . cellDist: the columns of hSize are the cell vectors
            vol = head["volume"]
            if volume is not None:
                raise Invalid("volume given in a periodic scene")
        else:
            if (cd != 0).any():
                raise Invalid("cellDist in an aperiodic scene")
            l = x2 - x1
            vol = None
            if volume == "walls":
                pos = {i: bx[where[i]] for i in wall_ids}
                if len(pos) != 6:
                    raise Invalid("volume='walls' without six walls")
                seps = {}
                for i in pos:
                    faces = []
                    for j in pos:
                        d = pos[j] - pos[i]
                        big = np.abs(d) > 1e-12 * max(1e-300, float(np.max(np.abs(pos[i]) + np.abs(pos[j]))))
                        if i != j and big.sum() == 1:
                            faces.append((j, int(np.flatnonzero(big)[0]), abs(float(d[big][0]))))
                    if len(faces) != 1:
                        raise Invalid("walls not an axis-aligned box")
                    seps[faces[0][1]] = faces[0][2]
                if set(seps) != {0, 1, 2}:
                    raise Invalid("wall pairs do not span three axes")
                vol = seps[0] * seps[1] * seps[2]
            elif volume is not None:
                vol = float(volume)
        ss = ~(w1 | w2)
        ans = FrameAnswer(head["iter"], 3, np.sort(bid[sphere]), _pairs(id1[ss], id2[ss]), vol, None)
        ans.particle_sums = np.concatenate([bx[sphere].sum(axis=0), [br[sphere].sum()]])
        if vol is not None:
            ans.stress = _stress(l[ss], f[ss], vol)
        w = w1 | w2
        if w.any():
            sign = np.where(w1[w], -1.0, 1.0)[:, None]
            fw = sign * f[w]
            xs = np.where(w1[w][:, None], x2[w], x1[w])
            with np.errstate(over="ignore", invalid="ignore"):
                g = float(np.sum(np.abs(fw).max(axis=1)))
            if not (g <= MAX_SUM and _bound(cp[w] - xs, fw) <= MAX_SUM):
                raise Invalid("wall forces beyond the magnitude rule")
            ans.wall_particles = np.sort(np.where(w1[w], id2[w], id1[w]))
            ans.wall_force = fw.sum(axis=0)
        return Verdict([ans], None, doubtful)
    except (Invalid, IndexError, KeyError) as exc:
        return Verdict([], f"{type(exc).__name__}: {exc}", doubtful)


__all__ = [
    "FrameAnswer",
    "Invalid",
    "Verdict",
    "csv_frame",
    "pair_frames",
    "parse_dump",
    "parse_vtk",
    "vtk_frame",
    "vtu_frame",
    "yade_interactions_frame",
    "yade_text_frame",
]
