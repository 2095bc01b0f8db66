"""``ContactDynamics(..., solver="hybrid")``: NLGS sweeps handing over to APGD when they stall.

Where the sweeps meet LMGC90's test before the stall detector fires, the
hybrid is ``solver="nlgs"`` bit for bit (positions, velocities, impulses and
every StepInfo field but the new ones, which say so).  On the hyperstatic
frictional 40-sphere packing of tests/test_nscd_contact_laws.py (mu = 0.5,
2 N_c / N > 4) the sweeps alone stall above a natural-map residual of 1e-4
within a 2,000-sweep budget (4.9e-4 when written); the hybrid hands over and
reaches it within the same budget, and the solution satisfies
Signorini-Coulomb and the momentum balance.
"""

import copy
import importlib.util
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("numba")
pytest.importorskip("scipy")

from granfabric.nscd import ContactDynamics, NSCDError, StepInfo
from granfabric.nscd import _hybrid as H
from granfabric.nscd.cell import Cell
from granfabric.nscd.protocols import box_walls, random_packing

_spec = importlib.util.spec_from_file_location(
    "_contact_law_checks", Path(__file__).resolve().parent / "test_nscd_contact_laws.py"
)
LAWS = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(LAWS)

TOL = 1e-4
CAP = 2000


def _sim(n=40, seed=3, **kw):
    rng = np.random.default_rng(seed)
    x, r, lo, hi = random_packing(n, 3, rng, spacing=1.0, size_ratio=1.5)
    opts = {
        "dt": 0.02,
        "gravity": [0.0, 0.0, -50.0],
        "mu": 0.5,
        "alert": 0.25,
        "tol": 1e-2,
        "max_iter": 1000,
        "rng": rng,
    }
    opts.update(kw)
    return ContactDynamics(x, r, walls=box_walls(lo, hi, mu_wall=0.5), **opts)


@pytest.fixture(scope="module")
def settled():
    sim = _sim()
    sim.run(150, on_nonconvergence="ignore")
    return sim


def _one_step(base, solver, tol=TOL, cap=CAP, **attrs):
    sim = copy.deepcopy(base)
    sim.solver, sim.tol, sim.max_iter = solver, tol, cap
    for k, v in attrs.items():
        setattr(sim, k, v)
    return sim, sim.step()


@pytest.fixture(scope="module")
def hybrid_step(settled):
    return _one_step(settled, "hybrid")


