r"""Many frames -> one table; critical-state detection.

:func:`analyze_series` turns an iterable of :class:`~granfabric.contacts.Frame`
(a list, or a lazy reader over a file with many frames) into a pandas
DataFrame with one row per frame, holding at most one frame (per worker) in
memory at a time.  :func:`critical_state` finds the strain window where the
stress ratio, the coordination number and the solid fraction are stationary
and returns the critical-state means and standard deviations (seed sections
1 and 5: ``mu_c = tan phi_c``, ``z_c``, ``a_c``, ``a_nc``, ``a_tc``).

Strain measures (compression positive, like the stress)
-------------------------------------------------------
* From a periodic **cell** (``frame.cell.matrix``, rows = edge vectors
  ``H``): the incremental deformation gradient between consecutive frames
  ``F = (H_{k-1}^{-1} H_k)^T``, the small-strain increment
  ``de = -(sym F - I)`` with principal values ``de_1 >= ... >= de_d``, and
  the cumulative shear strain ``eps_q = sum (de_1 - de_d)`` (2D
  ``de_1 - de_2``, 3D ``de_1 - de_3``).  Volumetric strain
  ``eps_v = ln(V_0/V)``.
* From axis-aligned pairs of plane **walls** (normals ``+e_a`` and
  ``-e_a``): the extents ``L_a``, log strains ``eps_a = ln(L_a0/L_a)``,
  ``de_a`` their increments, ``eps_q = sum(max_a de_a - min_a de_a)`` and
  ``eps_v = sum_a eps_a``.
"""

from __future__ import annotations

import collections
import dataclasses
import math
from collections.abc import Callable, Iterable, Iterator, Sequence, Sized
from typing import TYPE_CHECKING, Any

import numpy as np

from .contacts import Frame
from .errors import (
    GranfabricError,
    InputTypeError,
    InsufficientDataError,
    MissingColumnError,
    OptionError,
    check_choice,
)
from .stress import sin_friction_angle

if TYPE_CHECKING:
    from concurrent.futures import Future

    import pandas as pd

__all__ = [
    "SERIES_COLUMNS",
    "TYPE_STATISTICS",
    "CriticalState",
    "analyze_series",
    "critical_state",
    "frame_row",
    "type_columns",
]

#: Columns of :func:`analyze_series`, in order.
SERIES_COLUMNS = (
    "frame",
    "step",
    "time",
    "strain_q",
    "strain_v",
    "strain_test",
    "solid_fraction",
    "n_particles",
    "n_contacts",
    "p",
    "q",
    "q_over_p",
    "q_over_p_predicted",
    "q_over_p_exact",
    "q_over_p_axisymmetric",
    "z",
    "z_nonrattler",
    "rattler_fraction",
    "a",
    "a_n",
    "a_t",
    "a_l",
    "q_t_over_q",
    "weak_fraction",
    "weak_p_share",
    "sliding_fraction",
)


#: Statistics of :func:`granfabric.shapes.by_type` that :func:`analyze_series` gives per contact type, as columns
#: ``type_<name>_<statistic>`` (:func:`type_columns`), when the frames carry contact types.
TYPE_STATISTICS = ("n_contacts", "fraction", "share_of_strong", "p_share", "q_share")

#: Frame metadata keys holding the test's own strain, from the prepared state (the bundled solver's biaxial and
#: triaxial tests, and its simple shear), in order of preference.
_TEST_STRAIN_KEYS = ("axial_strain", "shear_strain_test")


# --------------------------------------------------------------------------
# one frame
# --------------------------------------------------------------------------
def _solid_fraction(frame: Frame, volume: float | None) -> float | None:
    p = frame.particles
    if p is None or p.radius is None or volume is None:
        return None
    r = p.radius
    solid = np.pi * np.sum(r**2) if frame.dim == 2 else 4.0 / 3.0 * np.pi * np.sum(r**3)
    return float(solid / volume)


