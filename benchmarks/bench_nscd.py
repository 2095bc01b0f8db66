"""Benchmark of the granfabric NSCD solver: contact updates per second.

Run:  python benchmarks/bench_nscd.py [--particles 5000] [--steps 10]

A 2D polydisperse packing (disks on a jittered lattice, pitch 2 r_max,
alert distance 0.25 <d>, so ~2 candidate contacts per disk) settles under
gravity in a box (g = 50 <d>/time^2, 60 warm-up steps, so that the
contacts are loaded).  For each step we count Gauss-Seidel sweeps x candidate
contacts; "updates/s" divides their sum by the wall time of the full steps
(detection, warm start and bookkeeping included) and by the kernel time
alone.

If the *system* python has Siconos (Debian ``python3-siconos``), the last
step's problem (W, q, mu; see ``granfabric.nscd.solver.delassus_problem``)
is written to a temporary file and solved with ``fc2d_nsgs``; the time and
the natural-map residual of both solutions are printed.  Otherwise the
comparison is skipped with a message.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

from granfabric.nscd import ContactDynamics
from granfabric.nscd import _kernels as K
from granfabric.nscd.protocols import box_walls, random_packing
from granfabric.nscd.solver import delassus_problem

# the Debian package installs Siconos for /usr/bin/python3; a "python3" found
# first on PATH (pyenv, a virtualenv) usually cannot import it
SYSTEM_PYTHON = "/usr/bin/python3" if os.path.exists("/usr/bin/python3") else "python3"

SICONOS_SCRIPT = r"""
import sys, time, numpy as np, scipy.sparse as sp
import siconos.numerics as sn
z = np.load(sys.argv[1])
W = sp.csr_matrix((z["data"], z["indices"], z["indptr"]), shape=tuple(z["shape"]))
q, mu = z["q"], z["mu"]
n = mu.size
Wc = W.tocsc()
Wc.indices = Wc.indices.astype(np.int64)
Wc.indptr = Wc.indptr.astype(np.int64)
prob = sn.FrictionContactProblem(2, n, Wc, q, mu)
if not hasattr(sn, "fc2d_nsgs"):
    # Siconos 4.4: fc2d_driver only accepts dense or sparse-block storage;
    # convert the sparse matrix into 2x2 blocks (the fc2d_nsgs_sbm path)
    info_, sbm = sn.SBM_from_csparse(2, sn.NM_csc(prob.M))
    M2 = sn.NM_create(sn.NM_SPARSE_BLOCK, 2 * n, 2 * n)
    M2.matrix1 = sbm
    prob.M = M2
