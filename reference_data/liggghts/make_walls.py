"""Writes the two flat wall meshes (ASCII STL) used by in.oedo3d_walls.

Each wall is a square of two triangles covering exactly the 19.8 mm x 19.8 mm periodic cell
(x, y from 0 to 19.8 mm), at z = 0 with its normal along +z and at z = 72.6 mm (the top wall's
starting height) with its normal along -z: both normals point into the sample.
"""

import sys


def plate(path, z, lo, hi, nz):
    corners = [(lo, lo, z), (hi, lo, z), (hi, hi, z), (lo, hi, z)]
    triangles = [(0, 1, 2), (0, 2, 3)] if nz > 0 else [(0, 2, 1), (0, 3, 2)]
    with open(path, "w") as fh:
        fh.write("solid wall\n")
        for tri in triangles:
            fh.write(f"  facet normal 0 0 {nz}\n    outer loop\n")
            for k in tri:
                x, y, zk = corners[k]
                fh.write(f"      vertex {x!r} {y!r} {zk!r}\n")
            fh.write("    endloop\n  endfacet\n")
        fh.write("endsolid wall\n")


if __name__ == "__main__":
    out = sys.argv[1] if len(sys.argv) > 1 else "."
    plate(f"{out}/wall_bottom.stl", 0.0, 0.0, 0.0198, 1)
    plate(f"{out}/wall_top.stl", 0.0726, 0.0, 0.0198, -1)
