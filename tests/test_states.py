"""Accessible geometrical states (seed section 5, eqs. E, amax, ac)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from granfabric.errors import InsufficientDataError
from granfabric.states import (
    INSIDE,
    LIMIT,
    OUTSIDE,
    a_max,
    classify_states,
    critical_point,
    fit_accessible_states,
)


def test_seed_worked_numbers():
    zc, ac = critical_point(3, 4)
    assert zc == 3.5
    assert ac == pytest.approx(2 / 7, abs=1e-15)
    assert a_max(3.5, 3, 4) == pytest.approx(2 / 7, abs=1e-15)


def test_pointwise_form_is_half():
    z = np.linspace(3, 4, 11)
    np.testing.assert_allclose(a_max(z, 3, 4, form="pointwise"), 0.5 * a_max(z, 3, 4))
    assert critical_point(3, 4, form="pointwise") == pytest.approx((3.5, 1 / 7))


def test_vectorised_and_scalar():
    z = np.array([[3.0, 3.25], [3.5, 4.0]])
    out = a_max(z, 3, 4)
    assert out.shape == (2, 2)
    assert isinstance(a_max(3.2, 3, 4), float)
    np.testing.assert_allclose(out, [[0, 2 * (1 - 3 / 3.25)], [2 / 7, 0]], atol=1e-15)


def test_negative_outside_domain():
    assert a_max(2.5, 3, 4) < 0 and a_max(4.5, 3, 4) < 0


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"z_min": 4, "z_max": 3}, "z_min < z_max"),
        ({"z_min": 0, "z_max": 3}, "z_min must be positive"),
        ({"z_min": 3, "z_max": 4, "form": "half"}, "form must be 'seed'"),
    ],
)
def test_bad_bounds(kwargs, match):
    with pytest.raises(ValueError, match=match):
        a_max(3.5, **kwargs)


def test_bad_z():
    with pytest.raises(ValueError, match="z must be finite and positive"):
        a_max([3.0, 0.0], 3, 4)


@settings(max_examples=60, deadline=None)
@given(
    zmin=st.floats(1.0, 6.0),
    span=st.floats(0.05, 6.0),
    u=st.lists(st.floats(0, 1), min_size=1, max_size=20),
    form=st.sampled_from(["seed", "pointwise"]),
)
def test_property_zero_at_ends_and_bounded_by_ac(zmin, span, u, form):
    zmax = zmin + span
    assert a_max(zmin, zmin, zmax, form=form) == pytest.approx(0, abs=1e-12)
    assert a_max(zmax, zmin, zmax, form=form) == pytest.approx(0, abs=1e-12)
    zc, ac = critical_point(zmin, zmax, form=form)
    z = zmin + np.asarray(u) * span
    assert np.all(a_max(z, zmin, zmax, form=form) <= ac + 1e-12)
    assert a_max(zc, zmin, zmax, form=form) == pytest.approx(ac, rel=1e-12)


def test_against_symbolic_envelope():
    from granfabric.symbolic import accessible_states_envelope

    env = accessible_states_envelope()
    free = {s.name: s for s in set().union(*(e.free_symbols for e in env.values()))}
    for zmin, zmax in [(3, 4), (2.5, 5.5), (4.2, 6.0)]:
        sub = {free["z_min"]: zmin, free["z_max"]: zmax}
        assert float(env["z_c"].subs(sub)) == pytest.approx(critical_point(zmin, zmax)[0])
        assert float(env["a_c_seed"].subs(sub)) == pytest.approx(critical_point(zmin, zmax)[1])
        assert float(env["a_c_pointwise"].subs(sub)) == pytest.approx(critical_point(zmin, zmax, form="pointwise")[1])
        for z in np.linspace(zmin * 0.9, zmax * 1.1, 13):
            s2 = dict(sub)
            s2[free["z"]] = z
            assert float(env["seed"].subs(s2)) == pytest.approx(a_max(z, zmin, zmax), abs=1e-12)
            assert float(env["pointwise"].subs(s2)) == pytest.approx(a_max(z, zmin, zmax, form="pointwise"), abs=1e-12)


def test_classify():
    z = [3.5, 3.5, 3.5, 3.2, 4.5]
    a = [0.1, 2 / 7 + 0.005, 0.4, -2 * (1 - 3 / 3.2), 0.0]
    out = classify_states(z, a, 3, 4, tol=0.01)
    assert list(out) == [INSIDE, LIMIT, OUTSIDE, LIMIT, OUTSIDE]
    assert classify_states(3.5, 0.0, 3, 4) == INSIDE
    with pytest.raises(ValueError, match="tol must be non-negative"):
        classify_states(3.5, 0.1, 3, 4, tol=-1)


def _dense_trajectory(zmin, zmax, rng, noise=0.0):
    # starts dense and isotropic-ish, climbs to the limit, then follows it down to z_c
    z = np.linspace(zmax - 0.05, 0.5 * (zmin + zmax), 60)
    a = a_max(z, zmin, zmax) + noise * rng.standard_normal(z.size)
    return z, a


def test_fit_z_max_only_least_squares():
    rng = np.random.default_rng(1)
    z, a = _dense_trajectory(3.0, 4.1, rng, noise=0.003)
    fit = fit_accessible_states(z, a, z_min=3.0)
    assert fit.fitted == ("z_max",)
    assert fit.z_max == pytest.approx(4.1, abs=0.01)
    assert fit.z_c == pytest.approx(0.5 * (3 + fit.z_max))
    assert fit.rms < 0.01


def test_fit_both_least_squares():
    z = np.concatenate([np.linspace(3.1, 3.6, 30), np.linspace(3.6, 4.3, 30)])
    a = a_max(z, 2.9, 4.4)
    fit = fit_accessible_states(z, a)
    assert fit.fitted == ("z_min", "z_max")
    assert (fit.z_min, fit.z_max) == pytest.approx((2.9, 4.4), abs=1e-6)


def test_fit_envelope_contains_every_point():
    rng = np.random.default_rng(2)
    z = rng.uniform(3.1, 3.9, 200)
    a = rng.uniform(0, 1, 200) * a_max(z, 3, 4)
    fit = fit_accessible_states(z, a, method="envelope")
    assert 3 <= fit.z_min and fit.z_max <= 4
    assert set(classify_states(z, a, fit.z_min, fit.z_max, tol=1e-9)) <= {INSIDE, LIMIT}


def test_fit_errors():
    with pytest.raises(InsufficientDataError, match="needs at least 2 point"):
        fit_accessible_states([3.5], [0.2])
    with pytest.raises(ValueError, match="nothing to fit"):
        fit_accessible_states([3.5], [0.2], z_min=3, z_max=4)
    with pytest.raises(ValueError, match="method must be"):
        fit_accessible_states([3.5], [0.2], z_min=3, method="magic")
