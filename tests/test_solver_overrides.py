"""The shear tests' contact-solver settings (``SolverOverrides``): keywords, frames, CLI (issue 15).

``solver``, ``tol``, ``max_iter`` and ``sweep_check_every`` of
:class:`~granfabric.nscd.protocols.ShearSettings` and
:class:`~granfabric.nscd.protocols.SimpleShearSettings` replace the prepared
sample's solver settings from the first step of the shear; the frames record
what ran.
"""

import copy

import numpy as np
import pytest

pytest.importorskip("numba")

from granfabric.errors import NSCDError
from granfabric.nscd.protocols import (
    ShearSettings,
    SimpleShearSettings,
    SolverOverrides,
    biaxial,
    compact,
    compact_periodic,
    periodic_biaxial,
    simple_shear,
    triaxial,
)


@pytest.fixture(scope="module")
def prep3():
    return compact(30, 3, route="loose", rng=np.random.default_rng(4), max_steps=300, on_nonconvergence="ignore")


@pytest.fixture(scope="module")
def prep_periodic():
    return compact_periodic(24, 2, rng=np.random.default_rng(3), max_steps=300, on_nonconvergence="ignore")


@pytest.mark.parametrize(
    "kw, match",
    [
        ({"solver": "gs"}, "solver must be 'nlgs', 'hybrid' or 'apgd', got 'gs'"),
        ({"tol": 0.0}, "tol must be a positive number, got 0.0"),
        ({"tol": float("nan")}, "tol must be a positive number, got nan"),
        ({"tol": "1e-4"}, "tol must be a positive number, got '1e-4'"),
        ({"tol": True}, "tol must be a positive number, got True"),
        ({"max_iter": 0}, "max_iter"),
        ({"sweep_check_every": 0}, "sweep_check_every"),
        ({"max_iter": 2.5}, "max_iter"),
    ],
)
@pytest.mark.parametrize("cls", [ShearSettings, SimpleShearSettings, SolverOverrides])
def test_bad_solver_settings_are_refused_on_construction(cls, kw, match):
    with pytest.raises(NSCDError, match=match.replace("(", r"\(").replace(")", r"\)")):
        cls(**kw)


def test_solver_fields_are_keyword_only_and_keep_the_positional_order():
    assert ShearSettings(2.0).sigma3 == 2.0 and ShearSettings(2.0).solver is None
    assert SimpleShearSettings(3.0).sigma_n == 3.0
    with pytest.raises(TypeError):
        SolverOverrides("hybrid")


def test_triaxial_applies_the_overrides_and_the_frames_record_them(prep3):
    prep = copy.deepcopy(prep3)
    frames = list(
        triaxial(
            prep, solver="hybrid", tol=5e-4, max_iter=300, sweep_check_every=5, max_steps=4, every=2,
            inertial=1e-2, on_nonconvergence="ignore",
        )
    )  # fmt: skip
    sim = prep.sim
    assert (sim.solver, sim.tol, sim.max_iter, sim.check_every) == ("hybrid", 5e-4, 300, 5)
    m = frames[-1].metadata
    assert (m["solver"], m["tol"], m["max_iter"], m["check_every"]) == ("hybrid", 5e-4, 300, 5)
    assert m["solver_finished_by"] in ("nlgs", "apgd")
    assert 0.0 <= m["solver_apgd_share"] <= 1.0
    assert all(i.iterations <= 300 for i in sim.history[-4:])


def test_apgd_steps_are_counted_in_the_frames(prep3):
    prep = copy.deepcopy(prep3)
    frames = list(triaxial(prep, solver="apgd", max_iter=200, max_steps=3, every=3, inertial=1e-2,
                           on_nonconvergence="ignore"))  # fmt: skip
    m = frames[-1].metadata
    assert m["solver"] == "apgd" and m["solver_apgd_share"] == 1.0 and m["solver_finished_by"] == "apgd"


def test_a_numpy_tolerance_is_a_number():
    assert ShearSettings(tol=np.float32(1e-3)).tol == np.float32(1e-3)


def test_without_overrides_the_prepared_settings_stay(prep3):
    prep = copy.deepcopy(prep3)
    before = prep.sim.solver, prep.sim.tol, prep.sim.max_iter, prep.sim.check_every
    frames = list(triaxial(prep, max_steps=2, every=1, inertial=1e-2, on_nonconvergence="ignore"))
    assert (prep.sim.solver, prep.sim.tol, prep.sim.max_iter, prep.sim.check_every) == before
    m = frames[-1].metadata
    assert (m["solver"], m["max_iter"], m["check_every"], m["solver_apgd_share"]) == ("nlgs", before[2], 1, 0.0)


