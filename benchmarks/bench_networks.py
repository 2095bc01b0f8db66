"""Speed of the force-network analyses (run by hand; never a timed test).

    python benchmarks/bench_networks.py [--contacts 10000000] [--particles 1000000] [--dim 2]

Prints contacts per second of the xi-curve (one pass over the contacts for
the whole grid) and its ratio to one ``numpy.sort`` of the same normal
forces, the practical floor of any threshold analysis (goal: within 4x);
the iterative rattler removal on a random contact graph of ``--particles``
particles; and a series of ``--frames`` frames.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from granfabric.contacts import ContactSet, Frame
from granfabric.networks import coordination, remove_rattlers, xi_curve


def _contacts(n: int, dim: int, rng) -> ContactSet:
    nrm = rng.standard_normal((n, dim))
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    fn = rng.exponential(1.0, n)
    ft = 0.2 * rng.standard_normal((n, dim))
    ft -= np.einsum("ij,ij->i", ft, nrm)[:, None] * nrm
    force = fn[:, None] * nrm + ft
    p = max(n // 2, 2)  # random contact graph with z = 4
    id1 = rng.integers(0, p, n)
    id2 = (id1 + rng.integers(1, p, n)) % p
    return ContactSet(id1, id2, nrm, nrm, force, volume=1.0, copy=False)


def best(fn, repeat):
    t = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        t.append(time.perf_counter() - t0)
    return min(t)


def bench_xi(n: int, dim: int, grid: int, repeat: int) -> None:
    rng = np.random.default_rng(0)
    c = _contacts(n, dim, rng)
    fn = np.array(c.f_n)
    _ = c.f_n  # cached property, as any analysis would have it
    t_sort = best(lambda: np.sort(fn), repeat)
    t_xi = best(lambda: xi_curve(c, num=grid), repeat)
    print(f"xi-curve  {dim}D  N = {n:.2e}  grid = {grid}")
    print(f"  numpy.sort of f_n : {t_sort:8.3f} s   ({n / t_sort:.3e} contacts/s)")
    print(f"  xi_curve          : {t_xi:8.3f} s   ({n / t_xi:.3e} contacts/s)")
    print(f"  ratio xi_curve / sort = {t_xi / t_sort:.2f}  (goal <= 4)")


def bench_rattlers(p: int, z: float, repeat: int) -> None:
    rng = np.random.default_rng(1)
    m = int(z * p / 2)
    i1 = rng.integers(0, p, m)
    i2 = (i1 + rng.integers(1, p, m)) % p
    t = best(lambda: remove_rattlers(i1, i2, p, 2), repeat)
    alive, _, it = remove_rattlers(i1, i2, p, 2)
    print(f"rattler removal  P = {p:.2e}  contacts = {m:.2e}  (random graph, z = {z})")
    print(
        f"  remove_rattlers   : {t:8.3f} s   ({m / t:.3e} contacts/s), {it} rounds, "
        f"rattler fraction {1 - alive.mean():.3f}"
    )
    n = np.tile([1.0, 0.0], (m, 1))
    c = ContactSet(i1, i2, n, n, normal_force=np.ones(m), check_orientation=False, copy=False)
    t = best(lambda: coordination(c), repeat)
    print(f"  coordination()    : {t:8.3f} s   ({m / t:.3e} contacts/s)")


def bench_series(frames: int, n: int) -> None:
    import resource

    from granfabric.series import analyze_series

    rng = np.random.default_rng(2)
    base = _contacts(n, 2, rng)

    def gen():
        for k in range(frames):
            yield Frame(base, step=k)

    t0 = time.perf_counter()
    analyze_series(gen(), progress=False, total=frames)
    t = time.perf_counter() - t0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # Linux: KiB
    print(
        f"series  {frames} frames x {n} contacts: {t:.2f} s ({frames * n / t:.3e} contacts/s), "
        f"peak RSS of the whole benchmark {peak:.0f} MiB"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--contacts", type=int, default=10_000_000)
    ap.add_argument("--particles", type=int, default=1_000_000)
    ap.add_argument("--dim", type=int, default=2, choices=(2, 3))
    ap.add_argument("--grid", type=int, default=201)
    ap.add_argument("--frames", type=int, default=1000)
    ap.add_argument("--frame-contacts", type=int, default=10_000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--skip-series", action="store_true")
    a = ap.parse_args()
    bench_xi(a.contacts, a.dim, a.grid, a.repeat)
    bench_rattlers(a.particles, 4.0, a.repeat)
    if not a.skip_series:
        bench_series(a.frames, a.frame_contacts)


if __name__ == "__main__":
    main()
