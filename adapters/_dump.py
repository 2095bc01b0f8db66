"""What LAMMPS and LIGGGHTS text dumps share once parsed (private).

Both simulators write the same ``dump custom`` atom files; these functions
turn a parsed atom block (:class:`granfabric.adapters.lammps.DumpBlock`)
into core objects: integer ids, positions (wrapped, unwrapped or scaled),
:class:`~granfabric.contacts.Particles`, the dimension (a flat layer is 2D)
and the contact set of spheres from branch vectors.  Errors name the dump
line of the offending row.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from granfabric.contacts import Cell, ContactSet, Particles
from granfabric.errors import ContactDataError, FormatError, check_choice

if TYPE_CHECKING:
    from .lammps import DumpBlock

__all__ = ["MAX_ID", "atom_particles", "cell_of_dim", "detect_dim", "integer_ids", "positions", "sphere_contacts"]

#: Integers above this cannot all be represented in the float64 the parser reads.
MAX_ID = 2**53


def integer_ids(block: DumpBlock, name: str) -> np.ndarray:
    """Column ``name`` of a block as int64 ids.

    Raises
    ------
    FormatError
        A value that is not an integer below :data:`MAX_ID` (naming its line and column).
    """
    v = block.column(name)
    bad = (v != np.round(v)) | (np.abs(v) > MAX_ID)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise FormatError(
            f"id {float(v[i])!r} is not an integer below 2**53", path=block.path, line=block.first_line + i, column=name
        )
    return v.astype(np.int64)


def positions(block: DumpBlock, cell: Cell) -> np.ndarray:
    """Atom positions, shape (n, 3): from ``x y z``, ``xu yu zu``, ``xs ys zs`` or ``xsu ysu zsu``.

    Scaled coordinates ``s`` become ``origin + s @ H`` with the (triclinic)
    cell matrix ``H`` whose rows are the cell vectors.

    Raises
    ------
    FormatError
        No position columns.
    """
    cols = set(block.columns)
    H = cell.matrix
    for names, scaled in (
        (("x", "y", "z"), False),
        (("xu", "yu", "zu"), False),
        (("xs", "ys", "zs"), True),
        (("xsu", "ysu", "zsu"), True),
    ):
        if set(names) <= cols:
            r = np.column_stack([block.column(c) for c in names])
            if scaled:
                r = cell.origin + r @ H
            return r
    raise FormatError(
        "no atom positions (x y z, xu yu zu, xs ys zs or xsu ysu zsu)",
        path=block.path,
        line=block.first_line - 1,
        expected="position columns",
    )


def atom_particles(block: DumpBlock, cell: Cell, dim: int) -> Particles:
    """The particles of an atom block in ``dim`` dimensions.

    Ids from ``id``; radii from ``radius`` or half of ``diameter``;
    velocities ``vx vy vz``, angular velocities ``omegax omegay omegaz``
    (the z component alone in 2D) and ``mass`` when the dump has them.

    Raises
    ------
    FormatError
        Missing ids or positions, invalid values (naming the line).
    """
    cols = set(block.columns)
    pos = positions(block, cell)[:, :dim]
    radius = None
    if "radius" in cols:
        radius = block.column("radius")
    elif "diameter" in cols:
        radius = 0.5 * block.column("diameter")
    vel = (
        np.column_stack([block.column(c) for c in ("vx", "vy", "vz")])[:, :dim] if {"vx", "vy", "vz"} <= cols else None
    )
    om = None
    if {"omegax", "omegay", "omegaz"} <= cols:
        om = np.column_stack([block.column(c) for c in ("omegax", "omegay", "omegaz")])
        om = om[:, 2] if dim == 2 else om
    mass = block.column("mass") if "mass" in cols else None
    try:
        return Particles(integer_ids(block, "id"), pos, radius=radius, velocity=vel, angular_velocity=om, mass=mass)
    except ContactDataError as exc:
        line = None if exc.index is None else block.first_line + exc.index
        raise FormatError(str(exc), path=block.path, line=line) from None


def detect_dim(block: DumpBlock, cell: Cell, dim: int | None) -> int:
    """The dimension of an atom block: ``dim`` when given, else 2 when every z coordinate is equal.

    Raises
    ------
    OptionError
        ``dim`` is neither None, 2 nor 3.
    FormatError
        ``dim=2`` but the z coordinates vary.
    """
    if dim is not None:
        check_choice("dim", dim, (2, 3))
        if dim == 2:
            z = positions(block, cell)[:, 2]
            if z.size and np.ptp(z) > 0:
                raise FormatError(f"dim=2 but the z coordinates vary (range {np.ptp(z):g})", path=block.path)
        return dim
    z = positions(block, cell)[:, 2]
    return 2 if z.size and np.ptp(z) == 0 else 3


def cell_of_dim(cell: Cell, dim: int) -> Cell:
    """The 3D cell of a dump, or its x-y part for a 2D frame."""
    if dim == 3:
        return cell
    return Cell(cell.matrix[:2, :2], origin=cell.origin[:2], periodic=cell.periodic[:2])


def _row_norms(a: np.ndarray, rows: int = 1 << 16) -> np.ndarray:
    """``np.linalg.norm(a, axis=1)`` (the same numbers), by chunks of rows: no (n, d) temporary."""
    out = np.empty(len(a))
    for s in range(0, len(a), rows):
        out[s : s + rows] = np.linalg.norm(a[s : s + rows], axis=1)
    return out


def sphere_contacts(
    block: DumpBlock,
    id1: np.ndarray,
    id2: np.ndarray,
    branch: np.ndarray,
    f: np.ndarray,
    cp: np.ndarray | None,
    volume: float | None,
    dim: int,
) -> ContactSet:
    """The contact set of disks or spheres from the rows of a contact block.

    Parameters
    ----------
    block : DumpBlock
        The contact block (for the file and line of an error).
    id1, id2 : ndarray (n,)
        Particle ids.
    branch : ndarray (n, dim)
        Branch vectors, centre 1 -> centre 2 (image-resolved).
    f : ndarray (n, dim)
        Forces exerted by particle 1 on particle 2.
    cp : ndarray (n, dim) or None
        Contact points.
    volume : float or None
        Control volume.
    dim : {2, 3}
        Dimension.

    Returns
    -------
    ContactSet
        With normals ``n = l/|l|``; the arrays are used without copies.

    Raises
    ------
    FormatError
        Coincident atoms or an invalid contact, naming its dump line.
    """
    n = len(id1)
    lb = _row_norms(branch)
    if n and (lb == 0).any():
        i = int(np.flatnonzero(lb == 0)[0])
        raise FormatError("contact between coincident atoms", path=block.path, line=block.first_line + i)
    normal, normalize = (branch / lb[:, None], True) if n else (branch, True)
    del lb
    if n:
        # what ContactSet(normalize=True) would do to l/|l|, done in place (one (n, d) array less)
        ln = np.sqrt(np.einsum("ij,ij->i", normal, normal))
        if np.isfinite(ln).all() and (ln > 0).all():
            np.divide(normal, ln[:, None], out=normal)
            normalize = False
        del ln
    try:
        return ContactSet(
            id1, id2, branch, normal, f, contact_point=cp, volume=volume, dim=dim, normalize=normalize, copy=False
        )
    except ContactDataError as exc:
        line = None if exc.index is None else block.first_line + exc.index
        raise FormatError(str(exc), path=block.path, line=line) from None
