"""Neutral CSV tables and the `granfabric analyze` command, on the bundled data.

The command runs in this process (``main([...])`` with capsys) except where
the console script itself is the point: the exit code and the one-line
error of a real process, ``--traceback``, and what ``granfabric`` imports.
"""

import json
import pathlib
import subprocess
import sys

import numpy as np
import pytest

from granfabric import FormatError
from granfabric.io import read, read_contacts_csv, write_contacts_csv
from granfabric.testing import harmonic_contacts_2d

ROOT = pathlib.Path(__file__).resolve().parents[1]
SYN = ROOT / "reference_data" / "synthetic"
KEYS = [
    "p",
    "q",
    "q_over_p",
    "q_over_p_predicted",
    "a",
    "a_n",
    "a_t",
    "a_l",
    "theta_sigma",
    "theta_b",
    "theta_n",
    "theta_t",
    "n_contacts",
    "q_t_over_q",
]


def run_cli(*args):
    """The real command in a subprocess (exit code, stdout, stderr)."""
    # run outside the source tree, so that the installed package (with granfabric.adapters) is imported
    return subprocess.run(
        [sys.executable, "-m", "granfabric.cli", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=pathlib.Path(__file__).parent,
    )


def test_csv_round_trip_is_exact(tmp_path):
    cs = harmonic_contacts_2d(0.3, 0.2, 0.1, n=50, volume=3.5)
    path = tmp_path / "c.csv"
    write_contacts_csv(cs, path, metadata={"units": "SI"})
    fr = read(path)
    for f in ("id1", "id2", "branch", "normal", "force"):
        np.testing.assert_array_equal(getattr(fr.contacts, f), getattr(cs, f))
    assert fr.contacts.volume == 3.5 and fr.metadata["units"] == "SI"


def _write(tmp_path, text):
    p = tmp_path / "bad.csv"
    p.write_text(text)
    return p


HEAD = "# granfabric-contacts 1\n# dim: 2\n# volume: 1.0\nid1,id2,lx,ly,nx,ny,fx,fy\n"


@pytest.mark.parametrize(
    "body, match",
    [
        ("1,2,1,0,1,0,1,0\n1,3,1,0,1,x,1,0\n", r"bad.csv, line 6, column 'ny': non-numeric value 'x'"),
        ("1,2,1,0,1,0,1,0\n1,3,1,0,1,,1,0\n", r"bad.csv, line 6, column 'ny': empty or NaN value"),
        (
            "1,2,1,0,1,0,1,0\n1,3,1,0,0,0,1,0\n",
            r"bad.csv, line 6, column 'normal': normal: zero-length normal at contact 1",
        ),
        ("1,2,1,0,-1,0,1,0\n", r"bad.csv, line 5, column 'normal': normal: points from particle 2 to particle 1"),
    ],
)
def test_bad_rows_name_file_line_and_column(tmp_path, body, match):
    with pytest.raises(FormatError, match=match):
        read_contacts_csv(_write(tmp_path, HEAD + body))


def test_missing_column_and_contradictions(tmp_path):
    p = _write(tmp_path, "# granfabric-contacts 1\nid1,id2,lx,ly,nx,fx,fy\n1,2,1,0,1,1,0\n")
    with pytest.raises(FormatError, match=r"missing column.*ny"):
        read_contacts_csv(p)
    p = _write(tmp_path, HEAD + "1,2,1,0,1,0,1,0\n")
    with pytest.raises(FormatError, match="dim=3 given but the file says dim: 2"):
        read_contacts_csv(p, dim=3)
    with pytest.raises(FormatError, match="volume=2 given but the file says volume: 1"):
        read_contacts_csv(p, volume=2.0)
    other = tmp_path / "notes.txt"
    other.write_text("hello")
    with pytest.raises(FormatError, match=r"cannot tell the format.*pass format= one of csv"):
        read(other)


@pytest.mark.parametrize("dim", [2, 3])
def test_cli_json_matches_known_answers(dim, cli):
    out = cli("analyze", SYN / f"contacts_{dim}d.csv", "--json")
    assert out.returncode == 0, out.stderr
    got = json.loads(out.stdout)
    want = json.loads((SYN / f"contacts_{dim}d.expected.json").read_text())
    for k in KEYS:
        assert k in got
    for k in ("p", "q", "q_over_p", "q_over_p_predicted", "q_over_p_exact", "a", "a_n", "a_t", "n_contacts"):
        assert got[k] == pytest.approx(want[k], rel=1e-11, abs=1e-12), k
    if dim == 2:
        for k in ("theta_sigma", "theta_b", "theta_n", "theta_t"):
            assert got[k] == pytest.approx(want[k], abs=1e-10), k


def test_cli_table_and_errors(tmp_path, cli):
    out = cli("analyze", SYN / "contacts_2d.csv")
    assert out.returncode == 0 and "q_over_p_predicted" in out.stdout
    bad = _write(tmp_path, HEAD + "1,2,1,0,1,nan,1,0\n")
    for out in (run_cli("analyze", bad), cli("analyze", bad)):  # the real process, and in this one
        assert out.returncode == 2
        assert out.stderr.count("\n") == 1 and "Traceback" not in out.stderr
        assert "line 5" in out.stderr
    out = cli("analyze", SYN / "contacts_2d.csv", "--dim", "3")
    assert out.returncode == 2 and "--dim 3 given but the file says dim: 2" in out.stderr
    out = cli("analyze", tmp_path / "missing.csv")
    assert out.returncode == 2 and "No such file" in out.stderr
    out = cli("analyze", "--help")
    assert out.returncode == 0 and "examples:" in out.stdout


def test_cli_traceback_flag_shows_the_traceback(tmp_path):
    bad = _write(tmp_path, HEAD + "1,2,1,0,1,nan,1,0\n")
    out = run_cli("--traceback", "analyze", bad)
    assert out.returncode == 1  # the exception propagates out of the interpreter
    assert out.stderr.startswith("Traceback (most recent call last):")
    assert "granfabric.errors.FormatError: " in out.stderr and "line 5" in out.stderr
    assert "granfabric: error:" not in out.stderr


def test_console_script_and_lazy_imports():
    """The installed ``granfabric`` script runs; --help and analyze load no solver, matplotlib, sympy or tqdm.

    Nor does ``import granfabric.plot``.
    """
    script = pathlib.Path(sys.executable).with_name("granfabric")
    out = subprocess.run([script, "--help"], capture_output=True, text=True, cwd=pathlib.Path(__file__).parent)
    assert out.returncode == 0, out.stderr
    for cmd in ("analyze", "series", "plot", "derive", "simulate", "demo"):
        assert f"    {cmd} " in out.stdout, cmd
    code = (
        "import contextlib, io, sys\n"
        "from granfabric.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    try:\n"
        "        main(['--help'])\n"
        "    except SystemExit:\n"
        "        pass\n"
        f"    assert main(['analyze', {str(SYN / 'contacts_2d.csv')!r}, '--json']) == 0\n"
        "heavy = ('granfabric.nscd', 'granfabric.plot', 'granfabric.symbolic', 'matplotlib', 'sympy', 'tqdm')\n"
        "print(sorted(m for m in heavy if m in sys.modules))\n"
        "import granfabric.plot\n"  # the figures import matplotlib when they draw
        "print(sorted(m for m in ('matplotlib', 'sympy', 'tqdm') if m in sys.modules))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=pathlib.Path(__file__).parent
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.splitlines() == ["[]", "[]"]


def test_cli_derive(cli):
    out = cli("derive", "qp", "--dim", "2", "--exact")
    assert out.returncode == 0
    assert "q/p = (a + a_n + a_t)/(a*a_n + 2)" in out.stdout and r"\frac{a + a_{n} + a_{t}}{a a_{n} + 2}" in out.stdout
    out = cli("derive", "qp", "--dim", "3", "--json")
    assert json.loads(out.stdout)["q/p"]["text"] == "2*(a + a_n + a_t)/5"
    out = cli("derive", "qp", "--dim", "2", "--exact", "--seed-sign")
    assert "(a + a_n - a_t)/(a*a_n + 2)" in out.stdout
    out = cli("derive", "amax")
    assert "2*(z_max - z_min)/(z_max + z_min)" in out.stdout
    out = cli("derive", "qp", "--dim", "3", "--angles")
    assert out.returncode == 2 and out.stderr.strip() == "granfabric: error: --angles is 2D only"


def test_cli_xi_curve_and_weak_network_keys(cli):
    out = cli("analyze", SYN / "contacts_2d.csv", "--json", "--xi-curve", "--xi", "0.5,1,2,100")
    assert out.returncode == 0, out.stderr
    got = json.loads(out.stdout)
    curve = got["xi_curve"]
    for k in ("xi", "q_over_p", "a", "a_n", "a_t", "fraction"):
        assert len(curve[k]) == 4, k
    assert curve["xi"] == [0.5, 1.0, 2.0, 100.0]
    # the whole set: S(100) is every contact and q(100)/p is the total q/p
    assert curve["fraction"][-1] == 1.0 and curve["q_over_p"][-1] == pytest.approx(got["q_over_p"], rel=1e-12)
    for k in ("weak_fraction", "weak_p_share", "p_weak", "q_weak_over_p"):
        assert k in got
    assert got["weak_fraction"] == pytest.approx(curve["fraction"][1])
    out = cli("analyze", SYN / "contacts_2d.csv", "--xi", "1,x", "--xi-curve")
    assert out.returncode == 2 and "--xi expects comma-separated numbers" in out.stderr


def test_cli_series_on_a_multi_frame_lammps_dump(cli):
    lmp = ROOT / "reference_data" / "lammps"
    out = cli(
        "analyze",
        lmp / "shear3d_triclinic.atoms_frames.dump.gz",
        "--contacts",
        lmp / "shear3d_triclinic.contacts_frames.dump.gz",
        "--series",
        "-q",
        "--json",
    )
    assert out.returncode == 0, out.stderr
    rows = json.loads(out.stdout)["series"]
    assert [r["step"] for r in rows] == [100000, 120000, 140000, 160000]
    assert all(r["n_particles"] == 729 for r in rows)
    out = cli("analyze", SYN / "contacts_2d.csv", "--critical-state")
    assert out.returncode == 2 and "--critical-state needs --series" in out.stderr


def test_cli_series_subcommand_equals_analyze_series(cli):
    lmp = ROOT / "reference_data" / "lammps"
    args = (lmp / "biax2d.atoms_frames.dump.gz", "--contacts", lmp / "biax2d.contacts_frames.dump.gz", "-q", "--json")
    a = cli("series", *args)
    b = cli("analyze", *args, "--series")
    assert a.returncode == 0 and a.stdout == b.stdout
    assert len(json.loads(a.stdout)["series"]) >= 2


def test_cli_refuses_a_cut_table_and_an_endless_file(tmp_path, cli):
    """Issue 17: a table cut at a row boundary (with '# rows:') and /dev/zero give exit code 2 and one line."""
    from granfabric.io import read, write_contacts_csv

    full = tmp_path / "full.csv"
    write_contacts_csv(read(SYN / "contacts_2d.csv").contacts, full)
    lines = full.read_text().splitlines()
    cut = tmp_path / "cut.csv"
    cut.write_text("\n".join(lines[:-5]) + "\n")
    out = cli("analyze", cut)
    assert out.returncode == 2 and out.stderr.count("\n") == 1
    assert "cut.csv, line" in out.stderr and "the header says '# rows: 2000' but the table has 1995 rows" in out.stderr
    if pathlib.Path("/dev/zero").exists():
        out = cli("analyze", "/dev/zero", "--format", "csv")
        assert out.returncode == 2 and "/dev/zero, line 1: line longer than" in out.stderr


def test_series_refuses_one_frame_options_and_keeps_the_series_without_a_critical_state(capsys):
    from granfabric.cli import main

    lam = pathlib.Path(__file__).resolve().parents[1] / "reference_data" / "lammps"
    frames = [str(lam / "biax2d.atoms_frames.dump.gz"), "--contacts", str(lam / "biax2d.contacts_frames.dump.gz")]
    for flags in (["--step", "5"], ["--xi-curve"], ["--pdf", "log"]):
        assert main(["series", *frames, *flags]) == 2
        err = capsys.readouterr().err
        assert f"{flags[0]}: options for one frame, not for the series of every frame" in err
    assert main(["series", *frames, "--critical-state", "-q", "--json"]) == 0  # 4 frames: no window
    out, err = capsys.readouterr()
    d = json.loads(out)
    assert len(d["series"]) == 4
    assert d["critical_state"]["found"] is False and "need at least 10" in d["critical_state"]["reason"]
    assert "granfabric: no critical state: critical state: 4 rows" in err
    assert main(["series", *frames, "--critical-state", "--tol", "1.5"]) == 2
    assert "--tol must be in (0, 1), got 1.5" in capsys.readouterr().err
