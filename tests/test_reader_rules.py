"""Regression tests of issue 17 (session 6): the silent wrong answers the mutation fuzzer still found.

Each case mutates a committed real fixture (reference_data/) at test time
and checks the documented error (type, message naming the file and line) or
the right answer:

* the magnitude rule of :func:`granfabric.io.check_force_range` (a force of
  1.7e308: refused, whatever the order of the stress sum) and coordinates
  beyond 1e100 in LAMMPS/LIGGGHTS atom dumps;
* LIGGGHTS periodic flags other than 0 or 1;
* YADE ``export.text``: a file cut inside its last line, rows that are not
  tab-separated as YADE writes them, a NUL byte, negative ids; the
  ``id_x_y_z_r_matId`` format, whose ids make ``first_id=`` unnecessary;
* YADE legacy VTK: a periodic cell whose vertices contradict each other,
  sphere positions outside the periodic cell;
* YADE ``.vtu``: counts and numbers that meshio would take from Python's
  lenient ``int``/``float`` or drop.
"""

import gzip
import pathlib

import numpy as np
import pytest
from granfabric.adapters import yade

from granfabric.errors import FormatError, OptionError
from granfabric.io import MAX_LOVE_WEBER_SUM, check_force_range, iter_frames, read

REF = pathlib.Path(__file__).resolve().parents[1] / "reference_data"
Y = REF / "yade"


def _text(path: pathlib.Path) -> str:
    raw = path.read_bytes()
    return (gzip.decompress(raw) if path.name.endswith(".gz") else raw).decode()


def _put(tmp_path, name: str, text: str) -> str:
    p = tmp_path / name
    p.write_bytes(text.encode("utf-8"))
    return str(p)


def _replace_token(text: str, line: int, k: int, new: str) -> str:
    """Replace the k-th blank-separated token of line ``line`` (0-based)."""
    lines = text.split("\n")
    toks = lines[line].split(" ")
    toks[k] = new
    lines[line] = " ".join(toks)
    return "\n".join(lines)


# ------------------------------------------------------------ the magnitude rule
def test_lammps_force_of_1e308_is_refused_when_read(tmp_path):
    atoms = str(REF / "lammps/biax2d.atoms_6digit.dump.gz")
    c = _text(REF / "lammps/biax2d.contacts_6digit.dump.gz")
    assert c.split("\n")[9].split(" ")[4] == "10.1281"  # c_pl[2] of the first contact
    bad = _put(tmp_path, "big.dump", _replace_token(c, 9, 4, "1.7e308"))
    with pytest.raises(FormatError, match=r"big\.dump: the Love-Weber sum of max\|l\| max\|f\| .*exceeds 1e\+300"):
        read(atoms, contacts=bad)
    with pytest.raises(FormatError, match=r"big\.dump: frame 0: the Love-Weber sum"):
        list(iter_frames(atoms, contacts=bad))
    csv = _text(REF / "synthetic/contacts_2d.csv").split("\n")
    k = next(i for i, ln in enumerate(csv) if ln.startswith("id1,")) + 1
    row = csv[k].split(",")
    row[6] = "1e20"  # fx: large, below the bound
    csv[k] = ",".join(row)
    ok = read(_put(tmp_path, "ok.csv", "\n".join(csv)))
    assert ok.contacts.force.max() == 1e20


def test_force_range_bound_is_order_independent():
    fr = read(str(REF / "synthetic/contacts_2d.csv"))
    assert check_force_range(fr, "x.csv") is fr
    cs = fr.contacts
    s = float(np.sum(np.abs(cs.branch).max(axis=1) * np.abs(cs.force).max(axis=1)))
    # every entry of sum l (x) f, summed in any order, is bounded by s
    sig = cs.branch.T @ cs.force
    assert (np.abs(sig) <= s * (1 + 1e-12)).all() and (np.abs(sig[::-1]) <= s * (1 + 1e-12)).all()
    assert MAX_LOVE_WEBER_SUM == 1e300


def test_liggghts_wall_force_of_1e308_is_refused(tmp_path):
    L = REF / "liggghts"
    w = _text(L / "oedo3d_walls.walls_full.dump.gz")
    assert w.split("\n")[9].split(" ")[9] == "0.30364385920563625"  # the force column of the first wall contact
    bad = _put(tmp_path, "walls.dump", _replace_token(w, 9, 9, "1.7e308"))
    with pytest.raises(FormatError, match=r"walls\.dump: the sum of the wall forces' max\|f\|"):
        read(
            str(L / "oedo3d_walls.atoms_6digit.dump.gz"),
            "liggghts-dump",
            contacts=str(L / "oedo3d_walls.contacts_6digit.dump.gz"),
            walls=bad,
        )


