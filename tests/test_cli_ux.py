"""The command line without surprises (issue 16).

Refused values name the flag, undefined values are not printed as zeros,
error hints speak in flags, compressed and laid-out-wrong files are named,
defaults are shown in ``--help``.

The command runs in this process (``main([...])`` with capsys).
"""

import json
import pathlib
import types

import numpy as np
import pytest

from granfabric import ContactSet, Frame, InsufficientDataError
from granfabric.series import analyze_series

ROOT = pathlib.Path(__file__).resolve().parents[1]
SYN = ROOT / "reference_data" / "synthetic"
LAM = ROOT / "reference_data" / "lammps"


# ------------------------------------------------------------- item 5: undefined values
@pytest.mark.parametrize("grid, bad", [("-1,0,1", "-1, 0"), ("0", "0"), ("1,nan", "nan")])
def test_xi_grid_refuses_non_positive_thresholds(cli, grid, bad):
    r = cli("analyze", SYN / "contacts_2d.csv", "--xi-curve", f"--xi={grid}")
    assert r.returncode == 2
    assert "--xi thresholds must be positive" in r.stderr and f"got {bad}" in r.stderr
    assert r.stdout == ""


def test_plot_network_xi_refuses_non_positive(cli, tmp_path):
    r = cli("plot", "network", SYN / "contacts_2d.csv", "--xi", "0", "-o", tmp_path / "n.png")
    assert r.returncode == 2
    assert "argument --xi: must be a positive finite number, got '0'" in r.stderr


def test_xi_curve_prints_undefined_anisotropies_as_null(cli):
    # default grid starts at xi = 0: S(0) is empty, its anisotropies are undefined, not 0
    r = cli("analyze", SYN / "contacts_2d.csv", "--xi-curve", "--json")
    assert r.returncode == 0, r.stderr
    c = json.loads(r.stdout)["xi_curve"]
    assert c["xi"][0] == 0.0 and c["defined"][0] is False
    assert c["a"][0] is None and c["a_n"][0] is None and c["theta_b"][0] is None
    assert c["q_over_p"][0] == 0.0  # a partial stress of an empty subnetwork is zero, and defined
    assert c["defined"][-1] is True and c["a"][-1] is not None
    r = cli("analyze", SYN / "contacts_2d.csv", "--xi-curve")
    assert r.returncode == 0
    rows = r.stdout.split("[xi_curve]")[1].strip().splitlines()
    at = next(i for i, row in enumerate(rows) if row.split()[0] == "xi")
    first = dict(zip(rows[at].split(), rows[at + 1].split(), strict=True))
    assert first["a"] == "-" and first["fraction"] == "0"


def test_series_row_of_a_force_free_frame_records_the_reason():
    # all forces zero: the stress tensor is zero, its invariants undefined (not theta_sigma = pi/2)
    dead = ContactSet([0, 1], [1, 2], [[1.0, 0.0], [0.0, 1.0]], [[1.0, 0.0], [0.0, 1.0]], np.zeros((2, 2)), volume=4.0)
    live = ContactSet(
        [0, 1], [1, 2], [[1.0, 0.0], [0.0, 1.0]], [[1.0, 0.0], [0.0, 1.0]], [[2.0, 0.0], [0.0, 1.0]], volume=4.0
    )
    df = analyze_series([Frame(dead, step=3), Frame(live, step=4)], progress=False, errors="nan")
    assert np.isnan(df["p"].iloc[0]) and np.isnan(df["q_over_p"].iloc[0])
    assert "the stress tensor is zero" in df["notes"].iloc[0]
    assert df["p"].iloc[1] == pytest.approx(0.375)
    with pytest.raises(InsufficientDataError, match=r"frame step 3.*the stress tensor is zero"):
        analyze_series([Frame(dead, step=3)], progress=False)


