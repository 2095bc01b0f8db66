"""Boundary conditions of the contact-dynamics solver: plane walls and the box they bound.

* :class:`Wall` – an infinite rigid plane translating along its normal, at a
  prescribed velocity or under a prescribed force;
* :class:`Box` and :func:`box_walls` – the ``2 d`` walls of an axis-aligned
  box, named ``left``/``right`` (axis x), ``back``/``front`` (axis y, 3D
  only) and ``bottom``/``top`` (the last axis);
* :func:`wall_stress`, :func:`set_wall_stress` and :func:`solid_fraction` –
  the box's stresses from the wall forces, stress-controlled walls, and the
  solid fraction of the box.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from ..errors import NSCDError
from ._checks import as_float_array
from .bodies import volume

if TYPE_CHECKING:
    from .solver import ContactDynamics

__all__ = ["Box", "Wall", "box_walls", "set_wall_stress", "solid_fraction", "wall_arrays", "wall_stress"]

_NAMES = {2: (("left", "right"), ("bottom", "top")), 3: (("left", "right"), ("back", "front"), ("bottom", "top"))}
_MODES = ("velocity", "force")


@dataclasses.dataclass
class Wall:
    """A rigid plane wall that translates along its own normal.

    Parameters
    ----------
    name : str
        Name of the wall (written into frames).
    point : array_like, shape (d,)
        A point of the plane (moves with the wall).
    normal : array_like, shape (d,)
        Unit normal pointing into the sample (normalised on construction).
    mu : float, default 0
        Particle-wall friction coefficient.
    mode : {"velocity", "force"}
        ``"velocity"``: the wall moves at ``velocity`` (along ``normal``).
        ``"force"``: a force ``force`` (along ``normal``, positive pushing
        into the sample) is applied to a wall of mass ``mass``.
    velocity : float, default 0
        Normal velocity (prescribed, or the current one in force mode).
    force : float, default 0
        Applied normal force in force mode (units of force; in 2D force per
        unit thickness).
    mass : float, default inf
        Wall mass in force mode.
    damping : float, default 0
        Viscous damping rate ``c`` (1/time) of a force-controlled wall:
        ``M dv/dt = F + F_contacts - c M v``, integrated implicitly.

    Raises
    ------
    NSCDError
        For a zero or non-numeric normal, a non-numeric point, an unknown
        mode, a negative friction coefficient or damping rate, or a
        force-controlled wall without a finite positive mass.
    """

    name: str
    point: np.ndarray
    normal: np.ndarray
    mu: float = 0.0
    mode: str = "velocity"
    velocity: float = 0.0
    force: float = 0.0
    mass: float = np.inf
    damping: float = 0.0

    def __post_init__(self) -> None:
        self.point = as_float_array(f"wall {self.name!r}: point", self.point)
        n = as_float_array(f"wall {self.name!r}: normal", self.normal)
        ln = np.linalg.norm(n)
        if not ln > 0:
            raise NSCDError(f"wall {self.name!r}: zero normal")
        self.normal = n / ln
        if self.mode not in _MODES:
            raise NSCDError(f"wall {self.name!r}: mode must be 'velocity' or 'force', got {self.mode!r}")
        if self.mode == "force" and not (np.isfinite(self.mass) and self.mass > 0):
            raise NSCDError(
                f"wall {self.name!r}: a force-controlled wall needs a finite positive mass, got {self.mass!r}"
            )
        if not self.mu >= 0:
            raise NSCDError(f"wall {self.name!r}: mu must be >= 0, got {self.mu!r}")
        if not self.damping >= 0:
            raise NSCDError(f"wall {self.name!r}: damping must be >= 0, got {self.damping!r}")


def wall_arrays(walls: Sequence[Wall], dim: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The walls' points, normals, normal velocities and inverse masses as arrays for the kernels.

    Returns
    -------
    point, normal : ndarray, shape (max(W, 1), dim)
    velocity, inverse_mass : ndarray, shape (max(W, 1),)
        ``inverse_mass`` is ``1/M`` for a force-controlled wall and 0 for a
        velocity-controlled one.  With no walls every array has one row of zeros.
    """
    nw = len(walls)
    pt = np.zeros((max(nw, 1), dim))
    nm = np.zeros((max(nw, 1), dim))
    vw = np.zeros(max(nw, 1))
    imw = np.zeros(max(nw, 1))
    for k, wl in enumerate(walls):
        pt[k] = wl.point
        nm[k] = wl.normal
        vw[k] = wl.velocity
        imw[k] = 1.0 / wl.mass if wl.mode == "force" else 0.0
    return pt, nm, vw, imw


