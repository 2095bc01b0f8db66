"""granfabric.nscd: a small Moreau–Jean non-smooth contact dynamics solver.

Rigid disks (2D) and spheres (3D) with Coulomb friction and plane walls,
solved by non-linear Gauss–Seidel (see :mod:`granfabric.nscd.solver`).
It generates validation data for the rest of granfabric as core
:class:`~granfabric.Frame` objects.  Needs ``numba``.

Layout: :mod:`~granfabric.nscd.bodies` (disks, spheres),
:mod:`~granfabric.nscd.laws` (Signorini–Coulomb),
:mod:`~granfabric.nscd.detection`, :mod:`~granfabric.nscd.delassus`,
:mod:`~granfabric.nscd.solver` (the time stepper),
:mod:`~granfabric.nscd.walls` (boundary conditions) and
:mod:`~granfabric.nscd.protocols` (packing, compaction, shear tests).
"""

from .frames import frame_from_state, read_frames, write_frame, write_frames
from .protocols import (
    CompactionResult,
    CompactionSettings,
    PackingSettings,
    ShearSettings,
    biaxial,
    compact,
    random_packing,
    triaxial,
)
from .solver import ContactDynamics, NSCDConvergenceWarning, NSCDError, StepInfo, Wall

__all__ = [
    "CompactionResult",
    "CompactionSettings",
    "ContactDynamics",
    "NSCDConvergenceWarning",
    "NSCDError",
    "PackingSettings",
    "ShearSettings",
    "StepInfo",
    "Wall",
    "biaxial",
    "compact",
    "frame_from_state",
    "random_packing",
    "read_frames",
    "triaxial",
    "write_frame",
    "write_frames",
]