def _wall_extents(frame: Frame) -> dict[int, float]:
    """{axis: extent} for axis-aligned pairs of opposite walls."""
    w = frame.walls
    if w is None or len(w) < 2:
        return {}
    out: dict[int, float] = {}
    d = w.point.shape[1]
    for ax in range(d):
        e = np.zeros(d)
        e[ax] = 1.0
        cos = w.normal @ e
        lo = np.flatnonzero(np.isclose(cos, 1.0, atol=1e-9))  # normal +e: the lower wall
        hi = np.flatnonzero(np.isclose(cos, -1.0, atol=1e-9))
        if lo.size == 1 and hi.size == 1:
            out[ax] = float((w.point[hi[0]] - w.point[lo[0]]) @ e)
    return out


def _geometry(frame: Frame) -> tuple[str, Any] | None:
    if frame.cell is not None:
        return ("cell", np.array(frame.cell.matrix))
    ext = _wall_extents(frame)
    if ext:
        return ("walls", ext)
    return None


def frame_row(
    frame: Frame,
    *,
    mu_s: float | None = None,
    xi: float = 1.0,
    method: str = "exact",
    min_contacts: int | None = None,
    errors: str = "raise",
) -> dict[str, Any]:
    r"""The per-frame quantities of :func:`analyze_series` (without strains).

    ``p, q, q_over_p`` from the Love-Weber stress (seed eq. sig),
    ``q_over_p_predicted`` (seed eq. qcp / qcp3D, components along the
    principal stress direction), ``q_over_p_exact``,
    ``q_over_p_axisymmetric`` (3D: the two minor stresses averaged; 2D:
    ``q_over_p``), the anisotropies
    ``a, a_n, a_t, a_l`` along the major principal stress direction, the
    tangential share ``q_t/q``, ``z`` (force-bearing contacts, all particles)
    and ``z_nonrattler`` after iterative rattler removal
    (:func:`granfabric.networks.coordination`), the weak fraction and weak
    share of p at ``xi`` (:func:`granfabric.networks.weak_strong`), the
    sliding fraction (when ``mu_s`` is given or in ``frame.metadata``), the
    solid fraction (particle radii and a volume known) and ``strain_test``:
    the test's own strain from the prepared state, where the frame's metadata
    carries it (``axial_strain`` of the bundled solver's biaxial and triaxial
    tests, ``shear_strain_test`` of its simple shear; None otherwise).  The
    first frame of a solver run is written one output interval into the test,
    so its ``strain_test`` is not 0 while the series' own ``strain_q`` (from
    the first frame on) is.  A frame whose contacts carry ``contact_type``
    (and forces) also gets the per-type columns of :func:`type_columns`.

    Parameters
    ----------
    frame : Frame
        One snapshot.
    mu_s : float, optional
        Friction coefficient for the sliding fraction (default
        ``frame.metadata['mu_s']``; no value when neither).
    xi : float
        Weak/strong threshold.
    method : {"exact", "linear"}
        Anisotropy inversion.
    min_contacts : int, optional
        Rattler threshold (default 2).
    errors : {"raise", "nan"}
        What to do when a quantity is undefined for this frame (e.g. no
        contacts yet, zero deviator): raise, or leave it NaN and record the
        reason in the row's ``"notes"``.

    Returns
    -------
    dict
        One value per column of :data:`SERIES_COLUMNS` (None where undefined
        or, for ``frame``, ``strain_q`` and ``strain_v``, not yet known),
        ``"notes"``, the per-type columns (:func:`type_columns`) for a frame
        with contact types, and the private keys ``"_geometry"`` and
        ``"_volume"`` from which :func:`analyze_series` computes the strains
        (and ``"_types"``, from which it fills the types a frame lacks).

    Raises
    ------
    OptionError
        For ``errors`` other than ``"raise"`` and ``"nan"``.
    InsufficientDataError
        With ``errors="raise"``, a quantity undefined for this frame (the
        message names the frame's step).
    """
    from .analysis import analyze
    from .networks import coordination, sliding, weak_strong

    check_choice("errors", errors, ("raise", "nan"))
    c = frame.contacts
    vol = frame.volume
    row: dict[str, Any] = dict.fromkeys(SERIES_COLUMNS)
    notes: list[str] = []
    meta = frame.metadata or {}
    strain_test = next((meta[k] for k in _TEST_STRAIN_KEYS if isinstance(meta.get(k), int | float)), None)
    row.update(
        step=frame.step,
        time=frame.time,
        strain_test=None if strain_test is None else float(strain_test),
        n_contacts=len(c),
        n_particles=None if frame.particles is None else len(frame.particles),
    )
    if vol is None:
        ext = _wall_extents(frame)
        if len(ext) == frame.dim:
            vol = float(np.prod(list(ext.values())))
    row["solid_fraction"] = _solid_fraction(frame, vol)
    cv = c if (c.volume is not None or vol is None) else c.with_volume(vol)

    def attempt(fn: Callable[[], Any], what: str) -> Any:
        try:
            return fn()
        except GranfabricError as exc:
            if errors == "raise":
                if isinstance(exc, InsufficientDataError):
                    where = f"frame step {frame.step}" if frame.step is not None else "frame"
                    raise type(exc)(f"{where}: {what}: {exc}") from exc
                raise
            notes.append(f"{what}: {exc}")
            return None

    an = attempt(lambda: analyze(cv, method=method), "stress and anisotropies")
    if an is not None:
        A = an.anisotropies
        row.update(
            p=an.invariants.p,
            q=an.invariants.q,
            q_over_p=an.q_over_p,
            q_over_p_predicted=an.q_over_p_predicted,
            q_over_p_exact=an.q_over_p_exact,
            q_over_p_axisymmetric=an.q_over_p_axisymmetric,
            a=A.a_signed,
            a_n=A.a_n_signed,
            a_t=A.a_t_signed,
            a_l=A.a_l_signed,
        )
        if an.split.q != 0:
            row["q_t_over_q"] = an.split.q_t_over_q
    co = attempt(lambda: coordination(frame, min_contacts=min_contacts), "coordination")
    if co is not None:
        row.update(z=co.z, z_nonrattler=co.z_nonrattler, rattler_fraction=co.rattler_fraction)
        if row["n_particles"] is None:
            row["n_particles"] = co.n_particles
    ws = attempt(lambda: weak_strong(cv, xi=xi, method=method), "weak network")
    if ws is not None:
        row.update(weak_fraction=ws.weak_fraction, weak_p_share=ws.weak_p_share)
    if mu_s is not None or "mu_s" in frame.metadata:
        f = frame if mu_s is None else c
        sl = attempt(lambda: sliding(f, mu_s=mu_s, xi=xi), "sliding")
        if sl is not None:
            row["sliding_fraction"] = sl.fraction
    row["_types"] = None
    if c.contact_type is not None and c.forces_known:
        tc = attempt(lambda: type_columns(c), "statistics by contact type")
        if tc is not None:
            row.update(tc)
            row["_types"] = any(k.endswith("_q_share") and v is not None for k, v in tc.items())
    row["_geometry"] = _geometry(frame)
    row["_volume"] = vol
    row["notes"] = "; ".join(notes)
    return row


