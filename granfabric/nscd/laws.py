"""Contact laws of the contact-dynamics solver: velocity Signorini and Coulomb friction.

The law of one contact is posed on its relative velocity ``U`` and impulse
``P`` (see :mod:`granfabric.nscd.solver`).  This module supplies the
per-contact data that enter it: the offset ``g~/h`` added to the normal
velocity (which Signorini law) and the friction coefficient of each
contact.  The exact local solve of the law for one contact is part of the
Gauss–Seidel kernels (:func:`granfabric.nscd._kernels.gauss_seidel`).
"""

from __future__ import annotations

import numpy as np

__all__ = ["SIGNORINI_LAWS", "contact_friction", "signorini_offset"]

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
