"""NSCD solver on small packings: stress consistency, reproducibility,
overlaps, frames and their on-disk format, biaxial/triaxial smoke runs.
"""

import numpy as np
import pytest

pytest.importorskip("numba")

from granfabric import ContactSet, Frame
from granfabric.errors import FormatError
from granfabric.nscd import read_frames, write_frames
from granfabric.nscd.frames import frame_from_state
from granfabric.nscd.protocols import biaxial, compact, triaxial, wall_stress
from granfabric.nscd.walls import set_wall_stress


@pytest.fixture(scope="module", params=[2, 3], ids=["2d", "3d"])
def packing(request):
    d = request.param
    n = 50 if d == 2 else 40
    res = compact(
        n, d, route="loose", rng=np.random.default_rng(2), dt=0.05, max_steps=1000, on_nonconvergence="ignore"
    )
    return res


def _love_weber(frame: Frame) -> np.ndarray:
    """Sigma = (1/V) [sum_pp l (x) f + sum_wall a (x) f_wall] with l centre 1 -> 2,
    f by 1 on 2, a particle centre -> wall contact point, f_wall by the
    particle on the wall (compression positive).
    """
    c, wc = frame.contacts, frame.wall_contacts
    sig = np.einsum("ci,cj->ij", c.branch, c.force)
    sig += np.einsum("ci,cj->ij", wc.branch, wc.force)
    return sig / c.volume


def test_love_weber_equals_wall_stress(packing):
    """Time-averaged over 200 steps under stress-controlled walls, the
    particle-centred Love-Weber stress equals the wall stress within 1%
    (measured: ~1e-4).  The particle-particle sum alone is smaller by
    O(<d>/L) (the wall-contact lever arms), so wall contacts are included.
    """
    sim, box = packing.sim, packing.box
    d = sim.dim
    lw = np.zeros((d, d))
    sb = np.zeros((d, d))
    ws = np.zeros(d)
    k = 200
    for _ in range(k):
        set_wall_stress(sim, box, np.ones(d), range(d))
        sim.step()
        fr = frame_from_state(sim, box=box)
        lw += _love_weber(fr) / k
        ws += wall_stress(sim, box) / k
        # boundary stress (1/V) sum x_c (x) f_wall over wall contacts: its
        # off-diagonal part comes from uneven normal forces along the walls
        wc = fr.wall_contacts
        xc = fr.particles.position[fr.particles.index_of(wc.particle)] + wc.branch
        sb += np.einsum("ci,cj->ij", xc, wc.force) / fr.contacts.volume / k
    np.testing.assert_allclose(np.diag(lw), ws, rtol=1e-2)
    np.testing.assert_allclose(lw, sb, atol=1e-2 * ws.mean())
    assert ws == pytest.approx(np.ones(d), rel=2e-2)
    # granfabric's own stress module, where present, agrees with the hand sum
    stress = pytest.importorskip("granfabric.stress")
    c = fr.contacts
    pp = np.einsum("ci,cj->ij", c.branch, c.force) / c.volume
    np.testing.assert_allclose(stress.love_weber_stress(c), pp, rtol=1e-12, atol=1e-14)


def test_overlap_below_tolerance(packing):
    """The approach's loose solves (tol 1e-3, 300 sweeps) leave overlaps
    (measured up to 1.5e-3 <d> in 2D, 3.7e-3 <d> in 3D) that the IQS law
    never pushes apart; the damped windows after it correct them (gap law):
    the packing ends with overlaps near round-off of the solve (measured
    2e-5 <d>).
    """
    res = packing
    ov = np.array([s.max_overlap for s in res.sim.history]) / (2 * res.sim.r.mean())
    assert res.sim.signorini == "IQS"
    assert ov[: res.approach_steps].max() < 1e-2
    assert ov[res.approach_steps : res.steps].max() < 3e-3
    assert ov[res.steps - 10 : res.steps].max() < 1e-4


