"""Mutation fuzzing of the readers: the outcome table over many cases per format.

Method: each case ``(fixture, kind, seed)`` takes real committed fixtures
(``reference_data/``), applies one seeded mutation of ``kind`` to one of
their files (lines deleted, duplicated, swapped or cut; bytes flipped;
numbers replaced by text, NaN, inf, 1e400, empty, ...; header counts, box
bounds and periodic flags changed; columns added or removed; CRLF; the file
or its gzip stream cut or corrupted), reads the result with
``granfabric.read`` / ``iter_frames`` in a worker process (timeout, memory
limit, stdout/stderr captured) and compares it with an independent strict
parse (``tests/fuzzing/oracle.py``).  The outcome classes are those of
``tests/fuzzing/runner.py``: documented error, right answer, legitimate
change, error without file, frames lost, undocumented exception, silent wrong
answer, hang.  The cases of a format cycle over its fixtures and the mutation
kinds, the seed counting up, so any case is reproduced by its triple::

    python benchmarks/fuzz_readers.py --cases 10000          # the long run (per format)
    python benchmarks/fuzz_readers.py --case lammps-biax2d header_count 3   # one case, in-process

Options: ``--cases N`` per format, ``--formats`` (default all),
``--workers`` (default 2), ``--timeout`` seconds per case (default 20),
``--memory-mb`` address-space limit of a worker (default 3072),
``--compiled`` (every dump block through the compiled row parser, which the
small fixtures do not reach otherwise), ``--examples K`` examples of each bad class per format and kind (default 2), ``--seed0``,
``--output FILE`` (the whole output also to a file, its command line first: the committed runs under
``reference_data/fuzz/`` make the README's table, ``benchmarks/update_readme_fuzz.py``).
"""

from __future__ import annotations

import argparse
import os
import re
import sys
import tempfile
import time
from collections import Counter

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests"))

from fuzzing import runner


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cases", type=int, default=1000, help="cases per format")
    ap.add_argument("--formats", nargs="*", default=list(runner.GROUPS), choices=list(runner.GROUPS))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--timeout", type=float, default=20.0)
    ap.add_argument("--memory-mb", type=int, default=3072)
    ap.add_argument("--examples", type=int, default=2)
    ap.add_argument("--seed0", type=int, default=0)
    ap.add_argument("--compiled", action="store_true", help="every dump block through the compiled row parser")
    ap.add_argument("--case", nargs=3, metavar=("FIXTURE", "KIND", "SEED"), help="run one case in-process and show it")
    ap.add_argument("--output", help="also write the whole output to this file (reference_data/fuzz/ for the README)")
    args = ap.parse_args(argv)
    out: list[str] = []
    if args.output:
        shown = " ".join(a for a in (argv if argv is not None else sys.argv[1:]) if a != args.output)
        out.append("$ python benchmarks/fuzz_readers.py " + shown.replace("--output", "").strip())

    def emit(line: str = "") -> None:
        print(line)
        out.append(line)

    if args.case:
        import resource

        resource.setrlimit(resource.RLIMIT_AS, (args.memory_mb << 20, args.memory_mb << 20))
        fx, kind, seed = args.case[0], args.case[1], int(args.case[2])
        c = runner.build(fx, kind, seed)
        print(f"mutated file: {c.role}, {c.note}")
        r = runner.run_case(fx, kind, seed, tempfile.mkdtemp(prefix="gf-fuzz-"))
        print(f"{r.outcome}: {r.detail}")
        return 0

    jobs = [j for g in args.formats for j in runner.jobs(g, args.cases, args.seed0)]
    t0 = time.perf_counter()
    results = runner.run(
        jobs, workers=args.workers, timeout=args.timeout, memory_mb=args.memory_mb, compiled=args.compiled
    )
    dt = time.perf_counter() - t0
    load = os.getloadavg()
    emit(
        f"{len(results)} cases in {dt:.0f} s ({len(results) / dt:.1f} cases/s, {args.workers} workers, "
        f"load {load[0]:.1f} {load[1]:.1f} {load[2]:.1f})"
    )
    emit()
    tab = runner.table(results)
    cols = runner.OUTCOMES
    emit("| format | cases | " + " | ".join(cols) + " | printed |")
    emit("|---|---|" + "---|" * len(cols) + "---|")
    group_of = {f: g for g, fs in runner.GROUPS.items() for f in fs}
    for g in args.formats:
        c = tab.get(g, Counter())
        printed = sum(r.printed for r in results if group_of[r.fixture] == g)
        emit(f"| {g} | {sum(c.values())} | " + " | ".join(str(c.get(k, 0)) for k in cols) + f" | {printed} |")
    emit("\nbad outcomes by mutation kind:")
    by = Counter((group_of[r.fixture], r.kind, r.outcome) for r in results if r.outcome in runner.BAD)
    for (g, k, o), n in sorted(by.items()):
        emit(f"  {g:14s} {k:15s} {o:24s} {n}")
    printed = [r for r in results if r.printed]
    if printed:
        emit(f"\ncases where the reader printed ({len(printed)}):")
        for r in printed[: args.examples * 5]:
            emit(f"  --case {r.fixture} {r.kind} {r.seed}: {r.role}: {r.note} -> {r.outcome}")
    for o in runner.BAD:
        ex = [r for r in results if r.outcome == o]
        if not ex:
            continue
        emit(f"\nfirst examples of {o!r} ({len(ex)}), at most {args.examples} per format and kind:")
        seen: Counter = Counter()
        for r in ex:
            key = (group_of[r.fixture], r.kind)
            if seen[key] < args.examples:
                seen[key] += 1
                detail = re.sub(r"\S*gf-fuzz-[^/\s]*/[^/\s]*/", "", r.detail)  # the workers' temporary folders
                emit(f"  --case {r.fixture} {r.kind} {r.seed}: {r.role}: {r.note} -> {detail[:220]}")
    if args.output:
        with open(args.output, "w", encoding="utf-8") as fh:
            fh.write("\n".join(out) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
