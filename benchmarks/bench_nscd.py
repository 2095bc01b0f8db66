"""Benchmark of the granfabric NSCD solver against Siconos' NSGS.

Contact updates per second, and Siconos' NSGS at equal residual on the same
frictional contact problems.

Run:  python benchmarks/bench_nscd.py [--dims 2 3] [--particles2 6000]
                                      [--particles3 1000] [--steps 5] [--repeat 2]
                                      [--shear-compare 500]
      python benchmarks/bench_nscd.py --study [--study-sweeps 20000]
                                      [--study-mu 0 0.1 0.2 0.3 0.4] [--shear-particles 500]

``--study`` (about 10 min): the natural residual against sweeps of our
kernel, one sweep per call, on the captured settled 3D problem (cold) and on
a warm-started triaxial shear step of ``--shear-particles`` spheres (dense
route, 200 steps at I = 2e-3; 0 skips it), for each sweep order of
:data:`STUDY_ORDERS` and with the friction coefficient replaced by each
``--study-mu``; sweeps and kernel seconds to each ``--targets`` residual,
as ratios to the step's own random order (today's solver).  Recorded in
``reference_data/nscd/study_3d_convergence.txt``; read in the README's
"Solver speed".

Problems.  Polydisperse disks (2D) or spheres (3D) on a jittered lattice
(pitch 2 r_max, size ratio 1.5, alert distance 0.25 <d>) settle under
gravity (g = 50 <d>/time^2) in a box of walls, mu = 0.5 (walls too):
``--warmup`` steps with a loose solver tolerance (1e-2) to get the packing
into loaded contact, then ``--steps`` steps at the solver's default
tolerance (LMGC90 "Quad", 1.666e-4), warm-started as in any run.  For these
steps "updates/s" is Gauss-Seidel sweeps x candidate contacts divided by the
wall time of the whole steps (detection, warm start, bookkeeping included)
and by the kernel time alone.

Equal-residual comparison.  The last step's Gauss-Seidel call is captured
(``granfabric.nscd._kernels.gauss_seidel`` wrapped, its arguments copied).
The same problem is exported with ``granfabric.nscd.solver.delassus_problem``
as ``u = W r + q`` in local contact coordinates (W, q, mu).  Both solvers
start cold (r = 0): ours from P = 0 and the free velocities (the warm start
``apply_all`` undone; checked bit for bit), Siconos from r = 0.  Each solves
at a ladder of its own tolerances; after every solve the natural-map
residual of the solution is measured in the same way for both
(:func:`natural_residual`: ``|r - proj_K(r - u - mu |u_T| e_N)| / |q|``, the
De Saxce-Feng map of Siconos' ``fc2d_compute_error``/``fc3d_compute_error``,
always normalised by ``|q|``).  For each target residual the time of the
first ladder rung at or below it is reported, so each solver's time is
over-estimated by at most one rung (ours: tolerance steps of 10^(1/4);
Siconos: its tolerance is set to the target and, while the natural residual
is above it, tightened by the ratio of its own error to the natural
residual, times 0.95).  Updates/s: sweeps (our kernel) or
iterations (Siconos) x contacts / solve time, the time being the best of
``--repeat`` identical solves.  Solve times are CPU times of the solving
process (``time.process_time``, ours and Siconos' alike; the runs recorded
before the hybrid took wall times), so that the ratios of one run depend
less on the other jobs of a shared machine.  Siconos runs in the *system*
python (Debian ``python3-siconos``, 4.4) in a subprocess; only the solver
call is timed (not the problem's conversion to sparse-block storage):
``fc2d_driver`` -> ``fc2d_nsgs_sbm`` (2x2 sparse blocks) and ``fc3d_nsgs``
(3x3 sparse blocks, default local solver ONECONTACT_NSN_GP_HYBRID), both
with their default error evaluation (light incremental error, then the full
natural-map error checked at the end) and no shuffling.  Where Siconos is
absent the comparison is skipped with a message.

``solver="apgd"`` (:mod:`granfabric.nscd._apgd`: accelerated projected
gradient with De Saxce's fixed point) solves the same problems cold, from
``P = 0`` and the free velocities, once per target with its tolerance set
to the target (it stops on the natural residual itself, checked every 10
iterations); its table gives its time and iterations and the time ratios
NLGS/apgd and Siconos/apgd (above 1: apgd faster), and the difference of
its ``Sigma`` from NLGS's at the same target.  ``--shear-compare N`` adds
the same comparison on the last step of a dense triaxial shear of N
spheres (:func:`build_shear`: warm-started in its run, solved cold here by
every solver).  ``--study`` adds an ``apgd`` row per problem (iterations
and seconds to each target from the same start as the sweeps).

Solution difference at each target: relative 2-norm differences of
``u = W r + q`` and of ``r``, and of the contact moment tensor
``Sigma = sum_c l_c (x) f_c`` (branch ``l`` from the centre of body 1 to the
centre of body 2, or to the contact point for a wall; ``f = P / h``), which
is ``V`` times the Love-Weber stress.  Frictional solutions of hyperstatic
packings need not be unique in r; Sigma (a resultant) is the quantity to
compare.

Recorded run with the IQS Signorini law (the solver's default since the
rebound fix), ``python benchmarks/bench_nscd.py`` (defaults; about 8 min),
on the 2-core machine with a review job beside it::

    2D, 6000 particles, 17269 contacts (10113 active); warm-started steps: 1549 sweeps/step, 2.00e+07 updates/s whole step, 2.02e+07 kernel; last step's warm-started solution: residual 9.9e-04
     target |   ours s sweeps    upd/s   resid | Siconos s  iters    upd/s   resid     (own) |  ratio |      du      dr  dSigma
    ---------------------------------------------------------------------------------------------------------------------------
      1e-03 |    0.650    921 2.45e+07 8.4e-04 |     3.480    916 4.55e+06 6.7e-04 (4.1e-04) |    5.4 | 2.9e-03 2.5e-01 3.4e-03
      1e-04 |    1.876   2764 2.54e+07 8.4e-05 |     9.741   2550 4.52e+06 9.4e-05 (5.3e-05) |    5.2 | 1.2e-03 2.5e-01 2.9e-03
      1e-05 |   27.022  41805 2.67e+07 2.7e-06 |    47.255  12570 4.59e+06 9.0e-06 (5.0e-06) |    1.7 | 2.9e-03 2.5e-01 3.8e-03

    3D, 1000 particles, 4345 contacts (2270 active); warm-started steps: 13756 sweeps/step, 2.23e+07 updates/s whole step, 2.23e+07 kernel; last step's warm-started solution: residual 2.0e-04
     target |   ours s sweeps    upd/s   resid | Siconos s  iters    upd/s   resid     (own) |  ratio |      du      dr  dSigma
    ---------------------------------------------------------------------------------------------------------------------------
      1e-03 |    0.219   1117 2.22e+07 9.3e-04 |     0.788    719 3.96e+06 9.9e-04 (9.9e-04) |    3.6 | 2.0e-02 1.9e-01 4.6e-02
      1e-04 |                      not reached |    24.220  23699 4.25e+06 1.0e-04 (1.0e-04) |        |
      1e-05 |                      not reached |                                 not reached |        |

2D: 5.4x / 5.2x at 1e-3 / 1e-4 with equal sweep counts (the cost of one
update, 2.5e7/s against 4.5e6/s); at 1e-5 the tolerance ladder jumps from
a residual of 1.1e-5 (13,486 sweeps, 8.9 s) to 2.7e-6, hence 1.7x.  r
differs by 25% while u and Sigma agree to 3e-3 (distinct frictional
solutions).  3D: 3.6x at 1e-3; our sweeps stall near 1.3e-4 on this
packing (100,000 sweeps end at 2.3e-4) where Siconos reaches 1e-4 in
23,699 iterations.

Recorded run with ``solver="apgd"`` and the shear step,
``python benchmarks/bench_nscd.py --dims 3 --shear-compare 500 --repeat 1
--max-sweeps 30000`` (about 9 min, load average 7-11 on the 2-core
machine; whole output in ``reference_data/nscd/bench_3d_apgd.txt``),
seconds to each target from a cold start (iterations / sweeps)::

    problem                        target | NLGS             | apgd             | Siconos fc3d_nsgs | Siconos/apgd
    settled, 1000 spheres, 4345 c.  1e-3  | 0.74 (1117)      | 0.65 (410)       | 2.21 (719)        | 3.4
                                    1e-4  | not reached (a)  | 16.4 (23530)     | 75.6 (23699)      | 4.6
                                    1e-5  | not reached      | not reached (b)  | not reached       |
    shear step, 500 spheres, 1693 c. 1e-4 | 0.72 (3632)      | 1.27 (3670)      | 4.47 (3333)       | 3.5
                                    1e-5  | not reached (c)  | 10.2 (29850)     | 32.6 (30000)      | 3.2

(a) 1.9e-4 at the 30,000-sweep cap; (b) 7.6e-5 at the cap; (c) 1.8e-5 at
the cap.  At 1e-3 on the shear step Siconos' first rung ends at 1.0003e-3
and the next costs 2.8 s, so that ratio (21) says nothing.  apgd reaches
the targets NLGS does not, in about as many iterations as Siconos needs
(an iteration: one Delassus product through the body resultants, 1.2-1.7
sweeps' time), at 3-5x Siconos' speed; where NLGS converges it is
1.8x faster than apgd (shear step, 1e-4).  The solutions' Sigma differ by
1e-2 between apgd and NLGS at 1e-4 (shear step): distinct frictional
solutions, as between NLGS and Siconos.

Recorded run with ``solver="hybrid"`` (NLGS handing over to apgd when it
stalls, :mod:`granfabric.nscd._hybrid`), ``python benchmarks/bench_nscd.py
--dims 3 --shear-compare 500 --repeat 1 --max-sweeps 30000 --json
reference_data/nscd/bench_3d_hybrid.json``: the same problems, CPU seconds;
whole output in ``reference_data/nscd/bench_3d_hybrid.txt``, the README's
solver-speed table generated from the JSON by ``readme_tables.py``.
``--triaxial-compare 500`` (see :func:`triaxial_compare`):
``reference_data/nscd/triaxial_hybrid_500.txt``.

Earlier recorded run (the rebounding g/(h theta) law, so other settled
packings), ``python benchmarks/bench_nscd.py`` (defaults; 3.5 min), on a
2-core machine that was loaded (another process ran long simulations the
whole time, load average about 4): the comparison is made in one run, read
it as ratios.  Siconos 4.4.0 (Debian).  ratio = Siconos time / our time;
resid = natural residual / |q| of the rung used, (own) = Siconos' error::

    2D, 6000 particles, 9520 contacts (5520 active); warm-started steps: 646 sweeps/step, 2.31e+07 updates/s whole step, 2.39e+07 kernel; last step's warm-started solution: residual 7.0e-05
     target |   ours s sweeps    upd/s   resid | Siconos s  iters    upd/s   resid     (own) |  ratio |      du      dr  dSigma
    ---------------------------------------------------------------------------------------------------------------------------
      1e-03 |    0.083    248 2.83e+07 5.2e-04 |     0.316    218 6.58e+06 9.5e-04 (7.5e-04) |    3.8 | 4.8e-02 4.2e-02 2.9e-03
      1e-04 |    0.185    573 2.94e+07 7.7e-05 |     0.885    623 6.70e+06 1.0e-04 (7.7e-05) |    4.8 | 1.1e-03 1.3e-03 1.7e-04
      1e-05 |    0.249    774 2.96e+07 8.2e-06 |     1.101    758 6.56e+06 9.5e-06 (7.3e-06) |    4.4 | 6.3e-04 7.2e-04 3.0e-05

    3D, 1000 particles, 4527 contacts (2080 active); warm-started steps: 7171 sweeps/step, 1.77e+07 updates/s whole step, 1.77e+07 kernel; last step's warm-started solution: residual 1.1e-04
     target |   ours s sweeps    upd/s   resid | Siconos s  iters    upd/s   resid     (own) |  ratio |      du      dr  dSigma
    ---------------------------------------------------------------------------------------------------------------------------
      1e-03 |    0.233    735 1.43e+07 6.9e-04 |     0.885    556 2.84e+06 9.8e-04 (9.8e-04) |    3.8 | 1.9e-02 1.6e-01 4.2e-02
      1e-04 |    0.743   3403 2.07e+07 8.8e-05 |     9.750   5797 2.69e+06 9.0e-05 (9.0e-05) |   13.1 | 2.1e-02 2.1e-01 1.2e-02
      1e-05 |   17.950  56752 1.43e+07 5.0e-06 |    21.839  13474 2.79e+06 1.0e-05 (1.0e-05) |    1.2 | 2.7e-02 2.5e-01 7.7e-03

Notes on that run.  2D: at equal residual both need about the same number
of sweeps/iterations (774 vs 758 at 1e-5), so the ratio (3.8-4.8x) is the
cost of one contact update, 2.8-3.0e7/s against 6.6e6/s; the two solutions
converge to each other (Sigma within 3e-5 at 1e-5).  3D: one update is
5-8x cheaper than Siconos' (3x3 blocks, Newton local solver), but on this
settled (static, fully loaded) packing our random-order sweeps converge
irregularly: 3,403 sweeps reach 8.8e-5 (Siconos: 5,797 iterations for
9.0e-5, hence 13x), while reaching 1e-5 takes 56,752 sweeps against
Siconos' 13,474 iterations (1.2x).  Continuing one cold solve in chunks of
2,000 sweeps (outside this benchmark) the residual hovers at 1-2e-5
between 30,000 and 50,000 sweeps, then falls to 1.3e-7 by 80,000.  The 3D solutions
stay 2-3 % apart in u and 25 % in r, and 0.8-1.2 % in Sigma, however far
either is converged (ours to 1.3e-7 against Siconos at 1e-6: du still
2.7e-2): the frictional problem has distinct solutions.  With mu = 0 (a
convex problem, unique u) the same W, q give du = 2.4e-6 and
dSigma = 7.7e-6 between the two solvers (a check made outside this
benchmark).  Siconos' error equals the
natural residual / |q| in 3D here; in 2D it is 0.77 of it, because it is
scaled by max(|q|, |r|, |u|) = 1.27 |q| (hence the tightened
Siconos tolerances 7.5e-4 and 7.4e-6).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

from granfabric.nscd import ContactDynamics, _apgd
from granfabric.nscd import _kernels as K
from granfabric.nscd.protocols import box_walls, random_packing
from granfabric.nscd.solver import delassus_problem

# the Debian package installs Siconos for /usr/bin/python3; a "python3" found
# first on PATH (pyenv, a virtualenv) usually cannot import it
SYSTEM_PYTHON = "/usr/bin/python3" if os.path.exists("/usr/bin/python3") else "python3"

SKIP_MESSAGE = (
    "Siconos comparison skipped: the system python3 cannot import siconos.numerics (apt install python3-siconos)"
)

SICONOS_SCRIPT = r"""
import json, sys, time, numpy as np, scipy.sparse as sp
import siconos.numerics as sn
z = np.load(sys.argv[1])
d = int(z["dim"])
W = sp.csr_matrix((z["data"], z["indices"], z["indptr"]), shape=tuple(z["shape"]))
q, mu = z["q"].copy(), z["mu"].copy()
n = mu.size
Wc = W.tocsc()
Wc.sort_indices()
Wc.indices = Wc.indices.astype(np.int64)
Wc.indptr = Wc.indptr.astype(np.int64)
prob = sn.FrictionContactProblem(d, n, Wc, q, mu)
# NSGS works on sparse-block storage (d x d blocks): convert once, untimed
info_, sbm = sn.SBM_from_csparse(d, sn.NM_csc(prob.M))
M2 = sn.NM_create(sn.NM_SPARSE_BLOCK, d * n, d * n)
M2.matrix1 = sbm
prob.M = M2
tol = float(sys.argv[2])
if d == 2:
    opts = sn.SolverOptions(sn.SICONOS_FRICTION_2D_NSGS)
    solve = getattr(sn, "fc2d_nsgs", None) or sn.fc2d_driver  # 4.4 exposes the driver only
