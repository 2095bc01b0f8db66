"""Speed and memory of the LAMMPS text-dump reader against ASE, OVITO and pandas.

Run:  python benchmarks/bench_io.py [--atoms 1e6] [--contacts 3e6] [--frames 3]
                                    [--precision 6|17] [--mem-gb 4] [--skip ase ovito]

It writes, into a temporary directory that is deleted afterwards, a
multi-frame ``dump custom`` atom file (``id type x y z radius vx vy vz fx fy
fz omegax omegay omegaz``, LAMMPS' default ``%g`` 6-digit format or
``%.17g``) and the matching ``dump local`` contact file (``index c_pp[1]
c_pp[2] c_pl[1] ... c_pl[8]``, with the trailing space LAMMPS writes), as in
``reference_data/lammps``.  On the same files, in one run, it times

* granfabric ``iter_dump`` (raw parse of every frame into a DataFrame),
* granfabric ``iter_frames`` (full Frame: particles, contacts paired by
  timestep, branch vectors by minimum image, validation),
* ASE ``ase.io.read(atoms, format="lammps-dump-text", index=":")``,
* OVITO ``ovito.io.import_file`` + ``compute`` of every frame (atoms, and the
  local dump with an explicit column mapping),
* ``pandas.read_csv(sep=" ")`` of each frame's data block (the block offsets
  are found beforehand and not timed: the practical floor of the C parser),

and prints MB/s (file bytes / wall time, best of ``--repeat``) and the
ratios of granfabric's raw parse to each.  Then, in a fresh subprocess, it
iterates a file of about ``--mem-gb`` GB (the same frame repeated) with
``iter_dump`` and with ``iter_frames`` and reports the peak resident memory
(VmHWM) above the baseline after the imports and the compiled parser's
one-time load (numba's JIT, reported apart), as a multiple of one frame's
text and of one frame's parsed data.

Goals (issue 4): at least as fast as OVITO, 4x ASE, close to pandas' C
parser; peak memory on a multi-GB file bounded by about two frames.

Speed and memory, last measured (python benchmarks/bench_io.py --threads 0 1
[--precision 17 --mem-gb 0]; 2 CPUs shared with another job, load 2-5, so
only ratios from one run mean much):

=================  ===========  ==========  =========  =========  ==========
6 digits           granfabric   1 thread    vs pandas  vs OVITO   vs ASE
=================  ===========  ==========  =========  =========  ==========
atoms              610 MB/s     403 MB/s    2.55x      2.97x      9.45x
contacts           342 MB/s     318 MB/s    2.04x      1.53x
17 digits, atoms   232-311      268-403     1.10-1.42  1.11-1.87  5.3-9.1x
17 d., contacts    216-223      210-236     0.83-1.07  0.99-1.10
=================  ===========  ==========  =========  =========  ==========

iter_frames 164 MB/s (6 digits).  Peak RSS over 9 frames (3.6 GB), above
the baseline after the imports: iter_dump atoms 1.96, contacts 2.09,
iter_frames 2.27 frames' text, plus 55 MB once for the compiled parser
(2.36, 2.29, 2.41 with it).  In memory the compiled parser alone runs at
2x pandas on the 17-digit files too; first-touch page faults of each new
frame array and the shared CPUs take the rest.
"""

from __future__ import annotations

import argparse
import io
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np

ATOM_COLS = "id type x y z radius vx vy vz fx fy fz omegax omegay omegaz".split()
CONTACT_COLS = ["index", "c_pp[1]", "c_pp[2]"] + [f"c_pl[{i}]" for i in range(1, 9)]


# ---------------------------------------------------------------- generation
def _fmt_rows(int_cols, float_cols, ffmt):
    """Text rows 'i i ... f f ...' (fmt % row, as LAMMPS' printf does)."""
    fmt = " ".join(["%d"] * len(int_cols) + [ffmt] * len(float_cols))
    ints = [c.tolist() for c in int_cols]
    flts = [c.tolist() for c in float_cols]
    return fmt, list(zip(*ints, *flts, strict=True))


