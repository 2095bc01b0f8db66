r"""Contact laws of the contact-dynamics solver: velocity Signorini, Coulomb friction, adhesion.

The law of one contact is posed on its relative velocity ``U`` and impulse
``P`` (see :mod:`granfabric.nscd.solver`).  This module supplies the
per-contact data that enter it: the offset ``g~/h`` added to the normal
velocity (which Signorini law) and the friction coefficient of each
contact, and the cohesion impulse ``P_c = h f_c`` of each contact under
the cohesive law (:func:`cohesion_impulse`).  The exact local solve of the
law for one contact is part of the Gauss–Seidel kernels
(:func:`granfabric.nscd._kernels.gauss_seidel`, one kernel for the plain
and the cohesive law).

The cohesive law (LMGC90's IQS_WET_DS_CLB)
------------------------------------------
A contact whose gap ``g_m`` (in the configuration ``q_m`` where the
contact problem is posed) is at most the cohesion range ``g_c >= 0``
(``g_c = 0``: touching or overlapping contacts only) carries an adhesion
force ``f_c >= 0`` (units of force; per unit thickness in 2D).  With the
cohesion impulse ``P_c = h f_c`` the law is Signorini–Coulomb in the
shifted normal impulse ``P_N + P_c``:

.. math::

    U_N + \tilde g/h \ge 0,\quad P_N + P_c \ge 0,\quad
    (U_N + \tilde g/h)(P_N + P_c) = 0;\qquad
    |P_T| \le \mu (P_N + P_c),

with Coulomb's sliding rule on the boundary of the shifted cone.  So a
closed cohesive contact sustains a tensile force down to ``f_n = -f_c``;
a cohesive contact that opens (within the range) is pulled by exactly
``-f_c``; friction acts on the shifted normal force ``f_n + f_c``, which
makes the contact's sliding threshold ``|f_t| = mu (f_n + f_c)`` (a
Mohr–Coulomb contact with cohesion ``mu f_c``).  Contacts beyond the range
follow the plain law (``P_c = 0``).  The law is reversible: a contact that
separates beyond the range and comes back is cohesive again (no broken
state is kept).  ``ContactDynamics(cohesion_breakable=True)`` is LMGC90's
xQS_WET_DS_CLB instead: the contacts within the range when the cohesion is
switched on are bonded, a bond breaks for good when its contact leaves
the range, and no new bond forms.
"""

from __future__ import annotations

import numpy as np

from ..errors import NSCDError

__all__ = [
    "COHESION_RULES",
    "SIGNORINI_LAWS",
    "cohesion_impulse",
    "contact_cohesion",
    "contact_friction",
    "signorini_offset",
]

#: The rules for the particle-particle adhesion force: ``"constant"``
#: (``f_c`` itself) and ``"scaled"`` (``f_c = c (4 R*)^(d-1)``, see
#: :func:`contact_cohesion`).
COHESION_RULES = ("constant", "scaled")

#: The Signorini laws: ``"IQS"`` (LMGC90's IQS_CLB, ``g~ = max(g, 0)``) and
#: ``"gap"`` (GAP_SGR_CLB, ``g~ = g``).
SIGNORINI_LAWS = ("IQS", "gap")


def signorini_offset(gap: np.ndarray, h: float, law: str) -> np.ndarray:
    """Offset ``g~/h`` on the normal relative velocity (LMGC90's ``covfreen``).

    Parameters
    ----------
    gap : ndarray, shape (N,)
        Gaps ``g_m`` of the candidate contacts in the intermediate
        configuration (negative: overlap).
    h : float
        Time step.
    law : {"IQS", "gap"}
        ``"IQS"``: ``g~ = max(g_m, 0)``, an open contact may close by its
        gap within the step and an overlap is never pushed apart;
        ``"gap"``: ``g~ = g_m``, an overlap also recedes at ``-g_m/h``.

    Returns
    -------
    ndarray, shape (N,)
    """
    return (np.maximum(gap, 0.0) if law == "IQS" else gap) / h


