"""Speed and memory of the core analysis on synthetic contact sets.

Run:  python benchmarks/bench_core.py [--sizes 1e6 1e7] [--repeat 3]

For each size and dimension it prints the time of one plain numpy pass
over the input arrays (``l.sum(); n.sum(); f.sum()``, the practical floor),
of the Love-Weber stress, of the full analysis (stress, split, invariants,
fabric and all anisotropies, laws: ``granfabric.analysis.analyze`` on a
fresh contact set, so no cached per-contact quantity is reused), and of the
validating construction, as contacts per second and as ratios to the plain
pass.  Peak memory of the full analysis (tracemalloc, which sees numpy's
allocations) is given as a multiple of the input arrays' size.

Goals (issue 2): stress within 1.5x of the plain pass, full analysis within
6x, peak memory under 3x the input arrays.
"""

from __future__ import annotations

import argparse
import time
import tracemalloc

import numpy as np

from granfabric import ContactSet
from granfabric.analysis import analyze
from granfabric.stress import love_weber_stress


def make_arrays(n: int, dim: int, rng):
    nrm = rng.standard_normal((n, dim))
    nrm /= np.linalg.norm(nrm, axis=1)[:, None]
    l = nrm * rng.uniform(0.8, 1.2, n)[:, None]
    f = nrm * rng.exponential(1.0, n)[:, None] + 0.1 * rng.standard_normal((n, dim))
    ids = np.arange(n, dtype=np.int64)
    return ids, l, nrm, f


def best(fn, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def bench_one(n: int, dim: int, rng, repeat: int) -> str:
    """One table row: the timings and peak memory of one size and dimension."""
    ids, l, nrm, f = make_arrays(n, dim, rng)
    build = lambda: ContactSet(ids, ids + 1, l, nrm, f, volume=1.0, copy=False)  # noqa: E731
    cs = build()
    t_plain = best(lambda: (l.sum(), nrm.sum(), f.sum()), repeat)
    t_stress = best(lambda: love_weber_stress(cs), repeat)
    fresh_sets = iter([build() for _ in range(repeat)])
    t_full = best(lambda: analyze(next(fresh_sets)), repeat)
    t_build = best(build, repeat)
    input_bytes = l.nbytes + nrm.nbytes + f.nbytes + 2 * ids.nbytes
    fresh = build()
    tracemalloc.start()
    analyze(fresh)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    rate = lambda t: f"{n / t / 1e6:7.1f} M/s"  # noqa: E731
    return (
        f"{n:9.0e} {dim:2d} {t_plain * 1e3:8.1f} ms "
        f"{rate(t_stress)} {t_stress / t_plain:5.2f}x "
        f"{rate(t_full)} {t_full / t_plain:5.2f}x "
        f"{rate(t_build)} {t_build / t_plain:5.2f}x "
        f"{peak / input_bytes:7.2f}x"
    )


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", type=float, nargs="+", default=[1e6, 1e7])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    rng = np.random.default_rng(0)
    print(
        f"{'N':>9} {'d':>2} {'plain pass':>11} {'stress':>17} {'full analysis':>19} {'construct':>17} {'peak mem':>9}"
    )
    for size in args.sizes:
        n = int(size)
        for dim in (2, 3):
            # the arrays and contact sets of one row are freed when bench_one returns
            print(bench_one(n, dim, rng, args.repeat), flush=True)


if __name__ == "__main__":
    main()
