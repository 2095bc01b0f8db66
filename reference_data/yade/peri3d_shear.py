# granfabric reference fixture: YADE 3D periodic cell, simple shear.
# 600 frictional spheres (mean radius 1 mm +-30 %), Cundall-Strack linear contacts (FrictMat,
# E = 5e7 Pa, nu = 0.3, friction 0.5), random cloud in a periodic cube -> isotropic compression
# to 100 kPa with PeriTriaxController -> simple shear (Cell.velGrad xy) to gamma = 0.20 with the
# controller still holding the three normal stresses at 100 kPa -> exports.  Run by generate.sh as: yade -j1 -n -x peri3d_shear.py
import json
import math
import os
import sys

sys.path.insert(0, os.getcwd())  # generate.sh copies adapters/yade_export.py here
from yade import export, pack, utils
from yade_export import export_bodies, export_interactions

CASE = "peri3d_shear"
O.periodic = True
L = 0.022
O.cell.setBox(L, L, L)
O.materials.append(FrictMat(young=5e7, poisson=0.3, frictionAngle=math.atan(0.5), density=2500, label="grains"))
sp = pack.SpherePack()
n = sp.makeCloud((0, 0, 0), (L, L, L), rMean=0.001, rRelFuzz=0.3, num=600, periodic=True, seed=1)
sp.toSimulation(material="grains")

O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb()]),
    InteractionLoop(
        [Ig2_Sphere_Sphere_ScGeom()], [Ip2_FrictMat_FrictMat_FrictPhys()], [Law2_ScGeom_FrictPhys_CundallStrack()]
    ),
    PeriTriaxController(
        label="triax",
        goal=(-1e5, -1e5, -1e5),
        stressMask=7,
        dynCell=True,
        maxStrainRate=(2, 2, 2),
        maxUnbalanced=0.005,
        relStressTol=1e-3,
        doneHook="compressed()",
    ),
    NewtonIntegrator(damping=0.3),
]
O.dt = 0.5 * PWaveTimeStep()
stage = {"compressed": False}


def compressed():
    stage["compressed"] = True
    O.pause()


O.run(400000, True)
if not stage["compressed"]:
    raise SystemExit("isotropic compression did not converge")
print("compressed at iter", O.iter, "stress", utils.getStress(), "unbalanced", utils.unbalancedForce())
triax.doneHook = ""
gamma_dot = 2.0
steps = round(0.20 / (gamma_dot * O.dt))  # an int: O.dt is a float (double-precision YADE)
O.cell.velGrad = Matrix3(0, gamma_dot, 0, 0, 0, 0, 0, 0, 0)
# PeriTriaxController rewrites the diagonal of velGrad each step (normal stresses held at 100 kPa)
# and leaves the imposed xy shear rate alone
for k in range(20):
    O.run(steps // 20, True)
    O.cell.velGrad[0, 1] = gamma_dot
    print(
        "shear",
        k,
        "iter",
        O.iter,
        "xy",
        O.cell.hSize[0, 1] / O.cell.hSize[1, 1],
        "stress diag",
        utils.getStress()[0, 0],
        utils.getStress()[1, 1],
        utils.getStress()[2, 2],
        "sxy",
        utils.getStress()[0, 1],
    )
triax.dead = True
O.cell.velGrad = Matrix3.Zero
print("sheared at iter", O.iter, "hSize", O.cell.hSize, "stress", utils.getStress())
# one more step with velGrad = 0 so that the exported forces belong to the exported positions
# VTKRecorder (XML VTK) placed last, so that it records the state of that same final step
# (its "intr" recorder segfaults in this periodic scene after writing its file, so only spheres here)
O.engines = [
    *O.engines,
    VTKRecorder(fileName="peri3d_shear.vtkrec-", recorders=["spheres", "velocity", "id"], iterPeriod=1, ascii=True),
]
O.run(1, True)


def mat(m):
    return [[float(m[i, j]) for j in range(3)] for i in range(3)]


fab = utils.fabricTensor()
fab_split = utils.fabricTensor(splitTensor=True)
nst = utils.normalShearStressTensors()
expected = {
    "simulator": "YADE",
    "version": yade.config.version,
    "case": CASE,
    "iter": O.iter,
    "time": O.time,
    "dt": O.dt,
    "periodic": True,
    "hSize": mat(O.cell.hSize),
    "volume": O.cell.volume,
    "nbodies": len(O.bodies),
    "nspheres": sum(1 for b in O.bodies if isinstance(b.shape, Sphere)),
    "ninteractions_real": sum(1 for i in O.interactions if i.isReal),
    "getStress": mat(utils.getStress()),
    "fabricTensor": [mat(t) if hasattr(t, "rows") else float(t) for t in fab],
    "fabricTensor_splitTensor": [mat(t) if hasattr(t, "rows") else float(t) for t in fab_split],
    "normalShearStressTensors": [mat(t) for t in nst],
    "avgNumInteractions": utils.avgNumInteractions(),
    "avgNumInteractions_skipFree": utils.avgNumInteractions(skipFree=True),
    "unbalancedForce": utils.unbalancedForce(),
    "notes": "getStress(): volume = cell volume; all values straight from YADE, floats in repr precision",
}
with open(f"{CASE}.expected.json", "w") as fh:
    json.dump(expected, fh, indent=2)
    fh.write("\n")

export_interactions(f"{CASE}.interactions.txt")
export_bodies(f"{CASE}.bodies.txt")
export.text(f"{CASE}.export_text.txt")
export.textExt(
    f"{CASE}.export_textExt.txt",
    format="x_y_z_r_attrs",
    attrs=["b.id", "b.state.vel", "O.forces.f(b.id)"],
    comment="id vx vy vz fx fy fz",
)
vtk = export.VTKExporter(f"{CASE}.vtk")
vtk.exportSpheres(what={"id": "b.id", "vel": "b.state.vel"}, numLabel=0)
# (an integer vector such as i.cellDist in `what` gives "wrong 'what' parameter" and is dropped)
vtk.exportInteractions(what={"normalForce": "i.phys.normalForce", "shearForce": "i.phys.shearForce"}, numLabel=0)
vtk.exportPeriodicCell(numLabel=0)
print("done", CASE, O.iter)