def type_columns(contacts: Any) -> dict[str, Any]:
    r"""The per-contact-type columns of one frame: :data:`TYPE_STATISTICS` of each type present.

    From :func:`granfabric.shapes.by_type`, with ``count="contacts"`` when the
    contacts have ``contact_group`` (the points of an edge-edge contact merged
    into one contact, as Azéma et al. count them) and ``count="points"``
    otherwise; the strong network is :math:`f_n \ge \langle f_n\rangle` over
    those contacts.  For each type present, under its name
    (:data:`granfabric.contacts.CONTACT_TYPES`: ``simple`` for vertex-edge and
    disk contacts, ``double`` for edge-edge; spaces replaced by ``_``):

    * ``type_<name>_n_contacts``: its number of contacts;
    * ``type_<name>_fraction``: its share of all contacts;
    * ``type_<name>_share_of_strong``: its share of the strong network;
    * ``type_<name>_p_share`` and ``type_<name>_q_share``: its shares of
      ``p`` and ``q`` (partial Love-Weber stresses; each sums to 1 over the
      types; ``q_share`` None when the total deviator is 0).

    Parameters
    ----------
    contacts : ContactSet or Frame
        With ``contact_type`` and forces.

    Returns
    -------
    dict
        Only the types present in this set: no column is made up for an
        absent type (:func:`analyze_series` gives a type absent from one frame
        but present in others 0 contacts and 0 shares there, which is what that
        frame has).

    Raises
    ------
    MissingFieldError
        Without ``contact_type`` or forces.
    InsufficientDataError
        An empty set, a non-positive mean normal force or mean stress.
    """
    from .networks.threshold import contacts_of
    from .shapes import by_type

    c = contacts_of(contacts, "type_columns")
    st = by_type(c, count="contacts" if c.contact_group is not None else "points")
    out: dict[str, Any] = {}
    for k, name in enumerate(st.names):
        base = "type_" + name.replace(" ", "_")
        for stat in TYPE_STATISTICS:
            v = getattr(st, stat)
            out[f"{base}_{stat}"] = None if v is None else (int(v[k]) if stat == "n_contacts" else float(v[k]))
    return out