@pytest.mark.parametrize("fmt", ["lammps-dump", "liggghts-dump"])
def test_atom_coordinate_beyond_1e100_is_refused(tmp_path, fmt):
    folder, case = ("lammps", "biax2d") if fmt == "lammps-dump" else ("liggghts", "oedo3d_walls")
    a = _text(REF / folder / f"{case}.atoms_6digit.dump.gz")
    bad = _put(tmp_path, "atoms.dump", _replace_token(a, 9, 2, "1.7e308"))  # x of the first atom
    kw = {"contacts": str(REF / folder / f"{case}.contacts_6digit.dump.gz")}
    with pytest.raises(FormatError, match=r"atoms\.dump, line 10, column 'position': coordinate .* beyond 1e\+100"):
        read(bad, fmt, **kw)


def test_liggghts_periodic_flag_must_be_0_or_1(tmp_path):
    L = REF / "liggghts"
    c = _text(L / "oedo3d_walls.contacts_6digit.dump.gz")
    bad = _put(tmp_path, "flag.dump", _replace_token(c, 9, 8, "2"))
    with pytest.raises(
        FormatError, match=r"flag\.dump, line 10, column 'c_pgl\[9\]': periodic flag 2\.0 is not 0 or 1"
    ):
        read(str(L / "oedo3d_walls.atoms_6digit.dump.gz"), "liggghts-dump", contacts=bad)


# ------------------------------------------------------------ YADE export.text
TEXT = Y / "walls3d_triax.export_text.txt.gz"


def test_export_text_cut_inside_its_last_line(tmp_path):
    t = _text(TEXT)
    assert t.endswith("\t0.000701498\n")
    cut = _put(tmp_path, "cut.txt", t[:-4])  # '0.000701' still reads as a number
    with pytest.raises(FormatError, match=r"cut\.txt, line 601: the file ends inside a line"):
        read(cut)
    at_row = _put(tmp_path, "rows.txt", t[: t.rindex("\n", 0, len(t) - 1) + 1])  # what the format cannot tell
    assert len(read(at_row).particles) == 599


@pytest.mark.parametrize(
    ("edit", "why"),
    [
        (lambda row: row.replace("\t", "\t\t", 1), "two tabs"),
        (lambda row: "\t" + row[1:], "a tab instead of the first digit: the same value, shifted"),
        (lambda row: row.replace("\t", " ", 1), "a space"),
        (lambda row: row[:-1] + "\t", "a tab instead of the last digit"),
    ],
)
def test_export_text_rows_are_tab_separated(tmp_path, edit, why):
    lines = _text(TEXT).split("\n")
    lines[40] = edit(lines[40])
    with pytest.raises(FormatError, match=r"tab\.txt, line 41: .*(not 4 values separated by one tab|values)"):
        read(_put(tmp_path, "tab.txt", "\n".join(lines)), first_id=6)


def test_export_text_nul_byte(tmp_path):
    lines = _text(TEXT).split("\n")
    lines[40] = lines[40][:5] + "\0" + lines[40][6:]
    with pytest.raises(FormatError, match=r"nul\.txt, line 41: NUL byte in a row"):
        read(_put(tmp_path, "nul.txt", "\n".join(lines)))


ID_TEXT = Y / "walls3d_triax.export_id.txt.gz"


def test_export_id_format_needs_no_first_id():
    fr = read(str(ID_TEXT))  # format detected from the content
    assert fr.metadata["ids"] == "from the file" and fr.metadata["format"] == "id_x_y_z_r_matId"
    ext = read(str(Y / "walls3d_triax.export_textExt.txt.gz"))
    np.testing.assert_array_equal(fr.particles.ids, ext.particles.ids)
    assert fr.particles.ids.min() == 6  # the six walls came first
    np.testing.assert_array_equal(fr.particles.position, ext.particles.position)
    bodies = read(str(Y / "walls3d_triax.interactions.txt.gz"), bodies=str(Y / "walls3d_triax.bodies.txt.gz"))
    np.testing.assert_array_equal(np.sort(bodies.particles.ids), np.sort(fr.particles.ids))
    plain = read(str(TEXT), first_id=6)  # export.text: the same ids only with first_id=6
    np.testing.assert_array_equal(plain.particles.ids, fr.particles.ids)
    with pytest.raises(OptionError, match=r"first_id=6 given, but this id_x_y_z_r_matId file carries the body ids"):
        read(str(ID_TEXT), first_id=6)