def test_seeded_run_is_bit_for_bit_reproducible():
    runs = []
    for _ in range(2):
        res = compact(
            30, 2, route="loose", rng=np.random.default_rng(7), dt=0.05, max_steps=200, on_nonconvergence="ignore"
        )
        runs.append(res.sim)
    a, b = runs
    assert a.x.tobytes() == b.x.tobytes()
    assert a.v.tobytes() == b.v.tobytes()
    assert a.P.tobytes() == b.P.tobytes()
    assert [s.iterations for s in a.history] == [s.iterations for s in b.history]


def test_frames_round_trip(packing, tmp_path):
    fr = frame_from_state(packing.sim, box=packing.box, metadata={"note": "x"})
    assert isinstance(fr.contacts, ContactSet)
    assert (fr.contacts.f_n > 0).all()
    out = list(write_frames([fr], tmp_path / "run"))
    assert out[0] is fr
    back = list(read_frames(tmp_path / "run"))
    assert len(back) == 1
    g = back[0]
    np.testing.assert_array_equal(g.contacts.force, fr.contacts.force)
    np.testing.assert_array_equal(g.contacts.branch, fr.contacts.branch)
    np.testing.assert_array_equal(g.particles.position, fr.particles.position)
    np.testing.assert_array_equal(g.walls.force, fr.walls.force)
    np.testing.assert_array_equal(g.wall_contacts.force, fr.wall_contacts.force)
    assert g.contacts.volume == fr.contacts.volume
    assert g.metadata["note"] == "x" and g.step == fr.step


def test_read_frames_errors(tmp_path):
    with pytest.raises(FormatError, match="no such file"):
        list(read_frames(tmp_path / "missing"))
    (tmp_path / "empty").mkdir()
    with pytest.raises(FormatError, match="no frame_"):
        list(read_frames(tmp_path / "empty"))
    bad = tmp_path / "bad.npz"
    np.savez(bad, a=np.zeros(2))
    with pytest.raises(FormatError, match="format"):
        list(read_frames(bad))


def test_biaxial_smoke():
    prep = compact(
        60, 2, route="dense", mu_s=0.5, rng=np.random.default_rng(4), dt=0.05, max_steps=800, on_nonconvergence="ignore"
    )
    frames = list(biaxial(prep, inertial=1e-2, max_strain=0.02, every=10, on_nonconvergence="ignore"))
    assert len(frames) >= 2
    m = frames[-1].metadata
    assert m["test"] == "biaxial"
    assert 0.019 < m["axial_strain"] <= 0.021
    assert m["inertial_number"] > 0 and m["mu_s"] == 0.5
    # compression along the axis (window-averaged wall stresses; the last
    # frame's window may be a single, noisy step)
    assert np.mean([f.metadata["q_over_p_walls"] for f in frames]) > 0
    assert m["sigma3"] == pytest.approx(prep.stress.mean())
    # instantaneous wall stresses fluctuate; their mean over the run is sigma3
    lateral = np.mean([f.metadata["wall_stress"][0] for f in frames])
    assert lateral == pytest.approx(m["sigma3"], rel=0.3)
    # the IQS law does not push overlaps apart: unconverged solves let them
    # grow slowly while shearing (measured 1.9e-3 <d> after 2% strain at
    # I = 1e-2, 60 disks); the stated tolerance is 5e-3 <d>
    shear = prep.sim.history[prep.steps :]
    assert max(s.max_overlap for s in shear) < 5e-3 * 2 * prep.sim.r.mean()


def test_triaxial_smoke():
    prep = compact(
        40, 3, route="loose", rng=np.random.default_rng(5), dt=0.05, max_steps=300, on_nonconvergence="ignore"
    )
    frames = list(triaxial(prep, inertial=1e-2, max_strain=0.005, every=50, max_steps=150, on_nonconvergence="ignore"))
    assert frames and frames[-1].dim == 3
    assert frames[-1].metadata["test"] == "triaxial"
