"""Cost of the polygon solver against the disk solver at equal N (issue 13).

Run:  python benchmarks/bench_polygons.py [--n 1000] [--steps 200] [--sweeps 100] [--repeat 7] [--out FILE.json]

Two samples of ``n`` particles, disks and regular pentagons inscribed in
the same size distribution (the seed's three sizes, ``distribution="seed3"``),
are compacted by :func:`granfabric.nscd.compact` (dense route, ``mu_s`` 0.4,
seed 0), then each is sheared by :func:`granfabric.nscd.biaxial` for
``--steps`` steps at I = 1e-3.  Measured on each, in one process:

* the whole step of the biaxial test: CPU time (``time.process_time``,
  the process's own: the machine is shared) and wall time per step over the
  ``--steps`` steps, with the mean Gauss-Seidel sweeps and candidate
  contacts (points for the pentagons) per step;
* the detection at the configuration reached (disks: ``candidate_contacts``
  + ``contact_geometry``; pentagons: broad and narrow phase,
  :func:`granfabric.nscd.polygons.polygon_candidates`), the best of
  ``--repeat`` in CPU time, alternated;
* the Gauss-Seidel kernels at a fixed number of sweeps (``tol`` so small
  that neither stops) on that configuration's contacts, per sweep and per
  contact-sweep.

Prints the times and the ratios (pentagons / disks) and the machine load
(``os.getloadavg``); ``--out`` writes them as JSON.  The per-step ratio
mixes two things: the cost of a sweep over one contact point (kernel) and
how many points and sweeps the physics asks for (a pentagon packing has
more contact points than a disk packing of the same N, and its steps may
need more sweeps); both are reported.
"""

from __future__ import annotations

import argparse
import inspect
import json
import os
import time

import numpy as np


def best_pair(fa, fb, repeat):
    """Best CPU times (``time.process_time``) of ``fa`` and ``fb``, run alternately ``repeat`` times each."""
    ta, tb = [], []
    for _ in range(repeat):
        for fn, out in ((fa, ta), (fb, tb)):
            t = time.process_time()
            fn()
            out.append(time.process_time() - t)
    return min(ta), min(tb)


def _disk_problem(sim):
    from granfabric.nscd.delassus import diagonal_blocks
    from granfabric.nscd.laws import contact_friction, signorini_offset
    from granfabric.nscd.walls import wall_arrays

    pt, nm, vw, imw = wall_arrays(sim.walls, 2)
    cand = sim._candidates(sim.x, pt, nm)
    wnn, wtt = diagonal_blocks(cand.c1, cand.c2, cand.r1, cand.r2, sim.im, sim.ii, imw)
    mu = contact_friction(cand.c2, sim.mu, np.array([wl.mu for wl in sim.walls]))
    goff = signorini_offset(cand.gap, sim.dt, "IQS")
    return cand, (pt, nm, vw, imw), (wnn, wtt, mu, goff)


