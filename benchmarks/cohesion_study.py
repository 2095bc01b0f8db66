"""Adhesion study (issue 14): biaxial tests of cohesive disks and a Mohr-Coulomb fit.

Run:  python benchmarks/cohesion_study.py simulate [--n 600] [--strain 0.3] [--inertial 2e-3] [--etas 0,0.1,0.3,1]
                 [--fc 0.3,0.1] [--pressures 1,2,4] [--only CASE,...] [--prep FILE] [--scale-dt] [-w DIR]
      python benchmarks/cohesion_study.py analyse [-w DIR ...] [--fc 0.3,0.1,0] [--blocks 5] [--label TEXT]
                 [-o reference_data/nscd] [--name N]
      python benchmarks/cohesion_study.py scaling [--n 300] [--etas 0.25] [--pressures 2,4] [--prep FILE]
      python benchmarks/cohesion_study.py readme [--name N]

(the commands that made ``reference_data/nscd/cohesion_*`` are in
``reference_data/nscd/README.md``).

``simulate`` compacts one sample of ``n`` polydisperse disks (radii uniform
in [r, 2r], dense route, ``p = 1``, ``mu_s = 0.5``, frictionless walls;
pickled to ``--prep`` and read from it when the file exists) and shears
copies of it biaxially (:func:`granfabric.nscd.protocols.biaxial`)
with the cohesive law switched on at the start of the shear, at the
cohesion numbers ``eta = f_c / (sigma3 <d>)`` of ``--etas`` under
``sigma3 = 1``, and at each fixed adhesion force ``f_c = fc <d>`` of
``--fc`` under the confining stresses of ``--pressures`` (``eta = fc /
sigma3``, for the Mohr-Coulomb fits); the case names are
``eta<eta>_s<sigma3>``.  With ``--scale-dt`` the time step and the
warm-start impulses of a run at ``sigma3`` are scaled to it
(:func:`_scale_to`; without it the time step is the prepared sample's
whatever ``sigma3``, as in :func:`~granfabric.nscd.protocols.biaxial`).  Every
frame goes to ``DIR/<case>/`` (format ``nscd``), with a log of timings.

``analyse`` reads the frames back (also from runs stopped early, and from
``granfabric reproduce``'s ``runs/adhesion_2d``, see :func:`_load`) and,
over the last ``--window`` share of
each run's frames (the stationary tail; the window is printed), computes:
q/p (Love-Weber) and its decomposition 1/2(a + a_n + a_t) (signed normal
forces), z, the share of tensile contacts and the angle between their
privileged direction (the major eigenvector of their fabric tensor, and
the major tension of their partial stress) and the major principal stress
direction (averaged over the frames; 90 degrees = the extension
direction), the partial stresses of the tensile,
weak compressive and strong networks
(:func:`granfabric.networks.signed_networks`), and, for each ``--fc``, a
Mohr-Coulomb fit (:func:`granfabric.stress.mohr_coulomb_fit`) over
``--pressures`` of the wall stresses of the tails, each state entering as
``--blocks`` block means of its window so that the standard errors come
from the window's fluctuations (:func:`_mohr_coulomb`: the state at
``sigma3 = s`` is the run at ``eta = fc / s``, scaled when it was sheared
at another ``sigma3``; ``--fc 0`` the cohesionless reference).  It writes
``<name>.csv``/``.json``/``.md`` (``--name``, default ``cohesion_study``)
to the output directory and prints the markdown tables.

``scaling`` checks the pressure scaling that lets runs at ``sigma3 = 1``
stand for the others (:func:`scaling`); ``readme`` rewrites the README's
generated Adhesion block and its two figures from the committed
``<name>.json`` and ``cohesion_scaling.json`` (:func:`readme_section`,
:func:`draw_figures`).
"""

from __future__ import annotations

import argparse
import copy
import json
import sys
import time
from pathlib import Path

import numpy as np


def _cases(args):
    cases = [(f"eta{eta:g}_s1", eta, 1.0) for eta in args.etas]
    for fc in args.fc:
        for s3 in args.pressures:
            eta = fc / s3
            name = f"eta{eta:g}_s{s3:g}"
            if all(c[0] != name for c in cases):
                cases.append((name, eta, s3))
    return cases


def simulate(args):
    from granfabric.nscd.frames import write_frames
    from granfabric.nscd.protocols import biaxial

    work = Path(args.workdir)
    work.mkdir(parents=True, exist_ok=True)
    prep, log = _prepare(args)
    for name, eta, s3 in _cases(args):
        if args.only and name not in args.only:
            continue
        run = copy.deepcopy(prep)
        run.sim.max_iter = args.max_iter
        if args.scale_dt:
            _scale_to(run, prep, s3)
        t1 = time.perf_counter()
        frames = biaxial(
            run,
            sigma3=s3,
            inertial=args.inertial,
            max_strain=args.strain,
            every=args.every,
            cohesion=eta,
            on_nonconvergence="ignore",
        )
        written = list(write_frames(frames, work / name))
        n = len(written)
        m = written[-1].metadata
        log["runs"][name] = {
            "eta": eta,
            "sigma3": s3,
            "f_c": m["cohesion_force"],
            "frames": n,
            "seconds": time.perf_counter() - t1,
            "final_strain": m["axial_strain"],
            "d_mean": m["d_mean"],
            "dt": run.sim.dt,
            "steps": run.sim.step_count - prep.sim.step_count,
        }
        print(f"{name}: {n} frames, q/p walls {m['q_over_p_walls']:.3f} ({time.perf_counter() - t1:.0f} s)", flush=True)
        (work / "log.json").write_text(json.dumps(log, indent=1))


