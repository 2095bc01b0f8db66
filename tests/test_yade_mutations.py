"""Regression tests of issue 17 for the YADE readers (tables, legacy VTK, .vtu).

Every case mutates a committed real fixture (reference_data/yade, made by
YADE 2023.02a; reference_data/synthetic) at test time and checks the
documented error (type, message naming the file and line) or the right answer.
"""

import gzip
import pathlib

import numpy as np
import pytest
from granfabric.adapters import yade

from granfabric.errors import FormatError
from granfabric.io import read
from granfabric.stress import love_weber_stress

ROOT = pathlib.Path(__file__).resolve().parents[1] / "reference_data"
DATA = ROOT / "yade"


def _lines(name):
    raw = (DATA / name).read_bytes()
    return (gzip.decompress(raw) if name.endswith(".gz") else raw).decode().splitlines()


def _write(tmp_path, lines, name):
    p = tmp_path / name
    p.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return str(p)


def _index(lines, prefix):
    return next(k for k, ln in enumerate(lines) if ln.startswith(prefix))


SPHERES = "peri3d_shear.vtk-spheres-00000000.vtk.gz"
INTRS = "peri3d_shear.vtk-intrs-00000000.vtk.gz"
CELL = str(DATA / "peri3d_shear.vtk-periCell-00000001.vtk.gz")


def _read_intrs(path):
    return yade.read_vtk(path, spheres=str(DATA / SPHERES), cell=CELL)


# ------------------------------------------------------------ legacy VTK
@pytest.mark.parametrize(
    ("prefix", "new", "message"),
    [
        ("POINTS", "POINTS 600.0 double", r"POINTS count '600.0' is not a non-negative integer"),
        ("POINTS", "POINTS", r"POINTS without a count"),
        ("POINTS", "POINTS -1 double", r"POINTS count '-1' is not a non-negative integer"),
        ("POINTS", "POINTS 1_000 double", r"POINTS count '1_000' is not a non-negative integer"),
        ("POINT_DATA", "POINT_DATA 1e3", r"POINT_DATA count '1e3' is not a non-negative integer"),
        ("POINT_DATA", "POINT_DATA 599", r"POINT_DATA 599 for 600 points"),
        ("SCALARS radius", "SCALARS radius double x", r"SCALARS radius components count 'x' is not a non-negative"),
        ("SCALARS radius", "SCALARS radius double 7", r"SCALARS radius with 7 components"),
        ("SCALARS radius", "SCALARS", r"SCALARS without a name and a type"),
        ("POINTS", "POINTS 1500 double", r"non-numeric value 'POINT_DATA'"),
        ("POINTS", "POINTS 99999999999999999999 double", r"file ends inside POINTS"),
    ],
)
def test_vtk_count_lines(tmp_path, prefix, new, message):
    lines = _lines(SPHERES)
    k = _index(lines, prefix)
    lines[k] = new
    p = _write(tmp_path, lines, "bad.vtk")
    with pytest.raises(FormatError, match=r"bad\.vtk, line \d+(, column 'POINTS')?: " + message) as ei:
        yade.read_vtk(p)
    if "file ends" not in message and "POINT_DATA'" not in message:
        assert ei.value.line == k + 1


def test_vtk_vectors_renamed_id(tmp_path):
    lines = _lines(SPHERES)
    k = _index(lines, "SCALARS id")
    lines[k] = "SCALARS ident double 1"
    v = _index(lines, "VECTORS vel")
    lines[v] = "VECTORS id double"
    with pytest.raises(FormatError, match=rf"bad\.vtk, line {v + 1}, column 'id': VECTORS 'id' has 3 components"):
        yade.read_vtk(_write(tmp_path, lines, "bad.vtk"))


@pytest.mark.parametrize("token", ["1e20", "-1e20", "3.5"])
def test_vtk_sphere_id_must_be_an_exact_integer(tmp_path, token):
    lines = _lines(SPHERES)
    k = _index(lines, "SCALARS id") + 2 + 7  # the 8th id
    lines[k] = token
    with pytest.raises(FormatError, match=rf"bad\.vtk, line {k + 1}, column 'id': .* is not an integer in"):
        yade.read_vtk(_write(tmp_path, lines, "bad.vtk"))


