"""granfabric.nscd: a small Moreau–Jean non-smooth contact dynamics solver.

Rigid disks (2D) and spheres (3D) with Coulomb friction and plane walls,
solved by non-linear Gauss–Seidel (see :mod:`granfabric.nscd.solver`),
between plane walls or in a deforming periodic cell
(:mod:`granfabric.nscd.cell`); and rigid convex polygons in 2D
(:mod:`granfabric.nscd.polygon_solver`, :mod:`granfabric.nscd.polygons`).
It generates validation data for the rest of granfabric as core
:class:`~granfabric.Frame` objects.  Needs ``numba``.

Layout: :mod:`~granfabric.nscd.bodies` (disks, spheres),
:mod:`~granfabric.nscd.laws` (Signorini–Coulomb),
:mod:`~granfabric.nscd.detection`, :mod:`~granfabric.nscd.delassus`,
:mod:`~granfabric.nscd.solver` (the time stepper),
:mod:`~granfabric.nscd.walls` (boundary conditions),
:mod:`~granfabric.nscd.cell` (the periodic cell, its mean flow and stress
servo) and :mod:`~granfabric.nscd.protocols` (packing, compaction, shear
tests; periodic compaction and simple shear in
:mod:`~granfabric.nscd.protocols.periodic`).
"""

from .cell import Cell, cell_stress, servo_mass
from .frames import bonded, frame_from_state, read_frames, write_frame, write_frames
from .polygon_solver import PolygonDynamics
from .polygons import PolygonShapes, regular_polygon
from .protocols import (
    CompactionResult,
    CompactionSettings,
    PackingSettings,
    PeriodicCompaction,
    PeriodicCompactionSettings,
    ShearSettings,
    SimpleShearSettings,
    SolverOverrides,
    biaxial,
    compact,
    compact_periodic,
    periodic_biaxial,
    periodic_triaxial,
    random_packing,
    simple_shear,
    triaxial,
)
from .solver import ContactDynamics, NSCDConvergenceWarning, NSCDError, StepInfo, Wall

__all__ = [
    "Cell",
    "CompactionResult",
    "CompactionSettings",
    "ContactDynamics",
    "NSCDConvergenceWarning",
    "NSCDError",
    "PackingSettings",
    "PeriodicCompaction",
    "PeriodicCompactionSettings",
    "PolygonDynamics",
    "PolygonShapes",
    "ShearSettings",
    "SimpleShearSettings",
    "SolverOverrides",
    "StepInfo",
    "Wall",
    "biaxial",
    "bonded",
    "cell_stress",
    "compact",
    "compact_periodic",
    "frame_from_state",
    "periodic_biaxial",
    "periodic_triaxial",
    "random_packing",
    "read_frames",
    "regular_polygon",
    "servo_mass",
    "simple_shear",
    "triaxial",
    "write_frame",
    "write_frames",
]
