r"""Force networks: xi-partial stresses, weak/strong networks, force PDFs,
friction mobilisation, coordination numbers and rattlers (seed section 6).

Threshold subnetworks
---------------------
For a force threshold :math:`\xi`, :math:`\mathcal S(\xi)` is the set of
contacts with :math:`f_n < \xi \langle f_n\rangle` (seed section 6; strict
inequality).  :math:`\mathcal S(\infty)` is the whole set, :math:`\mathcal S(1)`
the *weak* network and its complement the *strong* network.  The partial stress

.. math:: \sigma(\xi) = \frac1V \sum_{c\in\mathcal S(\xi)} \ell^c\otimes f^c

is additive over disjoint subsets, so :math:`\sigma = \sigma(1) + [\sigma - \sigma(1)]`;
with :math:`q(1) \simeq 0` this is seed eq. sigw, :math:`\sigma = p_w I + \sigma_s`.

**Signed measures.** ``q(xi)`` and the anisotropies ``a(xi)``, ``a_n(xi)``,
``a_t(xi)`` are measured along the principal frame of the *total* stress, so a
subnetwork whose privileged direction is perpendicular to the major principal
stress direction comes out negative, as the seed describes for the weak
network; the unsigned magnitudes and each subnetwork's own directions are
given beside them.  2D: ``q = (m1.s.m1 - m2.s.m2)/2``; 3D:
``q = (m1.s.m1 - m3.s.m3)/3`` with ``m1, m3`` the major and minor principal
directions of the total stress; ``p`` is always the total mean stress.

**One pass.** The whole xi-grid is computed in a single pass over the
contacts: each contact is assigned the first grid index whose threshold
exceeds its normalised force (a binary search in the sorted grid, the same
cut points as sorting the forces and searching the grid in them), the
per-contact tensors ``l (x) f``, ``f_n l (x) n``, ``n (x) n``,
``f_n n (x) n``, ``sym(n (x) f)`` and ``f_n`` are summed per grid interval
(``numpy.bincount``) and the interval sums are accumulated along the grid
(cumulative sums).  Cost ``O(N log K)`` for ``N`` contacts and ``K`` grid
points, memory ``O(K)`` beyond one chunk of contacts.

Threshold normalisation
-----------------------
``<f_n>`` is the mean normal force over *all* contacts of the set by default
(``mean_over="all"``, the seed's definition and LMGC90's ``reac_mean``);
``mean_over="force-bearing"`` averages over contacts with ``f_n > 0`` only.
The value used is returned with every result.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .contacts import ContactSet, Frame, Particles
from .errors import ContactDataError, InsufficientDataError, MissingFieldError

__all__ = [
    "mean_normal_force",
    "subnetwork_mask",
    "xi_curve",
    "XiCurve",
    "weak_strong",
    "WeakStrong",
    "SubnetworkAnisotropies",
    "force_pdf",
    "ForcePDF",
    "sliding",
    "Sliding",
    "coordination",
    "Coordination",
    "remove_rattlers",
]

_CHUNK = 1 << 20
_MEAN_OVER = ("all", "force-bearing")


# --------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------
def _contacts_of(obj, what: str) -> ContactSet:
    if isinstance(obj, Frame):
        return obj.contacts
    if isinstance(obj, ContactSet):
        return obj
    raise TypeError(f"{what}: expected a ContactSet or a Frame, got {type(obj).__name__}")


def mean_normal_force(contacts, *, mean_over: str = "all") -> float:
    r"""Mean normal force :math:`\langle f_n\rangle` used to normalise thresholds.

    Parameters
    ----------
    contacts : ContactSet or Frame
    mean_over : {"all", "force-bearing"}
        ``"all"``: mean over every contact (seed section 6); ``"force-bearing"``:
        over contacts with ``f_n > 0``.

    Raises
    ------
    InsufficientDataError
        Empty set, no force-bearing contact, or a non-positive mean.
    """
    c = _contacts_of(contacts, "mean_normal_force")
    if mean_over not in _MEAN_OVER:
        raise ValueError(f"mean_over must be one of {_MEAN_OVER}, got {mean_over!r}")
    fn = c.f_n
    if len(fn) == 0:
        raise InsufficientDataError("mean normal force undefined: the contact set is empty")
    if mean_over == "force-bearing":
        pos = fn > 0
        if not pos.any():
            raise InsufficientDataError("mean normal force undefined: no contact carries a positive normal force")
        m = float(fn[pos].mean())
    else:
        m = float(fn.mean())
    if not m > 0:
        raise InsufficientDataError(
            f"thresholds xi <f_n> undefined: the mean normal force is {m:g} (needs a positive mean)"
        )
    return m


def subnetwork_mask(contacts, xi: float, *, mean_over: str = "all") -> np.ndarray:
    r"""Boolean mask of :math:`\mathcal S(\xi) = \{c : f_n^c < \xi\langle f_n\rangle\}`."""
    c = _contacts_of(contacts, "subnetwork_mask")
    return c.f_n < float(xi) * mean_normal_force(c, mean_over=mean_over)


def _sym(x):
    return 0.5 * (x + np.swapaxes(x, -1, -2))


def _iu(d):
    return [(0, 0), (0, 1), (1, 1)] if d == 2 else [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)]


def _unpack_sym(flat, d):
    """(K, nsym) upper-triangle components -> (K, d, d) symmetric tensors."""
    out = np.zeros(flat.shape[:-1] + (d, d))
    for k, (i, j) in enumerate(_iu(d)):
        out[..., i, j] = flat[..., k]
        out[..., j, i] = flat[..., k]
    return out


@dataclasses.dataclass(frozen=True)
class _Sums:
    """Sums over a family of contact subsets (leading axis K)."""

    count: np.ndarray  # (K,)
    sfn: np.ndarray  # (K,)
    lf: np.ndarray  # (K, d, d)  sum l (x) f   (f_n l (x) n without force vectors)
    lfn: np.ndarray  # (K, d, d)  sum f_n l (x) n
    nn: np.ndarray  # (K, d, d)  sum n (x) n
    fnnn: np.ndarray  # (K, d, d)  sum f_n n (x) n
    nf: np.ndarray | None  # (K, d, d)  sum sym(n (x) f)

    def __sub__(self, other: "_Sums") -> "_Sums":
        return _Sums(
            self.count - other.count, self.sfn - other.sfn, self.lf - other.lf, self.lfn - other.lfn,
            self.nn - other.nn, self.fnnn - other.fnnn, None if self.nf is None else self.nf - other.nf,
        )


def _interval_sums(contacts: ContactSet, bins: np.ndarray, nbins: int, chunk: int = _CHUNK) -> _Sums:
    """Per-interval sums of the per-contact tensors, contacts binned by ``bins``."""
    d = contacts.dim
    n, l, fn = contacts.normal, contacts.branch, contacts.f_n
    f = contacts.force
    iu = _iu(d)
    nsym = len(iu)
    # column layout: sfn | lf (d*d) | lfn (d*d) | nn (nsym) | fnnn (nsym) | nf (nsym)
    ncol = 1 + 2 * d * d + (3 if f is not None else 2) * nsym
    acc = np.zeros((nbins, ncol))
    count = np.bincount(bins, minlength=nbins).astype(np.int64)
    for s in range(0, len(fn), chunk):
        b = bins[s : s + chunk]
        nn_, ll, ff = n[s : s + chunk], l[s : s + chunk], fn[s : s + chunk]
        fv = None if f is None else f[s : s + chunk]
        cols = [ff]
        fnn = nn_ * ff[:, None]
        for i in range(d):
            for j in range(d):
                cols.append(ll[:, i] * (fv[:, j] if fv is not None else fnn[:, j]))
        for i in range(d):
            for j in range(d):
                cols.append(ll[:, i] * fnn[:, j])
        for i, j in iu:
            cols.append(nn_[:, i] * nn_[:, j])
        for i, j in iu:
            cols.append(fnn[:, i] * nn_[:, j])
        if fv is not None:
            for i, j in iu:
                cols.append(0.5 * (nn_[:, i] * fv[:, j] + nn_[:, j] * fv[:, i]))
        for k, w in enumerate(cols):
            acc[:, k] += np.bincount(b, weights=w, minlength=nbins)
    o = 1
    lf = acc[:, o : o + d * d].reshape(nbins, d, d)
    o += d * d
    lfn = acc[:, o : o + d * d].reshape(nbins, d, d)
    o += d * d
    nn = _unpack_sym(acc[:, o : o + nsym], d)
    o += nsym
    fnnn = _unpack_sym(acc[:, o : o + nsym], d)
    o += nsym
    nf = _unpack_sym(acc[:, o : o + nsym], d) if f is not None else None
    return _Sums(count, acc[:, 0], lf, lfn, nn, fnnn, nf)


def _cumulative(s: _Sums, k: int) -> _Sums:
    cs = lambda x: None if x is None else np.cumsum(x, axis=0)[:k]  # noqa: E731
    return _Sums(cs(s.count), cs(s.sfn), cs(s.lf), cs(s.lfn), cs(s.nn), cs(s.fnnn), cs(s.nf))


def _total_sums(contacts: ContactSet) -> _Sums:
    return _interval_sums(contacts, np.zeros(len(contacts), np.int64), 1)


def _deviator(sig: np.ndarray, m1: np.ndarray, md: np.ndarray) -> np.ndarray:
    """Signed deviator of (K, d, d) tensors in the frame (m1, md): 2D /2, 3D /3."""
    d = sig.shape[-1]
    s = _sym(sig)
    return (np.einsum("i,kij,j->k", m1, s, m1) - np.einsum("i,kij,j->k", md, s, md)) / (2 if d == 2 else 3)


def _own_deviator(sig: np.ndarray) -> np.ndarray:
    d = sig.shape[-1]
    w = np.linalg.eigvalsh(_sym(sig))
    return (w[:, -1] - w[:, 0]) / (2 if d == 2 else 3)


# ---------------------------------------------------------------- anisotropies
@dataclasses.dataclass(frozen=True)
class SubnetworkAnisotropies:
    """Anisotropies of a family of K contact subsets (arrays of shape (K,)).

    ``a, a_n, a_t`` are signed, measured along the major principal direction
    of the *total* stress (negative: privileged direction perpendicular to
    it).  ``*_abs`` are the magnitudes along each subset's own privileged
    direction, ``dir_b, dir_n, dir_t`` (K, d) those unit directions and, in
    2D, ``theta_b, theta_n, theta_t`` their angles in ``[0, pi)``.
    In 3D, ``dir_*`` is the eigenvector of the largest eigenvalue of ``F``,
    ``chi_n - F`` and ``chi_t`` (where most contacts, the largest forces
    point) and ``*_abs`` is the axisymmetric value, in absolute value, along
    the eigenvector of largest ``|eigenvalue|`` of the deviator (the
    symmetry axis of the nearest axisymmetric form).
    ``defined`` is False where the subset is empty or carries no positive
    total normal force; there every value is reported as 0.  ``a_t*`` are
    None when tangential forces are unknown.
    """

    a: np.ndarray
    a_n: np.ndarray
    a_t: np.ndarray | None
    a_abs: np.ndarray
    a_n_abs: np.ndarray
    a_t_abs: np.ndarray | None
    dir_b: np.ndarray
    dir_n: np.ndarray
    dir_t: np.ndarray | None
    theta_b: np.ndarray | None
    theta_n: np.ndarray | None
    theta_t: np.ndarray | None
    defined: np.ndarray


def _safe_div(num, den, ok):
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.where(ok, num / np.where(ok, den, 1.0), 0.0)
    return out


def _devvec2(x):
    return np.stack([x[..., 0, 0] - x[..., 1, 1], x[..., 0, 1] + x[..., 1, 0]], axis=-1)


def _anis_2d(F, chin, chit, m, exact):
    th_ref = np.mod(np.arctan2(m[1], m[0]), np.pi)
    e_ref = np.array([np.cos(2 * th_ref), np.sin(2 * th_ref)])
    A = 2 * _devvec2(F)

    def inv(D):
        if not exact:
            return D - A
        denom = 1.0 - 0.5 * np.sum(A * D, axis=-1)
        with np.errstate(divide="ignore", invalid="ignore"):
            return (D - A) + 0.5 * D * (np.sum(A * (D - A), axis=-1) / denom)[:, None]

    An = inv(2 * _devvec2(chin))
    At = None
    if chit is not None:
        Dt = 2 * _devvec2(chit)
        At = 0.5 * Dt * (2 + np.sum(A * An, axis=-1))[:, None] if exact else Dt

    def mag(V):
        th = np.mod(0.5 * np.arctan2(V[:, 1], V[:, 0]), np.pi)
        return V @ e_ref, np.hypot(V[:, 0], V[:, 1]), th

    out = [mag(A), mag(An), None if At is None else mag(At)]
    return out


def _axi_3d(F, chin, chit, m, exact):
    """Signed axisymmetric a, a_n, a_t along per-subset directions m (K, 3)."""
    def proj(X):
        dev = X - np.trace(X, axis1=-2, axis2=-1)[:, None, None] / 3 * np.eye(3)
        return np.einsum("ki,kij,kj->k", m, dev, m)

    dF = proj(F)
    dn = proj(chin)
    a = 15 / 4 * dF
    with np.errstate(divide="ignore", invalid="ignore"):
        an = (dn - 4 * a / 15) / (4 / 15 + 16 * a / 105 - 4 * a * dn / 5) if exact else 15 / 4 * (dn - dF)
        at = None
        if chit is not None:
            tmm = np.einsum("ki,kij,kj->k", m, chit, m)
            at = tmm * (1 + 0.8 * a * an) / (4 / 15 + 8 * a / 105) if exact else 15 / 4 * tmm
    return a, an, at


def _major_dir(X, absolute=False):
    """Unit eigenvector of the largest (|absolute|) eigenvalue of dev(X), (K, 3, 3) -> (K, 3)."""
    dev = X - np.trace(X, axis1=-2, axis2=-1)[:, None, None] / 3 * np.eye(3)
    w, v = np.linalg.eigh(_sym(dev))
    k = np.argmax(np.abs(w), axis=-1) if absolute else np.full(w.shape[0], 2)
    return np.take_along_axis(v, k[:, None, None], axis=2)[..., 0]


def _anisotropies_from_sums(s: _Sums, m: np.ndarray, exact: bool) -> SubnetworkAnisotropies:
    d = m.shape[0]
    K = s.count.shape[0]
    ok = (s.count > 0) & (s.sfn > 0)
    cnt = np.where(ok, s.count, 1).astype(float)[:, None, None]
    sfn = np.where(ok, s.sfn, 1.0)[:, None, None]
    F = s.nn / cnt
    chin = s.fnnn / sfn
    chit = None if s.nf is None else (s.nf - s.fnnn) / sfn
    if d == 2:
        (a, aa, tb), (an, ana, tn), t3 = _anis_2d(F, chin, chit, m, exact)
        at, ata, tt = (None, None, None) if t3 is None else t3
        vals = [a, an, at, aa, ana, ata]
        dirs = [np.stack([np.cos(t), np.sin(t)], -1) if t is not None else None for t in (tb, tn, tt)]
        thetas = [tb, tn, tt]
    else:
        mm = np.broadcast_to(m, (K, 3))
        a, an, at = _axi_3d(F, chin, chit, mm, exact)
        # magnitudes along the symmetry axis of the nearest axisymmetric form,
        # privileged directions along the largest eigenvalue
        aa = np.abs(_axi_3d(F, chin, chit, _major_dir(F, absolute=True), exact)[0])
        ana = np.abs(_axi_3d(F, chin, chit, _major_dir(chin - F, absolute=True), exact)[1])
        ata = None if chit is None else np.abs(_axi_3d(F, chin, chit, _major_dir(chit, absolute=True), exact)[2])
        vals = [a, an, at, aa, ana, ata]
        dirs = [_major_dir(F), _major_dir(chin - F), None if chit is None else _major_dir(chit)]
        thetas = [None, None, None]
    finite = ok.copy()
    for v in vals:
        if v is not None:
            finite &= np.isfinite(v)
    clean = lambda v: None if v is None else np.where(finite, np.nan_to_num(v, nan=0.0, posinf=0.0, neginf=0.0), 0.0)  # noqa: E731
    cleand = lambda v: None if v is None else np.where(finite[:, None], v, 0.0)  # noqa: E731
    vals = [clean(v) for v in vals]
    return SubnetworkAnisotropies(
        *vals, *(cleand(x) for x in dirs), *(clean(t) if t is not None else None for t in thetas), finite,
    )


# --------------------------------------------------------------------------
# xi curve
# --------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class XiCurve:
    r"""Partial stresses and anisotropies of :math:`\mathcal S(\xi)` on a grid (see :func:`xi_curve`).

    Arrays have shape (K,) (``sigma``: (K, d, d)) and follow ``xi``.

    Attributes
    ----------
    xi : ndarray
        Thresholds, in units of ``mean_normal_force``.
    n_contacts, fraction : ndarray
        Contacts in S(xi) and their share of all contacts.
    q_over_p : ndarray
        Signed partial deviator ``q(xi)/p`` in the total principal frame, ``p``
        the total mean stress.  Additive over subsets; ``q(inf)/p = q/p``.
    p_over_p : ndarray
        Partial mean stress ``p(xi)/p``: the share of p carried by S(xi).
    q_own_over_p : ndarray
        Unsigned deviator of sigma(xi) in its own principal frame, over p.
    q_n_over_p, q_t_over_p : ndarray or None
        Normal and tangential parts of ``q(xi)/p`` (seed section 2), so that
        ``q_n + q_t = q``.  ``q_t`` None without tangential forces.
    q_t_over_q : ndarray or None
        ``q_t(xi)/q`` with q the *total* deviator (well defined where ``q(xi)``
        vanishes; at ``xi = inf`` it is the tangential share ``q_t/q``).
    a, a_n, a_t, a_abs, a_n_abs, a_t_abs, theta_b, theta_n, theta_t, dir_b, dir_n, dir_t, defined
        See :class:`SubnetworkAnisotropies` (signed values along ``direction``).
    sigma : ndarray (K, d, d) or None
        Partial Love-Weber stress (None when the volume is unknown).
    p, q : float or None
        Total mean stress and deviator (None when the volume is unknown).
    direction : ndarray (d,)
        Major principal direction of the total stress.
    mean_normal_force : float
        ``<f_n>`` used for the thresholds; ``mean_over`` says how.
    """

    dim: int
    xi: np.ndarray
    n_contacts: np.ndarray
    fraction: np.ndarray
    q_over_p: np.ndarray
    p_over_p: np.ndarray
    q_own_over_p: np.ndarray
    q_n_over_p: np.ndarray
    q_t_over_p: np.ndarray | None
    q_t_over_q: np.ndarray | None
    a: np.ndarray
    a_n: np.ndarray
    a_t: np.ndarray | None
    a_abs: np.ndarray
    a_n_abs: np.ndarray
    a_t_abs: np.ndarray | None
    theta_b: np.ndarray | None
    theta_n: np.ndarray | None
    theta_t: np.ndarray | None
    dir_b: np.ndarray
    dir_n: np.ndarray
    dir_t: np.ndarray | None
    defined: np.ndarray
    sigma: np.ndarray | None
    p: float | None
    q: float | None
    q_total_over_p: float
    direction: np.ndarray
    mean_normal_force: float
    mean_over: str
    method: str
    n_total: int

    _COLUMNS = (
        "xi", "fraction", "n_contacts", "q_over_p", "p_over_p", "q_own_over_p", "q_n_over_p", "q_t_over_p",
        "q_t_over_q", "a", "a_n", "a_t", "a_abs", "a_n_abs", "a_t_abs", "theta_b", "theta_n", "theta_t", "defined",
    )

    def to_dict(self) -> dict:
        """JSON-ready dict of equal-length lists (the CLI's ``xi_curve`` key).

        Keys ``xi, q_over_p, a, a_n, a_t, fraction`` always (``a_t`` is None
        without tangential forces), plus the other columns of
        :meth:`to_dataframe` and the scalars ``mean_normal_force``,
        ``mean_over``, ``method``.  Values where ``defined`` is False are 0.
        """
        out = {}
        for k in self._COLUMNS:
            v = getattr(self, k)
            out[k] = None if v is None else np.asarray(v).tolist()
        out["mean_normal_force"] = self.mean_normal_force
        out["mean_over"] = self.mean_over
        out["method"] = self.method
        return out

    def to_dataframe(self):
        """One row per threshold (pandas DataFrame); 2D angles only in 2D."""
        import pandas as pd

        data = {k: getattr(self, k) for k in self._COLUMNS if getattr(self, k) is not None}
        df = pd.DataFrame(data)
        df.attrs.update(mean_normal_force=self.mean_normal_force, mean_over=self.mean_over, method=self.method, dim=self.dim)
        return df


def _check_method(method):
    if method not in ("exact", "linear"):
        raise ValueError(f"method must be 'exact' or 'linear', got {method!r}")
    return method == "exact"


def _volume_of(contacts: ContactSet, volume):
    if volume is None:
        return contacts.volume
    v = float(volume)
    if not (np.isfinite(v) and v > 0):
        raise ValueError(f"volume must be finite and positive, got {volume!r}")
    return v


def _principal_frame(total: _Sums):
    s = _sym(total.lf[0])
    w, v = np.linalg.eigh(s)
    return w[::-1], v[:, ::-1]


def _grid(xi, r: np.ndarray, num: int) -> np.ndarray:
    if xi is None:
        if num < 2:
            raise ValueError(f"num must be at least 2, got {num}")
        top = np.nextafter(max(float(r.max()), 0.0), np.inf)
        g = np.linspace(0.0, top, num)
        g[-1] = top
        return g
    g = np.atleast_1d(np.asarray(xi, dtype=float))
    if g.ndim != 1 or g.size == 0:
        raise ValueError(f"xi must be a non-empty 1D grid of thresholds, got shape {np.shape(xi)}")
    if np.isnan(g).any():
        raise ValueError("xi: NaN threshold in the grid")
    return g


def xi_curve(
    contacts,
    xi=None,
    *,
    num: int = 201,
    volume: float | None = None,
    method: str = "exact",
    mean_over: str = "all",
) -> XiCurve:
    r"""Partial stresses and anisotropies of the threshold subnetworks :math:`\mathcal S(\xi)`.

    For every threshold of the grid, with :math:`\mathcal S(\xi) = \{c : f_n^c < \xi\langle f_n\rangle\}`
    (seed section 6, Fig. qxi):

    .. math::
        \sigma(\xi) = \frac1V\sum_{c\in\mathcal S(\xi)} \ell^c\otimes f^c, \qquad
        \frac{q(\xi)}{p} = \frac{m_1\cdot\sigma(\xi)\cdot m_1 - m_d\cdot\sigma(\xi)\cdot m_d}{k\, p}

    (``k = 2`` in 2D, 3 in 3D; ``m_1, m_d`` the major and minor principal
    directions of the total stress, ``p`` its mean stress), and the fabric
    and force anisotropies ``a(xi), a_n(xi), a_t(xi)`` of the contacts in
    S(xi) from the moment tensors of :func:`granfabric.fabric.force_tensors`
    (seed eq. Pff; exact or linear inversion as in
    :func:`granfabric.fabric.anisotropies`), signed along ``m_1``.

    All thresholds are computed in one pass over the contacts (see the
    module docstring), ``O(N log K)``.

    Parameters
    ----------
    contacts : ContactSet or Frame
    xi : array_like, optional
        Thresholds (any order, ``inf`` allowed; returned in the given order).
        Default: ``num`` equally spaced values from 0 to just above the
        largest ``f_n/<f_n>``, so that the last point is the whole set.
    num : int
        Size of the default grid.
    volume : float, optional
        Control volume (default ``contacts.volume``).  Only ``sigma``,
        ``p`` and ``q`` need it; every ratio is volume-free.
    method : {"exact", "linear"}
    mean_over : {"all", "force-bearing"}
        How ``<f_n>`` is averaged (see :func:`mean_normal_force`).

    Returns
    -------
    XiCurve

    Raises
    ------
    InsufficientDataError
        Empty contact set, non-positive mean normal force, or non-positive
        total mean stress.
    """
    c = _contacts_of(contacts, "xi_curve")
    exact = _check_method(method)
    if len(c) == 0:
        raise InsufficientDataError("xi-curve undefined: the contact set is empty")
    V = _volume_of(c, volume)
    fmean = mean_normal_force(c, mean_over=mean_over)
    r = c.f_n / fmean
    g = _grid(xi, r, num)
    order = np.argsort(g, kind="stable")
    gs = g[order]
    K = gs.size
    bins = np.searchsorted(gs, r, side="right")  # contact in S(gs[j]) iff j >= bins
    inter = _interval_sums(c, bins, K + 1)
    cum = _cumulative(inter, K)
    total = _Sums(*(None if x is None else x.sum(axis=0, keepdims=True) for x in dataclasses.astuple(inter)))
    return _curve_from_sums(c, cum, total, gs, order, V, fmean, mean_over, method, exact)


def _curve_from_sums(c, cum, total, gs, order, V, fmean, mean_over, method, exact) -> XiCurve:
    d = c.dim
    vals, vecs = _principal_frame(total)
    p_unit = float(vals.mean())  # per unit volume factor 1/V omitted
    if not p_unit > 0:
        raise InsufficientDataError(
            f"q(xi)/p undefined: the total mean stress is not positive (tr(sum l f)/d = {p_unit:g})"
        )
    m1, md = vecs[:, 0], vecs[:, -1]
    q_unit = float((vals[0] - vals[-1]) / (2 if d == 2 else 3))
    q = _deviator(cum.lf, m1, md) / p_unit
    qn = _deviator(cum.lfn, m1, md) / p_unit
    qt = q - qn if c.force is not None else None
    pp = np.trace(cum.lf, axis1=-2, axis2=-1) / d / p_unit
    qown = _own_deviator(cum.lf) / p_unit
    an = _anisotropies_from_sums(cum, m1, exact)
    inv = np.empty_like(order)
    inv[order] = np.arange(order.size)
    back = lambda x: None if x is None else np.ascontiguousarray(x[inv])  # noqa: E731
    q_t_over_q = None
    if qt is not None:
        q_t_over_q = qt * p_unit / q_unit if q_unit != 0 else None
    return XiCurve(
        dim=d,
        xi=back(gs),
        n_contacts=back(cum.count),
        fraction=back(cum.count / len(c)),
        q_over_p=back(q),
        p_over_p=back(pp),
        q_own_over_p=back(qown),
        q_n_over_p=back(qn),
        q_t_over_p=back(qt),
        q_t_over_q=back(q_t_over_q),
        a=back(an.a), a_n=back(an.a_n), a_t=back(an.a_t),
        a_abs=back(an.a_abs), a_n_abs=back(an.a_n_abs), a_t_abs=back(an.a_t_abs),
        theta_b=back(an.theta_b), theta_n=back(an.theta_n), theta_t=back(an.theta_t),
        dir_b=back(an.dir_b), dir_n=back(an.dir_n), dir_t=back(an.dir_t),
        defined=back(an.defined),
        sigma=None if V is None else back(cum.lf / V),
        p=None if V is None else p_unit / V,
        q=None if V is None else q_unit / V,
        q_total_over_p=q_unit / p_unit,
        direction=m1,
        mean_normal_force=fmean,
        mean_over=mean_over,
        method=method,
        n_total=len(c),
    )


# --------------------------------------------------------------------------
# weak / strong
# --------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class WeakStrong:
    r"""Weak/strong decomposition at threshold ``xi`` (see :func:`weak_strong`).

    Attributes
    ----------
    xi : float
        Threshold (1 for the seed's weak network).
    n_weak, n_strong : int
    weak_fraction : float
        ``n_weak / N`` (seed: > 0.58 in the critical state).
    weak_p_share : float
        ``p_w / p``, the weak network's share of the mean stress (seed: about 0.29).
    p_weak, p_strong : float or None
        Mean stresses of the two networks (None without a volume); ``p_w`` of
        seed eq. sigw.
    q_weak_over_p, q_strong_over_p : float
        Signed deviators in the total principal frame, over p (seed: q(1) ~ 0).
    weak_deviator_over_p : ndarray (d, d)
        ``(sym sigma_w - p_w I) / p``: the deviator left in the weak network.
    sigma_weak, sigma_strong : ndarray (d, d) or None
        Partial stresses (None without a volume); ``sigma = sigma_weak + sigma_strong``.
    weak, strong : dict
        Anisotropies of each network: ``a, a_n, a_t`` (signed along the major
        principal stress direction), ``a_abs, a_n_abs, a_t_abs`` and the own
        directions ``dir_b, dir_n, dir_t`` (and 2D angles ``theta_*``);
        ``defined`` False for an empty network (values 0).
    weak_angle_to_stress, strong_angle_to_stress : float
        Angle (radians, in [0, pi/2]) between each network's privileged
        fabric direction and the major principal stress direction.  The seed
        finds the weak contacts along the minor direction (angle ~ pi/2) and
        the strong ones along the major direction (angle ~ 0).
    direction : ndarray (d,)
        Major principal stress direction.
    mean_normal_force : float
    """

    xi: float
    n_weak: int
    n_strong: int
    weak_fraction: float
    weak_p_share: float
    p: float | None
    p_weak: float | None
    p_strong: float | None
    q_weak_over_p: float
    q_strong_over_p: float
    weak_deviator_over_p: np.ndarray
    sigma_weak: np.ndarray | None
    sigma_strong: np.ndarray | None
    weak: dict
    strong: dict
    weak_angle_to_stress: float
    strong_angle_to_stress: float
    direction: np.ndarray
    mean_normal_force: float
    mean_over: str

    def to_dict(self) -> dict:
        """Flat JSON-ready dict: ``weak_fraction, weak_p_share, p_weak, q_weak_over_p``, ..."""
        def sub(prefix, dd):
            return {f"{prefix}_{k}": (None if v is None else (v.tolist() if isinstance(v, np.ndarray) else v)) for k, v in dd.items()}

        out = {
            "weak_xi": self.xi,
            "n_weak": self.n_weak,
            "n_strong": self.n_strong,
            "weak_fraction": self.weak_fraction,
            "weak_p_share": self.weak_p_share,
            "p_weak": self.p_weak,
            "p_strong": self.p_strong,
            "q_weak_over_p": self.q_weak_over_p,
            "q_strong_over_p": self.q_strong_over_p,
            "weak_angle_to_stress": self.weak_angle_to_stress,
            "strong_angle_to_stress": self.strong_angle_to_stress,
            "weak_mean_normal_force": self.mean_normal_force,
            "weak_mean_over": self.mean_over,
        }
        out.update(sub("weak", self.weak))
        out.update(sub("strong", self.strong))
        return out


def _angle_between_axes(u, v) -> float:
    c = abs(float(np.dot(u, v)) / (np.linalg.norm(u) * np.linalg.norm(v)))
    return float(np.arccos(min(1.0, c)))


def weak_strong(
    contacts,
    *,
    xi: float = 1.0,
    volume: float | None = None,
    method: str = "exact",
    mean_over: str = "all",
) -> WeakStrong:
    r"""Split the contacts into the weak network :math:`\mathcal S(\xi)` and the strong rest.

    .. math:: \sigma = \sigma_w + \sigma_s, \qquad
              \sigma_w = \frac1V\sum_{f_n < \xi\langle f_n\rangle}\ell\otimes f

    and, since the weak network carries (nearly) no deviator, seed eq. sigw
    :math:`\sigma \simeq p_w I + \sigma_s` with the weak pressure
    :math:`p_w = \mathrm{tr}\,\sigma_w/d`.  Reports the weak fraction, the
    weak share ``p_w/p`` of the mean stress, the deviator left in the weak
    network, and the anisotropies and privileged directions of each network.

    Parameters
    ----------
    contacts : ContactSet or Frame
    xi : float
        Threshold in units of ``<f_n>`` (default 1, the seed's split).
    volume, method, mean_over
        As in :func:`xi_curve`.

    Raises
    ------
    InsufficientDataError
        As :func:`xi_curve`.
    """
    cur = xi_curve(contacts, [float(xi)], volume=volume, method=method, mean_over=mean_over)
    c = _contacts_of(contacts, "weak_strong")
    exact = _check_method(method)
    fmean = cur.mean_normal_force
    d = c.dim
    mask = c.f_n / fmean < float(xi)
    bins = np.where(mask, 0, 1).astype(np.int64)
    inter = _interval_sums(c, bins, 2)
    m = cur.direction
    an = _anisotropies_from_sums(inter, m, exact)
    vals, vecs = _principal_frame(_Sums(*(None if x is None else x.sum(axis=0, keepdims=True) for x in dataclasses.astuple(inter))))
    p_unit = float(vals.mean())
    m1, md = vecs[:, 0], vecs[:, -1]
    qs = _deviator(inter.lf, m1, md) / p_unit
    ps = np.trace(inter.lf, axis1=-2, axis2=-1) / d / p_unit

    def pick(k):
        out = {}
        for name in ("a", "a_n", "a_t", "a_abs", "a_n_abs", "a_t_abs", "theta_b", "theta_n", "theta_t"):
            v = getattr(an, name)
            out[name] = None if v is None else float(v[k])
        for name in ("dir_b", "dir_n", "dir_t"):
            v = getattr(an, name)
            out[name] = None if v is None else np.array(v[k])
        out["defined"] = bool(an.defined[k])
        return out

    weak, strong = pick(0), pick(1)
    sw = _sym(inter.lf[0]) / p_unit
    V = _volume_of(c, volume)
    ang = lambda dd: _angle_between_axes(dd["dir_b"], m) if dd["defined"] else 0.0  # noqa: E731
    n = len(c)
    return WeakStrong(
        xi=float(xi),
        n_weak=int(inter.count[0]),
        n_strong=int(inter.count[1]),
        weak_fraction=float(inter.count[0] / n),
        weak_p_share=float(ps[0]),
        p=cur.p,
        p_weak=None if cur.p is None else float(ps[0]) * cur.p,
        p_strong=None if cur.p is None else float(ps[1]) * cur.p,
        q_weak_over_p=float(qs[0]),
        q_strong_over_p=float(qs[1]),
        weak_deviator_over_p=sw - float(ps[0]) * np.eye(d),
        sigma_weak=None if V is None else inter.lf[0] / V,
        sigma_strong=None if V is None else inter.lf[1] / V,
        weak=weak,
        strong=strong,
        weak_angle_to_stress=ang(weak),
        strong_angle_to_stress=ang(strong),
        direction=m,
        mean_normal_force=fmean,
        mean_over=mean_over,
    )
