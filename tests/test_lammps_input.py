"""LAMMPS column maps from the input script (issue 16): ``columns_from=`` and ``--lammps-input``.

The committed fixture scripts and logs (reference_data/lammps, which wrote the committed dumps) give
the README recipe's map; hand-written script variants with other keyword orders, wildcards,
variables, continuation lines, comments and includes read dumps rewritten from the fixture's rows
in their layout, and must give the fixture's forces; scripts that cannot say refuse with the line.
"""

import gzip
import pathlib
import types

import numpy as np
import pytest
from granfabric.adapters import lammps
from granfabric.adapters._lammps_input import local_dump_columns

from granfabric import FormatError, OptionError
from granfabric.io import read
from granfabric.stress import love_weber_stress

DATA = pathlib.Path(__file__).resolve().parents[1] / "reference_data" / "lammps"
CASES = ["shear3d_triclinic", "biax2d"]
RECIPE = "index c_pp[1] c_pp[2] c_pl[1] c_pl[2] c_pl[3] c_pl[4] c_pl[5] c_pl[6] c_pl[7] c_pl[8]".split()


def atoms(case):
    return DATA / f"{case}.atoms_full.dump.gz"


def contacts(case):
    return DATA / f"{case}.contacts_full.dump.gz"


@pytest.fixture(scope="module")
def rows():
    """The fixture's contact rows of shear3d_triclinic by value name, and its header lines."""
    lines = gzip.open(contacts("shear3d_triclinic"), "rt").read().splitlines()
    k = next(i for i, ln in enumerate(lines) if ln.startswith("ITEM: ENTRIES"))
    data = [ln.split() for ln in lines[k + 1 :]]
    names = ["index", "patom1", "patom2", "dist", "fx", "fy", "fz", "p1", "p2", "p3", "p4"]
    cols = {n: [r[j] for r in data] for j, n in enumerate(names)}
    fn = np.array([cols["fx"], cols["fy"], cols["fz"]], float).T
    cols["force"] = [repr(float(v)) for v in np.linalg.norm(fn, axis=1)]
    return types.SimpleNamespace(head=lines[:k], cols=cols, n=len(data))


def write_dump(path, rows, header, values):
    """A dump local with the fixture's rows, the columns ``header`` holding ``values`` (value names)."""
    body = [" ".join(rows.cols[v][i] for v in values) for i in range(rows.n)]
    path.write_text("\n".join([*rows.head, "ITEM: ENTRIES " + " ".join(header), *body]) + "\n")
    return path


@pytest.fixture(scope="module")
def reference():
    return read(atoms("shear3d_triclinic"), contacts=contacts("shear3d_triclinic")).contacts


# ------------------------------------------------------------------ the committed scripts and logs
@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("kind", ["in.{}", "{}.log.gz"])
def test_fixture_script_and_log_give_the_recipe_map(case, kind):
    src = DATA / kind.format(case)
    assert lammps.column_map_from_script(src, local_dump_columns(contacts(case))) == lammps.GRANULAR_PAIR_LOCAL
    assert lammps.column_map_from_script(src) == lammps.GRANULAR_PAIR_LOCAL  # every dump local agrees


@pytest.mark.parametrize("case", CASES)
def test_reading_with_the_script_is_bit_for_bit_the_default(case):
    a = read(atoms(case), contacts=contacts(case), columns_from=DATA / f"in.{case}").contacts
    b = read(atoms(case), contacts=contacts(case)).contacts
    np.testing.assert_array_equal(a.force, b.force)
    np.testing.assert_array_equal(a.branch, b.branch)


def test_local_dump_columns_reads_the_header():
    assert local_dump_columns(contacts("biax2d")) == RECIPE
    assert local_dump_columns(atoms("biax2d")) is None


