"""LAMMPS reader on files the real simulator wrote (reference_data/lammps), and on broken copies."""

import gzip
import json
import pathlib
import shutil

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from granfabric import FormatError
from granfabric.adapters import lammps
from granfabric.fabric import fabric_tensor
from granfabric.io import detect_format, iter_frames, read
from granfabric.stress import love_weber_stress

DATA = pathlib.Path(__file__).resolve().parents[1] / "reference_data" / "lammps"
CASES = ["shear3d_triclinic", "biax2d"]
COMP = ("xx", "yy", "zz", "xy", "xz", "yz")
IJ = {"xx": (0, 0), "yy": (1, 1), "zz": (2, 2), "xy": (0, 1), "xz": (0, 2), "yz": (1, 2)}


def files(case, tag):
    return DATA / f"{case}.atoms_{tag}.dump.gz", DATA / f"{case}.contacts_{tag}.dump.gz"


def expected(case):
    return json.loads((DATA / f"{case}.expected.json").read_text())


def rel_stress_error(sigma, P, dim):
    """Max difference to compute pressure NULL virial, branch index first, relative to the pressure."""
    diffs = [sigma[IJ[k]] - P[k] for k in COMP if max(IJ[k]) < dim]
    return max(abs(d) for d in diffs) / abs(P["scalar"])


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("tag, tol", [("full", 1e-12), ("6digit", 2e-6)])
def test_stress_equals_lammps_virial_pressure(case, tag, tol):
    exp = expected(case)
    fr = read(*files(case, tag)[:1], contacts=files(case, tag)[1])
    assert fr.dim == exp["dimension"] and fr.step == exp["step"]
    assert fr.volume == pytest.approx(exp["volume"], rel=1e-12)
    assert rel_stress_error(love_weber_stress(fr.contacts), exp["pressure_virial"], fr.dim) < tol


@pytest.mark.parametrize("case", CASES)
def test_fabric_equals_lammps_compute_fabric(case):
    """compute fabric contact = 15/2 (F - I/3) in 3D (with 2D frames LAMMPS still uses 3D factors)."""
    exp = expected(case)
    fr = read(files(case, "full")[0], contacts=files(case, "full")[1])
    F = np.zeros((3, 3))
    F[: fr.dim, : fr.dim] = fabric_tensor(fr.contacts)
    A = 7.5 * (F - np.eye(3) / 3)
    ours = np.array([A[IJ[k]] for k in COMP])
    np.testing.assert_allclose(ours, exp["fabric"]["contact"], atol=1e-12)


def test_coordination_number_matches_contact_atom():
    exp = expected("shear3d_triclinic")
    fr = read(files("shear3d_triclinic", "full")[0], contacts=files("shear3d_triclinic", "full")[1])
    assert 2 * len(fr.contacts) == exp["contact_atom_sum"]


def test_multi_frame_iteration_matches_pressure_log():
    rows = np.loadtxt(DATA / "shear3d_triclinic.frames_pressure.txt", comments="#")
    frames = list(iter_frames(DATA / "shear3d_triclinic.atoms_frames.dump.gz",
                              contacts=DATA / "shear3d_triclinic.contacts_frames.dump.gz"))
    assert [f.step for f in frames] == [int(r[0]) for r in rows]
    for fr, r in zip(frames, rows):
        s = love_weber_stress(fr.contacts)
        P = dict(zip(COMP, r[1:7]))
        P["scalar"] = np.trace(s) / 3
        # these dumps have 6 significant digits and mid-run (half-step) damping forces
        assert rel_stress_error(s, P, 3) < 1e-4


def test_detection_and_2d_rule():
    a, c = files("biax2d", "full")
    assert detect_format(a) == "lammps-dump"
    fr = read(a, contacts=c)
    assert fr.dim == 2 and fr.metadata["dim_rule"] == "z constant"
    assert fr.volume == pytest.approx(expected("biax2d")["volume"])
    fr3 = read(a, contacts=c, dim=3)
    assert fr3.dim == 3


def test_triclinic_branch_vectors_cross_the_boundary():
    fr = read(*files("shear3d_triclinic", "full")[:1], contacts=files("shear3d_triclinic", "full")[1])
    # every branch vector is a contact distance (< 1.4 diameters), not a box length
    assert fr.contacts.branch_length.max() < 1.45
    p = fr.particles
    raw = p.position[p.index_of(fr.contacts.id2)] - p.position[p.index_of(fr.contacts.id1)]
    assert (np.linalg.norm(raw, axis=1) > 5).sum() > 50  # many contacts do cross the periodic boundary


# ------------------------------------------------------------------ bad input
def unpacked(tmp_path, case="shear3d_triclinic", tag="full"):
    out = []
    for src in files(case, tag):
        dst = tmp_path / src.name.replace(".gz", "")
        dst.write_bytes(gzip.decompress(src.read_bytes()))
        out.append(dst)
    return out


def edit_line(path, lineno, new):
    lines = path.read_text().splitlines(keepends=True)
    lines[lineno - 1] = new
    path.write_text("".join(lines))