def test_export_text_comment_lines_and_matid(tmp_path):
    t = _text(ID_TEXT).split("\n")
    with_comment = ["#format id_x_y_z_r_matId", "# written by a script", *t[1:]]
    fr = read(_put(tmp_path, "c.txt", "\n".join(with_comment)))
    np.testing.assert_array_equal(fr.particles.ids, read(str(ID_TEXT)).particles.ids)
    rows = [ln.split("\t") for ln in t[1:] if ln]
    mat = ["#format x_y_z_r_matId"] + ["\t".join(r[1:]) for r in rows]
    fm = read(_put(tmp_path, "m.txt", "\n".join(mat) + "\n"), first_id=6)
    np.testing.assert_array_equal(fm.particles.ids, fr.particles.ids)
    bad = list(mat)
    bad[5] = bad[5][: bad[5].rindex("\t")] + "\t0.5"
    with pytest.raises(FormatError, match=r"m2\.txt, line 6, column 'matId': 0\.5 is not an integer"):
        read(_put(tmp_path, "m2.txt", "\n".join(bad) + "\n"))
    neg = list(t)
    neg[3] = "-" + neg[3]
    with pytest.raises(FormatError, match=r"neg\.txt, line 4, column 'id': body id -8 is negative"):
        read(_put(tmp_path, "neg.txt", "\n".join(neg)))


# ------------------------------------------------------------ YADE legacy VTK
SPHERES = str(Y / "peri3d_shear.vtk-spheres-00000000.vtk.gz")
INTRS = str(Y / "peri3d_shear.vtk-intrs-00000000.vtk.gz")
CELL = Y / "peri3d_shear.vtk-periCell-00000001.vtk.gz"


def test_periodic_cell_vertices_must_agree(tmp_path):
    lines = _text(CELL).split("\n")
    assert lines[8] == "0.0200778 0.0169645 0.0163782"  # vertex 2 = o + a + b + c
    lines[8] = "0.0200778 0.0169645 0.0173782"
    bad = _put(tmp_path, "cell.vtk", "\n".join(lines))
    with pytest.raises(FormatError, match=r"cell\.vtk, line 9, column 'POINTS': vertex 2 of the periodic cell is"):
        read(INTRS, spheres=SPHERES, cell=bad)
    lines = _text(CELL).split("\n")
    k = lines.index("CELL_TYPES 1")
    lines[k + 1] = "11"
    with pytest.raises(FormatError, match=rf"types\.vtk, line {k + 1}: .*CELL_TYPES is not one hexahedron"):
        read(INTRS, spheres=SPHERES, cell=_put(tmp_path, "types.vtk", "\n".join(lines)))
    lines = _text(CELL).split("\n")
    k = lines.index("CELLS 1 9")
    lines[k + 1] = "8 0 1 2 3 4 5 7 6"
    with pytest.raises(FormatError, match=rf"cells\.vtk, line {k + 1}: .*CELLS is not the one hexahedron"):
        read(INTRS, spheres=SPHERES, cell=_put(tmp_path, "cells.vtk", "\n".join(lines)))


def test_sphere_outside_the_periodic_cell(tmp_path):
    lines = _text(pathlib.Path(SPHERES)).split("\n")
    assert lines.index("POINTS 600 double") == 5
    lines[6 + 30] = "1e20 " + " ".join(lines[6 + 30].split()[1:])
    bad = _put(tmp_path, "sph.vtk", "\n".join(lines))
    with pytest.raises(FormatError, match=r"sph\.vtk, column 'POINTS': sphere 30 at .* is outside the periodic cell"):
        read(INTRS, spheres=bad, cell=str(CELL))


# ------------------------------------------------------------ YADE .vtu
VTU = Y / "walls3d_triax.vtkrec-spheres.10000.vtu.gz"


def _vtu(tmp_path, old: str, new: str, name: str = "bad.vtu", count: int = 1) -> str:
    t = _text(VTU)
    assert old in t
    return _put(tmp_path, name, t.replace(old, new, count))


