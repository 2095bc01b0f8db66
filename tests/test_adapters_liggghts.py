"""LIGGGHTS reader on files the real simulator wrote (reference_data/liggghts)."""

import gzip
import json
import pathlib

import numpy as np
import pytest
from granfabric.adapters import liggghts
from granfabric.adapters.lammps import iter_dump

from granfabric import FormatError
from granfabric.io import iter_frames, read
from granfabric.stress import love_weber_stress

DATA = pathlib.Path(__file__).resolve().parents[1] / "reference_data" / "liggghts"
CASE = DATA / "oedo3d_walls"
IJ = {"xx": (0, 0), "yy": (1, 1), "zz": (2, 2), "xy": (0, 1), "xz": (0, 2), "yz": (1, 2)}
EXP = json.loads((DATA / "oedo3d_walls.expected.json").read_text())


def frame(tag="full", **kw):
    return read(
        f"{CASE}.atoms_{tag}.dump.gz",
        "liggghts-dump",
        contacts=f"{CASE}.contacts_{tag}.dump.gz",
        walls=f"{CASE}.walls_full.dump.gz",
        **kw,
    )


def rel(sigma, P):
    return max(abs(sigma[IJ[k]] - P[k]) for k in IJ) / max(abs(v) for v in P.values())


@pytest.mark.parametrize("tag, tol", [("full", 1e-12), ("6digit", 1e-6)])
def test_pair_stress_equals_liggghts_virial(tag, tol):
    fr = frame(tag)
    assert fr.step == EXP["step"] and len(fr.particles) == EXP["natoms"]
    assert fr.volume == pytest.approx(EXP["volume"], rel=1e-12)
    assert rel(love_weber_stress(fr.contacts), EXP["pressure_virial"]) < tol


def test_coordination_and_wall_contacts():
    fr = frame()
    assert 2 * len(fr.contacts) == EXP["contact_atom_sum"]
    assert len(fr.wall_contacts) == 98
    assert set(np.unique(fr.wall_contacts.wall)) == {0, 1}
    # walls push on the particles: the particles push the bottom wall down and the top wall up
    fz = fr.wall_contacts.force[:, 2]
    assert (fz[fr.wall_contacts.wall == 0] < 0).all() and (fz[fr.wall_contacts.wall == 1] > 0).all()


def test_wall_box_stress_equals_wall_tractions():
    """Between the walls, sigma_zz (with the wall contacts) equals the force per area on each wall."""
    fr = frame()
    wc = fr.wall_contacts
    z_bottom, z_top = 0.0, 0.0256
    area = 0.0198 * 0.0198
    sigma = love_weber_stress(fr.contacts, volume=area * (z_top - z_bottom), wall_contacts=wc)
    top = wc.force[wc.wall == 1, 2].sum() / area
    bottom = -wc.force[wc.wall == 0, 2].sum() / area
    assert sigma[2, 2] == pytest.approx(top, rel=1e-5) and sigma[2, 2] == pytest.approx(bottom, rel=1e-5)
    pairs_only = love_weber_stress(fr.contacts, volume=area * (z_top - z_bottom))
    assert pairs_only[2, 2] < 0.95 * sigma[2, 2]  # the wall layer matters (9 % here)


def test_keyword_order_does_not_change_the_columns():
    """The probe's two keyword orders wrote byte-identical files; the layout follows the fixed order."""
    a = gzip.decompress((DATA / "keyword_order_a.dump.gz").read_bytes())
    b = gzip.decompress((DATA / "keyword_order_b.dump.gz").read_bytes())
    assert a == b
    block = next(iter_dump(DATA / "keyword_order_a.dump.gz"))
    la = liggghts.column_layout(["pos", "id", "force", "delta", "contactPoint"], len(block.columns))
    lb = liggghts.column_layout(["contactPoint", "delta", "force", "id", "pos"], len(block.columns))
    assert la == lb
    assert la["delta"].start < la["contactPoint"].start


def test_multi_frame_iteration():
    rows = np.loadtxt(DATA / "oedo3d_walls.frames_pressure.txt", comments="#")
    frames = list(
        iter_frames(f"{CASE}.atoms_frames.dump.gz", "liggghts-dump", contacts=f"{CASE}.contacts_frames.dump.gz")
    )
    assert [f.step for f in frames] == [int(r[0]) for r in rows]
    for fr, r in zip(frames, rows, strict=False):
        P = dict(zip(IJ, r[1:7], strict=False))
        assert rel(love_weber_stress(fr.contacts), P) < 5e-3  # mid-run frames, 6 digits (README)


def test_layout_errors():
    with pytest.raises(FormatError, match="unknown pair/gran/local keyword"):
        liggghts.column_layout(["pos", "idd"], 9)
    with pytest.raises(FormatError, match="make 9 columns but the dump has 22"):
        liggghts.column_layout(["pos", "id"], 22)
    with pytest.raises(FormatError, match="make 9 columns but the dump has 22"):
        read(
            f"{CASE}.atoms_full.dump.gz",
            "liggghts-dump",
            contacts=f"{CASE}.contacts_full.dump.gz",
            keywords=["pos", "id"],
        )
    assert liggghts.column_layout(["id", "history", "force"], 11)["history"] == slice(6, 11)  # after force


def test_wrong_periodic_flag_is_loud(tmp_path):
    text = gzip.decompress((DATA / "oedo3d_walls.contacts_full.dump.gz").read_bytes()).decode().splitlines()
    words = text[9].split()
    words[8] = "1" if words[8] == "0" else "0"
    text[9] = " ".join(words)
    bad = tmp_path / "c.dump"
    bad.write_text("\n".join(text) + "\n")
    with pytest.raises(FormatError, match=r"line 10, column 'c_pgl\[9\]': periodic flag"):
        read(f"{CASE}.atoms_full.dump.gz", "liggghts-dump", contacts=bad)
