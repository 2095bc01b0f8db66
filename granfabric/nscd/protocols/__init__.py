"""Sample preparation and shear tests: in a box of plane walls, or in a periodic cell.

* :func:`random_packing` (:mod:`~granfabric.nscd.protocols.packing`) –
  polydisperse disks/spheres on a jittered lattice (a loose "gas", no
  overlaps) in a box of walls.
* :func:`compact` (:mod:`~granfabric.nscd.protocols.compaction`) –
  isotropic compaction by stress-controlled walls to a static state;
  ``route="dense"`` switches friction off while compacting,
  ``route="loose"`` keeps it on (the seed's dense and loose samples).
* :func:`biaxial` (2D) and :func:`triaxial` (3D)
  (:mod:`~granfabric.nscd.protocols.shear`) – the top wall moves down at
  constant velocity, the lateral walls carry a constant stress ``sigma3``;
  generators yielding a :class:`~granfabric.Frame` every ``every`` steps.
* :func:`compact_periodic` and :func:`simple_shear`
  (:mod:`~granfabric.nscd.protocols.periodic`) – the same without walls, in
  a periodic cell: isotropic compaction by the cell's stress servo, and
  simple shear at constant normal stress.

Each takes its settings as keywords, or as a frozen record
(:class:`PackingSettings`, :class:`CompactionSettings`,
:class:`ShearSettings`) passed as ``settings=`` with keywords overriding
its fields.

Units: any consistent set; lengths are in the units of the radii.  The
inertial number is ``I = eps_dot <d> sqrt(rho / p)`` with ``<d>`` the mean
diameter, ``rho`` the particle density and ``p`` the mean wall stress.

Box walls are named ``left``/``right`` (axis x), ``back``/``front`` (axis y,
3D only) and ``bottom``/``top`` (the last axis, the axial direction)
(:mod:`granfabric.nscd.walls`).  The wall at the lower end of each axis is
fixed; the upper one is driven.
"""

from ..walls import Box, box_walls, wall_stress
from .compaction import CompactionResult, CompactionSettings, compact
from .packing import PackingSettings, random_packing, random_radii
from .periodic import (
    PeriodicCompaction,
    PeriodicCompactionSettings,
    SimpleShearSettings,
    compact_periodic,
    periodic_biaxial,
    periodic_triaxial,
    simple_shear,
)
from .shear import ShearSettings, SolverOverrides, biaxial, inertial_number, triaxial

__all__ = [
    "Box",
    "CompactionResult",
    "CompactionSettings",
    "PackingSettings",
    "PeriodicCompaction",
    "PeriodicCompactionSettings",
    "ShearSettings",
    "SimpleShearSettings",
    "SolverOverrides",
    "biaxial",
    "box_walls",
    "compact",
    "compact_periodic",
    "inertial_number",
    "periodic_biaxial",
    "periodic_triaxial",
    "random_packing",
    "random_radii",
    "simple_shear",
    "triaxial",
    "wall_stress",
]
