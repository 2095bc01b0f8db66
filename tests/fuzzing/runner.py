"""Fuzz cases, their execution in worker processes, and the classification of outcomes.

A case is ``(fixture, kind, seed)``: the fixture's files are read from
``reference_data/`` (decompressed), one of them (chosen by the seed) gets one
mutation of ``kind`` (:mod:`.mutators`), the files are written to a temporary
directory (recompressed when the fixture was gzipped) and read with
``granfabric.read`` (one-frame fixtures) or ``granfabric.io.iter_frames``
(multi-frame ones).  The same bytes go to the oracle (:mod:`.oracle`), and the
outcome is one of :data:`OUTCOMES`.

Cases run in ``spawn`` worker processes, each with an address-space limit
(a reader preallocating from a huge header count fails there, not on the
machine) and stdout/stderr redirected to a file (a reader that prints is
recorded); a case that takes longer than the timeout is a hang, its worker is
killed and replaced.
"""

from __future__ import annotations

import dataclasses
import gzip
import os
import pathlib
import shutil
import tempfile
import time
import warnings
import zlib
from collections import Counter

import numpy as np

from . import mutators, oracle

ROOT = pathlib.Path(__file__).resolve().parents[2]
DATA = ROOT / "reference_data"

OUTCOMES = (
    "documented error",  # a GranfabricError naming one of the case's files
    "right answer",  # equals the oracle, which equals the unmutated fixture's answer
    "legitimate change",  # equals the oracle's (changed or doubtful) answer
    "error without file",  # a GranfabricError that names none of the case's files
    "frames lost",  # documented error, but complete frames before the damage were not yielded
    "undocumented exception",  # anything else raised (SystemExit, MemoryError, UnicodeDecodeError, ...)
    "silent wrong answer",  # an answer that differs from the oracle's, or an answer where the oracle refuses
    "hang",  # no outcome within the timeout
)
BAD = ("error without file", "frames lost", "undocumented exception", "silent wrong answer", "hang")


@dataclasses.dataclass(frozen=True)
class Fixture:
    """Real files of one format and how granfabric reads them."""

    format: str  # granfabric format name
    oracle: str  # "lammps", "liggghts", "csv", "yade-text", "vtk" or "vtu"
    files: tuple[tuple[str, str], ...]  # (role, path under reference_data/); role "atoms"/"path" first
    mode: str = "read"  # "read" (first frame) or "iter" (all frames)
    controlled: bool = False  # the format is granfabric's own: a cut at a row boundary must be detected
    options: tuple[tuple[str, object], ...] = ()  # reader options that are not files


def _walls3d_options() -> tuple[tuple[str, object], ...]:
    """The walled YADE scene's wall positions and box volume (from its expected.json), for read_vtk."""
    import json

    e = json.loads((DATA / "yade" / "walls3d_triax.expected.json").read_text())
    walls = {int(k): tuple(float(c) for c in p) for k, p in zip(e["wall_ids"], e["wall_pos"], strict=True)}
    return (("wall_positions", walls), ("volume", float(e["box_volume"])))


