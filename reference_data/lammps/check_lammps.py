"""Independent numpy recomputation of what LAMMPS reports for a fixture snapshot.

Usage:  python check_lammps.py CASE        (run from anywhere; reads files beside this script)

Reads ``CASE.atoms_full.dump.gz``, ``CASE.contacts_full.dump.gz`` (and the 6-digit twins) and
``CASE.expected.json``, then

* rebuilds every branch vector l = x2 - x1 (particle 1 = ``c_pp[1]`` = patom1, particle 2 =
  ``c_pp[2]`` = patom2) with the minimum image of the (possibly triclinic) periodic cell,
* rebuilds the force on particle 2 by particle 1 as f = -(normal part + tangential part), the two
  parts being the force on patom1 due to patom2 that ``compute pair/local fx fy fz p1 p2 p3`` give,
* checks that these pair forces add up, per atom, to the dumped per-atom forces fx fy fz,
* computes sigma_ab = (1/V) sum_c l_a f_b and prints its relative difference to LAMMPS'
  ``compute pressure NULL virial`` (branch index first; the transposed order is printed too),
* recomputes ``compute fabric`` (contact, branch, force/normal, force/tangential) and the
  coordination number from the contact list.

Throwaway-quality independent code: it shares nothing with granfabric on purpose.
Exit status 1 if the full-precision stress differs by more than 1e-6 relative.
"""

import gzip
import json
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
PAIRS = {"xx": (0, 0), "yy": (1, 1), "zz": (2, 2), "xy": (0, 1), "xz": (0, 2), "yz": (1, 2)}


def read_frames(path):
    """Yield (timestep, box_header, box_rows, columns, data) for every frame of a text dump."""
    with gzip.open(path, "rt") as fh:
        lines = fh.read().splitlines()
    k = 0
    while k < len(lines):
        assert lines[k] == "ITEM: TIMESTEP", (path, k, lines[k])
        step = int(lines[k + 1])
        assert lines[k + 2] in ("ITEM: NUMBER OF ATOMS", "ITEM: NUMBER OF ENTRIES")
        n = int(lines[k + 3])
        box_header = lines[k + 4]
        box = [[float(v) for v in lines[k + 5 + r].split()] for r in range(3)]
        cols = lines[k + 8].split()[2:]
        rows = lines[k + 9 : k + 9 + n]
        data = np.array([[float(v) for v in r.split()] for r in rows]).reshape(n, len(cols))
        yield step, box_header, box, cols, data
        k += 9 + n


def cell_from_header(box_header, box):
    """Cell matrix (columns a, b, c) from a dump header; undoes LAMMPS' triclinic bounding box."""
    if "xy" in box_header:
        (xlob, xhib, xy), (ylob, yhib, xz), (zlo, zhi, yz) = box
        xlo = xlob - min(0.0, xy, xz, xy + xz)
        xhi = xhib - max(0.0, xy, xz, xy + xz)
        ylo = ylob - min(0.0, yz)
        yhi = yhib - max(0.0, yz)
    else:
        (xlo, xhi), (ylo, yhi), (zlo, zhi) = box
        xy = xz = yz = 0.0
    return np.array([[xhi - xlo, xy, xz], [0.0, yhi - ylo, yz], [0.0, 0.0, zhi - zlo]])


def branch_vectors(x1, x2, cell, dim):
    d = x2 - x1
    s = np.linalg.solve(cell, d.T).T
    s[:, :dim] -= np.round(s[:, :dim])
    return (cell @ s.T).T


