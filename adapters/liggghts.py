"""LIGGGHTS: ``dump custom`` atoms, ``dump local`` of ``compute pair/gran/local`` and ``wall/gran/local``.

The text format is LAMMPS' (the parser of :mod:`granfabric.adapters.lammps`
is reused).  What is specific, verified on ``reference_data/liggghts``
(LIGGGHTS-PUBLIC 3.8.0, Debian):

* ``compute pair/gran/local`` writes its columns in a **fixed order whatever
  the order of its keywords**: ``pos`` (x1, x2: 6), ``vel`` (6), ``id``
  (id1, id2, periodic flag: 3), ``force`` (3), ``force_normal`` (3),
  ``force_tangential`` (3), ``torque`` (3), ``history`` (as many as the
  pair style stores), ``contactArea`` (1), ``delta`` (1), ``contactPoint``
  (3), ``heatFlux`` (1).  Column names are generic (``c_pgl[k]``), so the
  reader needs the keywords the compute was given (``keywords=``) and
  checks that they account for every column.
* ``force``, ``force_normal``, ``force_tangential`` are the force **on
  particle 1 (first id) by particle 2**; granfabric's force is its opposite.
* The periodic flag says a contact crosses a periodic boundary but gives no
  image shift: branch vectors are rebuilt with the minimum image of the cell,
  and the reader checks that the flag agrees with the image it finds.
* ``compute wall/gran/local`` (mesh walls only): ``pos`` = contact point on
  the wall (3) and particle position (3), ``id`` = mesh index, triangle
  index, particle id, ``force`` on the particle by the wall; its
  ``contactPoint`` columns are zeros (the contact point is in ``pos``).
* Self-consistency is checked where it is cheap: a contact listed twice,
  ``pos`` columns that are not the atom dump's positions (up to a periodic
  image) and a ``delta`` that is not ``r1 + r2 - |l|``, beyond
  :data:`CONSISTENCY_TOLERANCE` of the largest box edge (the round-off of
  6-digit dumps), are FormatErrors naming the row.
* Dump headers print the box with 6 significant digits whatever the line
  format.  With ``contactPoint`` columns in full precision, the periodic
  edges are recovered from the contacts across the boundary
  (:func:`box_from_contact_points`; what was found is in
  ``frame.metadata["box_from_contact_points"]``); otherwise pass ``cell=``
  (e.g. a :class:`~granfabric.contacts.Cell` built from the thermo output)
  when the header is not precise enough.
* The files look like LAMMPS dumps, so the format cannot be told from the
  content: pass ``format="liggghts-dump"`` to :func:`granfabric.io.read`
  (``--format liggghts-dump`` on the command line).
* LIGGGHTS' ``vol`` and ``compute pressure`` use the whole simulation box.
  The Love-Weber stress with the default volume (the box) equals LIGGGHTS'
  pair virial to round-off.  For the stress of the sample between walls,
  pass that volume and include the wall contacts:
  ``love_weber_stress(frame.contacts, volume=V, wall_contacts=frame.wall_contacts)``.
"""

from __future__ import annotations

import os
from collections.abc import Generator, Sequence
from contextlib import closing

import numpy as np

from granfabric.contacts import Cell, ContactSet, Frame, WallContacts
from granfabric.errors import ContactDataError, FormatError

from ._dump import (
    atom_particles,
    cell_of_dim,
    check_inside,
    check_same_box,
    check_touching,
    check_unique_pairs,
    detect_dim,
    integer_ids,
    sphere_contacts,
)
from .lammps import DumpBlock, iter_dump

__all__ = [
    "CONSISTENCY_TOLERANCE",
    "PAIR_KEYWORDS",
    "box_from_contact_points",
    "column_layout",
    "iter_frames",
    "read_frame",
]

#: ``pos`` and ``delta`` may differ from what the atom dump gives by this fraction of the largest
#: box edge: about 10 times the round-off of positions printed with 6 significant digits.
CONSISTENCY_TOLERANCE = 2e-5

