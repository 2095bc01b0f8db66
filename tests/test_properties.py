"""Property tests (hypothesis): invariances, linearity, relabelling."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from granfabric import ContactSet
from granfabric.analysis import analyze
from granfabric.fabric import anisotropies, fabric_tensor
from granfabric.strategies import contact_sets, rotations
from granfabric.stress import love_weber_stress

SETTINGS = settings(max_examples=40, deadline=None)


def rotated(cs: ContactSet, R: np.ndarray) -> ContactSet:
    return ContactSet(
        cs.id1, cs.id2, cs.branch @ R.T, cs.normal @ R.T, cs.force @ R.T, volume=cs.volume, normalize=True
    )


@SETTINGS
@given(data=st.data(), dim=st.sampled_from([2, 3]))
def test_rotation_covariance(data, dim):
    cs = data.draw(contact_sets(dim=dim))
    R = data.draw(rotations(dim))
    rc = rotated(cs, R)
    np.testing.assert_allclose(love_weber_stress(rc), R @ love_weber_stress(cs) @ R.T, atol=1e-9, rtol=1e-9)
    np.testing.assert_allclose(fabric_tensor(rc), R @ fabric_tensor(cs) @ R.T, atol=1e-12)
    r0, r1 = analyze(cs).to_dict(), analyze(rc).to_dict()
    for k in ("p", "q", "q_over_p", "a", "a_n", "a_t", "a_l", "q_over_p_predicted", "q_over_p_exact"):
        np.testing.assert_allclose(r1[k], r0[k], rtol=1e-7, atol=1e-9, err_msg=k)


@SETTINGS
@given(data=st.data(), dim=st.sampled_from([2, 3]))
def test_relabelling_and_swapping_change_nothing(data, dim):
    cs = data.draw(contact_sets(dim=dim))
    perm = np.array(data.draw(st.permutations(range(len(cs)))), dtype=int)
    mask = np.array(data.draw(st.lists(st.booleans(), min_size=len(cs), max_size=len(cs))))
    for other in (cs.subset(perm), cs.swapped(mask)):
        np.testing.assert_allclose(love_weber_stress(other), love_weber_stress(cs), rtol=1e-12, atol=1e-12)
        a0, a1 = anisotropies(cs), anisotropies(other)
        np.testing.assert_allclose([a1.a, a1.a_n, a1.a_t], [a0.a, a0.a_n, a0.a_t], rtol=1e-9, atol=1e-12)


@SETTINGS
@given(data=st.data(), dim=st.sampled_from([2, 3]), alpha=st.floats(-3, 3), beta=st.floats(-3, 3))
def test_stress_is_linear_in_forces(data, dim, alpha, beta):
    cs = data.draw(contact_sets(dim=dim))
    f2 = np.asarray(data.draw(contact_sets(dim=dim, n=len(cs))).force)
    mk = lambda f: ContactSet(cs.id1, cs.id2, cs.branch, cs.normal, f, volume=cs.volume)  # noqa: E731
    lhs = love_weber_stress(mk(alpha * cs.force + beta * f2))
    rhs = alpha * love_weber_stress(cs) + beta * love_weber_stress(mk(f2))
    np.testing.assert_allclose(lhs, rhs, rtol=1e-10, atol=1e-10)


@SETTINGS
@given(data=st.data(), dim=st.sampled_from([2, 3]))
def test_rotation_strategy_gives_proper_rotations(data, dim):
    R = data.draw(rotations(dim))
    np.testing.assert_allclose(R @ R.T, np.eye(dim), atol=1e-12)
    assert abs(np.linalg.det(R) - 1.0) < 1e-12