# ------------------------------------------------------------- item 3: hints in flags
@pytest.mark.parametrize(
    "python, cli_text",
    [
        (
            "x.txt: cannot tell the format from the content or the name; pass format= one of csv, nscd",
            "x.txt: cannot tell the format from the content or the name; give --format, one of csv, nscd",
        ),
        (
            "missing field 'volume': the stress split needs it (pass volume= when building the contact set)",
            "missing field 'volume': the stress split needs it (give --volume: the control volume, an area in 2D (YADE "
            "with six walls: --volume walls))",
        ),
        ("read as 2D but contact forces have a z component; pass dim=3", "... give --dim 3"),
        ("pass mu_s= or give a Frame", "give --mu-s or give a Frame"),
        ("pass spheres= the exportSpheres file", "give --map spheres=FILE the exportSpheres file"),
        ("(and cell= in a periodic scene)", "(and cell= in a periodic scene)"),  # no "pass": unchanged
        ("pass first_id= the id", "pass first_id= the id"),  # no flag: unchanged
        ("expected 2000 rows", "expected 2000 rows"),
        ("dim=3 given but the file says dim: 2", "--dim 3 given but the file says dim: 2"),
        ("method='bogus' is not known", "method='bogus' is not known"),  # a quoted repr: left alone
        ("volume=1e-3 is too small", "--volume 1e-3 is too small"),
        ("volume='walls' needs six walls", "--volume walls needs six walls"),
        ("this one as contacts=", "this one as --contacts"),
        ("in ContactSet(N=3, dim=2, volume=1.0)", "in ContactSet(N=3, dim=2, volume=1.0)"),  # a repr: left alone
    ],
)
def test_cli_wording_names_the_flags(python, cli_text):
    from granfabric.cli._common import cli_wording

    got = cli_wording(python)
    if cli_text.startswith("... "):
        assert got.endswith(cli_text[4:]) and "dim=" not in got
    else:
        assert got == cli_text


def _neutral(tmp_path, name="c.csv"):
    from granfabric.io import read, write_contacts_csv

    path = tmp_path / name
    write_contacts_csv(read(SYN / "contacts_2d.csv").contacts, path)
    return path


