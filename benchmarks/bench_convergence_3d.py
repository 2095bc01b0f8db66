"""What a converged 3D triaxial step costs: sweeps per step without a cap, their spread, and the sweep's price.

Run:  python benchmarks/bench_convergence_3d.py [--n 2000] [--warm-steps 300] [--steps 40]
                                              [--orders 6] [--json reference_data/nscd/convergence_3d_2000.json]

The sample is ``validate_nscd.py``'s 3D one at another seed: ``n`` spheres
(radii uniform in [r, 2r]), compacted without friction (dense route, at most
3,000 steps), then sheared triaxially with mu = 0.5, I = 2e-3, dt = 0.04 and
a 2,000-sweep cap for ``--warm-steps`` steps.  From that state (the same one
for every part):

1. **Sweeps per step without a cap.**  ``--steps`` further steps with a cap
   of 30,000 for ``solver="nlgs"`` and ``solver="hybrid"`` (LMGC90's
   tolerance 1.666e-4, its test every 10 sweeps): mean, median, 90th and 95th
   percentiles and the largest count of sweeps (plus APGD iterations for the
   hybrid), CPU seconds per step, and the CPU time of a 30% run extrapolated
   (``0.3 / (I dt)`` steps at the mean CPU per step).  The percentiles say
   which cap leaves fewer than 5% of the steps capped.
2. **The sweep order.**  The next step's Gauss–Seidel problem (captured, warm
   started) solved to LMGC90's tolerance with the step's own random order,
   ``--orders`` other random orders, and orders by pair key, by contact
   height, by normal force: the sweeps each needs.
3. **The price of a sweep.**  Nanoseconds per contact and sweep of the
   kernel on that problem with the convergence test every sweep, every 10
   sweeps and never (best of 3 runs of 1,000 sweeps).

CPU seconds (``time.process_time``) throughout, so that the figures hold on a
loaded machine; state the load beside them.  Recorded in
``reference_data/nscd/convergence_3d_2000.{json,txt}`` and read in the
README's "3D validation".
"""

from __future__ import annotations

import argparse
import copy
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
CAP = 30000


def prepare(n: int, warm_steps: int, seed: int):
    """The dense sample of ``n`` spheres sheared ``warm_steps`` steps (see the module docstring)."""
    from granfabric.nscd.protocols import compact, triaxial

    prep = compact(
        n, 3, route="dense", mu_s=0.5, rng=np.random.default_rng(seed), dt=0.05, max_steps=3000,
        on_nonconvergence="ignore",
    )  # fmt: skip
    prep.sim.dt, prep.sim.max_iter = 0.04, 2000
    for _ in triaxial(
        prep, inertial=2e-3, max_strain=0.3, every=10**9, max_steps=warm_steps, on_nonconvergence="ignore"
    ):
        pass
    return prep


def uncapped(prep, solver: str, steps: int) -> dict:
    """``steps`` steps from ``prep`` (a copy) with ``solver`` and the 30,000 cap: the sweeps' distribution."""
    from granfabric.nscd.protocols import triaxial

    prep = copy.deepcopy(prep)
    h0 = len(prep.sim.history)
    t = time.process_time()
    for _ in triaxial(
        prep, inertial=2e-3, max_strain=0.3, every=10**9, max_steps=steps, on_nonconvergence="ignore",
        solver=solver, max_iter=CAP, sweep_check_every=10,
    ):  # fmt: skip
        pass
    cpu = time.process_time() - t
    hist = prep.sim.history[h0:]
    its = np.array([i.iterations for i in hist])
    per_step = cpu / len(hist)
    return {
        "solver": solver,
        "steps": len(hist),
        "cpu_per_step": per_step,
        "sweeps_mean": float(its.mean()),
        "sweeps_median": float(np.median(its)),
        "sweeps_p90": float(np.percentile(its, 90)),
        "sweeps_p95": float(np.percentile(its, 95)),
        "sweeps_max": int(its.max()),
        "capped": int(sum(i.capped for i in hist)),
        "residual_median": float(np.median([i.residual for i in hist])),
        "cpu_30pct_run_s": per_step * 0.3 / (2e-3 * 0.04),
    }


def capture(prep):
    """The Gauss–Seidel arguments of the next step from ``prep`` (a copy), warm start applied."""
    from bench_nscd import capturing_gauss_seidel

    from granfabric.nscd.protocols import triaxial

    prep = copy.deepcopy(prep)
    with capturing_gauss_seidel() as got:
        for _ in triaxial(prep, inertial=2e-3, max_strain=0.3, every=10**9, max_steps=1, on_nonconvergence="ignore"):
            pass
    return got["args"], prep.sim.x.copy()


#: positions in the arguments of granfabric.nscd._kernels.gauss_seidel
ARG_ORDER, ARG_TOL, ARG_MAX_ITER, ARG_CHECK_EVERY = 1, 20, 22, 23