def test_sweep_check_every_only_delays_the_stop(prep3):
    """Testing every K sweeps changes no sweep: the same iterates, stopped at the first tested sweep that passes.

    So never before the sweep where testing every sweep stops, and on a
    multiple of K (the same random order: the same rng state).
    """
    a, b = copy.deepcopy(prep3), copy.deepcopy(prep3)
    for prep, k in ((a, 1), (b, 10)):
        list(
            triaxial(
                prep, max_steps=1, every=1, inertial=1e-2, tol=1e-3, max_iter=20000, sweep_check_every=k,
                on_nonconvergence="ignore",
            )
        )  # fmt: skip
    first_a, first_b = a.sim.history[-1], b.sim.history[-1]
    assert first_a.converged and first_b.converged
    assert first_a.iterations <= first_b.iterations and first_b.iterations % 10 == 0


def test_a_solver_the_sample_cannot_run_is_refused_on_the_call(prep_periodic):
    with pytest.raises(NSCDError, match="not available in a periodic cell"):
        periodic_biaxial(prep_periodic, solver="hybrid")  # on the call, before any frame
    with pytest.raises(NSCDError, match="not available in a periodic cell"):
        simple_shear(prep_periodic, solver="apgd")
    pent = compact(20, 2, shape="pentagon", rng=np.random.default_rng(2), max_steps=200, on_nonconvergence="ignore")
    with pytest.raises(NSCDError, match="not available for polygons"):
        biaxial(pent, solver="hybrid")
    frames = list(biaxial(pent, max_iter=77, max_steps=1, every=1, on_nonconvergence="ignore"))
    assert pent.sim.max_iter == 77 and frames[-1].metadata["solver"] == "nlgs"


def test_periodic_biaxial_applies_the_nlgs_settings(prep_periodic):
    prep = copy.deepcopy(prep_periodic)
    frames = list(periodic_biaxial(prep, max_iter=321, sweep_check_every=4, tol=3e-4, max_steps=2, every=1))
    assert (prep.sim.max_iter, prep.sim.check_every, prep.sim.tol) == (321, 4, 3e-4)
    assert frames[-1].metadata["max_iter"] == 321 and frames[-1].metadata["check_every"] == 4


def test_simple_shear_applies_the_nlgs_settings(prep_periodic):
    prep = copy.deepcopy(prep_periodic)
    frames = list(simple_shear(prep, max_iter=123, sweep_check_every=3, tol=2e-4, max_steps=2, every=1))
    assert (prep.sim.max_iter, prep.sim.check_every, prep.sim.tol) == (123, 3, 2e-4)
    assert frames[-1].metadata["max_iter"] == 123


@pytest.mark.parametrize(
    "args, match",
    [
        (["triaxial", "--tol", "0"], "--tol must be a finite number > 0, got 0.0"),
        (["triaxial", "--tol", "inf"], "--tol must be a finite number > 0, got inf"),
        (["triaxial", "--max-iter", "0"], "--max-iter must be >= 1, got 0"),
        (["triaxial", "--sweep-check-every", "0"], "--sweep-check-every must be >= 1, got 0"),
        (["triaxial", "--periodic", "--solver", "hybrid"], "--solver hybrid is not available in a periodic cell"),
        (["shear", "--solver", "apgd"], "--solver apgd is not available in a periodic cell"),
        (["biaxial", "--shape", "pentagon", "--solver", "hybrid"], "--solver hybrid is not available for polygons"),
    ],
)
def test_cli_solver_options_are_checked_before_the_run(tmp_path, cli, args, match):
    r = cli("simulate", *args, "-o", tmp_path / "x")
    assert r.returncode == 2, r.stderr
    assert r.stderr.count("\n") == 1 and match in r.stderr
    assert not (tmp_path / "x").exists()


def test_simulate_helpers_take_only_a_solver_overrides():
    from granfabric.cli._simulation import simulate_triaxial
    from granfabric.errors import InputTypeError

    with pytest.raises(InputTypeError, match="solver_settings must be a SolverOverrides, got ShearSettings"):
        next(simulate_triaxial(8, solver_settings=ShearSettings(sigma3=2.0)))


def test_cli_runs_the_shear_with_the_solver_asked(tmp_path, cli):
    from granfabric.io import iter_frames

    out = tmp_path / "tri"
    r = cli(
        "simulate", "triaxial", "--n", 20, "--max-steps", 4, "--every", 2, "--inertial", 1e-2, "--route", "loose",
        "--solver", "hybrid", "--max-iter", 250, "--sweep-check-every", 5, "--tol", 3e-4, "-q", "-o", out,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr
    m = list(iter_frames(out))[-1].metadata
    assert (m["solver"], m["max_iter"], m["check_every"], m["tol"]) == ("hybrid", 250, 5, 3e-4)
