"""granfabric.nscd: a small Moreau–Jean non-smooth contact dynamics solver.

Rigid disks (2D) and spheres (3D) with Coulomb friction and plane walls,
solved by non-linear Gauss–Seidel (see :mod:`granfabric.nscd.solver`).
It generates validation data for the rest of granfabric as core
:class:`~granfabric.Frame` objects.  Needs ``numba``.
"""

from .frames import frame_from_state, read_frames, write_frame, write_frames
from .protocols import biaxial, compact, random_packing, triaxial
from .solver import ContactDynamics, NSCDConvergenceWarning, NSCDError, StepInfo, Wall

__all__ = [
    "ContactDynamics",
    "NSCDConvergenceWarning",
    "NSCDError",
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
