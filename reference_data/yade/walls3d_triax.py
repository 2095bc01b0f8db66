# granfabric reference fixture: YADE 3D with six walls, triaxial compression.
# 600 frictional spheres (mean radius 1 mm +-30 %), Cundall-Strack linear contacts (FrictMat,
# E = 5e7 Pa, nu = 0.3, friction 0.5) in a box of six frictionless walls (aabbWalls, Box bodies of
# thickness 0) -> isotropic compression to 100 kPa (TriaxialStressController, stressMask 7) ->
# drained triaxial compression: y shortened at a constant rate, x and z held at 100 kPa
# (stressMask 5), to an axial strain of 5 % -> exports.
# Run by generate.sh as: yade -j1 -n -x walls3d_triax.py
import json
import math
import os
import sys

sys.path.insert(0, os.getcwd())  # generate.sh copies adapters/yade_export.py here
from yade import export, pack, utils
from yade_export import export_bodies, export_interactions

CASE = "walls3d_triax"
young = 5e7
mn, mx = Vector3(0, 0, 0), Vector3(0.02, 0.02, 0.02)
O.materials.append(FrictMat(young=young, poisson=0.3, frictionAngle=math.atan(0.5), density=2500, label="spheres"))
O.materials.append(FrictMat(young=young, poisson=0.3, frictionAngle=0, density=0, label="walls"))
walls = aabbWalls([mn, mx], thickness=0, material="walls")
wallIds = O.bodies.append(walls)
sp = pack.SpherePack()
sp.makeCloud(mn, mx, rMean=0.001, rRelFuzz=0.3, num=600, periodic=False, seed=1)
sp.toSimulation(material="spheres")

triax = TriaxialStressController(
    maxMultiplier=1.0 + 2e4 / young,
    finalMaxMultiplier=1.0 + 2e3 / young,
    thickness=0,
    stressMask=7,
    internalCompaction=False,
)
triax.goal1 = triax.goal2 = triax.goal3 = -1e5
O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Box_Aabb()]),
    InteractionLoop(
        [Ig2_Sphere_Sphere_ScGeom(), Ig2_Box_Sphere_ScGeom()],
        [Ip2_FrictMat_FrictMat_FrictPhys()],
        [Law2_ScGeom_FrictPhys_CundallStrack()],
    ),
    GlobalStiffnessTimeStepper(active=1, timeStepUpdateInterval=100, timestepSafetyCoefficient=0.8),
    triax,
    NewtonIntegrator(damping=0.2),
]

# isotropic compression until the mean wall stress is within 1 % of 100 kPa and the packing is static
for _ in range(400):
    O.run(1000, True)
    if abs(triax.meanStress + 1e5) / 1e5 < 0.01 and utils.unbalancedForce() < 0.01:
        break
else:
    raise SystemExit("isotropic compression did not converge")
print("compressed at iter", O.iter, "meanStress", triax.meanStress, "unbalanced", utils.unbalancedForce())

# triaxial compression along y at 1 /s, lateral stresses held
triax.stressMask = 5
triax.goal1 = triax.goal3 = -1e5
triax.goal2 = -1.0
e0 = triax.strain[1]  # TriaxialStressController.strain: compression negative
for _ in range(200):
    O.run(1000, True)
    if not e0 - triax.strain[1] < 0.05:
        break
    print("triax iter", O.iter, "strain", list(triax.strain), "stress y", triax.stress(triax.wall_bottom_id)[1])
# hold the walls still for the exported step: forces then belong to the exported positions
triax.goal2 = 0.0
# VTKRecorder (XML VTK) placed last, so that it records the state of that same final step
# (its "intr" recorder segfaults in this build right after writing its file, so no interactions here)
O.engines = [
    *O.engines,
    VTKRecorder(
        fileName="walls3d_triax.vtkrec-", recorders=["spheres", "velocity", "id", "boxes"], iterPeriod=1, ascii=True
    ),
]
O.run(1, True)


def mat(m):
    return [[float(m[i, j]) for j in range(3)] for i in range(3)]


def vec(v):
    return [float(v[k]) for k in range(3)]


wid = {name: getattr(triax, f"wall_{name}_id") for name in ("left", "right", "bottom", "top", "back", "front")}
P = {name: O.bodies[i].state.pos for name, i in wid.items()}
# the box between the walls (thickness 0: a wall's State.pos lies on its inner face)
box_volume = (P["right"][0] - P["left"][0]) * (P["top"][1] - P["bottom"][1]) * (P["front"][2] - P["back"][2])
fab = utils.fabricTensor()
fab_split = utils.fabricTensor(splitTensor=True)
expected = {
    "simulator": "YADE",
    "version": yade.config.version,
    "case": CASE,
    "iter": O.iter,
    "time": O.time,
    "dt": O.dt,
    "periodic": False,
    "nbodies": len(O.bodies),
    "nspheres": sum(1 for b in O.bodies if isinstance(b.shape, Sphere)),
    "wall_ids": list(wallIds),
    "wall_pos": [vec(O.bodies[i].state.pos) for i in wallIds],
    "wall_stress": [vec(triax.stress(i)) for i in wallIds],
    "triax_wall_ids": wid,
    "box_volume": box_volume,
    "triax_strain": vec(triax.strain),
    "triax_porosity": triax.porosity,
    "ninteractions_real": sum(1 for i in O.interactions if i.isReal),
    "ninteractions_real_sphere_sphere": sum(
        1
        for i in O.interactions
        if i.isReal and isinstance(O.bodies[i.id1].shape, Sphere) and isinstance(O.bodies[i.id2].shape, Sphere)
    ),
    "getStress_box_volume": mat(utils.getStress(box_volume)),
    "getStress_default_volume": mat(utils.getStress()),
    "aabbDim": vec(utils.aabbDim()),
    "fabricTensor": [mat(t) if hasattr(t, "rows") else float(t) for t in fab],
    "fabricTensor_splitTensor": [mat(t) if hasattr(t, "rows") else float(t) for t in fab_split],
    "avgNumInteractions": utils.avgNumInteractions(),
    "avgNumInteractions_skipFree": utils.avgNumInteractions(skipFree=True),
    "unbalancedForce": utils.unbalancedForce(),
    "notes": "getStress_triax_volume = utils.getStress(box_volume), the box between the walls; "
    "getStress_default_volume = utils.getStress() (volume from utils.aabbDim()); floats in repr precision",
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
# the one export.text format that carries the body ids (walls come first here: ids start at 6)
export.textExt(f"{CASE}.export_id.txt", format="id_x_y_z_r_matId")
vtk = export.VTKExporter(f"{CASE}.vtk")
vtk.exportSpheres(what={"id": "b.id", "vel": "b.state.vel"}, numLabel=0)
vtk.exportInteractions(what={"normalForce": "i.phys.normalForce", "shearForce": "i.phys.shearForce"}, numLabel=0)
print("done", CASE, O.iter)