@pytest.mark.parametrize("check_every, min_iter", [(1, 1), (3, 7), (64, 1), (1, 120)])
def test_hybrid_is_nlgs_bit_for_bit_where_the_sweeps_converge(check_every, min_iter):
    runs = {}
    for solver in ("nlgs", "hybrid"):
        sim = _sim(tol=1e-3, max_iter=5000, check_every=check_every, min_iter=min_iter, solver=solver)
        sim.run(30, on_nonconvergence="ignore")
        runs[solver] = sim
    a, b = runs["nlgs"], runs["hybrid"]
    assert all(s.apgd_iterations == 0 and s.finished_by == "nlgs" for s in b.history)  # never handed over
    assert max(s.iterations for s in a.history) > 2 * H.look_every(check_every)  # several chunks were run
    for name in ("x", "v", "w", "P", "c1", "c2"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert a.history == b.history  # every field, the new ones included
    assert all(s.nlgs_sweeps == s.iterations for s in a.history)
    assert np.array_equal(a.rng.random(3), b.rng.random(3))  # the same draws


def test_sweeps_alone_do_not_reach_the_tolerance(settled):
    _, info = _one_step(settled, "nlgs")
    assert info.capped and info.iterations == CAP
    assert info.residual > 2 * TOL


def test_hybrid_reaches_it_within_the_same_budget(hybrid_step):
    sim, info = hybrid_step
    assert info.converged and not info.capped
    assert info.finished_by == "apgd"
    assert info.residual <= TOL
    assert info.nlgs_sweeps >= sim.stall_sweeps and info.apgd_iterations > 0
    assert info.iterations == info.nlgs_sweeps + info.apgd_iterations <= CAP
    assert info.nlgs_sweeps % H.look_every(sim.check_every) == 0
    assert 2 * info.n_active / sim.n_particles > 4.0  # hyperstatic
    # the LMGC90 measures compare Gauss-Seidel sweeps: not defined for APGD's impulses
    assert np.isnan([info.quad_dv, info.quad_dvr, info.mean_dvor, info.maxm_dv, info.maxm_dvr]).all()


def test_hybrid_solution_satisfies_the_contact_laws(hybrid_step):
    LAWS.check_signorini_coulomb(hybrid_step[0], rel_eps=10 * TOL)
    LAWS.check_momentum_balance(hybrid_step[0])


def test_a_larger_stall_span_hands_over_later(settled):
    _, early = _one_step(settled, "hybrid", stall_sweeps=200)
    _, late = _one_step(settled, "hybrid", stall_sweeps=1000)
    assert early.nlgs_sweeps < late.nlgs_sweeps
    assert early.residual <= TOL


def test_the_budget_bounds_sweeps_and_iterations_together(settled):
    _, info = _one_step(settled, "hybrid", tol=1e-9, cap=1500)
    assert info.capped and info.iterations == 1500
    assert info.nlgs_sweeps + info.apgd_iterations == 1500 and info.apgd_iterations > 0
    assert np.isfinite(info.residual) and info.residual > 1e-9


def test_step_records_of_the_other_solvers(settled):
    _, a = _one_step(settled, "nlgs", tol=1e-2)
    assert (a.finished_by, a.nlgs_sweeps, a.apgd_iterations) == ("nlgs", a.iterations, 0)
    _, b = _one_step(settled, "apgd", tol=1e-3)
    assert (b.finished_by, b.nlgs_sweeps, b.apgd_iterations) == ("apgd", 0, b.iterations)
    assert StepInfo(1, 0, 0, 0, True, 0, 0, 0, 0, 0, 0).finished_by == "nlgs"


def test_hybrid_with_cohesion(settled):
    sim = copy.deepcopy(settled)
    sim.set_cohesion(0.5, cohesion_range=1e-3)
    sim.solver, sim.tol, sim.max_iter = "hybrid", TOL, 4 * CAP
    info = sim.step()
    assert info.converged and info.residual <= TOL
    assert info.finished_by == "apgd"
    assert (np.einsum("ij,ij->i", sim.P, sim.normal) < 0).any()  # tension is carried


def test_hybrid_with_no_contacts():
    sim = ContactDynamics([[0.0, 0, 0], [5.0, 0, 0]], [0.5, 0.5], dt=0.01, solver="hybrid")
    info = sim.step()
    assert info.converged and (info.finished_by, info.iterations) == ("nlgs", 0)


@pytest.mark.parametrize(
    "kw, match",
    [
        ({"solver": "auto"}, r"^solver must be 'nlgs', 'apgd' or 'hybrid', got 'auto'$"),
        ({"stall_sweeps": 0}, r"^stall_sweeps must be an integer >= 1, got 0$"),
        ({"stall_sweeps": 2.5}, r"^stall_sweeps must be an integer >= 1, got 2\.5$"),
        ({"stall_sweeps": True}, r"^stall_sweeps must be an integer >= 1, got True$"),
        ({"stall_drop": 1.0}, r"^stall_drop must lie in \(0, 1\), got 1\.0$"),
        ({"stall_drop": 0}, r"^stall_drop must lie in \(0, 1\), got 0$"),
        ({"stall_drop": "half"}, r"^stall_drop: expected a number, got 'half'$"),
    ],
)
def test_bad_options_are_refused(kw, match):
    with pytest.raises(NSCDError, match=match):
        ContactDynamics([[0.0, 0, 0]], [0.5], dt=0.01, **kw)


def test_hybrid_is_refused_in_a_periodic_cell():
    cell = Cell(np.eye(3) * 4.0)
    with pytest.raises(
        NSCDError,
        match=r"^solver='hybrid' is not available in a periodic cell: its APGD stage has no cell servo or mean "
        r"flow; use 'nlgs'$",
    ):
        ContactDynamics([[1.0, 1, 1]], [0.5], dt=0.01, cell=cell, solver="hybrid")


def test_solver_and_stall_settings_are_checked_when_set():
    """Setting them after construction is checked as in the constructor.

    It was not: a periodic simulation set to 'hybrid' ran NLGS without a word, and any string was taken.
    """
    import pickle

    sim = ContactDynamics([[0.0, 0, 0]], [0.5], dt=0.01)
    sim.solver = "hybrid"
    sim.stall_sweeps, sim.stall_drop = 200, 0.25
    assert (sim.solver, sim.stall_sweeps, sim.stall_drop) == ("hybrid", 200, 0.25)
    with pytest.raises(NSCDError, match=r"^solver must be 'nlgs', 'apgd' or 'hybrid', got 'cg'$"):
        sim.solver = "cg"
    with pytest.raises(NSCDError, match=r"^stall_sweeps must be an integer >= 1, got 0$"):
        sim.stall_sweeps = 0
    with pytest.raises(NSCDError, match=r"^stall_drop must lie in \(0, 1\), got 1\.0$"):
        sim.stall_drop = 1.0
    assert (sim.solver, sim.stall_sweeps, sim.stall_drop) == ("hybrid", 200, 0.25)
    back = pickle.loads(pickle.dumps(sim))
    assert (back.solver, back.stall_sweeps, back.stall_drop) == ("hybrid", 200, 0.25)
    # a simulation pickled before these were properties (plain attributes; no stall settings yet)
    state = dict(sim.__dict__)
    for name in ("_solver", "_stall_sweeps", "_stall_drop"):
        state.pop(name)
    state["solver"] = "apgd"
    old = ContactDynamics.__new__(ContactDynamics)
    old.__setstate__(state)
    assert (old.solver, old.stall_sweeps, old.stall_drop) == ("apgd", 500, 0.5)
    periodic = ContactDynamics([[1.0, 1, 1]], [0.5], dt=0.01, cell=Cell(np.eye(3) * 4.0))
    with pytest.raises(NSCDError, match=r"^solver='hybrid' is not available in a periodic cell"):
        periodic.solver = "hybrid"
    with pytest.raises(NSCDError, match=r"^solver='apgd' is not available in a periodic cell"):
        periodic.solver = "apgd"
    assert periodic.solver == "nlgs"