def test_truncated_frame(tmp_path):
    a, c = unpacked(tmp_path)
    lines = c.read_text().splitlines(keepends=True)
    c.write_text("".join(lines[:100]))
    with pytest.raises(FormatError, match=r"line 101: frame at timestep 162000 is truncated: 91 of 1996 rows"):
        read(a, contacts=c)


def test_bad_value_names_line_and_column(tmp_path):
    a, c = unpacked(tmp_path)
    edit_line(c, 12, "3 12 118 0.96 289.4 -140.0 nan -29.8 -53.7 -13.6 62.9\n")
    with pytest.raises(FormatError, match=r"contacts_full.dump, line 12, column 'c_pl\[4\]': non-finite value 'nan'"):
        read(a, contacts=c)
    edit_line(c, 12, "3 12 118 0.96 289.4 -140.0 abc -29.8 -53.7 -13.6 62.9\n")
    with pytest.raises(FormatError, match=r"line 12, column 'c_pl\[4\]': non-numeric value 'abc'"):
        read(a, contacts=c)
    edit_line(c, 12, "3 12 118 0.96 289.4\n")
    with pytest.raises(FormatError, match=r"line 12: row has 5 values, the header names 11 columns"):
        read(a, contacts=c)


def test_unknown_atom_and_duplicate_contact(tmp_path):
    a, c = unpacked(tmp_path)
    lines = c.read_text().splitlines(keepends=True)
    w = lines[10].split()
    edit_line(c, 11, " ".join([w[0], "99999"] + w[2:]) + "\n")
    with pytest.raises(FormatError, match=r"line 11, column 'c_pp\[1\]': contact names atom id 99999"):
        read(a, contacts=c)
    lines[11] = lines[10]
    c.write_text("".join(lines))
    with pytest.raises(FormatError, match=r"line 12: duplicated contact between atoms"):
        read(a, contacts=c)


def test_mismatched_timesteps_and_kinds(tmp_path):
    a, c = unpacked(tmp_path)
    edit_line(c, 2, "162001\n")
    with pytest.raises(FormatError, match="timestep 162001 of the contact dump does not match timestep 162000"):
        read(a, contacts=c)
    with pytest.raises(FormatError, match="this is a dump local"):
        read(c)


def test_mapping_errors(tmp_path):
    a, c = files("shear3d_triclinic", "full")
    with pytest.raises(FormatError, match="unknown mapping key"):
        read(a, contacts=c, bogus="x")
    with pytest.raises(FormatError, match=r"no column 'c_pl\[9\]' in this dump"):
        read(a, contacts=c, force_normal=("c_pl[9]", "c_pl[3]", "c_pl[4]"))
    with pytest.raises(FormatError, match="force_on must be"):
        read(a, contacts=c, force_on="atom")


def test_gzip_garbage_and_bad_header(tmp_path):
    a, c = files("shear3d_triclinic", "full")
    raw = c.read_bytes()
    broken = tmp_path / "broken.dump.gz"
    broken.write_bytes(raw[: len(raw) // 2] + b"garbage" * 10)
    with pytest.raises(FormatError, match="corrupt or truncated compressed data"):
        read(a, contacts=broken)
    text = tmp_path / "hdr.dump"
    text.write_text("ITEM: TIMESTEP\n10\nITEM: NUMBER OF ATOMS\nfive\n")
    with pytest.raises(FormatError, match="line 4: cannot read the number of rows"):
        next(lammps.iter_dump(text))


# ---------------------------------------------------- mutation property test
def independent_parse(text):
    """A deliberately naive parser of one-frame dumps, sharing nothing with the adapter."""
    lines = text.splitlines()
    cols = lines[8].split()[2:]
    rows = [[float(v) for v in ln.split()] for ln in lines[9:]]
    return cols, np.array(rows)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(row=st.integers(0, 50), col=st.integers(0, 10),
       token=st.one_of(st.floats(allow_nan=True, allow_infinity=True).map(repr), st.text("0123456789.e-+x ", max_size=6)))
def test_mutated_real_dump_raises_or_matches_independent_parse(tmp_path, row, col, token):
    src = gzip.decompress(files("shear3d_triclinic", "6digit")[1].read_bytes()).decode()
    lines = src.splitlines()
    keep = lines[:9] + lines[9:60]
    keep[2 + 1] = str(len(keep) - 9)  # NUMBER OF ENTRIES
    words = keep[9 + row].split()
    words[col] = token
    keep[9 + row] = " ".join(words)
    path = tmp_path / "mut.dump"
    path.write_text("\n".join(keep) + "\n")
    try:
        block = next(lammps.iter_dump(path))
    except FormatError:
        return
    cols, ref = independent_parse(path.read_text())
    assert block.columns == cols
    np.testing.assert_array_equal(block.data.to_numpy(), ref)


def test_atom_dump_alone_has_unknown_contacts():
    from granfabric import networks
    from granfabric.errors import MissingFieldError

    fr = read(files("biax2d", "full")[0])
    assert not fr.contacts_known and len(fr.particles) == 900
    with pytest.raises(MissingFieldError, match="without contact information"):
        networks.coordination(fr)