def _type_fill(out: list[dict[str, Any]]) -> list[str]:
    """The per-type columns of a series, in order of first appearance; absent types of a frame filled in place.

    A frame whose type statistics were computed (``_types`` not None) and
    that lacks a type seen in another frame has 0 contacts of it and 0
    shares (``q_share`` 0 only where the frame's deviator is not 0).
    """
    cols: dict[str, None] = {}
    for row in out:
        cols.update((k, None) for k in row if k.startswith("type_"))
    for row in out:
        flag = row.pop("_types", None)
        if flag is None:
            continue
        for k in cols:
            if k not in row:
                row[k] = None if (k.endswith("_q_share") and not flag) else 0
    return list(cols)


def _pack(frame: Frame) -> tuple[Any, ...]:
    # Frame.metadata is a read-only mappingproxy, which pickle refuses; ship a dict
    return (
        frame.contacts,
        frame.particles,
        frame.cell,
        frame.walls,
        frame.wall_contacts,
        frame.step,
        frame.time,
        dict(frame.metadata),
    )


def _row_packed(packed: tuple[Any, ...], kwargs: dict[str, Any]) -> dict[str, Any]:
    c, p, cell, walls, wc, step, time, meta = packed
    return frame_row(Frame(c, p, cell, walls, wc, step, time, meta), **kwargs)


# --------------------------------------------------------------------------
# strains (sequential, in the main process)
# --------------------------------------------------------------------------
class _Strains:
    def __init__(self) -> None:
        self.prev: tuple[str, Any] | None = None
        self.ref: tuple[Any, ...] = ()
        self.eq = 0.0

    def __call__(self, geom: tuple[str, Any] | None, vol: float | None) -> tuple[float | None, float | None]:
        if geom is None:
            return None, None
        kind, g = geom
        if self.prev is not None and self.prev[0] != kind:
            return None, None
        if kind == "cell":
            if self.prev is None:
                self.prev, self.ref = geom, (kind, g, abs(np.linalg.det(g)))
                return 0.0, 0.0
            F = (np.linalg.solve(self.prev[1], g)).T
            de = -(0.5 * (F + F.T) - np.eye(F.shape[0]))
            w = np.linalg.eigvalsh(de)
            self.eq += float(w[-1] - w[0])
            self.prev = geom
            return self.eq, float(np.log(self.ref[2] / abs(np.linalg.det(g))))
        # walls
        if self.prev is None:
            self.prev, self.ref = geom, geom
            return 0.0, 0.0
        axes = sorted(set(g) & set(self.prev[1]) & set(self.ref[1]))
        if not axes:
            return None, None
        de = np.array([np.log(self.prev[1][a] / g[a]) for a in axes])
        if de.size >= 2:
            self.eq += float(de.max() - de.min())
        self.prev = geom
        return (self.eq if de.size >= 2 else None), float(sum(np.log(self.ref[1][a] / g[a]) for a in axes))


