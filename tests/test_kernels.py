"""The compiled and the numpy paths of the moment kernel agree."""

import numpy as np
import pytest

from granfabric import ContactSet, _kernels
from granfabric.analysis import analyze
from granfabric.testing import harmonic_contacts_2d, harmonic_contacts_3d

FIELDS = ("lf", "l_fn_n", "nn", "fn_nn", "nf", "ell_nn")


@pytest.mark.skipif(not _kernels.USE_NUMBA, reason="numba not installed")
@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("full_force", [True, False])
def test_compiled_equals_numpy(monkeypatch, dim, full_force):
    rng = np.random.default_rng(dim)
    cs = (
        harmonic_contacts_2d(0.3, 0.2, 0.1, n=5000, rng=rng)
        if dim == 2
        else harmonic_contacts_3d(0.3, 0.2, 0.1, n=5000, rng=rng)
    )
    if not full_force:
        cs = ContactSet(cs.id1, cs.id2, cs.branch, cs.normal, normal_force=cs.f_n, volume=1.0)
    results = []
    for use in (True, False):
        monkeypatch.setattr(_kernels, "USE_NUMBA", use)
        monkeypatch.setattr(_kernels, "COMPILE_MIN", 0)
        fresh = ContactSet(cs.id1, cs.id2, cs.branch, cs.normal, cs.force, normal_force=cs.normal_force, volume=1.0)
        results.append((fresh.moments, fresh.f_n.copy(), fresh.branch_length.copy()))
    (m1, fn1, l1), (m2, fn2, l2) = results
    for k in FIELDS:
        a, b = getattr(m1, k), getattr(m2, k)
        if a is None or b is None:
            assert a is None and b is None and not full_force
            continue
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12, err_msg=k)
    np.testing.assert_allclose(fn1, fn2, rtol=1e-15)
    np.testing.assert_allclose(l1, l2, rtol=1e-15)
    assert m1.sum_fn == pytest.approx(m2.sum_fn, rel=1e-13)


def test_analysis_same_on_both_paths(monkeypatch):
    cs = harmonic_contacts_3d(0.25, 0.3, 0.1)
    out = []
    for use in (True, False):
        monkeypatch.setattr(_kernels, "USE_NUMBA", use)
        monkeypatch.setattr(_kernels, "COMPILE_MIN", 0)
        fresh = ContactSet(cs.id1, cs.id2, cs.branch, cs.normal, cs.force, volume=1.0)
        out.append(analyze(fresh).to_dict())
    for k in ("p", "q", "a", "a_n", "a_t"):
        assert out[0][k] == pytest.approx(out[1][k], rel=1e-12)


@pytest.mark.skipif(not _kernels.USE_NUMBA, reason="numba not installed")
@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("full_force", [True, False])
def test_xi_curve_compiled_equals_numpy(monkeypatch, dim, full_force):
    from granfabric import networks

    rng = np.random.default_rng(10 + dim)
    cs = (
        harmonic_contacts_2d(0.3, 0.2, 0.1, n=4000, rng=rng)
        if dim == 2
        else harmonic_contacts_3d(0.3, 0.2, 0.1, n=4000, rng=rng)
    )
    if not full_force:
        cs = ContactSet(cs.id1, cs.id2, cs.branch, cs.normal, normal_force=cs.f_n, volume=1.0)
    out = []
    for limit in (0, 10**12):
        monkeypatch.setattr(_kernels, "COMPILE_MIN", limit)
        out.append(networks.xi_curve(cs, [0.2, 0.5, 1.0, 2.0, np.inf]).to_dict())
    for k in ("q_over_p", "a", "a_n", "fraction", "p_over_p"):
        np.testing.assert_allclose(out[0][k], out[1][k], rtol=1e-11, atol=1e-13, err_msg=k)
    if full_force:
        np.testing.assert_allclose(out[0]["a_t"], out[1]["a_t"], rtol=1e-11, atol=1e-13)
