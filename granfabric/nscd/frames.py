"""Turn solver states into granfabric frames.

:func:`frame_from_state` builds a :class:`~granfabric.Frame` from the last
step of a :class:`~granfabric.nscd.ContactDynamics` simulation.  Frames are
stored on disk and read back by the ``nscd`` format's adapter
(:mod:`granfabric.adapters.nscd`, whose functions this module re-exports:
:func:`write_frame`, :func:`write_frames`, :func:`read_frames`,
:func:`read_frame`); the file layout is documented there.

Contacts are the force-carrying ones (``f . n > 0``; under the cohesive
law also the tensile ones, ``f . n < 0`` at a contact within the cohesion
range, down to ``-f_c``), with their geometry in the configuration ``q_m``
where the contact problem was solved, so that branch vectors, normals and
forces are mutually consistent.

Under the breakable cohesive law (``cohesion_breakable=True``) frames also
say which of their contacts hold an intact bond: the metadata ``bonded``
(one boolean per particle-particle contact, in the contact set's order) and
``wall_bonded`` (per particle-wall contact), read with :func:`bonded`.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from granfabric.adapters.nscd import FORMAT, VERSION, read_frame, read_frames, sniff, write_frame, write_frames

from ..contacts import Cell, ContactSet, Frame, Particles, WallContacts, Walls
from ..errors import ContactDataError, MissingFieldError, OptionError

__all__ = [
    "FORMAT",
    "VERSION",
    "bonded",
    "frame_from_state",
    "read_frame",
    "read_frames",
    "sniff",
    "write_frame",
    "write_frames",
]


def frame_walls(sim) -> Walls | None:
    """The walls of a simulation (disks, spheres or polygons) as the frame's :class:`~granfabric.Walls`, or None."""
    if not sim.walls:
        return None
    return Walls(
        names=tuple(wl.name for wl in sim.walls),
        point=np.array([wl.point for wl in sim.walls]),
        normal=np.array([wl.normal for wl in sim.walls]),
        force=sim.wall_forces(),
    )


def solver_metadata(sim) -> dict:
    """What every solver frame's metadata records: the source, the settings and the last step's statistics.

    ``sim`` is a :class:`~granfabric.nscd.ContactDynamics` or a
    :class:`~granfabric.nscd.polygon_solver.PolygonDynamics` (whose
    ``solver`` is ``"nlgs"``); ``solver``, ``max_iter`` and ``check_every``
    are the settings of the step that made the frame; the ``solver_*`` keys
    (and ``max_overlap``) come from ``sim.last`` and are absent before the
    first step.
    """
    meta = {
        "source": "granfabric.nscd",
        "dt": sim.dt,
        "theta": sim.theta,
        "signorini": sim.signorini,
        "mu_s": sim.mu,
        "tol": sim.tol,
        "norm": sim.norm,
        "solver": getattr(sim, "solver", "nlgs"),
        "max_iter": sim.max_iter,
        "check_every": sim.check_every,
    }
    info = sim.last
    if info is not None:
        meta.update(
            solver_iterations=info.iterations,
            solver_converged=info.converged,
            solver_capped=info.capped,
            solver_residual=info.residual,
            solver_quad_dv=info.quad_dv,
            solver_quad_dvr=info.quad_dvr,
            solver_mean_dvor=info.mean_dvor,
            solver_finished_by=info.finished_by,
            max_overlap=info.max_overlap,
        )
    return meta


