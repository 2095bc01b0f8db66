"""The moment engine: grouped and weighted sums, both frames, both code paths, and the inversion."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from granfabric import ContactDataError, ContactSet, OptionError, _kernels
from granfabric.fabric import anisotropies, fabric_tensor
from granfabric.moments import (
    MomentSums,
    anisotropies_from_sums,
    features,
    layout,
    moment_sums,
)
from granfabric.strategies import contact_sets
from granfabric.testing import harmonic_contacts_2d, harmonic_contacts_3d


def _sample(dim, n=3000, seed=0, full_force=True):
    rng = np.random.default_rng(seed)
    cs = (
        harmonic_contacts_2d(0.3, 0.2, 0.1, n=n, rng=rng)
        if dim == 2
        else harmonic_contacts_3d(0.3, 0.2, 0.1, n=n, rng=rng)
    )
    # branch lengths that vary, so that |l|-weighted moments differ from plain ones
    scale = rng.uniform(0.5, 1.5, n)[:, None]
    if full_force:
        return ContactSet(cs.id1, cs.id2, cs.branch * scale, cs.normal, cs.force, volume=2.0)
    return ContactSet(cs.id1, cs.id2, cs.branch * scale, cs.normal, normal_force=cs.f_n, volume=2.0)


def _tilted_normals(cs, rng, max_angle=0.4):
    """The same contacts with each normal turned away from its branch vector (as for polygons)."""
    d = cs.dim
    u = cs.branch / np.linalg.norm(cs.branch, axis=1)[:, None]
    if d == 2:
        t = rng.uniform(-max_angle, max_angle, len(cs))
        c, s = np.cos(t), np.sin(t)
        n = np.column_stack([c * u[:, 0] - s * u[:, 1], s * u[:, 0] + c * u[:, 1]])
    else:
        w = rng.standard_normal((len(cs), 3))
        w -= np.einsum("ij,ij->i", w, u)[:, None] * u
        w /= np.linalg.norm(w, axis=1)[:, None]
        t = rng.uniform(0, max_angle, len(cs))[:, None]
        n = np.cos(t) * u + np.sin(t) * w
    return ContactSet(cs.id1, cs.id2, cs.branch, n, cs.force, normal_force=cs.normal_force, volume=cs.volume)


def _direct(cs, frame):
    """Moment sums written out per contact with numpy (the definition)."""
    l, f = cs.branch, cs.force if cs.force is not None else cs.f_n[:, None] * cs.normal
    ell = np.linalg.norm(l, axis=1)
    u = cs.normal if frame == "normal" else l / ell[:, None]
    fu = np.einsum("ij,ij->i", f, u)
    out = {
        "count": len(cs),
        "sum_fn": fu.sum(),
        "sum_ell": ell.sum(),
        "lf": l.T @ f,
        "lfu": l.T @ (fu[:, None] * u),
        "uu": u.T @ u,
        "fuu": (fu[:, None] * u).T @ u,
        "euu": (ell[:, None] * u).T @ u,
    }
    if cs.force is not None:
        uf = u.T @ f
        out["uf"] = 0.5 * (uf + uf.T)
    return out


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("full_force", [True, False])
@pytest.mark.parametrize("frame", ["normal", "branch"])
@pytest.mark.parametrize("compiled", [False, True])
def test_sums_are_the_definition(monkeypatch, dim, full_force, frame, compiled):
    if compiled and not _kernels.USE_NUMBA:
        pytest.skip("numba not installed")
    monkeypatch.setattr(_kernels, "COMPILE_MIN", 0 if compiled else 10**12)
    cs = _tilted_normals(_sample(dim, full_force=full_force), np.random.default_rng(1))
    s = moment_sums(cs, frame=frame)
    want = _direct(cs, frame)
    assert len(s) == 1 and s.has_force == full_force and s.frame == frame
    for key, value in want.items():
        got = getattr(s, key)[0]
        np.testing.assert_allclose(got, value, rtol=1e-12, atol=1e-12, err_msg=key)
    assert (s.uf is None) == (not full_force)


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("frame", ["normal", "branch"])
def test_compiled_grouped_pass_equals_numpy(monkeypatch, dim, frame):
    if not _kernels.USE_NUMBA:
        pytest.skip("numba not installed")
    cs = _tilted_normals(_sample(dim, n=5000, seed=3), np.random.default_rng(2))
    groups = np.random.default_rng(4).integers(0, 7, len(cs))
    out = []
    for limit in (0, 10**12):
        monkeypatch.setattr(_kernels, "COMPILE_MIN", limit)
        out.append(moment_sums(cs, groups=groups, n_groups=9, frame=frame).data)
    np.testing.assert_allclose(out[0], out[1], rtol=1e-12, atol=1e-12)
    assert np.all(out[0][7:] == 0)  # empty groups


@pytest.mark.parametrize("dim", [2, 3])
def test_groups_are_the_sums_of_their_subsets(dim):
    cs = _sample(dim, n=800, seed=5)
    groups = np.random.default_rng(6).integers(0, 4, len(cs))
    s = moment_sums(cs, groups=groups, frame="branch")
    for g in range(4):
        one = moment_sums(cs.subset(groups == g), frame="branch")
        np.testing.assert_allclose(s.data[g], one.data[0], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(s.total().data, moment_sums(cs, frame="branch").data, rtol=1e-12)
    np.testing.assert_allclose(s.cumulative().data[-1], s.total().data[0], rtol=1e-12)
    np.testing.assert_array_equal(s[1:3].data, s.data[1:3])
    np.testing.assert_array_equal((s - s[0]).data, s.data - s.data[0])


@pytest.mark.parametrize("dim", [2, 3])
def test_weights_are_resampled_sums(dim):
    cs = _sample(dim, n=400, seed=7)
    rng = np.random.default_rng(8)
    draws = rng.integers(0, len(cs), size=(3, len(cs)))
    W = np.stack([np.bincount(d, minlength=len(cs)) for d in draws]).astype(float)
    s = moment_sums(cs, weights=W)
    for b in range(3):
        resampled = cs.subset(draws[b])
        np.testing.assert_allclose(s.data[b], moment_sums(resampled).data[0], rtol=1e-11, atol=1e-11)
    np.testing.assert_allclose(W @ features(cs), s.data, rtol=1e-12, atol=1e-12)
    assert layout(dim, True).ncol == features(cs).shape[1] == (23 if dim == 2 else 45)


@settings(max_examples=30, deadline=None)
@given(cs=st.one_of(contact_sets(dim=2), contact_sets(dim=3)), k=st.integers(1, 5), seed=st.integers(0, 2**16))
def test_group_sums_add_up_to_the_total(cs, k, seed):
    groups = np.random.default_rng(seed).integers(0, k, len(cs))
    for frame in ("normal", "branch"):
        s = moment_sums(cs, groups=groups, n_groups=k, frame=frame)
        np.testing.assert_allclose(s.total().data, moment_sums(cs, frame=frame).data, rtol=1e-11, atol=1e-9)


@pytest.mark.parametrize("dim", [2, 3])
def test_branch_frame_is_the_normal_frame_for_disks_and_spheres(dim):
    cs = _sample(dim, seed=9)  # n = l/|l|
    for method in ("exact", "linear"):
        a, b = anisotropies(cs, method=method), anisotropies(cs, method=method, frame="branch")
        assert b.frame == "branch" and a.frame == "normal"
        for k in ("a", "a_n", "a_t", "a_l", "a_signed", "a_n_signed", "a_t_signed"):
            assert getattr(b, k) == pytest.approx(getattr(a, k), rel=1e-12, abs=1e-13), k


def test_branch_frame_recovers_the_branch_harmonics_2d():
    """Harmonic forms written in the branch frame, normals tilted at random: the branch frame recovers them exactly."""
    cs = harmonic_contacts_2d(0.3, 0.25, 0.1, theta_b=0.7, n=4000)  # quadrature set: exact moments
    tilted = _tilted_normals(cs, np.random.default_rng(10))
    got = anisotropies(tilted, frame="branch")
    assert (got.a, got.a_n, got.a_t) == pytest.approx((0.3, 0.25, 0.1), abs=1e-9)
    assert got.theta_b == pytest.approx(0.7, abs=1e-9)
    # the normal frame sees a different, weaker fabric
    assert anisotropies(tilted).a < 0.29
    # the stress is the same in both frames
    np.testing.assert_allclose(moment_sums(tilted, frame="branch").lf, moment_sums(tilted).lf, rtol=1e-13)


def test_branch_frame_fabric_is_the_branch_direction_tensor():
    cs = _tilted_normals(_sample(3, seed=11), np.random.default_rng(12))
    u = cs.branch / np.linalg.norm(cs.branch, axis=1)[:, None]
    r = anisotropies_from_sums(moment_sums(cs, frame="branch"))
    np.testing.assert_allclose(r.fabric[0], u.T @ u / len(cs), rtol=1e-12)
    np.testing.assert_allclose(
        anisotropies_from_sums(moment_sums(cs)).fabric[0], fabric_tensor(cs), rtol=1e-12, atol=1e-15
    )


@pytest.mark.parametrize("dim", [2, 3])
def test_inversion_of_many_groups_equals_one_at_a_time(dim):
    cs = _sample(dim, n=1500, seed=13)
    groups = np.random.default_rng(14).integers(0, 3, len(cs))
    s = moment_sums(cs, groups=groups)
    m = anisotropies(cs).direction
    batch = anisotropies_from_sums(s, m)
    for g in range(3):
        one = anisotropies(cs.subset(groups == g), direction=m)
        assert batch.a[g] == pytest.approx(one.a_signed, rel=1e-10)
        assert batch.a_n[g] == pytest.approx(one.a_n_signed, rel=1e-10)
        assert batch.a_t[g] == pytest.approx(one.a_t_signed, rel=1e-10)


def test_undefined_groups_are_nan_and_flagged():
    cs = _sample(2, n=200)
    s = moment_sums(cs, groups=np.zeros(len(cs), int), n_groups=2)  # group 1 is empty
    r = anisotropies_from_sums(s, np.array([1.0, 0.0]))
    assert r.defined.tolist() == [True, False]
    assert np.isfinite(r.a[0]) and np.isnan(r.a[1]) and np.isnan(r.a_t_abs[1]) and np.isnan(r.dir_b[1]).all()


def test_bad_arguments_raise_documented_errors():
    cs = _sample(2, n=50)
    with pytest.raises(OptionError, match="frame must be one of 'normal', 'branch'; got 'polar'"):
        moment_sums(cs, frame="polar")
    with pytest.raises(OptionError, match="give groups or weights, not both"):
        moment_sums(cs, groups=np.zeros(50, int), weights=np.ones((1, 50)))
    with pytest.raises(ContactDataError, match=r"groups: label 5 of contact 3 is outside \[0, 4\)") as info:
        moment_sums(cs, groups=np.array([0, 1, 2, 5] + [0] * 46), n_groups=4)
    assert info.value.index == 3
    with pytest.raises(ContactDataError, match=r"groups: expected shape \(50,\)"):
        moment_sums(cs, groups=np.zeros(49, int))
    with pytest.raises(ContactDataError, match="groups: expected integer labels"):
        moment_sums(cs, groups=np.zeros(50))
    with pytest.raises(ContactDataError, match=r"weights: expected shape \(B, 50\)"):
        moment_sums(cs, weights=np.ones(50))
    with pytest.raises(OptionError, match="method must be one of 'exact', 'linear'; got 'cubic'"):
        anisotropies_from_sums(moment_sums(cs), method="cubic")
    with pytest.raises(OptionError, match=r"direction must have shape \(2,\) or \(1, 2\)"):
        anisotropies_from_sums(moment_sums(cs), np.ones(3))
    with pytest.raises(OptionError, match="frame must be one of"):
        anisotropies(cs, frame="polar")


def test_moment_sums_is_a_plain_record():
    cs = _sample(3, n=100)
    s = moment_sums(cs)
    again = MomentSums(s.dim, s.frame, s.has_force, s.data.copy())
    np.testing.assert_array_equal(again.uu, s.uu)
    assert s.layout.names[:3] == ("count", "sum_fn", "sum_ell")


def test_fourier_fit_bad_options_are_option_errors():
    from granfabric.fabric import fourier_fit

    with pytest.raises(OptionError, match="fourier_fit is 2D"):
        fourier_fit(_sample(3, n=50))
    with pytest.raises(OptionError, match="bins must be at least 6 for order 4, got 5"):
        fourier_fit(_sample(2, n=50), bins=5, order=4)
