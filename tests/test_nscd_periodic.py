"""The contact-dynamics solver in a periodic cell (issue 12): images, mean flow, servo, frames, protocols."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("numba")

from granfabric.errors import InputTypeError, NSCDError
from granfabric.nscd import ContactDynamics, Wall
from granfabric.nscd.cell import Cell, cell_stress, servo_mass
from granfabric.nscd.detection import periodic_candidates
from granfabric.nscd.frames import frame_from_state, read_frame, write_frame
from granfabric.nscd.protocols.periodic import (
    PeriodicCompaction,
    SimpleShearSettings,
    compact_periodic,
    simple_shear,
    stress_invariants,
)


def _pair_force(x1, l, h, L, v, w, dim):
    """Impulse of the one contact after one step: particle 1 at x1, particle 2 at x1 + l minus lattice shifts."""
    hm = np.asarray(h, float)
    x = np.array([x1, np.asarray(x1) + l])
    cell = Cell(hm.copy(), velocity_gradient=L)
    # put particle 2 into the cell: the contact then goes through an image
    x = cell.wrap(x)
    sim = ContactDynamics(x, [0.5, 0.4], dt=1e-3, mu=0.3, cell=cell, velocity=v, angular_velocity=w)
    sim.step()
    assert sim.c1.size == 1
    return sim.P[0].copy(), sim._shift[0].copy()


def _random_pair(rng, dim, axis):
    """A touching pair (R1 + R2 = 0.9, overlap 1e-3) whose branch points up along ``axis``, approaching."""
    n = rng.normal(size=dim)
    n[axis] = abs(n[axis]) + 0.3
    n /= np.linalg.norm(n)
    l = n * (0.9 - 1e-3)
    v = 0.3 * rng.normal(size=(2, dim))
    v[1] -= 2.0 * n  # 2 approaches 1
    w = rng.normal(size=(2, 1 if dim == 2 else 3))
    return l, v, w


@pytest.mark.parametrize("dim", [2, 3])
def test_pair_across_each_boundary_carries_the_force_of_the_pair_inside(dim):
    rng = np.random.default_rng(7)
    L = np.zeros((dim, dim))
    h = np.diag(np.full(dim, 10.0))
    for axis in range(dim):
        l, v, w = _random_pair(rng, dim, axis)
        inside, s0 = _pair_force(np.full(dim, 5.0), l, h, L, v, w, dim)
        assert inside @ l > 0
        x1 = np.full(dim, 5.0)
        x1[axis] = 10.0 - 0.5 * abs(l[axis])  # the pair straddles the face: particle 2 wraps to the bottom
        across, s1 = _pair_force(x1, l, h, L, v, w, dim)
        assert not s0.any() and s1[axis] == 1
        np.testing.assert_allclose(across, inside, rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("dim", [2, 3])
def test_pair_across_the_sheared_boundary_carries_the_force_of_the_pair_inside(dim):
    # a tilted cell shearing at L[0, 1]: the image across the top moves with the Lees-Edwards velocity jump
    rng = np.random.default_rng(11)
    h = np.diag(np.full(dim, 10.0))
    h[0, 1] = 3.0
    if dim == 3:
        h[0, 2], h[1, 2] = -2.0, 1.5
    L = np.zeros((dim, dim))
    L[0, 1] = 0.7
    if dim == 3:
        L[2, 2] = -0.2
    top = dim - 1
    l, v, w = _random_pair(rng, dim, top)
    inside, s0 = _pair_force(np.full(dim, 5.0), l, h, L, v, w, dim)
    assert inside @ l > 0
    x1 = 0.5 * h.sum(axis=1)
    x1 = x1 + (0.5 - 0.5 * abs(l[top]) / h[top, top]) * h[:, top] - 1e-9 * h[:, top]
    across, s1 = _pair_force(x1, l, h, L, v, w, dim)
    assert not s0.any() and s1[top] == 1
    np.testing.assert_allclose(across, inside, rtol=1e-10, atol=1e-13)


def _static_sample(n=60, dim=2, seed=3, route="loose"):
    return compact_periodic(n, dim, rng=np.random.default_rng(seed), route=route, on_nonconvergence="ignore")


@pytest.fixture(scope="module")
def prep2d() -> PeriodicCompaction:
    return _static_sample()


def _fresh(prep, *, v=None, w=None, L=None, seed=0, **kw):
    sim = prep.sim
    cell = Cell(sim.cell.h.copy(), origin=sim.cell.origin, velocity_gradient=L, **kw)
    return ContactDynamics(
        sim.x.copy(), sim.r, dt=0.02, mu=0.5, cell=cell, velocity=v, angular_velocity=w, rng=np.random.default_rng(seed)
    )


def test_rigid_mean_flow_creates_no_contact_forces(prep2d):
    p = prep2d.sim.n_particles
    # particles translating uniformly in a cell at rest
    sim = _fresh(prep2d, v=np.tile([0.3, -0.2], (p, 1)))
    for _ in range(5):
        sim.step()
        assert sim.c1.size > 50
        assert np.abs(sim.P).max() == 0.0
    # a rigid rotation of the whole packing: mean flow L = [[0, -om], [om, 0]] and every particle spinning at om
    om = 0.05
    sim = _fresh(prep2d, w=np.full((p, 1), om), L=[[0.0, -om], [om, 0.0]])
    sim.step()
    assert np.abs(sim.P).max() < 1e-14


def test_momentum_is_conserved_without_gravity_while_shearing_under_the_servo(prep2d):
    rng = np.random.default_rng(1)
    p = prep2d.sim.n_particles
    v0 = 0.1 * rng.normal(size=(p, 2))
    sim = _fresh(prep2d, v=v0, L=[[0.0, 0.01], [0.0, 0.0]], stress_control=(1,), target_stress=[1.0, 1.0], mass=1e3)
    p0 = (sim.m[:, None] * sim.v).sum(0)
    for _ in range(40):
        sim.step()
    assert np.abs(sim.P).max() > 0
    np.testing.assert_allclose((sim.m[:, None] * sim.v).sum(0), p0, rtol=0, atol=1e-12)


def test_seeded_periodic_runs_are_bit_for_bit_reproducible(prep2d):
    def run():
        sim = _fresh(
            prep2d, L=[[0.0, 0.02], [0.0, 0.0]], stress_control=(1,), target_stress=[1.0, 1.0], mass=500.0, seed=9
        )
        for _ in range(30):
            sim.step()
        return sim

    a, b = run(), run()
    for name in ("x", "v", "w", "P"):
        assert np.array_equal(getattr(a, name), getattr(b, name))
    assert np.array_equal(a.cell.h, b.cell.h)
    assert np.array_equal(a.cell.velocity_gradient, b.cell.velocity_gradient)


def test_love_weber_stress_of_a_static_packing_equals_the_servo_target(prep2d):
    # the compaction ends static; with converged solves (tol 1e-5) the cell stress of every step is what the
    # implicit servo balances: M dL_aa = dt (V_m (sigma_aa - p) - c M L_aa) to round-off (c: the cell damping
    # the compaction leaves), so the stress differs from the
    # target p = 1 only by the cell's acceleration M dL/dt / V of a cell still settling (measured 4e-4 and
    # 1.4e-3 on two trajectories of the same sample: the bound is the settling's, not round-off's)
    assert prep2d.static
    sim = prep2d.sim
    cell = sim.cell
    sim.tol, sim.max_iter = 1e-5, 20000
    for k in range(40):
        before = cell.velocity_gradient.copy()
        info = sim.step()
        s = cell_stress(sim)
        if k >= 20:
            assert info.converged
            for a in cell.stress_control:
                dl = cell.velocity_gradient[a, a] - before[a, a]
                drag = cell.damping * cell.mass * cell.velocity_gradient[a, a]  # the implicit cell damping
                assert cell.mass * dl == pytest.approx(sim.dt * (sim._vm * (s[a, a] - 1.0) - drag), rel=1e-9, abs=1e-12)
            assert np.abs(np.diag(s) - 1.0).max() < 5e-3
            assert abs(s[0, 1] - s[1, 0]) < 1e-3
    assert np.abs(np.diag(sim.cell.velocity_gradient)).max() < 1e-4  # |L_aa| t_p
    sim.tol, sim.max_iter = 1.666e-4, 1000


def test_frames_carry_the_cell_and_read_back(prep2d, tmp_path):
    from granfabric.io import read
    from granfabric.neighbours import from_particles
    from granfabric.stress import love_weber_stress

    sim = prep2d.sim
    sim.step()
    fr = frame_from_state(sim)
    assert fr.cell is not None and fr.cell.periodic == (True, True)
    np.testing.assert_array_equal(fr.cell.matrix, sim.cell.h.T)
    assert fr.metadata["periodic"] is True and "shear_strain" in fr.metadata
    np.testing.assert_allclose(np.asarray(love_weber_stress(fr.contacts)), cell_stress(sim), rtol=1e-10, atol=1e-12)
    path = write_frame(fr, tmp_path / "frame_00000001.npz")
    back = read(path)
    assert back.cell.periodic == (True, True)
    np.testing.assert_array_equal(back.cell.matrix, fr.cell.matrix)
    back2 = read_frame(path)
    np.testing.assert_array_equal(back2.contacts.branch, fr.contacts.branch)
    # the reader's own minimum image finds the same touching pairs as the solver's images (static sample)
    geo = from_particles(fr, gap=1e-3)
    fn = np.einsum("ij,ij->i", fr.contacts.force, fr.contacts.normal)
    real = fn > 1e-9 * fn.mean()  # frames also keep contacts whose impulse is a subnormal round-off above 0
    ours = {(int(a), int(b)) for a, b in zip(fr.contacts.id1[real], fr.contacts.id2[real], strict=True)}
    theirs = {(int(a), int(b)) for a, b in zip(geo.id1, geo.id2, strict=True)}
    assert ours <= theirs and len(ours) > 0.8 * len(theirs)


def test_periodic_candidates_give_minimum_image_shifts_in_a_tilted_cell():
    rng = np.random.default_rng(2)
    h = np.array([[12.0, 4.0], [0.0, 11.0]])
    x = rng.random((150, 2)) @ h.T
    r = np.full(150, 0.5)
    c1, c2, shift, keys = periodic_candidates(x + 37.0, r, 0.2, h, np.zeros(2))  # positions outside the cell
    assert np.all(np.diff(keys) > 0) and np.all(c1 < c2)
    b = x[c2] + shift @ h.T - x[c1]
    dist = np.linalg.norm(b, axis=1)
    assert np.all(dist <= 1.2 + 1e-12)
    # brute force over the images
    imgs = np.array([[i, j] for i in range(-2, 3) for j in range(-2, 3)]) @ h.T
    dd = np.linalg.norm(x[None, :, None, :] + imgs[None, None] - x[:, None, None, :], axis=-1).min(-1)
    iu = np.triu_indices(150, 1)
    assert int((dd[iu] <= 1.2).sum()) == c1.size


def test_simple_shear_holds_the_normal_stress_and_reads_back_as_a_series(prep2d, tmp_path):
    from granfabric.nscd import read_frames, write_frames
    from granfabric.series import analyze_series

    src = prep2d
    sim = _fresh(src, seed=5)
    sim.mu = 0.5
    prep = PeriodicCompaction(sim, src.static, src.steps, src.stress, src.solid_fraction, src.settings)
    frames = list(
        write_frames(simple_shear(prep, inertial=5e-3, max_strain=0.02, every=40, on_nonconvergence="ignore"), tmp_path)
    )
    assert len(frames) >= 3
    last = frames[-1].metadata
    # reached 0.02 (to the stop test's relative 1e-9: 200 steps of I dt / t_p sum to 0.02 - 7e-17)
    assert last["test"] == "simple_shear" and last["shear_strain_test"] >= 0.02 * (1 - 1e-9)
    tilt = frames[-1].cell.matrix[1, 0] / frames[-1].cell.matrix[1, 1]  # h_xy / h_yy
    assert last["shear_strain"] == pytest.approx(tilt, rel=0.05)
    syy = np.array([f.metadata["sigma_yy_window"] for f in frames])
    assert abs(syy.mean() - 1.0) < 0.3  # 60 disks at I = 5e-3: sigma_yy fluctuates by tens of per cent
    assert last["q_over_p_cell"] > 0.05
    df = analyze_series(read_frames(tmp_path), mu_s=0.5, errors="nan", progress=False)
    assert len(df) == len(frames)
    assert np.all(np.diff(df["strain_q"].to_numpy(float)) > 0)  # strains from the frames' cells


def test_simple_shear_stops_on_the_step_that_reaches_the_strain(prep2d):
    # 0.02 / (I dt / t_p) = 200 steps exactly; t_p = <d> = 1 - 1e-16 here, and the summed strain's round-off
    # used to add a 201st step, whose frame averaged sigma_yy over that one step (the README example's
    # "sigma_yy/sigma_n 1.83"): the last frame's window now holds `every` steps like the others
    src = prep2d
    sim = _fresh(src, seed=5)
    prep = PeriodicCompaction(sim, src.static, src.steps, src.stress, src.solid_fraction, src.settings)
    frames = list(simple_shear(prep, inertial=5e-3, max_strain=0.02, every=40, on_nonconvergence="ignore"))
    assert sim.step_count == 200
    assert [f.metadata["solver_steps_in_window"] for f in frames] == [40] * 5
    assert frames[-1].metadata["shear_strain_test"] == pytest.approx(0.02, rel=1e-12)
    # a strain that is not a whole number of steps: the step that passes it is the last one
    sim = _fresh(src, seed=5)
    prep = PeriodicCompaction(sim, src.static, src.steps, src.stress, src.solid_fraction, src.settings)
    frames = list(simple_shear(prep, inertial=5e-3, max_strain=0.02005, every=40, on_nonconvergence="ignore"))
    assert sim.step_count == 201 and frames[-1].metadata["solver_steps_in_window"] == 1
    assert frames[-1].metadata["shear_strain_test"] > 0.02005


def test_stress_invariants():
    assert stress_invariants(np.array([[3.0, 0.0], [0.0, 1.0]])) == (2.0, 1.0)
    p, q = stress_invariants(np.diag([4.0, 1.0, 1.0]))
    assert (p, q) == (2.0, 1.0)


def test_cell_and_solver_reject_bad_input():
    x = np.array([[1.0, 1.0], [3.0, 3.0]])
    with pytest.raises(NSCDError, match="upper-triangular"):
        Cell(np.array([[5.0, 0.0], [1.0, 5.0]]))
    with pytest.raises(NSCDError, match=r"expected shape \(2, 2\) or \(3, 3\)"):
        Cell(np.eye(4))
    with pytest.raises(NSCDError, match="cell mass must be positive with stress_control"):
        Cell.box([5.0, 5.0], stress_control=(1,))
    with pytest.raises(NSCDError, match="stress_control: expected distinct axes"):
        Cell.box([5.0, 5.0], stress_control=(2,), mass=1.0)
    with pytest.raises(NSCDError, match="cell periodic: expected 2 flags"):
        Cell.box([5.0, 5.0], periodic=(True,))
    with pytest.raises(NSCDError, match="every axis must be periodic"):
        ContactDynamics(x, [0.5, 0.5], dt=0.01, cell=Cell.box([5.0, 5.0], periodic=(True, False)))
    with pytest.raises(NSCDError, match="walls and a periodic cell"):
        ContactDynamics(
            x, [0.5, 0.5], dt=0.01, cell=Cell.box([5.0, 5.0]), walls=[Wall("bottom", [0.0, 0.0], [0.0, 1.0])]
        )
    with pytest.raises(NSCDError, match="a 3D cell for 2D particles"):
        ContactDynamics(x, [0.5, 0.5], dt=0.01, cell=Cell.box([5.0, 5.0, 5.0]))
    with pytest.raises(NSCDError, match=r"expected a granfabric\.nscd\.cell\.Cell"):
        ContactDynamics(x, [0.5, 0.5], dt=0.01, cell=np.eye(2))
    sim = ContactDynamics(x, [0.5, 0.5], dt=0.01, cell=Cell.box([2.0, 5.0]))
    with pytest.raises(NSCDError, match="thick across cell vector 0, less than twice the search distance"):
        sim.step()
    from granfabric.nscd.delassus import delassus_problem

    with pytest.raises(NSCDError, match="delassus_problem: not available in a periodic cell"):
        delassus_problem(sim)
    with pytest.raises(NSCDError, match="servo_mass: density must be positive"):
        servo_mass(1.0, 0.0, 1.0, 1e-3)
    with pytest.raises(NSCDError, match="inertial must be positive"):
        SimpleShearSettings(inertial=0.0)
    with pytest.raises(InputTypeError, match="prep must be a PeriodicCompaction"):
        simple_shear(object())
    with pytest.raises(NSCDError, match="route must be 'dense' or 'loose'"):
        compact_periodic(10, 2, route="medium")


def test_3d_periodic_compaction_reaches_the_target_stress():
    prep = compact_periodic(
        27, 3, rng=np.random.default_rng(4), route="loose", max_steps=3000, on_nonconvergence="ignore"
    )
    s = prep.stress
    assert np.abs(np.diag(s) - 1.0).max() < 2e-2
    assert 0.5 < prep.solid_fraction < 0.7


def test_cli_simulate_shear_writes_periodic_frames(tmp_path, capsys):
    from granfabric.cli import main
    from granfabric.io import iter_frames

    out = tmp_path / "run"
    args = ["simulate", "shear", "--n", "24", "--route", "loose", "--strain", "0.01", "--every", "20"]
    code = main([*args, "--inertial", "1e-2", "-o", str(out)])
    o, e = capsys.readouterr()
    assert code == 0, e
    assert "% strain" not in e  # no progress bar into a captured (non-terminal) stream
    assert "frames in" in o and "shear strain 0.01" in o and "sigma_yy/sigma_n" in o
    assert "(mean of the last 10 steps)" in o  # 0.01 at I = 1e-2 is 50 steps exactly: windows 20, 20, 10
    frames = list(iter_frames(out))
    assert len(frames) >= 2
    assert all(f.cell.periodic == (True, True) for f in frames)
    assert frames[-1].metadata["test"] == "simple_shear"
    assert main(["simulate", "shear", "--n", "40", "--strain", "20", "-o", str(out)]) != 0
    assert "--strain (the shear strain of simple shear) must lie in (0, 10], got 20" in capsys.readouterr().err


def test_periodic_biaxial_holds_the_lateral_stress(prep2d):
    from granfabric.nscd.protocols.periodic import periodic_biaxial

    src = prep2d
    sim = _fresh(src, seed=6)
    prep = PeriodicCompaction(sim, src.static, src.steps, src.stress, src.solid_fraction, src.settings)
    h0 = sim.cell.h.copy()
    frames = list(periodic_biaxial(prep, inertial=5e-3, max_strain=0.01, every=40, on_nonconvergence="ignore"))
    last = frames[-1].metadata
    assert last["test"] == "periodic_biaxial" and last["axial_strain"] >= 0.01
    assert sim.cell.h[1, 1] == pytest.approx(0.99 * h0[1, 1], rel=2e-3)
    sxx = np.array([f.metadata["cell_stress_window"][0][0] for f in frames])
    assert abs(sxx.mean() - 1.0) < 0.3
    assert last["q_over_p_cell"] > 0.05
    with pytest.raises(NSCDError, match="periodic_triaxial needs a 3D sample; use periodic_biaxial for disks"):
        from granfabric.nscd.protocols.periodic import periodic_triaxial

        periodic_triaxial(prep)


def test_cli_simulate_biaxial_periodic(tmp_path, capsys):
    from granfabric.cli import main
    from granfabric.io import iter_frames

    out = tmp_path / "run"
    args = ["simulate", "biaxial", "--periodic", "--n", "24", "--route", "loose", "--strain", "0.005"]
    code = main([*args, "--every", "20", "--inertial", "1e-2", "-q", "-o", str(out)])
    o, e = capsys.readouterr()
    assert code == 0, e
    assert "axial strain 0.00" in o
    frames = list(iter_frames(out))
    assert frames[-1].metadata["test"] == "periodic_biaxial" and frames[-1].cell.periodic == (True, True)


@pytest.mark.parametrize("test", ["simple_shear", "periodic_biaxial"])
def test_cohesion_in_the_periodic_protocols(prep2d, test):
    """cohesion= switches the cohesive law on (periodic_biaxial ignored it before).

    Tensile contacts appear, none below -f_c; cohesion=0 is the plain law bit for bit.
    """
    from granfabric.nscd.protocols.periodic import periodic_biaxial

    run = simple_shear if test == "simple_shear" else periodic_biaxial
    src = prep2d

    def frames(**kw):
        sim = _fresh(src, seed=7)
        sim.mu = 0.5
        prep = PeriodicCompaction(sim, src.static, src.steps, src.stress, src.solid_fraction, src.settings)
        return sim, list(run(prep, inertial=1e-2, max_strain=0.006, every=20, on_nonconvergence="ignore", **kw))

    sim0, plain = frames()
    _, plain_again = frames(cohesion=0.0)
    for a, b in zip(plain, plain_again, strict=True):
        np.testing.assert_array_equal(a.contacts.force, b.contacts.force)
    assert sim0.cohesion is None and plain[-1].metadata["cohesion_force"] == 0.0
    sim1, sticky = frames(cohesion=1.0)
    assert sim1.cohesion is not None
    f_c = sticky[-1].metadata["cohesion_force"]
    assert sticky[-1].metadata["cohesion_number"] == 1.0 and f_c == pytest.approx(1.0, rel=0.05)  # <d> ~ 1
    fn = np.concatenate([fr.contacts.f_n for fr in sticky])
    assert (fn < 0).sum() > 0 and fn.min() >= -f_c * (1 + 1e-9)
    with pytest.raises(NSCDError, match=r"cohesion must be a finite number >= 0, got -1"):
        frames(cohesion=-1.0)