def analyse(case, atoms_file, contacts_file, expected, tag):
    ((step_a, hdr, box, acols, A),) = list(read_frames(atoms_file))
    ((step_c, _, _, ccols, C),) = list(read_frames(contacts_file))
    assert step_a == step_c == expected["step"], (step_a, step_c, expected["step"])
    dim = expected["dimension"]
    cell = cell_from_header(hdr, box)
    b = expected["box"]
    cell_json = np.array(
        [[b["xhi"] - b["xlo"], b["xy"], b["xz"]], [0, b["yhi"] - b["ylo"], b["yz"]], [0, 0, b["zhi"] - b["zlo"]]]
    )
    a = {c: k for k, c in enumerate(acols)}
    c = {c: k for k, c in enumerate(ccols)}
    ids = A[:, a["id"]].astype(int)
    where = -np.ones(ids.max() + 1, dtype=int)
    where[ids] = np.arange(len(ids))
    X = A[:, [a["x"], a["y"], a["z"]]]
    Fatom = A[:, [a["fx"], a["fy"], a["fz"]]]
    i1 = where[C[:, c["c_pp[1]"]].astype(int)]
    i2 = where[C[:, c["c_pp[2]"]].astype(int)]
    dist = C[:, c["c_pl[1]"]]
    fnorm_on1 = C[:, [c["c_pl[2]"], c["c_pl[3]"], c["c_pl[4]"]]]
    ftan_on1 = C[:, [c["c_pl[5]"], c["c_pl[6]"], c["c_pl[7]"]]]
    ftan_mag = C[:, c["c_pl[8]"]]
    l = branch_vectors(X[i1], X[i2], cell, dim)
    r = np.linalg.norm(l, axis=1)
    n = l / r[:, None]
    f = -(fnorm_on1 + ftan_on1)  # force on particle 2 by particle 1
    out = {"case": case, "precision": tag, "ncontacts": len(C), "natoms": len(X)}
    out["cell_header_vs_json"] = float(np.abs(cell - cell_json).max())
    out["max |dist - |l||"] = float(np.abs(r - dist).max())
    out["normal part antiparallel to l (fraction, repulsive)"] = float(np.mean(np.einsum("ij,ij->i", fnorm_on1, n) < 0))
    out["max |normal part x n|"] = float(np.abs(np.cross(fnorm_on1, n)).max())
    out["max |p1..p3 . n| / max |p4|"] = float(np.abs(np.einsum("ij,ij->i", ftan_on1, n)).max() / ftan_mag.max())
    out["max ||p1..p3| - p4|"] = float(np.abs(np.linalg.norm(ftan_on1, axis=1) - ftan_mag).max())
    for sign, name in ((+1, "plus"), (-1, "minus")):
        tot = fnorm_on1 + sign * ftan_on1
        acc = np.zeros_like(X)
        np.add.at(acc, i1, tot)
        np.add.at(acc, i2, -tot)
        out[f"per-atom force residual, on1 = normal {name} p1..p3 (rel)"] = float(
            np.abs(acc - Fatom).max() / np.abs(Fatom).max()
        )
    V = expected["volume"]
    sigma = np.einsum("ci,cj->ij", l, f) / V
    P = expected["pressure_virial"]
    scale = max(abs(v) for k, v in P.items() if k in PAIRS)
    out["stress rel diff, branch index first"] = max(abs(sigma[i, j] - P[k]) for k, (i, j) in PAIRS.items()) / scale
    out["stress rel diff, force index first"] = max(abs(sigma[j, i] - P[k]) for k, (i, j) in PAIRS.items()) / scale
    out["trace check p"] = [float(np.trace(sigma) / dim), P["scalar"]]
    out["coordination 2Nc/N"] = 2 * len(C) / len(X)
    out["coordination contact/atom"] = expected["coordination_number_contact_atom"]
    # compute fabric, as implemented in src/GRANULAR/compute_fabric.cpp (n = (x_i - x_j)/r)
    nc = len(C)

    def comp(T):
        return np.array([T[0, 0], T[1, 1], T[2, 2], T[0, 1], T[0, 2], T[1, 2]])

    phi = np.einsum("ci,cj->ij", n, n) / nc
    Ac = 7.5 * (phi - np.trace(phi) / 3 * np.eye(3))
    pref = 1.0 / (nc * (1.0 + np.einsum("ci,ij,cj->c", n, Ac, n)))
    D = np.einsum("c,ci,cj->ij", pref * r, n, n)
    fn = -np.einsum("ij,ij->i", fnorm_on1, n)  # normal force, repulsive > 0
    Xfn = np.einsum("c,ci,cj->ij", pref * fn, n, n)
    Xft = np.einsum("c,ci,cj->ij", pref * ftan_mag, n, n)

    def dev(T):
        return T - np.trace(T) / 3 * np.eye(3)

    mine = {
        "contact": comp(Ac),
        "branch": comp(15 / (6 * np.trace(D) / 3) * dev(D)),
        "force_normal": comp(15 / (6 * np.trace(Xfn) / 3) * dev(Xfn)),
        "force_tangential": comp(15 / (9 * np.trace(Xfn) / 3) * dev(Xft)),
    }
    for k, v in mine.items():
        ref = np.array(expected["fabric"][k])
        out[f"fabric {k} max abs diff"] = float(np.abs(v - ref).max())
    out["sigma (1/V) sum l_a f_b"] = sigma.tolist()
    return out


