"""Independent numpy recomputation of what YADE reports for a fixture snapshot.

Usage: python3 check_yade.py CASE    (reads the files beside this script)

From ``CASE.interactions.txt.gz`` (written inside YADE by adapters/yade_export.py, full precision):

* branch vector l = x2 + hSize . cellDist - x1 (x = unwrapped State.pos), checked against
  |l| = r1 + r2 - penetrationDepth and against the normal;
* f = normalForce + shearForce, checked to be the force on body 2 by summing it (+ on id2,
  - on id1) per body and comparing with the force container of ``CASE.bodies.txt.gz``;
* sigma_ab = (1/V) sum l_a f_b (granfabric's convention: compression positive, branch index first)
  compared with ``utils.getStress()`` read as  getStress = -sigma^T  (force index first,
  compression negative), and the fabric tensor, coordination number, normal/shear split;
* the 6-digit exporters (export.text, textExt, VTKExporter) read back and compared.

Shares no code with granfabric.  Exit status 1 if the full-precision stress check fails 1e-6.
"""

import gzip
import json
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))


def read_table(path):
    header, rows = [], []
    with gzip.open(path, "rt") as fh:
        for line in fh:
            if line.startswith("#"):
                header.append(line[1:].strip())
            else:
                rows.append(line.split())
    cols = [h for h in header if h.startswith("columns:")][-1].split()[1:]
    return header, cols, rows


def rel(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.abs(a - b).max() / np.abs(b).max())


def read_vtk_polydata(path):
    """Minimal reader of YADE's legacy ASCII VTK: POINTS, LINES, POINT/CELL_DATA fields."""
    with gzip.open(path, "rt") as fh:
        tok = fh.read().split("\n")
    out, k = {"fields": {}}, 0
    while k < len(tok):
        words = tok[k].split()
        if words and words[0] == "POINTS":
            n = int(words[1])
            out["points"] = np.array([[float(v) for v in tok[k + 1 + j].split()] for j in range(n)])
            k += n
        elif words and words[0] == "LINES":
            n = int(words[1])
            out["lines"] = np.array([[int(v) for v in tok[k + 1 + j].split()[1:]] for j in range(n)])
            k += n
        elif words and words[0] in ("POINT_DATA", "CELL_DATA"):
            nrec = int(words[1])
        elif words and words[0] == "SCALARS":
            out["fields"][words[1]] = np.array([float(tok[k + 2 + j]) for j in range(nrec)])
            k += 1 + nrec
        elif words and words[0] == "VECTORS":
            out["fields"][words[1]] = np.array([[float(v) for v in tok[k + 1 + j].split()] for j in range(nrec)])
            k += nrec
        k += 1
    return out


