"""Bootstrap intervals: agreement with analyze(), coverage of known truths, seeds, errors."""

import pathlib

import numpy as np
import pandas as pd
import pytest

from granfabric import ContactSet, InsufficientDataError, MissingFieldError
from granfabric.analysis import analyze
from granfabric.io import iter_frames, read
from granfabric.networks import coordination
from granfabric.series import CriticalState
from granfabric.testing import harmonic_contacts_2d, harmonic_contacts_3d
from granfabric.uncertainty import (
    QUANTITIES,
    block_bootstrap_mean,
    bootstrap,
    bootstrap_series,
    critical_state_intervals,
)

LAMMPS = pathlib.Path(__file__).resolve().parents[1] / "reference_data" / "lammps"


@pytest.fixture(scope="module")
def biax():
    return read(LAMMPS / "biax2d.atoms_full.dump.gz", contacts=LAMMPS / "biax2d.contacts_full.dump.gz")


@pytest.fixture(scope="module")
def shear3d():
    return read(
        LAMMPS / "shear3d_triclinic.atoms_full.dump.gz", contacts=LAMMPS / "shear3d_triclinic.contacts_full.dump.gz"
    )


@pytest.mark.parametrize("case", ["biax", "shear3d"])
@pytest.mark.parametrize("method", ["exact", "linear"])
def test_full_sample_estimates_equal_analyze(case, method, request):
    frame = request.getfixturevalue(case)
    res = bootstrap(frame, n_boot=50, seed=0, method=method)
    ref = analyze(frame.contacts, method=method).to_dict()
    assert list(res.estimates) == list(QUANTITIES)
    for k, v in res.estimates.items():
        want = coordination(frame).z if k == "z" else ref[k]
        assert v == pytest.approx(want, rel=1e-10, abs=1e-12), k
        lo, hi = res.intervals[k]
        assert lo <= hi
    # the intervals bracket the estimate on these real packings
    for k in ("p", "q_over_p", "a", "a_n", "z"):
        lo, hi = res.intervals[k]
        assert lo < res.estimates[k] < hi, k


def test_reproducible_with_a_seed(biax):
    r1 = bootstrap(biax, n_boot=100, seed=42)
    r2 = bootstrap(biax, n_boot=100, seed=42)
    r3 = bootstrap(biax, n_boot=100, seed=43)
    assert r1.intervals == r2.intervals
    np.testing.assert_array_equal(r1.replicates["a"], r2.replicates["a"])
    assert r1.intervals["a"] != r3.intervals["a"]
    d = r1.to_dict()
    assert set(d["intervals"]) == set(QUANTITIES) and d["n_boot"] == 100 and d["seed"] == 42
    df = r1.to_dataframe()
    assert list(df.columns) == ["estimate", "lo", "hi", "std"] and df.loc["p", "lo"] == r1.intervals["p"][0]


def test_interval_width_shrinks_like_one_over_sqrt_n():
    rng = np.random.default_rng(3)
    w = []
    for n in (1000, 16000):
        r = bootstrap(harmonic_contacts_2d(0.3, 0.4, 0.1, n=n, rng=rng), n_boot=300, seed=1)
        w.append(r.intervals["a"][1] - r.intervals["a"][0])
    assert w[0] / w[1] == pytest.approx(4.0, rel=0.25)


def test_coverage_on_synthetic_sets_with_known_parameters():
    """The 95 % intervals contain the true a, a_n, a_t, p and q/p in about 95 % of seeded repetitions."""
    a, a_n, a_t, n = 0.3, 0.4, 0.1, 600
    truth = {
        "a": a,
        "a_n": a_n,
        "a_t": a_t,
        "p": n * (1 + a * a_n / 2) / 2,
        "q_over_p": (a + a_n + a_t) / (2 + a * a_n),
    }
    rng = np.random.default_rng(2024)
    reps = 200
    hits = dict.fromkeys(truth, 0)
    for r in range(reps):
        cs = harmonic_contacts_2d(a, a_n, a_t, n=n, rng=rng)
        res = bootstrap(cs, n_boot=200, seed=r)
        for k, v in truth.items():
            lo, hi = res.intervals[k]
            hits[k] += lo <= v <= hi
    cover = {k: h / reps for k, h in hits.items()}
    # binomial sd of the coverage at 95 %: 1.5 %; percentile intervals of magnitudes are slightly biased
    for k, c in cover.items():
        assert 0.88 <= c <= 0.995, (k, cover)


