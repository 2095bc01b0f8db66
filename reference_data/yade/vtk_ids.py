# granfabric reference fixture: YADE VTKExporter interaction files that carry the ids, normal,
# contact point and cellDist of each interaction, in a walled and a periodic scene.
# Two scenes, each of 250 frictional spheres (mean radius 1 mm +-30 %, makeCloud seed 1,
# Cundall-Strack linear contacts, FrictMat E = 5e7 Pa, nu = 0.3, friction 0.5):
#   walls: six frictionless walls (aabbWalls, Box bodies of thickness 0), isotropic compression
#          to 100 kPa with TriaxialStressController, then a short triaxial compression along y;
#   peri:  periodic cube, isotropic compression to 100 kPa with PeriTriaxController, then simple
#          shear Cell.velGrad[0, 1] = 2/s to gamma = 0.05 (interactions across the faces: cellDist != 0).
# Each scene then stops its controller, runs one step (forces and positions of the same step) and
# writes VTKExporter files (6 significant digits) and what YADE reports (full precision) in JSON.
# VTKRecorder's "intr" recorder is not used: in this build (Yade 2023.02a) it writes only forceN
# and absForceT (no ids, Float32 points) and the process segfaults right after writing it.
# Run by generate.sh as: yade -j1 -n -x vtk_ids.py
import json
import math

from yade import export, pack, utils

CASE = "vtk_ids"
young = 5e7
INTR = {
    "id1": "i.id1",
    "id2": "i.id2",
    "normal": "i.geom.normal",
    "contactPoint": "i.geom.contactPoint",
    "cellDist": "Vector3(i.cellDist[0], i.cellDist[1], i.cellDist[2])",
    "normalForce": "i.phys.normalForce",
    "shearForce": "i.phys.shearForce",
}


def mat(m):
    return [[float(m[i, j]) for j in range(3)] for i in range(3)]


def vec(v):
    return [float(v[k]) for k in range(3)]


def is_sphere(b):
    return isinstance(b.shape, Sphere)


def love_weber_contact_point(volume):
    """(1/V) sum l (x) f over the real interactions.

    Sphere-sphere: l = x2 + hSize cellDist - x1, f on 2 by 1; sphere-wall: l from the sphere centre to
    ScGeom.contactPoint, f = the force by the sphere on the wall.
    """
    s = Matrix3.Zero
    for i in O.interactions:
        if not i.isReal:
            continue
        b1, b2 = O.bodies[i.id1], O.bodies[i.id2]
        f = i.phys.normalForce + i.phys.shearForce  # on body 2 by body 1
        if is_sphere(b1) and is_sphere(b2):
            shift = O.cell.hSize * Vector3(i.cellDist[0], i.cellDist[1], i.cellDist[2]) if O.periodic else Vector3.Zero
            l = b2.state.pos + shift - b1.state.pos
        elif is_sphere(b2):  # wall is body 1: the sphere pushes the wall with -f
            l, f = i.geom.contactPoint - b2.state.pos, -f
        else:
            l = i.geom.contactPoint - b1.state.pos
        s += l.outer(f)
    return mat(s / volume)


def report(scene, extra):
    real = [i for i in O.interactions if i.isReal]
    out = {
        "simulator": "YADE",
        "version": yade.config.version,
        "case": CASE,
        "scene": scene,
        "iter": O.iter,
        "periodic": bool(O.periodic),
        "nspheres": sum(1 for b in O.bodies if is_sphere(b)),
        "ninteractions_real": len(real),
        "ninteractions_real_sphere_sphere": sum(
            1 for i in real if is_sphere(O.bodies[i.id1]) and is_sphere(O.bodies[i.id2])
        ),
        "ninteractions_cellDist_nonzero": sum(1 for i in real if tuple(i.cellDist) != (0, 0, 0)),
        "max_id": max(b.id for b in O.bodies),
        "fabricTensor": mat(utils.fabricTensor()[0]),
        "avgNumInteractions": utils.avgNumInteractions(),
    }
    out.update(extra)
    return out


def export_vtk(scene, periodic):
    vtk = export.VTKExporter(f"{CASE}.{scene}")
    vtk.exportSpheres(what={"id": "b.id", "vel": "b.state.vel"}, numLabel=0)
    vtk.exportInteractions(what=INTR, numLabel=0)
    if periodic:
        vtk.exportPeriodicCell(numLabel=0)


def engines(*controller):
    return [
        ForceResetter(),
        InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Box_Aabb()]),
        InteractionLoop(
            [Ig2_Sphere_Sphere_ScGeom(), Ig2_Box_Sphere_ScGeom()],
            [Ip2_FrictMat_FrictMat_FrictPhys()],
            [Law2_ScGeom_FrictPhys_CundallStrack()],
        ),
        *controller,
    ]


expected = {}