#: What a contact between atoms that do not touch may mean (the end of the error's message).
NOT_TOUCHING_HINT = "pair/gran/local lists touching pairs only: the atom dump is not this one's, or the ids are misread"

#: The keywords of the contact recipe in the README, and the only ones whose
#: placement was verified against LIGGGHTS 3.8.0 output.
PAIR_KEYWORDS = ("pos", "id", "force", "force_normal", "force_tangential", "delta", "contactPoint")

# (keyword, width) in the order LIGGGHTS writes them; None = variable width (history)
_ORDER = (
    ("pos", 6),
    ("vel", 6),
    ("id", 3),
    ("force", 3),
    ("force_normal", 3),
    ("force_tangential", 3),
    ("torque", 3),
    ("history", None),
    ("contactArea", 1),
    ("delta", 1),
    ("contactPoint", 3),
    ("heatFlux", 1),
)


def column_layout(keywords: Sequence[str], n_columns: int, *, path: str | None = None, line: int | None = None) -> dict:
    """Column slices of each keyword of ``compute pair/gran/local`` (or wall/gran/local).

    Parameters
    ----------
    keywords : sequence of str
        The keywords given to the compute, in any order.
    n_columns : int
        Number of columns in the dump; fixes the width of ``history``.
    path, line : optional
        The dump and the line of its ``ITEM: ENTRIES`` header, for the errors.

    Returns
    -------
    dict
        keyword -> slice of column positions.

    Raises
    ------
    FormatError
        Unknown keyword, or keywords that do not account for every column.
    """
    known = {k for k, _ in _ORDER}
    bad = [k for k in keywords if k not in known]
    if bad:
        raise FormatError(
            f"unknown pair/gran/local keyword(s) {', '.join(bad)}; known: {', '.join(k for k, _ in _ORDER)}",
            path=path,
            line=line,
        )
    fixed = sum(w for k, w in _ORDER if k in keywords and w is not None)
    hist = n_columns - fixed if "history" in keywords else 0
    if hist < 0 or ("history" not in keywords and fixed != n_columns):
        raise FormatError(
            f"the keywords {' '.join(keywords)} make {fixed} columns but the dump has {n_columns}",
            path=path,
            line=line,
            expected="the keywords given to compute pair/gran/local (keywords=...)",
        )
    out, k = {}, 0
    for name, width in _ORDER:
        if name in keywords:
            w = hist if width is None else width
            out[name] = slice(k, k + w)
            k += w
    return out


def _cols(block: DumpBlock, sl: slice) -> np.ndarray:
    return block.data.iloc[:, sl].to_numpy(dtype=np.float64)


def _int_col(block: DumpBlock, pos: int) -> np.ndarray:
    name = block.columns[pos]
    return integer_ids(block, name)


def _half_resolution(v: np.ndarray) -> np.ndarray:
    """Half the last digit of numbers printed with 6 significant digits (``%g``): 0 for exact zeros."""
    a = np.abs(np.asarray(v, float))
    with np.errstate(divide="ignore"):
        e = np.floor(np.log10(np.where(a > 0, a, 1.0)))
    return np.where(a > 0, 0.5 * 10.0 ** (e - 5), 0.0)