@pytest.mark.parametrize(
    ("old", "new", "why"),
    [
        (
            'Name="linVelVec" NumberOfComponents="3"',
            'Name="linVelVec" NumberOfComponents="0_3"',
            r"NumberOfComponents='0_3'",
        ),
        ('NumberOfPoints="600"', 'NumberOfPoints="0_600"', r"NumberOfPoints='0_600' is not an integer"),
        ("0.0012995008319467553 ", "\u0661\u0662 ", r"column 'radii': .*non-numeric value"),
        ("0.0012995008319467553 ", "nan ", r"column 'radii': .*non-finite value 'nan'"),
        ("0.0012995008319467553 ", "1e39 ", r"column 'radii': .*non-finite value '1e39'"),  # Float64: fine; see below
    ],
)
def test_vtu_counts_and_numbers_are_strict(tmp_path, old, new, why):
    pytest.importorskip("meshio")
    if new == "1e39 ":  # a Float64 array takes 1e39; the same in the Float32 points does not
        fr = yade.read_vtu(_vtu(tmp_path, old, new))
        assert fr.particles.radius.max() == 1e39
        t = _text(VTU)
        k = t.index('Name="Points"')
        first = t.index(">", k) + 1
        tok = t[first:].split()[0]
        p = _put(tmp_path, "f32.vtu", t[:first] + t[first:].replace(tok, "1e39", 1))
        with pytest.raises(FormatError, match=r"f32\.vtu, line \d+, column 'Points': .*beyond Float32 value '1e39'"):
            yade.read_vtu(p)
        return
    with pytest.raises(FormatError, match=r"bad\.vtu, line \d+.*" + why):
        yade.read_vtu(_vtu(tmp_path, old, new))


def test_vtu_cells_must_agree_with_the_points(tmp_path):
    pytest.importorskip("meshio")
    t = _text(VTU)
    k = t.index('Name="connectivity"')
    body = t.index(">", k) + 1
    extra = _put(tmp_path, "conn.vtu", t[:body] + "\n 0 1 2 3 4 5" + t[body:])
    with pytest.raises(FormatError, match=r"conn\.vtu, line \d+, column 'connectivity': connectivity has 606 values"):
        yade.read_vtu(extra)
    k = t.index('Name="offsets"')
    body = t.index(">", k) + 1
    first = t[body:].split()[0]
    assert first == "1"
    dec = _put(tmp_path, "off.vtu", t[:body] + t[body:].replace("1 ", "3 ", 1))
    with pytest.raises(FormatError, match=r"off\.vtu, line \d+: offsets do not increase"):
        yade.read_vtu(dec)


WALL_INTRS = str(Y / "walls3d_triax.vtk-intrs-00000000.vtk.gz")
WALL_SPHERES = Y / "walls3d_triax.vtk-spheres-00000000.vtk.gz"


def _walls_kw():
    import json

    e = json.loads((Y / "walls3d_triax.expected.json").read_text())
    return {"wall_positions": dict(zip(e["wall_ids"], e["wall_pos"], strict=True)), "volume": e["box_volume"]}


def test_vtk_wall_wall_interaction_and_ambiguous_ends(tmp_path):
    lines = _text(pathlib.Path(WALL_INTRS)).split("\n")
    assert lines[6] == "0.01 0.01 0.0187172" and lines[7] != lines[6]  # wall 5, then a sphere
    lines[7] = lines[6]
    with pytest.raises(FormatError, match=r"ww\.vtk, line 7: interaction between two walls \(5 and 5\)"):
        read(_put(tmp_path, "ww.vtk", "\n".join(lines)), spheres=str(WALL_SPHERES), **_walls_kw())
    sp = _text(WALL_SPHERES).split("\n")
    sp[6 + 100] = "1e20 " + " ".join(sp[6 + 100].split()[1:])  # the tolerance, relative to the largest coordinate
    with pytest.raises(
        FormatError, match=r"intrs-00000000\.vtk\.gz, line 7: line end .* matches both sphere \d+ and wall 5"
    ):
        read(WALL_INTRS, spheres=_put(tmp_path, "sp.vtk", "\n".join(sp)), **_walls_kw())


def test_vtk_points_line_needs_its_type(tmp_path):
    lines = _text(CELL).split("\n")
    assert lines[5] == "POINTS 8 double"
    lines[5] = "POINTS 8"
    with pytest.raises(FormatError, match=r"cell\.vtk, line 6: POINTS line without its data type"):
        read(INTRS, spheres=SPHERES, cell=_put(tmp_path, "cell.vtk", "\n".join(lines)))