def frame_from_state(sim, *, box=None, metadata: Mapping | None = None) -> Frame:
    """Build a :class:`~granfabric.Frame` from the last step of a simulation.

    Parameters
    ----------
    sim : ContactDynamics or PolygonDynamics
        A :class:`~granfabric.nscd.polygon_solver.PolygonDynamics` is handed to
        :func:`~granfabric.nscd.polygon_solver.polygon_frame` (contact points,
        types and groups).
    box : Box, optional
        Gives the control volume (the wall-bounded box in ``q_m``) and the
        bounding :class:`~granfabric.Cell` (non-periodic).  Ignored when the
        simulation has a periodic cell (:mod:`granfabric.nscd.cell`): the
        frame then carries that cell (its vectors as rows, periodic flags;
        at the end of the step, like the positions), the contacts' branch
        vectors through the periodic images at ``q_m``, the cell volume at
        ``q_m`` as control volume, the particles' fluctuation velocities,
        and the metadata ``periodic``, ``shear_strain`` (``int L_xy dt``),
        ``cell_strain`` and ``velocity_gradient``.
    metadata : mapping, optional
        Added to the frame metadata (after the solver's own entries).

    Returns
    -------
    Frame
        With the cohesive law, the metadata also hold ``cohesion``,
        ``cohesion_rule``, ``wall_cohesion``, ``cohesion_range``,
        ``cohesion_breakable``, ``n_cohesive`` (contacts carrying a cohesion
        impulse) and ``n_tensile`` (particle-particle contacts with
        ``f . n < 0``); with ``cohesion_breakable=True`` also ``bonded``
        (per particle-particle contact of the frame, in order: True when
        it holds an intact bond, i.e. carries the cohesion impulse ``h f_c``
        - within the cohesion range and never broken since the bonds were
        made; every tensile contact is bonded), ``wall_bonded`` (the same
        per particle-wall contact; False where ``wall_cohesion`` is 0) and
        ``n_bonds`` (the solver's intact bonds, :attr:`ContactDynamics.bonds`,
        including those beyond the frame's force-carrying contacts).
    """
    if getattr(sim, "shapes", None) is not None:
        from .polygon_solver import polygon_frame

        return polygon_frame(sim, box=box, metadata=metadata)
    d = sim.dim
    h = sim.dt
    xm = sim._xm
    c1, c2, P = sim.c1, sim.c2, sim.P
    nrm = sim.normal
    pn = np.einsum("ij,ij->i", P, nrm) if len(c1) else np.zeros(0)
    act = pn > 0
    pc = getattr(sim, "_pc", None)
    if pc is not None:
        # tensile cohesive contacts carry force too (beyond the range a contact cannot pull)
        act = act | ((pn < 0) & (pc > 0))
    pp = act & (c2 >= 0)
    i, j = c1[pp], c2[pp]
    volume = None
    cell = None
    branch = xm[j] - xm[i]
    pcell = getattr(sim, "cell", None)
    if pcell is not None:
        # periodic: branch vectors through the images in the cell h_m of q_m, the cell volume, the end-of-step cell
        branch = sim._branch[pp]
        volume = float(sim._vm)
        cell = pcell.frame_cell()
    elif box is not None:
        lo, hi = box.bounds(sim._ptm)
        volume = float(np.prod(hi - lo))
        cell = Cell(matrix=np.diag(hi - lo), origin=lo, periodic=(False,) * d)
    contacts = ContactSet(
        id1=sim.ids[i],
        id2=sim.ids[j],
        branch=branch,
        normal=nrm[pp],
        force=P[pp] / h,
        contact_point=xm[i] + sim._r1[pp, None] * nrm[pp],
        volume=volume,
        dim=d,
        normalize=True,
    )
    particles = Particles(
        ids=sim.ids,
        position=sim.x,
        radius=sim.r,
        velocity=sim.v,
        angular_velocity=sim.w[:, 0] if d == 2 else sim.w,
        mass=sim.m,
    )
    walls = frame_walls(sim)
    wcs = None
    if sim.walls:
        pw = act & (c2 < 0)
        wcs = WallContacts(
            particle=sim.ids[c1[pw]],
            wall=-c2[pw] - 1,
            normal=nrm[pw],
            force=P[pw] / h,
            branch=sim._r1[pw, None] * nrm[pw],
        )
    meta = solver_metadata(sim)
    meta["contacts"] = "force-carrying (f.n > 0), geometry at q_m"
    if pcell is not None:
        meta.update(
            periodic=True,
            shear_strain=pcell.shear_strain,
            cell_strain=pcell.strain.tolist(),
            velocity_gradient=pcell.velocity_gradient.tolist(),
            velocity="fluctuation about the mean flow L (x - origin)",
        )
    if getattr(sim, "cohesive", False):
        meta.update(
            contacts="force-carrying (f.n > 0, or f.n < 0 within the cohesion range), geometry at q_m",
            cohesion=sim.cohesion,
            cohesion_rule=sim.cohesion_rule,
            wall_cohesion=sim.wall_cohesion,
            cohesion_range=sim.cohesion_range,
            cohesion_breakable=getattr(sim, "cohesion_breakable", False),
            n_cohesive=int((pc > 0).sum()) if pc is not None else 0,
            n_tensile=int(((pn < 0) & act & (c2 >= 0)).sum()),
        )
        if getattr(sim, "cohesion_breakable", False):
            # an intact bond within the range carries the cohesion impulse; a broken one (or none) carries 0
            held = pc > 0 if pc is not None else np.zeros(len(c1), dtype=bool)
            bonds = sim.bonds
            meta.update(
                bonded=held[pp].tolist(),
                wall_bonded=held[pw].tolist() if sim.walls else [],
                n_bonds=0 if bonds is None else int(bonds.size),
            )
    if metadata:
        meta.update(metadata)
    return Frame(
        contacts=contacts,
        particles=particles,
        cell=cell,
        walls=walls,
        wall_contacts=wcs,
        step=sim.step_count,
        time=sim.time,
        metadata=meta,
    )


def bonded(frame: Frame, *, walls: bool = False) -> np.ndarray:
    """Which contacts of a frame hold an intact bond (breakable cohesive law).

    Parameters
    ----------
    frame : Frame
        A frame of a simulation with ``cohesion_breakable=True``
        (:func:`frame_from_state`, or one read back from its file).
    walls : bool, default False
        False: one value per particle-particle contact (``frame.contacts``,
        in order); True: per particle-wall contact (``frame.wall_contacts``).

    Returns
    -------
    numpy.ndarray of bool
        True where the contact carries the cohesion impulse of an intact
        bond (metadata ``bonded`` / ``wall_bonded``).

    Raises
    ------
    OptionError
        When ``walls`` is not a bool.
    MissingFieldError
        When the frame has no bonded column (no breakable cohesion, or not
        a solver frame).
    ContactDataError
        When the column's length differs from the frame's contacts.
    """
    if not isinstance(walls, bool):
        raise OptionError(f"walls must be True or False, got {walls!r}", option="walls")
    key = "wall_bonded" if walls else "bonded"
    if key not in frame.metadata:
        raise MissingFieldError(
            key,
            needed_by="bonded",
            hint="written only for the breakable cohesive law, ContactDynamics(cohesion_breakable=True)",
        )
    out = np.asarray(frame.metadata[key], dtype=bool).reshape(-1)
    n = len(frame.contacts) if not walls else (0 if frame.wall_contacts is None else len(frame.wall_contacts))
    if out.shape[0] != n:
        raise ContactDataError(f"'{key}' has {out.shape[0]} values for {n} contacts", field=key)
    return out
