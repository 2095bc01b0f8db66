r"""Accessible geometrical states: the a_max(z) model of seed section 5.

The geometrical state of a packing is its point ``(z, a)``: coordination
number and fabric anisotropy.  With the state function (seed eq. E)

.. math:: E(\theta) = z P(\theta) = \frac{z}{\pi}\{1 + a\cos 2(\theta-\theta_b)\}

and the two isotropic limit states ``E_min = z_min/pi`` (loosest) and
``E_max = z_max/pi`` (densest), the anisotropy cannot exceed (seed eq. amax,
as printed)

.. math:: a_{max}(z) = \min\left\{2\left(1-\frac{z_{min}}{z}\right),
          2\left(\frac{z_{max}}{z}-1\right)\right\}

whose two branches cross at the critical point (seed eq. ac)

.. math:: z_c = \frac{z_{min}+z_{max}}{2}, \qquad
          a_c = a_{max}(z_c) = 2\,\frac{z_{max}-z_{min}}{z_{max}+z_{min}} .

**Two things differ from the printed seed, on purpose.**

* Eq. ac is printed as ``2 (a_max - a_min)/(a_max + a_min)``; ``z_max`` and
  ``z_min`` are meant (``a_min`` does not exist and the formula must equal
  ``a_max(z_c)``).  The intended formula is implemented.
* Bounding E pointwise, ``z_min/pi <= E(theta) <= z_max/pi`` for every
  ``theta``, gives ``a <= min(1 - z_min/z, z_max/z - 1)``: *half* of eq.
  amax as printed.  The seed's worked numbers (``z_min = 3``, ``z_max = 4``
  giving ``z_c = 3.5`` and ``a_c = 2/7``) need the printed factor 2, so the
  library uses the printed form by default (``form="seed"``) and offers the
  pointwise bound as ``form="pointwise"`` (then ``a_c = (z_max -
  z_min)/(z_max + z_min)``; ``z_c`` is the same).  Both are derived in
  :func:`granfabric.symbolic.accessible_states_envelope`.

All functions broadcast over numpy arrays.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from numpy.typing import ArrayLike

from .errors import InsufficientDataError, OptionError, check_choice

__all__ = [
    "INSIDE",
    "LIMIT",
    "OUTSIDE",
    "AccessibleStatesFit",
    "a_max",
    "classify_states",
    "critical_point",
    "fit_accessible_states",
]

#: Labels returned by :func:`classify_states`.
INSIDE, LIMIT, OUTSIDE = "inside", "limit", "outside"

_FORMS = {"seed": 2.0, "pointwise": 1.0}


def _factor(form: str) -> float:
    try:
        return _FORMS[form]
    except (KeyError, TypeError):
        raise OptionError(
            f"form must be 'seed' (eq. amax as printed) or 'pointwise', got {form!r}",
            option="form",
            value=form,
            choices=_FORMS,
        ) from None


def _check_bounds(z_min: ArrayLike, z_max: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    zmin = np.asarray(z_min, dtype=float)
    zmax = np.asarray(z_max, dtype=float)
    if not (np.all(np.isfinite(zmin)) and np.all(np.isfinite(zmax))):
        raise OptionError(f"z_min and z_max must be finite, got z_min={z_min!r}, z_max={z_max!r}", option="z_min")
    if np.any(zmin <= 0):
        raise OptionError(f"z_min must be positive, got {z_min!r}", option="z_min", value=z_min)
    if np.any(zmax <= zmin):
        raise OptionError(f"need z_min < z_max, got z_min={z_min!r}, z_max={z_max!r}", option="z_max", value=z_max)
    return zmin, zmax


def a_max(z: ArrayLike, z_min: ArrayLike, z_max: ArrayLike, *, form: str = "seed") -> float | np.ndarray:
    r"""Largest accessible fabric anisotropy at coordination ``z`` (seed eq. amax).

    .. math:: a_{max}(z) = k\,\min\left\{1-\frac{z_{min}}{z},\ \frac{z_{max}}{z}-1\right\},
              \qquad k = 2 \text{ (form="seed")},\ k = 1 \text{ (form="pointwise")}

    ``form="seed"`` is eq. amax as printed; ``form="pointwise"`` is the bound
    that follows from ``z_min/pi <= E(theta) <= z_max/pi`` on the state
    function of seed eq. E (half the printed form).  The seed's worked
    numbers (``z_c = 3.5``, ``a_c = 2/7`` for ``z_min = 3, z_max = 4``) need
    the printed factor 2, hence the default.

    Parameters
    ----------
    z : array_like
        Coordination numbers (positive).
    z_min, z_max : float or array_like
        Loosest and densest isotropic coordination numbers, ``0 < z_min < z_max``.
    form : {"seed", "pointwise"}

    Returns
    -------
    ndarray or float
        ``a_max(z)``, same shape as the broadcast inputs (a float for scalar
        inputs).  Zero at ``z_min`` and ``z_max``, largest (``a_c``) at
        ``z_c``, negative outside ``[z_min, z_max]`` (no accessible state).

    Raises
    ------
    OptionError
        For an unknown ``form``, bounds that are not finite with ``0 < z_min
        < z_max``, or a ``z`` that is not finite and positive.
    """
    k = _factor(form)
    zmin, zmax = _check_bounds(z_min, z_max)
    zz = np.asarray(z, dtype=float)
    if zz.size and not (np.all(np.isfinite(zz)) and np.all(zz > 0)):
        raise OptionError("z must be finite and positive", option="z")
    out = k * np.minimum(1.0 - zmin / zz, zmax / zz - 1.0)
    return float(out) if out.ndim == 0 else out


def critical_point(
    z_min: ArrayLike, z_max: ArrayLike, *, form: str = "seed"
) -> tuple[float, float] | tuple[np.ndarray, np.ndarray]:
    r"""Critical state of the accessible-states model (seed eq. ac).

    .. math:: z_c = \frac{z_{min}+z_{max}}{2}, \qquad
              a_c = a_{max}(z_c) = 2\,\frac{z_{max}-z_{min}}{z_{max}+z_{min}}

    The seed prints ``a_c = 2 (a_max - a_min)/(a_max + a_min)``; ``z_max``
    and ``z_min`` are meant there and are used here.  With
    ``form="pointwise"`` the factor 2 becomes 1 (see :func:`a_max`).

    Parameters
    ----------
    z_min, z_max : float or array_like
        Loosest and densest isotropic coordination numbers, ``0 < z_min < z_max``.
    form : {"seed", "pointwise"}
        Printed form of seed eq. amax or the pointwise bound (see :func:`a_max`).

    Returns
    -------
    z_c, a_c : float or ndarray
        Critical coordination number and anisotropy; floats for scalar
        input: ``critical_point(3, 4) == (3.5, 2/7)``.

    Raises
    ------
    OptionError
        For an unknown ``form`` or bounds that are not finite with ``0 <
        z_min < z_max``.
    """
    k = _factor(form)
    zmin, zmax = _check_bounds(z_min, z_max)
    zc = 0.5 * (zmin + zmax)
    ac = k * (zmax - zmin) / (zmax + zmin)
    if zc.ndim == 0:
        return float(zc), float(ac)
    return zc, ac


def classify_states(
    z: ArrayLike, a: ArrayLike, z_min: float, z_max: float, *, tol: float = 0.01, form: str = "seed"
) -> str | np.ndarray:
    r"""Classify measured points ``(z, a)`` against the domain of accessible states.

    A point is

    * ``"limit"`` when :math:`|\,|a| - a_{max}(z)| \le` ``tol`` with
      ``z_min - tol <= z <= z_max + tol`` (on the boundary, seed section 5:
      the dense packing "reaches and then follows closely the limit states");
    * ``"inside"`` when :math:`|a| < a_{max}(z) - \mathrm{tol}`;
    * ``"outside"`` otherwise (above the envelope, or ``z`` outside
      ``[z_min, z_max]`` by more than ``tol``).

    ``|a|`` is used because ``a`` is a magnitude in the model; a signed
    anisotropy (a subnetwork perpendicular to the stress) is judged by its
    size.

    Parameters
    ----------
    z, a : array_like
        Coordination numbers and fabric anisotropies (broadcast together).
    z_min, z_max : float
        Bounds of the model, ``0 < z_min < z_max``.
    tol : float
        Absolute tolerance on ``a`` (and on ``z`` at the ends of the domain).
    form : {"seed", "pointwise"}
        Printed form of seed eq. amax or the pointwise bound (see :func:`a_max`).

    Returns
    -------
    ndarray of str
        ``"inside"``, ``"limit"`` or ``"outside"`` for each point (a plain
        str for scalar input).  Compare with :data:`INSIDE`, :data:`LIMIT`,
        :data:`OUTSIDE`.

    Raises
    ------
    OptionError
        For a negative ``tol``, non-finite points, a non-positive ``z``, or
        bad bounds or ``form`` (as :func:`a_max`).
    """
    if not tol >= 0:
        raise OptionError(f"tol must be non-negative, got {tol!r}", option="tol", value=tol)
    zz, aa = np.broadcast_arrays(np.asarray(z, dtype=float), np.abs(np.asarray(a, dtype=float)))
    if zz.size and not (np.all(np.isfinite(zz)) and np.all(np.isfinite(aa))):
        raise OptionError("z and a must be finite", option="z")
    if zz.size and np.any(zz <= 0):
        raise OptionError("z must be positive", option="z")
    am = np.asarray(a_max(zz, z_min, z_max, form=form), dtype=float) if zz.size else np.zeros(zz.shape)
    zmin, zmax = float(z_min), float(z_max)
    in_range = (zz >= zmin - tol) & (zz <= zmax + tol)
    on = in_range & (np.abs(aa - am) <= tol)
    inside = ~on & (aa < am - tol)
    out = np.where(on, LIMIT, np.where(inside, INSIDE, OUTSIDE))
    return str(out) if out.ndim == 0 else out


@dataclasses.dataclass(frozen=True)
class AccessibleStatesFit:
    """Result of :func:`fit_accessible_states`.

    Attributes
    ----------
    z_min, z_max : float
        Fitted (or fixed) bounds.
    z_c, a_c : float
        Critical point of the fitted model (seed eq. ac).
    fitted : tuple of str
        Which of ``"z_min"``, ``"z_max"`` were fitted.
    method : str
        ``"least_squares"`` or ``"envelope"``.
    form : str
        ``"seed"`` or ``"pointwise"`` (see :func:`a_max`).
    rms : float
        RMS of ``a - a_max(z)`` over the points used.
    n_points : int
        Points used in the fit.
    """

    z_min: float
    z_max: float
    z_c: float
    a_c: float
    fitted: tuple[str, ...]
    method: str
    form: str
    rms: float
    n_points: int


def fit_accessible_states(
    z: ArrayLike,
    a: ArrayLike,
    *,
    z_min: float | None = None,
    z_max: float | None = None,
    method: str = "least_squares",
    form: str = "seed",
    mask: ArrayLike | None = None,
) -> AccessibleStatesFit:
    r"""Fit ``z_max`` (``z_min`` fixed, as in the seed) or both bounds to a trajectory.

    The seed (section 5) fits eq. amax to the trajectory ``(z(t), a(t))`` of
    a dense packing, which "reaches and then follows closely the limit
    states", "with only one fitting parameter z_max".

    ``method="least_squares"`` minimises :math:`\sum_i (|a_i| - a_{max}(z_i))^2`
    over the free bound(s): pass the part of a trajectory that lies on the
    limit (``mask``).  ``method="envelope"`` returns the tightest domain
    containing every point: since :math:`|a| \le k(z_{max}/z - 1)` iff
    :math:`z_{max} \ge z(1 + |a|/k)` and :math:`|a| \le k(1 - z_{min}/z)` iff
    :math:`z_{min} \le z(1 - |a|/k)` (``k = 2`` for ``form="seed"``, 1 for
    ``"pointwise"``),

    .. math:: z_{max} = \max_i z_i(1 + |a_i|/k), \qquad z_{min} = \min_i z_i(1 - |a_i|/k).

    Parameters
    ----------
    z, a : array_like, shape (T,)
        The trajectory.
    z_min : float, optional
        Fixed lower bound; when omitted it is fitted too.
    z_max : float, optional
        Fixed upper bound (then only ``z_min`` is fitted).
    method : {"least_squares", "envelope"}
        Least squares on the points, or the tightest enclosing domain.
    form : {"seed", "pointwise"}
        Printed form of seed eq. amax or the pointwise bound (see :func:`a_max`).
    mask : array_like of bool, shape (T,), optional
        Points to use (e.g. the part of the trajectory on the limit).

    Returns
    -------
    AccessibleStatesFit
        The bounds, the critical point and the fit's residual.

    Raises
    ------
    InsufficientDataError
        Fewer points than free parameters, or a fit that does not yield
        ``0 < z_min < z_max``.
    OptionError
        For an unknown ``method`` or ``form``, ``z`` and ``a`` (or ``mask``)
        of different lengths, non-finite points or a non-positive ``z``, or
        both bounds fixed.
    """
    k = _factor(form)
    check_choice("method", method, ("least_squares", "envelope"))
    zz = np.asarray(z, dtype=float).ravel()
    aa = np.abs(np.asarray(a, dtype=float).ravel())
    if zz.shape != aa.shape:
        raise OptionError(f"z and a must have the same length, got {zz.shape} and {aa.shape}", option="a")
    if mask is not None:
        m = np.asarray(mask, dtype=bool).ravel()
        if m.shape != zz.shape:
            raise OptionError(f"mask must have shape {zz.shape}, got {m.shape}", option="mask")
        zz, aa = zz[m], aa[m]
    if zz.size and not (np.all(np.isfinite(zz)) and np.all(np.isfinite(aa)) and np.all(zz > 0)):
        raise OptionError("z must be finite and positive and a finite", option="z")
    free = tuple(name for name, v in (("z_min", z_min), ("z_max", z_max)) if v is None)
    if not free:
        raise OptionError("nothing to fit: give at most one of z_min and z_max", option="z_min")
    if zz.size < len(free):
        raise InsufficientDataError(f"fitting {' and '.join(free)} needs at least {len(free)} point(s), got {zz.size}")

    if method == "envelope":
        lo = float(np.min(zz * (1 - aa / k))) if z_min is None else float(z_min)
        hi = float(np.max(zz * (1 + aa / k))) if z_max is None else float(z_max)
    else:
        from scipy.optimize import least_squares

        lo0 = float(np.min(zz * (1 - aa / k))) if z_min is None else float(z_min)
        hi0 = float(np.max(zz * (1 + aa / k))) if z_max is None else float(z_max)

        def unpack(x: np.ndarray | list[float]) -> tuple[float, float]:
            it = iter(x)
            return (next(it) if z_min is None else float(z_min)), (next(it) if z_max is None else float(z_max))

        def resid(x: np.ndarray) -> np.ndarray:
            lo_, hi_ = unpack(x)
            return k * np.minimum(1.0 - lo_ / zz, hi_ / zz - 1.0) - aa

        x0 = [v for v, name in ((lo0, "z_min"), (hi0, "z_max")) if name in free]
        res = least_squares(resid, x0, method="lm" if zz.size > len(x0) else "trf")
        lo, hi = (float(v) for v in unpack(res.x))
    if not (0 < lo < hi):
        raise InsufficientDataError(
            f"fit of the accessible states gave z_min = {lo:g}, z_max = {hi:g}; need 0 < z_min < z_max "
            "(is the trajectory on the limit states?)"
        )
    zc, ac = critical_point(lo, hi, form=form)  # floats for float bounds
    r = k * np.minimum(1.0 - lo / zz, hi / zz - 1.0) - aa
    return AccessibleStatesFit(
        lo, hi, float(zc), float(ac), free, method, form, float(np.sqrt(np.mean(r**2))), int(zz.size)
    )
