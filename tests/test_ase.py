"""Frames to and from ase.Atoms, on real LAMMPS fixtures; through ASE's own files (traj exact, extxyz)."""

import pathlib

import numpy as np
import pytest

import granfabric as gf
from granfabric import ContactDataError, InputTypeError, MissingFieldError, OptionError
from granfabric.networks import coordination
from granfabric.stress import love_weber_stress

ase = pytest.importorskip("ase")
ase_io = pytest.importorskip("ase.io")

L = pathlib.Path(__file__).resolve().parents[1] / "reference_data" / "lammps"
FIXTURES = {
    2: (L / "biax2d.atoms_full.dump.gz", L / "biax2d.contacts_full.dump.gz"),
    3: (L / "shear3d_triclinic.atoms_full.dump.gz", L / "shear3d_triclinic.contacts_full.dump.gz"),
}


def _frame(dim):
    atoms, contacts = FIXTURES[dim]
    return gf.read(atoms, contacts=contacts)


def _same_particles(a, b):
    pa, pb = a.particles, b.particles
    np.testing.assert_array_equal(pa.ids, pb.ids)
    for k in ("position", "radius", "mass", "angular_velocity"):
        np.testing.assert_array_equal(getattr(pa, k), getattr(pb, k), err_msg=k)
    # velocities go through ASE's momenta (m v, then / m): equal to round-off
    np.testing.assert_allclose(pa.velocity, pb.velocity, rtol=1e-15, atol=1e-300)


@pytest.mark.parametrize("dim", [2, 3])
def test_round_trip_in_memory_keeps_everything(dim):
    f = _frame(dim)
    atoms = f.to_ase(contacts=True)
    assert len(atoms) == len(f.particles) and atoms.info["granfabric_dim"] == dim
    assert list(atoms.pbc[:dim]) == list(f.cell.periodic)
    back = gf.from_ase(atoms)
    assert back.dim == dim and back.step == f.step and back.contacts_known
    _same_particles(f, back)
    np.testing.assert_array_equal(back.cell.matrix, f.cell.matrix)
    np.testing.assert_array_equal(back.cell.origin, f.cell.origin)
    assert back.cell.periodic == f.cell.periodic
    np.testing.assert_array_equal(back.contacts.force, f.contacts.force)
    np.testing.assert_array_equal(love_weber_stress(back.contacts), love_weber_stress(f.contacts))


@pytest.mark.parametrize("dim", [2, 3])
def test_through_an_ase_trajectory_file(tmp_path, dim):
    f = _frame(dim)
    path = tmp_path / "sample.traj"
    ase_io.write(path, f.to_ase())
    back = gf.from_ase(ase_io.read(path))
    # a trajectory keeps positions, cell, masses, momenta and tags (the ids) exactly, no custom arrays
    pa, pb = f.particles, back.particles
    np.testing.assert_array_equal(pb.ids, pa.ids)
    np.testing.assert_array_equal(pb.position, pa.position)
    np.testing.assert_array_equal(pb.mass, pa.mass)
    np.testing.assert_allclose(pb.velocity, pa.velocity, rtol=1e-15, atol=1e-300)
    assert pb.radius is None and pb.angular_velocity is None
    np.testing.assert_array_equal(back.cell.matrix, f.cell.matrix)
    assert not back.contacts_known
    with pytest.raises(MissingFieldError, match="contacts"):
        coordination(back)


def test_through_extxyz_for_ovito_and_paraview(tmp_path):
    f = _frame(3)
    path = tmp_path / "sample.extxyz"
    ase_io.write(path, f.to_ase())
    back = gf.from_ase(ase_io.read(path))
    np.testing.assert_array_equal(back.particles.ids, f.particles.ids)
    scale = np.abs(f.particles.position).max()
    np.testing.assert_allclose(back.particles.position, f.particles.position, rtol=0, atol=1e-7 * scale)
    np.testing.assert_allclose(back.particles.radius, f.particles.radius, rtol=1e-7)
    np.testing.assert_allclose(back.cell.matrix, f.cell.matrix, rtol=0, atol=1e-7 * scale)


def test_atoms_built_by_ase_itself():
    from ase.build import bulk

    atoms = bulk("Cu", "fcc", a=2.0**0.5, cubic=True).repeat((2, 2, 2))  # nearest neighbours at distance 1
    atoms.arrays["radius"] = np.full(len(atoms), 0.5)
    f = gf.from_ase(atoms)
    assert f.dim == 3 and len(f.particles) == 32 and f.cell.periodic == (True, True, True)
    np.testing.assert_array_equal(f.particles.ids, np.arange(32))
    assert f.particles.mass is None and f.particles.velocity is None  # only masses set explicitly are taken
    assert f.volume == pytest.approx(atoms.get_volume(), rel=1e-14)


def test_bad_input_raises_documented_errors():
    f = _frame(2)
    with pytest.raises(InputTypeError, match="to_ase: expected a Frame, got ContactSet"):
        gf.ase.to_ase(f.contacts)
    with pytest.raises(InputTypeError, match=r"from_ase: expected an ase\.Atoms, got Frame"):
        gf.from_ase(f)
    atoms = f.to_ase()
    with pytest.raises(MissingFieldError, match="'diameter'"):
        gf.from_ase(atoms, radius="diameter")
    with pytest.raises(OptionError, match="dim must be one of 2, 3; got 4"):
        gf.from_ase(atoms, dim=4)
    atoms.positions[7, 2] = 0.25
    with pytest.raises(ContactDataError, match=r"position: a 2D frame needs z = 0, atom 7 has z = 0\.25"):
        gf.from_ase(atoms)
    no_particles = gf.Frame(f.contacts)
    with pytest.raises(MissingFieldError, match="'particles'"):
        no_particles.to_ase()
