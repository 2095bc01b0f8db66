"""The alternative contact solver ``ContactDynamics(..., solver="apgd")`` against NLGS.

On the hyperstatic frictional packing of tests/test_nscd_contact_laws.py
(40 spheres settled under gravity in a box, mu = 0.5, 2 N_c / N > 4) one
step is solved by APGD to a natural-map residual of ``TOL``: every
contact then satisfies Signorini-Coulomb to ``10 TOL |q|`` and every
sphere's momentum balance holds (the checks of that file).  Frictionless,
where the velocities of the solution are unique, APGD and NLGS agree.
The solve is deterministic and leaves the random generator alone; the
Delassus product through the body resultants is the assembled ``W``.
"""

import copy
import importlib.util
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("numba")
pytest.importorskip("scipy")

from granfabric.nscd import ContactDynamics, NSCDError, frame_from_state
from granfabric.nscd import _apgd as A
from granfabric.nscd.delassus import delassus_problem
from granfabric.nscd.protocols import box_walls, random_packing

_spec = importlib.util.spec_from_file_location(
    "_contact_law_checks", Path(__file__).resolve().parent / "test_nscd_contact_laws.py"
)
LAWS = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(LAWS)

TOL = 1e-5


def _packing(mu, d=3, n=40, seed=3):
    rng = np.random.default_rng(seed)
    x, r, lo, hi = random_packing(n, d, rng, spacing=1.0, size_ratio=1.5)
    g = np.zeros(d)
    g[-1] = -50.0
    sim = ContactDynamics(
        x,
        r,
        dt=0.02,
        walls=box_walls(lo, hi, mu_wall=mu),
        gravity=g,
        mu=mu,
        alert=0.25,
        tol=1e-2,
        max_iter=1000,
        rng=rng,
    )
    sim.run(150, on_nonconvergence="ignore")
    return sim


@pytest.fixture(scope="module")
def frictional():
    return _packing(0.5)


@pytest.fixture(scope="module")
def apgd_step(frictional):
    sim = copy.deepcopy(frictional)
    sim.solver, sim.tol, sim.max_iter = "apgd", TOL, 200_000
    info = sim.step()
    return sim, info


def test_apgd_converges_on_a_hyperstatic_packing(apgd_step):
    sim, info = apgd_step
    assert info.converged and not info.capped and info.iterations < sim.max_iter
    assert info.residual <= TOL
    assert 2 * info.n_active / sim.n_particles > 4.0
    r = delassus_problem(sim)[3]
    R = r.reshape(-1, 3)
    assert np.linalg.norm(R[:, 1:]) > 0.1 * np.linalg.norm(R[:, 0])  # friction carries load
    # the LMGC90 measures compare Gauss-Seidel sweeps: not defined here
    assert np.isnan([info.quad_dv, info.quad_dvr, info.mean_dvor, info.maxm_dv, info.maxm_dvr]).all()
    assert frame_from_state(sim).metadata["solver_residual"] == info.residual


def test_apgd_solution_satisfies_signorini_coulomb(apgd_step):
    LAWS.check_signorini_coulomb(apgd_step[0], 10 * TOL)


def test_apgd_momentum_balance(apgd_step):
    LAWS.check_momentum_balance(apgd_step[0])


def test_apgd_is_reproducible_and_leaves_the_rng_alone(frictional, apgd_step):
    sim = copy.deepcopy(frictional)
    sim.solver, sim.tol, sim.max_iter = "apgd", 1e-3, 100_000
    state = copy.deepcopy(sim.rng.bit_generator.state)
    a = copy.deepcopy(sim)
    ia, ib = a.step(), sim.step()
    assert ia.iterations == ib.iterations and np.array_equal(a.P, sim.P) and np.array_equal(a.v, sim.v)
    assert sim.rng.bit_generator.state == state


@pytest.mark.parametrize("d", [2, 3])
def test_frictionless_apgd_agrees_with_nlgs(d):
    base = _packing(0.0, d=d, n=40 if d == 2 else 30, seed=4)
    out = {}
    for solver, tol in (("nlgs", 1e-9), ("apgd", 1e-9)):
        sim = copy.deepcopy(base)
        sim.solver, sim.tol, sim.max_iter = solver, tol, 1_000_000
        info = sim.step()
        assert info.converged and info.residual < 1e-7
        out[solver] = sim
    a, b = out["apgd"], out["nlgs"]
    scale = np.abs(b.v).max() + np.abs(b.w).max() * b.r.max()
    # frictionless: the velocities of the solution are unique (strictly convex in M^-1/2 H P)
    np.testing.assert_allclose(a.v, b.v, rtol=0, atol=1e-5 * scale)
    np.testing.assert_allclose(a.w * a.r[:, None], b.w * b.r[:, None], rtol=0, atol=1e-5 * scale)
    # (the impulses are not: a chain squeezed between two fixed walls is a self-stress)


@pytest.mark.parametrize("d", [2, 3])
def test_delassus_product_is_the_assembled_operator(d, frictional):
    sim = frictional if d == 3 else _packing(0.5, d=2, n=30, seed=5)
    W = delassus_problem(sim)[0]
    nrm = sim.normal
    rng = np.random.default_rng(0)
    X = rng.standard_normal(nrm.shape)
    nm = sim._free.wall_normal
    imw = sim._free.imw
    out = np.empty_like(X)
    A.delassus_apply(
        d, sim.c1, sim.c2, nrm, sim._r1, sim._r2, sim.im, sim.ii, imw, nm, X,
        np.empty_like(sim.v), np.empty_like(sim.w), np.empty_like(imw), out,
    )  # fmt: skip
    if d == 2:
        basis = np.stack([nrm, np.column_stack((-nrm[:, 1], nrm[:, 0]))], axis=1)
    else:
        basis = np.stack([nrm, *LAWS._tangents(nrm)], axis=1)
    loc = np.einsum("kij,kj->ki", basis, X).ravel()
    np.testing.assert_allclose(
        np.einsum("kij,kj->ki", basis, out).ravel(), W @ loc, rtol=0, atol=1e-12 * np.abs(W @ loc).max()
    )


def test_apgd_cap_is_reported(frictional):
    sim = copy.deepcopy(frictional)
    sim.solver, sim.tol, sim.max_iter, sim.check_every = "apgd", 1e-12, 7, 3
    info = sim.step()
    assert info.capped and info.iterations == 7 and info.residual > 1e-12


def test_unknown_solver_is_refused():
    with pytest.raises(NSCDError, match=r"^solver must be 'nlgs', 'apgd' or 'hybrid', got 'cg'$"):
        ContactDynamics([[0.0, 0.0, 0.0]], [1.0], dt=0.1, solver="cg")


def test_cone_projection_and_residual_match_the_reference():
    from granfabric.nscd.delassus import natural_residual

    rng = np.random.default_rng(2)
    n = 200
    nrm = rng.standard_normal((n, 3))
    nrm /= np.linalg.norm(nrm, axis=1)[:, None]
    mu = np.where(np.arange(n) % 3 == 0, 0.0, rng.uniform(0.1, 1.0, n))
    P = rng.standard_normal((n, 3))
    P[::4] = -nrm[::4]  # purely normal and negative: not in the cone, also for mu = 0
    u = rng.standard_normal((n, 3))
    assert A.natural_map_residual(3, nrm, u, P, mu) == pytest.approx(natural_residual(nrm, u, P, mu, 0.0), rel=1e-12)
    out = np.empty((1, 3))
    A._project_cone(3, nrm, 0, 0.0, -nrm[:1], out, 0)
    assert (out == 0).all()
