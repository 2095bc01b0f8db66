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

from ._strict import check_magnitude

if TYPE_CHECKING:
    from .lammps import DumpBlock

__all__ = [
    "BOX_TOLERANCE",
    "MAX_ID",
    "ROUNDING_TOLERANCE",
    "TOUCH_TOLERANCE",
    "atom_particles",
    "cell_of_dim",
    "check_inside",
    "check_same_box",
    "check_touching",
    "check_unique_pairs",
    "detect_dim",
    "integer_ids",
    "positions",
    "sphere_contacts",
]

#: Integers above this cannot all be represented in the float64 the parser reads.
MAX_ID = 2**53

#: How far (a fraction of the box edge, plus the largest atom diameter) an atom may lie outside
#: the box along a non-periodic axis: LAMMPS moves shrink-wrapped boundaries and drops lost atoms
#: only when it rebuilds its neighbour lists, so between rebuilds atoms stray by up to half the skin.
BOX_TOLERANCE = 0.05

#: A contact's two atoms touch when ``|l| <= (r1 + r2) (1 + TOUCH_TOLERANCE) + ROUNDING_TOLERANCE B``,
#: ``B`` the largest absolute coordinate of the box: LAMMPS' ``compute pair/local ... cutoff radius``
#: (the README recipe) and LIGGGHTS' ``pair/gran/local`` list only pairs with ``|l| < r1 + r2``.
TOUCH_TOLERANCE = 1e-3