# --------------------------------------------------------------------------- hand-written variants
VARIANT = """\
# a variant of the recipe: other keyword order, variables, continuation lines, comments, wildcards
variable  cid string   forces   # a comment after a command
variable  n   equal    2*5
variable  every index  100
variable  every index  999      # an index variable keeps its first value
pair_style  gran/hertz/history/omp 1e4 NULL 100 NULL 0.5 1
compute   ${cid} all pair/local p1 p2 p3 &
          force fx fy fz dist cutoff radius
compute   ids all property/local patom2 patom1 cutoff radius   # note: ids in the other order
dump      d1 all local ${every} contacts.dump index c_ids[*] &
          c_${cid}[*]
"""


def test_variant_with_variables_continuations_and_wildcards(tmp_path, rows, reference):
    script = tmp_path / "in.variant"
    script.write_text(VARIANT)
    header = ["index", "c_ids[1]", "c_ids[2]", *(f"c_forces[{k}]" for k in range(1, 9))]
    m = lammps.column_map_from_script(script, header)
    assert m == {
        "id1": "c_ids[2]",
        "id2": "c_ids[1]",
        "force_normal": ("c_forces[5]", "c_forces[6]", "c_forces[7]"),
        "force_tangential": ("c_forces[1]", "c_forces[2]", "c_forces[3]"),
        "force_on": "id1",
        "normal_force": "c_forces[4]",
    }
    values = ["index", "patom2", "patom1", "p1", "p2", "p3", "force", "fx", "fy", "fz", "dist"]
    dump = write_dump(tmp_path / "contacts.dump", rows, header, values)
    got = read(atoms("shear3d_triclinic"), contacts=dump, columns_from=script).contacts
    np.testing.assert_array_equal(got.force, reference.force)
    np.testing.assert_array_equal(love_weber_stress(got), love_weber_stress(reference))


def test_the_issues_silent_misread_is_read_right_from_its_script(tmp_path, rows, reference):
    """``pair/local dist force fx fy fz p1 p2 p3 p4``: the recipe's map misreads it, its script does not."""
    script = tmp_path / "in.lmp"
    script.write_text(
        "pair_style gran/hooke/history 1e4 2857 100 50 0.5 1\n"
        "compute pl all pair/local dist force fx fy fz p1 p2 p3 p4 cutoff radius\n"
        "compute pp all property/local patom1 patom2 cutoff radius\n"
        "dump c all local 1000 c.dump index c_pp[1] c_pp[2] c_pl[1] c_pl[2] c_pl[3] c_pl[4] c_pl[5] "
        "c_pl[6] c_pl[7] c_pl[8] c_pl[9]\n"
    )
    header = ["index", "c_pp[1]", "c_pp[2]", *(f"c_pl[{k}]" for k in range(1, 10))]
    values = ["index", "patom1", "patom2", "dist", "force", "fx", "fy", "fz", "p1", "p2", "p3", "p4"]
    dump = write_dump(tmp_path / "c.dump", rows, header, values)
    with pytest.raises(FormatError, match=r"normal force is not parallel to the branch vector.*or the input script "
                       r"that wrote the dump as columns_from="):  # fmt: skip
        read(atoms("shear3d_triclinic"), contacts=dump)
    got = read(atoms("shear3d_triclinic"), contacts=dump, columns_from=script).contacts
    np.testing.assert_array_equal(got.force, reference.force)


def test_non_granular_style_maps_the_whole_force(tmp_path):
    script = tmp_path / "in.lj"
    script.write_text(
        "pair_style lj/cut 2.5\ncompute f all pair/local fx fy fz\ncompute i all property/local natom1 natom2\n"
        "dump c all local/gz 10 c.dump.gz c_i[1] c_i[2] c_f[1] c_f[2] c_f[3]\n"
    )
    m = lammps.column_map_from_script(script)
    assert m == {"id1": "c_i[1]", "id2": "c_i[2]", "force": ("c_f[1]", "c_f[2]", "c_f[3]"), "force_on": "id1"}


