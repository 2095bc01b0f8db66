"""Cohesive preparation: compaction with adhesion (``compact(..., cohesion=eta)``, issue 14)."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("numba")

from granfabric.errors import NSCDError
from granfabric.nscd import CompactionSettings, biaxial, compact, frame_from_state


def _compact(n, **kw):
    return compact(n, 2, route="loose", rng=np.random.default_rng(2), on_nonconvergence="ignore", **kw)


def test_cohesion_zero_is_the_plain_compaction_bit_for_bit():
    a = _compact(20, max_steps=400)
    b = _compact(20, max_steps=400, cohesion=0.0)
    assert a.steps == b.steps and np.array_equal(a.sim.x, b.sim.x) and np.array_equal(a.sim.P, b.sim.P)
    assert b.sim.cohesion is None and not b.sim.cohesive


def test_a_cohesive_preparation_is_looser_and_keeps_its_law():
    plain = _compact(40)
    sticky = _compact(40, cohesion=1.0, pressure=2.0)
    d_mean = 2 * sticky.sim.r.mean()
    assert plain.static and sticky.static
    # f_c = eta p <d>, the range 1e-3 <d>, the reversible law, kept by the prepared sample
    assert sticky.sim.cohesion == pytest.approx(1.0 * 2.0 * d_mean, rel=1e-12)
    assert sticky.sim.cohesion_range == pytest.approx(1e-3 * d_mean, rel=1e-12)
    assert not sticky.sim.cohesion_breakable and sticky.sim.wall_cohesion == 0.0
    np.testing.assert_allclose(sticky.stress, 2.0, rtol=2e-2)  # the static criterion at the pressure
    # measured on this sample: solid fraction 0.759 without adhesion, 0.721 with (the bonds hold a looser packing)
    assert sticky.solid_fraction < plain.solid_fraction - 0.02
    # a shear test of the prepared sample keeps its adhesion without a cohesion of its own ...
    frames = list(biaxial(sticky, max_steps=3, every=3, on_nonconvergence="ignore"))
    assert frames[-1].metadata["cohesion"] == sticky.sim.cohesion
    assert frame_from_state(sticky.sim).metadata["cohesion_range"] == sticky.sim.cohesion_range


def test_bad_cohesion_settings_are_refused():
    with pytest.raises(NSCDError, match=r"cohesion must be a finite number >= 0, got -0\.1"):
        CompactionSettings(cohesion=-0.1)
    with pytest.raises(NSCDError, match=r"cohesion must be a finite number >= 0, got nan"):
        compact(10, cohesion=float("nan"))
    with pytest.raises(NSCDError, match=r"cohesion_range must be a finite number >= 0, got -1"):
        CompactionSettings(cohesion=0.5, cohesion_range=-1)
    with pytest.raises(NSCDError, match=r"cohesion_range \(1\.0\) exceeds the alert distance"):
        compact(10, cohesion=0.5, cohesion_range=1.0)
