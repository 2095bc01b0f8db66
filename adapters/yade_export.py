"""Complete per-interaction export for YADE, to run *inside* YADE.

YADE's own exporters (``yade.export.text``/``textExt`` and ``VTKExporter``) print 6 significant
digits and lack what contact mechanics needs (tangential force vectors, the periodic image of each
contact).  This module writes one row per real interaction with everything granfabric needs, every
float in full precision (``repr``), and a header with the periodic cell.

It is plain Python with no granfabric import, so that it runs in YADE's own interpreter.  Copy it
next to a YADE script (or put its folder on ``sys.path``) and call, from the script::

    from yade_export import export_interactions, export_bodies
    export_interactions("contacts.txt.gz")     # gzip when the name ends in .gz
    export_bodies("bodies.txt.gz")

Conventions of the interaction table (those of YADE, written down as verified on YADE 2023.02a):

* ``id1 id2``: ``Interaction.id1``/``id2``; YADE keeps ``id1 < id2``.
* ``x1 y1 z1``, ``x2 y2 z2``: ``State.pos`` of both bodies, **not wrapped** into the periodic cell.
* ``cdx cdy cdz``: ``Interaction.cellDist`` (integers).  The image of body 2 that touches body 1
  is at ``x2 + hSize . cellDist``, so the branch vector 1 -> 2 is
  ``l = x2 + hSize . cellDist - x1`` (``cellDist`` is 0 0 0 in aperiodic scenes).
* ``nx ny nz``: ``ScGeom.normal``, unit, from body 1 towards body 2.
* ``fnx fny fnz``, ``fsx fsy fsz``: ``NormShearPhys.normalForce`` and ``shearForce``; their sum is
  the force **on body 2 by body 1** (body 1 receives the opposite).
* ``cpx cpy cpz``: ``ScGeom.contactPoint``; ``pen``: ``ScGeom.penetrationDepth`` (> 0 overlapping).
* ``r1 r2``: sphere radii (``Sphere.radius``), ``nan`` for a body that is not a sphere (a wall,
  a box, a facet): such interactions are boundary contacts, listed with the body's shape in the
  header lines ``# body <id> <shape> ...``.

Only interactions with ``isReal`` are written.  The header lines start with ``#``; the last one is
``# columns: ...``.  ``# rows: N``, the second line, is the number of rows that follow: the reader
refuses a file with fewer (cut short, even at a row boundary) or more.
"""

import gzip
import math

FORMAT = "granfabric-yade-interactions 1"

COLUMNS = ("id1 id2 x1 y1 z1 x2 y2 z2 cdx cdy cdz nx ny nz fnx fny fnz fsx fsy fsz cpx cpy cpz pen r1 r2").split()


def _open(path):
    if str(path).endswith(".gz"):
        return gzip.open(path, "wt")
    return open(path, "w")


def _f(x):
    return repr(float(x))


def _vec(v):
    return " ".join(_f(v[k]) for k in range(3))


def _omega(O):
    if O is None:
        from yade import O as _O  # the running YADE's Omega, only available inside YADE

        return _O
    return O


def _radius(body):
    shape = body.shape
    if shape.__class__.__name__ == "Sphere":
        return shape.radius
    return math.nan


def _header(O, fh, kind, rows):
    fh.write(f"# format: {FORMAT} ({kind})\n")
    fh.write(f"# rows: {rows}\n")
    fh.write(f"# iter: {O.iter}\n")
    fh.write(f"# time: {_f(O.time)}\n")
    fh.write(f"# dt: {_f(O.dt)}\n")
    fh.write(f"# periodic: {int(bool(O.periodic))}\n")
    if O.periodic:
        h = O.cell.hSize
        # hSize columns are the cell's base vectors; rows written as in the matrix
        for r in range(3):
            fh.write(f"# hSize row {r}: {_f(h[r, 0])} {_f(h[r, 1])} {_f(h[r, 2])}\n")
        fh.write(f"# volume: {_f(O.cell.volume)}\n")
        vg = O.cell.velGrad
        for r in range(3):
            fh.write(f"# velGrad row {r}: {_f(vg[r, 0])} {_f(vg[r, 1])} {_f(vg[r, 2])}\n")
    else:
        fh.write("# volume: nan (aperiodic scene: the control volume is the caller's choice)\n")


def export_interactions(path, O=None):
    """Write every real interaction of the running YADE scene to ``path``; return the row count."""
    O = _omega(O)
    rows = 0
    bodies_not_spheres = set()
    real = 0
    for i in O.interactions:
        if not i.isReal:
            continue
        real += 1
        for bid in (i.id1, i.id2):
            if O.bodies[bid].shape.__class__.__name__ != "Sphere":
                bodies_not_spheres.add(bid)
    with _open(path) as fh:
        _header(O, fh, "interactions", real)
        for bid in sorted(bodies_not_spheres):
            b = O.bodies[bid]
            fh.write(f"# body {bid} {b.shape.__class__.__name__} pos {_vec(b.state.pos)}\n")
        fh.write("# columns: " + " ".join(COLUMNS) + "\n")
        for i in O.interactions:
            if not i.isReal:
                continue
            b1, b2 = O.bodies[i.id1], O.bodies[i.id2]
            g, p = i.geom, i.phys
            cd = i.cellDist
            fh.write(
                " ".join(
                    [
                        str(i.id1),
                        str(i.id2),
                        _vec(b1.state.pos),
                        _vec(b2.state.pos),
                        f"{int(cd[0])} {int(cd[1])} {int(cd[2])}",
                        _vec(g.normal),
                        _vec(p.normalForce),
                        _vec(p.shearForce),
                        _vec(g.contactPoint),
                        _f(g.penetrationDepth),
                        _f(_radius(b1)),
                        _f(_radius(b2)),
                    ]
                )
                + "\n"
            )
            rows += 1
    return rows


BODY_COLUMNS = "id shape x y z r vx vy vz wx wy wz fx fy fz".split()


def export_bodies(path, O=None):
    """Write every body to ``path``; return the row count.

    A row holds the unwrapped ``State.pos``, the radius (or nan), the
    velocities and the resultant force on the body from the force container.
    """
    O = _omega(O)

    rows = 0
    with _open(path) as fh:
        _header(O, fh, "bodies", sum(1 for b in O.bodies if b is not None))
        fh.write("# columns: " + " ".join(BODY_COLUMNS) + "\n")
        for b in O.bodies:
            if b is None:
                continue
            fh.write(
                " ".join(
                    [
                        str(b.id),
                        b.shape.__class__.__name__,
                        _vec(b.state.pos),
                        _f(_radius(b)),
                        _vec(b.state.vel),
                        _vec(b.state.angVel),
                        _vec(O.forces.f(b.id)),
                    ]
                )
                + "\n"
            )
            rows += 1
    return rows
