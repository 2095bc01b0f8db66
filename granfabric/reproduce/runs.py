"""One simulation of a reproduction experiment: preparation, shear, per-frame analysis, and its files.

A :class:`RunSpec` is everything that defines a run; :func:`execute_run`
compacts a sample (:func:`granfabric.nscd.protocols.compact`), shears it
(:func:`~granfabric.nscd.protocols.biaxial` in 2D,
:func:`~granfabric.nscd.protocols.triaxial` in 3D), analyses every frame
(:func:`granfabric.series.analyze_series` plus the network statistics of
:func:`frame_extras`) and writes, in the run's directory,

* ``frames/frame_<step>.npz``: every frame (format ``nscd``, read back by
  :func:`granfabric.read` / :func:`granfabric.iter_frames`);
* ``series.csv``: one row per frame;
* ``result.json``: the run's spec, the preparation, the critical-state
  averages and the timings, written last: a run whose ``result.json`` holds
  the same spec is done, and ``--resume`` skips it.

A spec with ``shape="pentagon"`` compacts and shears regular pentagons
(:class:`~granfabric.nscd.PolygonDynamics`); its frames carry contact types
and groups, so :func:`frame_extras` adds the figures of
:func:`granfabric.shapes.shape_statistics` (both frames, edge-edge shares).
The runs of the seed's three-size distribution (``distribution="seed3"``,
the section 6 samples) get those columns for disks too, so that pentagons
and disks are compared on the same definitions.

The critical state is the stationary window that
:func:`granfabric.series.critical_state` finds on ``q/p``, ``z*`` and
``a``; when there is none the last 30% of the frames stand in, and the
result says so (``critical_window_found``).
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import GranfabricError, InsufficientDataError
from .claims import _jsonable

__all__ = [
    "BULK_MARGIN",
    "NEAR_GAP",
    "SHAPE_COLUMNS",
    "SLIDING_TOL",
    "RunSpec",
    "execute_run",
    "frame_extras",
    "load_run",
]

#: Bulk region of the coordination convention ``z_bulk``: particles whose centre lies at least this many mean
#: diameters from every wall.
BULK_MARGIN = 2.0
#: Relative gap of the near-contact convention ``z_gap``: pairs closer than ``(1 + NEAR_GAP)(r_i + r_j)``.
NEAR_GAP = 1e-2
#: Relative tolerance of the sliding criterion ``|f_t| >= (1 - tol) mu_s f_n`` (the solver's tolerance is 1.7e-4).
SLIDING_TOL = 1e-3
_TAIL = 0.3
#: Frame metadata of the solver's shear tests copied into the series.
_METADATA = (
    "axial_strain",
    "q_over_p_walls",
    "inertial_number",
    "solver_mean_iterations",
    "solver_capped_share",
    "solver_max_residual",
    "shear_strain_test",
    "n_tensile",
)
#: The shapes of a run (:func:`granfabric.nscd.protocols.compact` ``shape=``).
RUN_SHAPES = ("disk", "pentagon")
#: Columns of :func:`frame_extras` with ``shapes``, from the keys of :func:`granfabric.shapes.shape_statistics`
#: (renamed so that they do not collide with the series' ``a, a_n, a_t, a_l``, which count contact points).
SHAPE_COLUMNS = {
    "a_c": "a_c_normal",
    "a_l": "a_l_normal",
    "a_n": "a_n_normal",
    "a_t": "a_t_normal",
    "first_order_normal": "first_order_normal",
    "a_b": "a_b_branch",
    "a_l_branch": "a_l_branch",
    "a_ln": "a_ln_branch",
    "a_lt": "a_lt_branch",
    "first_order_branch": "first_order_branch",
    "double_fraction": "edge_edge_fraction",
    "double_share_of_strong": "edge_edge_share_of_strong",
}


@dataclasses.dataclass(frozen=True)
class RunSpec:
    """Everything that defines one run (its ``result.json`` stores it; equal specs are the same run).

    Lengths in mean diameters, stresses in units of the confining pressure
    (1), times in ``<d> sqrt(rho/p)``.
    """

    experiment: str
    name: str
    dim: int = 2
    n: int = 400
    route: str = "dense"
    mu_s: float = 0.5
    compaction_mu: float | None = None
    size_ratio: float = 2.0
    distribution: str = "uniform"
    inertial: float = 1e-3
    strain: float = 0.3
    every: int = 40
    dt: float = 0.04
    dt_compact: float = 0.05
    max_iter: int = 1000
    max_compaction_steps: int = 20000
    cs_tol: float = 0.05
    seed: int = 0
    test: str = "walls"
    """``"walls"``: biaxial (2D) or triaxial (3D) test between walls; ``"simple_shear"``: simple shear in a
    periodic cell at constant normal stress (``strain`` is then the shear strain)."""
    cohesion: float = 0.0
    """Cohesion number ``eta = f_c / (sigma_3 <d>^(d-1))`` of the shear (walled tests)."""
    pressure: float = 1.0
    """Confining stress of the compaction (and of the shear)."""
    shape: str = "disk"
    """Particle shape, ``"disk"`` or ``"pentagon"`` (regular pentagons inscribed in the disks' sizes,
    :func:`~granfabric.nscd.protocols.compact` ``shape=``; 2D walled tests only).  A spec written before this
    field existed had the default, so its identity (``key``, equality, :func:`load_run`) is unchanged."""
    solver: str = "nlgs"
    """Contact solver of the shear (:class:`~granfabric.nscd.ContactDynamics` ``solver``: ``"nlgs"``,
    ``"hybrid"`` or ``"apgd"``; the compaction keeps NLGS); specs written before this field existed had NLGS."""

    def __post_init__(self) -> None:
        from ..errors import OptionError, check_choice

        check_choice("test", self.test, ("walls", "simple_shear"))
        check_choice("shape", self.shape, RUN_SHAPES)
        check_choice("solver", self.solver, ("nlgs", "hybrid", "apgd"))
        if self.solver != "nlgs" and (self.test != "walls" or self.shape != "disk"):
            raise OptionError(
                f"solver {self.solver!r} is for the walled tests of disks and spheres (the periodic cell and the "
                "polygons run NLGS)",
                option="solver",
                value=self.solver,
            )
        if self.shape != "disk" and (self.dim != 2 or self.test != "walls"):
            raise OptionError(
                f"shape {self.shape!r} needs dim=2 and test='walls' (polygons are 2D, between walls), got "
                f"dim={self.dim}, test={self.test!r}",
                option="shape",
                value=self.shape,
            )

    @property
    def key(self) -> str:
        """``experiment/name``: the run's directory under the report's."""
        return f"{self.experiment}/{self.name}"

    def to_dict(self) -> dict[str, Any]:
        """The spec as a JSON-ready dict."""
        return dataclasses.asdict(self)


def _direction_angle(u: np.ndarray, v: np.ndarray) -> float:
    """Angle in degrees (0 to 90) between two axes."""
    c = abs(float(np.dot(u, v))) / (np.linalg.norm(u) * np.linalg.norm(v))
    return math.degrees(math.acos(min(1.0, c)))


def frame_extras(frame, *, mu_s: float, shapes: bool | None = None) -> dict[str, Any]:
    """The network statistics of one frame that the series does not have.

    ``z_bulk`` (force-bearing contacts, wall contacts protecting from rattler
    removal, particles at least :data:`BULK_MARGIN` mean diameters from the
    walls), ``z_walls`` (wall contacts counted, all particles), ``z_gap``
    (pairs closer than ``(1 + NEAR_GAP)(r_i + r_j)``, wall contacts
    protecting), ``q_weak_over_p`` (partial deviator of the weak network,
    :func:`granfabric.networks.weak_strong`), ``sliding_tol`` fraction and weak
    share (:data:`SLIDING_TOL`), the angle between the major direction of the
    sliding contacts' normals and the minor principal stress direction
    (``sliding_angle_minor``, degrees) and the anisotropy of their normals
    (``sliding_fabric_anisotropy``: difference of the two extreme
    eigenvalues of their fabric tensor, times 2), and the power-law exponent
    of the weak normal forces' pdf (``weak_exponent``, 0 for uniform).

    With ``shapes`` (default: when the contacts have ``contact_group``, i.e.
    polygon frames), also the figures of the seed's section 6 from
    :func:`granfabric.shapes.shape_statistics`, edge-edge pairs merged into
    one contact at the centre of pressure as Azéma et al. count them, under
    the names of :data:`SHAPE_COLUMNS`: ``a_c_normal, a_l_normal,
    a_n_normal, a_t_normal, first_order_normal`` (normal frame: fabric of the
    contact normals, forces along and across the normals), ``a_b_branch,
    a_l_branch, a_ln_branch, a_lt_branch, first_order_branch`` (branch frame:
    fabric of the branch directions, forces along and across the branch
    vectors), ``edge_edge_fraction`` and ``edge_edge_share_of_strong`` (the
    double contacts' share of all contacts and of the strong network; NaN
    with a note for a frame without contact types, such as disks).

    Values that the frame cannot support are NaN, with the reason in
    ``extras_notes``.
    """
    from ..fabric import fabric_tensor
    from ..networks import bulk_region, coordination, force_pdf, sliding, weak_strong
    from ..stress import love_weber_stress, principal

    out: dict[str, Any] = {}
    notes: list[str] = []

    def attempt(name: str, fn: Callable[[], Any]) -> Any:
        try:
            return fn()
        except GranfabricError as exc:
            notes.append(f"{name}: {exc}")
            return None

    c = frame.contacts
    dmean = float(2 * np.mean(frame.particles.radius))
    periodic = frame.cell is not None and all(frame.cell.periodic)
    if periodic:  # no walls: the whole cell is bulk
        co = attempt("z_bulk", lambda: coordination(frame))
    else:
        reg = attempt("bulk region", lambda: bulk_region(frame, BULK_MARGIN * dmean))
        co = attempt("z_bulk", lambda: coordination(frame, wall_contacts="support", region=reg)) if reg else None
    out["z_bulk"] = co.z_nonrattler if co is not None else math.nan
    co = attempt("z_walls", lambda: coordination(frame, wall_contacts="count"))
    out["z_walls"] = co.z_nonrattler if co is not None else math.nan
    co = attempt("z_gap", lambda: coordination(frame, wall_contacts="support", gap=NEAR_GAP))
    out["z_gap"] = co.z_nonrattler if co is not None else math.nan
    ws = attempt("weak network", lambda: weak_strong(c))
    out["q_weak_over_p"] = ws.q_weak_over_p if ws is not None else math.nan
    sl = attempt("sliding", lambda: sliding(c, mu_s=mu_s, tol=SLIDING_TOL))
    out["sliding_fraction_tol"] = sl.fraction if sl is not None else math.nan
    out["sliding_weak_share"] = sl.weak_share if sl is not None and sl.weak_share is not None else math.nan
    tens = c.f_n < 0 if c.forces_known else np.zeros(len(c), bool)
    out["tensile_fraction"] = float(tens.mean()) if len(c) else math.nan
    out["sliding_angle_minor"] = out["sliding_fabric_anisotropy"] = out["tensile_angle_minor"] = math.nan
    sliding_mask = sl.mask if sl is not None and sl.n_sliding >= 2 else None
    if sliding_mask is not None or tens.sum() >= 2:
        minor = principal(love_weber_stress(c))[1][:, -1]  # the minor principal stress direction, once
        if sliding_mask is not None:
            w, v = np.linalg.eigh(fabric_tensor(c.subset(sliding_mask)))
            out["sliding_angle_minor"] = _direction_angle(v[:, -1], minor)
            out["sliding_fabric_anisotropy"] = float(2 * (w[-1] - w[0]))
        if tens.sum() >= 2:
            v = np.linalg.eigh(fabric_tensor(c.subset(tens)))[1]
            out["tensile_angle_minor"] = _direction_angle(v[:, -1], minor)
    pdf = attempt("force pdf", lambda: force_pdf(c))
    out["weak_exponent"] = pdf.weak_exponent if pdf is not None and pdf.weak_exponent is not None else math.nan
    if shapes or (shapes is None and c.contact_group is not None):
        from ..shapes import shape_statistics

        st = attempt("shape statistics", lambda: shape_statistics(c)) or {}
        for key, col in SHAPE_COLUMNS.items():
            out[col] = st.get(key, math.nan)
        if st and "double_fraction" not in st:
            notes.append("edge-edge shares: the contacts have no contact types")
    out["extras_notes"] = "; ".join(notes)
    return out


def _window_mean(df, col: str, start: int) -> float:
    v = df[col].to_numpy(float)[start:]
    v = v[np.isfinite(v)]
    return float(v.mean()) if v.size else math.nan


def load_run(run_dir: Path, spec: RunSpec) -> dict[str, Any] | None:
    """The result of a finished run with this spec in ``run_dir``, or None (absent, unfinished or another spec)."""
    path = Path(run_dir) / "result.json"
    if not path.exists():
        return None
    try:
        res = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    defaults = {f.name: f.default for f in dataclasses.fields(RunSpec) if f.default is not dataclasses.MISSING}
    stored = {**defaults, **(res.get("spec") or {})}  # specs written before a field existed had its default
    if stored != spec.to_dict() or not (Path(run_dir) / "series.csv").exists():
        return None
    return res


def execute_run(spec: RunSpec, run_dir: Path, *, progress: bool = False, log: Callable[[str], Any] = print):
    """Run one simulation and write its frames, series and result (module docstring).

    Returns
    -------
    result : dict
        The content of ``result.json``.
    series : pandas.DataFrame
        One row per frame (``series.csv``).
    """
    import pandas as pd

    from ..networks import coordination
    from ..nscd.frames import frame_from_state, write_frame
    from ..nscd.protocols import biaxial, compact, triaxial
    from ..series import analyze_series, critical_state

    run_dir = Path(run_dir)
    (run_dir / "frames").mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    prep_kw: dict[str, Any] = {
        "route": spec.route,
        "mu_s": spec.mu_s,
        "compaction_mu": spec.compaction_mu,
        "size_ratio": spec.size_ratio,
        "distribution": spec.distribution,
        "pressure": spec.pressure,
        "rng": np.random.default_rng(spec.seed),
        "max_steps": spec.max_compaction_steps,
        "on_nonconvergence": "ignore",
    }
    if spec.shape != "disk":  # a disk spec calls compact exactly as before the field existed
        prep_kw["shape"] = spec.shape
    shape_stats = True if spec.distribution == "seed3" else None  # section 6: the disks get the same figures
    prep: Any  # CompactionResult or PeriodicCompaction
    if spec.test == "simple_shear":  # the periodic compaction keeps its own time step
        from ..nscd.protocols import compact_periodic

        prep = compact_periodic(spec.n, spec.dim, **prep_kw)
    else:
        prep = compact(spec.n, spec.dim, dt=spec.dt_compact, **prep_kw)
    t_prep = time.perf_counter() - t0
    f0 = frame_from_state(prep.sim, box=getattr(prep, "box", None))
    z0 = {"z_nonrattler": coordination(f0).z_nonrattler}
    z0.update({k: v for k, v in frame_extras(f0, mu_s=spec.mu_s, shapes=False).items() if k.startswith("z_")})
    log(
        f"[{spec.key}] prepared: static={prep.static} steps={prep.steps} phi={prep.solid_fraction:.4f} "
        f"z0*={z0['z_nonrattler']:.3f} z0_bulk={z0['z_bulk']:.3f} ({t_prep:.0f} s)"
    )
    prep.sim.dt = spec.dt
    prep.sim.max_iter = spec.max_iter
    if spec.solver != "nlgs":
        prep.sim.solver = spec.solver
    extras: list[dict[str, Any]] = []
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=round(100 * spec.strain), desc=spec.key, unit="% strain", leave=False)
    t1 = time.perf_counter()
    if spec.test == "simple_shear":
        from ..nscd.protocols import simple_shear

        stream = simple_shear(
            prep, inertial=spec.inertial, max_strain=spec.strain, every=spec.every, on_nonconvergence="ignore"
        )
        strain_key = "shear_strain_test"
    else:
        shear = biaxial if spec.dim == 2 else triaxial
        kw: dict[str, Any] = {"cohesion": spec.cohesion} if spec.cohesion else {}
        stream = shear(
            prep, inertial=spec.inertial, max_strain=spec.strain, every=spec.every, on_nonconvergence="ignore", **kw
        )
        strain_key = "axial_strain"

    def frames():
        for fr in stream:
            write_frame(fr, run_dir / "frames" / f"frame_{fr.step:08d}.npz")
            row = frame_extras(fr, mu_s=spec.mu_s, shapes=shape_stats)
            row.update({k: fr.metadata.get(k, math.nan) for k in _METADATA})
            extras.append(row)
            if bar is not None:
                bar.n = min(bar.total, round(100 * fr.metadata[strain_key]))
                bar.refresh()
            yield fr

    df = analyze_series(frames(), mu_s=spec.mu_s, errors="nan", progress=False)
    if bar is not None:
        bar.close()
    t_shear = time.perf_counter() - t1
    ex = pd.DataFrame(extras)
    df = pd.concat([df.reset_index(drop=True), ex], axis=1)
    cols = ["q_over_p", "z_nonrattler", "a"]
    found, start, reason = True, None, ""
    try:
        start = critical_state(df, columns=cols, tol=spec.cs_tol).start
    except InsufficientDataError as exc:
        found, reason = False, str(exc)
        start = int((1 - _TAIL) * len(df))
    means = {
        col: _window_mean(df, col, start)
        for col in df.columns
        if col not in ("notes", "extras_notes", "frame", "step", "time") and df[col].dtype.kind in "fi"
    }
    qp = df["q_over_p"].to_numpy(float)
    res = {
        "spec": spec.to_dict(),
        "static": bool(prep.static),
        "compaction_steps": int(prep.steps),
        "solid_fraction_0": float(prep.solid_fraction),
        "z0": z0,
        "frames": len(df),
        "critical_window_found": found,
        "critical_window_reason": reason,
        "window_start": int(start),
        "window_start_strain_q": float(df["strain_q"].iloc[start]) if "strain_q" in df else math.nan,
        "final_strain": float(df[strain_key].iloc[-1]) if strain_key in df else math.nan,
        "critical": means,
        "q_over_p_peak": float(np.nanmax(qp)) if np.isfinite(qp).any() else math.nan,
        "solver_capped_share": float(np.nanmean(df["solver_capped_share"]))
        if "solver_capped_share" in df
        else math.nan,
        "seconds_preparation": t_prep,
        "seconds_shear": t_shear,
    }
    df.drop(columns=[c for c in ("notes",) if c in df.columns]).to_csv(
        run_dir / "series.csv", index=False, float_format="%.6g"
    )
    (run_dir / "result.json").write_text(json.dumps(_jsonable(res), indent=1) + "\n")
    log(
        f"[{spec.key}] done: q/p_c={means.get('q_over_p', math.nan):.3f} z_bulk_c={means.get('z_bulk', math.nan):.3f} "
        f"window={'found' if found else 'last 30%'} ({t_prep + t_shear:.0f} s)"
    )
    return res, df
