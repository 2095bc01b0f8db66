r"""Stress-force-fabric laws: q/p predicted from the anisotropies.

All functions broadcast over numpy arrays.  Conventions of
:mod:`granfabric.fabric` (``a_t > 0`` strengthens) and of
:mod:`granfabric.stress` (2D ``q = (s1 - s2)/2``; 3D ``q = (s1 - s3)/3``).

=====================  ==============================================  ==============
law                    formula                                         seed equation
=====================  ==============================================  ==============
2D, with angles        1/2 sum_k a_k cos 2(theta_sigma - theta_k)      eq. qa
2D, coaxial            (a + a_n + a_t)/2                               eq. qcp
2D, exact coaxial      (a + a_n + a_t)/(2 + a a_n)                     derived
2D, exact general      abs(A + A_n + A_t)/(2 + A.A_n)                  derived
3D, coaxial            2/5 (a + a_n + a_t)                             eq. qcp3D
3D, exact coaxial      [2/5 (a+a_n+a_t) + 8/35 a a_n + 4/35 a a_t]     derived
                       / (1 + 4/5 a a_n)
=====================  ==============================================  ==============

The exact forms follow from inserting the harmonic forms into the stress
integral (seed eq. sigint) with the branch length uncorrelated with the
forces; :mod:`granfabric.symbolic` derives them with sympy and the tests
check these numeric functions against the symbolic results.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "predicted_q_over_p",
    "qp_exact_2d",
    "qp_exact_coaxial_2d",
    "qp_exact_coaxial_3d",
    "qp_half_sum",
    "qp_two_fifths",
    "qp_with_angles",
]


def qp_with_angles(a, theta_b, a_n, theta_n, a_t, theta_t, theta_sigma):
    r"""Seed eq. qa (2D, first order, non-coaxial):

    .. math:: \frac{q}{p} \simeq \frac12\{a\cos 2(\theta_\sigma-\theta_b)
              + a_n\cos 2(\theta_\sigma-\theta_n) + a_t\cos 2(\theta_\sigma-\theta_t)\}
    """
    c = lambda x, t: x * np.cos(2 * (theta_sigma - t))  # noqa: E731
    return 0.5 * (c(a, theta_b) + c(a_n, theta_n) + c(a_t, theta_t))


def qp_half_sum(a, a_n, a_t, a_l=0.0):
    r"""Seed eq. qcp (2D, coaxial, first order): :math:`q/p \simeq (a + a_n + a_t)/2`.

    ``a_l`` adds the branch-length anisotropy (non-circular particles,
    Azema & Radjai 2010): :math:`q/p \simeq (a + a_\ell + a_n + a_t)/2`.
    """
    return 0.5 * (a + a_n + a_t + a_l)


def qp_exact_coaxial_2d(a, a_n, a_t):
    r"""Exact 2D coaxial law :math:`q/p = (a + a_n + a_t)/(2 + a a_n)`.

    Exact for the harmonic forms of seed eq. Pff with coaxial directions and
    constant branch length (derived in :func:`granfabric.symbolic.stress_fabric_relation`).
    """
    return (a + a_n + a_t) / (2 + a * a_n)


def qp_exact_2d(A, A_n, A_t):
    r"""Exact 2D law for arbitrary directions, from the harmonic 2-vectors.

    With :math:`\mathbf A_k = a_k(\cos 2\theta_k, \sin 2\theta_k)`:

    .. math:: q/p = \frac{|\mathbf A + \mathbf A_n + \mathbf A_t|}{2 + \mathbf A\cdot\mathbf A_n}

    Arrays of shape (..., 2).
    """
    A, A_n, A_t = (np.asarray(x, dtype=float) for x in (A, A_n, A_t))
    s = A + A_n + A_t
    return np.hypot(s[..., 0], s[..., 1]) / (2 + np.sum(A * A_n, axis=-1))


def qp_two_fifths(a, a_n, a_t, a_l=0.0):
    r"""Seed eq. qcp3D (3D, first order): :math:`q/p \simeq \frac25 (a + a_n + a_t)`.

    ``q = (s1 - s3)/3`` as in the seed; ``a_l`` optional as in 2D.
    """
    return 0.4 * (a + a_n + a_t + a_l)


def qp_exact_coaxial_3d(a, a_n, a_t):
    r"""Exact 3D axisymmetric law, ``q = (s1 - s3)/3``:

    .. math:: \frac{q}{p} = \frac{\frac25(a + a_n + a_t) + \frac{8}{35} a a_n + \frac{4}{35} a a_t}
              {1 + \frac45 a a_n}
    """
    return (0.4 * (a + a_n + a_t) + 8 / 35 * a * a_n + 4 / 35 * a * a_t) / (1 + 0.8 * a * a_n)


def predicted_q_over_p(anis, *, law: str = "first-order", include_branch: bool = False) -> float:
    """q/p predicted from an :class:`~granfabric.fabric.Anisotropies` result.

    Parameters
    ----------
    anis : Anisotropies
    law : {"first-order", "exact", "angles"}
        ``"first-order"``: seed eq. qcp (2D, with the signed components along
        the principal stress direction, which is eq. qa) / eq. qcp3D (3D);
        ``"exact"``: the exact forms (2D general vector form; 3D coaxial);
        ``"angles"``: eq. qa (2D only).
    include_branch : bool
        Add ``a_l`` to the first-order sums.

    Raises
    ------
    MissingFieldError
        When tangential forces are unknown (``a_t`` needed).
    """
    anis.require_a_t()
    al = anis.a_l_signed if include_branch else 0.0
    if anis.dim == 2:
        if law in ("first-order", "angles"):
            return float(qp_half_sum(anis.a_signed, anis.a_n_signed, anis.a_t_signed, al))
        if law == "exact":
            if include_branch:
                raise ValueError(
                    "the exact law assumes a constant branch length; include_branch needs law='first-order'"
                )
            return float(qp_exact_2d(anis.tensor_a, anis.tensor_a_n, anis.tensor_a_t))
    else:
        if law == "first-order":
            return float(qp_two_fifths(anis.a, anis.a_n, anis.a_t, al))
        if law == "exact":
            if include_branch:
                raise ValueError(
                    "the exact law assumes a constant branch length; include_branch needs law='first-order'"
                )
            return float(qp_exact_coaxial_3d(anis.a, anis.a_n, anis.a_t))
        if law == "angles":
            raise ValueError("law='angles' (seed eq. qa) is 2D only")
    raise ValueError(f"law must be 'first-order', 'exact' or 'angles', got {law!r}")