def _solve(args, order=None, check_every=10, max_iter=CAP, tol=None):
    from granfabric.nscd import _kernels as K

    a = [x.copy() if isinstance(x, np.ndarray) else x for x in args]
    if order is not None:
        a[ARG_ORDER] = np.ascontiguousarray(order, dtype=np.int64)
    if tol is not None:
        a[ARG_TOL] = tol
    a[ARG_MAX_ITER], a[ARG_CHECK_EVERY] = max_iter, check_every
    t = time.process_time()
    st = K.gauss_seidel(*a)
    return int(st[0]), bool(st[1]), time.process_time() - t


def orders(args, x, n_random: int, seed: int) -> list[dict]:
    """Sweeps to LMGC90's tolerance on the captured problem for each sweep order."""
    c1, c2, nrm, P = args[2], args[3], args[4], args[11]
    nc = c1.size
    other = np.where(c2 >= 0, np.maximum(c2, 0), c1)
    height = 0.5 * (x[c1, 2] + x[other, 2])
    rng = np.random.default_rng(seed)
    cases = [("the step's random order", args[1])]
    cases += [(f"random order {k + 1}", rng.permutation(nc)) for k in range(n_random)]
    cases += [
        ("by pair key", np.arange(nc)),
        ("by height, top first", np.argsort(-height, kind="stable")),
        ("by height, bottom first", np.argsort(height, kind="stable")),
        ("strongest normal impulse first", np.argsort(-np.einsum("ij,ij->i", P, nrm), kind="stable")),
    ]
    out = []
    for name, o in cases:
        sweeps, ok, cpu = _solve(args, o)
        out.append({"order": name, "sweeps": sweeps, "converged": ok, "cpu_s": cpu})
    return out


def sweep_price(args) -> dict:
    """Nanoseconds per contact and sweep, the convergence test every 1, 10 and no sweep (best of 3 runs of 1,000 sweeps)."""
    nc = args[2].size
    _solve(args, max_iter=2, check_every=1, tol=1e-300)  # compiled
    price = {}
    for label, every in (("every sweep", 1), ("every 10 sweeps", 10), ("never", 10**9)):
        best = min(_solve(args, max_iter=1000, check_every=every, tol=1e-300)[2] for _ in range(3))
        price[label] = best / 1000 / nc * 1e9
    return price


def report(res: dict) -> str:
    lines = [
        f"# python benchmarks/bench_convergence_3d.py --n {res['n']} --warm-steps {res['warm_steps']} "
        f"--steps {res['steps']} --orders {res.get('orders_random', 6)} --seed {res.get('seed', 1)} "
        f"(CPU seconds; load {res['load_start']:.1f} at the start, "
        f"{res['load_end']:.1f} at the end)",
        f"sample: {res['n']} spheres, dense, {res['warm_steps']} shear steps into the triaxial test; "
        f"{res['contacts']} candidate contacts in the captured step",
        "",
        "1. sweeps per step without a cap (30,000), LMGC90 tol 1.666e-4 tested every 10 sweeps:",
    ]
    for u in res["uncapped"]:
        lines.append(
            f"  {u['solver']:7s} mean {u['sweeps_mean']:,.0f}  median {u['sweeps_median']:,.0f}  "
            f"p90 {u['sweeps_p90']:,.0f}  p95 {u['sweeps_p95']:,.0f}  max {u['sweeps_max']:,}  "
            f"capped {u['capped']}/{u['steps']}  CPU {u['cpu_per_step']:.2f} s/step -> a 30% run "
            f"{u['cpu_30pct_run_s'] / 60:.0f} CPU-min"
        )
    lines += ["", "2. sweeps to LMGC90's tolerance on the captured step, by sweep order:"]
    for o in res["orders"]:
        lines.append(f"  {o['order']:32s} {o['sweeps']:7,d}{'' if o['converged'] else ' (cap)'}  {o['cpu_s']:.2f} s")
    rnd = [o["sweeps"] for o in res["orders"] if "random" in o["order"]]
    lines.append(f"  random orders: {min(rnd):,} to {max(rnd):,} sweeps ({max(rnd) / min(rnd):.1f}x)")
    lines += ["", "3. ns per contact and sweep:"]
    lines += [f"  convergence test {k:16s} {v:.1f}" for k, v in res["sweep_price"].items()]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=2000)
    ap.add_argument("--warm-steps", type=int, default=300)
    ap.add_argument("--steps", type=int, default=40)
    ap.add_argument("--orders", type=int, default=6, help="random sweep orders beside the step's own")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--json", help="write the results here (and the text beside it, .txt)")
    args = ap.parse_args(argv)
    import os

    res = {
        "n": args.n,
        "warm_steps": args.warm_steps,
        "steps": args.steps,
        "orders_random": args.orders,
        "seed": args.seed,
        "load_start": os.getloadavg()[0],
    }
    prep = prepare(args.n, args.warm_steps, args.seed)
    res["uncapped"] = [uncapped(prep, s, args.steps) for s in ("nlgs", "hybrid")]
    kargs, x = capture(prep)
    res["contacts"] = int(kargs[2].size)
    res["orders"] = orders(kargs, x, args.orders, args.seed)
    res["sweep_price"] = sweep_price(kargs)
    res["load_end"] = os.getloadavg()[0]
    text = report(res)
    print(text, end="")
    if args.json:
        out = Path(args.json)
        out.write_text(json.dumps(res, indent=1) + "\n")
        out.with_suffix(".txt").write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