# --------------------------------------------------------------------------
# many frames
# --------------------------------------------------------------------------
def _ordered_results(
    submit: Callable[[Frame], Future[dict[str, Any]]], items: Iterable[Frame], max_in_flight: int
) -> Iterator[dict[str, Any]]:
    """Submit lazily, at most ``max_in_flight`` pending, yield results in order."""
    pending: collections.deque[Future[dict[str, Any]]] = collections.deque()
    for item in items:
        pending.append(submit(item))
        if len(pending) >= max_in_flight:
            yield pending.popleft().result()
    while pending:
        yield pending.popleft().result()


def analyze_series(
    frames: Iterable[Frame],
    *,
    mu_s: float | None = None,
    xi: float = 1.0,
    method: str = "exact",
    min_contacts: int | None = None,
    errors: str = "raise",
    progress: bool = True,
    processes: int | None = None,
    client: Any = None,
    max_in_flight: int | None = None,
    total: int | None = None,
) -> pd.DataFrame:
    r"""One row per frame: stress, anisotropies, networks, coordination, strains.

    Columns (:data:`SERIES_COLUMNS`): ``frame`` (0-based position),
    ``step``, ``time``, ``strain_q``, ``strain_v`` (module docstring; None
    without a cell or walls; measured from the first frame of the series),
    ``strain_test`` (the test's own strain from the prepared state where the
    frame's metadata carries it, see :func:`frame_row`), ``solid_fraction`` (particle radii and a volume
    needed), ``n_particles``, ``n_contacts``, ``p``, ``q``, ``q_over_p``,
    ``q_over_p_predicted`` (seed eq. qcp / qcp3D), ``q_over_p_exact``,
    ``q_over_p_axisymmetric``, ``z``,
    ``z_nonrattler``, ``rattler_fraction``, ``a``, ``a_n``, ``a_t``, ``a_l``
    (signed along the major principal stress direction), ``q_t_over_q``,
    ``weak_fraction``, ``weak_p_share``, ``sliding_fraction``, and ``notes``
    (reasons for missing values with ``errors="nan"``).  When the frames'
    contacts carry ``contact_type`` (polygon frames of the bundled solver, or
    a file with a type column), the columns of :func:`type_columns` follow
    ``sliding_fraction``: ``type_<name>_n_contacts``, ``_fraction``,
    ``_share_of_strong``, ``_p_share``, ``_q_share`` for every type present
    in at least one frame (none for a type absent from every frame; 0
    contacts and 0 shares in a frame without it).  Missing values are
    NaN in the table.  ``df.attrs['dim']`` holds the dimension, and
    ``df.attrs['strain_test']`` the metadata key of ``strain_test``
    (``"axial_strain"`` or ``"shear_strain_test"``) when every frame has the same one.

    Memory: frames are consumed one at a time (with a pool: at most
    ``max_in_flight`` frames pending, default ``2 x workers``); only the
    small rows are kept.

    Parameters
    ----------
    frames : iterable of Frame
        A list or a lazy reader (generator).
    mu_s : float, optional
        Friction coefficient for the sliding fraction (default: each
        frame's ``metadata['mu_s']``; no column value when neither).
    xi : float
        Weak/strong threshold.
    method : {"exact", "linear"}
        Anisotropy inversion.
    min_contacts : int, optional
        Rattler threshold (default 2).
    errors : {"raise", "nan"}
        See :func:`frame_row`.
    progress : bool
        Show a tqdm progress bar (on stderr).
    processes : int, optional
        Worker processes (``concurrent.futures.ProcessPoolExecutor``); None
        or 1: in this process.
    client : dask.distributed.Client, optional
        Run the frames on a dask cluster instead (extra ``granfabric[dask]``).
    max_in_flight : int, optional
        Frames submitted to the workers and not yet collected (default
        ``2 x workers``).
    total : int, optional
        Number of frames for the progress bar when ``frames`` has no length.

    Returns
    -------
    pandas.DataFrame
        One row per frame, the columns above.

    Raises
    ------
    InsufficientDataError
        No frames, frames of different dimensions, or (``errors="raise"``) a
        frame where a quantity is undefined; the message names the frame.
    OptionError
        A ``processes`` below 1, both ``processes`` and ``client``, or a bad
        ``errors``.
    InputTypeError
        An item of ``frames`` that is not a :class:`~granfabric.contacts.Frame`.
    """
    import pandas as pd
    from tqdm.auto import tqdm

    kwargs: dict[str, Any] = {"mu_s": mu_s, "xi": xi, "method": method, "min_contacts": min_contacts, "errors": errors}
    if total is None and isinstance(frames, Sized):
        total = len(frames)
    if processes is not None and int(processes) < 1:
        raise OptionError(
            f"processes must be a positive integer, got {processes!r}", option="processes", value=processes
        )
    if client is not None and processes not in (None, 1):
        raise OptionError("give either processes= or client=, not both", option="processes", value=processes)
    pool = None
    dims: set[int] = set()
    strain_keys: set[str | None] = set()

    def tag(frames_: Iterable[Frame]) -> Iterator[Frame]:
        for f in frames_:
            if not isinstance(f, Frame):
                raise InputTypeError(f"analyze_series: expected Frame objects, got {type(f).__name__}", option="frames")
            dims.add(f.dim)
            meta = f.metadata or {}
            strain_keys.add(next((k for k in _TEST_STRAIN_KEYS if isinstance(meta.get(k), int | float)), None))
            yield f

    if client is not None:
        inflight = max_in_flight or 2 * max(1, len(client.scheduler_info().get("workers", {})) or 1)
        rows = _ordered_results(
            lambda f: client.submit(_row_packed, _pack(f), kwargs, pure=False), tag(frames), inflight
        )
    elif processes is not None and int(processes) > 1:
        from concurrent.futures import ProcessPoolExecutor

        pool = ProcessPoolExecutor(int(processes))
        inflight = max_in_flight or 2 * int(processes)
        rows = _ordered_results(lambda f: pool.submit(_row_packed, _pack(f), kwargs), tag(frames), inflight)
    else:
        rows = (frame_row(f, **kwargs) for f in tag(frames))
    strains = _Strains()
    out = []
    try:
        for k, row in enumerate(tqdm(rows, total=total, disable=not progress, desc="frames", unit="frame")):
            row["frame"] = k
            row["strain_q"], row["strain_v"] = strains(row.pop("_geometry"), row.pop("_volume"))
            out.append(row)
    finally:
        if pool is not None:
            pool.shutdown(cancel_futures=True)
    if not out:
        raise InsufficientDataError("analyze_series: no frames")
    if len(dims) > 1:
        raise InsufficientDataError(f"analyze_series: frames of different dimensions {sorted(dims)}")
    type_cols = _type_fill(out)
    df = pd.DataFrame(out, columns=[*SERIES_COLUMNS, *type_cols, "notes"])
    for col in (*SERIES_COLUMNS, *type_cols):
        if col not in ("frame", "step", "time", "n_particles", "n_contacts") and not col.endswith("_n_contacts"):
            df[col] = pd.to_numeric(df[col], errors="coerce").astype(float)
    df.attrs["dim"] = dims.pop()
    if len(strain_keys) == 1 and None not in strain_keys:
        df.attrs["strain_test"] = strain_keys.pop()  # which metadata key strain_test came from, for the plots
    return df