@pytest.mark.parametrize("token", ["1_000", "\u0661\u0662", "0x10", "1e400", "nan", "infinity"])
def test_vtk_numbers_are_ascii_decimal(tmp_path, token):
    lines = _lines(SPHERES)
    k = _index(lines, "POINTS") + 5
    words = lines[k].split()
    words[1] = token
    lines[k] = " ".join(words)
    kind = "non-finite" if token in ("1e400", "nan", "infinity") else "non-numeric"
    kind = rf", column 'POINTS': {kind} value" if token.isascii() else ": non-ASCII byte in a legacy VTK file"
    with pytest.raises(FormatError, match=rf"bad\.vtk, line {k + 1}{kind}"):
        yade.read_vtk(_write(tmp_path, lines, "bad.vtk"))


@pytest.mark.parametrize("token", ["1_0", "\u0661", "2.5", "-3"])
def test_vtk_lines_indices(tmp_path, token):
    lines = _lines(INTRS)
    k = _index(lines, "LINES") + 3
    words = lines[k].split()
    words[1] = token
    lines[k] = " ".join(words)
    kind = {"1_0": ", column 'LINES': non-numeric value", "\u0661": ": non-ASCII byte"}.get(
        token, r", column 'LINES': .* is not an integer in \[0, 2\*\*53\]"
    )
    with pytest.raises(FormatError, match=rf"bad\.vtk, line {k + 1}{kind}"):
        _read_intrs(_write(tmp_path, lines, "bad.vtk"))


def test_vtk_lines_errors_name_the_line(tmp_path):
    lines = _lines(INTRS)
    k = _index(lines, "LINES") + 7
    lines[k] = "2 0 999999"
    with pytest.raises(FormatError, match=rf"bad\.vtk, line {k + 1}, column 'LINES': LINES name a point that does not"):
        _read_intrs(_write(tmp_path, lines, "bad.vtk"))
    lines[k] = "3 0 1"
    with pytest.raises(FormatError, match=rf"bad\.vtk, line {k + 1}: LINES are not all two-point lines"):
        _read_intrs(_write(tmp_path, lines, "bad.vtk"))
    lines = _lines(INTRS)
    k = _index(lines, "DATASET")
    lines[k] = "DATASET STRUCTURED_POINTS"
    with pytest.raises(FormatError, match=rf"bad\.vtk, line {k + 1}: DATASET STRUCTURED_POINTS"):
        _read_intrs(_write(tmp_path, lines, "bad.vtk"))


def test_vtk_huge_coordinate_never_reaches_the_tree(tmp_path):
    lines = _lines(INTRS)
    k = _index(lines, "POINTS") + 4
    lines[k] = "1e308 0.001 0.002"
    with pytest.raises(FormatError, match=rf"bad\.vtk, line {k + 1}, column 'POINTS': coordinate .* is beyond 1e\+100"):
        _read_intrs(_write(tmp_path, lines, "bad.vtk"))
    sp = _lines(SPHERES)
    k = _index(sp, "POINTS") + 2
    sp[k] = "0.001 -1e200 0.002"
    with pytest.raises(FormatError, match=rf"sp\.vtk, line {k + 1}, column 'POINTS': coordinate"):
        yade.read_vtk(_write(tmp_path, sp, "sp.vtk"))


def test_vtk_spheres_argument_with_huge_positions():
    from granfabric.contacts import Particles
    from granfabric.errors import OptionError

    sp = yade.read_vtk(str(DATA / SPHERES)).particles
    pos = sp.position.copy()
    pos[3, 0] = 1e300
    bad = Particles(sp.ids, pos, radius=sp.radius)
    with pytest.raises(OptionError, match=r"spheres= has positions beyond 1e\+100"):
        yade.read_vtk(str(DATA / INTRS), spheres=bad, cell=CELL)