def box_from_contact_points(block: DumpBlock, layout: dict, particles, cell: Cell) -> tuple[Cell, dict]:
    """The periodic box edges recovered from the contact points of contacts across the boundary.

    LIGGGHTS prints ``ITEM: BOX BOUNDS`` with 6 significant digits whatever
    the dump's number format, which puts the volume off by up to a few
    1e-6 and branch vectors across a periodic boundary off by up to the
    same fraction of the box.  ``compute pair/gran/local``'s
    ``contactPoint`` is ``x1 + l r1/(r1 + r2)`` (verified on
    ``reference_data/liggghts``: to 1e-16 on the full-precision dumps), so
    each contact flagged periodic gives the image of particle 2,
    ``x1 + (cp - x1)(r1 + r2)/r1``, whose offset from the atom dump's
    ``x2`` is ``k L`` along each periodic axis (``k`` an integer).  The
    median over the contacts replaces the header's edge when the estimates
    agree with one another better than the header's 6-digit resolution and
    with the header within it, and differ from the header by more than
    their own spread (a box the header prints exactly is kept as it is).

    Parameters
    ----------
    block : DumpBlock
        The pair/gran/local block (needs ``id`` and ``contactPoint``).
    layout : dict
        Its :func:`column_layout`.
    particles : Particles
        With radii.
    cell : Cell
        The header's 3D cell (orthogonal; other cells are returned as they are).

    Returns
    -------
    cell : Cell
        The header's cell, or one with the recovered edges.
    report : dict
        Per periodic axis: the header edge, its 6-digit uncertainty, the
        number of contacts, the estimate and its spread, and whether it was used.
    """
    report: dict = {}
    H = cell.matrix
    if "contactPoint" not in layout or "id" not in layout or particles.radius is None or len(block.data) == 0:
        return cell, report
    if np.count_nonzero(H - np.diag(np.diag(H))):
        return cell, report
    ids = layout["id"]
    flag = _cols(block, slice(ids.start + 2, ids.start + 3))[:, 0] > 0.5
    if not flag.any():
        return cell, report
    try:
        i1 = particles.index_of(_int_col(block, ids.start)[flag])
        i2 = particles.index_of(_int_col(block, ids.start + 1)[flag])
    except ContactDataError:  # refused with its line by _pair_contacts
        return cell, report
    x, r = particles.position, particles.radius
    cp = _cols(block, layout["contactPoint"])[flag]
    image = x[i1] + (cp - x[i1]) * ((r[i1] + r[i2]) / r[i1])[:, None]
    shift = image - x[i2]
    lo = cell.origin if cell.origin is not None else np.zeros(3)
    edges = np.diag(H).copy()
    for a in range(3):
        if not cell.periodic[a]:
            continue
        k = np.round(shift[:, a] / edges[a])
        m = k != 0
        if not m.any():
            continue
        est = shift[m, a] / k[m]
        med, spread = float(np.median(est)), float(est.max() - est.min())
        res = float(_half_resolution(lo[a]) + _half_resolution(lo[a] + edges[a]))
        diff = abs(med - edges[a])
        use = spread <= res and diff <= res + spread and diff > 4 * spread + 4 * np.spacing(edges[a])
        report["xyz"[a]] = {
            "header": float(edges[a]),
            "header_uncertainty": res,
            "contacts": int(m.sum()),
            "estimate": med,
            "spread": spread,
            "used": bool(use),
        }
        if use:
            edges[a] = med
    if not any(v["used"] for v in report.values()):
        return cell, report
    return Cell(np.diag(edges), origin=cell.origin, periodic=cell.periodic), report


