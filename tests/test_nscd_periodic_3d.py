"""Simple shear of spheres in a tri-periodic cell (issue 12): the servo, the mean flow, frames and strains.

60 spheres compacted by the cell servo and sheared at I = 5e-3 to a shear
strain of 0.02 (100 steps): small enough for CI (a few seconds), large
enough to have a contact network under shear.  The 500-sphere measurement is
``benchmarks/validate_periodic.py --dim 3`` (reference_data/nscd).
"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("numba")

from granfabric.nscd.cell import cell_stress
from granfabric.nscd.protocols.periodic import compact_periodic, simple_shear

INERTIAL = 5e-3
STRAIN = 0.02


@pytest.fixture(scope="module")
def sheared(tmp_path_factory):
    """The prepared sample, every step's servo record, and the frames written to disk."""
    from granfabric.nscd import write_frames

    prep = compact_periodic(60, 3, rng=np.random.default_rng(3), route="loose", on_nonconvergence="ignore")
    sim = prep.sim
    sim.dt = 0.04
    cell = sim.cell
    steps = []
    step = sim.step

    def recorded_step():
        l_before = cell.velocity_gradient.copy()
        info = step()
        steps.append((l_before, cell.velocity_gradient.copy(), cell_stress(sim), sim._vm, float(cell.mass)))
        return info

    sim.step = recorded_step  # the protocol calls sim.step(): record the servo's state around each step
    out = tmp_path_factory.mktemp("shear3d")
    frames = list(
        write_frames(
            simple_shear(prep, inertial=INERTIAL, max_strain=STRAIN, every=25, on_nonconvergence="ignore"), out
        )
    )
    return prep, steps, frames, out


def test_3d_simple_shear_servo_holds_the_normal_stress(sheared):
    prep, steps, frames, _ = sheared
    assert prep.static and np.abs(np.diag(prep.stress) - 1.0).max() < 1e-2
    assert len(steps) >= 100
    dt = prep.sim.dt
    imbalance = []
    for l_before, l_after, s, vm, mass in steps:
        # the implicit servo: M dL_yy = dt V_m (sigma_yy - sigma_n) at every step, with the converged impulses
        assert mass * (l_after[1, 1] - l_before[1, 1]) == pytest.approx(dt * vm * (s[1, 1] - 1.0), rel=1e-9, abs=1e-12)
        imbalance.append(s[1, 1] - 1.0)
        # only the shear rate is prescribed, only L_yy moves: the cell keeps its x and z lengths
        expected = np.zeros((3, 3))
        expected[0, 1] = l_after[0, 1]
        expected[1, 1] = l_after[1, 1]
        np.testing.assert_array_equal(l_after, expected)
    # the mean normal stress over the test is the target up to the servo's lag, M (L_yy,end - L_yy,0) / (V T),
    # the cell's acceleration to the dilation rate over these first 4 t_p (60 spheres: single steps fluctuate by
    # tens of per cent; the mean of the 100 steps was under 0.1 on one trajectory and 0.17 on another of the same
    # sample, the kernel's arithmetic changed in the last bits: the bound is the lag's, not round-off's)
    assert abs(np.mean(imbalance)) < 0.25
    syy = [f.metadata["sigma_yy_window"] for f in frames]
    assert abs(np.mean(syy) - 1.0) < 0.25
    assert frames[-1].metadata["q_over_p_cell"] > 0.05


def test_3d_simple_shear_mean_flow(sheared):
    prep, steps, _, _ = sheared
    sim = prep.sim
    t_p = 2 * sim.r.mean()  # <d> sqrt(rho / sigma_n), rho = sigma_n = 1
    assert all(s[1][0, 1] == pytest.approx(INERTIAL / t_p, rel=1e-12) for s in steps)
    # the particles' velocities are fluctuations about the mean flow: their momentum stays 0 (quenched start)
    np.testing.assert_allclose((sim.m[:, None] * sim.v).sum(0), 0.0, atol=1e-12)
    # the total velocity field shears: its x component grows with y at the imposed rate
    cell = sim.cell
    total = sim.v + (sim.x - cell.origin) @ cell.velocity_gradient.T
    y = sim.x[:, 1] - sim.x[:, 1].mean()
    slope = float((total[:, 0] * y).sum() / (y * y).sum())
    assert slope == pytest.approx(INERTIAL / t_p, rel=0.3)


def test_3d_simple_shear_frames_read_back_with_the_cell_and_give_the_strain(sheared):
    from granfabric.io import read
    from granfabric.nscd import read_frames
    from granfabric.series import analyze_series
    from granfabric.stress import love_weber_stress

    prep, _, frames, out = sheared
    last = frames[-1]
    assert last.metadata["test"] == "simple_shear" and last.metadata["shear_strain_test"] >= STRAIN * (1 - 1e-9)
    assert all(f.cell is not None and f.cell.periodic == (True, True, True) for f in frames)
    np.testing.assert_array_equal(last.cell.matrix, prep.sim.cell.h.T)
    # the frame's Love-Weber stress over the cell volume is the solver's cell stress of that step
    np.testing.assert_allclose(
        np.asarray(love_weber_stress(last.contacts)), cell_stress(prep.sim), rtol=1e-10, atol=1e-12
    )
    paths = sorted(out.glob("frame_*.npz"))
    assert len(paths) == len(frames)
    back = read(paths[-1])
    assert back.cell.periodic == (True, True, True)
    np.testing.assert_array_equal(back.cell.matrix, last.cell.matrix)
    assert back.metadata["shear_strain"] == pytest.approx(last.metadata["shear_strain"])
    # strains from the cells: simple shear's eps_q = sum(de_1 - de_3) is the shear strain between the frames
    df = analyze_series(read_frames(out), mu_s=0.5, errors="nan", progress=False)
    assert len(df) == len(frames)
    gamma = np.array([f.metadata["shear_strain_test"] for f in frames])
    np.testing.assert_allclose(df["strain_q"].to_numpy(float), gamma - gamma[0], rtol=0.05, atol=1e-4)
    np.testing.assert_allclose(df["strain_test"].to_numpy(float), gamma, rtol=1e-12)
    assert df["q_over_p"].notna().all() and df["q_over_p_predicted"].notna().all()


def test_cli_simulate_shear_dim3_and_triaxial_periodic_write_tri_periodic_frames(tmp_path, capsys):
    from granfabric.cli import main
    from granfabric.io import iter_frames

    for test, extra, strain in (("shear", ["--dim", "3"], "0.005"), ("triaxial", ["--periodic"], "0.002")):
        out = tmp_path / test
        args = ["simulate", test, *extra, "--n", "27", "--route", "loose", "--strain", strain, "--every", "10"]
        code = main([*args, "--inertial", "1e-2", "-q", "-o", str(out)])
        o, e = capsys.readouterr()
        assert code == 0, e
        frames = list(iter_frames(out))
        assert len(frames) >= 2
        assert all(f.cell.periodic == (True, True, True) and f.contacts.dim == 3 for f in frames)
        meta = frames[-1].metadata
        if test == "shear":
            assert meta["test"] == "simple_shear" and "shear strain 0.0050" in o
            assert meta["shear_strain_test"] >= 0.005 * (1 - 1e-9)
        else:
            assert meta["test"] == "periodic_triaxial" and meta["axial_strain"] >= 0.002