else:
    opts = sn.SolverOptions(sn.SICONOS_FRICTION_3D_NSGS)
    solve = sn.fc3d_nsgs if hasattr(sn, "fc3d_nsgs") else sn.fc3d_driver
opts.iparam[sn.SICONOS_IPARAM_MAX_ITER] = int(sys.argv[3])
opts.dparam[sn.SICONOS_DPARAM_TOL] = tol
dt = np.inf
for _ in range(int(sys.argv[5])):  # best of repeats, each from r = 0
    r = np.zeros(d * n); u = np.zeros(d * n)
    t = time.process_time()
    info = solve(prob, r, u, opts)
    dt = min(dt, time.process_time() - t)
np.save(sys.argv[4], r)
print(json.dumps(dict(time=dt, info=info if isinstance(info, int) else None,
                      iterations=int(opts.iparam[sn.SICONOS_IPARAM_ITER_DONE]),
                      error=float(opts.dparam[sn.SICONOS_DPARAM_RESIDU]))))
"""


# ----------------------------------------------------------------- measures
def natural_residual(W, q, mu, r, d=2):
    """Natural-map residual of a frictional contact problem ``u = W r + q``.

    ``|r - proj_K(r - u - mu |u_T| e_N)| / |q|`` summed (2-norm) over
    contacts, with ``K = {|r_T| <= mu r_N}`` the Coulomb cone and the
    De Saxce-modified velocity ``u + mu |u_T| e_N``; zero exactly at a
    solution of Signorini-Coulomb.  The same map as Siconos'
    ``fc2d_compute_error``/``fc3d_compute_error``, which (4.4) divide by
    ``max(|q|, |r|, |u|)`` instead: a solution-dependent scale, at most the
    same as this one's.
    Blocks are ordered ``[n, t]`` (2D) or ``[n, t1, t2]`` (3D), ``d`` per
    contact.
    """
    u = W @ r + q
    r = np.asarray(r, dtype=np.float64).reshape(-1, d)
    u = u.reshape(-1, d)
    mu = np.asarray(mu, dtype=np.float64)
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


def local_basis(nrm):
    """Local contact frames, shape (N, d, d), rows ``[n, t]`` / ``[n, t1, t2]``.

    The frames of :func:`granfabric.nscd.solver.delassus_problem` (checked
    against it in :func:`run_problem`).
    """
    nrm = np.asarray(nrm, dtype=np.float64)
    if nrm.shape[1] == 2:
        return np.stack([nrm, np.column_stack((-nrm[:, 1], nrm[:, 0]))], axis=1)
    a = np.where(np.abs(nrm[:, 0:1]) < 0.9, np.array([[1.0, 0, 0]]), np.array([[0, 1.0, 0]]))
    t1 = np.cross(nrm, a)
    t1 /= np.linalg.norm(t1, axis=1)[:, None]
    return np.stack([nrm, t1, np.cross(nrm, t1)], axis=1)


def moment_tensor(nrm, gap, r1, r2, c2, basis, r, dt):
    """``sum_c l_c (x) f_c`` for local impulses ``r`` (flat, d per contact).

    ``l = (R1 + R2 + g) n`` between centres, ``R1 n`` to a wall's contact
    point; ``f = P / h`` with the global impulse ``P = basis^T r``.
    """
    d = nrm.shape[1]
    P = np.einsum("kij,ki->kj", basis, np.asarray(r).reshape(-1, d))
    length = np.where(c2 >= 0, r1 + r2 + gap, r1)
    return np.einsum("k,ki,kj->ij", length, nrm, P) / dt


def rel(a, b):
    """``|a - b| / |b|`` (2-norm, Frobenius)."""
    return float(np.linalg.norm(np.asarray(a) - np.asarray(b)) / max(np.linalg.norm(b), 1e-300))


def first_at_or_below(rows, target):
    """The first ladder rung (in ladder order) whose residual is <= target."""
    for row in rows:
        if row["residual"] <= target:
            return row
    return None


# ----------------------------------------------------------------- problems
def build(dim, particles, warmup, rng):
    x, r, lo, hi = random_packing(particles, dim, rng, spacing=1.0, size_ratio=1.5)
    g = np.zeros(dim)
    g[-1] = -50.0
    sim = ContactDynamics(
        x,
        r,
        dt=0.02,
        walls=box_walls(lo, hi, mu_wall=0.5),
        gravity=g,
        mu=0.5,
        alert=0.25,
        tol=1e-2,
        max_iter=1000,
        rng=rng,
    )
    for _ in range(warmup):  # compile, then let the packing settle into contact under strong gravity
        sim.step()
    sim.tol, sim.max_iter = 1.666e-4, 20000
    return sim


def timed_steps(sim, steps):
    """Run warm-started steps.

    Returns (updates, total time, kernel time, the copied arguments of the
    last kernel call).
    """
    upd = 0
    t_total = 0.0
    t_kernel = 0.0
    captured = {}
    orig = K.gauss_seidel

    def timed(*a):
        nonlocal t_kernel
        captured["args"] = tuple(x.copy() if isinstance(x, np.ndarray) else x for x in a)
        t = time.perf_counter()
        out = orig(*a)
        t_kernel += time.perf_counter() - t
        return out

    K.gauss_seidel = timed
    try:
        for _ in range(steps):
            t = time.perf_counter()
            info = sim.step()
            t_total += time.perf_counter() - t
            upd += info.iterations * info.n_candidates
    finally:
        K.gauss_seidel = orig
    return upd, t_total, t_kernel, captured["args"]


def cold_args(sim, args):
    """The captured kernel arguments with the warm start undone.

    P = 0 and the free velocities of the step (``sim._free``, saved before
    ``apply_all``).  Checks that applying the captured warm-start impulses
    to those free velocities gives back the captured velocities.
    """
    (d, order, c1, c2, nrm, goff, r1, r2, wnn, wtt, mu, P, v, w, vw, im, ii, imw, nm, *rest) = args
    v0, w0, vw0 = (np.array(a, copy=True) for a in sim._free[:3])
    vv, ww, vvw = v0.copy(), w0.copy(), vw0.copy()
    K.apply_all(d, c1, c2, nrm, r1, r2, vv, ww, vvw, im, ii, imw, nm, P)
    if not (np.array_equal(vv, v) and np.array_equal(ww, w) and np.array_equal(vvw, vw)):
        raise RuntimeError("captured kernel velocities are not the free velocities plus the warm start")
    return (d, order, c1, c2, nrm, goff, r1, r2, wnn, wtt, mu, np.zeros_like(P), v0, w0, vw0, im, ii, imw, nm, *rest)


def our_solve(args, tol, max_iter, repeat=1):
    """Our kernel from the (cold) arguments ``args`` at tolerance ``tol``.

    Returns (P, stats, best time of ``repeat`` identical solves).
    """
    best = np.inf
    for _ in range(repeat):
        a = list(args)
        for i in (11, 12, 13, 14):  # P, v, w, vw are updated in place
            a[i] = a[i].copy()
        a[20], a[22] = float(tol), int(max_iter)  # tol, max_iter
        t = time.process_time()
        stats = K.gauss_seidel(*a)
        best = min(best, time.process_time() - t)
    return a[11], stats, best


def apgd_solve(args, tol, max_iter, repeat=1):
    """``solver="apgd"`` (:func:`granfabric.nscd._apgd.apgd`) from the cold kernel arguments ``args``.

    It stops on the natural-map residual itself (checked every 10
    iterations), so ``tol`` is the target.  Returns (P, stats, best time of
    ``repeat`` identical solves).
    """
    (d, _, c1, c2, nrm, goff, r1, r2, wnn, wtt, mu, P0, v0, w0, vw0, im, ii, imw, nm, *_) = args
    best = np.inf
    for _ in range(repeat):
        P, v, w, vw = P0.copy(), v0.copy(), w0.copy(), vw0.copy()
        t = time.process_time()
        stats = _apgd.apgd(
            d, c1, c2, nrm, goff, r1, r2, wnn, wtt, mu, P, v, w, vw, im, ii, imw, nm,
            float(tol), int(max_iter), 10, _apgd.INNER,
        )  # fmt: skip
        best = min(best, time.process_time() - t)
    return P, stats, best


def hybrid_solve(sim, args, tol, max_iter, repeat=1):
    """``solver="hybrid"`` (:func:`granfabric.nscd._hybrid.hybrid_solve`) on ``sim``'s last step, from ``args``.

    ``args``: the cold kernel arguments (:func:`cold_args`), whose sweep
    order the NLGS stage uses (the order of :func:`our_solve`), with the
    simulation's stall settings.  Returns (P, stats, residual, record, best
    time of ``repeat`` identical solves).
    """
    from granfabric.nscd import _hybrid
    from granfabric.nscd.solver import _Candidates

    (_, order, c1, c2, nrm, goff, r1, r2, wnn, wtt, mu, P0, v0, w0, vw0, _, _, imw, nm, *_) = args
    cand = _Candidates(c1, c2, sim._keys, nrm, sim.gap, r1, r2)
    saved = sim.tol, sim.max_iter
    sim.tol, sim.max_iter = float(tol), int(max_iter)
    best = np.inf
    try:
        for _ in range(repeat):
            P, v, w, vw = P0.copy(), v0.copy(), w0.copy(), vw0.copy()
            t = time.process_time()
            P, stats, res, rec = _hybrid.hybrid_solve(
                sim, cand, P, None, v, w, vw, wnn, wtt, goff, mu, imw, nm, order=order
            )
            best = min(best, time.process_time() - t)
    finally:
        sim.tol, sim.max_iter = saved
    return P, stats, res, rec, best


def siconos_available():
    try:
        return subprocess.run([SYSTEM_PYTHON, "-c", "import siconos.numerics"], capture_output=True).returncode == 0
    except OSError:
        return False


def run_problem(dim, particles, args):
    rng = np.random.default_rng(0)
    t0 = time.perf_counter()
    sim = build(dim, particles, args.warmup, rng)
    upd, t_total, t_kernel, kargs = timed_steps(sim, args.steps)
    nc = sim.last.n_candidates
    out = {
        "dim": dim,
        "particles": particles,
        "contacts": nc,
        "active": sim.last.n_active,
        "steps": args.steps,
        "sweeps_per_step": upd / args.steps / nc,
        "ups_step": upd / t_total,
        "ups_kernel": upd / t_kernel,
        "last_step_sweeps": sim.last.iterations,
    }
    print(
        f"\n=== {dim}D: {particles} particles, candidate contacts {nc}, active {sim.last.n_active} "
        f"(built in {time.perf_counter() - t0:.0f} s)"
    )
    print(
        f"warm-started steps: mean sweeps/step {out['sweeps_per_step']:.0f}; contact updates/s "
        f"whole step {out['ups_step']:.3e}, kernel {out['ups_kernel']:.3e}"
    )

    return compare(sim, cold_args(sim, kargs), out, args)


def run_shear(particles, args):
    """The comparison on a warm-started triaxial shear step (:func:`build_shear`), solved cold by every solver."""
    t0 = time.perf_counter()
    sim, kargs = build_shear(particles, args.shear_steps, np.random.default_rng(0))
    nc = sim.last.n_candidates
    out = {
        "dim": 3,
        "particles": particles,
        "label": f"triaxial shear step {args.shear_steps} (warm-started in the run: {sim.last.iterations} sweeps)",
        "contacts": nc,
        "active": sim.last.n_active,
        "steps": 1,
        "sweeps_per_step": float(sim.last.iterations),
        "ups_step": float("nan"),
        "ups_kernel": float("nan"),
        "last_step_sweeps": sim.last.iterations,
    }
    print(
        f"\n=== 3D shear step: {particles} spheres, candidate contacts {nc} (built in {time.perf_counter() - t0:.0f} s)"
    )
    return compare(sim, cold_args(sim, kargs), out, args)


def compare(sim, cargs, out, args):
    """Our kernel, APGD and Siconos, each cold, at a ladder of tolerances on the last step of ``sim``."""
    dim = sim.dim
    W, q, mu, r_warm = delassus_problem(sim)
    basis = local_basis(sim.normal)
    if not np.allclose(
        np.einsum("kij,kj->ki", basis, sim.P).ravel(), r_warm, rtol=0, atol=1e-12 * np.abs(r_warm).max()
    ):
        raise RuntimeError("local_basis disagrees with delassus_problem")
    out["residual_warm"] = natural_residual(W, q, mu, r_warm, dim)
    geo = (sim.normal, sim.gap, sim._r1, sim._r2, sim.c2, basis)

    # --- our kernel, cold, at a ladder of tolerances
    targets = args.targets
    ours = []
    for k in range(4, 41):
        tol = 10.0 ** (-k / 4)
        P, stats, dt = our_solve(cargs, tol, args.max_sweeps, args.repeat)
        r = np.einsum("kij,kj->ki", basis, P).ravel()
        row = {
            "tol": tol,
            "time": dt,
            "sweeps": int(stats[K.STAT_ITER]),
            "converged": bool(stats[K.STAT_CONVERGED]),
            "residual": natural_residual(W, q, mu, r, dim),
            "r": r,
        }
        ours.append(row)
        print(
            f"  ours    tol {tol:8.2e}: {row['sweeps']:6d} sweeps {dt:8.3f} s  residual {row['residual']:.2e}"
            + ("" if row["converged"] else "  (sweep cap)"),
            flush=True,
        )
        if row["residual"] <= min(targets) or not row["converged"]:
            break
    out["ours"] = ours

    # --- APGD (solver="apgd"), cold, its tolerance = each target (it stops on the natural residual)
    apgd_rows = []
    for target in sorted(targets, reverse=True):
        P, stats, dt = apgd_solve(cargs, target, args.max_sweeps, args.repeat)
        r = np.einsum("kij,kj->ki", basis, P).ravel()
        row = {
            "tol": target,
            "time": dt,
            "sweeps": int(stats[K.STAT_ITER]),
            "converged": bool(stats[K.STAT_CONVERGED]),
            "residual": natural_residual(W, q, mu, r, dim),
            "r": r,
        }
        apgd_rows.append(row)
        print(
            f"  apgd    tol {target:8.2e}: {row['sweeps']:6d} iters  {dt:8.3f} s  residual {row['residual']:.2e}"
            + ("" if row["converged"] else "  (iteration cap)"),
            flush=True,
        )
        if not row["converged"]:
            break
    out["apgd"] = apgd_rows

    # --- the hybrid (solver="hybrid"), cold: its tolerance = each target, tightened while its sweeps
    # stop on LMGC90's test above it (its APGD stage stops on the natural residual itself)
    hyb_rows = []
    # untimed: the first call loads the compiled kernels (a handover forced, so APGD's too; the runs
    # recorded in reference_data/nscd/bench_3d_hybrid*.txt warmed up the sweeps only, so their first
    # hybrid row, at 1e-3, includes loading APGD's compiled code)
    stall = sim.stall_sweeps, sim.stall_drop
    sim.stall_sweeps, sim.stall_drop = 50, 1e-3
    try:
        hybrid_solve(sim, cargs, 1e-12, 200)
    finally:
        sim.stall_sweeps, sim.stall_drop = stall
    for target in sorted(targets, reverse=True):
        tol = target
        for _ in range(4):
            P, stats, res, rec, dt = hybrid_solve(sim, cargs, tol, args.max_sweeps, args.repeat)
            r = np.einsum("kij,kj->ki", basis, P).ravel()
            row = {
                "tol": tol,
                "time": dt,
                "sweeps": int(stats[K.STAT_ITER]),
                "nlgs_sweeps": rec.nlgs_sweeps,
                "apgd_iterations": rec.apgd_iterations,
                "finished_by": rec.finished_by,
                "converged": bool(stats[K.STAT_CONVERGED]),
                "residual": natural_residual(W, q, mu, r, dim),
                "r": r,
            }
            hyb_rows.append(row)
            print(
                f"  hybrid  tol {tol:8.2e}: {rec.nlgs_sweeps:6d} sweeps + {rec.apgd_iterations:6d} apgd iters "
                f"{dt:8.3f} s  residual {row['residual']:.2e} (finished by {rec.finished_by})"
                + ("" if row["converged"] else "  (cap)"),
                flush=True,
            )
            if row["residual"] <= target or not row["converged"]:
                break
            tol *= 0.9 * target / row["residual"]
        if not row["converged"]:
            break
    out["hybrid"] = sorted(hyb_rows, key=lambda z: -z["tol"])

    # --- Siconos, cold, tolerance = target, tightened while the residual is above it
    if not siconos_available():
        print(SKIP_MESSAGE)
        out["siconos"] = None
        return out, W, q, mu, geo, sim.dt
    sic = {}
    with tempfile.TemporaryDirectory() as tmp:
        f = os.path.join(tmp, "prob.npz")
        np.savez(
            f, data=W.data, indices=W.indices, indptr=W.indptr, shape=np.array(W.shape), q=q, mu=mu, dim=np.array(dim)
        )
        sol = os.path.join(tmp, "r.npy")
        script = os.path.join(tmp, "solve.py")
        with open(script, "w") as fh:
            fh.write(SICONOS_SCRIPT)
        for target in sorted(targets, reverse=True):
            tol = target
            for _ in range(6):
                key = f"{tol:.3e}"
                if key not in sic:
                    res = subprocess.run(
                        [SYSTEM_PYTHON, script, f, repr(float(tol)), str(args.max_sweeps), sol, str(args.repeat)],
                        capture_output=True,
                        text=True,
                    )
                    if res.returncode != 0:
                        print("Siconos run failed:", res.stderr.strip().splitlines()[-3:] or res.stderr)
                        out["siconos"] = None
                        return out, W, q, mu, geo, sim.dt
                    row = json.loads(res.stdout.strip().splitlines()[-1])
                    row["tol"] = tol
                    row["r"] = np.load(sol)
                    row["residual"] = natural_residual(W, q, mu, row["r"], dim)
                    sic[key] = row
                    print(
                        f"  Siconos tol {tol:8.2e}: {row['iterations']:6d} iters  {row['time']:8.3f} s  residual "
                        f"{row['residual']:.2e} (its own error {row['error']:.2e}, info {row['info']})",
                        flush=True,
                    )
                row = sic[key]
                if row["residual"] <= target or row["iterations"] >= args.max_sweeps:
                    break
                # Siconos stopped on its own error (scaled by max(|q|, |r|, |u|)): tighten by the
                # ratio of the two measures (a little more), by sqrt(10) if that is not a tightening
                f_ = row["error"] / row["residual"] if row["error"] > 0 else 1.0
                tol *= 0.95 * f_ if f_ < 0.95 else 10.0**-0.5
    out["siconos"] = sorted(sic.values(), key=lambda z: -z["tol"])
    return out, W, q, mu, geo, sim.dt


def table(out, W, q, mu, geo, dt):
    nc = out["contacts"]
    lines = [
        f"{out['dim']}D, {out['particles']} particles, {nc} contacts ({out['active']} active); "
        + (
            f"{out['label']}"
            if "label" in out
            else f"warm-started steps: {out['sweeps_per_step']:.0f} sweeps/step, {out['ups_step']:.2e} updates/s "
            f"whole step, {out['ups_kernel']:.2e} kernel"
        )
        + f"; last step's warm-started solution: residual {out['residual_warm']:.1e}"
    ]
    hdr = (
        f"{'target':>7} | {'ours s':>8} {'sweeps':>6} {'upd/s':>8} {'resid':>7} | {'Siconos s':>9} {'iters':>6} "
        f"{'upd/s':>8} {'resid':>7} {'(own)':>9} | {'ratio':>6} | {'du':>7} {'dr':>7} {'dSigma':>7}"
    )
    lines += [hdr, "-" * len(hdr)]
    for target in sorted(out["targets"], reverse=True):
        a = first_at_or_below(out["ours"], target)
        b = first_at_or_below(out["siconos"] or [], target)
        sa = (
            f"{a['time']:8.3f} {a['sweeps']:6d} {a['sweeps'] * nc / a['time']:8.2e} {a['residual']:7.1e}"
            if a
            else f"{'not reached':>32}"
        )
        sb = (
            f"{b['time']:9.3f} {b['iterations']:6d} {b['iterations'] * nc / b['time']:8.2e} {b['residual']:7.1e} "
            f"({b['error']:7.1e})"
            if b
            else f"{'not reached' if out['siconos'] is not None else 'skipped':>43}"
        )
        if a and b:
            ua, ub = W @ a["r"] + q, W @ b["r"] + q
            sig_a, sig_b = moment_tensor(*geo, a["r"], dt), moment_tensor(*geo, b["r"], dt)
            sc = (
                f"{b['time'] / a['time']:6.1f} | {rel(ua, ub):7.1e} {rel(a['r'], b['r']):7.1e} {rel(sig_a, sig_b):7.1e}"
            )
        else:
            sc = f"{'':>6} | {'':>7} {'':>7} {'':>7}"
        lines.append(f"{target:7.0e} | {sa} | {sb} | {sc}")
    # APGD against both at the same targets
    hdr = f"{'target':>7} | {'apgd s':>8} {'iters':>6} {'resid':>7} | {'NLGS/apgd':>9} | {'Siconos/apgd':>12} | {'dSigma vs NLGS':>14}"
    lines += ["", "solver='apgd' (cold; stops on the natural residual):", hdr, "-" * len(hdr)]
    for target in sorted(out["targets"], reverse=True):
        c = first_at_or_below(out.get("apgd") or [], target)
        a = first_at_or_below(out["ours"], target)
        b = first_at_or_below(out["siconos"] or [], target)
        if c is None:
            lines.append(f"{target:7.0e} | {'not reached':>23} |")
            continue
        ra = f"{a['time'] / c['time']:9.2f}" if a else f"{'-':>9}"
        rb = f"{b['time'] / c['time']:12.2f}" if b else f"{'-':>12}"
        ds = f"{rel(moment_tensor(*geo, c['r'], dt), moment_tensor(*geo, a['r'], dt)):14.1e}" if a else f"{'-':>14}"
        lines.append(f"{target:7.0e} | {c['time']:8.3f} {c['sweeps']:6d} {c['residual']:7.1e} | {ra} | {rb} | {ds}")
    # the hybrid against all three
    hdr = (
        f"{'target':>7} | {'hybrid s':>8} {'sweeps':>6} {'iters':>6} {'resid':>7} {'by':>4} | {'NLGS/hyb':>8} | "
        f"{'apgd/hyb':>8} | {'Siconos/hyb':>11} | {'dSigma vs Siconos':>17}"
    )
    lines += ["", "solver='hybrid' (cold; NLGS, then APGD where the sweeps stall):", hdr, "-" * len(hdr)]
    for target in sorted(out["targets"], reverse=True):
        h = first_at_or_below(out.get("hybrid") or [], target)
        if h is None:
            lines.append(f"{target:7.0e} | {'not reached':>38} |")
            continue
        cells = []
        for key in ("ours", "apgd", "siconos"):
            o = first_at_or_below(out.get(key) or [], target)
            cells.append(f"{o['time'] / h['time']:.2f}" if o else "-")
        b = first_at_or_below(out["siconos"] or [], target)
        ds = f"{rel(moment_tensor(*geo, h['r'], dt), moment_tensor(*geo, b['r'], dt)):17.1e}" if b else f"{'-':>17}"
        lines.append(
            f"{target:7.0e} | {h['time']:8.3f} {h['nlgs_sweeps']:6d} {h['apgd_iterations']:6d} {h['residual']:7.1e} "
            f"{h['finished_by']:>4} | {cells[0]:>8} | {cells[1]:>8} | {cells[2]:>11} | {ds}"
        )
    return "\n".join(lines)


def summary(out):
    """The JSON record of one problem: per target, each solver's time, work and residual (None: not reached)."""
    rows = {}
    for target in sorted(out["targets"], reverse=True):
        cell = {}
        for key, work in (("ours", "sweeps"), ("apgd", "sweeps"), ("hybrid", "sweeps"), ("siconos", "iterations")):
            o = first_at_or_below(out.get(key) or [], target)
            cell["nlgs" if key == "ours" else key] = (
                None
                if o is None
                else {
                    "time": o["time"],
                    "work": int(o[work]),
                    "residual": o["residual"],
                    **({k: o[k] for k in ("nlgs_sweeps", "apgd_iterations", "finished_by")} if key == "hybrid" else {}),
                }
            )
        # where a solver never reached the target: its lowest residual and the work it took (the cap)
        for key in ("ours", "apgd", "hybrid", "siconos"):
            name = "nlgs" if key == "ours" else key
            rows_k = out.get(key) or []
            if cell[name] is None and rows_k:
                low = min(rows_k, key=lambda z: z["residual"])
                cell[name + "_lowest"] = low["residual"]
        rows[f"{target:.0e}"] = cell
    return {
        "dim": out["dim"],
        "particles": out["particles"],
        "contacts": out["contacts"],
        "label": out.get("label", "settled under gravity"),
        "targets": rows,
    }