def main(case):
    with open(os.path.join(HERE, f"{case}.expected.json")) as fh:
        J = json.load(fh)
    _, cols, rows = read_table(os.path.join(HERE, f"{case}.interactions.txt.gz"))
    c = {n: k for k, n in enumerate(cols)}
    T = np.array([[float(v) for v in r] for r in rows])
    ids1, ids2 = T[:, c["id1"]].astype(int), T[:, c["id2"]].astype(int)
    x1 = T[:, [c["x1"], c["y1"], c["z1"]]]
    x2 = T[:, [c["x2"], c["y2"], c["z2"]]]
    cd = T[:, [c["cdx"], c["cdy"], c["cdz"]]]
    nrm = T[:, [c["nx"], c["ny"], c["nz"]]]
    fn = T[:, [c["fnx"], c["fny"], c["fnz"]]]
    fs = T[:, [c["fsx"], c["fsy"], c["fsz"]]]
    cp = T[:, [c["cpx"], c["cpy"], c["cpz"]]]
    pen, r1, r2 = T[:, c["pen"]], T[:, c["r1"]], T[:, c["r2"]]
    periodic = J["periodic"]
    H = np.array(J["hSize"]) if periodic else np.zeros((3, 3))
    out = {"case": case, "interactions": len(T)}
    l = x2 + cd @ H.T - x1
    ss = np.isfinite(r1) & np.isfinite(r2)  # sphere-sphere
    out["sphere-sphere interactions"] = int(ss.sum())
    out["sphere-wall interactions"] = int((~ss).sum())
    out["interactions with cellDist != 0"] = int(np.any(cd != 0, axis=1).sum())
    out["| |l| - (r1 + r2 - pen) | max (sphere-sphere)"] = float(
        np.abs(np.linalg.norm(l[ss], axis=1) - (r1 + r2 - pen)[ss]).max()
    )
    out["| n - l/|l| | max (sphere-sphere)"] = float(
        np.abs(nrm[ss] - l[ss] / np.linalg.norm(l[ss], axis=1)[:, None]).max()
    )
    out["| n x l | without the cellDist shift, max (sphere-sphere)"] = float(
        np.abs(np.cross(nrm[ss], (x2 - x1)[ss])).max()
    )
    out["normalForce . n > 0 (along n = 1 -> 2: repulsive as a force on body 2) fraction"] = float(
        np.mean(np.einsum("ij,ij->i", fn, nrm) > 0)
    )
    out["max |shearForce . n| / max |shearForce|"] = (
        float(np.abs(np.einsum("ij,ij->i", fs, nrm)).max() / np.linalg.norm(fs, axis=1).max())
        if np.abs(fs).max() > 0
        else 0.0
    )
    cpg = x1 + nrm * (r1 - pen / 2)[:, None]
    out["contactPoint - (x1 + (r1 - pen/2) n), max (sphere-sphere)"] = float(np.abs(cp - cpg)[ss].max())
    f = fn + fs
    # per-body force check
    _, bcols, brows = read_table(os.path.join(HERE, f"{case}.bodies.txt.gz"))
    b = {n: k for k, n in enumerate(bcols)}
    bid = np.array([int(r[b["id"]]) for r in brows])
    bshape = [r[b["shape"]] for r in brows]
    Bf = np.array([[float(r[b[k]]) for k in ("fx", "fy", "fz")] for r in brows])
    Bx = np.array([[float(r[b[k]]) for k in ("x", "y", "z")] for r in brows])
    where = -np.ones(bid.max() + 1, dtype=int)
    where[bid] = np.arange(len(bid))
    sph = np.array([s == "Sphere" for s in bshape])
    for sign, name in ((+1, "on body 2 (id2)"), (-1, "on body 1 (id1)")):
        acc = np.zeros_like(Bf)
        np.add.at(acc, where[ids2], sign * f)
        np.add.at(acc, where[ids1], -sign * f)
        out[f"per-sphere force residual, f = normalForce + shearForce {name} (rel)"] = (
            rel(acc[sph], Bf[sph]) if sph.any() else None
        )
    out["bodies.txt State.pos == interactions x1/x2"] = float(
        max(np.abs(Bx[where[ids1]] - x1).max(), np.abs(Bx[where[ids2]] - x2).max())
    )
    if periodic:
        V = J["volume"]
        out["volume == det(hSize) (rel)"] = abs(np.linalg.det(H) - V) / V
    else:
        V = J["box_volume"]
    sig_all = np.einsum("ci,cj->ij", l, f) / V  # granfabric: (1/V) sum l (x) f on 2
    sig_ss = np.einsum("ci,cj->ij", l[ss], f[ss]) / V
    gs = np.array(J["getStress"] if periodic else J["getStress_box_volume"])
    out["getStress vs -sigma^T (force index first, compression negative), all interactions (rel)"] = rel(-sig_all.T, gs)
    out["getStress vs -sigma (branch index first), all interactions (rel)"] = rel(-sig_all, gs)
    if not periodic:
        out["getStress vs -sigma^T, sphere-sphere only (rel)"] = rel(-sig_ss.T, gs)
        # YADE's branch for a sphere-wall interaction: wall State.pos - sphere State.pos (Box centre)
        gsd = np.array(J["getStress_default_volume"])
        Vd = float(np.prod(J["aabbDim"]))
        out["getStress() default volume == prod(aabbDim) (rel, via the ratio of the two getStress)"] = rel(
            gs * V / Vd, gsd
        )
        # the stress of the box from the wall forces alone
        ws = np.array(J["wall_stress"])
        wp = {w: np.array(x) for w, x in zip(J["wall_ids"], J["wall_pos"], strict=True)}
        wid = J["triax_wall_ids"]
        L = np.array(
            [
                wp[wid["right"]][0] - wp[wid["left"]][0],
                wp[wid["top"]][1] - wp[wid["bottom"]][1],
                wp[wid["front"]][2] - wp[wid["back"]][2],
            ]
        )
        out["box volume == product of wall separations (rel)"] = abs(np.prod(L) - V) / V
        out["walls are always body 1 of their interactions"] = bool(np.all(np.isin(ids1[~ss], J["wall_ids"])))
        # boundary stress from the wall forces: (1/V) sum_walls x_wall (x) (force on the wall)
        sig_b = np.zeros((3, 3))
        for w in J["wall_ids"]:
            m = ids1 == w
            sig_b += np.outer(wp[w], -f[m].sum(axis=0))
        out["boundary stress (1/V) sum_walls x_wall (x) F_on_wall (compression positive), diag"] = np.diag(
            sig_b / V
        ).tolist()
        # granfabric's stress of the wall box: sphere-sphere l (x) f, plus for a wall contact the
        # branch from the sphere centre to the contact point and the force on the wall
        lwall = cp - x2
        sig_with_walls = (np.einsum("ci,cj->ij", l[ss], f[ss]) + np.einsum("ci,cj->ij", lwall[~ss], -f[~ss])) / V
        out["sigma incl. wall contacts (sphere centre -> contact point, force on wall), diag"] = np.diag(
            sig_with_walls
        ).tolist()
        out["sigma sphere-sphere only, diag"] = np.diag(sig_ss).tolist()
        out["-getStress(box volume), diag"] = (-np.diag(gs)).tolist()
        out["triax.stress(wall) of left, bottom, back walls (x, y, z components)"] = [
            float(ws[J["wall_ids"].index(wid["left"])][0]),
            float(ws[J["wall_ids"].index(wid["bottom"])][1]),
            float(ws[J["wall_ids"].index(wid["back"])][2]),
        ]
    # fabric
    nn = np.einsum("ci,cj->ij", nrm, nrm) / len(nrm)
    nn_ss = np.einsum("ci,cj->ij", nrm[ss], nrm[ss]) / ss.sum()
    F = np.array(J["fabricTensor"][0])
    out["fabricTensor vs <n n> over all interactions (abs)"] = float(np.abs(nn - F).max())
    out["fabricTensor vs <n n> over sphere-sphere (abs)"] = float(np.abs(nn_ss - F).max())
    fnn = np.einsum("ij,ij->i", fn, nrm)  # > 0 repulsive (force on body 2 along n)
    strong = fnn > fnn.mean()
    S, W = (np.array(t) for t in J["fabricTensor_splitTensor"])
    out["fabricTensor(splitTensor) strong vs sum_{fn > <fn>} n n / N_c (abs)"] = float(
        np.abs(np.einsum("ci,cj->ij", nrm[strong], nrm[strong]) / len(nrm) - S).max()
    )
    out["fabricTensor(splitTensor) weak vs sum_{fn <= <fn>} n n / N_c (abs)"] = float(
        np.abs(np.einsum("ci,cj->ij", nrm[~strong], nrm[~strong]) / len(nrm) - W).max()
    )
    out["fabricTensor(splitTensor) strong vs <n n>_strong (abs)"] = float(
        np.abs(np.einsum("ci,cj->ij", nrm[strong], nrm[strong]) / strong.sum() - S).max()
    )
    out["fabricTensor(splitTensor) weak vs <n n>_weak (abs)"] = float(
        np.abs(np.einsum("ci,cj->ij", nrm[~strong], nrm[~strong]) / (~strong).sum() - W).max()
    )
    # coordination
    nsph = J["nspheres"]
    out["avgNumInteractions vs 2 N_c / N_spheres (all interactions)"] = [J["avgNumInteractions"], 2 * len(T) / nsph]
    out["2 N_c(sphere-sphere) / N_spheres"] = 2 * int(ss.sum()) / nsph
    out["2 N_c(all) / N_bodies (walls counted)"] = 2 * len(T) / J["nbodies"]
    if periodic:
        ns, ts = (np.array(t) for t in J["normalShearStressTensors"])
        r = r1 + r2  # YADE uses the sum of the radii (its doc says the current distance)
        fnv = np.einsum("ij,ij->i", fn, nrm)
        sn = np.einsum("c,ci,cj->ij", r * fnv, nrm, nrm) / V
        tt = fs / np.where(np.linalg.norm(fs, axis=1) > 0, np.linalg.norm(fs, axis=1), 1)[:, None]
        st = np.einsum("c,ci,cj->ij", r * np.linalg.norm(fs, axis=1), nrm, tt) / V
        out["normalShearStressTensors normal vs +(1/V) sum (r1 + r2) f_n n n (rel)"] = rel(sn, ns)
        out["normalShearStressTensors shear vs +(1/V) sum (r1 + r2) |f_s| sym(n t) (rel)"] = rel((st + st.T) / 2, ts)
        out["normal + shear parts vs -getStress (rel)"] = rel(ns + ts, -gs)
        out["normal + shear parts vs sym(sigma) with (r1 + r2) n instead of l (rel)"] = rel(
            ns + ts, (sn + (st + st.T) / 2)
        )
    # the 6-digit exporters
    with gzip.open(os.path.join(HERE, f"{case}.export_text.txt.gz"), "rt") as fh:
        tx = np.loadtxt(fh, comments="#")
    sph_ids = bid[sph]
    out["export.text rows == spheres, in body order"] = tx.shape[0] == sph.sum()
    out["export.text x y z vs unwrapped State.pos (rel)"] = rel(tx[:, :3], Bx[sph])
    with gzip.open(os.path.join(HERE, f"{case}.export_textExt.txt.gz"), "rt") as fh:
        te = np.loadtxt(fh, comments="#")
    out["textExt id column == sphere ids"] = bool(np.array_equal(te[:, 4].astype(int), sph_ids))
    vs = read_vtk_polydata(os.path.join(HERE, f"{case}.vtk-spheres-00000000.vtk.gz"))
    if periodic:
        s = np.linalg.solve(H, Bx[sph].T).T
        wrapped = (H @ (s - np.floor(s)).T).T
        out["VTK spheres points vs wrapped State.pos (rel)"] = rel(vs["points"], wrapped)
        out["VTK spheres points vs unwrapped State.pos (rel)"] = rel(vs["points"], Bx[sph])
    else:
        out["VTK spheres points vs State.pos (rel)"] = rel(vs["points"], Bx[sph])
    vi = read_vtk_polydata(os.path.join(HERE, f"{case}.vtk-intrs-00000000.vtk.gz"))
    p = vi["points"]
    lv = p[vi["lines"][:, 1]] - p[vi["lines"][:, 0]]
    fv = vi["fields"]["normalForce"] + vi["fields"]["shearForce"]
    out["VTK interactions: lines"] = len(lv)
    sig_v = np.einsum("ci,cj->ij", lv, fv) / V
    out["VTK interactions: -(1/V) sum (p_b - p_a) (x) f, transposed, vs getStress (rel)"] = rel(-sig_v.T, gs)
    if periodic:
        # are the VTK line ends the wrapped positions of both bodies, or an image-resolved pair?
        out["VTK interactions: lines longer than 3 r_max"] = int((np.linalg.norm(lv, axis=1) > 3 * np.nanmax(r2)).sum())
    # VTKRecorder (XML, ascii=True) spheres file of the same final step
    import glob
    import xml.etree.ElementTree as ET

    (vtu,) = glob.glob(os.path.join(HERE, f"{case}.vtkrec-spheres.*.vtu.gz"))
    with gzip.open(vtu, "rt") as fh:
        root = ET.fromstring(fh.read())
    arrays = {a.get("Name"): np.array(a.text.split(), dtype=float) for a in root.iter("DataArray")}
    pts = arrays["Points"].reshape(-1, 3)
    out["VTKRecorder spheres: file label (iteration)"] = os.path.basename(vtu).split(".")[-3]
    out["VTKRecorder spheres: arrays"] = sorted(arrays)
    out["VTKRecorder spheres: ids == sphere ids"] = bool(np.array_equal(arrays["id"].astype(int), sph_ids))
    out["VTKRecorder spheres: points vs unwrapped State.pos (rel)"] = rel(pts, Bx[sph])
    if periodic:
        out["VTKRecorder spheres: points vs wrapped State.pos (rel)"] = rel(pts, wrapped)
    out["VTKRecorder spheres: radii vs r (rel)"] = rel(
        arrays["radii"], np.array([float(r[b["r"]]) for r in brows])[sph]
    )
    ok = out["getStress vs -sigma^T (force index first, compression negative), all interactions (rel)"]
    for k, v in out.items():
        print(f"{k}: {v}")
    print(f"RESULT {case}: full-precision getStress rel diff = {ok:.3e}")
    return 0 if ok < 1e-6 else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