FIXTURES: dict[str, Fixture] = {
    "lammps-biax2d": Fixture(
        "lammps-dump",
        "lammps",
        (("atoms", "lammps/biax2d.atoms_6digit.dump.gz"), ("contacts", "lammps/biax2d.contacts_6digit.dump.gz")),
    ),
    "lammps-shear3d": Fixture(
        "lammps-dump",
        "lammps",
        (
            ("atoms", "lammps/shear3d_triclinic.atoms_6digit.dump.gz"),
            ("contacts", "lammps/shear3d_triclinic.contacts_6digit.dump.gz"),
        ),
    ),
    "lammps-frames": Fixture(
        "lammps-dump",
        "lammps",
        (("atoms", "lammps/biax2d.atoms_frames.dump.gz"), ("contacts", "lammps/biax2d.contacts_frames.dump.gz")),
        mode="iter",
    ),
    "liggghts-oedo3d": Fixture(
        "liggghts-dump",
        "liggghts",
        (
            ("atoms", "liggghts/oedo3d_walls.atoms_6digit.dump.gz"),
            ("contacts", "liggghts/oedo3d_walls.contacts_6digit.dump.gz"),
            ("walls", "liggghts/oedo3d_walls.walls_full.dump.gz"),
        ),
    ),
    "csv-2d": Fixture("csv", "csv", (("path", "synthetic/contacts_2d.csv"),), controlled=True),
    "csv-3d": Fixture("csv", "csv", (("path", "synthetic/contacts_3d.csv"),), controlled=True),
    "yade-text": Fixture("yade-text", "yade-text", (("path", "yade/walls3d_triax.export_text.txt.gz"),)),
    "yade-textext": Fixture("yade-text", "yade-text", (("path", "yade/peri3d_shear.export_textExt.txt.gz"),)),
    "yade-textid": Fixture("yade-text", "yade-text", (("path", "yade/walls3d_triax.export_id.txt.gz"),)),
    "vtk-peri": Fixture(
        "yade-vtk",
        "vtk",
        (
            ("path", "yade/peri3d_shear.vtk-intrs-00000000.vtk.gz"),
            ("spheres", "yade/peri3d_shear.vtk-spheres-00000000.vtk.gz"),
            ("cell", "yade/peri3d_shear.vtk-periCell-00000001.vtk.gz"),
        ),
    ),
    "vtk-walls": Fixture(
        "yade-vtk",
        "vtk",
        (
            ("path", "yade/walls3d_triax.vtk-intrs-00000000.vtk.gz"),
            ("spheres", "yade/walls3d_triax.vtk-spheres-00000000.vtk.gz"),
        ),
        options=_walls3d_options(),
    ),
    "yadeint-peri": Fixture(
        "yade-interactions",
        "yade-interactions",
        (("path", "yade/peri3d_shear.interactions.txt.gz"), ("bodies", "yade/peri3d_shear.bodies.txt.gz")),
        controlled=True,
    ),
    "yadeint-walls": Fixture(
        "yade-interactions",
        "yade-interactions",
        (("path", "yade/walls3d_triax.interactions.txt.gz"), ("bodies", "yade/walls3d_triax.bodies.txt.gz")),
        controlled=True,
        options=(("volume", "walls"),),
    ),
    "vtu-walls": Fixture("yade-vtu", "vtu", (("path", "yade/walls3d_triax.vtkrec-spheres.10000.vtu.gz"),)),
    "vtu-peri": Fixture("yade-vtu", "vtu", (("path", "yade/peri3d_shear.vtkrec-spheres.95281.vtu.gz"),)),
}

#: fixture groups reported as one "format" in the outcome table
GROUPS = {
    "lammps-dump": ("lammps-biax2d", "lammps-shear3d", "lammps-frames"),
    "liggghts-dump": ("liggghts-oedo3d",),
    "csv": ("csv-2d", "csv-3d"),
    "yade-text": ("yade-text", "yade-textext", "yade-textid"),
    "yade-interactions": ("yadeint-peri", "yadeint-walls"),
    "yade-vtk": ("vtk-peri", "vtk-walls"),
    "yade-vtu": ("vtu-walls", "vtu-peri"),
}


def kinds_of(fixture: str) -> tuple[str, ...]:
    """The mutation kinds that apply to a fixture (stream ones need a gzipped file)."""
    fx = FIXTURES[fixture]
    gz = any(p.endswith(".gz") for _, p in fx.files)
    return tuple(k for k in mutators.KINDS if gz or k not in mutators.STREAM_MUTATORS)