def main(case):
    with open(os.path.join(HERE, f"{case}.expected.json")) as fh:
        expected = json.load(fh)
    worst = 0.0
    for tag in ("full", "6digit"):
        res = analyse(
            case,
            os.path.join(HERE, f"{case}.atoms_{tag}.dump.gz"),
            os.path.join(HERE, f"{case}.contacts_{tag}.dump.gz"),
            expected,
            tag,
        )
        for k, v in res.items():
            print(f"{tag:7s} {k}: {v}")
        if tag == "full":
            worst = res["stress rel diff, branch index first"]
    frames_file = os.path.join(HERE, f"{case}.frames_pressure.txt")
    if os.path.exists(frames_file):
        # multi-frame dumps written *during* the shear run (6 significant digits): pair/local
        # re-evaluates forces with end-of-step velocities, the virial used half-step ones, so a
        # difference at the level of the damping force change over half a step is expected here.
        ref = {int(r[0]): r for r in np.loadtxt(frames_file, ndmin=2)}
        atoms = read_frames(os.path.join(HERE, f"{case}.atoms_frames.dump.gz"))
        conts = read_frames(os.path.join(HERE, f"{case}.contacts_frames.dump.gz"))
        for (sa, hdr, box, acols, A), (sc, _, _, ccols, C) in zip(atoms, conts, strict=True):
            assert sa == sc
            cell = cell_from_header(hdr, box)
            dim = expected["dimension"]
            a = {c: k for k, c in enumerate(acols)}
            c = {c: k for k, c in enumerate(ccols)}
            ids = A[:, a["id"]].astype(int)
            where = -np.ones(ids.max() + 1, dtype=int)
            where[ids] = np.arange(len(ids))
            X = A[:, [a["x"], a["y"], a["z"]]]
            l = branch_vectors(
                X[where[C[:, c["c_pp[1]"]].astype(int)]], X[where[C[:, c["c_pp[2]"]].astype(int)]], cell, dim
            )
            f = -(C[:, [c["c_pl[2]"], c["c_pl[3]"], c["c_pl[4]"]]] + C[:, [c["c_pl[5]"], c["c_pl[6]"], c["c_pl[7]"]]])
            vol = np.linalg.det(cell) if dim == 3 else cell[0, 0] * cell[1, 1]
            sigma = np.einsum("ci,cj->ij", l, f) / vol
            P = dict(zip(PAIRS, ref[sa][1:7], strict=True))
            scale = max(abs(v) for v in P.values())
            err = max(abs(sigma[i, j] - P[k]) for k, (i, j) in PAIRS.items()) / scale
            print(
                f"frame {sa}: {len(C)} contacts, stress rel diff (6 digits, mid-run) = {err:.3e}, "
                f"2Nc = {2 * len(C)}, contact/atom sum = {ref[sa][7]:.0f}"
            )
    print(f"RESULT {case}: full-precision stress rel diff = {worst:.3e}")
    return 0 if worst < 1e-6 else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