def _polygon_problem(sim):
    from granfabric.nscd.laws import contact_friction, signorini_offset
    from granfabric.nscd.polygons import delassus_blocks
    from granfabric.nscd.walls import wall_arrays

    pt, nm, vw, imw = wall_arrays(sim.walls, 2)
    cand = sim.detect(sim.x, sim.angle, pt)
    a1 = cand.point - sim.x[cand.c1]
    a2 = np.where((cand.c2 >= 0)[:, None], cand.point - sim.x[np.maximum(cand.c2, 0)], 0.0)
    wnn, wnt, wtt = delassus_blocks(cand.c1, cand.c2, cand.normal, a1, a2, sim.im, sim.ii, imw)
    mu = contact_friction(cand.c2, sim.mu, np.array([wl.mu for wl in sim.walls]))
    goff = signorini_offset(cand.gap, sim.dt, "IQS")
    return cand, (pt, nm, vw, imw), (a1, a2, wnn, wnt, wtt, mu, goff)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1000)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--sweeps", type=int, default=100)
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--out")
    args = ap.parse_args(argv)

    from granfabric.nscd import _kernels as K
    from granfabric.nscd import _polygon_kernels as PK
    from granfabric.nscd import biaxial, compact
    from granfabric.nscd.walls import wall_arrays

    out = {"n": args.n, "steps": args.steps, "sweeps": args.sweeps, "load_start": os.getloadavg()[0]}
    preps = {}
    for shape in ("disk", "pentagon"):
        t, c = time.perf_counter(), time.process_time()
        prep = compact(args.n, 2, shape=shape, distribution="seed3", mu_s=0.4, rng=np.random.default_rng(0),
                       on_nonconvergence="ignore")  # fmt: skip
        out[f"{shape}_compaction_s"] = time.perf_counter() - t
        out[f"{shape}_compaction_cpu_s"] = time.process_time() - c
        out[f"{shape}_compaction_steps"] = prep.steps
        out[f"{shape}_solid_fraction"] = prep.solid_fraction
        out[f"{shape}_z0"] = prep.coordination
        sim = prep.sim
        h0 = len(sim.history)
        t, c = time.perf_counter(), time.process_time()
        for _ in biaxial(prep, max_steps=args.steps, every=args.steps, inertial=1e-3, on_nonconvergence="ignore"):
            pass
        dt, dc = time.perf_counter() - t, time.process_time() - c
        hist = sim.history[h0:]
        out[f"{shape}_step_wall_s"] = dt / len(hist)
        out[f"{shape}_step_s"] = dc / len(hist)
        out[f"{shape}_mean_sweeps"] = float(np.mean([s.iterations for s in hist]))
        out[f"{shape}_mean_candidates"] = float(np.mean([s.n_candidates for s in hist]))
        out[f"{shape}_capped_share"] = float(np.mean([s.capped for s in hist]))
        preps[shape] = prep
        print(
            f"{shape}: compaction {out[f'{shape}_compaction_s']:.0f} s ({prep.steps} steps, phi "
            f"{prep.solid_fraction:.3f}, z0 {prep.coordination:.2f}); biaxial {out[f'{shape}_step_s'] * 1e3:.2f} "
            f"ms CPU/step, {out[f'{shape}_mean_sweeps']:.0f} sweeps, {out[f'{shape}_mean_candidates']:.0f} candidates",
            flush=True,
        )
    sd, sp = preps["disk"].sim, preps["pentagon"].sim
    pt, nm, _, _ = wall_arrays(sd.walls, 2)
    ptp, _, _, _ = wall_arrays(sp.walls, 2)
    td, tp = best_pair(lambda: sd._candidates(sd.x, pt, nm), lambda: sp.detect(sp.x, sp.angle, ptp), args.repeat)
    out["disk_detection_s"], out["pentagon_detection_s"] = td, tp

    cd, (_, nmd, vwd, imwd), (wnn, wtt, mud, goffd) = _disk_problem(sd)
    cp, (_, nmq, vwp, imwp), (a1, a2, pnn, pnt, ptt, mup, goffp) = _polygon_problem(sp)
    nd, npp = cd.c1.size, cp.c1.size
    od = np.random.default_rng(1).permutation(nd).astype(np.int64)
    op = np.random.default_rng(1).permutation(npp).astype(np.int64)

    # the disk kernel's arguments beyond the 25 of the walled law: the one-kernel version (cohesion impulses,
    # cell flag, branch vectors, L and the servo masses), all inactive
    n_params = len(inspect.signature(K.gauss_seidel.py_func).parameters)
    extra = () if n_params == 25 else (np.zeros(nd), False, np.zeros((1, 2)), np.zeros((2, 2)), np.zeros((2, 2)))

    def disk_gs():
        K.gauss_seidel(
            2, od, cd.c1, cd.c2, cd.normal, goffd, cd.r1, cd.r2, wnn, wtt, mud, np.zeros((nd, 2)), sd.v.copy(),
            sd.w.copy(), vwd.copy(), sd.im, sd.ii, imwd, nmd, 1.0, 1e-300, 1, args.sweeps, 1, 0, *extra,
        )  # fmt: skip

    def polygon_gs():
        PK.gauss_seidel_polygons(
            op, cp.c1, cp.c2, cp.normal, goffp, a1, a2, pnn, pnt, ptt, mup, np.zeros((npp, 2)), sp.v.copy(),
            sp.w.copy(), vwp.copy(), sp.im, sp.ii, imwp, nmq, 1.0, 1e-300, 1, args.sweeps, 1, 0,
        )  # fmt: skip

    gd, gp = best_pair(disk_gs, polygon_gs, args.repeat)
    out.update(
        disk_contacts=nd,
        pentagon_points=npp,
        disk_sweep_s=gd / args.sweeps,
        pentagon_sweep_s=gp / args.sweeps,
        disk_contact_sweep_ns=1e9 * gd / args.sweeps / nd,
        pentagon_point_sweep_ns=1e9 * gp / args.sweeps / npp,
    )
    out["ratio_step"] = out["pentagon_step_s"] / out["disk_step_s"]
    out["ratio_detection"] = tp / td
    out["ratio_sweep"] = out["pentagon_sweep_s"] / out["disk_sweep_s"]
    out["ratio_contact_sweep"] = out["pentagon_point_sweep_ns"] / out["disk_contact_sweep_ns"]
    out["ratio_points"] = npp / nd
    out["ratio_sweeps_per_step"] = out["pentagon_mean_sweeps"] / out["disk_mean_sweeps"]
    out["load_end"] = os.getloadavg()[0]
    print(
        f"detection: disks {td * 1e3:.2f} ms, pentagons {tp * 1e3:.2f} ms (x{out['ratio_detection']:.2f})\n"
        f"sweep: disks {gd / args.sweeps * 1e3:.3f} ms over {nd} contacts, pentagons {gp / args.sweeps * 1e3:.3f} ms "
        f"over {npp} points (x{out['ratio_sweep']:.2f}; per contact-sweep x{out['ratio_contact_sweep']:.2f})\n"
        f"step of the biaxial test: x{out['ratio_step']:.2f} (points x{out['ratio_points']:.2f}, sweeps per step "
        f"x{out['ratio_sweeps_per_step']:.2f}); load {out['load_start']:.1f} -> {out['load_end']:.1f}"
    )
    if args.out:
        with open(args.out, "w") as fh:
            json.dump(out, fh, indent=1)
            fh.write("\n")
    return out


if __name__ == "__main__":
    main()