def jobs(group: str, n: int, seed0: int = 0) -> list[tuple[str, str, int]]:
    """``n`` cases of a format group, cycling over its fixtures and kinds."""
    fixtures = GROUPS[group]
    out = []
    i = 0
    while len(out) < n:
        fx = fixtures[i % len(fixtures)]
        kinds = kinds_of(fx)
        j = i // len(fixtures)
        out.append((fx, kinds[j % len(kinds)], seed0 + j // len(kinds)))
        i += 1
    return out


# ---------------------------------------------------------------- building a case
_ORIGINALS: dict[str, dict[str, tuple[bytes, bytes | None]]] = {}


def _originals(fixture: str) -> dict[str, tuple[bytes, bytes | None]]:
    """Each role of a fixture -> (decompressed text, recompressed stream or None)."""
    if fixture not in _ORIGINALS:
        out = {}
        for role, rel in FIXTURES[fixture].files:
            raw = (DATA / rel).read_bytes()
            if rel.endswith(".gz"):
                text = gzip.decompress(raw)
                out[role] = (text, gzip.compress(text, compresslevel=1, mtime=0))
            else:
                out[role] = (raw, None)
        _ORIGINALS[fixture] = out
    return _ORIGINALS[fixture]


def _prefix(stream: bytes) -> tuple[bytes, bool]:
    """What a gzip stream decompresses to before any damage, and whether it is whole."""
    d = zlib.decompressobj(wbits=31)
    out = []
    try:
        for k in range(0, len(stream), 4096):
            out.append(d.decompress(stream[k : k + 4096]))
        out.append(d.flush())
    except zlib.error:
        return b"".join(out), False
    return b"".join(out), d.eof and not d.unused_data


@dataclasses.dataclass
class Case:
    """A built case: the bytes written for each role and the oracle's input."""

    fixture: str
    kind: str
    seed: int
    role: str
    note: str
    written: dict[str, bytes]  # role -> file bytes (compressed if the fixture is)
    texts: dict[str, bytes]  # role -> text the oracle reads
    incomplete: bool  # the mutated file is known to be damaged at its end


def build(fixture: str, kind: str, seed: int) -> Case:
    """The case ``(fixture, kind, seed)``, reproducible."""
    fx = FIXTURES[fixture]
    rng = np.random.default_rng([seed, zlib.crc32(fixture.encode()), zlib.crc32(kind.encode())])
    orig = _originals(fixture)
    role = fx.files[int(rng.integers(len(fx.files)))][0]
    text, gz = orig[role]
    incomplete = False
    if kind in mutators.STREAM_MUTATORS:
        assert gz is not None
        stream, note = mutators.mutate_stream(kind, gz, rng)
        new_text, whole = _prefix(stream)
        incomplete = not whole
        written = stream
    else:
        new_text, note, cut = mutators.TEXT_MUTATORS[kind](text, rng)
        incomplete = cut and (fx.controlled or not new_text.endswith(b"\n"))
        written = gzip.compress(new_text, compresslevel=1, mtime=0) if gz is not None else new_text
    texts = {r: t for r, (t, _) in orig.items()}
    writes = {r: (g if g is not None else t) for r, (t, g) in orig.items()}
    texts[role] = new_text
    writes[role] = written
    return Case(fixture, kind, seed, role, note, writes, texts, incomplete)


def verdict(fixture: str, texts: dict[str, bytes], incomplete_role: str | None = None) -> oracle.Verdict:
    """The oracle's verdict on a fixture's (mutated) texts."""
    fx = FIXTURES[fixture]
    doubtful: list[str] = []
    texts = dict(texts)
    if incomplete_role is not None and fx.oracle in ("lammps", "liggghts"):
        # only the frames that end before the last frame header of the damaged file can be complete
        t = texts[incomplete_role]
        j = t.rfind(b"\nITEM: TIMESTEP\n")
        texts[incomplete_role] = t[: j + 1] if j >= 0 else b""
    if fx.oracle == "csv":
        v = oracle.csv_frame(texts["path"], doubtful)
    elif fx.oracle == "yade-text":
        v = oracle.yade_text_frame(texts["path"], doubtful)
    elif fx.oracle == "vtk":
        opts = dict(fx.options)
        v = oracle.vtk_frame(texts, opts.get("wall_positions"), opts.get("volume"))  # type: ignore[arg-type]
    elif fx.oracle == "yade-interactions":
        v = oracle.yade_interactions_frame(texts, dict(fx.options).get("volume"))
    elif fx.oracle == "vtu":
        v = oracle.vtu_frame(texts["path"])
    else:
        v = oracle.pair_frames(fx.oracle, texts, doubtful)
    if incomplete_role is not None:
        frames = v.frames if fx.oracle in ("lammps", "liggghts") else []
        return oracle.Verdict(frames, "the file is cut or its compressed stream damaged", v.doubtful)
    return v


_BASE: dict[str, oracle.Verdict] = {}


def _base(fixture: str) -> oracle.Verdict:
    """The oracle's verdict on the unmutated fixture (cached)."""
    if fixture not in _BASE:
        _BASE[fixture] = verdict(fixture, {r: t for r, (t, _) in _originals(fixture).items()})
    return _BASE[fixture]


# ---------------------------------------------------------------- reading and comparing
def _summary(fr) -> dict:
    cs = fr.contacts
    d = cs.dim
    s = {"dim": d, "step": fr.step, "n": len(cs.id1)}
    s["pairs"] = oracle._pairs(np.asarray(cs.id1, np.int64), np.asarray(cs.id2, np.int64))
    s["volume"] = cs.volume
    if cs.force is not None and cs.volume:
        with np.errstate(all="ignore"):
            s["stress"] = np.asarray(cs.branch).T @ np.asarray(cs.force) / cs.volume
    else:
        s["stress"] = None
    s["particles"] = None if fr.particles is None else np.sort(np.asarray(fr.particles.ids, np.int64))
    s["particle_sums"] = None
    if fr.particles is not None and fr.particles.radius is not None:
        s["particle_sums"] = np.concatenate(
            [np.asarray(fr.particles.position).sum(axis=0), [np.sum(fr.particles.radius)]]
        )
    w = fr.wall_contacts
    s["wall_particles"] = None if w is None else np.sort(np.asarray(w.particle, np.int64))
    s["wall_force"] = None if w is None else np.asarray(w.force).sum(axis=0)
    return s


def _differs(s: dict, a: oracle.FrameAnswer) -> str | None:
    """Why a reader's frame summary differs from the oracle's answer (None when equal)."""
    if a.step is not None and s["step"] != a.step:
        return f"step {s['step']} != {a.step}"
    if s["dim"] != a.dim:
        return f"dim {s['dim']} != {a.dim}"
    if a.particle_ids is not None and (s["particles"] is None or not np.array_equal(s["particles"], a.particle_ids)):
        n = None if s["particles"] is None else len(s["particles"])
        return f"particles {n} != {len(a.particle_ids)}"
    if not np.array_equal(s["pairs"], a.pairs):
        return f"contacts {len(s['pairs'])} != {len(a.pairs)}"
    if a.particle_sums is not None:
        ps = s["particle_sums"]
        if ps is None or ps.shape != a.particle_sums.shape or not np.allclose(ps, a.particle_sums, rtol=1e-12, atol=0):
            return f"particle positions/radii {ps} != {a.particle_sums}"
    if a.volume is None:
        return None
    if s["volume"] is None or not np.isclose(s["volume"], a.volume, rtol=1e-9, atol=0):
        return f"volume {s['volume']} != {a.volume}"
    assert a.stress is not None
    scale = max(np.abs(a.stress).max(), 1e-300)
    st = s["stress"]
    if st is None or st.shape != a.stress.shape or not (np.abs(st - a.stress) <= 1e-7 * scale).all():
        return f"stress {None if st is None else np.round(np.diag(st), 6).tolist()} != {np.round(np.diag(a.stress), 6).tolist()}"
    if a.wall_particles is not None:
        if s["wall_particles"] is None or not np.array_equal(s["wall_particles"], a.wall_particles):
            return "wall contacts differ"
        wf = a.wall_force
        if not np.allclose(s["wall_force"], wf, rtol=1e-7, atol=1e-9 * max(np.abs(wf).max(), 1e-300)):
            return f"wall force {s['wall_force']} != {wf}"
    return None


def _names_file(exc: BaseException, paths: list[str]) -> bool:
    p = getattr(exc, "path", None)
    if p is not None and os.fspath(p) in paths:
        return True
    msg = str(exc)
    return any(os.path.basename(q) in msg for q in paths)


@dataclasses.dataclass
class Result:
    """One classified case."""

    fixture: str
    kind: str
    seed: int
    role: str
    note: str
    outcome: str
    detail: str
    printed: bool = False
    seconds: float = 0.0


def run_case(fixture: str, kind: str, seed: int, workdir: str) -> Result:
    """Build, read and classify one case (in the current process).

    The reader's warnings are ignored (its answer is judged, not its
    warnings), and so are floating-point warnings of the comparison.
    """
    with np.errstate(all="ignore"):
        return _run_case(fixture, kind, seed, workdir)


def _run_case(fixture: str, kind: str, seed: int, workdir: str) -> Result:
    import granfabric
    from granfabric.errors import GranfabricError

    case = build(fixture, kind, seed)
    fx = FIXTURES[fixture]
    d = tempfile.mkdtemp(dir=workdir)
    paths = {}
    for role, rel in fx.files:
        p = os.path.join(d, f"{role}-{os.path.basename(rel)}")
        pathlib.Path(p).write_bytes(case.written[role])
        paths[role] = p
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        v = verdict(fixture, case.texts, case.role if case.incomplete else None)
        base = _base(fixture)
    first = next(iter(paths))
    kw = {r: p for r, p in paths.items() if r != first}
    kw.update(fx.options)
    got: list = []
    exc: BaseException | None = None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            if fx.mode == "iter":
                for fr in granfabric.io.iter_frames(paths[first], fx.format, **kw):
                    got.append(_summary(fr))
            else:
                got.append(_summary(granfabric.read(paths[first], fx.format, **kw)))
        except BaseException as e:  # SystemExit and MemoryError included: they are what is looked for
            exc = e
    for p in paths.values():
        os.unlink(p)
    os.rmdir(d)

    def res(outcome: str, detail: str) -> Result:
        return Result(fixture, kind, seed, case.role, case.note, outcome, detail)

    expected = v.frames if fx.mode == "iter" else v.frames[:1]
    whole = v.error is None if fx.mode == "iter" else bool(v.frames)
    for k, s in enumerate(got):
        if k >= len(expected):
            return res("silent wrong answer", f"frame {k} returned; oracle: {v.error}")
        why = _differs(s, expected[k])
        if why:
            return res("silent wrong answer", f"frame {k}: {why}")
    if exc is not None:
        if not isinstance(exc, GranfabricError):
            return res("undocumented exception", f"{type(exc).__name__}: {str(exc)[:200]}")
        if not _names_file(exc, list(paths.values())):
            return res("error without file", f"{type(exc).__name__}: {str(exc)[:200]}")
        if fx.mode == "iter" and v.error is not None and len(got) < len(expected):
            return res("frames lost", f"{len(got)} of {len(expected)} complete frames, then {str(exc)[:150]}")
        return res("documented error", f"{type(exc).__name__}: {str(exc)[:200]}")
    if not whole:
        return res("silent wrong answer", f"accepted; oracle: {v.error}")
    if len(got) < len(expected):
        return res("silent wrong answer", f"{len(got)} of {len(expected)} frames, no error")
    same = len(v.frames) == len(base.frames) and all(
        _differs(_as_summary(a), b) is None for a, b in zip(v.frames, base.frames, strict=True)
    )
    if same and not v.doubtful:
        return res("right answer", "")
    return res("legitimate change", ", ".join(v.doubtful))


def _as_summary(a: oracle.FrameAnswer) -> dict:
    return {
        "dim": a.dim,
        "step": a.step,
        "pairs": a.pairs,
        "volume": a.volume,
        "stress": a.stress,
        "particles": a.particle_ids,
        "wall_particles": a.wall_particles,
        "wall_force": a.wall_force,
        "particle_sums": a.particle_sums,
    }


# ---------------------------------------------------------------- worker processes
def _worker(conn, memory_mb: int, compiled: bool, workdir: str | None = None) -> None:
    import resource

    if memory_mb:
        resource.setrlimit(resource.RLIMIT_AS, (memory_mb << 20, memory_mb << 20))
    import granfabric  # noqa: F401  (import once, before the cases)

    if compiled:  # every dump block through the compiled (numba) row parser, however small
        from granfabric.adapters import lammps

        lammps.NUMBA_MIN_VALUES = 0

    workdir = tempfile.mkdtemp(prefix="gf-fuzz-", dir=workdir)
    out = tempfile.TemporaryFile()
    os.dup2(out.fileno(), 1)
    os.dup2(out.fileno(), 2)
    while True:
        job = conn.recv()
        if job is None:
            break
        out.seek(0)
        out.truncate()
        t0 = time.perf_counter()
        try:
            r = run_case(*job, workdir)
        except BaseException as e:  # a failure of the harness itself, reported as such
            r = Result(*job, role="?", note="?", outcome="harness error", detail=f"{type(e).__name__}: {e}")
        import sys

        sys.stdout.flush()
        sys.stderr.flush()
        r.printed = os.fstat(out.fileno()).st_size > 0
        r.seconds = time.perf_counter() - t0
        conn.send(r)
    shutil.rmtree(workdir, ignore_errors=True)


def run(
    jobs: list[tuple[str, str, int]],
    *,
    workers: int = 2,
    timeout: float = 20.0,
    memory_mb: int = 3072,
    compiled: bool = False,
) -> list[Result]:
    """Run ``(fixture, kind, seed)`` jobs in worker processes; results in job order.

    ``compiled`` sends every dump block through the readers' compiled row
    parser (``granfabric.adapters.lammps.NUMBA_MIN_VALUES = 0``), which
    the fixtures are otherwise too small to reach.
    """
    import multiprocessing as mp
    from multiprocessing.connection import wait

    ctx = mp.get_context("spawn")
    top = tempfile.mkdtemp(prefix="gf-fuzz-")  # the workers' files, removed at the end (killed workers too)
    results: list[Result | None] = [None] * len(jobs)
    todo = list(range(len(jobs)))[::-1]
    pool: dict = {}  # conn -> [process, job index or None, start time]

    def start():
        a, b = ctx.Pipe()
        p = ctx.Process(target=_worker, args=(b, memory_mb, compiled, top), daemon=True)
        p.start()
        b.close()
        pool[a] = [p, None, 0.0]

    def feed(conn):
        if todo:
            i = todo.pop()
            pool[conn][1:] = [i, time.perf_counter()]
            conn.send(jobs[i])
        else:
            pool[conn][1] = None

    for _ in range(min(workers, len(jobs))):
        start()
    for conn in list(pool):
        feed(conn)
    while any(v[1] is not None for v in pool.values()):
        for conn in wait([c for c, v in pool.items() if v[1] is not None], timeout=0.5):
            p, i, _ = pool[conn]
            try:
                results[i] = conn.recv()
                feed(conn)
            except (EOFError, OSError):  # the worker died (e.g. killed by the memory limit)
                f, k, s = jobs[i]
                results[i] = Result(f, k, s, "?", "?", "undocumented exception", f"worker died, exit code {p.exitcode}")
                del pool[conn]
                start()
                feed(list(pool)[-1])
        now = time.perf_counter()
        for conn, (p, i, t0) in list(pool.items()):
            if i is not None and now - t0 > timeout:
                p.kill()
                p.join()
                f, k, s = jobs[i]
                results[i] = Result(f, k, s, "?", "?", "hang", f"no outcome after {timeout:g} s")
                del pool[conn]
                start()
                feed(list(pool)[-1])
    for conn, (p, _, _) in pool.items():
        conn.send(None)
        p.join(timeout=5)
    shutil.rmtree(top, ignore_errors=True)
    return [r for r in results if r is not None]


def table(results: list[Result]) -> dict[str, Counter]:
    """Format group -> Counter of outcomes."""
    group_of = {f: g for g, fs in GROUPS.items() for f in fs}
    out: dict[str, Counter] = {}
    for r in results:
        out.setdefault(group_of[r.fixture], Counter())[r.outcome] += 1
    return out