# ------------------------------------------------------------ convergence study
STUDY_ORDERS = ("random", "reshuffle", "symmetric", "fixed", "fixed-symmetric")


def build_shear(particles, steps, rng):
    """A dense triaxial sample of ``particles`` spheres sheared ``steps`` steps (validate_nscd's settings).

    Returns (sim, the copied kernel arguments of the last step): a
    warm-started shear step at I = 2e-3, dt = 0.04, 2,000-sweep cap.
    """
    from granfabric.nscd.protocols import compact, triaxial

    prep = compact(
        particles,
        3,
        route="dense",
        mu_s=0.5,
        rng=rng,
        dt=0.05,
        max_steps=3000,
        max_iter=500,
        on_nonconvergence="ignore",
    )
    prep.sim.dt, prep.sim.max_iter = 0.04, 2000
    with capturing_gauss_seidel() as captured:
        for _ in triaxial(
            prep, inertial=2e-3, max_strain=0.3, every=10**9, max_steps=steps, on_nonconvergence="ignore"
        ):
            pass
    return prep.sim, captured["args"]


@contextlib.contextmanager
def capturing_gauss_seidel():
    """While active, every Gauss–Seidel call copies its arguments into the yielded dict's ``"args"`` (the last)."""
    captured = {}
    orig = K.gauss_seidel

    def capture(*a):
        captured["args"] = tuple(x.copy() if isinstance(x, np.ndarray) else x for x in a)
        return orig(*a)

    K.gauss_seidel = capture
    try:
        yield captured
    finally:
        K.gauss_seidel = orig