def _pair_contacts(block, layout, particles, cell, dim) -> ContactSet:
    if "id" not in layout:
        raise FormatError(
            "pair/gran/local without the 'id' keyword: contacts cannot be matched to particles",
            path=block.path,
            line=block.first_line - 1,
            expected="keyword id",
        )
    ids = layout["id"]
    id1, id2 = _int_col(block, ids.start), _int_col(block, ids.start + 1)
    flag = _cols(block, slice(ids.start + 2, ids.start + 3))[:, 0]
    n = len(id1)
    if "force" in layout:
        f_on_1 = _cols(block, layout["force"])
    elif "force_normal" in layout and "force_tangential" in layout:
        f_on_1 = _cols(block, layout["force_normal"]) + _cols(block, layout["force_tangential"])
    else:
        raise FormatError(
            "pair/gran/local needs 'force' (or force_normal and force_tangential)",
            path=block.path,
            line=block.first_line - 1,
        )
    idx = []
    for k, ids_ in enumerate((id1, id2)):
        try:
            idx.append(particles.index_of(ids_))
        except ContactDataError as exc:
            raise FormatError(
                f"contact names atom id {ids_[exc.index]} that the atom dump lacks",
                path=block.path,
                line=block.first_line + exc.index,
                column=block.columns[ids.start + k],
            ) from None
    check_unique_pairs(block, id1, id2)
    x = particles.position
    raw = x[idx[1]] - x[idx[0]]
    branch = cell.minimum_image(raw)
    span = float(np.max(np.linalg.norm(cell.matrix, axis=1)))
    tol = CONSISTENCY_TOLERANCE * span
    if n and "pos" in layout:
        pos = _cols(block, layout["pos"])
        for k, sl in ((0, slice(0, 3)), (1, slice(3, 6))):
            raw_k = pos[:, sl][:, :dim] - x[idx[k]]
            off = np.abs(cell.minimum_image(raw_k)).max(axis=1)
            # at most one periodic image away: a huge value is a multiple of the edges in floating point
            far = ~(np.abs(raw_k).max(axis=1) <= 1.5 * span)
            off[far] = np.abs(raw_k[far]).max(axis=1)
            if not (off <= tol).all():  # NaN (an overflowing position) fails too
                i = int(np.flatnonzero(~(off <= tol))[0])
                raise FormatError(
                    f"pos of particle {k + 1} is {off[i]:.3g} away from the atom dump's position of atom "
                    f"{(id1, id2)[k][i]} (tolerance {tol:.3g})",
                    path=block.path,
                    line=block.first_line + i,
                    column=block.columns[layout["pos"].start + 3 * k],
                )
    if n and "delta" in layout and particles.radius is not None:
        delta = _cols(block, layout["delta"])[:, 0]
        r = particles.radius
        overlap = r[idx[0]] + r[idx[1]] - np.sqrt(np.einsum("ij,ij->i", branch, branch))
        gap = np.abs(delta - overlap)
        if not (gap <= tol).all():
            i = int(np.flatnonzero(~(gap <= tol))[0])
            raise FormatError(
                f"delta {delta[i]:.6g} is not r1 + r2 - |l| = {overlap[i]:.6g} of the atom dump (tolerance {tol:.3g})",
                path=block.path,
                line=block.first_line + i,
                column=block.columns[layout["delta"].start],
            )
    if n and not np.isin(flag, (0.0, 1.0)).all():
        i = int(np.flatnonzero(~np.isin(flag, (0.0, 1.0)))[0])
        raise FormatError(
            f"periodic flag {float(flag[i])!r} is not 0 or 1",
            path=block.path,
            line=block.first_line + i,
            column=block.columns[ids.start + 2],
            expected="0 or 1",
        )
    shifted = np.any(np.abs(branch - raw) > 1e-9 * np.max(cell.matrix), axis=1)
    disagree = shifted != (flag > 0.5)
    if n and disagree.any():
        i = int(np.flatnonzero(disagree)[0])
        raise FormatError(
            f"periodic flag {int(flag[i])} but the minimum image {'does' if shifted[i] else 'does not'} cross the "
            "boundary: the cell (dump header, 6 digits) or the atom positions do not match the contacts",
            path=block.path,
            line=block.first_line + i,
            column=block.columns[ids.start + 2],
        )
    check_touching(block, branch, particles.radius, (idx[0], idx[1]), cell, NOT_TOUCHING_HINT)
    f = -f_on_1  # force by particle 1 on particle 2
    cp = _cols(block, layout["contactPoint"])[:, :dim] if "contactPoint" in layout else None
    if dim == 2:
        if n and np.abs(f[:, 2]).max() > 0:
            raise FormatError(
                "read as 2D but contact forces have a z component; pass dim=3",
                path=block.path,
                line=block.first_line + int(np.flatnonzero(f[:, 2])[0]),
            )
        f = f[:, :2]
    return sphere_contacts(block, id1, id2, branch, f, cp, cell.volume, dim)


