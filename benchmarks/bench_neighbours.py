"""Speed of the geometric contact search at up to 10^6 particles, against two other searches (run by hand).

    python benchmarks/bench_neighbours.py [--particles 1e4 1e5 1e6] [--dim 3] [--repeat 1] [--ase-max 1e5] \
        [--output reference_data/neighbours/bench_neighbours.json]
    python benchmarks/bench_neighbours.py --readme reference_data/neighbours/bench_neighbours.json

Random polydisperse spheres (radii uniform in [0.5, 1]) at a packing
fraction of about 0.5 in a triclinic periodic cell (tilts 0.2 and 0.1 of
the edge), so the contacts are those of a dense random gas.  In one process,
one after the other, the touching pairs are found by

* :func:`granfabric.contacts.from_particles` (a cKDTree with ghost images of
  the particles near the periodic faces only);
* a brute periodic search: a cKDTree over every one of the ``3^d`` images of
  the wrapped cell, queried from the cell (``sparse_distance_matrix``), the
  simplest correct search and an independent check at every size;
* ASE's ``ase.neighborlist.neighbor_list("ij", atoms, cutoff=radius)``
  (per-atom cutoffs: a pair is listed when its distance is below the sum of
  the radii; ASE's own cell-list search), up to ``--ase-max`` particles, to
  keep the run short (30 s of CPU at 10^5 particles, about 10x that at 10^6).

The pair sets are compared as sorted integer keys (no Python loop over
pairs).  Prints and records the best CPU time (``time.process_time``: the
searches are single-threaded, and the wall time of a niced run on a shared
machine measures the other jobs) of ``--repeat`` runs of each, their ratios
and the machine load.

The stated limit (:data:`LIMIT`): at 10^6 particles in 3D, ``from_particles``
is not slower than the all-images cKDTree in the same run (ratio at least 1)
and finds the same pairs.  CPU times depend on the machine; the ratio of two
searches in one process less so.

``--readme FILE`` rewrites the README's section between
``<!-- neighbours:begin ... -->`` and ``<!-- neighbours:end -->`` from the
recorded JSON (tests/test_readme_neighbours.py checks that they agree).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

from granfabric.contacts import Cell, Particles, from_particles

ROOT = Path(__file__).resolve().parent.parent

#: The limit the 10^6-particle run is judged by (module docstring).
LIMIT = {"particles": 1_000_000, "dim": 3, "min_ratio_brute_over_ours": 1.0, "same_pairs": True}

BEGIN = "<!-- neighbours:begin"
END = "<!-- neighbours:end -->"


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
    """The smallest CPU time (``time.process_time``) of ``repeat`` calls, and the last result.

    CPU time, not wall time: the searches are single-threaded, and on a shared
    machine the wall time of a niced run measures the other jobs.
    """
    t = []
    out = None
    for _ in range(repeat):
        out = None  # the previous result is freed before the next run
        t0 = time.process_time()
        out = fn()
        t.append(time.process_time() - t0)
    return min(t), out


def _keys(a, b, n):
    """Sorted unique integer keys of unordered pairs."""
    lo, hi = np.minimum(a, b).astype(np.int64), np.maximum(a, b).astype(np.int64)
    return np.unique(lo * n + hi)


def _brute(p: Particles, cell: Cell):
    """The touching pairs by a cKDTree over every one of the 3^d periodic images (no ghost selection)."""
    from scipy.spatial import cKDTree

    n, d = len(p), p.dim
    H = cell.matrix
    frac = np.mod(p.position @ np.linalg.inv(H), 1.0)
    x = frac @ H
    shifts = np.array(list(np.ndindex(*(3,) * d))) - 1
    images = (x[None, :, :] + (shifts @ H)[:, None, :]).reshape(-1, d)
    cut = 2 * float(p.radius.max())
    m = cKDTree(x).sparse_distance_matrix(cKDTree(images), cut, output_type="ndarray")
    i, j, dist = m["i"], m["j"] % n, m["v"]
    keep = (i < j) & (dist <= p.radius[i] + p.radius[j])
    return _keys(i[keep], j[keep], n)


def run(particles, dim: int, repeat: int, ase_max: int) -> dict:
    """Time the searches at each size; the recorded result (a JSON-able dict)."""
    import ase
    import scipy
    from ase.neighborlist import neighbor_list

    rng = np.random.default_rng(0)
    rows = []
    load_start = os.getloadavg()
    for n in particles:
        p, cell = _packing(n, dim, rng)
        t_ours, cs = _best(lambda p=p, cell=cell: from_particles(p, cell=cell), repeat)
        ours = _keys(cs.id1, cs.id2, n)
        n_contacts = len(cs)
        del cs
        t_brute, brute = _best(lambda p=p, cell=cell: _brute(p, cell), repeat)
        row = {
            "particles": n,
            "dim": dim,
            "contacts": n_contacts,
            "seconds_from_particles": round(t_ours, 3),
            "seconds_brute_all_images": round(t_brute, 3),
            "ratio_brute_over_ours": round(t_brute / t_ours, 2),
            "same_pairs_brute": bool(np.array_equal(ours, brute)),
            "seconds_ase_neighbor_list": None,
            "ratio_ase_over_ours": None,
            "same_pairs_ase": None,
        }
        del brute
        if n > ase_max:
            row["load_after"] = round(os.getloadavg()[0], 1)
            rows.append(row)
            print(json.dumps(row), flush=True)
            continue
        atoms = ase.Atoms(
            numbers=np.zeros(n, int),
            positions=np.column_stack([p.position, np.zeros((n, 3 - dim))]) if dim == 2 else p.position,
        )
        m = np.eye(3)
        m[:dim, :dim] = cell.matrix
        atoms.set_cell(m)
        atoms.set_pbc([True] * dim + [False] * (3 - dim))
        t_ase, (i, j) = _best(lambda atoms=atoms, p=p: neighbor_list("ij", atoms, cutoff=p.radius), repeat)
        theirs = _keys(i[i < j], j[i < j], n)
        del i, j
        row.update(
            seconds_ase_neighbor_list=round(t_ase, 3),
            ratio_ase_over_ours=round(t_ase / t_ours, 2),
            same_pairs_ase=bool(np.array_equal(ours, theirs)),
            load_after=round(os.getloadavg()[0], 1),
        )
        rows.append(row)
        print(json.dumps(row), flush=True)
    top = next((r for r in rows if r["particles"] == LIMIT["particles"] and r["dim"] == LIMIT["dim"]), None)
    verdict = None
    if top is not None:
        verdict = bool(top["ratio_brute_over_ours"] >= LIMIT["min_ratio_brute_over_ours"] and top["same_pairs_brute"])
    return {
        "script": "benchmarks/bench_neighbours.py",
        "repeat": repeat,
        "ase_max": ase_max,
        "load_start": [round(v, 1) for v in load_start],
        "cpus": os.cpu_count(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "ase": ase.__version__,
        "limit": LIMIT,
        "limit_met": verdict,
        "rows": rows,
    }


def render(result: dict, source: str) -> str:
    """The README section (markers included) of a recorded result."""
    lines = [
        f"{BEGIN} - generated from {source} by benchmarks/bench_neighbours.py --readme; do not edit -->",
        "",
        "| particles | dim | contacts | `from_particles` (CPU s) | cKDTree, all images (CPU s) | ratio | "
        "ASE `neighbor_list` (CPU s) | ratio | same pairs |",
        "|---:|---:|---:|---:|---:|---:|---:|---:|---|",
    ]

    def yes(v):
        return "-" if v is None else ("yes" if v else "NO")

    for r in result["rows"]:
        ase_t = "not run" if r["seconds_ase_neighbor_list"] is None else f"{r['seconds_ase_neighbor_list']:.2f}"
        ase_r = "-" if r["ratio_ase_over_ours"] is None else f"{r['ratio_ase_over_ours']:.1f}"
        lines.append(
            f"| {r['particles']:,} | {r['dim']} | {r['contacts']:,} | {r['seconds_from_particles']:.2f} | "
            f"{r['seconds_brute_all_images']:.2f} | {r['ratio_brute_over_ours']:.1f} | {ase_t} | {ase_r} | "
            f"{yes(r['same_pairs_brute'])} / {yes(r['same_pairs_ase'])} |"
        )
    lim = result["limit"]
    met = {True: "met", False: "NOT met", None: "not run"}[result["limit_met"]]
    loads = [r["load_after"] for r in result["rows"]]
    lines += [
        "",
        f"CPU time (`time.process_time`), best of {result['repeat']} run(s) each, one process, {result['cpus']} cores, load "
        f"{result['load_start'][0]} at the start and {min(loads)}-{max(loads)} after each size (other jobs "
        f"shared the machine); numpy {result['numpy']}, scipy {result['scipy']}, ASE {result['ase']}. "
        "Ratios are the other search's time over `from_particles`'; same pairs: against the all-images "
        f"cKDTree / against ASE. ASE ran up to {result['ase_max']:,} particles only, to keep the run short "
        f"{_ase_extrapolation(result)}. "
        f"Limit: at {lim['particles']:,} particles in {lim['dim']}D, `from_particles` at least "
        f"{lim['min_ratio_brute_over_ours']:g}x as fast as the all-images cKDTree in the same run, with the "
        f"same pairs: **{met}**.",
        "",
        END,
    ]
    return "\n".join(lines)


def _ase_extrapolation(result: dict) -> str:
    """ASE's time at the largest size, extrapolated linearly from the largest size it ran at (text)."""
    ran = [r for r in result["rows"] if r["seconds_ase_neighbor_list"] is not None]
    top = max(result["rows"], key=lambda r: r["particles"])
    if not ran or top in ran:
        return ""
    last = max(ran, key=lambda r: r["particles"])
    t = last["seconds_ase_neighbor_list"] * top["particles"] / last["particles"]
    return (
        f"(linear in the particles from there, about {t:.0f} s at {top['particles']:,}, "
        f"{t / top['seconds_from_particles']:.0f}x `from_particles`: an extrapolation, not a measurement)"
    )