def test_include_clear_undump_and_colname(tmp_path):
    (tmp_path / "computes.lmp").write_text(
        "compute pl all pair/local fx fy fz p1 p2 p3 cutoff radius\ncompute pp all property/local patom1 patom2 "
        "cutoff radius\n"
    )
    script = tmp_path / "in.main"
    script.write_text(
        "compute pl all pair/local fx cutoff radius\n"
        "clear\n"  # forgets everything above
        "pair_style gran/hooke 1e4 NULL 100 NULL 0.5 1\n"
        "include computes.lmp\n"
        "dump old all local 1 o.dump c_pp[1] c_pp[2] c_pl[1]\n"
        "undump old\n"
        "dump c all local 1 c.dump c_pp[1] c_pp[2] c_pl[*]\n"
        "dump_modify c colname 1 i colname c_pp[2] j\n"
    )
    m = lammps.column_map_from_script(script, ["i", "j", *(f"c_pl[{k}]" for k in range(1, 7))])
    assert m["id1"] == "i" and m["id2"] == "j" and m["force_tangential"] == ("c_pl[4]", "c_pl[5]", "c_pl[6]")


def test_command_line_variables_take_precedence(tmp_path):
    script = tmp_path / "in.v"
    script.write_text(
        "variable c index pl\npair_style gran/hooke 1 NULL 1 NULL 0.5 1\n"
        "compute ${c} all pair/local fx fy fz p1 p2 p3 cutoff radius\ncompute pp all property/local patom1 patom2\n"
        "dump d all local 1 d.dump c_pp[1] c_pp[2] c_${c}[1] c_${c}[2] c_${c}[3] c_${c}[4] c_${c}[5] c_${c}[6]\n"
    )
    assert lammps.column_map_from_script(script)["force_normal"] == ("c_pl[1]", "c_pl[2]", "c_pl[3]")
    m = lammps.column_map_from_script(script, variables={"c": "forces"})
    assert m["force_normal"] == ("c_forces[1]", "c_forces[2]", "c_forces[3]")


# --------------------------------------------------------------------------------------- refusals
HEAD = "pair_style gran/hooke/history 1 NULL 1 NULL 0.5 1\ncompute pp all property/local patom1 patom2 cutoff radius\n"


@pytest.mark.parametrize(
    "text, match",
    [
        ("compute pl all pair/local fx fy fz\n", r"in\.bad: no 'dump ID group local N file \.\.\.' line"),
        (
            HEAD + "compute pl all pair/local fx fy fz cutoff radius\ndump c all local 1 c.dump c_pp[1] c_pp[2] "
            "c_pl[1] c_pl[2] c_pl[3]\n",
            r"in\.bad, line 4: dump c writes the normal part of the force only \(compute pair/local fx fy fz of "
            r"pair_style gran/hooke/history, .*in\.bad line 1\); its tangential part is p1 p2 p3",
        ),
        (
            HEAD + "compute pl all pair/local fx fy fz p1 p2 p3\ndump c all local 1 c.dump c_pp[*] c_pl[*]\n",
            r"in\.bad, line 4: compute pl pair/local has no 'cutoff radius' \(.*in\.bad line 3\): its rows are "
            r"every pair within the pair cutoff.*'force_on': 'id1'",
        ),
        (
            HEAD + "compute pl all pair/local dist force cutoff radius\ndump c all local 1 c.dump c_pp[*] c_pl[*]\n",
            r"line 4: dump c writes no force vector \(compute pair/local fx fy fz; missing fx fy fz\)",
        ),
        (
            HEAD + "compute pl all pair/local fx fy fz cutoff radius\ndump c all local 1 c.dump c_pl[*]\n",
            r"line 4: dump c writes no atom ids of the pair \(id1: compute property/local patom1 patom2",
        ),
        (
            HEAD.replace("gran/hooke/history", "granular") + "compute pl all pair/local fx fy fz p1 p2 p3\n"
            "dump c all local 1 c.dump c_pp[*] c_pl[*]\n",
            r"line 4: pair_style granular \(.*line 1\): what compute pair/local fx fy fz and pN hold for it is "
            r"not recognised",
        ),
        (
            HEAD.split("\n", 1)[1] + "compute pl all pair/local fx fy fz\ndump c all local 1 c.dump c_pp[*] c_pl[*]\n",
            r"line 3: dump c: the script has no pair_style line",
        ),
        (
            HEAD + "compute pl all pair/local fx fy fz p1 p2 p3 cutoff radius\n"
            "dump c all local 1 c.dump c_pp[*] c_pl[$(v_x+1)]\n",
            r"line 4: dump c: the argument 'c_pl\[\$\(v_x\+1\)\]' holds a variable this reader cannot evaluate",
        ),
        (
            HEAD + "compute pl all pair/local fx fy fz p1 p2 p3 cutoff radius\n"
            "compute pm all pair/local p1 p2 p3 fx fy fz cutoff radius\n"
            "dump c all local 1 c.dump c_pp[*] c_pl[*]\ndump e all local 1 e.dump c_pp[*] c_pm[*]\n",
            r"the script's dump local lines give different column maps",
        ),
        (
            HEAD + "dump c all local 1 c.dump c_pp[*] c_q[*]\n",
            r"line 3: dump c: cannot expand 'c_q\[\*\]': compute q is not a pair/local or property/local compute",
        ),
    ],
)
def test_scripts_that_cannot_say_are_refused_by_line(tmp_path, text, match):
    script = tmp_path / "in.bad"
    script.write_text(text)
    with pytest.raises(FormatError, match=match):
        lammps.column_map_from_script(script)


