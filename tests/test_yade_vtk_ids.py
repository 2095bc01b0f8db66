"""YADE VTK interaction files with id1, id2, normal, contactPoint and cellDist (issue 16).

The fixture reference_data/yade/vtk_ids.* was written by YADE 2023.02a (script vtk_ids.py, run by
generate.sh): VTKExporter.exportInteractions(what=dict(id1=..., id2=..., normal=..., contactPoint=...,
cellDist=..., normalForce=..., shearForce=...)) in a walled and a periodic scene, and what YADE itself
reports (utils.getStress, and the contact-point Love-Weber sum over O.interactions) in full precision.
The files have 6 significant digits, hence the tolerances.
"""

import gzip
import json
import pathlib

import numpy as np
import pytest

from granfabric import FormatError, MissingFieldError
from granfabric.io import read
from granfabric.stress import love_weber_stress

DATA = pathlib.Path(__file__).resolve().parents[1] / "reference_data" / "yade"
WALLS = DATA / "vtk_ids.walls-intrs-00000000.vtk.gz"
WALL_SPHERES = DATA / "vtk_ids.walls-spheres-00000000.vtk.gz"
PERI = DATA / "vtk_ids.peri-intrs-00000000.vtk.gz"
PERI_SPHERES = DATA / "vtk_ids.peri-spheres-00000000.vtk.gz"
CELL = DATA / "vtk_ids.peri-periCell-00000001.vtk.gz"
EXP = json.loads((DATA / "vtk_ids.expected.json").read_text())


def rel(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.abs(a - b).max() / np.abs(b).max())


def lines(path):
    return gzip.decompress(path.read_bytes()).decode().splitlines()


def write(tmp_path, text_lines, name="m.vtk"):
    p = tmp_path / name
    p.write_text("\n".join(text_lines) + "\n")
    return p


def test_fixture_is_small_and_what_the_script_says():
    assert sum(p.stat().st_size for p in DATA.glob("vtk_ids.*")) < 300_000
    assert EXP["peri"]["ninteractions_cellDist_nonzero"] > 50  # contacts across the periodic faces
    assert EXP["walls"]["ninteractions_real"] > EXP["walls"]["ninteractions_real_sphere_sphere"]


def test_walled_scene_without_spheres_file_and_volume_walls():
    e = EXP["walls"]
    fr = read(WALLS, volume="walls")
    assert len(fr.contacts) == e["ninteractions_real_sphere_sphere"]
    assert len(fr.wall_contacts) == e["ninteractions_real"] - e["ninteractions_real_sphere_sphere"]
    assert sorted(set(fr.wall_contacts.wall.tolist())) == e["wall_ids"]
    assert fr.metadata["walls"].startswith("bodies whose centre is off the line")
    # the wall centres are the file's line ends: the box volume to 6 digits
    assert fr.volume == pytest.approx(e["box_volume"], rel=1e-5)
    pos = fr.metadata["wall_positions"]
    assert rel([pos[i] for i in e["wall_ids"]], e["wall_pos"]) < 5e-6
    # contact-point branch (granfabric's default) against the same sum over O.interactions in YADE
    sig = love_weber_stress(fr.contacts, wall_contacts=fr.wall_contacts)
    assert rel(sig, e["love_weber_contact_point_box_volume"]) < 1e-5
    # YADE's getStress (branch to the wall's State.pos), index order transposed
    yv = read(WALLS, volume="walls", wall_branch="wall_position")
    assert (
        rel(love_weber_stress(yv.contacts, wall_contacts=yv.wall_contacts), -np.array(e["getStress_box_volume"]).T)
        < 1e-5
    )


def test_walls_told_by_spheres_file_or_wall_positions_agree():
    e = EXP["walls"]
    a = read(WALLS, volume="walls")
    b = read(WALLS, volume="walls", spheres=WALL_SPHERES)
    c = read(WALLS, volume=e["box_volume"], wall_positions=dict(zip(e["wall_ids"], e["wall_pos"], strict=True)))
    assert b.particles is not None and a.particles is None
    for other in (b, c):
        np.testing.assert_array_equal(other.contacts.id1, a.contacts.id1)
        np.testing.assert_array_equal(other.wall_contacts.wall, a.wall_contacts.wall)
        np.testing.assert_array_equal(other.contacts.force, a.contacts.force)
    assert c.volume == e["box_volume"]


