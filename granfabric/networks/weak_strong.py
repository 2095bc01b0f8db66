r"""The weak and strong force networks at a threshold :math:`\xi` (seed section 6, eq. sigw)."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from ..moments import moment_sums, principal_directions
from .threshold import contacts_of, volume_of
from .xi import _deviator, _sym, subnetwork_anisotropies, xi_curve

__all__ = ["WeakStrong", "weak_strong"]


@dataclasses.dataclass(frozen=True)
class WeakStrong:
    r"""Weak/strong decomposition at threshold ``xi`` (see :func:`weak_strong`).

    Attributes
    ----------
    xi : float
        Threshold (1 for the seed's weak network).
    n_weak, n_strong : int
    weak_fraction : float
        ``n_weak / N`` (seed: > 0.58 in the critical state).
    weak_p_share : float
        ``p_w / p``, the weak network's share of the mean stress (seed: about 0.29).
    p_weak, p_strong : float or None
        Mean stresses of the two networks (None without a volume); ``p_w`` of
        seed eq. sigw.
    q_weak_over_p, q_strong_over_p : float
        Signed deviators in the total principal frame, over p (seed: q(1) ~ 0).
    weak_deviator_over_p : ndarray (d, d)
        ``(sym sigma_w - p_w I) / p``: the deviator left in the weak network.
    sigma_weak, sigma_strong : ndarray (d, d) or None
        Partial stresses (None without a volume); ``sigma = sigma_weak + sigma_strong``.
    weak, strong : dict
        Anisotropies of each network: ``a, a_n, a_t`` (signed along the major
        principal stress direction), ``a_abs, a_n_abs, a_t_abs`` and the own
        directions ``dir_b, dir_n, dir_t`` (and 2D angles ``theta_*``);
        ``defined`` False for an empty network (values 0).
    weak_angle_to_stress, strong_angle_to_stress : float
        Angle (radians, in [0, pi/2]) between each network's privileged
        fabric direction and the major principal stress direction.  The seed
        finds the weak contacts along the minor direction (angle ~ pi/2) and
        the strong ones along the major direction (angle ~ 0).
    direction : ndarray (d,)
        Major principal stress direction.
    mean_normal_force : float
    """

    xi: float
    n_weak: int
    n_strong: int
    weak_fraction: float
    weak_p_share: float
    p: float | None
    p_weak: float | None
    p_strong: float | None
    q_weak_over_p: float
    q_strong_over_p: float
    weak_deviator_over_p: np.ndarray
    sigma_weak: np.ndarray | None
    sigma_strong: np.ndarray | None
    weak: dict
    strong: dict
    weak_angle_to_stress: float
    strong_angle_to_stress: float
    direction: np.ndarray
    mean_normal_force: float
    mean_over: str

    def to_dict(self) -> dict:
        """Flat JSON-ready dict: ``weak_fraction, weak_p_share, p_weak, q_weak_over_p``, ..."""

        def sub(prefix, dd):
            return {
                f"{prefix}_{k}": (None if v is None else (v.tolist() if isinstance(v, np.ndarray) else v))
                for k, v in dd.items()
            }

        out = {
            "weak_xi": self.xi,
            "n_weak": self.n_weak,
            "n_strong": self.n_strong,
            "weak_fraction": self.weak_fraction,
            "weak_p_share": self.weak_p_share,
            "p_weak": self.p_weak,
            "p_strong": self.p_strong,
            "q_weak_over_p": self.q_weak_over_p,
            "q_strong_over_p": self.q_strong_over_p,
            "weak_angle_to_stress": self.weak_angle_to_stress,
            "strong_angle_to_stress": self.strong_angle_to_stress,
            "weak_mean_normal_force": self.mean_normal_force,
            "weak_mean_over": self.mean_over,
        }
        out.update(sub("weak", self.weak))
        out.update(sub("strong", self.strong))
        return out


def _angle_between_axes(u, v) -> float:
    c = abs(float(np.dot(u, v)) / (np.linalg.norm(u) * np.linalg.norm(v)))
    return float(np.arccos(min(1.0, c)))


def weak_strong(
    contacts,
    *,
    xi: float = 1.0,
    volume: float | None = None,
    method: str = "exact",
    mean_over: str = "all",
) -> WeakStrong:
    r"""Split the contacts into the weak network :math:`\mathcal S(\xi)` and the strong rest.

    .. math:: \sigma = \sigma_w + \sigma_s, \qquad
              \sigma_w = \frac1V\sum_{f_n < \xi\langle f_n\rangle}\ell\otimes f

    and, since the weak network carries (nearly) no deviator, seed eq. sigw
    :math:`\sigma \simeq p_w I + \sigma_s` with the weak pressure
    :math:`p_w = \mathrm{tr}\,\sigma_w/d`.  Reports the weak fraction, the
    weak share ``p_w/p`` of the mean stress, the deviator left in the weak
    network, and the anisotropies and privileged directions of each network.

    Parameters
    ----------
    contacts : ContactSet or Frame
    xi : float
        Threshold in units of ``<f_n>`` (default 1, the seed's split).
    volume, method, mean_over
        As in :func:`xi_curve`.

    Raises
    ------
    InsufficientDataError
        As :func:`xi_curve`.
    """
    cur = xi_curve(contacts, [float(xi)], volume=volume, method=method, mean_over=mean_over)
    c = contacts_of(contacts, "weak_strong")
    fmean = cur.mean_normal_force
    d = c.dim
    mask = c.f_n / fmean < float(xi)
    inter = moment_sums(c, groups=np.where(mask, 0, 1), n_groups=2)
    m = cur.direction
    an = subnetwork_anisotropies(inter, m, method=method)
    vals, vecs = (x[0] for x in principal_directions(inter.total()))
    p_unit = float(vals.mean())
    m1, md = vecs[:, 0], vecs[:, -1]
    qs = _deviator(inter.lf, m1, md) / p_unit
    ps = np.trace(inter.lf, axis1=-2, axis2=-1) / d / p_unit
    count = np.rint(inter.count).astype(np.int64)

    def pick(k: int) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for name in ("a", "a_n", "a_t", "a_abs", "a_n_abs", "a_t_abs", "theta_b", "theta_n", "theta_t"):
            v = getattr(an, name)
            out[name] = None if v is None else float(v[k])
        for name in ("dir_b", "dir_n", "dir_t"):
            v = getattr(an, name)
            out[name] = None if v is None else np.array(v[k])
        out["defined"] = bool(an.defined[k])
        return out

    weak, strong = pick(0), pick(1)
    sw = _sym(inter.lf[0]) / p_unit
    V = volume_of(c, volume)

    def ang(dd):
        return _angle_between_axes(dd["dir_b"], m) if dd["defined"] else 0.0

    n = len(c)
    return WeakStrong(
        xi=float(xi),
        n_weak=int(count[0]),
        n_strong=int(count[1]),
        weak_fraction=float(count[0] / n),
        weak_p_share=float(ps[0]),
        p=cur.p,
        p_weak=None if cur.p is None else float(ps[0]) * cur.p,
        p_strong=None if cur.p is None else float(ps[1]) * cur.p,
        q_weak_over_p=float(qs[0]),
        q_strong_over_p=float(qs[1]),
        weak_deviator_over_p=sw - float(ps[0]) * np.eye(d),
        sigma_weak=None if V is None else inter.lf[0] / V,
        sigma_strong=None if V is None else inter.lf[1] / V,
        weak=weak,
        strong=strong,
        weak_angle_to_stress=ang(weak),
        strong_angle_to_stress=ang(strong),
        direction=m,
        mean_normal_force=fmean,
        mean_over=mean_over,
    )
