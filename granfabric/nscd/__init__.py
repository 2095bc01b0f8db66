"""granfabric.nscd: a small Moreau–Jean non-smooth contact dynamics solver.

Rigid disks (2D) and spheres (3D) with Coulomb friction and plane walls,
solved by non-linear Gauss–Seidel (see :mod:`granfabric.nscd.solver`).
It generates validation data for the rest of granfabric as core
:class:`~granfabric.Frame` objects.  Needs ``numba``.
"""

from .solver import ContactDynamics, NSCDConvergenceWarning, NSCDError, StepInfo, Wall

__all__ = ["ContactDynamics", "NSCDConvergenceWarning", "NSCDError", "StepInfo", "Wall"]
