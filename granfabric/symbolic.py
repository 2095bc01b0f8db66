r"""Symbolic derivations (sympy) of the laws used numerically elsewhere.

Nothing here is hard-coded: every relation is obtained by inserting the
harmonic forms into the stress integral (seed eq. sigint and its 3D
analogue) or by bounding the state function (seed eq. E), and the test
suite checks the numeric functions of :mod:`granfabric.laws`,
:mod:`granfabric.fabric` and :mod:`granfabric.states` against these
expressions, and these expressions against the seed's printed equations.

Symbols are named ``a``, ``a_n``, ``a_t`` (and ``theta_b``, ``theta_n``,
``theta_t``, ``theta_sigma``, ``z``, ``z_min``, ``z_max``).

Where the derivation and the seed disagree
------------------------------------------
* **Sign of a_t.**  With the seed's printed form ``<f_t> = <f> a_t sin
  2(theta - theta_t)`` and ``t = (-sin theta, cos theta)``, the derivation
  gives ``q/p = (a + a_n - a_t)/(2 + a a_n)``, i.e. a strengthening friction
  force has ``a_t < 0``.  The seed's eqs. qa/qcp write ``+ a_t``.
  granfabric uses the opposite sign of the form (DESIGN.md) so that ``+a_t``
  holds; ``tangential_sign="seed"`` reproduces the printed form.
* **Accessible states.**  Bounding ``E(theta) = z P(theta)`` pointwise by
  ``z_min/pi`` and ``z_max/pi`` gives ``a <= min(1 - z_min/z, z_max/z - 1)``,
  half of eq. amax as printed; the seed's worked numbers (``z_c = 3.5``,
  ``a_c = 2/7`` for ``z_min = 3``, ``z_max = 4``) need the printed factor 2.
  :func:`accessible_states_envelope` returns both.
"""

from __future__ import annotations

from functools import cache

import sympy as sp

__all__ = [
    "accessible_states_envelope",
    "force_moments",
    "stress_components",
    "stress_fabric_relation",
    "symbols",
]

a, a_n, a_t = sp.symbols("a a_n a_t", real=True)
theta, theta_b, theta_n, theta_t, theta_sigma = sp.symbols("theta theta_b theta_n theta_t theta_sigma", real=True)
z, z_min, z_max = sp.symbols("z z_min z_max", positive=True)
_c, _phi, _eps = sp.symbols("c phi epsilon", real=True)


def symbols() -> dict:
    """The sympy symbols used by this module, by name."""
    return {
        "a": a,
        "a_n": a_n,
        "a_t": a_t,
        "theta": theta,
        "theta_b": theta_b,
        "theta_n": theta_n,
        "theta_t": theta_t,
        "theta_sigma": theta_sigma,
        "z": z,
        "z_min": z_min,
        "z_max": z_max,
    }


def _sign(tangential_sign: str) -> int:
    if tangential_sign == "granfabric":
        return -1
    if tangential_sign == "seed":
        return 1
    raise ValueError(f"tangential_sign must be 'granfabric' or 'seed', got {tangential_sign!r}")


@cache
def stress_components(dim: int = 2, *, coaxial: bool = True, tangential_sign: str = "granfabric") -> dict:
    r"""Stress components from the harmonic forms, per unit ``n_b <l> <f>``.

    2D (seed eq. sigint with :math:`\ell\otimes f`, :math:`f = f_n n + f_t t`):

    .. math:: \sigma_{\alpha\beta} = \int_0^\pi P(\theta)\, n_\alpha
              \{\langle f_n\rangle(\theta) n_\beta + \langle f_t\rangle(\theta) t_\beta\}\, d\theta

    3D (axisymmetric about z): the same integral over the unit sphere.

    Returns
    -------
    dict
        2D: ``xx, yy, xy, yx`` (general angles unless ``coaxial``);
        3D: ``zz, xx`` (``yy = xx``).
    """
    s = _sign(tangential_sign)
    if dim == 2:
        tb, tn, tt = (0, 0, 0) if coaxial else (theta_b, theta_n, theta_t)
        P = (1 + a * sp.cos(2 * (theta - tb))) / sp.pi
        fn = 1 + a_n * sp.cos(2 * (theta - tn))
        ft = s * a_t * sp.sin(2 * (theta - tt))
        n = (sp.cos(theta), sp.sin(theta))
        t = (-sp.sin(theta), sp.cos(theta))
        out = {}
        for name, (i, j) in {"xx": (0, 0), "yy": (1, 1), "xy": (0, 1), "yx": (1, 0)}.items():
            integrand = sp.expand(sp.expand_trig(P * n[i] * (fn * n[j] + ft * t[j])))
            out[name] = sp.simplify(sp.integrate(integrand, (theta, 0, sp.pi)))
        return out
    if dim == 3:
        if not coaxial:
            raise ValueError("3D derivation is axisymmetric (coaxial) only")
        # c = cos(Theta); dOmega = dc dphi; sin^2 = 1 - c^2
        X = 3 * _c**2 - 1
        P = (1 + a * X) / (4 * sp.pi)
        fn = 1 + a_n * X
        # f_t along e_Theta = (c cos phi, c sin phi, -s): f_t = s * a_t * sin(2 Theta) = 2 s c (sign s)
        s2 = 1 - _c**2
        # zz: n_z = c, (e_Theta)_z = -s  -> n_z f_z = fn c^2 + ft c (-s) with ft = sign*a_t*2 s c
        zz_int = P * (fn * _c**2 + s * a_t * 2 * _c * (-_c) * s2)
        # xx: n_x = s cos phi, (e_Theta)_x = c cos phi -> fn s^2 cos^2 + ft s c cos^2 with ft = sign a_t 2 s c
        xx_int = P * (fn * s2 + s * a_t * 2 * _c**2 * s2) * sp.cos(_phi) ** 2
        zz = sp.integrate(sp.integrate(sp.expand(zz_int), (_c, -1, 1)), (_phi, 0, 2 * sp.pi))
        xx = sp.integrate(sp.integrate(sp.expand(xx_int), (_c, -1, 1)), (_phi, 0, 2 * sp.pi))
        return {"zz": sp.simplify(zz), "xx": sp.simplify(xx)}
    raise ValueError(f"dim must be 2 or 3, got {dim!r}")