# --------------------------------------------------------------------------
# critical state
# --------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class CriticalState:
    r"""Critical-state window and values (see :func:`critical_state`).

    Attributes
    ----------
    start, stop : int
        Row positions of the window ``[start, stop)`` (the stationary tail).
    start_strain : float or None
        Value of the strain column at ``start``.
    n_points : int
        Rows in the window.
    tested : tuple of str
        Columns required to be stationary.
    tol : float
        Relative tolerance of the stationarity test.
    means, stds : dict
        Of every numeric column over the window, plus ``mu`` (``tan phi``
        per frame, from ``q_over_p``: 2D ``sin phi = q/p``, 3D
        ``sin phi = 3(q/p)/(2 + q/p)``).
    mu_c, z_c, a_c, a_nc, a_tc, q_over_p_c : float or None
        The critical-state means (seed notation).
    """

    start: int
    stop: int
    start_strain: float | None
    n_points: int
    tested: tuple[str, ...]
    tol: float
    means: dict[str, float]
    stds: dict[str, float]

    def _m(self, k: str) -> float | None:
        return self.means.get(k)

    @property
    def mu_c(self) -> float | None:
        """Critical friction coefficient ``tan phi_c`` (mean of ``mu``), None without ``q_over_p``."""
        return self._m("mu")

    @property
    def z_c(self) -> float | None:
        """Critical coordination number (mean of ``z``), None without that column."""
        return self._m("z")

    @property
    def a_c(self) -> float | None:
        """Critical fabric anisotropy (mean of ``a``), None without that column."""
        return self._m("a")

    @property
    def a_nc(self) -> float | None:
        """Critical normal-force anisotropy (mean of ``a_n``), None without that column."""
        return self._m("a_n")

    @property
    def a_tc(self) -> float | None:
        """Critical tangential-force anisotropy (mean of ``a_t``), None without that column."""
        return self._m("a_t")

    @property
    def q_over_p_c(self) -> float | None:
        """Critical stress ratio (mean of ``q_over_p``), None without that column."""
        return self._m("q_over_p")

    def to_dataframe(self) -> pd.DataFrame:
        """The means and standard deviations as a table.

        Returns
        -------
        pandas.DataFrame
            Rows = quantities, columns ``mean`` and ``std``.
        """
        import pandas as pd

        return pd.DataFrame({"mean": self.means, "std": self.stds})

    def to_dict(self) -> dict[str, Any]:
        """The window and the values as one flat dict (the CLI's JSON output).

        Returns
        -------
        dict
            ``start``, ``stop``, ``start_strain``, ``n_points``, ``tested``,
            ``tol``, ``<column>_mean`` and ``<column>_std`` for every averaged
            column, and ``mu_c``, ``z_c``, ``a_c``, ``a_nc``, ``a_tc``,
            ``q_over_p_c``.
        """
        out = {
            "start": self.start,
            "stop": self.stop,
            "start_strain": self.start_strain,
            "n_points": self.n_points,
            "tested": list(self.tested),
            "tol": self.tol,
        }
        for k in self.means:
            out[f"{k}_mean"] = self.means[k]
            out[f"{k}_std"] = self.stds[k]
        for k in ("mu_c", "z_c", "a_c", "a_nc", "a_tc", "q_over_p_c"):
            out[k] = getattr(self, k)
        return out


