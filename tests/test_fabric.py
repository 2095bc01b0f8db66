"""Fabric and force anisotropies: exact quadrature sets, linear identity, Fourier fit."""

import math

import numpy as np
import pytest

from granfabric import ContactSet, InsufficientDataError, MissingFieldError
from granfabric.analysis import analyze
from granfabric.fabric import anisotropies, fabric_tensor, force_tensors, fourier_fit
from granfabric.laws import qp_exact_2d, qp_exact_coaxial_2d, qp_exact_coaxial_3d, qp_half_sum, qp_two_fifths
from granfabric.testing import harmonic_contacts_2d, harmonic_contacts_3d

CASES_2D = [
    (0.3, 0.4, 0.1, 0.3, 0.3, 0.3),
    (0.25, 0.5, 0.2, 1.0, 0.8, 1.3),  # non-coaxial
    (0.0, 0.3, 0.05, 2.0, 2.0, 2.0),
    (0.4, -0.2, 0.1, 0.5, 0.5, 0.5),
]


@pytest.mark.parametrize("a, an, at, tb, tn, tt", CASES_2D)
def test_quadrature_2d_exact_to_round_off(a, an, at, tb, tn, tt):
    cs = harmonic_contacts_2d(a, an, at, theta_b=tb, theta_n=tn, theta_t=tt, n=3000)
    A = anisotropies(cs)
    assert A.a == pytest.approx(a, abs=1e-12)
    if a > 0:
        assert A.theta_b == pytest.approx(tb, abs=1e-10)
    # a negative a_n is the same harmonic as |a_n| at theta + pi/2
    assert A.a_n == pytest.approx(abs(an), abs=1e-12)
    dn = np.mod(A.theta_n - tn - (0 if an > 0 else math.pi / 2), math.pi)
    assert min(dn, math.pi - dn) == pytest.approx(0, abs=1e-10)
    assert A.a_t == pytest.approx(at, abs=1e-12)
    assert A.theta_t == pytest.approx(tt, abs=1e-10)
    res = analyze(cs)
    Avec = lambda x, t: x * np.array([np.cos(2 * t), np.sin(2 * t)])  # noqa: E731
    expected = qp_exact_2d(Avec(a, tb), Avec(an, tn), Avec(at, tt))
    assert res.q_over_p == pytest.approx(expected, abs=1e-12)
    assert res.q_over_p_exact == pytest.approx(res.q_over_p, abs=1e-12)


def test_coaxial_2d_exact_law_and_first_order():
    cs = harmonic_contacts_2d(0.3, 0.4, 0.1, theta_b=0.7, n=2000)
    res = analyze(cs)
    assert res.q_over_p == pytest.approx(qp_exact_coaxial_2d(0.3, 0.4, 0.1), abs=1e-13)
    assert res.q_over_p_predicted == pytest.approx(qp_half_sum(0.3, 0.4, 0.1), abs=1e-12)
    # the half-sum law errs by O(a a_n)
    assert abs(res.q_over_p_predicted - res.q_over_p) > 0.01


@pytest.mark.parametrize("a, an, at", [(0.3, 0.4, 0.1), (0.0, 0.2, 0.3), (-0.2, 0.3, 0.15), (0.5, 0.1, 0.2)])
@pytest.mark.parametrize("axis", [(0, 0, 1), (1.0, 2.0, 0.5)])
def test_quadrature_3d_exact_to_round_off(a, an, at, axis):
    cs = harmonic_contacts_3d(a, an, at, axis=axis)
    res = analyze(cs)
    A = res.anisotropies
    assert (A.a, A.a_n, A.a_t) == pytest.approx((a, an, at), abs=1e-12)
    u = np.asarray(axis, float) / np.linalg.norm(axis)
    assert abs(A.direction @ u) == pytest.approx(1, abs=1e-12)
    assert res.q_over_p == pytest.approx(qp_exact_coaxial_3d(a, an, at), abs=1e-12)
    assert res.q_over_p_predicted == pytest.approx(qp_two_fifths(a, an, at), abs=1e-12)
    # a = 5/2 (F1 - F3) for the axisymmetric fabric
    w = np.linalg.eigvalsh(fabric_tensor(cs))
    assert 2.5 * (w[-1] - w[0]) == pytest.approx(abs(a), abs=1e-12)


@pytest.mark.parametrize("dim", [2, 3])
def test_linear_method_makes_the_first_order_law_an_identity(dim):
    """With constant branch length, sigma ~ chi_n + chi_t, so q/p = 1/2 (or 2/5) of the linear sum."""
    rng = np.random.default_rng(7)
    if dim == 2:
        cs = harmonic_contacts_2d(0.35, 0.45, 0.15, theta_b=0.4, theta_n=0.6, theta_t=0.2, n=5000, rng=rng)
    else:
        cs = harmonic_contacts_3d(0.3, 0.4, 0.1, n=20000, rng=rng)
    res = analyze(cs, method="linear")
    A = res.anisotropies
    if dim == 2:
        Asum = A.tensor_a + A.tensor_a_n + A.tensor_a_t
        assert res.q_over_p == pytest.approx(0.5 * np.hypot(*Asum), rel=1e-12)
        assert res.q_over_p == pytest.approx(res.q_over_p_predicted, rel=1e-12)
    else:
        # 3D: the projection along m is exact; q/p = 2/5 sum requires axisymmetry, so only approximate here
        assert res.q_over_p == pytest.approx(res.q_over_p_predicted, rel=0.05)


