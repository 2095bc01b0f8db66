"""Turn solver states into granfabric frames, and store frames on disk.

On-disk format (``granfabric-nscd`` version 1)
----------------------------------------------
One compressed NumPy archive (``numpy.savez_compressed``) per frame, named
``frame_<step:08d>.npz``, in a run directory.  Each archive holds:

=====================  ============  =========================================
key                    shape         meaning
=====================  ============  =========================================
``format``             ()            the string ``"granfabric-nscd"``
``version``            ()            1
``dim``                ()            2 or 3
``step``, ``time``     ()            step number and time
``c_id1``, ``c_id2``   (N,)          contact particle ids (particle 1, 2)
``c_branch``           (N, d)        centre 1 -> centre 2
``c_normal``           (N, d)        unit normal 1 -> 2
``c_force``            (N, d)        force by 1 on 2 (impulse / h)
``c_point``            (N, d)        contact point
``volume``             ()            control volume (NaN when unknown)
``p_ids``              (P,)          particle ids
``p_position``         (P, d)        centres at the end of the step
``p_radius``           (P,)
``p_velocity``         (P, d)
``p_angvel``           (P,) / (P,3)  angular velocity
``p_mass``             (P,)
``w_names``            (W,)          wall names (str)
``w_point``            (W, d)        a point of each wall plane
``w_normal``           (W, d)        unit normal into the sample
``w_force``            (W, d)        total force by the particles on the wall
``wc_particle``        (K,)          particle id of each particle-wall contact
``wc_wall``            (K,)          wall index
``wc_normal``          (K, d)        unit normal particle -> wall
``wc_force``           (K, d)        force by the particle on the wall
``wc_branch``          (K, d)        particle centre -> contact point
``cell_matrix``        (d, d)        bounding box edges (optional)
``cell_origin``        (d,)
``metadata``           ()            JSON text of the frame's metadata
=====================  ============  =========================================

Contacts are the force-carrying ones (``f . n > 0``), with their geometry
in the configuration ``q_m`` where the contact problem was solved, so that
branch vectors, normals and forces are mutually consistent.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path

import numpy as np

from ..contacts import Cell, ContactSet, Frame, Particles, WallContacts, Walls
from ..errors import FormatError

__all__ = ["FORMAT", "VERSION", "frame_from_state", "read_frames", "write_frame", "write_frames"]

FORMAT = "granfabric-nscd"
VERSION = 1


def frame_from_state(sim, *, box=None, metadata: Mapping | None = None) -> Frame:
    """Build a :class:`~granfabric.Frame` from the last step of a simulation.

    Parameters
    ----------
    sim : ContactDynamics
    box : Box, optional
        Gives the control volume (the wall-bounded box in ``q_m``) and the
        bounding :class:`~granfabric.Cell` (non-periodic).
    metadata : mapping, optional
        Added to the frame metadata (after the solver's own entries).
    """
    d = sim.dim
    h = sim.dt
    xm = sim._xm
    c1, c2, P = sim.c1, sim.c2, sim.P
    nrm = sim.normal
    pn = np.einsum("ij,ij->i", P, nrm) if len(c1) else np.zeros(0)
    act = pn > 0
    pp = act & (c2 >= 0)
    i, j = c1[pp], c2[pp]
    volume = None
    cell = None
    if box is not None:
        lo, hi = box.bounds(sim._ptm)
        volume = float(np.prod(hi - lo))
        cell = Cell(matrix=np.diag(hi - lo), origin=lo, periodic=(False,) * d)
    contacts = ContactSet(
        id1=sim.ids[i],
        id2=sim.ids[j],
        branch=xm[j] - xm[i],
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
    walls = None
    wcs = None
    if sim.walls:
        walls = Walls(
            names=tuple(wl.name for wl in sim.walls),
            point=np.array([wl.point for wl in sim.walls]),
            normal=np.array([wl.normal for wl in sim.walls]),
            force=sim.wall_forces(),
        )
        pw = act & (c2 < 0)
        wcs = WallContacts(
            particle=sim.ids[c1[pw]],
            wall=-c2[pw] - 1,
            normal=nrm[pw],
            force=P[pw] / h,
            branch=sim._r1[pw, None] * nrm[pw],
        )
    info = sim.last
    meta = {
        "source": "granfabric.nscd",
        "dt": h,
        "theta": sim.theta,
        "signorini": sim.signorini,
        "mu_s": sim.mu,
        "tol": sim.tol,
        "norm": sim.norm,
        "contacts": "force-carrying (f.n > 0), geometry at q_m",
    }
    if info is not None:
        meta.update(
            solver_iterations=info.iterations,
            solver_converged=info.converged,
            solver_quad_dv=info.quad_dv,
            solver_mean_dvor=info.mean_dvor,
            max_overlap=info.max_overlap,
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


def _jsonable(value):
    if isinstance(value, (np.floating, np.integer, np.bool_)):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, Mapping):
        return {str(k): _jsonable(v) for k, v in value.items()}
    return value


def write_frame(frame: Frame, path) -> Path:
    """Write one frame as a compressed ``.npz`` archive (format above)."""
    c = frame.contacts
    d = frame.dim
    arrays = {
        "format": np.array(FORMAT),
        "version": np.array(VERSION),
        "dim": np.array(d),
        "step": np.array(-1 if frame.step is None else frame.step),
        "time": np.array(np.nan if frame.time is None else frame.time),
        "c_id1": c.id1,
        "c_id2": c.id2,
        "c_branch": c.branch,
        "c_normal": c.normal,
        "c_force": c.force if c.force is not None else np.zeros((len(c), d)),
        "c_point": c.contact_point if c.contact_point is not None else np.zeros((0, d)),
        "volume": np.array(np.nan if c.volume is None else c.volume),
        "metadata": np.array(json.dumps(_jsonable(dict(frame.metadata)))),
    }
    p = frame.particles
    if p is not None:
        arrays.update(p_ids=p.ids, p_position=p.position)
        for key, val in (
            ("p_radius", p.radius),
            ("p_velocity", p.velocity),
            ("p_angvel", p.angular_velocity),
            ("p_mass", p.mass),
        ):
            if val is not None:
                arrays[key] = val
    w = frame.walls
    if w is not None:
        arrays.update(w_names=np.array(w.names, dtype=str), w_point=w.point, w_normal=w.normal)
        if w.force is not None:
            arrays["w_force"] = w.force
    wc = frame.wall_contacts
    if wc is not None:
        arrays.update(wc_particle=wc.particle, wc_wall=wc.wall, wc_normal=wc.normal, wc_force=wc.force)
        if wc.branch is not None:
            arrays["wc_branch"] = wc.branch
    if frame.cell is not None:
        arrays.update(cell_matrix=frame.cell.matrix, cell_origin=frame.cell.origin)
    path = Path(path)
    np.savez_compressed(path, **arrays)
    return path


def write_frames(frames: Iterable[Frame], directory) -> Iterator[Frame]:
    """Write each frame to ``directory/frame_<step:08d>.npz`` and pass it on.

    A generator: wrap a frame stream with it to save and analyse at once.
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    for k, fr in enumerate(frames):
        step = fr.step if fr.step is not None else k
        write_frame(fr, directory / f"frame_{step:08d}.npz")
        yield fr


def _read_one(path: Path) -> Frame:
    try:
        z = np.load(path, allow_pickle=False)
    except (OSError, ValueError) as exc:
        raise FormatError(f"not a NumPy .npz archive ({exc})", path=str(path), expected=f"{FORMAT} frame") from None
    with z:
        if "format" not in z.files or str(z["format"]) != FORMAT:
            raise FormatError("missing or wrong 'format' entry", path=str(path), expected=f"format = {FORMAT!r}")
        ver = int(z["version"])
        if ver != VERSION:
            raise FormatError(f"unsupported version {ver}", path=str(path), expected=f"version {VERSION}")
        d = int(z["dim"])
        g = lambda k: z[k] if k in z.files else None  # noqa: E731
        vol = float(z["volume"])
        contacts = ContactSet(
            id1=z["c_id1"],
            id2=z["c_id2"],
            branch=z["c_branch"].reshape(-1, d),
            normal=z["c_normal"].reshape(-1, d),
            force=z["c_force"].reshape(-1, d),
            contact_point=None
            if g("c_point") is None or len(z["c_point"]) != len(z["c_id1"])
            else z["c_point"].reshape(-1, d),
            volume=None if np.isnan(vol) else vol,
            dim=d,
        )
        particles = None
        if g("p_ids") is not None:
            particles = Particles(
                ids=z["p_ids"],
                position=z["p_position"].reshape(-1, d),
                radius=g("p_radius"),
                velocity=g("p_velocity"),
                angular_velocity=g("p_angvel"),
                mass=g("p_mass"),
            )
        walls = None
        if g("w_names") is not None:
            walls = Walls(
                names=tuple(str(s) for s in z["w_names"]),
                point=z["w_point"].reshape(-1, d),
                normal=z["w_normal"].reshape(-1, d),
                force=g("w_force"),
            )
        wcs = None
        if g("wc_particle") is not None:
            wcs = WallContacts(
                particle=z["wc_particle"],
                wall=z["wc_wall"],
                normal=z["wc_normal"].reshape(-1, d),
                force=z["wc_force"].reshape(-1, d),
                branch=g("wc_branch"),
            )
        cell = None
        if g("cell_matrix") is not None:
            cell = Cell(matrix=z["cell_matrix"], origin=z["cell_origin"], periodic=(False,) * d)
        step = int(z["step"])
        t = float(z["time"])
        meta = json.loads(str(z["metadata"]))
    return Frame(
        contacts=contacts,
        particles=particles,
        cell=cell,
        walls=walls,
        wall_contacts=wcs,
        step=None if step < 0 else step,
        time=None if np.isnan(t) else t,
        metadata=meta,
    )


def read_frames(path) -> Iterator[Frame]:
    """Stream the frames stored at ``path``.

    Parameters
    ----------
    path : str or os.PathLike
        A run directory (its ``frame_*.npz`` files are read in name order,
        i.e. by step) or a single ``.npz`` frame file.

    Yields
    ------
    Frame

    Raises
    ------
    FormatError
        On a missing path, an empty directory, or a file that is not a
        ``granfabric-nscd`` frame (the message names the file).
    """
    path = Path(os.fspath(path))
    if path.is_dir():
        files = sorted(path.glob("frame_*.npz"))
        if not files:
            raise FormatError(
                "no frame_*.npz files in this directory", path=str(path), expected="a granfabric-nscd run directory"
            )
    elif path.is_file():
        files = [path]
    else:
        raise FormatError("no such file or directory", path=str(path))
    for f in files:
        yield _read_one(f)


def read_frame(path, *, step: int | None = None) -> Frame:
    """Read one stored frame: the first (or the one at ``step``) of a run directory or a ``.npz`` file."""
    for fr in read_frames(path):
        if step is None or fr.step == step:
            return fr
    raise FormatError(f"no frame at step {step}", path=os.fspath(path))


def sniff(path, head: bytes) -> bool:
    """True for a ``granfabric-nscd`` frame file (a zip archive named ``*.npz``) or run directory."""
    p = Path(os.fspath(path))
    if p.is_dir():
        return any(p.glob("frame_*.npz"))
    return head[:2] == b"PK" and p.suffix == ".npz"