def test_columns_no_dump_writes(tmp_path):
    with pytest.raises(FormatError, match=r"no dump local of this script writes the columns a b; its dump local "
                       r"lines: .*in\.biax2d line 65: dump cframes local"):  # fmt: skip
        lammps.column_map_from_script(DATA / "in.biax2d", ["a", "b"])
    with pytest.raises(OptionError, match="columns must be a sequence of column names"):
        lammps.column_map_from_script(DATA / "in.biax2d", "index c_pp[1]")


def test_columns_from_with_mapping_or_without_contacts_is_an_option_error():
    with pytest.raises(OptionError, match="give either mapping= or columns_from="):
        read(atoms("biax2d"), contacts=contacts("biax2d"), columns_from=DATA / "in.biax2d", mapping={})
    with pytest.raises(OptionError, match=r"columns_from= \(the input script\) maps the columns of a contact dump"):
        read(atoms("biax2d"), columns_from=DATA / "in.biax2d")


# ---------------------------------------------------------------------------------- command line
def test_cli_lammps_input(tmp_path, rows, capsys):
    from granfabric.cli import main

    script = tmp_path / "in.lmp"
    script.write_text(VARIANT)
    header = ["index", "c_ids[1]", "c_ids[2]", *(f"c_forces[{k}]" for k in range(1, 9))]
    values = ["index", "patom2", "patom1", "p1", "p2", "p3", "force", "fx", "fy", "fz", "dist"]
    dump = write_dump(tmp_path / "contacts.dump", rows, header, values)
    a = atoms("shear3d_triclinic")
    assert main(["analyze", str(a), "--contacts", str(dump), "--lammps-input", str(script), "--json"]) == 0
    got = capsys.readouterr().out
    assert main(["analyze", str(a), "--contacts", str(contacts("shear3d_triclinic")), "--json"]) == 0
    assert got == capsys.readouterr().out
    r = main(["analyze", str(a), "--contacts", str(dump)])
    assert r == 2 and "or --lammps-input with the input script that wrote the dump" in capsys.readouterr().err
    for args, msg in (
        ([str(a), "--lammps-input", str(script)], "give --contacts FILE too"),
        ([str(DATA.parent / "synthetic" / "contacts_2d.csv"), "--lammps-input", str(script)], "is csv"),
    ):
        assert main(["analyze", *args]) == 2
        assert msg in capsys.readouterr().err