def test_errors_under_the_cli_name_flags_files_and_missing_parts(cli, tmp_path):
    src = _neutral(tmp_path).read_text()
    (tmp_path / "novol.csv").write_text("".join(ln for ln in src.splitlines(True) if not ln.startswith("# volume")))
    r = cli("analyze", tmp_path / "novol.csv")
    assert r.returncode == 2 and "give --volume: the control volume" in r.stderr and "volume=" not in r.stderr
    (tmp_path / "x.txt").write_text("hello\n")
    r = cli("analyze", tmp_path / "x.txt")
    assert "give --format, one of csv, lammps-dump" in r.stderr and "format=" not in r.stderr
    # a header without rows: the file and the missing part, not "the contact set is empty"
    head = [ln for ln in src.splitlines(True) if ln.startswith("#") and not ln.startswith("# rows")]
    head.append(next(ln for ln in src.splitlines(True) if not ln.startswith("#")))
    (tmp_path / "head.csv").write_text("".join(head))
    r = cli("analyze", tmp_path / "head.csv")
    assert r.returncode == 2
    assert f"{tmp_path / 'head.csv'}: no contact rows (the header is there, the table below it is empty)" in r.stderr
    # an atom dump without --contacts
    r = cli("analyze", LAM / "biax2d.atoms_full.dump.gz")
    assert r.returncode == 2
    assert "biax2d.atoms_full.dump.gz: 900 particles and no contacts" in r.stderr
    assert "give the contact file (its dump local) with --contacts" in r.stderr
    # a directory that is not a run directory
    (tmp_path / "empty").mkdir()
    r = cli("analyze", tmp_path / "empty")
    assert (
        "empty: cannot tell the format: a directory without frame_*.npz files; give a contact file, or a run directory"
        in r.stderr
    )
    # a truncated gzip: the compressed stream, not "line 1"
    import gzip

    data = gzip.compress(src.encode())
    (tmp_path / "cut.csv.gz").write_bytes(data[: len(data) // 2])
    r = cli("analyze", tmp_path / "cut.csv.gz")
    assert r.returncode == 2 and "corrupt or truncated compressed data" in r.stderr and "line 1" not in r.stderr


def test_analyze_dir_says_which_frame_it_took(cli, tmp_path):
    from granfabric.adapters.nscd import write_frames

    from granfabric.io import read

    c = read(SYN / "contacts_2d.csv").contacts
    d = tmp_path / "run"
    list(write_frames([Frame(c, step=s) for s in (10, 20, 30)], d))
    r = cli("analyze", d, "--json")
    assert r.returncode == 0, r.stderr
    assert "holds 3 frames; analysing the first, step 10 (frame_" in r.stderr
    assert json.loads(r.stdout)["n_contacts"] == len(c)
    r = cli("analyze", d, "--step", "20", "--json")
    assert "holds 3 frames; analysing --step 20, step 20;" in r.stderr


# ------------------------------------------------------------- files
@pytest.mark.parametrize("suffix, opener", [(".gz", "gzip"), (".bz2", "bz2"), (".xz", "lzma")])
def test_compressed_neutral_table_reads_like_a_plain_one(tmp_path, cli, suffix, opener):
    import importlib

    from granfabric.io import read

    plain = _neutral(tmp_path)
    packed = tmp_path / f"c.csv{suffix}"
    packed.write_bytes(importlib.import_module(opener).compress(plain.read_bytes()))
    a, b = read(plain).contacts, read(packed).contacts
    np.testing.assert_array_equal(a.force, b.force)
    np.testing.assert_array_equal(a.branch, b.branch)
    assert a.volume == b.volume
    assert cli("analyze", packed, "--json").stdout == cli("analyze", plain, "--json").stdout


def _shifted_dump(tmp_path, case):
    """The fixture's contact dump as if written by ``pair/local dist force fx fy fz p1 p2 p3 p4``."""
    import gzip

    out, rows = [], False
    for ln in gzip.open(LAM / f"{case}.contacts_full.dump.gz", "rt").read().splitlines():
        if ln.startswith("ITEM: ENTRIES"):
            out.append("ITEM: ENTRIES index c_pp[1] c_pp[2] " + " ".join(f"c_pl[{k}]" for k in range(1, 10)))
            rows = True
            continue
        rows = rows and not ln.startswith("ITEM:")
        if rows:
            v = ln.split()
            v.insert(4, repr(float(np.linalg.norm(np.array(v[4:7], float)))))
            ln = " ".join(v)
        out.append(ln)
    path = tmp_path / f"{case}.shifted.dump"
    path.write_text("\n".join(out) + "\n")
    return path


def test_lammps_recipe_map_on_other_keywords_is_refused(tmp_path, cli):
    from granfabric import FormatError
    from granfabric.io import read

    atoms = LAM / "shear3d_triclinic.atoms_full.dump.gz"
    shifted = _shifted_dump(tmp_path, "shear3d_triclinic")
    with pytest.raises(FormatError, match=r"normal force is not parallel to the branch vector .* in 1996 of 1996 "
                       r"contacts \(columns force_normal=c_pl\[2\],c_pl\[3\],c_pl\[4\]\)"):  # fmt: skip
        read(atoms, contacts=shifted)
    r = cli("analyze", atoms, "--contacts", shifted)
    assert r.returncode == 2 and "give --map KEY=COLUMN for what each column means" in r.stderr
    # the right map reads it, and a normal_force column is checked against |f.n|
    good = {"id1": "c_pp[1]", "id2": "c_pp[2]", "force_on": "id1"}
    good |= {"force_normal": ("c_pl[3]", "c_pl[4]", "c_pl[5]"), "force_tangential": ("c_pl[6]", "c_pl[7]", "c_pl[8]")}
    ref = read(atoms, contacts=LAM / "shear3d_triclinic.contacts_full.dump.gz").contacts
    got = read(atoms, contacts=shifted, normal_force="c_pl[2]", **good).contacts
    np.testing.assert_allclose(got.force, ref.force, rtol=1e-12, atol=1e-9)
    with pytest.raises(FormatError, match=r"\|f\.n\| of the mapped force differs from the normal_force column"):
        read(atoms, contacts=shifted, normal_force="c_pl[1]", **good)


def test_lammps_contact_between_atoms_that_do_not_touch_is_refused():
    from granfabric.adapters._dump import ROUNDING_TOLERANCE, TOUCH_TOLERANCE, check_touching

    from granfabric import FormatError
    from granfabric.contacts import Cell

    block = types.SimpleNamespace(path="c.dump", first_line=10)
    cell = Cell(np.diag([10.0, 10.0, 10.0]), origin=np.array([-5.0, 0.0, 0.0]))  # largest coordinate 10
    branch = np.array([[1.0, 0.0, 0.0], [0.0, 3.0, 0.0]])  # the second pair is 3 apart, r1 + r2 = 1
    radius = np.array([0.5, 0.5, 0.5])
    pair = (np.array([0, 1]), np.array([1, 2]))
    with pytest.raises(FormatError, match=r"c\.dump, line 11: the atoms of 1 of 2 contacts do not touch: \|l\| = 3 > "
                       r"r1 \+ r2 = 1 at the first \(tolerance 0\.001 \(r1 \+ r2\) \+ 2e-05 of the box's largest "
                       r"coordinate\); the hint"):  # fmt: skip
        check_touching(block, branch, radius, pair, cell, "the hint")
    reach = 1.0 * (1 + TOUCH_TOLERANCE) + ROUNDING_TOLERANCE * 10.0
    branch[1, 1] = reach  # on the bound: accepted
    check_touching(block, branch, radius, pair, cell, "the hint")
    branch[1, 1] = np.nextafter(reach, 2) * (1 + 1e-12)
    with pytest.raises(FormatError, match="do not touch"):
        check_touching(block, branch, radius, pair, cell, "the hint")
    branch[1, 1] = np.nan
    with pytest.raises(FormatError, match="do not touch"):
        check_touching(block, branch, radius, pair, cell, "the hint")
    check_touching(block, branch, None, pair, cell, "no radii: nothing to check")


def test_lammps_2d_misread_names_the_map(tmp_path):
    from granfabric import FormatError
    from granfabric.io import read

    shifted = _shifted_dump(tmp_path, "biax2d")
    with pytest.raises(FormatError, match="pass dim=3 if the sample is 3D, else the column map does not fit"):
        read(LAM / "biax2d.atoms_full.dump.gz", contacts=shifted)


def test_liggghts_dump_without_format_names_the_format(cli):
    from granfabric import FormatError
    from granfabric.io import read

    lig = ROOT / "reference_data" / "liggghts"
    pair = (lig / "oedo3d_walls.atoms_full.dump.gz", lig / "oedo3d_walls.contacts_full.dump.gz")
    with pytest.raises(FormatError, match=r"line 9: the 22 columns c_pgl\[1\]\.\.c_pgl\[22\] are one compute's, as "
                       r"LIGGGHTS' compute pair/gran/local writes them .*pass format='liggghts-dump'"):  # fmt: skip
        read(pair[0], contacts=pair[1])
    r = cli("analyze", pair[0], "--contacts", pair[1])
    assert r.returncode == 2 and "give --format liggghts-dump (and --map keywords=KW,..." in r.stderr
    assert "c_pp[1]' in this dump" not in r.stderr
    assert cli("analyze", pair[0], "--contacts", pair[1], "--format", "liggghts-dump").returncode == 0


# ------------------------------------------------------------- item 9: --help
def _subparser(name):
    import argparse

    from granfabric.cli.main import build_parser

    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices[name]


@pytest.mark.parametrize("name", ["analyze", "series", "plot"])
def test_help_shows_every_default_and_the_formats(name, cli):
    from granfabric.cli._common import FORMAT_NAMES
    from granfabric.io import FORMATS

    assert list(FORMAT_NAMES) == sorted(FORMATS)
    p = _subparser(name)
    for a in p._actions:
        if a.help in (None, "==SUPPRESS==") or a.dest in ("help", "traceback") or not a.option_strings:
            continue
        if a.default not in (None, False, []) or a.nargs == 0:
            if a.nargs == 0 and a.default is False:
                continue  # a switch: off unless given
            assert "default" in a.help, f"{name} {a.option_strings}: {a.help!r}"
    r = cli(name, "--help")
    text = " ".join(r.stdout.split())
    assert (
        "one of csv, lammps-dump, liggghts-dump, nscd, yade, yade-interactions, yade-text, yade-vtk, yade-vtu" in text
    )
    assert "(default: exact)" in text or name == "plot"


# ------------------------------------------------------------- item 10: figures
@pytest.fixture(scope="module")
def biax():
    from granfabric.io import read

    return read(LAM / "biax2d.atoms_full.dump.gz", contacts=LAM / "biax2d.contacts_full.dump.gz")


def test_force_pdf_log_panel_fits_stay_within_the_data(biax):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from granfabric import plot
    from granfabric.networks import force_pdf

    c = biax.contacts
    f = c.force.copy()
    f[::20] *= 1e-12  # rattler-like forces near zero, as a rigid-contact solver gives
    c = ContactSet(c.id1, c.id2, c.branch, c.normal, f, volume=c.volume)
    fig = plot.force_pdf_figure(c, bins=30)
    lin, log = fig.axes
    ref = force_pdf(c, scale="log", bins=30)
    ok = ref.counts > 0
    d = ref.density[ok]
    lo, hi = log.get_ylim()
    assert lo == pytest.approx(d.min() / 3) and hi == pytest.approx(d.max() * 3)
    weak = next(ln for ln in log.lines if "weak" in ln.get_label())
    assert weak.get_xdata().min() == pytest.approx(ref.edges[:-1][ok][0])
    alpha = force_pdf(c, scale="linear", bins=30).weak_exponent
    lin_label = next(t.get_text() for t in lin.get_legend().get_texts() if t.get_text().startswith("weak"))
    assert f"= {alpha:.3g}" in lin_label and "uniform" in lin_label  # the same alpha as the log panel
    assert "below the mean" in lin.get_legend().get_title().get_text()
    plt.close(fig)


def test_rose_ticks_and_legend_and_network_legend_outside(biax):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from granfabric import plot

    for kind in ("P", "fn", "ft"):
        ax = plot.rose(biax.contacts, kind=kind)
        labels = [t.get_text() for t in ax.get_legend().get_texts()]
        assert any(lb.startswith("harmonic fit, $a") for lb in labels) and "bins" in labels
        ax.figure.canvas.draw()
        ticks = [t for t in ax.yaxis.get_majorticklocs() if t > 0]
        assert 1 <= len(ticks) <= 3 and 0.0 not in ax.yaxis.get_majorticklocs()
        plt.close(ax.figure)
    from granfabric.testing import harmonic_contacts_3d

    ax = plot.rose(harmonic_contacts_3d(0.2, 0.1, 0.05), kind="P", bins=12)
    assert any("3D harmonic form" in t.get_text() for t in ax.get_legend().get_texts())
    plt.close(ax.figure)
    ax = plot.force_network(biax)
    ax.figure.canvas.draw()
    leg = ax.get_legend().get_window_extent()
    assert leg.x0 >= ax.get_window_extent().x1  # to the right of the sample, not over it
    plt.close(ax.figure)


# ------------------------------------------------------------- item 4: the walled YADE example
def test_walled_yade_scene_from_the_command_line(cli, tmp_path):
    import granfabric
    from granfabric.stress import invariants, love_weber_stress

    yade = ROOT / "reference_data" / "yade"
    files = (yade / "walls3d_triax.interactions.txt.gz", "--bodies", yade / "walls3d_triax.bodies.txt.gz")
    r = cli("analyze", *files, "--volume", "walls", "--json")
    assert r.returncode == 0, r.stderr
    got = json.loads(r.stdout)
    box = granfabric.read(files[0], bodies=files[2], volume="walls")
    inv = invariants(love_weber_stress(box.contacts, wall_contacts=box.wall_contacts))
    assert got["n_wall_contacts"] == len(box.wall_contacts) == 273
    assert got["p_walls"] == pytest.approx(inv.p, rel=1e-12) and got["q_over_p_walls"] == pytest.approx(inv.q_over_p)
    assert got["p"] < got["p_walls"]  # the particle-particle sum alone falls short by the boundary layer
    r = cli("analyze", *files)
    assert r.returncode == 2 and "(YADE with six walls: --volume walls)" in r.stderr
    r = cli("analyze", SYN / "contacts_2d.csv", "--volume", "walls")
    assert r.returncode == 2 and "--volume walls is the box between the six walls of a YADE scene" in r.stderr
    r = cli("analyze", SYN / "contacts_2d.csv", "--volume", "-1")
    assert r.returncode == 2 and "argument --volume: must be a positive finite number or 'walls', got '-1'" in r.stderr


# ------------------------------------------------------------- item 8 (the CLI part): progress
def test_progress_only_on_a_terminal_and_not_under_tqdm_disable(monkeypatch, cli, tmp_path):
    import sys

    from granfabric.adapters.nscd import write_frames

    from granfabric.cli._common import frame_total, show_progress
    from granfabric.io import read

    args = types.SimpleNamespace(quiet=False)
    monkeypatch.delenv("TQDM_DISABLE", raising=False)
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)
    assert show_progress(args) is True
    monkeypatch.setenv("TQDM_DISABLE", "1")
    assert show_progress(args) is False
    monkeypatch.setenv("TQDM_DISABLE", "0")
    assert show_progress(args) is True
    assert show_progress(types.SimpleNamespace(quiet=True)) is False
    monkeypatch.setattr(sys.stderr, "isatty", lambda: False, raising=False)
    assert show_progress(args) is False
    c = read(SYN / "contacts_2d.csv").contacts
    d = tmp_path / "run"
    list(write_frames([Frame(c, step=s) for s in (1, 2)], d))
    assert frame_total(str(d)) == 2 and frame_total(str(SYN / "contacts_2d.csv")) is None
    r = cli("series", d)  # stderr is not a terminal here: no bar, no carriage returns
    assert r.returncode == 0 and "\r" not in r.stderr and "frames:" not in r.stderr
    assert len(r.stdout.strip().splitlines()) == 3


def test_yade_vtk_contact_point_file_is_named_and_interactions_take_map_options(cli, tmp_path):
    cps = "# vtk DataFile Version 3.0.\ncomment\nASCII\n\nDATASET POLYDATA\nPOINTS 2 double\n0 0 0\n1 1 1\n"
    cps += "\nPOINT_DATA 2\nVECTORS normal double\n1 0 0\n0 1 0\n"
    (tmp_path / "scene-cps-00000000.vtk").write_text(cps)
    r = cli("analyze", tmp_path / "scene-cps-00000000.vtk")
    assert r.returncode == 2
    assert "a contact-point file (VTKExporter.exportContactPoints: 2 points, POINT_DATA normal)" in r.stderr
    yade = ROOT / "reference_data" / "yade"
    intrs = yade / "peri3d_shear.vtk-intrs-00000000.vtk.gz"
    r = cli("analyze", intrs)
    assert r.returncode == 2 and "give --map spheres=FILE the exportSpheres file of the same step" in r.stderr
    r = cli(
        "analyze",
        intrs,
        "--map",
        f"spheres={yade / 'peri3d_shear.vtk-spheres-00000000.vtk.gz'}",
        "--map",
        f"cell={yade / 'peri3d_shear.vtk-periCell-00000001.vtk.gz'}",
        "--json",
    )
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["n_contacts"] == 1343


def _scaled_liggghts(tmp_path, s):
    """The full-precision LIGGGHTS fixture with every length times ``s``: a box the 6-digit header rounds."""
    import gzip

    from granfabric.adapters.liggghts import PAIR_KEYWORDS, column_layout

    lig = ROOT / "reference_data" / "liggghts"
    out = {}
    for kind in ("atoms", "contacts"):
        lines = gzip.open(lig / f"oedo3d_walls.{kind}_full.dump.gz", "rt").read().splitlines()
        res, section, scale = [], None, []
        for ln in lines:
            if ln.startswith("ITEM:"):
                section = ln.split()[1]
                if section in ("ATOMS", "ENTRIES"):
                    names = ln.split()[2:]
                    if kind == "atoms":
                        scale = [k for k, c in enumerate(names) if c in ("x", "y", "z", "radius")]
                    else:
                        lay = column_layout(PAIR_KEYWORDS, len(names))
                        scale = [k for key in ("pos", "delta", "contactPoint") for k in range(*lay[key].indices(99))]
                res.append(ln)
                continue
            v = ln.split()
            if section == "BOX":
                v = [f"{float(t) * s:g}" for t in v]  # LIGGGHTS' 6 significant digits
            elif section in ("ATOMS", "ENTRIES"):
                for k in scale:
                    v[k] = repr(float(v[k]) * s)
            res.append(" ".join(v))
        out[kind] = tmp_path / f"{kind}.dump"
        out[kind].write_text("\n".join(res) + "\n")
    return out["atoms"], out["contacts"]


def test_liggghts_box_recovered_from_contact_points(tmp_path):
    from granfabric.adapters.lammps import iter_dump
    from granfabric.adapters.liggghts import read_frame

    s = 1.0000123
    atoms, contacts = _scaled_liggghts(tmp_path, s)
    header = next(iter_dump(atoms)).cell()
    assert header.matrix[0, 0] == 0.0198002  # the header's 6 digits
    fr = read_frame(atoms, contacts)
    box = fr.metadata["box_from_contact_points"]
    assert box["x"]["used"] and box["y"]["used"] and "z" not in box  # z is not periodic
    np.testing.assert_allclose(np.diag(fr.cell.matrix)[:2], 0.0198 * s, rtol=1e-14)
    assert fr.cell.matrix[2, 2] == header.matrix[2, 2]
    old = read_frame(atoms, contacts, cell=header)  # the header's box, as before
    assert abs(old.cell.volume / fr.cell.volume - 1) > 1e-6
    assert fr.contacts.volume == pytest.approx(fr.cell.volume, rel=1e-15)
    # branch vectors across the boundary now agree with the atoms' full precision
    per = np.abs(fr.contacts.branch - old.contacts.branch).max(axis=1) > 0
    assert per.sum() > 100
