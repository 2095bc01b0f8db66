r"""Bootstrap confidence intervals for the stress, the anisotropies and the critical state.

Two resampling schemes:

* **contacts** (:func:`bootstrap`): the N contacts of one frame are drawn
  with replacement, N at a time.  Every quantity of
  :func:`granfabric.analysis.analyze` is a function of sums over contacts
  of per-contact tensors (``l (x) f``, ``f_n l (x) n``, ``n (x) n``,
  ``f_n n (x) n``, ``sym(n (x) f)``, ``f_n``), so a replicate is a vector of
  multiplicities ``w_c`` (how often contact c was drawn) and its sums are
  one matrix product ``W X`` of the (B, N) multiplicities with the (N, k)
  per-contact tensor components.  The replicates are then inverted in one
  vectorised pass (batched eigen-decompositions, the exact or linear
  anisotropy inversion of :func:`granfabric.fabric.anisotropies`).  No
  Python loop runs over contacts; replicates are processed in chunks that
  keep ``W`` near 16 MB.
* **blocks of frames** (:func:`block_bootstrap_mean`,
  :func:`critical_state_intervals`): successive frames of a time series
  are correlated, so the critical-state means are resampled by the moving
  block bootstrap (Kuensch 1989): ``ceil(T/b)`` blocks of ``b``
  consecutive frames drawn with replacement, default ``b = round(T^(1/3))``.

Intervals are percentile intervals of the replicates at level
``confidence``.  They measure the sampling error of a finite contact set
(or a finite window of frames) around the value the *same* estimator would
give on an infinite one; they do not cover model error (e.g. the gap
between measured and predicted q/p).  The coordination number
``z = 2 N_c^f / N_p`` is the mean number of force-bearing contacts per
particle, so it is resampled over *particles* (their degrees drawn with
replacement): resampling N contacts keeps their number, hence z, fixed.

Random numbers come from :func:`numpy.random.default_rng` seeded with
``seed``: equal seeds give equal intervals.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .contacts import ContactSet, Frame
from .errors import (
    InputTypeError,
    InsufficientDataError,
    MissingColumnError,
    MissingFieldError,
    OptionError,
    check_choice,
)
from .laws import qp_exact_2d, qp_exact_coaxial_3d, qp_half_sum, qp_two_fifths
from .moments import METHODS, MomentSums, anisotropies_from_sums, features, principal_directions
from .stress import sin_friction_angle

__all__ = [
    "QUANTITIES",
    "Intervals",
    "block_bootstrap_mean",
    "bootstrap",
    "bootstrap_series",
    "critical_state_intervals",
]

#: Quantities of :func:`bootstrap`, in order (``z`` only when particles are known).
QUANTITIES = ("p", "q", "q_over_p", "q_over_p_predicted", "q_over_p_exact", "a", "a_n", "a_t", "z")

#: Target size (float64 entries) of one chunk of the multiplicity matrix.
_CHUNK_ENTRIES = 2_000_000


@dataclasses.dataclass(frozen=True)
class Intervals:
    """Bootstrap estimates and percentile confidence intervals.

    Attributes
    ----------
    estimates : dict
        Value of each quantity on the full sample.
    intervals : dict
        ``name -> (lo, hi)`` percentile interval at level ``confidence``.
    std : dict
        Bootstrap standard error (standard deviation of the replicates).
    replicates : dict
        ``name -> ndarray (n_boot,)`` (NaN where a replicate is undefined).
    n_boot : int
    confidence : float
    seed : int or None
    scheme : str
        ``"contacts"`` or ``"blocks of b frames"``.
    n : int
        Contacts (or frames) resampled.
    n_failed : int
        Replicates where some quantity was undefined (left out of its interval).
    """

    estimates: dict
    intervals: dict
    std: dict
    replicates: dict = dataclasses.field(repr=False)
    n_boot: int
    confidence: float
    seed: int | None
    scheme: str
    n: int
    n_failed: int

    def to_dict(self) -> dict:
        """JSON-ready: ``{"intervals": {name: [lo, hi]}, "std": {...}, "n_boot", "confidence", ...}``."""
        return {
            "intervals": {k: [float(lo), float(hi)] for k, (lo, hi) in self.intervals.items()},
            "std": {k: float(v) for k, v in self.std.items()},
            "n_boot": self.n_boot,
            "confidence": self.confidence,
            "seed": self.seed,
            "scheme": self.scheme,
            "n_resampled": self.n,
            "n_failed": self.n_failed,
        }

    def to_dataframe(self):
        """One row per quantity: ``estimate, lo, hi, std``."""
        import pandas as pd

        keys = list(self.intervals)
        return pd.DataFrame(
            {
                "estimate": [self.estimates[k] for k in keys],
                "lo": [self.intervals[k][0] for k in keys],
                "hi": [self.intervals[k][1] for k in keys],
                "std": [self.std[k] for k in keys],
            },
            index=pd.Index(keys, name="quantity"),
        )


def _check_options(n_boot, confidence):
    if int(n_boot) != n_boot or int(n_boot) < 2:
        raise OptionError(f"n_boot must be an integer of at least 2, got {n_boot!r}", option="n_boot", value=n_boot)
    if not 0 < float(confidence) < 1:
        raise OptionError(f"confidence must be in (0, 1), got {confidence!r}", option="confidence", value=confidence)
    return int(n_boot), float(confidence)


def _summarise(estimates, reps, confidence):
    alpha = 1 - confidence
    intervals, std = {}, {}
    failed = np.zeros(next(iter(reps.values())).shape[0], bool) if reps else np.zeros(0, bool)
    for k, r in reps.items():
        ok = np.isfinite(r)
        failed |= ~ok
        if ok.sum() < 2:
            raise InsufficientDataError(f"bootstrap of {k}: fewer than 2 defined replicates")
        lo, hi = np.quantile(r[ok], [alpha / 2, 1 - alpha / 2])
        intervals[k] = (float(lo), float(hi))
        std[k] = float(np.std(r[ok], ddof=1))
    return intervals, std, int(failed.sum())


# --------------------------------------------------------------------------
# contacts
# --------------------------------------------------------------------------
def _quantities(sums: MomentSums, V: float, method: str) -> dict:
    """Every quantity of :data:`QUANTITIES` but z from B replicates' moment sums; vectorised over B.

    Mirrors :func:`granfabric.analysis.analyze` (tested to agree to round-off);
    NaN where a replicate cannot support a quantity.
    """
    d = sums.dim
    w = principal_directions(sums)[0] / V  # descending
    p = w.mean(axis=1)
    q = (w[:, 0] - w[:, -1]) / (2 if d == 2 else 3)
    an = anisotropies_from_sums(sums, method=method)  # along each replicate's own major principal direction
    if an.a_t is None or an.a_t_abs is None or an.vec_a_t is None:
        raise MissingFieldError("force", "the bootstrap of a_t", "only normal forces are known")
    if d == 2:
        a, a_n, a_t = an.a_abs, an.a_n_abs, an.a_t_abs
        pred = qp_half_sum(an.a, an.a_n, an.a_t)
        exact_qp = qp_exact_2d(an.vec_a, an.vec_a_n, an.vec_a_t)
    else:
        a, a_n, a_t = an.a, an.a_n, an.a_t
        pred = qp_two_fifths(a, a_n, a_t)
        exact_qp = qp_exact_coaxial_3d(a, a_n, a_t)
    with np.errstate(divide="ignore", invalid="ignore"):
        qp = np.where(p > 0, q / np.where(p > 0, p, 1.0), np.nan)
    out = {
        "p": p,
        "q": q,
        "q_over_p": qp,
        "q_over_p_predicted": pred,
        "q_over_p_exact": exact_qp,
        "a": a,
        "a_n": a_n,
        "a_t": a_t,
    }
    ok = (sums.count > 0) & (sums.sum_fn > 0)
    return {
        k: np.where((ok if k in ("p", "q", "q_over_p") else an.defined) & np.isfinite(x), x, np.nan)
        for k, x in out.items()
    }


def bootstrap(
    contacts,
    *,
    n_boot: int = 1000,
    confidence: float = 0.95,
    seed: int | None = None,
    particles=None,
    method: str = "exact",
    volume: float | None = None,
) -> Intervals:
    r"""Bootstrap intervals of p, q, q/p (measured and predicted), a, a_n, a_t and z over contacts.

    The contacts are resampled with replacement (module docstring); each
    replicate is analysed like :func:`granfabric.analysis.analyze`:
    Love-Weber stress (seed eq. sig) and its invariants (2D
    ``q = (s1 - s2)/2``, 3D ``q = (s1 - s3)/3``), the anisotropies along the
    replicate's own major principal stress direction (seed eq. Pff, 3D
    forms; ``method`` as in :func:`granfabric.fabric.anisotropies`), the
    first-order law (seed eqs. qa/qcp, qcp3D) and the exact law.  With
    particles, ``z = 2 N_c^f / N_p`` (force-bearing contacts, all
    particles; :func:`granfabric.networks.coordination`), resampled over
    particles (the mean of their degrees).

    Parameters
    ----------
    contacts : ContactSet or Frame
        Needs force vectors and a volume (a Frame supplies its cell volume
        and particles).
    n_boot : int
        Replicates (at least 2).
    confidence : float
        Level of the percentile intervals, in (0, 1).
    seed : int, optional
        Seed of :func:`numpy.random.default_rng`.
    particles : Particles, optional
        Adds ``z``.
    method : {"exact", "linear"}
    volume : float, optional
        Overrides the contact set's volume.

    Returns
    -------
    Intervals
        ``estimates`` are the full-sample values (equal to
        :func:`~granfabric.analysis.analyze` to round-off).

    Raises
    ------
    InsufficientDataError
        Empty contact set, or a full sample whose analysis is undefined.
    MissingFieldError
        No force vectors or no volume.

    Notes
    -----
    Cost: one pass to build the (N, k) per-contact moment columns of
    :func:`granfabric.moments.features` (k = 23 in 2D, 45 in 3D), then
    ``n_boot`` x N x k multiply-adds.
    """
    from .networks import coordination

    check_choice("method", method, METHODS)
    n_boot, confidence = _check_options(n_boot, confidence)
    frame = contacts if isinstance(contacts, Frame) else None
    c = contacts.contacts if frame is not None else contacts
    if not isinstance(c, ContactSet):
        raise InputTypeError(
            f"bootstrap: expected a ContactSet or a Frame, got {type(contacts).__name__}", option="contacts"
        )
    if particles is None and frame is not None:
        particles = frame.particles
    if len(c) == 0:
        raise InsufficientDataError("bootstrap undefined: the contact set is empty")
    V = volume if volume is not None else (c.volume if c.volume is not None else (frame.volume if frame else None))
    if V is None:
        V = c.require_volume("the bootstrap of the stress")
    V = float(V)
    c.require_force("the bootstrap of the stress and a_t")
    X = features(c)
    N = len(c)
    full = _quantities(c.moments.sums, V, method)
    estimates = {k: float(v[0]) for k, v in full.items()}
    degree = None
    if particles is not None:
        degree = coordination(c, particles).degree.astype(float)  # force-bearing contacts per particle
        estimates["z"] = float(degree.mean())
    bad = [k for k, v in estimates.items() if not np.isfinite(v)]
    if bad:
        raise InsufficientDataError(f"bootstrap: {', '.join(bad)} undefined on the full sample")
    rng = np.random.default_rng(seed)
    chunk = max(1, min(n_boot, _CHUNK_ENTRIES // N))
    reps = {k: np.empty(n_boot) for k in estimates}
    for b0 in range(0, n_boot, chunk):
        b = min(chunk, n_boot - b0)
        idx = rng.integers(0, N, size=(b, N))
        idx += (np.arange(b) * N)[:, None]
        W = np.bincount(idx.ravel(), minlength=b * N).reshape(b, N).astype(float)
        for k, v in _quantities(MomentSums(c.dim, "normal", True, W @ X), V, method).items():
            reps[k][b0 : b0 + b] = v
    if degree is not None:
        P = degree.size
        pchunk = max(1, min(n_boot, _CHUNK_ENTRIES // P))
        for b0 in range(0, n_boot, pchunk):
            b = min(pchunk, n_boot - b0)
            reps["z"][b0 : b0 + b] = degree[rng.integers(0, P, size=(b, P))].mean(axis=1)
    intervals, std, n_failed = _summarise(estimates, reps, confidence)
    return Intervals(estimates, intervals, std, reps, n_boot, confidence, seed, "contacts", N, n_failed)


# --------------------------------------------------------------------------
# blocks of frames
# --------------------------------------------------------------------------
def _block_means(values: np.ndarray, block: int, n_boot: int, rng) -> np.ndarray:
    """(n_boot,) moving-block bootstrap means of a (T,) or (T, k) array -> (n_boot,) or (n_boot, k)."""
    T = values.shape[0]
    k = math.ceil(T / block)
    starts = rng.integers(0, T - block + 1, size=(n_boot, k))
    idx = (starts[:, :, None] + np.arange(block)).reshape(n_boot, k * block)[:, :T]
    return values[idx].mean(axis=1)


def _default_block(T: int, block) -> int:
    if block is None:
        return max(1, round(T ** (1 / 3)))
    b = int(block)
    if b != block or not 1 <= b <= T:
        raise OptionError(
            f"block must be an integer between 1 and the number of frames {T}, got {block!r}",
            option="block",
            value=block,
        )
    return b


def block_bootstrap_mean(
    values,
    *,
    block: int | None = None,
    n_boot: int = 1000,
    confidence: float = 0.95,
    seed: int | None = None,
) -> Intervals:
    r"""Moving-block bootstrap interval of the mean of a correlated series.

    ``ceil(T/b)`` blocks of ``b`` consecutive values are drawn with
    replacement (start uniform in ``[0, T - b]``), concatenated and cut to
    ``T``; the replicate is their mean.  ``b = 1`` is the ordinary (i.i.d.)
    bootstrap, which understates the error of a correlated series.

    Parameters
    ----------
    values : array_like (T,) or dict/DataFrame of columns
        One series, or several (each column gets an interval; the same
        blocks are drawn for all columns).
    block : int, optional
        Block length ``b`` (default ``round(T^(1/3))``).
    n_boot, confidence, seed
        As in :func:`bootstrap`.

    Returns
    -------
    Intervals
        Keys ``"mean"`` for a 1D array, else the column names.

    Raises
    ------
    InsufficientDataError
        Fewer than 2 values, or missing (NaN) values.
    """
    n_boot, confidence = _check_options(n_boot, confidence)
    if hasattr(values, "keys"):
        names = list(values.keys())
        Y = np.column_stack([np.asarray(values[k], float) for k in names]) if names else np.zeros((0, 0))
    else:
        Y = np.asarray(values, float)
        if Y.ndim != 1:
            raise OptionError(f"values must be 1D (or a mapping of columns), got shape {Y.shape}", option="values")
        names = ["mean"]
        Y = Y[:, None]
    T = Y.shape[0]
    if T < 2:
        raise InsufficientDataError(f"block bootstrap needs at least 2 frames, got {T}")
    if np.isnan(Y).any():
        bad = names[int(np.flatnonzero(np.isnan(Y).any(axis=0))[0])]
        raise InsufficientDataError(f"block bootstrap: {bad!r} has missing values")
    b = _default_block(T, block)
    rng = np.random.default_rng(seed)
    M = _block_means(Y, b, n_boot, rng)
    est = {k: float(Y[:, j].mean()) for j, k in enumerate(names)}
    reps = {k: M[:, j] for j, k in enumerate(names)}
    intervals, std, n_failed = _summarise(est, reps, confidence)
    return Intervals(est, intervals, std, reps, n_boot, confidence, seed, f"blocks of {b} frames", T, n_failed)


#: Critical-state columns given intervals by default (those present with values).
CRITICAL_COLUMNS = (
    "q_over_p",
    "mu",
    "q_over_p_predicted",
    "p",
    "z",
    "z_nonrattler",
    "a",
    "a_n",
    "a_t",
    "solid_fraction",
    "weak_fraction",
    "weak_p_share",
    "sliding_fraction",
)


def critical_state_intervals(
    df,
    critical=None,
    *,
    columns=None,
    block: int | None = None,
    n_boot: int = 1000,
    confidence: float = 0.95,
    seed: int | None = None,
    dim: int | None = None,
) -> Intervals:
    r"""Block-bootstrap intervals of the critical-state means (``mu_c``, ``z_c``, ``a_c``, ...).

    The rows of the critical-state window ``[critical.start, critical.stop)``
    (the whole table when ``critical`` is None) are resampled in blocks of
    consecutive frames (:func:`block_bootstrap_mean`).  ``mu`` is computed
    per frame from ``q_over_p`` as in :func:`granfabric.series.critical_state`
    (2D ``sin phi = q/p``; 3D ``sin phi = 3(q/p)/(2 + q/p)``; ``mu = tan phi``).

    Parameters
    ----------
    df : pandas.DataFrame
        From :func:`granfabric.series.analyze_series`.
    critical : CriticalState, optional
        From :func:`granfabric.series.critical_state`.
    columns : sequence of str, optional
        Default: those of :data:`CRITICAL_COLUMNS` with values in the window.
    block, n_boot, confidence, seed
        As in :func:`block_bootstrap_mean`.
    dim : int, optional
        For ``mu`` (default ``df.attrs['dim']``, else 2).

    Returns
    -------
    Intervals
        ``estimates`` equal ``critical.means`` for the same columns.
    """
    start, stop = (0, len(df)) if critical is None else (critical.start, critical.stop)
    win = df.iloc[start:stop]
    cols = {}
    if "q_over_p" in win and win["q_over_p"].notna().all():
        qp = win["q_over_p"].to_numpy(float)
        d = dim or df.attrs.get("dim", 2)
        s = np.clip(sin_friction_angle(qp, dim=d), -1.0, 1.0)
        cols["mu"] = np.tan(np.arcsin(s))
    wanted = CRITICAL_COLUMNS if columns is None else tuple(columns)
    out = {}
    for k in wanted:
        if k == "mu" and "mu" in cols:
            out[k] = cols["mu"]
        elif k in win and win[k].notna().all() and np.issubdtype(win[k].dtype, np.number):
            out[k] = win[k].to_numpy(float)
        elif columns is not None:
            raise MissingColumnError(
                f"critical_state_intervals: no complete numeric column {k!r} in the window", column=k
            )
    if not out:
        raise InsufficientDataError("critical_state_intervals: no column with values in the window")
    return block_bootstrap_mean(out, block=block, n_boot=n_boot, confidence=confidence, seed=seed)


def bootstrap_series(
    frames,
    *,
    quantities=("q_over_p", "q_over_p_predicted", "a", "a_n", "a_t", "z"),
    n_boot: int = 200,
    confidence: float = 0.95,
    seed: int | None = None,
    method: str = "exact",
):
    r"""Per-frame contact-bootstrap intervals, as columns ``<name>_lo`` and ``<name>_hi``.

    Each frame gets :func:`bootstrap` with its own random stream (spawned
    from ``seed`` with :class:`numpy.random.SeedSequence`, so the table is
    reproducible and independent of the frame count).  Join the result on
    ``frame`` to the table of :func:`granfabric.series.analyze_series` and
    :func:`granfabric.plot.series_figure` draws the bands.

    Parameters
    ----------
    frames : iterable of Frame
    quantities : sequence of str
        Names from :data:`QUANTITIES` (``z`` is skipped for frames without particles).
    n_boot, confidence, seed, method
        As in :func:`bootstrap`.

    Returns
    -------
    pandas.DataFrame
        Columns ``frame`` and ``<name>_lo``, ``<name>_hi`` for each quantity.
    """
    import pandas as pd

    unknown = [q for q in quantities if q not in QUANTITIES]
    if unknown:
        raise OptionError(
            f"unknown quantities {unknown}; choose from {', '.join(QUANTITIES)}",
            option="quantities",
            choices=QUANTITIES,
        )
    ss = np.random.SeedSequence(seed)
    rows = []
    for k, fr in enumerate(frames):
        child = ss.spawn(1)[0]
        res = bootstrap(fr, n_boot=n_boot, confidence=confidence, seed=child.generate_state(1)[0], method=method)
        row = {"frame": k}
        for q in quantities:
            lo, hi = res.intervals.get(q, (np.nan, np.nan))
            row[f"{q}_lo"], row[f"{q}_hi"] = lo, hi
        rows.append(row)
    if not rows:
        raise InsufficientDataError("bootstrap_series: no frames")
    return pd.DataFrame(rows)
