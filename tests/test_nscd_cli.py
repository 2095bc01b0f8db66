"""`granfabric simulate` and `granfabric demo` (tiny sizes), and the simulation generators they use.

The commands run in this process (``main([...])`` with capsys); one bad
input of ``demo`` goes through a real process (from the tests directory) for
its exit code and one-line message.
"""

import json
import os
import pathlib
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

pytest.importorskip("numba")

HERE = pathlib.Path(__file__).resolve().parent


def run_cli(*args):
    """The real command in a subprocess (exit code, stdout, stderr)."""
    env = dict(os.environ, MPLBACKEND="Agg")
    return subprocess.run(
        [sys.executable, "-m", "granfabric.cli", *map(str, args)], capture_output=True, text=True, env=env, cwd=HERE
    )


def test_simulate_biaxial_writes_nscd_frames(tmp_path, cli):
    from granfabric.io import iter_frames, read

    out = tmp_path / "run"
    r = cli(
        "simulate", "biaxial", "--n", 30, "--strain", 0.01, "--every", 20, "--inertial", 1e-2, "--seed", 3, "-o", out
    )
    assert r.returncode == 0, r.stderr
    assert "% strain" not in r.stderr and "\r" not in r.stderr  # no progress bar into a file (not a terminal)
    assert "frames in" in r.stdout and "axial strain 0.01" in r.stdout
    files = sorted(out.glob("frame_*.npz"))
    frames = list(iter_frames(out))
    assert len(frames) == len(files) >= 2
    assert read(files[-1], "nscd").metadata["test"] == "biaxial"
    m = frames[-1].metadata
    assert m["axial_strain"] >= 0.01 and m["mu_s"] == 0.5 and m["preparation_static"] is True
    # the series' strain_q starts at its first frame; strain_test is the test's own, from the prepared state
    from granfabric.series import analyze_series

    df = analyze_series(frames, errors="nan", progress=False)
    assert df["strain_q"].iloc[0] == 0.0
    assert (
        df["strain_test"].iloc[0] == pytest.approx(frames[0].metadata["axial_strain"]) and df["strain_test"].iloc[0] > 0
    )
    assert df["strain_test"].iloc[-1] == pytest.approx(m["axial_strain"])


def test_simulate_quiet_and_triaxial(tmp_path, cli):
    out = tmp_path / "tri"
    r = cli(
        "simulate",
        "triaxial",
        "--n",
        20,
        "--strain",
        0.002,
        "--every",
        10,
        "--inertial",
        1e-2,
        "--max-steps",
        40,
        "--route",
        "loose",
        "-q",
        "-o",
        out,
    )
    assert r.returncode == 0, r.stderr
    assert r.stderr == ""
    from granfabric.io import iter_frames

    frames = list(iter_frames(out))
    assert frames and frames[-1].dim == 3 and frames[-1].metadata["test"] == "triaxial"


@pytest.mark.parametrize(
    "args, match",
    [
        (["--strain", "2"], "--strain must lie in (0, 1)"),
        (["--n", "2"], "--n must be at least 4"),
        (["--inertial", "0"], "--inertial must be positive"),
        (["--every", "0"], "--every must be a positive"),
        (["--mu-s", "-1"], "--mu-s must be >= 0"),
    ],
)
def test_simulate_bad_input_is_one_line_exit_2(tmp_path, args, match, cli):
    r = cli("simulate", "biaxial", "-o", tmp_path / "x", *args)
    assert r.returncode == 2
    assert r.stderr.count("\n") == 1 and match in r.stderr and r.stderr.startswith("granfabric: error:")
    assert not (tmp_path / "x").exists()


