r"""The periodic cell of the contact-dynamics solver: homogeneous deformation and a stress servo.

A :class:`Cell` is the parallelogram (2D) or parallelepiped (3D) spanned by
the *columns* of the matrix ``h`` (``h[:, k]`` is cell vector ``k``),
periodic along every cell vector.  A point ``x`` has reduced coordinates
``s = h^-1 (x - origin)``; the periodic images of particle ``j`` are
``x_j + h n`` for integer vectors ``n``.  (The data model's
:class:`granfabric.Cell` stores the same vectors as *rows*:
:meth:`Cell.frame_cell` converts.)

Homogeneous deformation
-----------------------
The cell deforms with the velocity gradient ``L`` (``L[a, b] = dv_a/dx_b``,
the mean flow ``v(x) = L (x - origin)``): ``dh/dt = L h``.  Simple shear of
rate ``gamma_dot`` along x with its gradient along y is ``L[0, 1] =
gamma_dot``.  The solver's particle velocities are *fluctuations* ``v'`` about
the mean flow (the total velocity is ``v' + L (x - origin)``); the relative
velocity at a contact between particle ``i`` and the image ``x_j + h n`` of
particle ``j`` is

.. math:: U = v'_j - v'_i + L\,\ell + (\text{rotation terms}),
   \qquad \ell = x_j + h n - x_i,

so the mean flow enters each contact's local problem as the known offset
``L l`` (for a contact across the top of a sheared cell this is the
Lees–Edwards velocity jump ``L h n`` plus the affine part of ``L (x_j -
x_i)``).  The fluctuations obey ``m dv'/dt = F`` (the SLLOD term ``-m L
v'`` is left out: it is of order ``I`` relative to the contact forces in
quasi-static flow).  Positions move with the total velocity and are
remapped into the cell (reduced coordinates modulo 1); the fluctuation
velocity of a particle that crosses a face is unchanged, which is the
Lees–Edwards velocity shift of the total velocity.  The cell is never
flipped (LAMMPS flips a triclinic box when its tilt reaches half an edge):
it keeps the true deformed shape ``h = (I + int L dt) h_0``, so strains read
from successive frames' cells are continuous; the reachable shear strain is
limited by the cell thickness across its faces, which must stay above twice
the search distance (checked at every detection).

The stress servo
----------------
Diagonal components ``L[a, a]`` listed in ``stress_control`` are not
prescribed: they are degrees of freedom of the contact problem, a "cell
mass" ``M`` per component driven by the difference between the contact
stress and the target ``sigma0[a]`` (compression positive):

.. math:: M\,\dot L_{aa} = V\,(\sigma_{aa} - \sigma^0_{a}),\qquad
   V \sigma_{aa} = \sum_c f_a \ell_a ,

(Parrinello–Rahman in strain rate; repulsive contacts expand the cell).
Each contact impulse change ``dP`` updates ``L[a, a] += dP_a l_a / M``
inside the Gauss–Seidel sweep, as a force-controlled wall is updated, so
the servo is implicit and the stress it sees is the converged one; at a
static state (``L`` constant, converged solve) the Love–Weber stress over
the cell volume equals ``sigma0`` to the solver's tolerance.

The gain ``1/M``.  With the reference time ``t_p = <d> sqrt(rho / p0)``,
:func:`servo_mass` takes ``M = V rho <d>^2 / I_c``: a stress imbalance of
``p0`` changes the cell strain rate by ``I_c / t_p`` in a time ``t_p``, i.e.
by an inertial number ``I_c`` (the cell's strain-rate inertial number
``I_cell = |L_aa| t_p``).  The servo's lag (its *drift*) is the stress that
accelerates the cell, ``M dL_aa/dt / V``: relative to ``p0`` it is
``(rho <d>^2 / (I_c p0)) dL_aa/dt``.  In simple shear at inertial number
``I`` the dilation rate ``L_yy = gamma_dot tan(psi)`` changes over a strain
of order 0.1, so ``dL_yy/dt ~ 10 gamma_dot^2 |d tan(psi)|`` and the
relative drift is about ``10 |d tan psi| I^2 / I_c``: ``< 1e-3`` for
``I = I_c = 1e-3``, zero on average at the critical state (``psi = 0``).  A
smaller ``I_c`` (heavier cell) lags more and a larger one lets the stress
fluctuations of rigid grains shake the cell: ``I_cell`` fluctuates by
about ``I_c`` times the relative stress fluctuation.

Over any window of ``k`` steps (duration ``T = k dt``) the servo's balance
is exact: ``mean(sigma_aa) - sigma0 = M (L_aa(end) - L_aa(start)) / (V
T)`` (to the change of ``V`` in the window), so the error of a window mean
is the change of the cell's strain-rate inertial number over the window,
``(I_cell(end) - I_cell(start)) / (I_c T / t_p)``, and it falls like
``1/T``.  A single step's stress is not servoed to anything: the stress of
rigid grains fluctuates from step to step.  Measured on the README's
example (500 disks, dense, ``I = I_c = 4e-3``, ``dt = 0.02 t_p``, shear
strain 0.2): single steps ``sigma_yy / sigma_n`` 1.004 +- 0.41 (0.06 to
6.5), and the rms error of window means 0.19, 0.078, 0.051, 0.031, 0.012
over windows of 0.2, 1, 2, 4 and 10 ``t_p``; at 4 ``t_p`` the same as the
500-disk runs at ``I = 2e-3`` (0.028-0.032, ``dt = 0.04 t_p``, 100-step
windows), so a larger ``I = I_c`` does not make the servo lag more.  The
largest window error is the start of the test, while the servo accelerates
the cell to the dilation rate (0.15 over the first 2 ``t_p`` above).  An
optional cell
damping ``c`` (1/time) adds ``-c M L_aa`` to the servo (implicitly), to
drain the cell's own oscillation during preparation.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from ..contacts import Cell as FrameCell
from ..errors import NSCDError

if TYPE_CHECKING:
    from .solver import ContactDynamics

__all__ = ["Cell", "cell_stress", "servo_mass"]


def cell_stress(sim: ContactDynamics) -> np.ndarray:
    """Love–Weber stress of the last step over the cell volume, ``sigma = (1/V_m) sum l (x) f``; shape (d, d).

    Compression positive; branch vectors through the images and the volume
    ``V_m = det h_m`` of the intermediate configuration where the contact
    problem was solved.  Zero before the first step.
    """
    d = sim.dim
    if sim.c1.size == 0:
        return np.zeros((d, d))
    f = sim.P / sim.dt
    return (sim._branch.T @ f) / sim._vm


def servo_mass(volume: float, density: float, d_mean: float, servo_inertial: float) -> float:
    """Cell mass ``M = V rho <d>^2 / I_c`` of the stress servo (module docstring).

    Parameters
    ----------
    volume : float
        Cell volume ``V`` (an area in 2D).
    density : float
        Particle density ``rho``.
    d_mean : float
        Mean particle diameter ``<d>``.
    servo_inertial : float
        The servo's inertial number ``I_c``: a stress imbalance ``p0`` held
        for ``t_p = <d> sqrt(rho/p0)`` changes the cell's strain rate by
        ``I_c / t_p``.

    Returns
    -------
    float

    Raises
    ------
    NSCDError
        A non-positive argument.
    """
    for name, value in (
        ("volume", volume),
        ("density", density),
        ("d_mean", d_mean),
        ("servo_inertial", servo_inertial),
    ):
        if not float(value) > 0:
            raise NSCDError(f"servo_mass: {name} must be positive, got {value!r}")
    return float(volume) * float(density) * float(d_mean) ** 2 / float(servo_inertial)


@dataclasses.dataclass(eq=False)
class Cell:
    """A deforming periodic cell (module docstring); mutable, advanced by the solver.

    Parameters
    ----------
    h : array_like, shape (d, d)
        Cell vectors as columns, upper triangular (``h[a, b] = 0`` for ``a >
        b``: the first vector along x, the second in the xy plane), as
        LAMMPS' triclinic boxes.
    origin : array_like, shape (d,), optional
        The lower corner and the fixed point of the mean flow; zeros by default.
    periodic : sequence of bool, optional
        Periodicity along each cell vector; all True by default (the solver
        needs every axis periodic).
    velocity_gradient : array_like, shape (d, d), optional
        The mean-flow gradient ``L`` (``L[a, b] = dv_a/dx_b``); zeros by
        default.  Components under stress control are overwritten by the
        servo.
    stress_control : sequence of int, optional
        Axes ``a`` whose ``L[a, a]`` the servo drives to the target stress.
    target_stress : array_like, shape (d,), optional
        The target normal stresses ``sigma0[a]`` (compression positive) of
        the controlled axes; the other entries are ignored.
    mass : float, optional
        Cell mass ``M`` of the servo (:func:`servo_mass`); required with
        ``stress_control``.
    damping : float, default 0
        Damping rate ``c`` (1/time) of the servoed components.

    Attributes
    ----------
    strain : ndarray, shape (d, d)
        ``int L dt`` since the start (``strain[0, 1]`` is the shear strain
        ``gamma`` of simple shear).

    Raises
    ------
    NSCDError
        A matrix that is not (d, d) upper triangular with a positive
        determinant, d not 2 or 3, arrays of the wrong shape, an axis out of
        range in ``stress_control``, or a controlled axis without a positive
        ``mass``.
    """

    h: np.ndarray
    origin: np.ndarray | None = None
    periodic: tuple[bool, ...] | None = None
    velocity_gradient: np.ndarray | None = None
    stress_control: tuple[int, ...] = ()
    target_stress: np.ndarray | None = None
    mass: float | None = None
    damping: float = 0.0
    strain: np.ndarray = dataclasses.field(init=False)

    def __post_init__(self) -> None:
        try:
            h = np.array(self.h, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise NSCDError(f"cell h: expected a (d, d) array of numbers, got {self.h!r}") from exc
        if h.ndim != 2 or h.shape[0] != h.shape[1] or h.shape[0] not in (2, 3):
            raise NSCDError(f"cell h: expected shape (2, 2) or (3, 3), got {h.shape}")
        d = h.shape[0]
        if np.any(np.tril(h, -1) != 0) or not np.all(np.isfinite(h)) or not np.linalg.det(h) > 0:
            raise NSCDError(
                "cell h: the cell vectors (columns) must form a finite upper-triangular matrix with a positive "
                f"determinant, got {h.tolist()}"
            )
        self.h = h
        self.origin = self._vector("origin", self.origin, d)
        per = (True,) * d if self.periodic is None else tuple(bool(p) for p in self.periodic)
        if len(per) != d:
            raise NSCDError(f"cell periodic: expected {d} flags, got {self.periodic!r}")
        self.periodic = per
        L = np.zeros((d, d)) if self.velocity_gradient is None else np.array(self.velocity_gradient, dtype=float)
        if L.shape != (d, d) or not np.all(np.isfinite(L)):
            raise NSCDError(f"cell velocity_gradient: expected a finite ({d}, {d}) array")
        self.velocity_gradient = L
        axes = tuple(int(a) for a in self.stress_control)
        if any(a < 0 or a >= d for a in axes) or len(set(axes)) != len(axes):
            raise NSCDError(f"cell stress_control: expected distinct axes in 0..{d - 1}, got {self.stress_control!r}")
        self.stress_control = axes
        self.target_stress = self._vector("target_stress", self.target_stress, d)
        if axes and not (self.mass is not None and float(self.mass) > 0):
            raise NSCDError(f"cell mass must be positive with stress_control, got {self.mass!r}")
        if not float(self.damping) >= 0:
            raise NSCDError(f"cell damping must be >= 0, got {self.damping!r}")
        self.damping = float(self.damping)
        self.strain = np.zeros((d, d))

    @staticmethod
    def _vector(name: str, value: ArrayLike | None, d: int) -> np.ndarray:
        out = np.zeros(d) if value is None else np.array(value, dtype=float).reshape(-1)
        if out.shape != (d,) or not np.all(np.isfinite(out)):
            raise NSCDError(f"cell {name}: expected {d} finite numbers, got {value!r}")
        return out

    @classmethod
    def box(cls, lengths: Sequence[float], **kwargs) -> Cell:
        """An orthogonal cell with edge lengths ``lengths`` (the other parameters as keywords)."""
        return cls(np.diag(np.asarray(lengths, dtype=float)), **kwargs)

    @property
    def dim(self) -> int:
        """Dimension d."""
        return self.h.shape[0]

    @property
    def volume(self) -> float:
        """``det h`` (an area in 2D)."""
        return float(np.linalg.det(self.h))

    @property
    def inverse_mass(self) -> np.ndarray:
        """``1/M`` on the diagonal entries of the controlled axes, zero elsewhere; shape (d, d)."""
        imc = np.zeros((self.dim, self.dim))
        for a in self.stress_control:
            imc[a, a] = 1.0 / float(self.mass)  # type: ignore[arg-type]
        return imc

    @property
    def shear_strain(self) -> float:
        """``strain[0, 1]``: the shear strain ``gamma`` of simple shear along x, gradient along y."""
        return float(self.strain[0, 1])

    def thickness(self) -> np.ndarray:
        """Distance between the two faces across each cell vector, ``1 / |row k of h^-1|``; shape (d,)."""
        return 1.0 / np.linalg.norm(np.linalg.inv(self.h), axis=1)

    def wrap(self, x: np.ndarray) -> np.ndarray:
        """Positions mapped into the cell (reduced coordinates modulo 1 along the periodic axes)."""
        s = np.linalg.solve(self.h, (x - self.origin).T).T
        per = np.array(self.periodic)
        s[:, per] -= np.floor(s[:, per])
        return self.origin + s @ self.h.T

    def frame_cell(self, h: np.ndarray | None = None) -> FrameCell:
        """The data model's :class:`granfabric.Cell` of this cell (rows = cell vectors), optionally for ``h``."""
        m = self.h if h is None else h
        return FrameCell(matrix=m.T.copy(), origin=self.origin.copy(), periodic=tuple(self.periodic))  # type: ignore[arg-type]

    def copy(self) -> Cell:
        """An independent copy (strain included)."""
        c = dataclasses.replace(self)
        c.strain = self.strain.copy()
        return c