@dataclasses.dataclass(frozen=True)
class Box:
    """Index of the walls bounding an axis-aligned box: ``pairs[a] = (lower, upper)``.

    Parameters
    ----------
    dim : int
        Dimension (2 or 3).
    pairs : tuple of (int, int)
        For each axis, the indices (in ``sim.walls``) of its lower and upper wall.
    """

    dim: int
    pairs: tuple

    @classmethod
    def standard(cls, dim: int) -> Box:
        """The box of :func:`box_walls`: walls ``2a`` (lower) and ``2a + 1`` (upper) on axis ``a``."""
        return cls(dim, tuple((2 * a, 2 * a + 1) for a in range(dim)))

    def bounds(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper corners from the wall points, shape (d,) each."""
        lo = np.array([points[self.pairs[a][0], a] for a in range(self.dim)])
        hi = np.array([points[self.pairs[a][1], a] for a in range(self.dim)])
        return lo, hi

    def lengths(self, sim: ContactDynamics) -> np.ndarray:
        """Edge lengths of the box at the walls' current positions, shape (d,)."""
        lo, hi = self.bounds(np.array([wl.point for wl in sim.walls]))
        return hi - lo

    def face_areas(self, sim: ContactDynamics) -> np.ndarray:
        """Area of the faces normal to each axis (a length in 2D)."""
        L = self.lengths(sim)
        return np.array([np.prod(np.delete(L, a)) for a in range(self.dim)])


def box_walls(lo: ArrayLike, hi: ArrayLike, *, mu_wall: float = 0.0) -> list[Wall]:
    """Walls of the box ``[lo, hi]`` (normals into the box), all fixed.

    Parameters
    ----------
    lo, hi : array_like, shape (d,)
        Lower and upper corners, d = 2 or 3.
    mu_wall : float, default 0
        Friction coefficient of every wall.

    Returns
    -------
    list of Wall
        ``2 d`` walls, lower then upper for each axis (the order of
        :meth:`Box.standard`).
    """
    lo = as_float_array("lo", lo)
    hi = as_float_array("hi", hi)
    d = lo.size
    if lo.shape != (d,) or hi.shape != (d,) or d not in _NAMES:
        raise NSCDError(f"lo, hi: expected two corners of 2 or 3 components, got shapes {lo.shape} and {hi.shape}")
    out = []
    for a in range(d):
        e = np.zeros(d)
        e[a] = 1.0
        out.append(Wall(_NAMES[d][a][0], lo.copy(), e, mu=mu_wall))
        out.append(Wall(_NAMES[d][a][1], hi.copy(), -e, mu=mu_wall))
    return out


def wall_stress(sim: ContactDynamics, box: Box) -> np.ndarray:
    """Principal stresses along the box axes from the wall forces.

    ``sigma_a = (|F_lower . e_a| + |F_upper . e_a|) / (2 A_a)`` with ``A_a``
    the current face area (a length in 2D); compression positive.

    Returns
    -------
    ndarray, shape (d,)
    """
    f = sim.wall_forces()
    A = box.face_areas(sim)
    s = np.empty(box.dim)
    for a, (lo, hi) in enumerate(box.pairs):
        s[a] = 0.5 * (abs(f[lo, a]) + abs(f[hi, a])) / A[a]
    return s


def set_wall_stress(sim: ContactDynamics, box: Box, stresses: np.ndarray, axes: Iterable[int]) -> None:
    """Set the force of the upper wall of each axis in ``axes`` to ``stresses[a] * A_a``.

    ``A_a`` is the current face area; the walls must be force-controlled for
    the force to act.
    """
    A = box.face_areas(sim)
    for a in axes:
        wl = sim.walls[box.pairs[a][1]]
        wl.force = float(stresses[a] * A[a])


def solid_fraction(sim: ContactDynamics, box: Box) -> float:
    """Particle volume (area in 2D) over the volume of the box (polygons: their own areas)."""
    area = getattr(sim, "area", None)
    total = area.sum() if area is not None else volume(sim.r, sim.dim).sum()
    return float(total / np.prod(box.lengths(sim)))