def atom_block(n, rng, ffmt):
    L = (n * 1.0) ** (1 / 3) * 1.2
    ids = np.arange(1, n + 1)
    typ = rng.integers(1, 3, n)
    x = rng.uniform(0, L, (3, n))
    rad = np.where(typ == 1, 0.5, 0.7)
    v = rng.normal(0, 3e-3, (3, n))
    f = rng.normal(0, 2e-2, (3, n))
    om = rng.normal(0, 1e-2, (3, n))
    fmt, rows = _fmt_rows([ids, typ], [*x, rad, *v, *f, *om], ffmt)
    text = "\n".join([fmt % r for r in rows]) + "\n"
    return text.encode(), L


def contact_block(n_atoms, n, rng, ffmt):
    k = -(-n // n_atoms)  # neighbours per atom, pairs (i, i+1..i+k) are unique
    i = np.repeat(np.arange(n_atoms), k)[:n]
    j = (i + np.tile(np.arange(1, k + 1), n_atoms)[:n]) % n_atoms
    fn = rng.normal(0, 100.0, (3, n))
    ft = rng.normal(0, 20.0, (3, n))
    dist = rng.uniform(0.9, 1.2, n)
    mag = np.sqrt((ft**2).sum(0))
    fmt, rows = _fmt_rows([np.arange(1, n + 1), i + 1, j + 1], [dist, *fn, *ft, mag], ffmt)
    text = " \n".join([fmt % r for r in rows]) + " \n"  # LAMMPS ends dump local rows with a space
    return text.encode()


def header(step, n, L, kind, cols, trailing):
    what = "ATOMS" if kind == "ATOMS" else "ENTRIES"
    b = f"{0.0:.16e} {L:.16e}\n"
    sp = " " if trailing else ""
    return (
        f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF {what}\n{n}\nITEM: BOX BOUNDS pp pp pp\n{b}{b}{b}"
        f"ITEM: {what} {' '.join(cols)}{sp}\n"
    ).encode()


def write_dump(path, block, n, L, kind, cols, frames, trailing=False):
    with open(path, "wb") as fh:
        for k in range(frames):
            fh.write(header(1000 * k, n, L, kind, cols, trailing))
            fh.write(block)
    return os.path.getsize(path)


# ------------------------------------------------------------------- readers
def best(fn, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def gf_iter_dump(path):
    from granfabric.adapters.lammps import iter_dump

    for blk in iter_dump(path):
        _ = blk.data  # the parsed table of the frame


def gf_iter_frames(atoms, contacts):
    from granfabric.adapters.lammps import iter_frames

    for fr in iter_frames(atoms, contacts, dim=3):
        _ = fr.contacts.branch  # the branch vectors (minimum image) of the frame


def ase_read(path):
    import ase.io

    return ase.io.read(path, format="lammps-dump-text", index=":")


def ovito_read(path, columns=None):
    from ovito.io import import_file

    kw = {"input_format": "lammps/dump/local", "columns": columns} if columns else {}
    p = import_file(path, **kw)
    for k in range(p.source.num_frames):
        p.compute(k)


OVITO_LOCAL_COLUMNS = [
    "Index",
    "Particle Identifiers.1",
    "Particle Identifiers.2",
    "dist",
    "fnx",
    "fny",
    "fnz",
    "ftx",
    "fty",
    "ftz",
    "ftmag",
]


def block_offsets(path):
    """(start, end, ncols, trailing) of each frame's data block, found by scanning headers."""
    out = []
    with open(path, "rb") as fh:
        while True:
            line = fh.readline()
            if not line:
                return out
            if line.startswith(b"ITEM: NUMBER OF"):
                n = int(fh.readline())
            elif line.startswith((b"ITEM: ATOMS", b"ITEM: ENTRIES")):
                cols = line.split()[2:]
                start = fh.tell()
                first = fh.readline()
                fh.seek(start)
                size = len(first) * n * 2 + 4096
                buf = fh.read(size)
                end = start + _nth_nl(buf, n)
                out.append((start, end, len(cols), first.endswith(b" \n")))
                fh.seek(end)


def _nth_nl(buf, n):
    idx = np.flatnonzero(np.frombuffer(buf, np.uint8) == 10)
    return int(idx[n - 1]) + 1


def pandas_read(path, offsets):
    import pandas as pd

    with open(path, "rb") as fh:
        for start, end, k, trailing in offsets:
            fh.seek(start)
            raw = fh.read(end - start)
            names = list(range(k + 1 if trailing else k))
            pd.read_csv(io.BytesIO(raw), sep=" ", header=None, names=names, dtype=np.float64, engine="c")


# -------------------------------------------------------------------- memory
def _rss(key):
    """VmRSS / VmHWM of this process in bytes (Linux); ru_maxrss elsewhere.

    ru_maxrss is not used on Linux: it survives fork+exec, so a child
    started by a big parent would report the parent's peak.
    """
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith(key + ":"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * (1 if sys.platform == "darwin" else 1024)


def mem_child(mode, atoms, contacts):
    import pandas  # noqa: F401  (baseline includes the imports)
    from granfabric.adapters._numparse import compile_parser
    from granfabric.adapters.lammps import iter_dump, iter_frames

    base0 = _rss("VmRSS")
    compile_parser()  # the compiled parser's one-time load (numba, LLVM), reported apart
    base = _rss("VmRSS")
    parsed = 0
    frames = 0
    t0 = time.perf_counter()
    if mode == "dump":
        for blk in iter_dump(atoms):
            parsed = max(parsed, int(blk.data.memory_usage(index=False).sum()))
            frames += 1
    else:
        for fr in iter_frames(atoms, contacts, dim=3):
            c = fr.contacts
            parsed = max(parsed, sum(a.nbytes for a in (c.branch, c.normal, c.force, fr.particles.position)))
            frames += 1
    dt = time.perf_counter() - t0
    peak = _rss("VmHWM")
    print(f"{peak - base} {parsed} {frames} {dt} {base - base0}")


def run_mem(mode, atoms, contacts=None):
    env = dict(os.environ)
    out = subprocess.run(
        [sys.executable, __file__, "--mem-child", mode, atoms, contacts or "-"],
        capture_output=True,
        text=True,
        env=env,
        check=True,
    ).stdout.split()
    peak, parsed, frames, dt, jit = int(out[0]), int(out[1]), int(out[2]), float(out[3]), int(out[4])
    return peak, parsed, frames, dt, jit


# ---------------------------------------------------------------------- main
def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--atoms", type=float, default=1e6)
    ap.add_argument("--contacts", type=float, default=3e6)
    ap.add_argument("--frames", type=int, default=3)
    ap.add_argument(
        "--precision",
        type=int,
        choices=(6, 17),
        default=6,
        help="significant digits: 6 (LAMMPS' default %%g) or 17 (dump_modify format float %%.17g)",
    )
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument(
        "--mem-gb", type=float, default=4.0, help="size of the atom+contact files for the memory run (0: skip)"
    )
    ap.add_argument("--skip", nargs="*", default=[], choices=["ase", "ovito", "frames"])
    ap.add_argument(
        "--threads",
        type=int,
        nargs="+",
        default=[0],
        help="granfabric parse threads to time (0: its default, the available CPUs)",
    )
    ap.add_argument("--tmpdir", default=None)
    ap.add_argument("--mem-child", nargs=3, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.mem_child:
        mode, a, c = args.mem_child
        return mem_child(mode, a, None if c == "-" else c)

    na, nc = int(args.atoms), int(args.contacts)
    ffmt = "%g" if args.precision == 6 else "%.17g"
    rng = np.random.default_rng(0)
    tmp = tempfile.mkdtemp(prefix="gf_bench_io_", dir=args.tmpdir)
    try:
        t0 = time.perf_counter()
        ablock, L = atom_block(na, rng, ffmt)
        cblock = contact_block(na, nc, rng, ffmt)
        apath, cpath = os.path.join(tmp, "atoms.dump"), os.path.join(tmp, "contacts.dump")
        asize = write_dump(apath, ablock, na, L, "ATOMS", ATOM_COLS, args.frames)
        csize = write_dump(cpath, cblock, nc, L, "ENTRIES", CONTACT_COLS, args.frames, trailing=True)
        print(
            f"{args.frames} frames of {na:.0e} atoms ({len(ablock) / 1e6:.0f} MB/frame) and {nc:.0e} contacts "
            f"({len(cblock) / 1e6:.0f} MB/frame), {args.precision} significant digits; "
            f"files {asize / 1e6:.0f} + {csize / 1e6:.0f} MB, written in {time.perf_counter() - t0:.0f} s"
        )
        print(f"python {sys.version.split()[0]}, {os.cpu_count()} CPUs; best of {args.repeat}")

        results = {}  # (file, reader) -> MB/s

        def rec(fname, reader, size, fn, repeat=args.repeat):
            try:
                t = best(fn, repeat)
            except Exception as exc:  # a reader that fails here is reported, not hidden
                print(f"  {fname:<8} {reader:<28} FAILED: {type(exc).__name__}: {str(exc)[:200]}")
                return
            results[fname, reader] = size / 1e6 / t
            print(f"  {fname:<8} {reader:<28} {t:8.2f} s {size / 1e6 / t:8.0f} MB/s", flush=True)

        aoff, coff = block_offsets(apath), block_offsets(cpath)
        from granfabric.adapters import lammps

        def gf_name(t):
            return "granfabric iter_dump" + (f" {t} thr" if t else "")

        for fname, path, size, off in (("atoms", apath, asize, aoff), ("contacts", cpath, csize, coff)):
            rec(fname, "pandas read_csv(sep=' ')", size, lambda path=path, off=off: pandas_read(path, off))
            for t in args.threads:
                lammps.PARSE_THREADS = t or None
                rec(fname, gf_name(t), size, lambda path=path: gf_iter_dump(path))
            lammps.PARSE_THREADS = None
        if "frames" not in args.skip:
            rec("both", "granfabric iter_frames", asize + csize, lambda: gf_iter_frames(apath, cpath))
        if "ase" not in args.skip:
            try:
                import ase  # noqa: F401
            except ImportError as exc:
                print(f"  ASE skipped: cannot import ase ({exc})")
            else:
                rec("atoms", "ASE lammps-dump-text", asize, lambda: ase_read(apath), repeat=1)
        if "ovito" not in args.skip:
            try:
                import ovito.io  # noqa: F401
            except Exception as exc:
                print(f"  OVITO skipped: cannot import ovito ({type(exc).__name__}: {exc})")
            else:
                rec("atoms", "OVITO import_file", asize, lambda: ovito_read(apath))
                rec("contacts", "OVITO import_file (local)", csize, lambda: ovito_read(cpath, OVITO_LOCAL_COLUMNS))

        print("ratios (granfabric iter_dump speed / other):")
        for fname in ("atoms", "contacts"):
            for t in args.threads:
                gf = results.get((fname, gf_name(t)))
                if gf is None:
                    continue
                for (f, r), v in results.items():
                    if f == fname and not r.startswith("granfabric iter_dump"):
                        print(f"  {fname:<8} {gf_name(t):<26} vs {r:<28} {gf / v:6.2f}x")

        if args.mem_gb > 0:
            per_frame = len(ablock) + len(cblock) + 2 * len(header(0, nc, L, "ENTRIES", CONTACT_COLS, True))
            nf = max(2, int(args.mem_gb * 1e9 // per_frame))
            os.remove(apath)
            os.remove(cpath)
            asize = write_dump(apath, ablock, na, L, "ATOMS", ATOM_COLS, nf)
            csize = write_dump(cpath, cblock, nc, L, "ENTRIES", CONTACT_COLS, nf, trailing=True)
            print(
                f"memory: {nf} frames, atom file {asize / 1e9:.2f} GB, contact file {csize / 1e9:.2f} GB "
                "(peak RSS, VmHWM, above the baseline after the imports and the parser's one-time load)"
            )
            for mode, what, frame_text in (
                ("dump", "iter_dump(atoms)", len(ablock)),
                ("dump-c", "iter_dump(contacts)", len(cblock)),
                ("frames", "iter_frames(atoms, contacts)", len(ablock) + len(cblock)),
            ):
                if mode == "dump-c":
                    peak, parsed, frames, dt, jit = run_mem("dump", cpath)
                    total = csize
                elif mode == "dump":
                    peak, parsed, frames, dt, jit = run_mem("dump", apath)
                    total = asize
                else:
                    peak, parsed, frames, dt, jit = run_mem("frames", apath, cpath)
                    total = asize + csize
                print(
                    f"  {what:<30} {frames} frames, {total / 1e9:.2f} GB in {dt:.1f} s ({total / 1e6 / dt:.0f} MB/s): "
                    f"peak {peak / 1e6:.0f} MB = {peak / frame_text:.2f} x one frame's text "
                    f"({frame_text / 1e6:.0f} MB), {peak / max(parsed, 1):.2f} x its parsed arrays ({parsed / 1e6:.0f} MB); "
                    f"+ {jit / 1e6:.0f} MB once for the compiled parser = {(peak + jit) / frame_text:.2f} x text",
                    flush=True,
                )
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