def test_sampled_sets_give_parameters_within_sampling_error():
    rng = np.random.default_rng(11)
    n = 40000
    for _ in range(3):
        cs = harmonic_contacts_2d(0.3, 0.4, 0.1, theta_b=0.5, n=n, rng=rng)
        A = anisotropies(cs)
        # standard errors ~ sqrt(2/n) for a, larger for the force terms (scatter 0.5)
        assert abs(A.a - 0.3) < 5 * math.sqrt(2 / n)
        assert abs(A.a_n - 0.4) < 5 * 1.2 * math.sqrt(2 / n)
        assert abs(A.a_t - 0.1) < 5 * 0.6 * math.sqrt(2 / n)
    cs = harmonic_contacts_3d(0.3, 0.4, 0.1, n=n, rng=rng)
    A = anisotropies(cs)
    assert (A.a, A.a_n, A.a_t) == pytest.approx((0.3, 0.4, 0.1), abs=0.03)


def test_fourier_fit_recovers_harmonic_parameters():
    cs = harmonic_contacts_2d(0.3, 0.4, 0.1, theta_b=1.0, theta_n=0.8, theta_t=1.3, n=20000)
    fit = fourier_fit(cs, bins=36)
    assert (fit.a, fit.a_n, fit.a_t) == pytest.approx((0.3, 0.4, 0.1), abs=2e-4)
    assert (fit.theta_b, fit.theta_n, fit.theta_t) == pytest.approx((1.0, 0.8, 1.3), abs=2e-4)
    assert fit.f0 == pytest.approx(1.0, abs=1e-3)
    assert min(fit.r2.values()) > 0.999
    th = np.linspace(0, np.pi, 7)
    np.testing.assert_allclose(fit.P(th), (1 + 0.3 * np.cos(2 * (th - 1.0))) / np.pi, atol=1e-4)
    np.testing.assert_allclose(fit.ft(th), -0.1 * np.sin(2 * (th - 1.3)), atol=1e-4)
    fit4 = fourier_fit(cs, bins=72, order=4)
    assert fit4.higher["a4"] < 1e-3 and fit4.a == pytest.approx(0.3, abs=2e-4)


def test_fourier_fit_refuses_too_few_bins():
    cs = ContactSet([0, 1], [1, 2], [[1.0, 0.0], [1.0, 0.0]], [[1.0, 0.0], [1.0, 0.0]], [[1.0, 0.0], [1.0, 0.0]])
    with pytest.raises(InsufficientDataError, match="needs at least 4 non-empty bins, got 1"):
        fourier_fit(cs)
    with pytest.raises(ValueError, match="2D"):
        fourier_fit(harmonic_contacts_3d(0.1, 0.1, 0.1))


def test_fourth_order_fabric_isotropic():
    cs = harmonic_contacts_2d(0.0, 0.0, 0.0, n=1000)
    F4 = fabric_tensor(cs, order=4)
    assert F4.shape == (2, 2, 2, 2)
    assert F4[0, 0, 0, 0] == pytest.approx(3 / 8) and F4[0, 0, 1, 1] == pytest.approx(1 / 8)
    cs3 = harmonic_contacts_3d(0.0, 0.0, 0.0)
    F4 = fabric_tensor(cs3, order=4)
    assert F4[2, 2, 2, 2] == pytest.approx(1 / 5) and F4[0, 0, 2, 2] == pytest.approx(1 / 15)
    with pytest.raises(ValueError, match="order must be 2 or 4"):
        fabric_tensor(cs, order=3)


def test_degenerate_inputs_are_loud():
    e = ContactSet.empty(2, volume=1.0)
    with pytest.raises(InsufficientDataError, match="contact set is empty"):
        anisotropies(e)
    with pytest.raises(InsufficientDataError, match="contact set is empty"):
        analyze(e)
    z = ContactSet([0], [1], [[1.0, 0.0]], [[1.0, 0.0]], [[0.0, 0.0]], volume=1.0)
    with pytest.raises(InsufficientDataError, match="sum of normal forces is 0"):
        force_tensors(z)


def test_normal_force_only_gives_a_but_not_a_t():
    cs = harmonic_contacts_2d(0.3, 0.4, 0.1, n=500)
    only = ContactSet(cs.id1, cs.id2, cs.branch, cs.normal, normal_force=cs.f_n, volume=1.0)
    A = anisotropies(only)
    assert A.a == pytest.approx(0.3) and A.a_n == pytest.approx(0.4) and A.a_t is None
    with pytest.raises(MissingFieldError, match="tangential-force anisotropy a_t"):
        A.require_a_t()


def test_branch_length_anisotropy():
    # lengths 1 + 0.2 cos 2 theta on an isotropic fabric: a_l = 0.2 (exact inversion, a = 0)
    cs = harmonic_contacts_2d(0.0, 0.0, 0.0, n=1000)
    th = np.arctan2(cs.normal[:, 1], cs.normal[:, 0])
    ell = 1 + 0.2 * np.cos(2 * th)
    cs2 = ContactSet(cs.id1, cs.id2, cs.normal * ell[:, None], cs.normal, cs.force, volume=1.0)
    A = anisotropies(cs2)
    assert A.a_l == pytest.approx(0.2, abs=1e-12)
    assert min(A.theta_l, math.pi - A.theta_l) == pytest.approx(0, abs=1e-12)  # theta in [0, pi)