# ------------------------------------------------------------ YADE tables of adapters/yade_export.py
def test_yade_table_columns_line_last_and_bodies_of_the_same_periodicity(tmp_path):
    b = _text(Y / "walls3d_triax.bodies.txt.gz").split("\n")
    assert b[7].startswith("# columns:") and b[6].startswith("# volume:")
    b[6], b[7] = b[7], b[6]
    with pytest.raises(FormatError, match=r"bodies\.txt, line 7: the '# columns:' line is not the last header line"):
        read(str(Y / "walls3d_triax.interactions.txt.gz"), bodies=_put(tmp_path, "bodies.txt", "\n".join(b)))
    pb = _text(Y / "peri3d_shear.bodies.txt.gz").split("\n")
    assert pb[5] == "# periodic: 1"
    pb[5] = "# periodic: 0"
    with pytest.raises(
        FormatError, match=r"pb\.txt, line 6: bodies file says periodic: 0, the interactions periodic: 1"
    ):
        read(str(Y / "peri3d_shear.interactions.txt.gz"), bodies=_put(tmp_path, "pb.txt", "\n".join(pb)))


def test_yade_table_body_line_id_is_a_plain_count(tmp_path):
    t = _text(Y / "walls3d_triax.interactions.txt.gz").split("\n")
    assert t[7].startswith("# body 0 Box pos")
    t[7] = t[7].replace("# body 0 ", "# body -0 ")
    with pytest.raises(FormatError, match=r"minus\.txt, line 8: body id '-0' is not a non-negative integer"):
        read(_put(tmp_path, "minus.txt", "\n".join(t)), bodies=str(Y / "walls3d_triax.bodies.txt.gz"))


def test_liggghts_pos_far_beyond_one_periodic_image(tmp_path):
    """A pos of 1e20 is a multiple of the box edges in floating point: its minimum image alone would pass."""
    L = REF / "liggghts"
    c = _text(L / "oedo3d_walls.contacts_6digit.dump.gz")
    bad = _put(tmp_path, "pos.dump", _replace_token(c, 9, 0, "1e20"))
    with pytest.raises(FormatError, match=r"pos\.dump, line 10, column 'c_pgl\[1\]': pos of particle 1 is 1e\+20 away"):
        read(str(L / "oedo3d_walls.atoms_6digit.dump.gz"), "liggghts-dump", contacts=bad)


# ------------------------------------------------------------ found by the 10,000-case runs of session 6
def test_vtk_file_cut_inside_its_last_line_and_non_ascii_bytes(tmp_path):
    text = _text(CELL)
    assert text.endswith("\n")
    cut = _put(tmp_path, "cut.vtk", text[:-1])
    with pytest.raises(FormatError, match=r"cut\.vtk, line \d+: the file ends inside a line"):
        read(INTRS, spheres=SPHERES, cell=cut)
    lines = text.split("\n")
    assert lines[1] and lines[1].isascii()  # the title line: free text, but ASCII as VTKExporter writes it
    lines[1] = lines[1][:3] + "\u00e6" + lines[1][4:]
    with pytest.raises(FormatError, match=r"title\.vtk, line 2: non-ASCII byte in a legacy VTK file"):
        read(INTRS, spheres=SPHERES, cell=_put(tmp_path, "title.vtk", "\n".join(lines)))


def test_vtk_interaction_listed_twice_is_refused(tmp_path):
    lines = _text(pathlib.Path(INTRS)).split("\n")
    k = next(i for i, ln in enumerate(lines) if ln.startswith("LINES "))
    n = int(lines[k].split()[1])
    assert n > 3 and lines[k + 2].split()[0] == "2"
    first, second = lines[k + 1].split(), lines[k + 2].split()
    lines[k + 2] = " ".join([second[0], first[1], first[2]])  # interaction 2 now joins the points of interaction 1
    with pytest.raises(FormatError, match=r"dup\.vtk, line \d+: duplicated interaction between bodies \d+ and \d+"):
        read(_put(tmp_path, "dup.vtk", "\n".join(lines)), spheres=SPHERES, cell=str(CELL))


@pytest.mark.parametrize(
    "edit, why",
    [
        (lambda b: [*b[:2], b[1], *b[2:]], r"line 3: '# rows:' appears twice \(first on line 2\)"),
        (lambda b: [*b[:1], "# ", *b[2:]], r"line 2: not a '# key: value' header line"),
    ],
)
def test_yade_table_header_lines_are_key_value_and_unique(tmp_path, edit, why):
    b = _text(Y / "walls3d_triax.bodies.txt.gz").split("\n")
    assert b[1].startswith("# rows:")
    bad = _put(tmp_path, "bodies.txt", "\n".join(edit(b)))
    with pytest.raises(FormatError, match=r"bodies\.txt, " + why):
        read(str(Y / "walls3d_triax.interactions.txt.gz"), bodies=bad)