def test_demo_writes_figures_and_table(tmp_path, cli):
    out = tmp_path / "demo"
    r = cli("demo", "-o", out, "--n", 40, "--strain", 0.03, "--every", 10, "--inertial", 5e-3, "-q")
    assert r.returncode == 0, r.stderr
    assert "demo: 40 disks" in r.stdout and "q/p =" in r.stdout and "1/2(a + a_n + a_t)" in r.stdout
    assert ("critical state from" in r.stdout) or ("no critical-state window" in r.stdout)
    for name in ("series", "xi", "network", "states", "force_pdf", "rose"):
        assert (out / f"{name}.png").read_bytes()[:4] == b"\x89PNG"
    s = json.loads((out / "summary.json").read_text())
    assert s["n"] == 40 and s["preparation_static"] is True and s["frames"] >= 2
    assert s["q_over_p"] > 0
    # the states figure's domain is the envelope of the run's own path, not an assumed z_min = 3
    series = pd.read_csv(out / "series.csv")
    z, a = series["z_nonrattler"].to_numpy(float), np.abs(series["a"].to_numpy(float))
    ok = np.isfinite(z) & np.isfinite(a)
    st = s["accessible_states"]
    assert st["z_min"] == pytest.approx(np.min(z[ok] * (1 - a[ok] / 2)))
    assert st["z_max"] == pytest.approx(np.max(z[ok] * (1 + a[ok] / 2)))
    assert (out / "summary.csv").read_text().startswith("quantity,measured,seed")
    assert (out / "series.csv").exists() and list((out / "frames").glob("frame_*.npz"))


def test_demo_bad_input(tmp_path):
    r = run_cli("demo", "-o", tmp_path / "d", "--strain", "0")
    assert r.returncode == 2 and r.stderr.count("\n") == 1


# ------------------------------------------------------ granfabric.cli._simulation
def test_simulate_biaxial_streams_frames_and_calls_progress(tmp_path):
    from granfabric.cli._simulation import simulate_biaxial
    from granfabric.series import analyze_series

    seen = []
    gen = simulate_biaxial(
        30,
        max_strain=0.006,
        every=15,
        inertial=1e-2,
        seed=1,
        progress=seen.append,
        output=None,
        on_nonconvergence="ignore",
    )
    df = analyze_series(gen, errors="nan", progress=False)
    assert len(seen) == len(df) >= 2
    assert seen[-1].metadata["axial_strain"] >= 0.006
    assert not list(tmp_path.iterdir())  # nothing written without output
    assert np.all(np.diff([f.metadata["axial_strain"] for f in seen]) > 0)


def test_simulate_triaxial_writes_when_asked(tmp_path):
    from granfabric.cli._simulation import simulate_triaxial
    from granfabric.nscd import read_frames

    frames = list(
        simulate_triaxial(
            20,
            max_strain=0.002,
            every=20,
            inertial=1e-2,
            max_steps=40,
            seed=2,
            output=tmp_path,
            on_nonconvergence="ignore",
        )
    )
    back = list(read_frames(tmp_path))
    assert len(back) == len(frames) and back[-1].step == frames[-1].step


def test_tqdm_progress_callback():
    import io
    from types import SimpleNamespace

    from granfabric.cli._simulation import tqdm_progress

    sink = io.StringIO()
    cb = tqdm_progress(0.1, file=sink, disable=False)
    meta = {
        "axial_strain": 0.05,
        "q_over_p_walls": 0.3,
        "solver_mean_iterations": 12.0,
        "solver_unconverged_steps": 0,
        "inertial_number": 1e-3,
    }
    cb(SimpleNamespace(metadata=meta))
    assert cb.bar.n == pytest.approx(5.0)
    cb(SimpleNamespace(metadata={**meta, "axial_strain": 0.2}))  # past the end: clamped
    assert cb.bar.n == pytest.approx(10.0)
    cb.bar.close()
    assert "q_p=0.300" in sink.getvalue() and "it=12" in sink.getvalue()


def test_tqdm_progress_is_off_on_a_non_terminal():
    import io

    from granfabric.cli._simulation import tqdm_progress

    cb = tqdm_progress(0.1, file=io.StringIO())
    assert cb.bar.disable


def test_simulate_refuses_a_folder_with_another_runs_frames(tmp_path, cli):
    out = tmp_path / "run"
    args = ("simulate", "biaxial", "--n", 20, "--strain", 0.005, "--every", 20, "--inertial", 2e-2, "-q", "-o", out)
    assert cli(*args).returncode == 0
    n = len(list(out.glob("frame_*.npz")))
    r = cli(*args)
    assert r.returncode == 2 and "already holds" in r.stderr and "--overwrite" in r.stderr
    r = cli(*args, "--overwrite")
    assert r.returncode == 0 and len(list(out.glob("frame_*.npz"))) == n