def _wall_contacts(block, layout, particles, cell, dim) -> WallContacts:
    for need in ("pos", "id", "force"):
        if need not in layout:
            raise FormatError(
                f"wall/gran/local needs the keyword {need!r}",
                path=block.path,
                line=block.first_line - 1,
                expected="keywords pos id force",
            )
    pos = _cols(block, layout["pos"])
    contact_point, centre = pos[:, 0:3], pos[:, 3:6]
    ids = layout["id"]
    mesh = _int_col(block, ids.start)
    pid = _int_col(block, ids.start + 2)
    try:
        idx = particles.index_of(pid)
    except ContactDataError as exc:
        raise FormatError(
            f"wall contact names atom id {pid[exc.index]} that the atom dump lacks",
            path=block.path,
            line=block.first_line + exc.index,
        ) from None
    key = np.column_stack([mesh, _int_col(block, ids.start + 1), pid])
    if len(key) and len(np.unique(key, axis=0)) != len(key):
        order = np.lexsort(key.T[::-1])
        s = key[order]
        i = int(order[1:][(s[1:] == s[:-1]).all(axis=1)].min())
        raise FormatError(
            f"duplicated wall contact of atom {pid[i]} with mesh {mesh[i]}, triangle {key[i, 1]}",
            path=block.path,
            line=block.first_line + i,
        )
    span = float(np.max(np.linalg.norm(cell.matrix, axis=1)))
    tol = CONSISTENCY_TOLERANCE * span
    raw_c = centre[:, : cell.dim] - particles.position[idx]
    off = np.abs(cell.minimum_image(raw_c)).max(axis=1) if len(idx) else idx
    if len(idx):
        far = ~(np.abs(raw_c).max(axis=1) <= 1.5 * span)  # at most one periodic image away
        off[far] = np.abs(raw_c[far]).max(axis=1)
    if len(idx) and not (off <= tol).all():
        i = int(np.flatnonzero(~(off <= tol))[0])
        raise FormatError(
            f"pos of the particle is {off[i]:.3g} away from the atom dump's position of atom {pid[i]} "
            f"(tolerance {tol:.3g})",
            path=block.path,
            line=block.first_line + i,
            column=block.columns[layout["pos"].start + 3],
        )
    b = contact_point - centre
    lb = np.linalg.norm(b, axis=1)
    if len(lb) and (lb == 0).any():
        i = int(np.flatnonzero(lb == 0)[0])
        raise FormatError("wall contact point at the particle centre", path=block.path, line=block.first_line + i)
    f_on_particle = _cols(block, layout["force"])
    return WallContacts(
        particle=pid, wall=mesh, normal=(b / lb[:, None])[:, :dim], force=(-f_on_particle)[:, :dim], branch=b[:, :dim]
    )


