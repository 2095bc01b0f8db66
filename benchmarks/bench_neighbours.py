"""Speed of the geometric contact search against ASE's neighbour list (run by hand; never a timed test).

    python benchmarks/bench_neighbours.py [--particles 1e5 1e6] [--dim 3] [--repeat 2]

Random polydisperse spheres (radii uniform in [0.5, 1]) at a packing
fraction of about 0.5 in a triclinic periodic cell (tilts 0.2 and 0.1 of
the edge), so the contacts are those of a dense random gas; the same pairs
are found by :func:`granfabric.contacts.from_particles` (a cKDTree with
ghost images across the periodic faces) and by ASE's
``ase.neighborlist.neighbor_list("ijS", atoms, cutoff=radius)`` (per-atom
cutoffs: a pair is listed when its distance is below the sum of the radii),
and the two pair sets are checked equal.  Prints the best time of
``--repeat`` runs of each and their ratio.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from granfabric.contacts import Cell, Particles, from_particles


def _packing(n: int, dim: int, rng):
    r = rng.uniform(0.5, 1.0, n)
    vol = np.sum(4 / 3 * np.pi * r**3) if dim == 3 else np.sum(np.pi * r**2)
    L = (vol / 0.5) ** (1 / dim)
    H = np.eye(dim) * L
    H[1, 0] = 0.2 * L
    if dim == 3:
        H[2, 0] = 0.1 * L
    x = rng.uniform(0, 1, (n, dim)) @ H
    return Particles(np.arange(n), x, radius=r), Cell(H)


def _best(fn, repeat):
    t = []
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        t.append(time.perf_counter() - t0)
    return min(t), out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--particles", type=float, nargs="+", default=[1e5, 1e6])
    ap.add_argument("--dim", type=int, default=3)
    ap.add_argument("--repeat", type=int, default=2)
    args = ap.parse_args()
    try:
        import ase
        from ase.neighborlist import neighbor_list
    except ImportError:  # pragma: no cover
        ase = None
    rng = np.random.default_rng(0)
    for n in (int(x) for x in args.particles):
        p, cell = _packing(n, args.dim, rng)
        t_ours, cs = _best(lambda p=p, cell=cell: from_particles(p, cell=cell), args.repeat)
        line = f"{n:.0e} particles, {args.dim}D: {len(cs)} contacts; from_particles {t_ours:.2f} s"
        if ase is not None:
            atoms = ase.Atoms(
                numbers=np.zeros(n, int),
                positions=np.column_stack([p.position, np.zeros((n, 3 - args.dim))]) if args.dim == 2 else p.position,
            )
            m = np.eye(3)
            m[: args.dim, : args.dim] = cell.matrix
            atoms.set_cell(m)
            atoms.set_pbc([True] * args.dim + [False] * (3 - args.dim))
            t_ase, (i, j, _s) = _best(
                lambda atoms=atoms, p=p: neighbor_list("ijS", atoms, cutoff=p.radius), args.repeat
            )
            ase_pairs = {(int(a), int(b)) for a, b in zip(i, j, strict=True) if a < b}
            ours = {(int(a), int(b)) for a, b in zip(cs.id1, cs.id2, strict=True)}
            line += f", ASE neighbor_list {t_ase:.2f} s, ratio ASE/ours {t_ase / t_ours:.1f}x, same pairs: {ase_pairs == ours}"
        print(line, flush=True)


if __name__ == "__main__":
    main()
