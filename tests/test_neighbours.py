"""Geometric contacts from positions and radii: exact lattices, brute force in sheared periodic cells, and what works."""

import numpy as np
import pytest

from granfabric import ContactDataError, InputTypeError, InsufficientDataError, MissingFieldError, OptionError
from granfabric.contacts import Cell, ContactSet, Frame, Particles, from_particles
from granfabric.fabric import anisotropies, fabric_anisotropy, fabric_tensor
from granfabric.networks import coordination, xi_curve
from granfabric.stress import love_weber_stress


def _fcc(n, r=0.5):
    a = 2 * np.sqrt(2) * r  # nearest neighbours touch
    base = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])
    g = np.array([[i, j, k] for i in range(n) for j in range(n) for k in range(n)])
    pos = ((g[:, None, :] + base[None]) * a).reshape(-1, 3)
    return Particles(np.arange(len(pos)) + 100, pos, radius=np.full(len(pos), r)), Cell(np.eye(3) * n * a)


def _hexagonal(n, r=0.5):
    """A triangular lattice of touching disks in its natural triclinic (60 degree) cell."""
    e1, e2 = np.array([2 * r, 0.0]), np.array([r, np.sqrt(3) * r])
    g = np.array([[i, j] for i in range(n) for j in range(n)], float)
    pos = g @ np.array([e1, e2]) + 0.1
    return Particles(np.arange(len(pos)), pos, radius=np.full(len(pos), r)), Cell(n * np.array([e1, e2]))


def test_fcc_has_z_12_and_the_isotropic_fabric():
    p, cell = _fcc(3)
    cs = from_particles(Frame(_empty(3), particles=p, cell=cell, contacts_known=False), gap=1e-9)
    assert cs.geometric and not cs.forces_known and len(cs) == 6 * len(p)
    assert np.all(cs.id1 < cs.id2)
    np.testing.assert_allclose(np.linalg.norm(cs.branch, axis=1), 1.0, rtol=1e-12)
    np.testing.assert_allclose(fabric_tensor(cs), np.eye(3) / 3, atol=1e-12)
    assert fabric_anisotropy(cs).a == pytest.approx(0.0, abs=1e-12)
    co = coordination(cs, p)
    assert co.z == pytest.approx(12.0, rel=1e-15) and co.n_rattlers == 0
    assert co.pk == pytest.approx([1.0])
    assert cs.volume == pytest.approx(cell.volume)


def test_hexagonal_lattice_in_a_triclinic_cell_has_z_6():
    p, cell = _hexagonal(6)
    cs = from_particles(p, cell=cell, gap=1e-9)
    assert len(cs) == 3 * len(p)
    assert coordination(cs, p).z == pytest.approx(6.0, rel=1e-15)
    np.testing.assert_allclose(fabric_tensor(cs), np.eye(2) / 2, atol=1e-12)
    # without periodicity the boundary disks lose their neighbours across the cell
    open_ = from_particles(p, gap=1e-9)
    assert len(open_) < len(cs)


def _empty(d):
    z = np.zeros((0, d))
    return ContactSet([], [], z, z, normal_force=np.zeros(0), dim=d)


def _brute_force(x, r, cell, gap):
    """All pairs by the nearest periodic image (fractional rounding), O(P^2)."""
    H = cell.matrix
    per = np.array(cell.periodic)
    out = {}
    for i in range(len(x)):
        dx = x - x[i]
        s = dx @ np.linalg.inv(H)
        s[:, per] -= np.round(s[:, per])
        dx = s @ H
        dist = np.linalg.norm(dx, axis=1)
        for j in np.flatnonzero(dist <= (1 + gap) * (r + r[i])):
            if j > i:
                out[(i, j)] = dx[j]
    return out


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("periodic", ["all", "some"])
def test_random_packings_in_sheared_periodic_cells_agree_with_brute_force(dim, periodic):
    rng = np.random.default_rng(7 + dim)
    P = 300 if dim == 3 else 200
    L = 12.0 if dim == 3 else 18.0
    H = np.eye(dim) * L
    H[1, 0] = 0.3 * L  # tilt (LAMMPS convention: rows are edges, b = (xy, ly, 0))
    if dim == 3:
        H[2, 0], H[2, 1] = -0.2 * L, 0.1 * L
    flags = (True,) * dim if periodic == "all" else (True, False) + (True,) * (dim - 2)
    cell = Cell(H, origin=np.full(dim, -3.0), periodic=flags)
    s = rng.uniform(0, 1, (P, dim))
    x = cell.origin + s @ H
    r = rng.uniform(0.5, 1.0, P)
    gap = 0.05
    cs = from_particles(Particles(np.arange(P), x, radius=r), cell=cell, gap=gap)
    want = _brute_force(x, r, cell, gap)
    got = {(int(a), int(b)): l for a, b, l in zip(cs.id1, cs.id2, cs.branch, strict=True)}
    assert set(got) == set(want) and len(cs) == len(want) > 100
    for k, l in want.items():
        np.testing.assert_allclose(got[k], l, rtol=1e-12, atol=1e-12)