opts = sn.SolverOptions(sn.SICONOS_FRICTION_2D_NSGS)
opts.iparam[sn.SICONOS_IPARAM_MAX_ITER] = 100000
opts.dparam[sn.SICONOS_DPARAM_TOL] = float(sys.argv[2])
r = np.zeros(2 * n); u = np.zeros(2 * n)
t = time.perf_counter()
solve = getattr(sn, "fc2d_nsgs", None) or sn.fc2d_driver  # Siconos 4.4 exposes only the driver
info = solve(prob, r, u, opts)
dt = time.perf_counter() - t
np.save(sys.argv[3], r)
print(dt, info, opts.iparam[sn.SICONOS_IPARAM_ITER_DONE], opts.dparam[sn.SICONOS_DPARAM_RESIDU])
"""


def natural_residual(W, q, mu, r, d=2):
    """``|r - proj_C(r - u)| / |q|`` with ``u = W r + q`` and, per contact,
    the De Saxce-modified velocity ``u + mu |u_T| e_N`` (the quantity that
    Siconos' fc2d/fc3d error measures, up to its exact normalisation)."""
    u = W @ r + q
    r = r.reshape(-1, d)
    u = u.reshape(-1, d)
    ut = np.linalg.norm(u[:, 1:], axis=1)
    y = r - u
    y[:, 0] -= mu * ut
    # projection on the Coulomb cone |y_T| <= mu y_N
    yn, yt = y[:, 0], y[:, 1:]
    nt = np.linalg.norm(yt, axis=1)
    p = y.copy()
    inside = nt <= mu * yn
    polar = mu * nt <= -yn
    mid = ~inside & ~polar
    a = (yn[mid] + mu[mid] * nt[mid]) / (1 + mu[mid] ** 2)
    p[mid, 0] = a
    p[mid, 1:] = (mu[mid] * a / np.maximum(nt[mid], 1e-300))[:, None] * yt[mid]
    p[polar] = 0.0
    return float(np.linalg.norm(r - p) / max(np.linalg.norm(q), 1e-300))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--particles", type=int, default=5000)
    ap.add_argument("--steps", type=int, default=10)
    ap.add_argument("--warmup", type=int, default=60)
    ap.add_argument("--tol", type=float, default=1.666e-4)
    args = ap.parse_args(argv)
    rng = np.random.default_rng(0)
    x, r, lo, hi = random_packing(args.particles, 2, rng, spacing=1.0, size_ratio=1.5)
    sim = ContactDynamics(x, r, dt=0.02, walls=box_walls(lo, hi, mu_wall=0.5), gravity=[0.0, -50.0], mu=0.5,
                          alert=0.25, tol=args.tol, max_iter=5000, rng=rng)
    for _ in range(args.warmup):  # compile, then let the packing settle into contact under strong gravity
        sim.step()
    upd = 0
    t_total = 0.0
    t_kernel = 0.0
    orig = K.gauss_seidel

    def timed(*a):
        nonlocal t_kernel
        t = time.perf_counter()
        out = orig(*a)
        t_kernel += time.perf_counter() - t
        return out

    K.gauss_seidel = timed
    try:
        for _ in range(args.steps):
            t = time.perf_counter()
            info = sim.step()
            t_total += time.perf_counter() - t
            upd += info.iterations * info.n_candidates
    finally:
        K.gauss_seidel = orig
    print(f"particles {args.particles}, candidate contacts {sim.last.n_candidates}, active {sim.last.n_active}")
    print(f"mean iterations/step {upd / args.steps / sim.last.n_candidates:.0f}")
    print(f"contact updates/s, whole step : {upd / t_total:.3e}")
    print(f"contact updates/s, NLGS kernel: {upd / t_kernel:.3e}")

    # --- Siconos comparison on the last step's problem
    try:
        ok = subprocess.run([SYSTEM_PYTHON, "-c", "import siconos.numerics"], capture_output=True).returncode == 0
    except OSError:
        ok = False
    if not ok:
        print("Siconos comparison skipped: the system python3 cannot import siconos.numerics (apt install python3-siconos)")
        return
    W, q, mu, rr = delassus_problem(sim)
    res_ours = natural_residual(W, q, mu, rr)
    with tempfile.TemporaryDirectory() as tmp:
        f = os.path.join(tmp, "prob.npz")
        np.savez(f, data=W.data, indices=W.indices, indptr=W.indptr, shape=np.array(W.shape), q=q, mu=mu)
        sol = os.path.join(tmp, "r.npy")
        script = os.path.join(tmp, "solve.py")
        with open(script, "w") as fh:
            fh.write(SICONOS_SCRIPT)
        # tighten Siconos until its residual matches ours (equal residual)
        for tol in (1e-3, 1e-4, 1e-5, 1e-6, 1e-7):
            out = subprocess.run([SYSTEM_PYTHON, script, f, str(tol), sol], capture_output=True, text=True)
            if out.returncode != 0:
                print("Siconos run failed:", out.stderr.strip().splitlines()[-1:] or out.stderr)
                return
            t_sic, info, its, resid = out.stdout.split()[:4]
            res_sic = natural_residual(W, q, mu, np.load(sol))
            if res_sic <= res_ours:
                break
    t_ours = t_kernel / args.steps
    print(f"residual (ours, last step) {res_ours:.2e}; Siconos fc2d_nsgs tol {tol:g}: residual {res_sic:.2e}, "
          f"{its} iterations, {float(t_sic):.3f} s")
    print(f"time ours (mean kernel time per step) {t_ours:.3f} s; ratio Siconos/ours {float(t_sic) / t_ours:.2f}")


if __name__ == "__main__":
    main(sys.argv[1:])
