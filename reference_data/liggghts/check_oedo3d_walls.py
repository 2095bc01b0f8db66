"""Independent numpy recomputation of what LIGGGHTS reports for the oedo3d_walls snapshot.

Usage: python3 check_biax3d_walls.py   (reads the files beside this script)

Verifies the column layout of compute pair/gran/local and wall/gran/local on the numbers, then
recomputes sigma_ab = (1/V) sum_c l_a f_b over particle-particle contacts (l = centre 1 -> centre 2
with the minimum image in the periodic x and y; f = force on particle 2 by particle 1) and prints
its relative difference to LIGGGHTS' compute pressure ... virial.  Shares no code with granfabric.
Exit status 1 if the full-precision stress differs by more than 1e-6 relative.
"""

import gzip
import json
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
CASE = "oedo3d_walls"
PAIRS = {"xx": (0, 0), "yy": (1, 1), "zz": (2, 2), "xy": (0, 1), "xz": (0, 2), "yz": (1, 2)}


def read_frames(path):
    with gzip.open(path, "rt") as fh:
        lines = fh.read().splitlines()
    k = 0
    while k < len(lines):
        assert lines[k] == "ITEM: TIMESTEP", (path, k)
        step = int(lines[k + 1])
        n = int(lines[k + 3])
        cols = lines[k + 8].split()[2:]
        data = np.array([[float(v) for v in r.split()] for r in lines[k + 9 : k + 9 + n]]).reshape(n, len(cols))
        yield step, lines[k + 4 : k + 8], cols, data
        k += 9 + n


def one(path):
    (frame,) = list(read_frames(path))
    return frame