def test_gap_takes_near_contacts_and_a_negative_gap_only_deep_overlaps():
    x = np.array([[0.0, 0.0], [2.01, 0.0], [0.0, 1.9]])
    p = Particles([1, 2, 3], x, radius=[1.0, 1.0, 1.0])
    assert [(int(a), int(b)) for a, b in zip(*(from_particles(p).id1, from_particles(p).id2), strict=True)] == [(1, 3)]
    assert len(from_particles(p, gap=0.01)) == 2
    assert len(from_particles(p, gap=-0.1)) == 0
    cs = from_particles(p, gap=0.01)
    np.testing.assert_allclose(cs.contact_point[0], [1.005, 0.0])  # midway between the surfaces
    np.testing.assert_allclose(cs.contact_point[1], [0.0, 0.95])


def test_force_quantities_raise_on_a_geometric_set():
    p, cell = _fcc(2)
    cs = from_particles(p, cell=cell, gap=1e-9)
    for f, match in (
        (lambda: cs.f_n, "geometric"),
        (lambda: love_weber_stress(cs), "geometric"),
        (lambda: anisotropies(cs), "geometric"),
        (lambda: xi_curve(cs), "geometric"),
    ):
        with pytest.raises(MissingFieldError, match=match):
            f()
    _ = cs.moments  # the moment pass must not cache a zero f_n
    with pytest.raises(MissingFieldError, match="geometric"):
        _ = cs.f_n
    sub = cs.subset(cs.id1 < 110)
    assert sub.geometric and len(sub) < len(cs)
    assert cs.with_volume(2.0).geometric


def test_bad_input_raises_documented_errors():
    p, _ = _fcc(2)
    with pytest.raises(MissingFieldError, match="'radius'"):
        from_particles(Particles(p.ids, p.position))
    with pytest.raises(OptionError, match="gap must be finite and greater than -1"):
        from_particles(p, gap=-1)
    with pytest.raises(InputTypeError, match="expected a Frame or Particles"):
        from_particles(p.position)
    with pytest.raises(InsufficientDataError, match="less than twice the search distance"):
        from_particles(p, cell=Cell(np.eye(3) * 1.5))
    with pytest.raises(ContactDataError, match="particles 1 and 2 are at the same position"):
        from_particles(Particles([1, 2], np.zeros((2, 3)), radius=[1.0, 1.0]))
    with pytest.raises(ContactDataError, match="a geometric contact set carries no forces"):
        ContactSet([1], [2], [[1.0, 0.0]], [[1.0, 0.0]], normal_force=[1.0], geometric=True)


@pytest.mark.parametrize("case", ["biax2d", "shear3d_triclinic"])
def test_on_lammps_output_the_geometric_contacts_are_lammps_own(case):
    """LAMMPS' granular contact list (dump local) against the pairs found from its atom dump alone."""
    import pathlib

    import granfabric

    L = pathlib.Path(__file__).resolve().parents[1] / "reference_data" / "lammps"
    full = granfabric.read(L / f"{case}.atoms_full.dump.gz", contacts=L / f"{case}.contacts_full.dump.gz")
    cs = from_particles(granfabric.read(L / f"{case}.atoms_full.dump.gz"), gap=1e-6)
    ref = full.contacts

    def key(c):
        return {
            (int(min(a, b)), int(max(a, b))): (1 if a < b else -1) * l
            for a, b, l in zip(c.id1, c.id2, c.branch, strict=True)
        }

    got, want = key(cs), key(ref)
    assert set(got) == set(want) and len(got) == len(ref)
    for k, l in want.items():
        np.testing.assert_allclose(got[k], l, rtol=0, atol=1e-12 * np.abs(ref.branch).max())
    np.testing.assert_allclose(fabric_tensor(cs), fabric_tensor(ref), rtol=1e-13, atol=1e-15)
