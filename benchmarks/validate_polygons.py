r"""Pentagons (the seed's S1) against disks (S2) at a reduced size: a biaxial test each (issue 13).

Run one sample:   python benchmarks/validate_polygons.py run --shape pentagon [--n 400] [--strain 0.3]
                  [--inertial 4e-3] [--every 125] [--route loose] [--out-dir reference_data/nscd]
Then the table:   python benchmarks/validate_polygons.py report [--n 800] [--out-dir reference_data/nscd] [--readme README.md]
And the figure:   python benchmarks/validate_polygons.py figure [--n 800] [--out examples/figures/polygons_s1_s2.png]

``run`` compacts ``n`` particles of the seed's three sizes
(``distribution="seed3"``; pentagons inscribed in the disks, i.e. the
sizes are circumscribed diameters) by :func:`granfabric.nscd.compact`
(``--route``, default loose: with the friction ``mu_s`` while
compacting, which gave solid fractions nearer the seed's 0.80 and 0.82
than the frictionless dense route; ``mu_s`` 0.4 between particles, 0 with
the walls, as in the seed's section 6), then shears it
by :func:`granfabric.nscd.biaxial` (top wall at constant velocity, lateral
stress constant) to ``--strain`` at inertial number ``--inertial``.  On
every frame it records the axial strain, ``q/p`` of the walls and of the
contacts (Love-Weber), the solid fraction, ``z`` (pairs: an edge-edge
contact counts once), the anisotropies of
:func:`granfabric.shapes.both_frames` in the normal and the branch
frame, and for the pentagons the share of the strong network
(:math:`f_n \\ge \\langle f_n\\rangle`) and of all contacts that are
edge-edge (double) contacts, with the double contacts merged into one
contact at the centre of pressure (:func:`granfabric.shapes.merge_groups`,
as Azéma et al. count them; the disks have no groups).  It writes
``polygons_<shape>_<n>.csv`` (one row per frame) and
``polygons_<shape>_<n>.json`` (settings, timings with the machine load,
and the means over the frames with axial strain >= ``--window``).

``report`` prints the README's polygon speed paragraph (from
``bench_polygons_<bench-n>.json`` of ``benchmarks/bench_polygons.py``) and
its S1/S2 table (from the two JSON files of ``run``), and with
``--readme README.md`` writes them between the README's markers
(``tests/test_readme_polygons.py`` checks that the README holds them).
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import pathlib
import time

import numpy as np

COLUMNS = (
    "axial_strain", "q_over_p_walls", "q_over_p", "solid_fraction", "z",
    "a_c", "a_l", "a_n", "a_t", "first_order_normal",
    "a_b", "a_l_branch", "a_ln", "a_lt", "first_order_branch",
    "double_fraction", "double_share_of_strong",
)  # fmt: skip


def frame_row(fr) -> dict:
    """The recorded quantities of one frame (see the module docstring).

    The anisotropies of both frames and the edge-edge shares are
    :func:`granfabric.shapes.shape_statistics` (the same function as the
    ``granfabric reproduce pentagons_vs_disks`` runs); NaN shares for a frame
    without contact types.
    """
    from granfabric import shapes
    from granfabric.stress import invariants, love_weber_stress

    c = fr.contacts
    m = fr.metadata
    s = invariants(love_weber_stress(c))
    row = {
        "axial_strain": m["axial_strain"],
        "q_over_p_walls": m["q_over_p_walls"],
        "q_over_p": float(s.q / s.p),
        "solid_fraction": m["solid_fraction"],
        "z": m["coordination_all"],
        "double_fraction": float("nan"),
        "double_share_of_strong": float("nan"),
    }
    row.update(shapes.shape_statistics(c))
    return {k: row[k] for k in COLUMNS}


def run(args) -> None:
    from granfabric.nscd import biaxial, compact

    out_dir = pathlib.Path(args.out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    stem = out_dir / f"polygons_{args.shape}_{args.n}"
    load0 = os.getloadavg()[0]
    c0 = time.process_time()
    t0 = time.perf_counter()
    prep = compact(args.n, 2, shape=args.shape, distribution="seed3", mu_s=args.mu_s, route=args.route,
                   rng=np.random.default_rng(args.seed), on_nonconvergence="ignore")  # fmt: skip
    t_compact = time.perf_counter() - t0
    print(f"{args.shape}: compacted in {t_compact:.0f} s, phi {prep.solid_fraction:.4f}, z0 {prep.coordination:.2f}, "
          f"static {prep.static}", flush=True)  # fmt: skip
    rows = []
    h0 = len(prep.sim.history)
    t1 = time.perf_counter()
    # the CSV grows frame by frame, so that a run stopped early leaves its rows
    fh = open(f"{stem}.csv", "w", newline="")
    w = csv.writer(fh)
    w.writerow(COLUMNS)
    for fr in biaxial(prep, max_strain=args.strain, every=args.every, inertial=args.inertial,
                      on_nonconvergence="ignore"):  # fmt: skip
        row = frame_row(fr)
        rows.append(row)
        w.writerow([f"{row[k]:.6g}" for k in COLUMNS])
        fh.flush()
        print(
            f"  eps {row['axial_strain']:.4f} q/p {row['q_over_p']:.3f} phi {row['solid_fraction']:.4f} "
            f"z {row['z']:.2f} a_c {row['a_c']:.3f} a_n {row['a_n']:.3f} a_t {row['a_t']:.3f} "
            f"double/strong {row['double_share_of_strong']:.3f}  {time.perf_counter() - t1:.0f} s",
            flush=True,
        )
    t_shear = time.perf_counter() - t1
    fh.close()
    hist = prep.sim.history[h0:]
    window = [r for r in rows if r["axial_strain"] >= args.window]
    summary = {
        "shape": args.shape,
        "n": args.n,
        "mu_s": args.mu_s,
        "inertial": args.inertial,
        "max_strain": args.strain,
        "seed": args.seed,
        "distribution": "seed3",
        "route": args.route,
        "prepared_solid_fraction": prep.solid_fraction,
        "prepared_z": prep.coordination,
        "prepared_static": prep.static,
        "compaction_s": t_compact,
        "shear_s": t_shear,
        "cpu_s": time.process_time() - c0,
        "shear_steps": len(hist),
        "capped_share": float(np.mean([s.capped for s in hist])) if hist else 0.0,
        "mean_sweeps": float(np.mean([s.iterations for s in hist])) if hist else 0.0,
        "load_start": load0,
        "load_end": os.getloadavg()[0],
        "window_strain": args.window,
        "window_frames": len(window),
        "window_mean": {k: _finite(np.mean([r[k] for r in window])) for k in COLUMNS} if window else {},
        "peak_q_over_p": float(max(r["q_over_p"] for r in rows)) if rows else float("nan"),
    }
    with open(f"{stem}.json", "w") as fh:
        json.dump(summary, fh, indent=1)
        fh.write("\n")
    print(f"wrote {stem}.csv and {stem}.json: shear {t_shear:.0f} s, {len(hist)} steps", flush=True)


def _finite(x) -> float | None:
    """``x`` as a float, None for NaN (JSON has no NaN)."""
    x = float(x)
    return None if x != x else x


def _fmt(x) -> str:
    return "--" if x is None or x != x else f"{x:.3f}"


def _verdict(ok: bool | None) -> str:
    return "" if ok is None else ("holds" if ok else "does not hold")


def readme_table(pent: dict, disk: dict) -> str:
    """The README's S1/S2 table (markdown) from the two summaries of ``run``, with each claim's verdict here."""
    wp, wd = pent["window_mean"], disk["window_mean"]

    def above(*keys: str) -> bool:
        return all(wp[k] > wd[k] for k in keys)

    ds, df = wp.get("double_share_of_strong"), wp.get("double_fraction")
    enrichment = ds / df if ds is not None and df else float("nan")

    lines = [
        f"| quantity (mean over axial strain {pent['window_strain']:g} to {pent['max_strain']:g}) | frame "
        f"| pentagons (S1-like) | disks (S2-like) | seed's claim | here |",
        "|---|---|---|---|---|---|",
    ]
    rows = [
        ("q/p (contacts)", "--", "q_over_p", "pentagons higher", above("q_over_p")),
        ("peak q/p", "--", None, "", None),
        ("solid fraction", "--", "solid_fraction", "", None),
        ("z (pairs)", "--", "z", "", None),
        ("a_c (fabric of the normals)", "normal", "a_c", "weak for pentagons, about 0.3 for disks",
         wp["a_c"] < wd["a_c"]),
        ("a_l (branch lengths)", "normal", "a_l", "", None),
        ("a_n", "normal", "a_n", "pentagons above disks", above("a_n")),
        ("a_t", "normal", "a_t", "pentagons above disks", above("a_t")),
        ("(a_c + a_l + a_n + a_t)/2", "normal", "first_order_normal", "about q/p", None),
        ("a_b (fabric of the branches)", "branch", "a_b", "the same claim, read in the branch frame",
         wp["a_b"] < wd["a_b"]),
        ("a_ln", "branch", "a_ln", "", None),
        ("a_lt", "branch", "a_lt", "", None),
        ("(a_b + a_l + a_ln + a_lt)/2", "branch", "first_order_branch", "about q/p", None),
        ("edge-edge share of all contacts", "--", "double_fraction", "", None),
        ("edge-edge share of the strong network", "--", "double_share_of_strong", "most strong chains",
         (wp["double_share_of_strong"] or 0.0) > 0.5),
        ("its ratio to the edge-edge share of all contacts", "--", "ratio", "a weaker reading: above 1",
         enrichment > 1 if enrichment == enrichment else None),
    ]  # fmt: skip
    for name, frame, key, claim, ok in rows:
        if key is None:
            vp, vd = pent["peak_q_over_p"], disk["peak_q_over_p"]
        elif key == "ratio":
            vp, vd = enrichment, None
        else:
            vp, vd = wp.get(key), wd.get(key)
        lines.append(f"| {name} | {frame} | {_fmt(vp)} | {_fmt(vd)} | {claim} | {_verdict(ok)} |")
    lines.append(
        f"| prepared solid fraction | -- | {pent['prepared_solid_fraction']:.3f} | "
        f"{disk['prepared_solid_fraction']:.3f} | 0.80 (S1), 0.82 (S2) | |"
    )
    lines.append(
        f"\n{pent['n']} particles each, one sample (seed {pent['seed']}), {pent['route']} route, I = "
        f"{pent['inertial']:g}, {pent['window_frames']} frames in the window; "
        f"{100 * pent['capped_share']:.0f}% (pentagons) and {100 * disk['capped_share']:.0f}% (disks) of the shear "
        f"steps at the sweep cap. Shear: {pent['shear_steps']:,} steps in {pent['shear_s']:.0f} s (pentagons) and "
        f"{disk['shear_steps']:,} in {disk['shear_s']:.0f} s (disks) of wall time at load "
        f"{min(pent['load_start'], pent['load_end']):.0f}-{max(pent['load_start'], pent['load_end']):.0f} "
        f"(pentagons). Contacts of the pentagons counted as contacts "
        f"(each edge-edge pair merged at its centre of pressure, `shapes.merge_groups`)."
    )
    return "\n".join(lines)


def speed_text(b: dict) -> str:
    """The README's speed paragraph from ``benchmarks/bench_polygons.py --out`` (its JSON).

    The benchmark's files record CPU times of the process (``*_cpu_s``,
    and ``*_step_s``); a file without them (the first benchmark's) records
    wall times, and the paragraph says which.
    """
    cpu = "pentagon_compaction_cpu_s" in b
    suffix = "_cpu_s" if cpu else "_s"
    clock = (
        "CPU times of the process, its wall times being several times longer at that load"
        if cpu
        else "wall times, longer than the CPU times at that load; the ratios are what carries over"
    )
    return (
        f"Speed (`benchmarks/bench_polygons.py --n {b['n']}`, `reference_data/nscd/bench_polygons_{b['n']}.json`, "
        f"load {min(b['load_start'], b['load_end']):.0f}-{max(b['load_start'], b['load_end']):.0f} on the 2 "
        f"cores; {clock}): {b['n']} particles of the "
        f"seed's sizes, "
        f"compacted (dense route) and sheared for {b['steps']} biaxial steps at I = 1e-3. A step costs "
        f"{b['pentagon_step_s'] * 1e3:.0f} ms with pentagons against {b['disk_step_s'] * 1e3:.0f} ms with disks "
        f"(**{b['ratio_step']:.2f}x**, goal ≤ 4x): the pentagons have {b['ratio_points']:.2f}x as many contact "
        f"points ({b['pentagon_points']} against {b['disk_contacts']} contacts) at "
        f"{b['ratio_sweeps_per_step']:.2f}x the sweeps per step ({b['pentagon_mean_sweeps']:.0f} against "
        f"{b['disk_mean_sweeps']:.0f}; {100 * b['pentagon_capped_share']:.0f}% and "
        f"{100 * b['disk_capped_share']:.0f}% of the steps at the 1,000-sweep cap), and one sweep over one point "
        f"costs {b['ratio_contact_sweep']:.2f}x a disk contact's ({b['pentagon_point_sweep_ns']:.0f} against "
        f"{b['disk_contact_sweep_ns']:.0f} ns); the detection (broad and narrow phase) costs "
        f"{b['ratio_detection']:.2f}x the disks' ({b['pentagon_detection_s'] * 1e3:.2f} against "
        f"{b['disk_detection_s'] * 1e3:.2f} ms per step). The two shears were timed one after the other, the "
        f"kernels and detections alternately. "
        f"Compaction: {b['pentagon_compaction' + suffix]:.0f} s for the "
        f"pentagons (solid fraction {b['pentagon_solid_fraction']:.3f}), {b['disk_compaction' + suffix]:.0f} s for the "
        f"disks ({b['disk_solid_fraction']:.3f})." + extrapolation_text(b)
    )


def extrapolation_text(b: dict) -> str:
    """Times of longer runs from the benchmark's per-step times, linear in N (a stated lower bound)."""
    steps = round(0.3 / (1e-3 * 0.02))  # 30% axial strain at I = 1e-3, dt = 0.02 <d> sqrt(rho/p)
    per = {k: b[f"{k}_step_s"] / b["n"] for k in ("pentagon", "disk")}

    def hours(kind: str, n: int) -> str:
        return f"{per[kind] * n * steps / 3600:.1f} h"

    return (
        f" Extrapolated linearly in N from these per-step times (a lower bound: larger samples take more "
        f"sweeps per step; one core per run), a shear to 30% axial strain at I = 1e-3 ({steps:,} steps of "
        f"0.02 ⟨d⟩ √(ρ/p)) takes {hours('pentagon', 2000)} for 2,000 pentagons (the issue's goal is 1 h on 2 "
        f"cores; at I = 4e-3, a quarter of the steps) and {hours('disk', 2000)} for "
        f"2,000 disks; the seed's sizes, `granfabric simulate biaxial --shape pentagon --n 14400 --mu-s 0.4 "
        f"--size-distribution seed3 -o s1` and `--shape disk --n 10000`, {hours('pentagon', 14400)} and "
        f"{hours('disk', 10000)}."
    )


def report(args) -> str:
    """The README's generated text (speed paragraph, then the table); with ``--readme`` written into README.md."""
    out_dir = pathlib.Path(args.out_dir)
    bench = json.loads((out_dir / f"bench_polygons_{args.bench_n}.json").read_text())
    speed = speed_text(bench)
    parts = [("polygons-speed", speed)]
    runs = [out_dir / f"polygons_{shape}_{args.n}.json" for shape in ("pentagon", "disk")]
    if all(f.exists() for f in runs):
        parts.append(("polygons-table", readme_table(*(json.loads(f.read_text()) for f in runs))))
    print("\n\n".join(body for _, body in parts))
    if args.readme:
        path = pathlib.Path(args.readme)
        text = path.read_text()
        for name, body in parts:
            a, b = f"<!-- {name}:start -->\n", f"<!-- {name}:end -->"
            i, j = text.index(a) + len(a), text.index(b)
            text = text[:i] + body + "\n" + text[j:]
        path.write_text(text)
    return "\n\n".join(body for _, body in parts)


def figure(args) -> pathlib.Path:
    """The README's S1/S2 figure from the two CSV files of ``run``, written to ``--out``.

    q/p with the normal frame's first-order sum, a_c, a_n, a_t and the
    edge-edge shares of the pentagons against the axial strain.
    """
    from matplotlib.figure import Figure  # no pyplot: no backend is chosen

    out_dir = pathlib.Path(args.out_dir)
    data = {}
    for shape in ("pentagon", "disk"):
        with open(out_dir / f"polygons_{shape}_{args.n}.csv", newline="") as fh:
            rows = list(csv.DictReader(fh))
        data[shape] = {k: np.array([float(r[k]) for r in rows]) for k in COLUMNS}
    fig = Figure(figsize=(10, 3.4), layout="constrained")
    axes = fig.subplots(1, 3)
    style = {"pentagon": "-", "disk": "--"}
    for shape, d in data.items():
        e = d["axial_strain"]
        axes[0].plot(e, d["q_over_p"], style[shape], label=f"q/p {shape}s")
        axes[0].plot(e, d["first_order_normal"], style[shape], alpha=0.5, label=f"(a_c+a_l+a_n+a_t)/2 {shape}s")
        for key, colour in (("a_c", "C0"), ("a_n", "C1"), ("a_t", "C2")):
            axes[1].plot(e, d[key], style[shape], color=colour, label=f"{key} {shape}s")
    pe = data["pentagon"]
    axes[2].plot(pe["axial_strain"], pe["double_share_of_strong"], label="edge-edge share of strong contacts")
    axes[2].plot(pe["axial_strain"], pe["double_fraction"], label="edge-edge share of all contacts")
    titles = ("stress ratio (normal frame)", "anisotropies (normal frame)", "pentagons: edge-edge contacts")
    for ax, title in zip(axes, titles, strict=True):
        ax.set_xlabel("axial strain")
        ax.set_title(title, fontsize=10)
        ax.legend(fontsize=7)
    fig.suptitle(f"{args.n} pentagons (solid) against {args.n} disks (dashed), seed's sizes, mu = 0.4", fontsize=10)
    path = pathlib.Path(args.out)
    fig.savefig(path, dpi=90)
    print(f"wrote {path}")
    return path


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("--shape", choices=("pentagon", "disk"), required=True)
    r.add_argument("--n", type=int, default=400)
    r.add_argument("--strain", type=float, default=0.3)
    r.add_argument("--inertial", type=float, default=4e-3)
    r.add_argument("--every", type=int, default=125)
    r.add_argument("--mu-s", type=float, default=0.4)
    r.add_argument("--seed", type=int, default=0)
    r.add_argument("--route", choices=("dense", "loose"), default="loose")
    r.add_argument("--window", type=float, default=0.15)
    r.add_argument("--out-dir", default="reference_data/nscd")
    p = sub.add_parser("report")
    p.add_argument("--n", type=int, default=800)
    p.add_argument("--out-dir", default="reference_data/nscd")
    p.add_argument("--bench-n", type=int, default=1000)
    p.add_argument("--readme", help="write the text into this README (between its polygons-* markers)")
    f = sub.add_parser("figure")
    f.add_argument("--n", type=int, default=800)
    f.add_argument("--out-dir", default="reference_data/nscd")
    f.add_argument("--out", default="examples/figures/polygons_s1_s2.png")
    args = ap.parse_args(argv)
    if args.cmd == "run":
        run(args)
    elif args.cmd == "figure":
        figure(args)
    else:
        report(args)


if __name__ == "__main__":
    main()