def _first_order(expr):
    """Linearise in the anisotropies: a_k -> eps a_k, first order in eps."""
    e = expr.subs({a: _eps * a, a_n: _eps * a_n, a_t: _eps * a_t}, simultaneous=True)
    return sp.simplify(sp.series(e, _eps, 0, 2).removeO().subs(_eps, 1))


@cache
def stress_fabric_relation(
    dim: int = 2, exact: bool = True, *, angles: bool = False, tangential_sign: str = "granfabric"
):
    r"""q/p as a function of the anisotropies, derived from the stress integral.

    Parameters
    ----------
    dim : {2, 3}
        2D: ``p = (s1 + s2)/2``, ``q = (s1 - s2)/2``.  3D (axisymmetric):
        ``p = tr/3``, ``q = (s1 - s3)/3`` as in the seed.
    exact : bool
        Keep the cross terms (``True``), or linearise in the anisotropies
        (``False``: seed eqs. qcp, qcp3D, and qa with ``angles``).
    angles : bool
        2D only: general privileged directions; ``q`` is then measured along
        ``theta_sigma`` (``q = (s_xx - s_yy)/2 cos 2 theta_sigma + s_xy sin 2 theta_sigma``,
        the deviator when ``theta_sigma`` is the major principal direction).
    tangential_sign : {"granfabric", "seed"}
        Sign of the ``<f_t>`` form (see the module docstring).

    Returns
    -------
    sympy expression
        2D exact, coaxial: ``(a + a_n + a_t)/(2 + a*a_n)``;
        3D first order: ``2*(a + a_n + a_t)/5``.
    """
    if dim == 2:
        sig = stress_components(2, coaxial=not angles, tangential_sign=tangential_sign)
        sxy = (sig["xy"] + sig["yx"]) / 2
        p = (sig["xx"] + sig["yy"]) / 2
        if angles:
            q = (sig["xx"] - sig["yy"]) / 2 * sp.cos(2 * theta_sigma) + sxy * sp.sin(2 * theta_sigma)
        else:
            q = (sig["xx"] - sig["yy"]) / 2
        rel = sp.simplify(q / p)
    elif dim == 3:
        if angles:
            raise ValueError("angles=True is 2D only")
        sig = stress_components(3, tangential_sign=tangential_sign)
        p = (sig["zz"] + 2 * sig["xx"]) / 3
        q = (sig["zz"] - sig["xx"]) / 3
        rel = sp.simplify(q / p)
    else:
        raise ValueError(f"dim must be 2 or 3, got {dim!r}")
    if exact:
        return sp.factor(rel) if not angles else rel
    lin = _first_order(rel)
    return sp.factor(lin) if not angles else sp.simplify(sp.expand_trig(lin))


