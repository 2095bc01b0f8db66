"""Time series: one row per frame, streaming, parallel, critical-state detection."""

import gc
import weakref

import numpy as np
import pandas as pd
import pytest

from granfabric.contacts import Cell, ContactSet, Frame, Particles, Walls
from granfabric.errors import InsufficientDataError
from granfabric.series import SERIES_COLUMNS, analyze_series, critical_state, frame_row
from granfabric.testing import harmonic_contacts_2d


def _frame(i, n=300, seed=0, a=None):
    rng = np.random.default_rng(seed + i)
    a = 0.3 * (1 - np.exp(-i / 3)) if a is None else a
    c = harmonic_contacts_2d(a, 0.2, 0.05, n=n, rng=rng)
    # a ring-free id layout: contacts i -> i + n; add a closed chain so nobody is a rattler
    ids = np.arange(2 * n)
    parts = Particles(ids, np.zeros((2 * n, 2)), radius=np.full(2 * n, 0.5))
    cell = Cell([[30.0 * (1 - 0.01 * i), 0.0], [0.0, 30.0 * (1 + 0.005 * i)]], periodic=(True, True))
    return Frame(
        c.with_volume(cell.volume), particles=parts, cell=cell, step=10 * i, time=0.1 * i, metadata={"mu_s": 0.3}
    )


def test_rows_and_columns():
    frames = [_frame(i) for i in range(5)]
    df = analyze_series(frames, progress=False)
    assert list(df.columns) == [*SERIES_COLUMNS, "notes"]
    assert len(df) == 5 and df.attrs["dim"] == 2
    assert list(df["step"]) == [0, 10, 20, 30, 40]
    assert df["strain_q"].iloc[0] == 0.0 and np.all(np.diff(df["strain_q"]) > 0)
    # exact cell strains: L_x shrinks, L_y grows; eps_v = ln(V0/V)
    v = np.array([f.cell.volume for f in frames])
    np.testing.assert_allclose(df["strain_v"], np.log(v[0] / v))
    np.testing.assert_allclose(df["solid_fraction"], 600 * np.pi * 0.25 / v)
    row = frame_row(frames[2])
    assert df["q_over_p"].iloc[2] == pytest.approx(row["q_over_p"])
    assert df["sliding_fraction"].notna().all()
    assert (df["rattler_fraction"] == 1.0).all()  # isolated pairs: everyone is a rattler


def test_walls_strain():
    frames = []
    for i in range(3):
        c = harmonic_contacts_2d(0.1, 0.1, 0.0, n=50)
        h = 10.0 * (1 - 0.1 * i)
        w = Walls(
            ["bottom", "top", "left", "right"],
            [[0, 0], [0, h], [0, 0], [10.0, 0]],
            [[0, 1.0], [0, -1.0], [1.0, 0], [-1.0, 0]],
        )
        frames.append(Frame(c, walls=w, step=i))
    df = analyze_series(frames, progress=False)
    np.testing.assert_allclose(df["strain_v"], [0, np.log(1 / 0.9), np.log(1 / 0.8)])
    np.testing.assert_allclose(df["strain_q"], df["strain_v"])  # only the vertical extent changes


class _Counted:
    """A lazy reader that records how many of its frames are still alive."""

    def __init__(self, k):
        self.k, self.alive, self.peak = k, 0, 0

    def _gone(self):
        self.alive -= 1

    def __iter__(self):
        for i in range(self.k):
            f = _frame(i, n=100)
            self.alive += 1
            self.peak = max(self.peak, self.alive)
            weakref.finalize(f, self._gone)
            yield f
            del f
            gc.collect()


def test_streaming_bounded_memory():
    reader = _Counted(12)
    df = analyze_series(reader, progress=False)
    assert len(df) == 12
    assert reader.peak <= 2


def test_progress_bar_can_be_on(capsys):
    analyze_series([_frame(0), _frame(1)], progress=True)
    assert "frames" in capsys.readouterr().err


def test_process_pool_gives_the_same_table():
    frames = [_frame(i, n=150) for i in range(6)]
    serial = analyze_series(frames, progress=False)
    par = analyze_series(iter(frames), progress=False, processes=2, max_in_flight=3)
    pd.testing.assert_frame_equal(serial, par)


def test_dask_local_cluster_on_loopback():
    distributed = pytest.importorskip("distributed")
    frames = [_frame(i, n=100) for i in range(4)]
    serial = analyze_series(frames, progress=False)
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        par = analyze_series(frames, progress=False, client=client)
    pd.testing.assert_frame_equal(serial, par)


def test_errors_raise_or_nan():
    empty = Frame(ContactSet.empty(2, volume=1.0), step=7)
    with pytest.raises(InsufficientDataError, match="frame step 7"):
        analyze_series([empty], progress=False)
    df = analyze_series([empty, _frame(1)], progress=False, errors="nan")
    assert np.isnan(df["q_over_p"].iloc[0]) and "empty" in df["notes"].iloc[0]
    assert df["q_over_p"].notna().iloc[1]
    with pytest.raises(InsufficientDataError, match="no frames"):
        analyze_series([], progress=False)
    with pytest.raises(TypeError, match="expected Frame"):
        analyze_series([1], progress=False)


# ---------------------------------------------------------------- critical state
def _synthetic(n=400, noise=0.004, seed=0, plateau=True):
    rng = np.random.default_rng(seed)
    eps = np.linspace(0, 0.5, n)
    if plateau:
        qp = 0.28 * (1 - np.exp(-eps / 0.04)) + 0.1 * np.exp(-eps / 0.02)
        z = 3.35 + 0.4 * np.exp(-eps / 0.05)
    else:
        qp = 0.1 + 0.5 * eps
        z = 3.35 + 0.4 * np.exp(-eps / 0.05)
    df = pd.DataFrame(
        {
            "strain_q": eps,
            "q_over_p": qp + noise * rng.standard_normal(n),
            "z": z + 10 * noise * rng.standard_normal(n),
            "solid_fraction": 0.82 - 0.02 * (1 - np.exp(-eps / 0.05)) + noise * rng.standard_normal(n) / 4,
            "a": 0.24 * (1 - np.exp(-eps / 0.05)) + noise * rng.standard_normal(n),
            "a_n": 0.3 + noise * rng.standard_normal(n),
            "a_t": 0.06 + noise * rng.standard_normal(n),
        }
    )
    df.attrs["dim"] = 2
    return df


def test_critical_state_finds_the_plateau():
    df = _synthetic()
    cs = critical_state(df)
    assert cs.tested == ("q_over_p", "z", "solid_fraction")
    assert 0.1 < cs.start_strain < 0.35
    assert cs.q_over_p_c == pytest.approx(0.28, abs=0.003)
    assert cs.z_c == pytest.approx(3.35, abs=0.02)
    assert cs.a_c == pytest.approx(0.24, abs=0.01)
    assert cs.mu_c == pytest.approx(np.tan(np.arcsin(0.28)), abs=0.005)
    assert cs.stds["q_over_p"] == pytest.approx(0.004, rel=0.25)
    assert {"mean", "std"} == set(cs.to_dataframe().columns)
    d = cs.to_dict()
    assert d["z_c"] == cs.z_c and "a_nc" in d


def test_critical_state_refuses_a_drifting_series():
    with pytest.raises(InsufficientDataError, match=r"no stationary window.*'q_over_p' drifts"):
        critical_state(_synthetic(plateau=False))
    with pytest.raises(InsufficientDataError, match="rows, need at least"):
        critical_state(_synthetic(n=3))
    with pytest.raises(KeyError, match="no column 'nope'"):
        critical_state(_synthetic(), columns=["nope"])