def sweep_trace(args, W, q, mu, basis, order_mode, total, every, seed=1):
    """Residual against sweeps of our kernel from ``args``, one sweep per call.

    ``order_mode``: ``random`` (the step's order, today's solver),
    ``reshuffle`` (a new random order every sweep), ``symmetric`` (the
    step's order forward, then backward), ``fixed`` (contact index order,
    i.e. by pair key) or ``fixed-symmetric``.  Returns rows (sweeps,
    kernel seconds, natural residual) every ``every`` sweeps.
    """
    a = [x.copy() if isinstance(x, np.ndarray) else x for x in args]
    d = a[0]
    a[20], a[21], a[22], a[23] = 1e-300, 1, 1, 10**9  # one sweep per call, no convergence check
    nc = a[2].size
    base = np.arange(nc, dtype=np.int64) if order_mode.startswith("fixed") else a[1].copy()
    rev = np.ascontiguousarray(base[::-1])
    rng = np.random.default_rng(seed)
    rows, t = [], 0.0
    for s in range(1, total + 1):
        if order_mode == "reshuffle":
            a[1] = rng.permutation(nc).astype(np.int64)
        elif order_mode.endswith("symmetric"):
            a[1] = base if s % 2 else rev
        else:
            a[1] = base
        t0 = time.perf_counter()
        K.gauss_seidel(*a)
        t += time.perf_counter() - t0
        if s % every == 0:
            r = np.einsum("kij,kj->ki", basis, a[11]).ravel()
            rows.append((s, t, natural_residual(W, q, mu, r, d)))
    return rows