def contact_friction(c2: np.ndarray, mu: float, wall_mu: np.ndarray) -> np.ndarray:
    """Coulomb coefficient of each contact: ``mu`` between particles, the wall's own against a wall.

    Parameters
    ----------
    c2 : ndarray of int, shape (N,)
        Body 2 of each contact: a particle index, or ``-w - 1`` for wall ``w``.
    mu : float
        Particle-particle friction coefficient.
    wall_mu : ndarray, shape (max(W, 1),)
        Friction coefficient of each wall.

    Returns
    -------
    ndarray, shape (N,)
    """
    isw = c2 < 0
    return np.where(isw, wall_mu[np.where(isw, -c2 - 1, 0)], mu)


def contact_cohesion(
    c2: np.ndarray, r1: np.ndarray, r2: np.ndarray, dim: int, cohesion: float, rule: str, wall_cohesion: float
) -> np.ndarray:
    """Adhesion force ``f_c`` of each contact (units of force; per unit thickness in 2D).

    Between particles: ``rule="constant"``: ``f_c = cohesion``;
    ``rule="scaled"``: ``f_c = cohesion * (4 R*)^(d-1)`` with the reduced
    radius ``R* = R_1 R_2 / (R_1 + R_2)`` (``4 R*`` is the harmonic mean of
    the two diameters, the diameter itself for equal particles), so that
    ``cohesion`` is a tensile strength (force per unit length in 2D, per
    unit area in 3D) acting over a bond cross-section ``~ (4 R*)^(d-1)``, as
    for a solid (cemented) bridge.  That is the rule that leaves the
    cohesion number ``eta = f_c / (p <d>^(d-1))`` independent of the
    particle size; capillary and van der Waals forces scale instead as
    ``R*^(d-2)`` (``2 pi gamma R* cos theta`` for a capillary bridge between
    spheres, Derjaguin's ``4 pi gamma R*``), which ``"constant"`` describes
    for a narrow size distribution.  Against a wall: ``f_c = wall_cohesion``.

    Parameters
    ----------
    c2 : ndarray of int, shape (N,)
        Body 2 of each contact (``-w - 1`` for wall ``w``).
    r1, r2 : ndarray, shape (N,)
        Radii of bodies 1 and 2 (0 for a wall).
    dim : int
        2 or 3.
    cohesion : float
        ``f_c`` (``"constant"``) or the strength ``c`` (``"scaled"``), >= 0.
    rule : {"constant", "scaled"}
    wall_cohesion : float
        ``f_c`` of particle-wall contacts, >= 0.

    Returns
    -------
    ndarray, shape (N,)
    """
    if rule == "constant":
        fc = np.full(c2.shape, float(cohesion))
    else:
        rs = np.divide(r1 * r2, r1 + r2, out=np.zeros_like(r1), where=(r1 + r2) > 0)
        fc = float(cohesion) * (4.0 * rs) ** (dim - 1)
    return np.where(c2 < 0, float(wall_cohesion), fc)


def cohesion_impulse(gap: np.ndarray, fc: np.ndarray, h: float, cohesion_range: float) -> np.ndarray:
    """Cohesion impulse ``P_c = h f_c`` of the contacts within the cohesion range, 0 beyond.

    Parameters
    ----------
    gap : ndarray, shape (N,)
        Gaps ``g_m`` at the intermediate configuration (negative: overlap).
    fc : ndarray, shape (N,)
        Adhesion forces (:func:`contact_cohesion`).
    h : float
        Time step.
    cohesion_range : float
        ``g_c >= 0``: a contact is cohesive when ``g_m <= g_c``.

    Returns
    -------
    ndarray, shape (N,)

    Raises
    ------
    NSCDError
        If an adhesion force is negative or not finite.
    """
    if fc.size and not (np.isfinite(fc).all() and (fc >= 0).all()):
        raise NSCDError("cohesion: adhesion forces must be finite and >= 0")
    return np.where(gap <= cohesion_range, h * fc, 0.0)