def _scale_to(run, prep, s3):
    """Scale a copy of the prepared sample (at p = 1) to the confining stress ``s3``.

    The time step becomes ``dt / sqrt(s3)`` (the prepared sample's ``0.02 <d> sqrt(rho / p)`` in units of
    ``<d> sqrt(rho / s3)``) and the stored impulses, the next step's warm start, those of the forces times ``s3``
    (setting ``dt`` already rescales them by ``h_new / h_old``); the velocities are zero after the compaction.
    """
    run.sim.dt = prep.sim.dt / np.sqrt(s3)
    run.sim.P = run.sim.P * s3


def scaling(args):
    """Check the pressure scaling: a test at ``(f_c, sigma3)`` against one at ``(f_c / sigma3, 1)``.

    With rigid particles the only dimensionless groups are ``mu``, ``I``,
    ``eta = f_c / (sigma3 <d>)`` and the time step in units of
    ``<d> sqrt(rho / sigma3)``.  For each ``s`` of ``--pressures`` (other
    than 1) and each ``eta`` of ``--etas`` the script shears copies of the
    same prepared sample at ``(eta, sigma3 = s)`` twice - with the time step
    scaled to ``dt / sqrt(s)`` and the warm-start impulses to forces times
    ``s`` (:func:`_scale_to`), and with the unscaled ``dt`` and impulses of the
    prepared sample (what :func:`~granfabric.nscd.protocols.biaxial` does) - and
    compares both, frame by frame, with the run at ``(eta, sigma3 = 1)``:
    the largest particle displacement between the runs (in ``<d>``; frames
    compared by index, which is the same strain only with the scaled time
    step), the largest difference of the window-averaged wall stresses
    divided by ``s`` (in ``sigma3``), and each run's mean ``q/p`` of the
    walls over its frames beyond half the axial strain (with the standard
    deviation of those frames' values in the reference run).  Writes ``<name>.json`` and prints a markdown table.
    """
    from granfabric.nscd.protocols import biaxial

    prep, _ = _prepare(args)

    def shear(eta, s3, scale):
        run = copy.deepcopy(prep)
        run.sim.max_iter = args.max_iter
        if scale:
            _scale_to(run, prep, s3)
        t0 = time.perf_counter()
        frames = list(
            biaxial(
                run,
                sigma3=s3,
                inertial=args.inertial,
                max_strain=args.strain,
                every=args.every,
                cohesion=eta,
                on_nonconvergence="ignore",
            )
        )
        x = np.array([fr.particles.position for fr in frames])
        sw = np.array([fr.metadata["wall_stress_window"] for fr in frames]) / s3
        qp = np.array([fr.metadata["q_over_p_walls"] for fr in frames])
        strain = np.array([fr.metadata["axial_strain"] for fr in frames])
        return {"x": x, "s": sw, "qp": qp, "strain": strain, "seconds": time.perf_counter() - t0}

    rows = []
    for eta in args.etas:
        ref = shear(eta, 1.0, False)
        for s3 in args.pressures:
            if s3 == 1.0:
                continue
            for scale in (True, False):
                other = shear(eta, s3, scale)
                k = min(len(ref["x"]), len(other["x"]))
                dx = np.abs(other["x"][:k] - ref["x"][:k]).max(axis=(1, 2)) / prep.sim.r.mean() / 2
                ds = np.abs(other["s"][:k] - ref["s"][:k]).max(axis=1)
                same = np.flatnonzero(dx > 0)
                half = args.strain / 2  # q/p of the walls from each run's frames beyond half the strain
                rows.append(
                    {
                        "eta": eta,
                        "sigma3": s3,
                        "f_c": eta * s3,
                        "dt_scaled": scale,
                        "frames": [len(ref["x"]), len(other["x"])],
                        "first_frame_differing": int(same[0]) if same.size else None,
                        "strain_first_differing": float(ref["strain"][same[0]]) if same.size else None,
                        "max_dx_first_frame": float(dx[0]),
                        "max_dx_last_frame": float(dx[k - 1]),
                        "max_dstress_over_s3": float(ds.max()),
                        "qp_ref_second_half": float(ref["qp"][ref["strain"] >= half].mean()),
                        "qp_other_second_half": float(other["qp"][other["strain"] >= half].mean()),
                        "qp_ref_std_second_half": float(ref["qp"][ref["strain"] >= half].std()),
                        "seconds": [ref["seconds"], other["seconds"]],
                    }
                )
                print(json.dumps(rows[-1]), flush=True)
    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    meta = {"n": args.n, "inertial": args.inertial, "strain": args.strain, "every": args.every, "seed": args.seed}
    (out / f"{args.name}.json").write_text(json.dumps({"settings": meta, "pairs": rows}, indent=1) + "\n")
    md = [
        "| (f_c, sigma3) vs (f_c/sigma3, 1) | dt | first frame differing (strain) | max dx/<d> last frame "
        "| max d(sigma)/sigma3 | q/p second half |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        first = (
            "none"
            if r["first_frame_differing"] is None
            else (f"{r['first_frame_differing']} ({r['strain_first_differing']:.4f})")
        )
        md.append(
            f"| ({r['f_c']:g}, {r['sigma3']:g}) vs ({r['eta']:g}, 1) | "
            f"{'dt/sqrt(sigma3)' if r['dt_scaled'] else 'dt (unscaled)'} | {first} | "
            f"{r['max_dx_last_frame']:.2e} | {r['max_dstress_over_s3']:.2e} | "
            f"{r['qp_other_second_half']:.3f} vs {r['qp_ref_second_half']:.3f} (sd {r['qp_ref_std_second_half']:.3f}) |"
        )
    text = "\n".join(md) + "\n"
    (out / f"{args.name}.md").write_text(text)
    print(text)


