"""One call for the whole stress-force-fabric analysis of a contact set."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

from .contacts import ContactSet
from .errors import InsufficientDataError
from .fabric import Anisotropies, anisotropies
from .laws import predicted_q_over_p
from .stress import StressInvariants, StressSplit, invariants, stress_split

__all__ = ["Analysis", "analyze"]


@dataclasses.dataclass(frozen=True)
class Analysis:
    """Measured q/p beside the q/p predicted from the anisotropies.

    Attributes
    ----------
    split : StressSplit
        Love-Weber stress and its parts.
    invariants : StressInvariants
        Of the total (symmetric) stress.
    anisotropies : Anisotropies
        Along the major principal stress direction.
    q_over_p : float
        Measured.
    q_over_p_predicted : float
        First-order law: 2D ``(a + a_n + a_t)/2`` with the components along
        the principal stress direction (seed eqs. qa/qcp); 3D
        ``2/5 (a + a_n + a_t)`` (eq. qcp3D).
    q_over_p_exact : float
        The exact harmonic forms (2D vector form; 3D coaxial form).
    q_over_p_axisymmetric : float
        3D: ``(s1 - (s2 + s3)/2) / 3p``, the deviator the harmonic laws
        describe (see :class:`granfabric.stress.StressInvariants`); 2D:
        ``q_over_p``.
    """

    split: StressSplit
    invariants: StressInvariants
    anisotropies: Anisotropies
    q_over_p: float
    q_over_p_predicted: float
    q_over_p_exact: float
    q_over_p_axisymmetric: float

    def to_dict(self) -> dict[str, Any]:
        """Flat dict with stable keys (the CLI's JSON output).

        ``phi_deg`` and ``mu`` are None when a principal stress is tensile
        (``|sin phi| > 1``: no Coulomb angle exists); ``q_t_over_q`` is None
        when ``q = 0``.

        Returns
        -------
        dict
            Numbers (or None) by name: ``p``, ``q``, the three q/p, the
            anisotropies and their directions, ``sin_phi``, ``phi_deg``,
            ``mu``, and in 3D ``deviator_triaxial`` and ``b``.
        """
        an, inv = self.anisotropies, self.invariants
        out = {
            "dim": an.dim,
            "n_contacts": an.n_contacts,
            "p": inv.p,
            "q": inv.q,
            "q_over_p": self.q_over_p,
            "q_over_p_predicted": self.q_over_p_predicted,
            "q_over_p_exact": self.q_over_p_exact,
            "q_over_p_axisymmetric": self.q_over_p_axisymmetric,
            "a": an.a,
            "a_n": an.a_n,
            "a_t": an.a_t,
            "a_l": an.a_l,
            "theta_sigma": inv.theta_sigma,
            "theta_b": an.theta_b,
            "theta_n": an.theta_n,
            "theta_t": an.theta_t,
            "theta_l": an.theta_l,
            "q_t_over_q": self.split.q_t / self.split.q if self.split.q != 0 else None,
            "sin_phi": inv.sin_phi,
            "phi_deg": None,
            "mu": None,
            "anisotropy_method": an.method,
        }
        if -1 <= inv.sin_phi <= 1:  # else no Coulomb angle (tensile principal stress): None, not NaN
            out["phi_deg"] = math.degrees(inv.phi)
            out["mu"] = inv.mu
        if an.dim == 3:
            out["deviator_triaxial"] = inv.deviator_triaxial
            out["b"] = inv.b if inv.principal_values[0] > inv.principal_values[2] else None
        return out


def analyze(contacts: ContactSet, *, method: str = "exact", volume: float | None = None) -> Analysis:
    """Stress, its split, invariants, anisotropies and the laws, in one call.

    Parameters
    ----------
    contacts : ContactSet
        Needs full force vectors and a control volume.
    method : {"exact", "linear"}
        Inversion of the anisotropy moments (see :func:`granfabric.fabric.anisotropies`).
    volume : float, optional
        Overrides ``contacts.volume``.

    Returns
    -------
    Analysis
        Measured and predicted q/p with the stress and anisotropies they
        come from.

    Raises
    ------
    InsufficientDataError
        Empty set, non-positive mean stress, zero deviator.
    MissingFieldError
        No force vectors or no volume.
    """
    if len(contacts) == 0:
        raise InsufficientDataError("analysis undefined: the contact set is empty")
    split = stress_split(contacts, volume=volume)
    inv = invariants(split.symmetric)
    m = inv.principal_directions[:, 0]
    an = anisotropies(contacts, method=method, direction=m)
    return Analysis(
        split=split,
        invariants=inv,
        anisotropies=an,
        q_over_p=inv.q_over_p,
        q_over_p_predicted=predicted_q_over_p(an, law="first-order"),
        q_over_p_exact=predicted_q_over_p(an, law="exact"),
        q_over_p_axisymmetric=inv.q_over_p_axisymmetric,
    )