def apgd_start(kargs):
    """Kernel arguments for :func:`apgd_solve` with the same start as ``kargs``: its P and the free velocities.

    ``kargs`` holds velocities with the warm start ``P`` applied (as the
    Gauss-Seidel kernel gets them); APGD takes the free velocities and
    ``P`` apart.
    """
    (d, order, c1, c2, nrm, goff, r1, r2, wnn, wtt, mu, P, v, w, vw, im, ii, imw, nm, *rest) = kargs
    v0, w0, vw0 = v.copy(), w.copy(), vw.copy()
    K.apply_all(d, c1, c2, nrm, r1, r2, v0, w0, vw0, im, ii, imw, nm, -P)
    return (d, order, c1, c2, nrm, goff, r1, r2, wnn, wtt, mu, P.copy(), v0, w0, vw0, im, ii, imw, nm, *rest)


def first_below(rows, target):
    """(sweeps, seconds) of the first row at or below ``target``, or None."""
    for s, t, res in rows:
        if res <= target:
            return s, t
    return None


def study(args):
    """Residual against sweeps on captured 3D problems, per sweep order and friction coefficient."""
    problems = []
    rng = np.random.default_rng(0)
    sim = build(3, args.particles3, args.warmup, rng)
    _, _, _, kargs = timed_steps(sim, args.steps)
    W, q, mu, _ = delassus_problem(sim)
    problems.append((f"settled {args.particles3} spheres, cold", cold_args(sim, kargs), W, q, mu, sim.normal))
    if args.shear_particles:
        sim, kargs = build_shear(args.shear_particles, args.shear_steps, np.random.default_rng(0))
        W, q, mu, _ = delassus_problem(sim)
        problems.append((f"triaxial shear step, {args.shear_particles} spheres, warm", kargs, W, q, mu, sim.normal))
    for label, kargs, W, q, mu, nrm in problems:
        basis = local_basis(nrm)
        print(f"\n=== {label}: {nrm.shape[0]} candidate contacts; sweeps (kernel s) to each residual")
        variants = [(o, None) for o in STUDY_ORDERS] + [("random", m) for m in args.study_mu]
        ref = None
        for order_mode, mu_v in variants:
            a = list(kargs)
            mu_used = mu
            if mu_v is not None:
                a[10] = np.full_like(a[10], mu_v)
                mu_used = a[10]
            rows = sweep_trace(a, W, q, mu_used, basis, order_mode, args.study_sweeps, 100)
            cells = []
            hits = [first_below(rows, tg) for tg in args.targets]
            if mu_v is None and order_mode == "random":
                ref = hits
            for tg, h, h0 in zip(args.targets, hits, ref, strict=True):
                if h is None:
                    cells.append(f"{tg:.0e}: not reached")
                else:
                    ratio = f" ({h[0] / h0[0]:.2f}x today's sweeps)" if (h0 and mu_v is None) else ""
                    cells.append(f"{tg:.0e}: {h[0]} ({h[1]:.2f} s){ratio}")
            name = order_mode if mu_v is None else f"random, mu={mu_v}"
            print(f"  {name:18s} | " + " | ".join(cells) + f" | last: {rows[-1][2]:.2e} at {rows[-1][0]}", flush=True)
        # solver="apgd" from the same start (P = 0 on the settled problem, the warm start on the shear step)
        cargs = apgd_start(kargs)
        cells = []
        for tg in args.targets:
            P, stats, dt = apgd_solve(cargs, tg, args.study_sweeps)
            if stats[K.STAT_CONVERGED]:
                cells.append(f"{tg:.0e}: {int(stats[K.STAT_ITER])} iters ({dt:.2f} s)")
            else:
                r = np.einsum("kij,kj->ki", basis, P).ravel()
                cells.append(
                    f"{tg:.0e}: not reached ({natural_residual(W, q, mu, r, 3):.2e} at {int(stats[K.STAT_ITER])})"
                )
        print(f"  {'apgd':18s} | " + " | ".join(cells), flush=True)


