"""The 3D stress-force-fabric law on the solver's own triaxial data (CI-fast).

A small triaxial test (150 polydisperse spheres, loose route, mu_s = 0.5,
compacted to the static criterion, then compressed to 10% axial strain at
I = 1e-2) is analysed frame by frame by :func:`granfabric.analysis.analyze`
(3D: ``q = (s1 - s3)/3``, anisotropies along the major principal stress
direction) and checked against the seed's 2/5 law (eq. qcp3D),
``q/p ~ 2/5 (a + a_n + a_t)``.

Measured here (seed 1, the 11 frames after 2% axial strain, IQS
Signorini law): mean q/p = 0.2218, mean 2/5 (a + a_n + a_t) = 0.2041, i.e.
the first-order law falls 8% short (frame by frame 0.86-0.98 of q/p; with
the earlier, rebounding g/(h theta) law: 0.1885 and 0.1624, 14% short).
Most of the gap is the deviator's definition, not the law: the seed's
``q = (s1 - s3)/3`` assumes s2 = s3, and taking the smaller lateral stress
as s3 biases it upwards; with s3 = (s2 + s3)/2
(``q_over_p_axisymmetric``) q/p = 0.2079 and the law is 2% short
(tolerance 8%).
So few spheres make noisy 3D
harmonic fits and the sample is bounded by walls; the tolerance is 25% on
the mean.  The 2,000-sphere run is ``benchmarks/validate_nscd.py --dim 3``.
"""

import numpy as np
import pytest

pytest.importorskip("numba")

from granfabric.analysis import analyze
from granfabric.laws import qp_two_fifths
from granfabric.nscd.protocols import compact, triaxial

N, STRAIN, INERTIAL = 150, 0.10, 1e-2
TOL = 0.25
TOL_AXI = 0.08


@pytest.fixture(scope="module")
def run():
    prep = compact(
        N,
        3,
        route="loose",
        mu_s=0.5,
        rng=np.random.default_rng(1),
        dt=0.05,
        max_steps=3000,
        max_iter=200,
        on_nonconvergence="ignore",
    )
    prep.sim.dt = 0.04
    prep.sim.max_iter = 1000
    frames = list(triaxial(prep, inertial=INERTIAL, max_strain=STRAIN, every=20, on_nonconvergence="ignore"))
    return prep, frames


def test_triaxial_sample_is_prepared_and_sheared(run):
    prep, frames = run
    assert prep.static
    assert frames[-1].metadata["test"] == "triaxial" and frames[-1].contacts.dim == 3
    assert frames[-1].metadata["axial_strain"] >= STRAIN - 1e-3
    # lateral walls at constant stress, the axial stress above it
    s = np.array([f.metadata["wall_stress_window"] for f in frames[2:]])
    assert (s[:, 2] > s[:, :2].max(1)).mean() > 0.9


def test_two_fifths_law(run):
    _, frames = run
    qp, pred, mz, qax = [], [], [], []
    for f in frames:
        if f.metadata["axial_strain"] < 0.02:
            continue
        an = analyze(f.contacts)
        # 3D deviator q = (s1 - s3)/3 of the contacts' own stress
        s = np.sort(np.linalg.eigvalsh(an.split.symmetric))[::-1]
        assert an.q_over_p == pytest.approx((s[0] - s[2]) / 3 / (s.sum() / 3), rel=1e-9)
        a = an.anisotropies
        # anisotropies along the major principal stress direction, which is
        # the compression axis here
        m = an.invariants.principal_directions[:, 0]
        mz.append(abs(m[2]))
        assert an.q_over_p_predicted == pytest.approx(qp_two_fifths(a.a, a.a_n, a.a_t), rel=1e-12)
        qp.append(an.q_over_p)
        pred.append(an.q_over_p_predicted)
        assert an.q_over_p_axisymmetric == pytest.approx((s[0] - 0.5 * (s[1] + s[2])) / s.sum(), rel=1e-9)
        qax.append(an.q_over_p_axisymmetric)
    qp, pred, qax = np.array(qp), np.array(pred), np.array(qax)
    assert np.all(qax <= qp)
    # 150 spheres at I = 1e-2: the major direction wobbles while q is still
    # small (measured |m_z| 0.84-1.00 per frame, mean 0.96)
    assert min(mz) > 0.75 and np.mean(mz) > 0.9
    assert len(qp) >= 10
    assert np.all(qp > 0) and np.all(pred > 0)
    r = pred / qp
    print(
        f"q/p = {qp.mean():.4f}, 2/5 (a + a_n + a_t) = {pred.mean():.4f}, ratio {pred.mean() / qp.mean():.3f} "
        f"(frames {r.min():.2f}..{r.max():.2f}, {len(r)} frames); with s3 = (s2 + s3)/2: q/p = {qax.mean():.4f}, "
        f"ratio {pred.mean() / qax.mean():.3f}"
    )
    assert abs(pred.mean() - qp.mean()) < TOL * qp.mean()
    # the law describes s1 - (s2 + s3)/2 (measured: 2% short of it)
    assert abs(pred.mean() - qax.mean()) < TOL_AXI * qax.mean()


def test_frames_report_the_solver_convergence(run):
    prep, frames = run
    steps = prep.sim.history[-sum(f.metadata["solver_steps_in_window"] for f in frames) :]
    assert sum(f.metadata["solver_unconverged_steps"] for f in frames) == sum(s.capped for s in steps)
    for f in frames:
        m = f.metadata
        assert m["solver_capped_share"] == m["solver_unconverged_steps"] / m["solver_steps_in_window"]
        assert 0 < m["solver_max_residual"] < 1e-2
        # the frame's own step: its residual and whether it hit the cap
        assert m["solver_residual"] <= m["solver_max_residual"]
        assert m["solver_capped"] is (not m["solver_converged"])
    assert max(s.residual for s in steps) == max(f.metadata["solver_max_residual"] for f in frames)