def test_vtk_unchanged_fixture_still_matches():
    fr = _read_intrs(str(DATA / INTRS))
    assert len(fr.contacts) > 0 and np.isfinite(love_weber_stress(fr.contacts)).all()


# ------------------------------------------------------------- XML .vtu
VTU = "peri3d_shear.vtkrec-spheres.95281.vtu.gz"


def test_vtu_cut_in_half_is_a_format_error_not_an_exit(tmp_path, capsys):
    pytest.importorskip("meshio")
    raw = gzip.decompress((DATA / VTU).read_bytes())
    p = tmp_path / "half.vtu"
    p.write_bytes(raw[: len(raw) // 2])
    n = raw[: len(raw) // 2].count(b"\n") + 1
    with pytest.raises(FormatError, match=rf"half\.vtu, line {n}: malformed XML: no element found") as ei:
        yade.read_vtu(str(p))
    assert "recorder.vtu" not in str(ei.value)
    out = capsys.readouterr()
    assert out.out == "" and out.err == ""


def test_vtu_undefined_entity(tmp_path, capsys):
    pytest.importorskip("meshio")
    lines = _lines(VTU)
    lines[6] = lines[6] + " &bogus;"
    with pytest.raises(FormatError, match=r"ent\.vtu, line 7: malformed XML: undefined entity"):
        yade.read_vtu(_write(tmp_path, lines, "ent.vtu"))
    assert capsys.readouterr().err == ""


def test_vtu_extra_value_is_refused_not_dropped(tmp_path, capsys):
    pytest.importorskip("meshio")
    lines = _lines(VTU)
    k = next(i for i, ln in enumerate(lines) if 'Name="linVelVec"' in ln) + 1
    lines[k] = lines[k] + " 0.5"
    # checked before meshio (which would drop the array with "Skipping"), with the array's line
    with pytest.raises(
        FormatError,
        match=rf"extra\.vtu, line {k}, column 'linVelVec': PointData 'linVelVec' has 1801 values for 600 tuples of 3",
    ):
        yade.read_vtu(_write(tmp_path, lines, "extra.vtu"))
    out = capsys.readouterr()
    assert out.out == "" and out.err == ""
    ok = yade.read_vtu(str(DATA / VTU))
    assert ok.particles.velocity is not None and capsys.readouterr().err == ""


def test_vtu_unknown_element_in_point_data(tmp_path):
    pytest.importorskip("meshio")
    lines = _lines(VTU)
    k = next(i for i, ln in enumerate(lines) if 'Name="radii"' in ln)
    lines[k] = lines[k].replace("<DataArray", "<Array")
    close = next(i for i in range(k, len(lines)) if "</DataArray>" in lines[i])
    lines[close] = lines[close].replace("</DataArray>", "</Array>")
    with pytest.raises(FormatError, match=r"grid\.vtu: meshio cannot read it \(ReadError: no detail"):
        yade.read_vtu(_write(tmp_path, lines, "grid.vtu"))


def test_vtu_array_of_another_length(tmp_path, capsys):
    pytest.importorskip("meshio")
    lines = _lines(VTU)
    k = next(i for i, ln in enumerate(lines) if 'Name="id"' in ln) + 1
    lines[k] = " ".join(lines[k].split()[:-1])
    with pytest.raises(FormatError, match=rf"short\.vtu, line {k}, column 'id': PointData 'id' has 599 values for 600"):
        yade.read_vtu(_write(tmp_path, lines, "short.vtu"))
    assert capsys.readouterr().err == ""


def test_duplicate_sphere_ids_name_the_line(tmp_path):
    lines = _lines("peri3d_shear.export_textExt.txt.gz")
    col = lines[1][1:].split().index("id")
    words = lines[40].split("\t")
    words[col] = lines[12].split("\t")[col]
    lines[40] = "\t".join(words)  # export.text rows are tab-separated
    with pytest.raises(FormatError, match=r"dup\.txt, line 41, column 'id': id \d+ appears more than once"):
        yade.read_text(_write(tmp_path, lines, "dup.txt"))
    sp = _lines(SPHERES)
    k = _index(sp, "SCALARS id") + 2
    sp[k + 30] = sp[k + 3]
    with pytest.raises(FormatError, match=rf"dup\.vtk, line {k + 31}, column 'id': id \d+ appears more than once"):
        yade.read_vtk(_write(tmp_path, sp, "dup.vtk"))


def test_vtu_id_1e20(tmp_path):
    pytest.importorskip("meshio")
    lines = _lines(VTU)
    k = next(i for i, ln in enumerate(lines) if 'Name="id"' in ln) + 1
    words = lines[k].split()
    words[3] = "1e20"
    lines[k] = " ".join(words)
    with pytest.raises(FormatError, match=r"id\.vtu, column 'id': id 1e\+20 is not an integer below 2\*\*53"):
        yade.read_vtu(_write(tmp_path, lines, "id.vtu"))


# ----------------------------------------------------------- YADE tables
INTER = "peri3d_shear.interactions.txt.gz"
BODIES = "peri3d_shear.bodies.txt.gz"


@pytest.mark.parametrize("line", ["# hSize row x: 1 0 0", "# hSize row: 1 0 0", "# hSize row 1 0 0 0"])
def test_hsize_row_malformed(tmp_path, line):
    lines = _lines(INTER)
    k = _index(lines, "# hSize row 1")
    lines[k] = line
    with pytest.raises(FormatError, match=rf"bad\.txt, line {k + 1}: bad hSize row"):
        yade.read_interactions(_write(tmp_path, lines, "bad.txt"))


@pytest.mark.parametrize("token", ["1_0", "\u0661\u0662"])
def test_header_numbers_are_ascii_decimal(tmp_path, token):
    lines = _lines(INTER)
    k = _index(lines, "# hSize row 2")
    words = lines[k].split()
    words[-1] = token
    lines[k] = " ".join(words)
    with pytest.raises(FormatError, match=rf"bad\.txt, line {k + 1}: non-numeric value"):
        yade.read_interactions(_write(tmp_path, lines, "bad.txt"))


def test_quote_in_a_data_row(tmp_path):
    lines = _lines(INTER)
    k = _index(lines, "# columns") + 5
    words = lines[k].split()
    words[14] = '"' + words[14]
    lines[k] = " ".join(words)
    with pytest.raises(FormatError, match=rf"bad\.txt, line {k + 1}, column 'fnx': non-numeric value"):
        yade.read_interactions(_write(tmp_path, lines, "bad.txt"))
    lines[k] = lines[k].replace('"', '" ')
    with pytest.raises(FormatError, match=rf"bad\.txt, line {k + 1}: too many values"):
        yade.read_interactions(_write(tmp_path, lines, "bad.txt"))


def test_very_long_value_in_a_row(tmp_path):
    lines = _lines(INTER)
    k = _index(lines, "# columns") + 9
    words = lines[k].split()
    words[3] = "1" * 5000
    lines[k] = " ".join(words)
    with pytest.raises(FormatError, match=rf"bad\.txt, line {k + 1}, column 'y1': a value of 5000 characters"):
        yade.read_interactions(_write(tmp_path, lines, "bad.txt"))


def test_textext_duplicated_column(tmp_path):
    lines = _lines("peri3d_shear.export_textExt.txt.gz")
    cols = lines[1][1:].split()
    cols[-1] = cols[4]
    lines[1] = "# " + " ".join(cols)
    with pytest.raises(FormatError, match=rf"bad\.txt, line 2, column '{cols[4]}': column '{cols[4]}' appears twice"):
        yade.read_text(_write(tmp_path, lines, "bad.txt"))


@pytest.mark.parametrize("name", [INTER, BODIES])
def test_row_count_of_yade_export_tables(tmp_path, name):
    lines = _lines(name)
    assert lines[1].startswith("# rows: ")  # written by adapters/yade_export.py
    other = {"bodies": str(DATA / BODIES)} if name == INTER else {}
    new = read(str(DATA / name), **other)
    old = read(_write(tmp_path, [lines[0], *lines[2:]], "old.txt"), **other)  # a file of the earlier exporter
    if name == INTER:
        np.testing.assert_array_equal(new.contacts.force, old.contacts.force)
    np.testing.assert_array_equal(new.particles.position, old.particles.position)
    n = len(lines)
    with pytest.raises(FormatError, match=rf"cut\.txt, line {n - 1}: the header says '# rows: \d+' but the table"):
        read(_write(tmp_path, lines[:-2], "cut.txt"), **other)
    rows = int(lines[1].split()[-1])
    fewer = [lines[0], f"# rows: {rows - 1}", *lines[2:]]
    with pytest.raises(
        FormatError, match=rf"more\.txt, line {n}: the header says '# rows: {rows - 1}' but the table has"
    ):
        read(_write(tmp_path, fewer, "more.txt"), **other)
    lines[1] = "# rows: 1e3"
    with pytest.raises(FormatError, match=r"line 2: rows is not a row count: '1e3'"):
        read(_write(tmp_path, lines, "bad.txt"), **other)


def test_yade_export_writes_the_row_count(tmp_path):
    """The exporter itself, run on a stand-in for YADE's Omega with two spheres."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("yade_export", ROOT.parent / "adapters" / "yade_export.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)

    class Obj:
        def __init__(self, **kw):
            self.__dict__.update(kw)

    class Sphere:
        radius = 0.5

    bodies = [
        Obj(id=k, shape=Sphere(), state=Obj(pos=(k, 0.0, 0.0), vel=(0.0,) * 3, angVel=(0.0,) * 3)) for k in (0, 1)
    ]
    inter = Obj(
        id1=0,
        id2=1,
        isReal=True,
        cellDist=(0, 0, 0),
        geom=Obj(normal=(1.0, 0, 0), contactPoint=(0.5, 0, 0), penetrationDepth=0.0),
        phys=Obj(normalForce=(2.0, 0, 0), shearForce=(0, 0.5, 0)),
    )
    O = Obj(
        iter=3,
        time=0.1,
        dt=0.01,
        periodic=False,
        bodies=bodies,
        interactions=[inter, Obj(isReal=False)],
        forces=Obj(f=lambda i: (0.0, 0.0, 0.0)),
    )
    assert mod.export_interactions(tmp_path / "i.txt", O) == 1
    assert mod.export_bodies(tmp_path / "b.txt", O) == 2
    assert (tmp_path / "i.txt").read_text().splitlines()[1] == "# rows: 1"
    fr = read(str(tmp_path / "i.txt"), bodies=str(tmp_path / "b.txt"), volume=8.0)
    np.testing.assert_array_equal(fr.contacts.force, [[2.0, 0.5, 0.0]])
    lines = (tmp_path / "i.txt").read_text().splitlines()
    with pytest.raises(FormatError, match=r"cut\.txt, line \d+: the header says '# rows: 1' but the table has 0"):
        read(_write(tmp_path, lines[:-1], "cut.txt"))


@pytest.mark.parametrize("fmt", ["yade-text", "yade-interactions", "yade-vtk"])
def test_dev_zero_fails_fast(fmt):
    if not pathlib.Path("/dev/zero").exists():
        pytest.skip("no /dev/zero")
    with pytest.raises(FormatError, match=r"/dev/zero, line 1: line longer than 1048576 bytes"):
        read("/dev/zero", format=fmt)


def test_long_line_after_good_lines(tmp_path):
    lines = _lines("peri3d_shear.export_text.txt.gz")
    lines[7] = lines[7] + " " * (1 << 20)
    with pytest.raises(FormatError, match=r"long\.txt, line 8: line longer than"):
        yade.read_text(_write(tmp_path, lines, "long.txt"))