@cache
def force_moments(dim: int = 2) -> dict:
    r"""Moments of the harmonic forms that the moment method inverts.

    Coaxial forms along x (2D) or z (3D), granfabric's sign of ``a_t``.

    Returns
    -------
    dict of sympy expressions
        2D: ``F_dev = F_xx - F_yy``, ``chi_n_dev = chi_n,xx - chi_n,yy`` and
        ``chi_t_dev = chi_t,xx - chi_t,yy`` with
        :math:`\chi_n = \langle f_n n\otimes n\rangle/\langle f_n\rangle`,
        :math:`\chi_t = \langle \mathrm{sym}(n\otimes f_t)\rangle/\langle f_n\rangle`.
        3D: the zz components of the deviators, ``F_dev``, ``chi_n_dev``,
        ``chi_t_dev``.  Also ``mean_fn`` (per unit ``<f>``).
    """
    if dim == 2:
        P = (1 + a * sp.cos(2 * theta)) / sp.pi
        fn = 1 + a_n * sp.cos(2 * theta)
        ft = -a_t * sp.sin(2 * theta)
        n = (sp.cos(theta), sp.sin(theta))
        t = (-sp.sin(theta), sp.cos(theta))
        I = lambda e: sp.integrate(sp.expand(sp.expand_trig(P * e)), (theta, 0, sp.pi))  # noqa: E731
        mean_fn = sp.simplify(I(fn))
        F_dev = sp.simplify(I(n[0] ** 2 - n[1] ** 2))
        chi_n = sp.simplify(I(fn * (n[0] ** 2 - n[1] ** 2)) / mean_fn)
        chi_t = sp.simplify(I(ft * (n[0] * t[0] - n[1] * t[1])) / mean_fn)
        return {"mean_fn": mean_fn, "F_dev": F_dev, "chi_n_dev": chi_n, "chi_t_dev": chi_t}
    if dim == 3:
        X = 3 * _c**2 - 1
        P = (1 + a * X) / 2  # after the azimuthal integral, density in c on [-1, 1]
        fn = 1 + a_n * X
        ft = -a_t * 2 * _c * sp.sqrt(1 - _c**2)
        I = lambda e: sp.integrate(sp.expand(P * e), (_c, -1, 1))  # noqa: E731
        mean_fn = sp.simplify(I(fn))
        # n_z t_z with t = e_Theta: c * (-s); sym(n x t)_zz = -c s; deviator zz of n n: c^2 - 1/3
        F_dev = sp.simplify(I(_c**2 - sp.Rational(1, 3)))
        chi_n = sp.simplify(I(fn * (_c**2 - sp.Rational(1, 3))) / mean_fn)
        chi_t = sp.simplify(I(sp.expand(ft * (-_c * sp.sqrt(1 - _c**2)))) / mean_fn)
        return {"mean_fn": mean_fn, "F_dev": F_dev, "chi_n_dev": chi_n, "chi_t_dev": chi_t}
    raise ValueError(f"dim must be 2 or 3, got {dim!r}")


@cache
def accessible_states_envelope() -> dict:
    r"""Derive the accessible-states envelope from the state function (seed eq. E).

    With :math:`E(\theta) = \frac{z}{\pi}\{1 + a\cos 2(\theta-\theta_b)\}` and
    the limit states :math:`z_{min}/\pi \le E(\theta) \le z_{max}/\pi` for all
    ``theta``, the extremes of E give ``a <= 1 - z_min/z`` and
    ``a <= z_max/z - 1``.

    Returns
    -------
    dict
        ``pointwise``: ``Min(1 - z_min/z, z_max/z - 1)`` (this derivation);
        ``seed``: eq. amax as printed, ``Min(2(1 - z_min/z), 2(z_max/z - 1))``;
        ``z_c``: where the branches cross (the same for both);
        ``a_c_pointwise``, ``a_c_seed``: the envelope at ``z_c``
        (``a_c_seed = 2 (z_max - z_min)/(z_max + z_min)``, eq. ac with the
        seed's typo ``a_max, a_min`` read as ``z_max, z_min``).
    """
    E = z / sp.pi * (1 + a * sp.cos(2 * (theta - theta_b)))
    crit = sp.solve(sp.diff(E, theta), theta)
    # the extremes of E over theta, ordered for 0 < a < 1: z(1 - a)/pi, then z(1 + a)/pi
    values = sorted(
        {sp.simplify(E.subs(theta, th)) for th in crit},
        key=lambda e: float(e.subs({a: sp.Rational(1, 2), z: 1, theta_b: 0})),
    )
    e_min, e_max = values[0], values[-1]
    lower = sp.solve(sp.Eq(e_min, z_min / sp.pi), a)[0]  # a = 1 - z_min/z
    upper = sp.solve(sp.Eq(e_max, z_max / sp.pi), a)[0]  # a = z_max/z - 1
    pointwise = sp.Min(sp.simplify(lower), sp.simplify(upper))
    seed = sp.Min(2 * (1 - z_min / z), 2 * (z_max / z - 1))
    zc = sp.solve(sp.Eq(lower, upper), z)[0]
    return {
        "pointwise": pointwise,
        "seed": seed,
        "z_c": sp.simplify(zc),
        "a_c_pointwise": sp.simplify(lower.subs(z, zc)),
        "a_c_seed": sp.simplify(2 * lower.subs(z, zc)),
    }