#: Round-off of coordinates printed with 6 significant digits is at most 5e-6 of their magnitude;
#: a branch vector's length is off by at most about 2e-5 of the largest coordinate of the box.
ROUNDING_TOLERANCE = 2e-5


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
        Missing ids or positions, invalid values, a coordinate beyond
        1e100 (distances would overflow; naming the line).
    """
    cols = set(block.columns)
    pos = positions(block, cell)[:, :dim]
    check_magnitude(pos, block.path, lambda i: block.first_line + i, "position")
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
    ids = integer_ids(block, "id")
    try:
        return Particles(ids, pos, radius=radius, velocity=vel, angular_velocity=om, mass=mass)
    except ContactDataError as exc:
        index = exc.index
        if index is None and exc.field == "ids":  # a repeated id: name its second row
            order = np.argsort(ids, kind="stable")
            s = ids[order]
            index = int(order[1:][s[1:] == s[:-1]].min())
        line = None if index is None else block.first_line + index
        raise FormatError(str(exc), path=block.path, line=line, column="id" if exc.field == "ids" else None) from None


def check_inside(block: DumpBlock, cell: Cell) -> None:
    """Refuse atoms outside the box: along a non-periodic axis, and along every axis for wrapped positions.

    Unwrapped positions (``xu``, ``xsu``) are checked along the
    non-periodic axes only (along a periodic one they leave the box by
    design).  An atom may stray outside by :data:`BOX_TOLERANCE` of the
    edge plus the largest diameter (LAMMPS moves boundaries, remaps atoms
    into a periodic box and drops lost atoms only when it rebuilds its
    neighbour lists).  Further out, the box lines and the positions
    contradict each other (a box line swapped or edited).

    Raises
    ------
    FormatError
        Naming the row of the first atom too far outside.
    """
    cols = set(block.columns)
    wrapped = {"x", "y", "z"} <= cols or ({"xs", "ys", "zs"} <= cols and not {"xu", "yu", "zu"} <= cols)
    axes = [k for k in range(3) if wrapped or not cell.periodic[k]]
    if not axes or block.data is None or not len(block.data):
        return
    r = positions(block, cell)
    s = np.linalg.solve(cell.matrix.T, (r - cell.origin).T).T  # fractional coordinates
    diameter = 0.0
    if "radius" in cols:
        diameter = 2 * float(np.max(np.abs(block.column("radius"))))
    elif "diameter" in cols:
        diameter = float(np.max(np.abs(block.column("diameter"))))
    lengths = np.linalg.norm(cell.matrix, axis=1)
    for k in axes:
        tol = BOX_TOLERANCE + diameter / lengths[k]
        out = (s[:, k] < -tol) | (s[:, k] > 1 + tol)
        if out.any():
            i = int(np.flatnonzero(out)[0])
            raise FormatError(
                f"atom {float(block.column('id')[i]) if 'id' in cols else i:g} lies outside the box along "
                f"{'the non-periodic axis ' if not cell.periodic[k] else ''}{'xyz'[k]} (fractional coordinate "
                f"{s[i, k]:.4g}): the box lines "
                f"(line {block.box_line}) and the positions disagree",
                path=block.path,
                line=block.first_line + i,
            )


def check_same_box(atoms: DumpBlock, other: DumpBlock) -> None:
    """Refuse a contact (or wall) dump whose box differs from the atom dump's at the same timestep.

    Both dumps print the one simulation box of that timestep; they may
    differ by the round-off of 6 significant digits (1e-6 of the largest
    edge), no more.

    Raises
    ------
    FormatError
        Naming the first box line of ``other`` that differs.
    """
    a, b = np.asarray(atoms.bounds), np.asarray(other.bounds)
    if atoms.box_header.split() != other.box_header.split() or a.shape != b.shape:
        raise FormatError(
            f"box header {other.box_header!r} differs from the atom dump's {atoms.box_header!r}",
            path=other.path,
            line=None if other.box_line is None else other.box_line - 1,
        )
    scale = float(np.max(np.abs(a[:, 1] - a[:, 0])))
    bad = np.flatnonzero((np.abs(a - b) > 1e-6 * scale).any(axis=1))
    if len(bad):
        r = int(bad[0])
        raise FormatError(
            f"box line differs from the atom dump's ({atoms.path}"
            + ("" if atoms.box_line is None else f", line {atoms.box_line + r}")
            + ") at the same timestep",
            path=other.path,
            line=None if other.box_line is None else other.box_line + r,
        )


def check_unique_pairs(block: DumpBlock, id1: np.ndarray, id2: np.ndarray) -> None:
    """Refuse a contact listed twice (the same two atom ids, in either order).

    A hash table (O(n)); the sort that names the row runs only when there is a duplicate.

    Raises
    ------
    FormatError
        ``duplicated contact between atoms a and b``, naming the second row.
    """
    if not len(id1):
        return
    import pandas as pd

    a, b = np.minimum(id1, id2), np.maximum(id1, id2)
    key = a * (int(b.max()) + 1) + b
    if pd.Index(key).is_unique:
        return
    order = np.argsort(key, kind="stable")
    s = key[order]
    i = int(order[1:][s[1:] == s[:-1]].min())
    raise FormatError(f"duplicated contact between atoms {a[i]} and {b[i]}", path=block.path, line=block.first_line + i)


def box_scale(cell: Cell) -> float:
    """The largest absolute coordinate of the box's corners (the scale of the coordinates' round-off)."""
    H, o = cell.matrix, cell.origin
    d = len(H)
    corners = o + np.array([[(k >> j) & 1 for j in range(d)] for k in range(1 << d)], float) @ H
    return float(np.abs(corners).max())


def check_touching(
    block: DumpBlock,
    branch: np.ndarray,
    radius: np.ndarray | None,
    pair: tuple[np.ndarray, np.ndarray],
    cell: Cell,
    hint: str,
) -> None:
    """Refuse a contact between atoms that do not touch (see :data:`TOUCH_TOLERANCE`).

    Nothing is checked when the atom dump has no radii.  ``hint`` ends the
    message (what may have gone wrong with this format).

    Raises
    ------
    FormatError
        ``the atoms of N of n contacts do not touch``, naming the first row's line, its atom ids'
        distance and ``r1 + r2``.
    """
    if radius is None or not len(branch):
        return
    ll = np.einsum("ij,ij->i", branch, branch)
    reach = radius[pair[0]] + radius[pair[1]]
    reach *= 1.0 + TOUCH_TOLERANCE
    reach += ROUNDING_TOLERANCE * box_scale(cell)
    bad = ~(ll <= reach * reach)  # NaN fails too
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        rr = radius[pair[0][i]] + radius[pair[1][i]]
        raise FormatError(
            f"the atoms of {int(bad.sum())} of {len(ll)} contacts do not touch: |l| = {np.sqrt(ll[i]):.6g} > "
            f"r1 + r2 = {rr:.6g} at the first (tolerance {TOUCH_TOLERANCE:g} (r1 + r2) + "
            f"{ROUNDING_TOLERANCE:g} of the box's largest coordinate); {hint}",
            path=block.path,
            line=block.first_line + i,
        )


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
                i = int(np.flatnonzero(z != z[0])[0])
                raise FormatError(
                    f"dim=2 but the z coordinates vary (range {np.ptp(z):g})",
                    path=block.path,
                    line=block.first_line + i,
                )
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