def update_readme(readme: Path, result_path: Path) -> bool:
    """Rewrite the section of ``readme`` from ``result_path``; True when it changed."""
    text = readme.read_text()
    result = json.loads(result_path.read_text())
    start, stop = text.index(BEGIN), text.index(END) + len(END)
    new = text[:start] + render(result, result_path.relative_to(ROOT).as_posix()) + text[stop:]
    if new != text:
        readme.write_text(new)
    return new != text


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--particles", type=float, nargs="+", default=[1e4, 1e5, 1e6])
    ap.add_argument("--dim", type=int, default=3)
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--ase-max", type=float, default=1e5, help="largest size ASE is run at")
    ap.add_argument("--output", type=Path, help="write the result as JSON here")
    ap.add_argument("--readme", type=Path, metavar="JSON", help="update README.md from a recorded result and stop")
    args = ap.parse_args()
    if args.readme is not None:
        changed = update_readme(ROOT / "README.md", args.readme.resolve())
        print(f"README.md {'updated' if changed else 'already up to date'} from {args.readme}")
        return 0
    result = run([int(x) for x in args.particles], args.dim, args.repeat, int(args.ase_max))
    if args.output is not None:
        args.output.parent.mkdir(parents=True, exist_ok=True)
        args.output.write_text(json.dumps(result, indent=2) + "\n")
    print("limit met:", result["limit_met"])
    return 0


if __name__ == "__main__":
    sys.exit(main())