def _prepare(args):
    """The compacted sample (dense route, p = 1, seed ``--seed``), from ``--prep`` when that file exists."""
    import pickle

    from granfabric.nscd.protocols import compact

    t0 = time.perf_counter()
    cached = args.prep and Path(args.prep).exists()
    if cached:
        with open(args.prep, "rb") as fh:
            prep, seconds = pickle.load(fh)
    else:
        prep = compact(
            args.n, 2, route="dense", mu_s=0.5, rng=np.random.default_rng(args.seed), on_nonconvergence="ignore"
        )
        seconds = time.perf_counter() - t0
        if args.prep:
            with open(args.prep, "wb") as fh:
                pickle.dump((prep, seconds), fh)
    if len(prep.sim.r) != args.n:
        sys.exit(f"{args.prep} holds {len(prep.sim.r)} disks, not --n {args.n}")
    log = {"n": args.n, "seconds_compaction": seconds, "static": bool(prep.static), "runs": {}}
    log["compaction_steps"] = int(prep.steps)
    log["scale_dt"] = bool(args.scale_dt)
    print(
        f"compaction: static={prep.static} steps={prep.steps} ({seconds:.0f} s{', cached' if cached else ''})",
        flush=True,
    )
    return prep, log


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("mode", choices=("simulate", "analyse", "scaling", "readme"))
    ap.add_argument("--n", type=int, default=600)
    ap.add_argument("--strain", type=float, default=0.3)
    ap.add_argument("--inertial", type=float, default=2e-3)
    ap.add_argument("--every", type=int, default=50)
    ap.add_argument("--max-iter", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--etas", type=lambda s: [float(v) for v in s.split(",")], default=[0.0, 0.1, 0.3, 1.0])
    ap.add_argument(
        "--fc",
        type=lambda s: [float(v) for v in s.split(",") if v],
        default=[0.3, 0.1],
        help="f_c / <d> of the Mohr-Coulomb runs (one fit each)",
    )
    ap.add_argument("--pressures", type=lambda s: [float(v) for v in s.split(",")], default=[1.0, 2.0, 4.0])
    ap.add_argument("--only", type=lambda s: s.split(","), default=None)
    ap.add_argument("--prep", default=None, help="pickle of the compacted sample: read if it exists, else written")
    ap.add_argument(
        "--scale-dt",
        action="store_true",
        help="time step 0.02 <d> sqrt(rho / sigma3) (the prepared sample's, scaled by the confining stress)",
    )
    ap.add_argument("--window", type=float, default=0.4, help="share of the last frames averaged")
    ap.add_argument("--blocks", type=int, default=5, help="blocks of each window for the Mohr-Coulomb errors")
    ap.add_argument("--load", default="not recorded", help="the machine load during the runs (for the README)")
    ap.add_argument(
        "--label",
        default="dense preparation at p = 1, friction 0 while compacting, seed 1",
        help="how the runs' sample was prepared (for the README block)",
    )
    ap.add_argument("-w", "--workdir", action="append", help="work directory (repeat: analyse reads several)")
    ap.add_argument("-o", "--output", default="reference_data/nscd")
    ap.add_argument("--name", default="cohesion_study", help="stem of the files analyse writes")
    args = ap.parse_args(argv)
    if not args.workdir:
        args.workdir = ["cohesion_runs"]
    if args.mode == "simulate":
        args.workdir = args.workdir[0]
    if args.mode == "simulate":
        simulate(args)
    elif args.mode == "scaling":
        scaling(args)
    elif args.mode == "readme":
        readme(args)
    else:
        analyse(args)
    return 0


def _load(workdirs):
    """Every run directory under the work directories, with its log entry.

    A work directory without ``log.json`` (a ``simulate`` stopped before its
    runs ended: the log is written at the end of each run; or the
    ``runs/<experiment>`` directory of ``granfabric reproduce``, whose runs
    keep their frames in ``<run>/frames``) is read from its frames: each
    run's entry is rebuilt from the metadata of its first and last frames,
    with ``partial: true`` and ``seconds`` the wall time between the first
    and the last frame file (one frame interval short); a finished
    ``reproduce`` run (``result.json`` beside its frames) has ``partial:
    false`` and its own ``seconds_shear``.
    """
    from granfabric.nscd.frames import read_frame

    runs = {}
    for w in workdirs:
        w = Path(w)
        if (w / "log.json").exists():
            log = json.loads((w / "log.json").read_text())
            for name, info in log["runs"].items():
                runs[name] = (w / name, info, log)
            continue
        for d in sorted(x for x in w.iterdir() if x.is_dir()):
            if (d / "frames").is_dir():  # a granfabric reproduce run directory
                d = d / "frames"
            files = sorted(d.glob("frame_*.npz"))
            if not files:
                continue
            first, last = read_frame(files[0]).metadata, read_frame(files[-1]).metadata
            info = {
                "eta": first["cohesion_number"],
                "sigma3": first["sigma3"],
                "f_c": first["cohesion_force"],
                "frames": len(files),
                "seconds": files[-1].stat().st_mtime - files[0].stat().st_mtime,
                "partial": True,
                "final_strain": last["axial_strain"],
                "d_mean": first["d_mean"],
                "dt": first["dt"],
            }
            done = d.parent / "result.json"
            if d.name == "frames" and done.exists():  # a finished reproduce run: its own shear time
                info.update(seconds=json.loads(done.read_text())["seconds_shear"], partial=False)
            name = d.parent.name if d.name == "frames" else d.name
            runs[name] = (d, info, {"n": len(read_frame(files[0]).particles), "runs": {name: info}})
    return runs


def _analyse_run(path, window, blocks=1):
    from granfabric import networks
    from granfabric.nscd.frames import read_frames
    from granfabric.series import analyze_series

    frames = list(read_frames(path))
    start = int((1 - window) * len(frames))
    tail = frames[start:]
    df = analyze_series(tail, errors="nan", progress=False)
    sn = [networks.signed_networks(fr) for fr in tail]
    walls = np.array([fr.metadata["wall_stress_window"] for fr in tail])  # (K, 2): lateral x, axial y

    def mean(col):
        return float(np.nanmean(df[col].to_numpy(float)))

    def net(attr, k):
        return float(np.mean([getattr(s, attr)[k] for s in sn]))

    def net_angle(attr, k):
        vals = [getattr(s, attr)[k] for s in sn if s.defined[k]]
        return float(np.degrees(np.mean(vals))) if vals else float("nan")

    out = {
        "frames": len(frames),
        "d_mean": float(tail[0].metadata["d_mean"]),
        "window_start_strain": float(tail[0].metadata["axial_strain"]),
        "inertial_nominal": float(tail[0].metadata["inertial_number_nominal"]),
        "final_strain": float(frames[-1].metadata["axial_strain"]),
        "q_over_p": mean("q_over_p"),
        "half_sum": 0.5 * (mean("a") + mean("a_n") + mean("a_t")),
        "a": mean("a"),
        "a_n": mean("a_n"),
        "a_t": mean("a_t"),
        "q_t_over_q": mean("q_t_over_q"),
        "z_nonrattler": mean("z_nonrattler"),
        "solid_fraction": mean("solid_fraction"),
        "sliding_fraction": mean("sliding_fraction"),
        "q_over_p_walls": float(np.mean([fr.metadata["q_over_p_walls"] for fr in tail])),
        "sigma_lateral": float(walls[:, 0].mean()),
        "sigma_axial": float(walls[:, 1].mean()),
        "blocks": [blk.mean(axis=0)[::-1].tolist() for blk in np.array_split(walls, min(blocks, len(walls)))],
        "mean_gs_iterations": float(np.mean([fr.metadata["solver_mean_iterations"] for fr in frames])),
        "capped_share": float(np.mean([fr.metadata["solver_capped_share"] for fr in frames])),
    }
    for k, name in enumerate(("tensile", "weak", "strong")):
        out[f"{name}_fraction"] = net("fraction", k)
        out[f"{name}_p_share"] = net("p_share", k)
        out[f"{name}_q_over_p"] = net("q_over_p", k)
        out[f"{name}_fabric_angle_deg"] = net_angle("fabric_angle", k)
        out[f"{name}_stress_angle_deg"] = net_angle("stress_angle", k)
        out[f"{name}_a"] = net("a", k)
    return out


ROWS = [
    ("q/p (Love-Weber)", "q_over_p", "{:.3f}"),
    ("1/2 (a + a_n + a_t)", "half_sum", "{:.3f}"),
    ("a", "a", "{:.3f}"),
    ("a_n", "a_n", "{:.3f}"),
    ("a_t", "a_t", "{:.3f}"),
    ("q_t/q", "q_t_over_q", "{:.3f}"),
    ("z (non-rattler)", "z_nonrattler", "{:.2f}"),
    ("solid fraction", "solid_fraction", "{:.4f}"),
    ("tensile contacts (share)", "tensile_fraction", "{:.3f}"),
    ("tensile fabric direction vs major stress direction (deg; 90 = extension)", "tensile_fabric_angle_deg", "{:.0f}"),
    ("tensile network's major tension vs major stress direction (deg)", "tensile_stress_angle_deg", "{:.0f}"),
    ("tensile network: a (signed along the major direction)", "tensile_a", "{:.3f}"),
    ("tensile network: p share, q/p", ("tensile_p_share", "tensile_q_over_p"), "{:.3f}, {:.3f}"),
    ("weak compressive (0 <= f_n < <f_n>): share of contacts", "weak_fraction", "{:.3f}"),
    ("weak compressive: p share, q/p", ("weak_p_share", "weak_q_over_p"), "{:.3f}, {:.3f}"),
    ("weak compressive network: a (signed along the major direction)", "weak_a", "{:.3f}"),
    ("strong: p share, q/p", ("strong_p_share", "strong_q_over_p"), "{:.3f}, {:.3f}"),
    ("sliding contacts (shifted Coulomb)", "sliding_fraction", "{:.3f}"),
    ("mean Gauss-Seidel sweeps per step", "mean_gs_iterations", "{:.0f}"),
]


def _fmt(res, key, fmt):
    keys = key if isinstance(key, tuple) else (key,)
    vals = [res.get(k) for k in keys]
    if any(v is None or v != v for v in vals):
        return "-"
    return fmt.format(*vals)


def _eta_row(results):
    """The runs of the tables, by eta: per eta the run at sigma3 closest to 1 (within 5%), sorted by eta.

    ``granfabric reproduce`` shears at the prepared sample's mean wall stress (1 to about 1e-3).
    """
    best = {}
    for r in results.values():
        if abs(r["sigma3"] - 1.0) < 0.05 and (
            r["eta"] not in best or abs(r["sigma3"] - 1) < abs(best[r["eta"]]["sigma3"] - 1)
        ):
            best[r["eta"]] = r
    return [best[e] for e in sorted(best)]


def _mohr_coulomb(results, fc, pressures):
    """The Mohr-Coulomb fit at ``f_c = fc <d>`` over the confining stresses ``pressures``, or None (< 2 states).

    The state at ``sigma3 = s`` is the run at ``eta = fc / s``: the one sheared at ``sigma3 = s`` when there is
    one, else one at another ``sigma3_run`` with its stresses times ``s / sigma3_run`` (rigid particles, time
    step in units of ``<d> sqrt(rho / sigma3)``: the same test, see ``scaling``).  The fit
    (:func:`granfabric.stress.mohr_coulomb_fit`) takes every block mean of every state's window, so that its
    standard errors come from the window's fluctuations (block to block) as well as from the misfit of the line.
    """
    from granfabric.stress import mohr_coulomb_fit

    chosen = []
    for s3 in pressures:
        cands = [r for r in results.values() if abs(r["eta"] - fc / s3) < 1e-9]
        if not cands:
            continue
        direct = [r for r in cands if r["sigma3"] == s3]
        r = direct[0] if direct else min(cands, key=lambda r: r["sigma3"])
        chosen.append((s3, r, s3 / r["sigma3"]))
    if len(chosen) < 2:
        return None
    pts = np.concatenate([np.asarray(r["blocks"]) * k for _, r, k in chosen])
    fit = mohr_coulomb_fit(pts)
    d_mean = float(chosen[0][1]["d_mean"])
    f_c = fc * d_mean
    ratio = fit.c / (f_c / d_mean) if fc > 0 else None
    return {
        "f_c": f_c,
        "d_mean": d_mean,
        "sigma3": [s3 for s3, _, _ in chosen],
        "cases": [r["case"] for _, r, _ in chosen],
        "stress_scale": [k for _, _, k in chosen],
        "sigma_axial": [r["sigma_axial"] * k for _, r, k in chosen],
        "sigma_lateral": [r["sigma_lateral"] * k for _, r, k in chosen],
        "n_states": int(fit.n_states),
        "blocks_per_state": [len(r["blocks"]) for _, r, _ in chosen],
        "c": fit.c,
        "c_stderr": fit.c_stderr,
        "phi_deg": float(np.degrees(fit.phi)),
        "phi_stderr_deg": float(np.degrees(fit.phi_stderr)),
        "c_over_fc_per_d": ratio,
        "c_over_fc_per_d_stderr": fit.c_stderr / (f_c / d_mean) if fc > 0 else None,
        "c_resolved": bool(fit.c_stderr > 0 and abs(fit.c) > 2 * fit.c_stderr),
        "residual": fit.residual,
    }


def analyse(args):
    runs = _load(args.workdir)
    results = {}
    for name, (path, info, log) in sorted(runs.items(), key=lambda kv: (kv[1][1]["sigma3"], kv[1][1]["eta"])):
        t0 = time.perf_counter()
        res = _analyse_run(path, args.window, args.blocks)
        res.update(info)
        res["n"] = log["n"]
        res["case"] = name
        results[name] = res
        print(f"{name}: analysed in {time.perf_counter() - t0:.0f} s", file=sys.stderr, flush=True)
    at1 = _eta_row(results)
    fits = [fit for fc in args.fc if (fit := _mohr_coulomb(results, fc, args.pressures)) is not None]
    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    settings = {
        "window": args.window,
        "blocks": args.blocks,
        "pressures": args.pressures,
        "label": args.label,
        "load": args.load,
    }
    doc = {"settings": settings, "runs": results, "mohr_coulomb": fits}
    (out / f"{args.name}.json").write_text(json.dumps(doc, indent=1) + "\n")
    cols = sorted({k for r in results.values() for k in r})
    lines = ["case," + ",".join(cols)]
    for name, r in results.items():
        lines.append(name + "," + ",".join(str(r.get(k, "")) for k in cols))
    (out / f"{args.name}.csv").write_text("\n".join(lines) + "\n")
    at1.sort(key=lambda r: r["eta"])
    md = ["| quantity | " + " | ".join(f"eta = {r['eta']:g}" for r in at1) + " |"]
    md.append("|---|" + "---|" * len(at1))
    for label, key, fmt in ROWS:
        md.append(f"| {label} | " + " | ".join(_fmt(r, key, fmt) for r in at1) + " |")
    if fits:
        md.append("")
        md.append("| f_c | sigma3 (runs) | c | c <d>/f_c | phi_c (deg) | c resolved (c/err > 2) |")
        md.append("|---|---|---|---|---|---|")
        for mc in fits:
            runs_ = ", ".join(
                f"{s3:g}" + ("" if k == 1 else f" ({case} x {k:.4g})")
                for s3, case, k in zip(mc["sigma3"], mc["cases"], mc["stress_scale"], strict=True)
            )
            ratio = (
                "-"
                if mc["c_over_fc_per_d"] is None
                else f"{mc['c_over_fc_per_d']:.3f} ± {mc['c_over_fc_per_d_stderr']:.3f}"
            )
            md.append(
                f"| {mc['f_c']:.3g} | {runs_} | {mc['c']:.4f} ± {mc['c_stderr']:.4f} | {ratio} | "
                f"{mc['phi_deg']:.2f} ± {mc['phi_stderr_deg']:.2f} | {'yes' if mc['c_resolved'] else 'no'} |"
            )
    text = "\n".join(md) + "\n"
    (out / f"{args.name}.md").write_text(text)
    print(text)


# ------------------------------------------------------------------ the README's section and figures
README_BEGIN = "<!-- cohesion:begin"
README_END = "<!-- cohesion:end -->"


def _verdicts(data):
    """The seed's statements (section 6) beside the measurement: (statement, verdict, evidence) rows."""
    at1 = _eta_row(data["runs"])
    r0, rmax = at1[0], at1[-1]
    rows = []
    low = rmax["a"] < r0["a"] and rmax["a_n"] + rmax["a_t"] > r0["a_n"] + r0["a_t"]
    rows.append(
        (
            "strength comes mainly from the force anisotropy; the fabric anisotropy is low, partly inhibited by "
            "adhesion",
            "reproduced" if low else "not reproduced",
            f"eta {r0['eta']:g} -> {rmax['eta']:g}: a {r0['a']:.3f} -> {rmax['a']:.3f}, "
            f"a_n + a_t {r0['a_n'] + r0['a_t']:.3f} -> {rmax['a_n'] + rmax['a_t']:.3f}, "
            f"q/p {r0['q_over_p']:.3f} -> {rmax['q_over_p']:.3f}",
        )
    )
    ang = rmax["tensile_fabric_angle_deg"]
    rows.append(
        (
            "tensile forces lie mainly along the extension direction",
            "reproduced" if ang >= 70 else "not reproduced",
            f"at eta = {rmax['eta']:g} the tensile contacts' fabric points {ang:.0f} deg from the major stress "
            f"direction (90 = extension; within 20 deg counts), their major tension "
            f"{rmax['tensile_stress_angle_deg']:.0f} deg; "
            + ", ".join(f"{r['tensile_fabric_angle_deg']:.0f} deg at eta = {r['eta']:g}" for r in at1[1:-1]),
        )
    )
    fits = [f for f in data["mohr_coulomb"] if f["f_c"] > 0]
    zero = [f for f in data["mohr_coulomb"] if f["f_c"] == 0]
    if fits:
        res_ = [f for f in fits if f["c_resolved"]]
        if len(res_) == len(fits):
            verdict = "reproduced (c resolved, c/err > 2)"
        elif res_:
            verdict = "resolved (c/err > 2) at f_c = " + ", ".join(f"{f['f_c']:.3g}" for f in res_) + " only"
        else:
            verdict = "not resolved"
        ev = "; ".join(
            f"f_c = {f['f_c']:.3g}: c = {f['c']:.3f} +- {f['c_stderr']:.3f}, c/err = {f['c'] / f['c_stderr']:.1f} "
            f"(c <d>/f_c = {f['c_over_fc_per_d']:.3f} +- {f['c_over_fc_per_d_stderr']:.3f})"
            for f in fits
        )
        if zero:
            ev += f"; without adhesion c = {zero[0]['c']:.3f} +- {zero[0]['c_stderr']:.3f}"
        rows.append(
            (
                "adhesion's contribution to strength shows mainly as the Coulomb cohesion c",
                verdict,
                ev,
            )
        )
        if len(fits) >= 2:
            a, b = fits[0], fits[1]
            diff = a["c_over_fc_per_d"] - b["c_over_fc_per_d"]
            err = float(np.hypot(a["c_over_fc_per_d_stderr"], b["c_over_fc_per_d_stderr"]))
            rows.append(
                (
                    "c scales with f_c / <d>",
                    ("consistent" if abs(diff) <= 2 * err else "not proportional")
                    if a["c_resolved"] and b["c_resolved"]
                    else (
                        "not tested: c is unresolved at f_c = "
                        + ", ".join(f"{f['f_c']:.3g}" for f in (a, b) if not f["c_resolved"])
                        + (" (the ratios agree within two errors)" if abs(diff) <= 2 * err else "")
                    ),
                    f"c <d>/f_c differs by {diff:.3f} +- {err:.3f} between f_c = {a['f_c']:.3g} and {b['f_c']:.3g}",
                )
            )
        phis = [f["phi_deg"] for f in fits + zero]
        errs = [f["phi_stderr_deg"] for f in fits + zero]
        rows.append(
            (
                "adhesion has some effect on phi_c through the fabric",
                "phi_c changes" if np.ptp(phis) > 2 * max(errs) else "no change resolved",
                ", ".join(
                    f"{f['phi_deg']:.1f} +- {f['phi_stderr_deg']:.1f} deg at f_c = {f['f_c']:.3g}" for f in fits + zero
                ),
            )
        )
    return rows


def readme_section(data, scaling, rel):
    """The README's generated block (between the markers) from the committed ``analyse`` and ``scaling`` output."""
    at1 = _eta_row(data["runs"])
    r0 = at1[0]
    secs = ", ".join(f"{r['seconds']:.0f}" for r in at1)
    etas = ", ".join(f"{r['eta']:g}" for r in at1)
    out = [
        f"{README_BEGIN} - generated from {rel}.json and {rel.rsplit('/', 1)[0]}/cohesion_scaling.json "
        "by python benchmarks/cohesion_study.py readme; do not edit -->",
        "",
        f"{r0['n']:,} disks (radii uniform in [r, 2r], mu_s = 0.5, frictionless walls; {data['settings']['label']}; "
        f"time step {r0['dt']:g} <d> sqrt(rho/sigma3)), "
        f"biaxial to {r0['final_strain']:.0%} axial strain at I = {r0['inertial_nominal']:g}, the adhesion "
        f"switched on at the start of the shear; averages over the last {data['settings']['window']:.0%} of the "
        f"frames (axial strain {r0['window_start_strain']:.2f}-{r0['final_strain']:.2f}); "
        f"{secs} s of shear per run at load {data['settings'].get('load', 'not recorded')} (eta = {etas}"
        + (
            "; wall time between the first and last frames of runs stopped before their planned strain, which "
            "ended at axial strain " + ", ".join(f"{r['final_strain']:.3f}" for r in at1) + ")."
            if any(r.get("partial") for r in at1)
            else ")."
        ),
        "",
        "| quantity (sigma3 = 1) | " + " | ".join(f"eta = {r['eta']:g}" for r in at1) + " |",
        "|---|" + "---|" * len(at1),
    ]
    for label, key, fmt in ROWS:
        out.append(f"| {label} | " + " | ".join(_fmt(r, key, fmt) for r in at1) + " |")
    out += [
        "",
        "Mohr-Coulomb fits (`stress.mohr_coulomb_fit`) at fixed f_c over sigma3 = 1, 2, 4; the state at sigma3 = s "
        "is the run at eta = f_c/(s <d>) with its stresses times s (the pressure scaling below); each state "
        f"enters as the {data['settings']['blocks']} block means of its window, so the standard errors come from "
        "the window's fluctuations:",
        "",
        "| f_c / <d> | states (run x stress factor) | c | c <d>/f_c | phi_c (deg) | c/err > 2 |",
        "|---|---|---|---|---|---|",
    ]
    for f in data["mohr_coulomb"]:
        runs_ = ", ".join(f"{c} x {k:.4g}" for c, k in zip(f["cases"], f["stress_scale"], strict=True))
        ratio = (
            "-" if f["c_over_fc_per_d"] is None else f"{f['c_over_fc_per_d']:.3f} ± {f['c_over_fc_per_d_stderr']:.3f}"
        )
        out.append(
            f"| {f['f_c'] / f['d_mean']:.3g} | {runs_} | {f['c']:.4f} ± {f['c_stderr']:.4f} | {ratio} | "
            f"{f['phi_deg']:.2f} ± {f['phi_stderr_deg']:.2f} | {'yes' if f['c_resolved'] else 'no'} |"
        )
    sc = scaling["settings"]
    out += [
        "",
        f"The pressure scaling, checked on {sc['n']} disks to {sc['strain']:.0%} axial strain (`cohesion_study.py "
        "scaling`): with rigid particles the only groups are mu, I, eta and the time step in units of "
        "<d> sqrt(rho/sigma3), so a test at (f_c, sigma3) is the test at (f_c/sigma3, 1) with the stresses times "
        "sigma3 once the time step is dt/sqrt(sigma3) and the warm-start impulses are scaled with the forces:",
        "",
        "| (f_c, sigma3) vs (f_c/sigma3, 1) | time step | first frame differing (strain) | max displacement "
        "difference, first / last frame (<d>) | max stress difference / sigma3 | q/p, second half (sd) |",
        "|---|---|---|---|---|---|",
    ]
    for r in scaling["pairs"]:
        first = (
            "none"
            if r["first_frame_differing"] is None
            else f"{r['first_frame_differing']} ({r['strain_first_differing']:.3f})"
        )
        out.append(
            f"| ({r['f_c']:g}, {r['sigma3']:g}) vs ({r['eta']:g}, 1) | "
            f"{'dt/sqrt(sigma3)' if r['dt_scaled'] else 'dt (unscaled, as biaxial does)'} | {first} | "
            f"{r['max_dx_first_frame']:.2g} / {r['max_dx_last_frame']:.2g} | {r['max_dstress_over_s3']:.2g} | "
            f"{r['qp_other_second_half']:.3f} vs {r['qp_ref_second_half']:.3f} ({r['qp_ref_std_second_half']:.3f}) |"
        )
    out += [
        "",
        f"| ![Mohr-Coulomb fits]({rel}_mohr_coulomb.png) | ![against eta]({rel}_eta.png) |",
        "|---|---|",
        "",
        "Beside the seed (section 6):",
        "",
    ]
    for statement, verdict, evidence in _verdicts(data):
        out.append(f"* *{statement}*: **{verdict}**; {evidence}.")
    out += ["", README_END]
    return "\n".join(out)


def draw_figures(data, stem):
    """Draw the README's two figures from the ``analyse`` output (matplotlib's Figure, no pyplot).

    ``<stem>_mohr_coulomb.png``: the block states of every fit and its line; ``<stem>_eta.png``: q/p and the
    anisotropies, and the tensile share and directions, against eta.
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5.2, 4.2))
    ax = fig.add_subplot(111)
    for k, f in enumerate(data["mohr_coulomb"]):
        color = f"C{k}"
        s_all = []
        for case, scale in zip(f["cases"], f["stress_scale"], strict=True):
            blk = np.asarray(data["runs"][case]["blocks"]) * scale
            s1, s3 = blk.max(axis=1), blk.min(axis=1)
            ax.plot((s1 + s3) / 2, (s1 - s3) / 2, "o", color=color, ms=3)
            s_all.append((s1 + s3) / 2)
        s = np.linspace(0, max(np.concatenate(s_all)) * 1.05, 50)
        phi = np.radians(f["phi_deg"])
        ax.plot(s, f["c"] * np.cos(phi) + s * np.sin(phi), color=color,
                label=f"f_c/<d> = {f['f_c'] / f['d_mean']:.3g}: c = {f['c']:.3f} ± {f['c_stderr']:.3f}")  # fmt: skip
    ax.set_xlabel("s = (sigma_1 + sigma_3)/2")
    ax.set_ylabel("t = (sigma_1 - sigma_3)/2")
    ax.set_xlim(left=0)
    ax.set_ylim(bottom=0)
    ax.legend(fontsize=7)
    ax.set_title("Mohr-Coulomb fits (block means of the windows)", fontsize=9)
    fig.tight_layout()
    fig.savefig(f"{stem}_mohr_coulomb.png", dpi=100)

    at1 = _eta_row(data["runs"])
    eta = [r["eta"] for r in at1]
    fig = Figure(figsize=(8.4, 3.6))
    ax = fig.add_subplot(121)
    for key, label in (("q_over_p", "q/p"), ("half_sum", "(a + a_n + a_t)/2"), ("a", "a"), ("a_n", "a_n"),
                       ("a_t", "a_t")):  # fmt: skip
        ax.plot(eta, [r[key] for r in at1], "o-", label=label)
    ax.set_xlabel("eta = f_c / (sigma_3 <d>)")
    ax.legend(fontsize=7)
    ax.set_title("strength and anisotropies", fontsize=9)
    ax = fig.add_subplot(122)
    ax.plot(eta, [r["tensile_fraction"] for r in at1], "o-", color="C0", label="tensile share of contacts")
    ax.set_xlabel("eta = f_c / (sigma_3 <d>)")
    ax.set_ylabel("tensile share", color="C0")
    ax2 = ax.twinx()
    ax2.plot(eta[1:], [r["tensile_fabric_angle_deg"] for r in at1[1:]], "s--", color="C3", label="fabric")
    ax2.plot(eta[1:], [r["tensile_stress_angle_deg"] for r in at1[1:]], "^--", color="C4", label="major tension")
    ax2.set_ylim(0, 90)
    ax2.set_ylabel("tensile direction vs major stress (deg; 90 = extension)", fontsize=7)
    ax2.legend(fontsize=7, loc="lower right")
    ax.set_title("tensile contacts", fontsize=9)
    fig.tight_layout()
    fig.savefig(f"{stem}_eta.png", dpi=100)


def readme(args):
    """Rewrite the README's generated Adhesion block and the figures from the committed output."""
    root = Path(__file__).resolve().parent.parent
    rel = f"{args.output}/{args.name}"
    data = json.loads((root / f"{rel}.json").read_text())
    scaling = json.loads((root / args.output / "cohesion_scaling.json").read_text())
    draw_figures(data, str(root / rel))
    path = root / "README.md"
    text = path.read_text(encoding="utf-8")
    i = text.index(README_BEGIN)
    j = text.index(README_END) + len(README_END)
    new = text[:i] + readme_section(data, scaling, rel) + text[j:]
    path.write_text(new, encoding="utf-8")
    print(f"README.md {'updated' if new != text else 'already up to date'} from {rel}.json")


if __name__ == "__main__":
    sys.exit(main())