def analyse(tag, expected):
    step, hdr, acols, A = one(os.path.join(HERE, f"{CASE}.atoms_{tag}.dump.gz"))
    _, _, _, C = one(os.path.join(HERE, f"{CASE}.contacts_{tag}.dump.gz"))
    assert step == expected["step"]
    b = expected["box"]
    L = np.array([b["xhi"] - b["xlo"], b["yhi"] - b["ylo"], b["zhi"] - b["zlo"]])
    periodic = np.array([True, True, False])
    a = {c: k for k, c in enumerate(acols)}
    ids = A[:, a["id"]].astype(int)
    where = -np.ones(ids.max() + 1, dtype=int)
    where[ids] = np.arange(len(ids))
    X = A[:, [a["x"], a["y"], a["z"]]]
    R = A[:, a["radius"]]
    F = A[:, [a["fx"], a["fy"], a["fz"]]]
    out = {"precision": tag, "natoms": len(X), "pair contacts": len(C)}
    out["header box (6 digits) minus JSON box, max"] = float(
        np.abs(
            np.array([[float(v) for v in r.split()] for r in hdr[1:4]])
            - np.array([[b["xlo"], b["xhi"]], [b["ylo"], b["yhi"]], [b["zlo"], b["zhi"]]])
        ).max()
    )
    x1, x2 = C[:, 0:3], C[:, 3:6]
    i1, i2 = where[C[:, 6].astype(int)], where[C[:, 7].astype(int)]
    flag = C[:, 8]
    force, fnorm, ftan = C[:, 9:12], C[:, 12:15], C[:, 15:18]
    delta, cpoint = C[:, 18], C[:, 19:22]
    out["cols 1-3 == atom position of col 7 id, max diff"] = float(np.abs(x1 - X[i1]).max())
    out["cols 4-6 == atom position of col 8 id (no image shift), max diff"] = float(np.abs(x2 - X[i2]).max())
    d = x2 - x1
    shift = np.zeros_like(d)
    shift[:, periodic] = -np.round(d[:, periodic] / L[periodic]) * L[periodic]
    l = d + shift
    crosses = np.any(shift != 0, axis=1)
    out["contacts crossing a periodic boundary"] = int(crosses.sum())
    out["col 9 (periodic flag) == crosses, all"] = bool(np.all((flag == 1) == crosses))
    r = np.linalg.norm(l, axis=1)
    n = l / r[:, None]
    out["col 19 == r1 + r2 - |l| (delta), max diff"] = float(np.abs(R[i1] + R[i2] - r - delta).max())
    out["cols 10-12 == 13-15 + 16-18, max diff"] = float(np.abs(force - fnorm - ftan).max())
    out["force_normal antiparallel to l (force on particle 1), fraction"] = float(
        np.mean(np.einsum("ij,ij->i", fnorm, n) < 0)
    )
    out["max |force_tangential . n| / max |force_tangential|"] = float(
        np.abs(np.einsum("ij,ij->i", ftan, n)).max() / np.linalg.norm(ftan, axis=1).max()
    )
    # contact point: where along the branch vector?
    s_cp = np.einsum("ij,ij->i", cpoint - x1, n)
    out["contactPoint == x1 + l r1/(r1 + r2) (l with the image shift), max diff"] = float(
        np.abs(cpoint - (x1 + l * (R[i1] / (R[i1] + R[i2]))[:, None])).max()
    )
    out["contactPoint - (x1 + (r1 - delta/2) n), max"] = float(
        np.abs(cpoint - (x1 + (R[i1] - delta / 2)[:, None] * n)).max()
    )
    out["contactPoint: distance from x1 along n minus r1 (min, max)"] = [
        float((s_cp - R[i1]).min()),
        float((s_cp - R[i1]).max()),
    ]
    _, _, _, W = one(os.path.join(HERE, f"{CASE}.walls_full.dump.gz"))
    wp = where[W[:, 8].astype(int)]
    # cols 13-15 and 16-18 (normal and tangential parts of the wall force) are not used here
    wforce, wdelta, wcp = W[:, 9:12], W[:, 18], W[:, 19:22]
    out["wall contacts"] = len(W)
    out["wall cols 4-6 == particle position, max diff"] = float(np.abs(W[:, 3:6] - X[wp]).max())
    out["wall cols 1-3: z values"] = sorted(set(np.round(W[:, 2], 12).tolist()))
    out["wall cols 1-3 x,y == particle x,y, max diff"] = float(np.abs(W[:, 0:2] - X[wp, 0:2]).max())
    out["wall col 19 == r - distance to the wall plane, max diff"] = float(
        np.abs(R[wp] - np.abs(X[wp, 2] - W[:, 2]) - wdelta).max()
    )
    out["wall cols 20-22 (contactPoint) all zero"] = bool(np.all(wcp == 0))
    out["wall mesh ids (col 7), triangle ids (col 8)"] = [
        sorted(set(W[:, 6].astype(int).tolist())),
        sorted(set(W[:, 7].astype(int).tolist())),
    ]
    for sign, name in ((+1, "on particle 1 (col 7)"), (-1, "on particle 2 (col 8)")):
        acc = np.zeros_like(X)
        np.add.at(acc, i1, sign * force)
        np.add.at(acc, i2, -sign * force)
        acc_w = acc.copy()
        np.add.at(acc_w, wp, wforce)
        out[f"per-atom residual, pair force {name}, pairs only (rel)"] = float(np.abs(acc - F).max() / np.abs(F).max())
        out[f"per-atom residual, pair force {name}, + wall force on particle (rel)"] = float(
            np.abs(acc_w - F).max() / np.abs(F).max()
        )
    f = -force  # force on particle 2 by particle 1
    V = expected["volume"]
    out["volume == Lx Ly Lz (rel)"] = abs(np.prod(L) - V) / V
    sigma = np.einsum("ci,cj->ij", l, f) / V
    P = expected["pressure_virial"]
    scale = max(abs(v) for v in P.values())
    out["stress rel diff, branch index first"] = max(abs(sigma[i, j] - P[k]) for k, (i, j) in PAIRS.items()) / scale
    out["stress rel diff, force index first"] = max(abs(sigma[j, i] - P[k]) for k, (i, j) in PAIRS.items()) / scale
    # walls: force balance and the stress of the wall box (the sample between the two walls)
    ztop = W[:, 2].max()
    bottom = W[:, 2] < ztop / 2
    area = L[0] * L[1]
    vwall = area * (ztop - W[:, 2].min())
    out["wall planes z (bottom, top); wall-box volume; LIGGGHTS box volume"] = [
        float(W[:, 2].min()),
        float(ztop),
        float(vwall),
        V,
    ]
    out["sum of bottom-wall forces on particles / (Lx Ly) vs Pzz V / Vwall"] = [
        float(wforce[bottom, 2].sum() / area),
        P["zz"] * V / vwall,
    ]
    out["sum of top-wall forces on particles / (Lx Ly) vs -Pzz V / Vwall"] = [
        float(wforce[~bottom, 2].sum() / area),
        -P["zz"] * V / vwall,
    ]
    lw = W[:, 0:3] - X[wp]  # particle centre -> wall contact point
    sig_w = np.einsum("ci,cj->ij", lw, -wforce)  # sum (x_c - x_p) (x) (force on the wall)
    sig_box = (sigma * V + sig_w) / vwall
    out["wall-box stress incl. wall contacts: zz, and (sum of top-wall forces) z / area"] = [
        float(sig_box[2, 2]),
        float(-wforce[~bottom, 2].sum() / area),
    ]
    out["wall-box stress incl. wall contacts: zz, and (sum of bottom-wall forces) z / area"] = [
        float(sig_box[2, 2]),
        float(wforce[bottom, 2].sum() / area),
    ]
    out["max wall rows per particle; duplicated (mesh, triangle, particle) rows"] = [
        int(np.bincount(W[:, 8].astype(int)).max()),
        int(len(W) - len(np.unique(W[:, 6:9], axis=0))),
    ]
    out["coordination 2 Nc / N (pairs only)"] = 2 * len(C) / len(X)
    out["coordination contact/atom (JSON)"] = expected["coordination_number_contact_atom"]
    out["sigma (1/V) sum l_a f_b"] = sigma.tolist()
    return out