# ------------------------------------------------------------------ walls
mn, mx = Vector3(0, 0, 0), Vector3(0.015, 0.015, 0.015)
O.materials.append(FrictMat(young=young, poisson=0.3, frictionAngle=math.atan(0.5), density=2500, label="spheres"))
O.materials.append(FrictMat(young=young, poisson=0.3, frictionAngle=0, density=0, label="walls"))
wallIds = O.bodies.append(aabbWalls([mn, mx], thickness=0, material="walls"))
sp = pack.SpherePack()
sp.makeCloud(mn, mx, rMean=0.001, rRelFuzz=0.3, num=250, periodic=False, seed=1)
sp.toSimulation(material="spheres")
triax = TriaxialStressController(
    maxMultiplier=1.0 + 2e4 / young,
    finalMaxMultiplier=1.0 + 2e3 / young,
    thickness=0,
    stressMask=7,
    internalCompaction=False,
)
triax.goal1 = triax.goal2 = triax.goal3 = -1e5
O.engines = engines(
    GlobalStiffnessTimeStepper(active=1, timeStepUpdateInterval=100, timestepSafetyCoefficient=0.8),
    triax,
    NewtonIntegrator(damping=0.2),
)
for _ in range(400):
    O.run(1000, True)
    if abs(triax.meanStress + 1e5) / 1e5 < 0.01 and utils.unbalancedForce() < 0.01:
        break
else:
    raise SystemExit("walls: isotropic compression did not converge")
print("walls: compressed at iter", O.iter, "meanStress", triax.meanStress)
triax.stressMask = 5
triax.goal1 = triax.goal3 = -1e5
triax.goal2 = -1.0
e0 = triax.strain[1]
for _ in range(100):
    O.run(500, True)
    if not e0 - triax.strain[1] < 0.02:
        break
triax.goal2 = 0.0
O.run(1, True)
wid = {name: getattr(triax, f"wall_{name}_id") for name in ("left", "right", "bottom", "top", "back", "front")}
P = {name: O.bodies[i].state.pos for name, i in wid.items()}
box_volume = (P["right"][0] - P["left"][0]) * (P["top"][1] - P["bottom"][1]) * (P["front"][2] - P["back"][2])
expected["walls"] = report(
    "walls",
    {
        "wall_ids": list(wallIds),
        "wall_pos": [vec(O.bodies[i].state.pos) for i in wallIds],
        "box_volume": box_volume,
        "getStress_box_volume": mat(utils.getStress(box_volume)),
        "love_weber_contact_point_box_volume": love_weber_contact_point(box_volume),
    },
)
export_vtk("walls", False)
print("walls: exported at iter", O.iter, "interactions", expected["walls"]["ninteractions_real"])

# --------------------------------------------------------------- periodic
O.reset()
O.periodic = True
L = 0.0165
O.cell.setBox(L, L, L)
O.materials.append(FrictMat(young=young, poisson=0.3, frictionAngle=math.atan(0.5), density=2500, label="grains"))
sp = pack.SpherePack()
sp.makeCloud((0, 0, 0), (L, L, L), rMean=0.001, rRelFuzz=0.3, num=250, periodic=True, seed=1)
sp.toSimulation(material="grains")
stage = {"compressed": False}


def compressed():
    stage["compressed"] = True
    O.pause()


O.engines = engines(
    PeriTriaxController(
        label="ptriax",
        goal=(-1e5, -1e5, -1e5),
        stressMask=7,
        dynCell=True,
        maxStrainRate=(2, 2, 2),
        maxUnbalanced=0.005,
        relStressTol=1e-3,
        doneHook="compressed()",
    ),
    NewtonIntegrator(damping=0.3),
)
O.dt = 0.5 * PWaveTimeStep()
O.run(400000, True)
if not stage["compressed"]:
    raise SystemExit("peri: isotropic compression did not converge")
print("peri: compressed at iter", O.iter)
ptriax.doneHook = ""
gamma_dot = 2.0
steps = round(0.05 / (gamma_dot * O.dt))
O.cell.velGrad = Matrix3(0, gamma_dot, 0, 0, 0, 0, 0, 0, 0)
for _ in range(5):
    O.run(steps // 5, True)
    O.cell.velGrad[0, 1] = gamma_dot
ptriax.dead = True
O.cell.velGrad = Matrix3.Zero
O.run(1, True)
expected["peri"] = report(
    "peri",
    {
        "hSize": mat(O.cell.hSize),
        "volume": O.cell.volume,
        "getStress": mat(utils.getStress()),
        "love_weber_contact_point": love_weber_contact_point(O.cell.volume),
    },
)
export_vtk("peri", True)
print("peri: exported at iter", O.iter, "interactions", expected["peri"]["ninteractions_real"])

expected["notes"] = (
    "getStress is -(1/V) sum f (x) l with the branch to the wall's State.pos; love_weber_contact_point is "
    "(1/V) sum l (x) f with the wall branch to ScGeom.contactPoint (computed in the script from O.interactions); "
    "floats in repr precision"
)
with open(f"{CASE}.expected.json", "w") as fh:
    json.dump(expected, fh, indent=2)
    fh.write("\n")
print("done", CASE)
