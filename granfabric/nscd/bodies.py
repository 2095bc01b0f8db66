"""Rigid bodies of the contact-dynamics solver: disks (2D) and spheres (3D).

A body is a centre, a radius and a uniform mass density.  This module holds
what depends on the shape: volume, mass, moment of inertia and the number
of rotational degrees of freedom.  Other shapes add their own functions here.
"""

from __future__ import annotations

import numpy as np

__all__ = ["mass", "moment_of_inertia", "rotational_dofs", "volume"]


def rotational_dofs(dim: int) -> int:
    """Number of rotational degrees of freedom: 1 for a disk, 3 for a sphere."""
    return 1 if dim == 2 else 3


def volume(radius: np.ndarray, dim: int) -> np.ndarray:
    """Disk area ``pi R^2`` (2D, per unit thickness) or sphere volume ``4/3 pi R^3`` (3D)."""
    return np.pi * radius**2 if dim == 2 else 4 / 3 * np.pi * radius**3


def mass(radius: np.ndarray, dim: int, density: float) -> np.ndarray:
    """Mass ``rho V`` of uniform disks or spheres of density ``rho``."""
    return density * volume(radius, dim)


def moment_of_inertia(m: np.ndarray, radius: np.ndarray, dim: int) -> np.ndarray:
    """Moment of inertia about the centre: ``m R^2 / 2`` (disk), ``2 m R^2 / 5`` (sphere)."""
    return (0.5 if dim == 2 else 0.4) * m * radius**2