def frames(expected):
    ref = {int(r[0]): r for r in np.loadtxt(os.path.join(HERE, f"{CASE}.frames_pressure.txt"), ndmin=2)}
    for (sa, hdr, _, _), (sc, _, _, C) in zip(
        read_frames(os.path.join(HERE, f"{CASE}.atoms_frames.dump.gz")),
        read_frames(os.path.join(HERE, f"{CASE}.contacts_frames.dump.gz")),
        strict=True,
    ):
        assert sa == sc
        # the header has 6 digits; the cell volume is in frames_pressure.txt, Lz is fixed (walls)
        box = np.array([[float(v) for v in r.split()] for r in hdr[1:4]])
        L = box[:, 1] - box[:, 0]
        vol = ref[sa][8]
        d = C[:, 3:6] - C[:, 0:3]
        d[:, :2] -= np.round(d[:, :2] / L[:2]) * L[:2]
        sigma = np.einsum("ci,cj->ij", d, -C[:, 9:12]) / vol
        P = dict(zip(PAIRS, ref[sa][1:7], strict=True))
        scale = max(abs(v) for v in P.values())
        err = max(abs(sigma[i, j] - P[k]) for k, (i, j) in PAIRS.items()) / scale
        print(
            f"frame {sa}: {len(C)} contacts, stress rel diff (6 digits, mid-run, 6-digit box) = {err:.3e}, "
            f"2Nc = {2 * len(C)}, contact/atom sum = {ref[sa][7]:.0f}"
        )


def main():
    with open(os.path.join(HERE, f"{CASE}.expected.json")) as fh:
        expected = json.load(fh)
    res = {}
    for tag in ("full", "6digit"):
        res[tag] = analyse(tag, expected)
        for k, v in res[tag].items():
            print(f"{tag:7s} {k}: {v}")
    # keyword order: in.keyword_order run with "pos id force delta contactPoint" (a) and with
    # "contactPoint delta force id pos" (b)
    _, _, _, Ka = one(os.path.join(HERE, "keyword_order_a.dump.gz"))
    _, _, _, Kb = one(os.path.join(HERE, "keyword_order_b.dump.gz"))
    print(
        "keyword order probe: both orders give identical columns:",
        bool(np.array_equal(Ka, Kb)),
        "| col 13 = delta (r1 + r2 - |l|):",
        bool(
            np.allclose(
                Ka[:, 12],
                0.002 - np.linalg.norm((Ka[:, 3:6] - Ka[:, 0:3] + 0.00285) % 0.0057 - 0.00285, axis=1),
                rtol=0,
                atol=1e-15,
            )
        ),
        "| cols 14-16 = contact point (midpoint for equal radii):",
        bool(
            np.allclose(
                Ka[Ka[:, 8] == 0, 13:16], (Ka[Ka[:, 8] == 0, 0:3] + Ka[Ka[:, 8] == 0, 3:6]) / 2, rtol=0, atol=1e-15
            )
        ),
    )
    frames(expected)
    worst = res["full"]["stress rel diff, branch index first"]
    print(f"RESULT {CASE}: full-precision stress rel diff = {worst:.3e}")
    return 0 if worst < 1e-6 else 1


if __name__ == "__main__":
    sys.exit(main())