def iter_frames(
    path,
    contacts=None,
    *,
    walls=None,
    keywords: Sequence[str] = PAIR_KEYWORDS,
    wall_keywords: Sequence[str] | None = None,
    dim: int | None = None,
    cell: Cell | None = None,
) -> Generator[Frame, None, None]:
    """Frames of a LIGGGHTS atom dump paired by timestep with its contact (and wall) dumps.

    Parameters
    ----------
    path : path-like
        ``dump custom`` atom file (needs ``id`` and positions).
    contacts : path-like, optional
        ``dump local`` of ``compute pair/gran/local``.
    walls : path-like, optional
        ``dump local`` of ``compute wall/gran/local``; read into
        ``frame.wall_contacts`` (kept apart from the particle contacts).
    keywords, wall_keywords : sequence of str
        The keywords given to each compute (default :data:`PAIR_KEYWORDS`;
        ``wall_keywords`` defaults to ``keywords``).
    dim : {2, 3}, optional
        Default: 2 when every z coordinate is equal.
    cell : Cell, optional
        Replaces the cell of the dump header (printed with 6 digits).
        Without it, periodic edges are recovered from the contact points
        where they allow it (:func:`box_from_contact_points`).

    Yields
    ------
    Frame
        One per frame of the atom dump.

    Raises
    ------
    FormatError
        Mismatched timesteps, unknown atom ids, keywords that do not account
        for the columns, a periodic flag that disagrees with the minimum image.
    OptionError
        ``dim`` other than None, 2 or 3.
    """
    wall_keywords = tuple(keywords) if wall_keywords is None else tuple(wall_keywords)
    with (
        closing(iter_dump(path)) as a_it,
        closing(iter_dump(contacts) if contacts is not None else _nothing()) as c_it,
        closing(iter_dump(walls) if walls is not None else _nothing()) as w_it,
    ):
        for atoms in a_it:
            if atoms.kind != "ATOMS":
                raise FormatError(
                    "this is a dump local (ENTRIES); pass the atom dump first",
                    path=atoms.path,
                    line=atoms.first_line - 1,
                )
            cell3 = cell if cell is not None else atoms.cell()
            if cell3.dim != 3:
                raise FormatError(
                    "cell= must be the 3D cell of the dump (use dim=2 to read a 2D frame)", path=atoms.path
                )
            d = detect_dim(atoms, cell3, dim)
            cell_d = cell_of_dim(cell3, d)
            particles = atom_particles(atoms, cell3, d)
            check_inside(atoms, cell3)
            meta = {"source": "LIGGGHTS dump", "path": atoms.path, "keywords": list(keywords)}
            cs = ContactSet.empty(d, volume=cell_d.volume)
            wcs = None
            for kind, it, src in (("contacts", c_it, contacts), ("walls", w_it, walls)):
                if src is None:
                    continue
                blk = next(it, None)
                if blk is None:
                    raise FormatError(f"no frame for timestep {atoms.step}", path=os.fspath(src))
                if blk.step != atoms.step:
                    raise FormatError(
                        f"timestep {blk.step} does not match timestep {atoms.step} of the atom dump",
                        path=blk.path,
                        line=blk.step_line,
                    )
                if blk.kind != "ENTRIES":
                    raise FormatError(
                        f"{kind}= must be a dump local file (ITEM: ENTRIES)", path=blk.path, line=blk.first_line - 1
                    )
                check_same_box(atoms, blk)
                kw = keywords if kind == "contacts" else wall_keywords
                layout = column_layout(kw, len(blk.columns), path=blk.path, line=blk.first_line - 1)
                if kind == "contacts":
                    if cell is None:
                        cell3, box = box_from_contact_points(blk, layout, particles, cell3)
                        if box:
                            meta["box_from_contact_points"] = box
                            cell_d = cell_of_dim(cell3, d)
                    cs = _pair_contacts(blk, layout, particles, cell_d, d)
                    meta["contacts_path"] = blk.path
                else:
                    wcs = _wall_contacts(blk, layout, particles, cell_d, d)
                    meta["walls_path"] = blk.path
            yield Frame(
                cs,
                particles=particles,
                cell=cell_d,
                wall_contacts=wcs,
                step=atoms.step,
                time=atoms.time,
                metadata=meta,
                contacts_known=contacts is not None,
            )
        for src, it in ((contacts, c_it), (walls, w_it)):
            extra = next(it, None) if src is not None else None
            if extra is not None:
                raise FormatError(
                    f"this dump has more frames than the atom dump (timestep {extra.step})",
                    path=os.fspath(src),
                    line=extra.step_line,
                )


def _nothing():
    yield from ()


def read_frame(path, contacts=None, *, walls=None, step: int | None = None, **options) -> Frame:
    """Read one frame (the first, or the one at ``step``); see :func:`iter_frames`."""
    with closing(iter_frames(path, contacts, walls=walls, **options)) as frames:
        for fr in frames:
            if step is None or fr.step == step:
                return fr
    raise FormatError(
        f"no frame at timestep {step}" if step is not None else "no frame in this file", path=os.fspath(path)
    )
