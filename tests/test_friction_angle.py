"""sin(phi) from q/p: one formula behind the invariants, friction_angle, the series and the bootstrap."""

import numpy as np
import pytest

from granfabric import OptionError
from granfabric.stress import friction_angle, invariants, sin_friction_angle


@pytest.mark.parametrize("dim", [2, 3])
def test_scalar_and_array_forms_agree_with_the_invariants(dim):
    rng = np.random.default_rng(dim)
    for _ in range(20):
        a = rng.standard_normal((dim, dim))
        sigma = a @ a.T + dim * np.eye(dim)  # compressive, so sin(phi) is in [0, 1)
        inv = invariants(sigma)
        s = sin_friction_angle(inv.q_over_p, dim=dim)
        assert isinstance(s, float)
        assert s == inv.sin_phi
        assert friction_angle(inv.q_over_p, dim=dim) == pytest.approx(np.arcsin(s), rel=1e-15)
    qp = rng.uniform(0, 0.6, 7)
    arr = sin_friction_angle(qp, dim=dim)
    assert arr.shape == (7,)
    np.testing.assert_array_equal(arr, [sin_friction_angle(float(x), dim=dim) for x in qp])


def test_the_seed_forms():
    # 2D: sin(phi) = q/p; 3D with s2 = s3: sin(phi) = (s1 - s3)/(s1 + s3) = 3(q/p)/(2 + q/p)
    assert sin_friction_angle(0.25, dim=2) == 0.25
    s1, s3 = 3.0, 1.0
    p, q = (s1 + 2 * s3) / 3, (s1 - s3) / 3
    assert sin_friction_angle(q / p, dim=3) == pytest.approx((s1 - s3) / (s1 + s3), rel=1e-15)


def test_bad_dimension_is_an_option_error():
    with pytest.raises(OptionError, match="dim must be one of 2, 3; got 4"):
        sin_friction_angle(0.2, dim=4)