def test_periodic_scene_ids_and_cell_dist():
    e = EXP["peri"]
    fr = read(PERI, cell=CELL)
    assert len(fr.contacts) == e["ninteractions_real"] and fr.wall_contacts is None
    assert fr.metadata["cell_dist_nonzero"] == e["ninteractions_cellDist_nonzero"]
    assert fr.metadata["normal"] == "the file's normal"
    assert rel(love_weber_stress(fr.contacts), -np.array(e["getStress"]).T) < 2e-5
    # the same ids as matching by position (the older route, which needs the sphere file)
    old = read(PERI, format="yade-vtk", cell=CELL, spheres=PERI_SPHERES)
    np.testing.assert_array_equal(old.contacts.id1, fr.contacts.id1)
    np.testing.assert_array_equal(old.contacts.id2, fr.contacts.id2)
    assert fr.contacts.contact_point is not None


# ------------------------------------------------------------------------------------ refusals
def _drop(text_lines, name):
    """The file without the CELL_DATA array ``name``."""
    k = next(i for i, ln in enumerate(text_lines) if ln.split()[1:2] == [name])
    heads = ("SCALARS", "VECTORS", "TENSORS", "POINT_DATA", "CELL_DATA")
    end = next((j for j in range(k + 1, len(text_lines)) if text_lines[j].startswith(heads)), len(text_lines))
    return text_lines[:k] + text_lines[end:]


def test_walls_need_a_way_to_be_told(tmp_path):
    src = _drop(_drop(lines(WALLS), "normal"), "contactPoint")
    with pytest.raises(MissingFieldError, match=r"export normal='i.geom.normal' and contactPoint=.*or pass spheres="):
        read(write(tmp_path, src), format="yade-vtk")


def test_id_beyond_six_digits_is_refused(tmp_path):
    src = lines(PERI)
    k = src.index("SCALARS id2 double 1") + 2
    src[k] = "1e+06"
    with pytest.raises(FormatError, match=rf"m\.vtk, line {k + 1}, column 'id2': id 1000000 of 10\*\*6 or more"):
        read(write(tmp_path, src), cell=CELL)


def test_half_the_ids_is_refused(tmp_path):
    with pytest.raises(FormatError, match=r"interaction file with id1 but without CELL_DATA 'id2'"):
        read(write(tmp_path, _drop(lines(PERI), "id2")), cell=CELL)


def test_walls_taken_for_spheres_are_caught(tmp_path):
    # a cell= makes every body a sphere: a wall contact's branch is then not along its normal
    with pytest.raises(FormatError, match=r"sphere-sphere interaction \d+-\d+: the branch vector between its line ends "
                       r"is not along its normal \(cellDist \[0, 0, 0\]\); are walls among the bodies\?"):  # fmt: skip
        read(WALLS, cell=CELL)


def test_a_wall_with_two_positions_and_volume_walls_in_a_periodic_scene(tmp_path):
    src = lines(WALLS)
    k = src.index(next(ln for ln in src if ln.startswith("POINTS"))) + 1  # first point: wall 0 (body 1)
    x = src[k].split()
    src[k] = " ".join([x[0], x[1], str(float(x[2]) * 1.01)])
    with pytest.raises(FormatError, match=r"wall \d has two positions"):
        read(write(tmp_path, src), volume="walls")
    with pytest.raises(FormatError, match=r"volume='walls' in a periodic scene"):
        read(PERI, cell=CELL, volume="walls")


def test_cli_volume_walls_on_vtk(capsys):
    from granfabric.cli import main

    assert main(["analyze", str(WALLS), "--volume", "walls", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["n_contacts"] == EXP["walls"]["ninteractions_real_sphere_sphere"]
    assert out["n_wall_contacts"] == EXP["walls"]["ninteractions_real"] - out["n_contacts"]


def test_cli_volume_walls_with_format_yade_vtk(capsys):
    from granfabric.cli import main

    assert main(["analyze", str(WALLS), "--format", "yade-vtk", "--volume", "walls", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["n_wall_contacts"] == 166