# ------------------------------------------------------------ triaxial comparison
def parse_solver(spec):
    """``"nlgs"``, ``"apgd"``, ``"hybrid"`` or ``"hybrid:SWEEPS:DROP"`` -> (label, solver, stall settings)."""
    name, *rest = spec.split(":")
    if name not in ("nlgs", "apgd", "hybrid") or (rest and (name != "hybrid" or len(rest) != 2)):
        raise SystemExit(f"--triaxial-solvers: expected nlgs, apgd, hybrid or hybrid:SWEEPS:DROP, got {spec!r}")
    stall = {"stall_sweeps": int(rest[0]), "stall_drop": float(rest[1])} if rest else {}
    return spec, name, stall


def triaxial_compare(args):
    """The first ``--triaxial-steps`` shear steps of one dense triaxial sample with each ``--triaxial-solvers``.

    The sample of :func:`build_shear` (the same compaction, I = 2e-3,
    dt = 0.04, the ``--triaxial-cap`` budget, LMGC90's tolerance 1.666e-4 for
    every solver), compacted once and copied for each solver.  Per solver:
    the share of capped steps, the mean sweeps + iterations per step, the
    share handed over to APGD and finished by it, the median and largest
    natural-map residual, the CPU time per step, and q/p and the
    anisotropies of the frames (every ``--triaxial-every`` steps).
    """
    import copy

    from granfabric.nscd.protocols import compact, triaxial
    from granfabric.series import analyze_series

    t0 = time.process_time()
    prep = compact(
        args.triaxial_compare, 3, route="dense", mu_s=0.5, rng=np.random.default_rng(0), dt=0.05,
        max_steps=3000, max_iter=500, on_nonconvergence="ignore",
    )  # fmt: skip
    prep.sim.dt, prep.sim.max_iter = 0.04, args.triaxial_cap
    print(
        f"\n=== triaxial: {args.triaxial_compare} spheres compacted in {time.process_time() - t0:.0f} s CPU", flush=True
    )
    result = {"particles": args.triaxial_compare, "steps": args.triaxial_steps, "cap": args.triaxial_cap, "runs": {}}
    cols = ("strain_test", "q_over_p", "q_over_p_axisymmetric", "q_over_p_predicted", "a", "a_n", "a_t")
    for spec in args.triaxial_solvers:
        label, solver, stall = parse_solver(spec)
        pr = copy.deepcopy(prep)
        pr.sim.solver = solver
        for k, v in stall.items():
            setattr(pr.sim, k, v)
        start = len(pr.sim.history)
        t1 = time.process_time()
        frames = list(
            triaxial(
                pr, inertial=2e-3, max_strain=0.3, every=args.triaxial_every, max_steps=args.triaxial_steps,
                on_nonconvergence="ignore",
            )
        )  # fmt: skip
        cpu = time.process_time() - t1
        df = analyze_series(frames, mu_s=0.5, errors="nan", progress=False)
        hist = pr.sim.history[start:]
        res = np.array([h.residual for h in hist])
        run = {
            "solver": solver,
            **stall,
            "steps": len(hist),
            "capped_share": float(np.mean([h.capped for h in hist])),
            "mean_work": float(np.mean([h.iterations for h in hist])),
            "mean_sweeps": float(np.mean([h.nlgs_sweeps for h in hist])),
            "mean_apgd_iterations": float(np.mean([h.apgd_iterations for h in hist])),
            "handed_over_share": float(np.mean([h.apgd_iterations > 0 for h in hist])),
            "finished_by_apgd_share": float(np.mean([h.finished_by == "apgd" for h in hist])),
            "median_residual": float(np.median(res)),
            "max_residual": float(res.max()),
            "cpu_per_step": cpu / len(hist),
            "frames": {c: [float(x) for x in df[c]] for c in cols if c in df},
        }
        result["runs"][label] = run
        print(
            f"  {label:16s}: capped {run['capped_share']:.1%}, sweeps+iterations/step {run['mean_work']:.0f} "
            f"(sweeps {run['mean_sweeps']:.0f}, apgd {run['mean_apgd_iterations']:.0f}), handed over "
            f"{run['handed_over_share']:.1%}, residual median {run['median_residual']:.2e} max "
            f"{run['max_residual']:.2e}, {run['cpu_per_step']:.3f} s CPU/step",
            flush=True,
        )
        for i in range(len(df)):
            print("    " + "  ".join(f"{c} {run['frames'][c][i]:.4f}" for c in run["frames"]), flush=True)
    return result


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--dims", type=int, nargs="*", default=[2, 3], choices=[2, 3], help="settled problems (none: --dims alone)"
    )
    ap.add_argument("--particles2", type=int, default=6000)
    ap.add_argument("--particles3", type=int, default=1000)
    ap.add_argument("--steps", type=int, default=5)
    ap.add_argument("--warmup", type=int, default=80)
    ap.add_argument("--targets", type=float, nargs="+", default=[1e-3, 1e-4, 1e-5])
    ap.add_argument("--max-sweeps", type=int, default=100000, help="sweep / iteration cap of one solve")
    ap.add_argument("--repeat", type=int, default=2, help="time each solve as the best of this many")
    ap.add_argument("--study", action="store_true", help="the 3D convergence study instead of the comparison")
    ap.add_argument("--study-sweeps", type=int, default=20000)
    ap.add_argument("--study-mu", type=float, nargs="*", default=[0.0, 0.1, 0.2, 0.3, 0.4])
    ap.add_argument("--shear-particles", type=int, default=500, help="study: a triaxial shear step (0: none)")
    ap.add_argument("--shear-steps", type=int, default=200)
    ap.add_argument(
        "--shear-compare",
        type=int,
        nargs="*",
        help="also compare the solvers on a warm-started triaxial shear step of each of these many spheres",
    )
    ap.add_argument("--triaxial-compare", type=int, default=0, help="spheres of a triaxial run per solver (0: none)")
    ap.add_argument("--triaxial-steps", type=int, default=400)
    ap.add_argument("--triaxial-every", type=int, default=50)
    ap.add_argument("--triaxial-cap", type=int, default=2000)
    ap.add_argument("--triaxial-solvers", nargs="+", default=["nlgs", "hybrid"])
    ap.add_argument("--json", help="write the results (triaxial comparison, solver tables) to this JSON file")
    args = ap.parse_args(argv)
    if args.triaxial_compare:
        result = triaxial_compare(args)
        if args.json:
            with open(args.json, "w") as fh:
                json.dump(result, fh, indent=1)
        return
    if args.study:
        study(args)
        return
    tables, records = [], []
    for dim in args.dims:
        out, W, q, mu, geo, dt = run_problem(dim, args.particles2 if dim == 2 else args.particles3, args)
        out["targets"] = args.targets
        tables.append(table(out, W, q, mu, geo, dt))
        records.append(summary(out))
    for n in args.shear_compare or []:
        out, W, q, mu, geo, dt = run_shear(n, args)
        out["targets"] = args.targets
        tables.append(table(out, W, q, mu, geo, dt))
        records.append(summary(out))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({"argv": sys.argv[1:] if argv is None else list(argv), "problems": records}, fh, indent=1)
    print("\n" + "\n\n".join(tables))
    print(
        "\nratio = Siconos time / our time to reach the target (cold starts); resid: natural-map residual / |q| of "
        "the solution used, (own): Siconos' error (scaled by max(|q|, |r|, |u|)); du, dr, dSigma: relative "
        "differences of u = W r + q, r and sum l (x) f between the two solutions"
    )


if __name__ == "__main__":
    main(sys.argv[1:])