def test_3d_coverage_of_a_quick():
    rng = np.random.default_rng(7)
    hits = 0
    reps = 60
    for r in range(reps):
        cs = harmonic_contacts_3d(0.3, 0.3, 0.1, n=1500, rng=rng)
        lo, hi = bootstrap(cs, n_boot=150, seed=r).intervals["a"]
        hits += lo <= 0.3 <= hi
    assert hits / reps >= 0.83


def test_errors_on_empty_and_missing_input(biax):
    with pytest.raises(InsufficientDataError, match="empty"):
        bootstrap(ContactSet.empty(2, volume=1.0))
    c = biax.contacts
    with pytest.raises(MissingFieldError, match="force"):
        bootstrap(ContactSet(c.id1, c.id2, c.branch, c.normal, normal_force=c.f_n, volume=1.0))
    with pytest.raises(MissingFieldError, match="volume"):
        bootstrap(ContactSet(c.id1, c.id2, c.branch, c.normal, c.force))
    with pytest.raises(ValueError, match="n_boot"):
        bootstrap(c, n_boot=1)
    with pytest.raises(ValueError, match="confidence"):
        bootstrap(c, confidence=95)
    with pytest.raises(InsufficientDataError, match="at least 2"):
        block_bootstrap_mean([1.0])
    with pytest.raises(InsufficientDataError, match="missing"):
        block_bootstrap_mean([1.0, np.nan, 2.0])


def test_block_bootstrap_covers_the_mean_of_a_correlated_series():
    """AR(1) with phi = 0.6: blocks keep the nominal coverage where the i.i.d. bootstrap falls short."""
    rng = np.random.default_rng(11)
    T, reps, phi = 300, 200, 0.6
    hit_block = hit_iid = 0
    for r in range(reps):
        e = rng.standard_normal(T)
        x = np.empty(T)
        x[0] = e[0] / np.sqrt(1 - phi**2)
        for t in range(1, T):  # a 300-step recursion per repetition: cheap
            x[t] = phi * x[t - 1] + e[t]
        lo, hi = block_bootstrap_mean(x, block=12, n_boot=300, seed=r).intervals["mean"]
        hit_block += lo <= 0 <= hi
        lo, hi = block_bootstrap_mean(x, block=1, n_boot=300, seed=r).intervals["mean"]
        hit_iid += lo <= 0 <= hi
    assert hit_block / reps >= 0.85
    assert hit_iid / reps < hit_block / reps


def test_critical_state_intervals_match_the_window_means():
    rng = np.random.default_rng(5)
    n = 60
    df = pd.DataFrame(
        {
            "strain_q": np.linspace(0, 1, n),
            "q_over_p": 0.25 + 0.01 * rng.standard_normal(n),
            "z": 3.9 + 0.02 * rng.standard_normal(n),
            "a": 0.2 + 0.01 * rng.standard_normal(n),
        }
    )
    df.attrs["dim"] = 2
    cs = CriticalState(20, n, 1 / 3, n - 20, ("q_over_p",), 0.02, {}, {})
    res = critical_state_intervals(df, cs, n_boot=400, seed=0)
    assert set(res.intervals) == {"q_over_p", "mu", "z", "a"}
    assert res.estimates["z"] == pytest.approx(df["z"].iloc[20:].mean())
    assert res.estimates["mu"] == pytest.approx(np.tan(np.arcsin(df["q_over_p"].iloc[20:])).mean())
    lo, hi = res.intervals["q_over_p"]
    assert lo < 0.25 < hi and hi - lo < 0.02
    assert res.scheme == "blocks of 3 frames"
    with pytest.raises(KeyError, match="solid_fraction"):
        critical_state_intervals(df, cs, columns=["solid_fraction"])


def test_bootstrap_series_bands():
    frames = list(
        iter_frames(LAMMPS / "biax2d.atoms_frames.dump.gz", contacts=LAMMPS / "biax2d.contacts_frames.dump.gz")
    )
    bs = bootstrap_series(frames, n_boot=50, seed=1)
    assert list(bs["frame"]) == [0, 1, 2, 3]
    assert (bs["q_over_p_lo"] < bs["q_over_p_hi"]).all() and (bs["z_lo"] <= bs["z_hi"]).all()
    pd.testing.assert_frame_equal(bs, bootstrap_series(frames, n_boot=50, seed=1))
    with pytest.raises(ValueError, match="unknown"):
        bootstrap_series(frames, quantities=["phi"])