def _mu_from_qp(qp: np.ndarray, dim: int) -> np.ndarray:
    s = np.clip(sin_friction_angle(qp, dim=dim), -1.0, 1.0)
    with np.errstate(divide="ignore"):
        return np.tan(np.arcsin(s))


def critical_state(
    df: pd.DataFrame,
    *,
    columns: Sequence[str] | None = None,
    strain: str | None = "strain_q",
    tol: float = 0.02,
    min_fraction: float = 0.2,
    min_points: int = 10,
    dim: int | None = None,
) -> CriticalState:
    r"""Find the stationary (critical-state) window of a series and average over it.

    The window is the *longest tail* ``[s, end)`` of the series, at least
    ``max(min_points, min_fraction x length)`` rows long, on which every
    tested column ``y`` is stationary within the relative tolerance ``tol``:

    .. math:: |b|\,(x_{end} - x_s) \le \mathrm{tol}\,|\bar y| \quad\text{and}\quad
              |\bar y_{1st\ half} - \bar y_{2nd\ half}| \le \mathrm{tol}\,|\bar y|

    with ``b`` the least-squares slope of ``y`` against the strain ``x`` (the
    row position when there is no strain column).  Noise does not fail the
    test, drift does.  The means and standard deviations over the window
    give the critical state: ``mu_c = tan phi_c``, ``z_c``, ``a_c``,
    ``a_nc``, ``a_tc`` (seed sections 1 and 5).

    Parameters
    ----------
    df : pandas.DataFrame
        From :func:`analyze_series` (or any table with those columns).
    columns : sequence of str, optional
        Columns that must be stationary; default those of ``q_over_p``,
        ``z``, ``solid_fraction`` present with values.
    strain : str or None
        Column used as the abscissa (default ``strain_q`` when it has values).
    tol : float
        Relative tolerance.
    min_fraction : float
        Shortest acceptable window as a fraction of the rows.
    min_points : int
        Shortest acceptable window in rows.
    dim : int, optional
        For ``mu`` (default ``df.attrs['dim']``, else 2).

    Returns
    -------
    CriticalState
        The window and the means and standard deviations over it.

    Raises
    ------
    InsufficientDataError
        Too few rows, or no stationary tail: the message names the column
        that drifts and by how much on the shortest window.
    OptionError
        A ``tol`` that is not positive.
    MissingColumnError
        A column of ``columns`` that the table lacks (a ``KeyError``).
    """
    if not tol > 0:
        raise OptionError(f"tol must be positive, got {tol!r}", option="tol", value=tol)
    if columns is None:
        columns = [c for c in ("q_over_p", "z", "solid_fraction") if c in df and df[c].notna().any()]
    columns = tuple(columns)
    if not columns:
        raise InsufficientDataError("critical state: none of q_over_p, z, solid_fraction has values")
    for c in columns:
        if c not in df:
            raise MissingColumnError(
                f"critical state: no column {c!r}; available: {', '.join(map(str, df.columns))}", column=c
            )
    n = len(df)
    min_len = max(int(min_points), math.ceil(min_fraction * n))
    if n < min_len or n < 4:
        raise InsufficientDataError(f"critical state: {n} rows, need at least {max(min_len, 4)}")
    Y = df[list(columns)].to_numpy(dtype=float)
    if np.isnan(Y).any():
        bad = columns[int(np.flatnonzero(np.isnan(Y).any(axis=0))[0])]
        raise InsufficientDataError(
            f"critical state: column {bad!r} has missing values; drop those rows or pass columns="
        )
    if strain is not None and strain in df and df[strain].notna().all():
        x = df[strain].to_numpy(dtype=float)
        xname = strain
    else:
        x = np.arange(n, dtype=float)
        xname = None

    def drift(s: int) -> np.ndarray:
        xs, ys = x[s:], Y[s:]
        m = ys.mean(axis=0)
        scale = np.maximum(np.abs(m), 1e-300)
        xc = xs - xs.mean()
        den = float(xc @ xc)
        slope = (xc @ (ys - m)) / den if den > 0 else np.zeros(ys.shape[1])
        span = xs.max() - xs.min()
        h = len(xs) // 2
        halves = np.abs(ys[:h].mean(axis=0) - ys[h:].mean(axis=0))
        return np.maximum(np.abs(slope) * span, halves) / scale

    start = None
    for s in range(n - min_len + 1):
        if np.all(drift(s) <= tol):
            start = s
            break
    if start is None:
        d = drift(n - min_len)
        k = int(np.argmax(d))
        raise InsufficientDataError(
            f"no stationary window: over the last {min_len} of {n} rows, {columns[k]!r} drifts by "
            f"{100 * d[k]:.3g}% of its mean (tolerance {100 * tol:.3g}%); the series has not reached a critical state"
        )
    win = df.iloc[start:]
    num = win.select_dtypes(include=[np.number])
    means = {c: float(num[c].mean()) for c in num.columns if num[c].notna().any() and c != "frame"}
    stds = {c: float(num[c].std(ddof=1)) for c in means}
    if "q_over_p" in win and win["q_over_p"].notna().all():
        mu = _mu_from_qp(win["q_over_p"].to_numpy(float), dim or df.attrs.get("dim", 2))
        means["mu"], stds["mu"] = float(mu.mean()), float(mu.std(ddof=1))
    return CriticalState(
        start,
        n,
        None if xname is None else float(x[start]),
        n - start,
        columns,
        float(tol),
        means,
        stds,
    )
