"""``granfabric analyze FILE --from-particles GAP``: a particle-only file analysed from the command line (issue 16)."""

import json
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
LAM = ROOT / "reference_data" / "lammps"
ATOMS = LAM / "shear3d_triclinic.atoms_full.dump.gz"


def _run(capsys, *args):
    from granfabric.cli import main

    code = main([str(a) for a in args])
    out, err = capsys.readouterr()
    return code, out, err


def test_atom_dump_alone_gives_the_lammps_contacts(capsys):
    code, out, err = _run(capsys, "analyze", ATOMS, "--from-particles", "1e-6", "--json")
    assert code == 0, err
    res = json.loads(out)
    exp = json.loads((LAM / "shear3d_triclinic.expected.json").read_text())
    # the touching pairs are LAMMPS' own contact rows (cutoff radius): 1996, z = 2 x rows / atoms
    assert res["n_contacts"] == 1996 and res["n_particles"] == exp["natoms"]
    assert res["z"] == pytest.approx(2 * 1996 / exp["natoms"], rel=1e-15)
    assert res["contacts"].startswith("geometric") and 0 < res["a"] < 1


@pytest.mark.parametrize(
    "extra, msg",
    [
        (("--bootstrap", "10"), "--from-particles gives force-less contacts of one frame: not with --bootstrap"),
        (("--series",), "not with --series"),
        (("--contacts", LAM / "shear3d_triclinic.contacts_full.dump.gz"), "has 1996 contacts of its own"),
    ],
)
def test_refusals(capsys, extra, msg):
    code, out, err = _run(capsys, "analyze", ATOMS, "--from-particles", "0", *extra)
    assert code == 2 and msg in err and out == ""


def test_the_no_contacts_error_names_the_flag(capsys):
    code, _out, err = _run(capsys, "analyze", ATOMS)
    assert code == 2 and "or --from-particles GAP for geometric contacts (no forces)" in err
