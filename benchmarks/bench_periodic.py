"""Cost of the periodic-cell machinery against the walled solver at the same N and contact count (issue 12).

Run:  python benchmarks/bench_periodic.py [--n 500] [--sweeps 200] [--repeat 15]

A sample of ``n`` disks is compacted in a periodic cell
(``compact_periodic``, loose route, ``mu_s = 0.5``) and one simple-shear
step's contact problem is captured.  On that one problem, in one run:

* the Gauss–Seidel sweeps of the one kernel ``_kernels.gauss_seidel``:
  its walled path (``cell`` False, no walls in the problem) and its
  periodic path (``cell`` True: the mean-flow offsets ``L l`` and the servo
  update of ``L_yy``), the same contacts, order and start,
  a fixed number of sweeps (``tol`` so small that neither stops), the best
  of ``--repeat`` runs of each, alternated;
* the detection and the contact geometry: ``candidate_contacts`` +
  ``contact_geometry`` on the same positions in a box of four walls, and
  ``periodic_candidates`` + the image geometry in the cell;
* the whole step, composed as detection + (mean sweeps of a shear step) x
  sweep cost, at the sweep count of the captured step.

Prints the times and the ratios (periodic / walled), and the machine load.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np


def best_pair(fa, fb, repeat):
    """Best times of ``fa`` and ``fb``, run alternately ``repeat`` times each (so that load changes hit both)."""
    ta, tb = [], []
    for _ in range(repeat):
        for fn, out in ((fa, ta), (fb, tb)):
            t = time.perf_counter()
            fn()
            out.append(time.perf_counter() - t)
    return min(ta), min(tb)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=500)
    ap.add_argument("--sweeps", type=int, default=200)
    ap.add_argument("--repeat", type=int, default=15)
    args = ap.parse_args(argv)

    from granfabric.nscd import _kernels as K
    from granfabric.nscd.delassus import diagonal_blocks
    from granfabric.nscd.detection import candidate_contacts, periodic_candidates
    from granfabric.nscd.laws import contact_friction, signorini_offset
    from granfabric.nscd.protocols.periodic import compact_periodic, simple_shear
    from granfabric.nscd.walls import box_walls, wall_arrays

    t0 = time.perf_counter()
    prep = compact_periodic(args.n, 2, route="loose", rng=np.random.default_rng(0), on_nonconvergence="ignore")
    t_prep = time.perf_counter() - t0
    shear = simple_shear(prep, inertial=2e-3, max_strain=10.0, every=50, on_nonconvergence="ignore")
    next(shear)  # 50 shear steps
    sim = prep.sim
    cell = sim.cell
    iters = float(np.mean([i.iterations for i in sim.history[-50:]]))
    sim.step()
    x, r, h = sim._xm, sim.r, sim._hm
    c1, c2, shift, _ = periodic_candidates(x, r, sim.alert, h, cell.origin)
    nc = c1.size
    branch = np.ascontiguousarray(x[c2] + shift @ h.T - x[c1])
    dist = np.linalg.norm(branch, axis=1)
    nrm = np.ascontiguousarray(branch / dist[:, None])
    r1, r2 = r[c1], r[c2]
    gap = dist - r1 - r2
    wnn, wtt = diagonal_blocks(c1, c2, r1, r2, sim.im, sim.ii, np.zeros(1))
    mu = contact_friction(c2, sim.mu, np.zeros(1))
    goff = signorini_offset(gap, sim.dt, sim.signorini)
    order = np.random.default_rng(1).permutation(nc).astype(np.int64)
    v0, w0 = sim.v.copy(), sim.w.copy()
    L0 = cell.velocity_gradient.copy()
    imc = cell.inverse_mass
    vw, imw, wn = np.zeros(1), np.zeros(1), np.zeros((1, 2))
    pc, no_cell = np.zeros(nc), np.zeros((2, 2))

    def gs_walled():
        P = np.zeros((nc, 2))
        K.gauss_seidel(
            2, order, c1, c2, nrm, goff, r1, r2, wnn, wtt, mu, P, v0.copy(), w0.copy(), vw.copy(), sim.im, sim.ii,
            imw, wn, 1.0, 1e-300, 1, args.sweeps, 1, 0, pc, False, wn, no_cell, no_cell,
        )  # fmt: skip

    def gs_cell():
        P = np.zeros((nc, 2))
        L = L0.copy()
        K.gauss_seidel(
            2, order, c1, c2, nrm, goff, r1, r2, wnn, wtt, mu, P, v0.copy(), w0.copy(), vw.copy(), sim.im, sim.ii,
            imw, wn, 1.0, 1e-300, 1, args.sweeps, 1, 0, pc, True, branch, L, imc,
        )  # fmt: skip

    gs_walled()
    gs_cell()  # compiled
    t_gs_w, t_gs_c = best_pair(gs_walled, gs_cell, args.repeat)

    # detection + geometry on the same positions: the walled box around the cell, and the cell
    lo = x.min(0) - r.max()
    hi = x.max(0) + r.max()
    walls = box_walls(lo, hi)
    pt, nm, _, _ = wall_arrays(walls, 2)

    def det_walled():
        a, b, _ = candidate_contacts(x, r, sim.alert, pt, [wl.normal for wl in walls])
        m = a.size
        K.contact_geometry(2, a, b, x, r, pt, nm, np.empty((m, 2)), np.empty(m), np.empty(m), np.empty(m))
        return m

    def det_cell():
        a, b, s, _ = periodic_candidates(x, r, sim.alert, h, cell.origin)
        bb = x[b] + s @ h.T - x[a]
        d = np.sqrt(np.einsum("ij,ij->i", bb, bb))
        return bb / d[:, None], d - r[a] - r[b]

    n_walled = det_walled()
    det_cell()
    t_det_w, t_det_c = best_pair(det_walled, det_cell, args.repeat)
    sweep_w = t_gs_w / args.sweeps
    sweep_c = t_gs_c / args.sweeps
    step_w = t_det_w + iters * sweep_w
    step_c = t_det_c + iters * sweep_c
    out = {
        "n": args.n,
        "candidates_periodic": int(nc),
        "candidates_walled_same_positions": int(n_walled),
        "sweeps_timed": args.sweeps,
        "gs_seconds_walled": t_gs_w,
        "gs_seconds_periodic": t_gs_c,
        "gs_ratio": t_gs_c / t_gs_w,
        "detection_seconds_walled": t_det_w,
        "detection_seconds_periodic": t_det_c,
        "detection_ratio": t_det_c / t_det_w,
        "mean_sweeps_per_shear_step": iters,
        "step_seconds_walled_composed": step_w,
        "step_seconds_periodic_composed": step_c,
        "step_ratio": step_c / step_w,
        "seconds_preparation": t_prep,
        "load_average": os.getloadavg(),
    }
    print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
