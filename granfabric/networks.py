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
(one product with a sparse contacts x intervals one-hot matrix per chunk of
contacts) and the interval sums are accumulated along the grid (cumulative
sums).  Cost ``O(N log K)`` for ``N`` contacts and ``K`` grid points
(``O(N)`` on the default uniform grid, binned arithmetically), memory
``O(K)`` beyond one chunk of contacts.  The result is identical to sorting
the forces once and cutting the cumulative sums at the grid points.

Threshold normalisation
-----------------------
``<f_n>`` is the mean normal force over *all* contacts of the set by default
(``mean_over="all"``, the seed's definition and LMGC90's ``reac_mean``);
``mean_over="force-bearing"`` averages over contacts with ``f_n > 0`` only.
The value used is returned with every result.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from . import _kernels
from .contacts import ContactSet, Frame, Particles
from .errors import ContactDataError, InsufficientDataError, MissingFieldError
from .fabric import _invert_2d, _invert_3d_axi, _tangential_2d, _tangential_3d

__all__ = [
    "Coordination",
    "ForcePDF",
    "Sliding",
    "SubnetworkAnisotropies",
    "WeakStrong",
    "XiCurve",
    "coordination",
    "force_pdf",
    "mean_normal_force",
    "remove_rattlers",
    "sliding",
    "subnetwork_mask",
    "weak_strong",
    "xi_curve",
]

_CHUNK = 1 << 16
_MEAN_OVER = ("all", "force-bearing")


# --------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------
def _contacts_of(obj, what: str) -> ContactSet:
    if isinstance(obj, Frame):
        if not obj.contacts_known:
            raise MissingFieldError("contacts", what, "this frame was read from a file without contact information")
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

    def __sub__(self, other: _Sums) -> _Sums:
        return _Sums(
            self.count - other.count,
            self.sfn - other.sfn,
            self.lf - other.lf,
            self.lfn - other.lfn,
            self.nn - other.nn,
            self.fnnn - other.fnnn,
            None if self.nf is None else self.nf - other.nf,
        )


def _interval_sums(contacts: ContactSet, bins: np.ndarray, nbins: int, chunk: int = _CHUNK) -> _Sums:
    """Per-interval sums of the per-contact tensors, contacts binned by ``bins``.

    Per chunk of contacts, the (ncol, chunk) matrix of per-contact tensor
    components (long 1D products) is reduced by one product with the sparse
    one-hot matrix (contacts x bins, CSR, built without sorting), i.e. one
    streaming pass over the chunk.
    """
    import scipy.sparse as sp

    d = contacts.dim
    n, l, fn = contacts.normal, contacts.branch, contacts.f_n
    f = contacts.force
    iu = _iu(d)
    nsym = len(iu)
    pairs = []  # (a, i, b, j): product of column i of array a and column j of array b
    for i in range(d):
        for j in range(d):
            pairs.append(("l", i, "f", j))
    for i in range(d):
        for j in range(d):
            pairs.append(("l", i, "fnn", j))
    pairs += [("n", i, "n", j) for i, j in iu]
    pairs += [("fnn", i, "n", j) for i, j in iu]
    ncol = 1 + len(pairs) + (nsym if f is not None else 0)
    compiled = None
    if len(fn) >= _kernels.COMPILE_MIN:  # one compiled pass, same column layout
        compiled = _kernels.binned_moments(l, n, f, None if f is not None else fn, bins, nbins)
    if compiled is not None:
        count, acc = compiled
        return _split_columns(count, acc, d, nsym, f is not None)
    acc = np.zeros((ncol, nbins))
    count = np.bincount(bins, minlength=nbins).astype(np.int64)
    WT = np.empty((ncol, min(chunk, max(len(fn), 1))))
    for s in range(0, len(fn), chunk):
        b = bins[s : s + chunk]
        m = b.size
        W = WT[:, :m]
        arrs = {"l": l[s : s + chunk], "n": n[s : s + chunk]}
        ff = fn[s : s + chunk]
        arrs["fnn"] = arrs["n"] * ff[:, None]
        arrs["f"] = arrs["fnn"] if f is None else f[s : s + chunk]
        W[0] = ff
        for k, (a, i, bb, j) in enumerate(pairs, start=1):
            np.multiply(arrs[a][:, i], arrs[bb][:, j], out=W[k])
        if f is not None:
            o = 1 + len(pairs)
            nv, fv = arrs["n"], arrs["f"]
            for k, (i, j) in enumerate(iu):
                np.multiply(nv[:, i], fv[:, j], out=W[o + k])
                if i != j:
                    W[o + k] += nv[:, j] * fv[:, i]
                    W[o + k] *= 0.5
        onehot = sp.csr_matrix((np.ones(m), b, np.arange(m + 1)), shape=(m, nbins))
        acc += np.asarray(W @ onehot)
    return _split_columns(count, acc.T, d, nsym, f is not None)


def _split_columns(count, acc, d, nsym, has_force) -> _Sums:
    """(nbins, ncol) accumulated columns -> _Sums (layout of ``_kernels.binned_moments``)."""
    nbins = acc.shape[0]
    o = 1
    lf = acc[:, o : o + d * d].reshape(nbins, d, d)
    o += d * d
    lfn = acc[:, o : o + d * d].reshape(nbins, d, d)
    o += d * d
    nn = _unpack_sym(acc[:, o : o + nsym], d)
    o += nsym
    fnnn = _unpack_sym(acc[:, o : o + nsym], d)
    o += nsym
    nf = _unpack_sym(acc[:, o : o + nsym], d) if has_force else None
    return _Sums(count, np.ascontiguousarray(acc[:, 0]), lf, lfn, nn, fnnn, nf)


def _bin_index(gs: np.ndarray, r: np.ndarray, uniform: bool) -> np.ndarray:
    """First index j with gs[j] > r (``searchsorted(gs, r, 'right')``); O(1) per contact on a uniform grid."""
    if not uniform:
        return np.searchsorted(gs, r, side="right")
    K = gs.size
    dx = (gs[-1] - gs[0]) / (K - 1)
    j = np.floor((r - gs[0]) / dx).astype(np.int64) + 1
    np.clip(j, 0, K, out=j)
    # round-off fix-ups against the actual grid values
    lo = j - 1
    down = (lo >= 0) & (gs[np.clip(lo, 0, K - 1)] > r)
    j[down] -= 1
    up = (j < K) & (gs[np.clip(j, 0, K - 1)] <= r)
    j[up] += 1
    return j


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

    with np.errstate(divide="ignore", invalid="ignore"):  # empty subsets are masked by the caller
        An = _invert_2d(A, 2 * _devvec2(chin), exact)
        At = None if chit is None else _tangential_2d(A, An, 2 * _devvec2(chit), exact)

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
    with np.errstate(divide="ignore", invalid="ignore"):  # empty subsets are masked by the caller
        an = _invert_3d_axi(a, dn, exact)
        at = None if chit is None else _tangential_3d(a, an, np.einsum("ki,kij,kj->k", m, chit, m), exact)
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
        *vals,
        *(cleand(x) for x in dirs),
        *(clean(t) if t is not None else None for t in thetas),
        finite,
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
        "xi",
        "fraction",
        "n_contacts",
        "q_over_p",
        "p_over_p",
        "q_own_over_p",
        "q_n_over_p",
        "q_t_over_p",
        "q_t_over_q",
        "a",
        "a_n",
        "a_t",
        "a_abs",
        "a_n_abs",
        "a_t_abs",
        "theta_b",
        "theta_n",
        "theta_t",
        "defined",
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
        df.attrs.update(
            mean_normal_force=self.mean_normal_force, mean_over=self.mean_over, method=self.method, dim=self.dim
        )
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
    uniform = xi is None and gs.size > 2
    bins = _bin_index(gs, r, uniform)  # contact in S(gs[j]) iff j >= bins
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
        a=back(an.a),
        a_n=back(an.a_n),
        a_t=back(an.a_t),
        a_abs=back(an.a_abs),
        a_n_abs=back(an.a_n_abs),
        a_t_abs=back(an.a_t_abs),
        theta_b=back(an.theta_b),
        theta_n=back(an.theta_n),
        theta_t=back(an.theta_t),
        dir_b=back(an.dir_b),
        dir_n=back(an.dir_n),
        dir_t=back(an.dir_t),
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
            return {
                f"{prefix}_{k}": (None if v is None else (v.tolist() if isinstance(v, np.ndarray) else v))
                for k, v in dd.items()
            }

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
    vals, vecs = _principal_frame(
        _Sums(*(None if x is None else x.sum(axis=0, keepdims=True) for x in dataclasses.astuple(inter)))
    )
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


# --------------------------------------------------------------------------
# force distributions
# --------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class ForcePDF:
    r"""Histogram density, fits and moments of a force distribution (see :func:`force_pdf`).

    Attributes
    ----------
    component : str
        ``"normal"`` (``f_n``) or ``"tangential"`` (``|f_t|``).
    scale : str
        ``"linear"`` or ``"log"`` binning.
    edges, centres : ndarray
        Bin edges (B+1,) and centres (B,) (geometric centres for log bins).
    counts : ndarray of int
    density : ndarray
        ``counts / (N width)`` with N *all* contacts, so the density
        integrates to the fraction of contacts inside the bins (1 for linear
        bins; ``1 - n_excluded/N`` for log bins).
    n_contacts, n_excluded : int
        Contacts given, contacts outside log bins (``x <= 0``, e.g. zero-force
        contacts), reported, never silently dropped.
    norm : float
        Normalising force (``<f_n>`` or ``<|f_t|>``, or 1 when ``normalise=False``).
    moments : dict
        ``mean, std, m2`` (``<x^2>``), ``m2_over_mean2`` (``<x^2>/<x>^2``),
        ``skewness, excess_kurtosis, median, max, fraction_below_mean``
        (seed: more than 58 % of the normal forces are below the mean).
    weak_uniform_density : float
        Maximum-likelihood uniform density on ``(0, 1)`` of the weak part
        (``x < 1``): ``n(x < 1)/N``.
    weak_exponent : float or None
        Maximum-likelihood power law :math:`P \propto x^{\alpha}` on
        ``(0, 1)``: :math:`\hat\alpha = -1 - n/\sum\ln x_i` (``0``: uniform).
        None with fewer than 2 weak forces.
    strong_decay : float or None
        Maximum-likelihood exponential tail :math:`P \propto e^{-\beta x}` on
        ``x >= 1``: :math:`\hat\beta = 1/\langle x - 1\rangle`.  None with
        fewer than 2 strong forces or all at ``x = 1``.
    """

    component: str
    scale: str
    edges: np.ndarray
    centres: np.ndarray
    counts: np.ndarray
    density: np.ndarray
    n_contacts: int
    n_excluded: int
    norm: float
    moments: dict
    weak_uniform_density: float
    weak_exponent: float | None
    strong_decay: float | None

    def to_dataframe(self):
        """Bins as a pandas DataFrame: ``left, right, centre, count, density``; fits in ``attrs``."""
        import pandas as pd

        df = pd.DataFrame(
            {
                "left": self.edges[:-1],
                "right": self.edges[1:],
                "centre": self.centres,
                "count": self.counts,
                "density": self.density,
            }
        )
        df.attrs.update(
            self.fits(),
            component=self.component,
            scale=self.scale,
            norm=self.norm,
            n_contacts=self.n_contacts,
            n_excluded=self.n_excluded,
        )
        return df

    def fits(self) -> dict:
        """Moments and fits as a flat dict (JSON-ready)."""
        out = {f"{k}": v for k, v in self.moments.items()}
        out.update(
            weak_uniform_density=self.weak_uniform_density,
            weak_exponent=self.weak_exponent,
            strong_decay=self.strong_decay,
        )
        return out

    def to_dict(self) -> dict:
        """JSON-ready dict with the bins and the fits."""
        out = {
            "component": self.component,
            "scale": self.scale,
            "norm": self.norm,
            "n_contacts": self.n_contacts,
            "n_excluded": self.n_excluded,
            "edges": self.edges.tolist(),
            "centres": self.centres.tolist(),
            "counts": self.counts.tolist(),
            "density": self.density.tolist(),
        }
        out.update(self.fits())
        return out


#: Default lower end of log bins, relative to the largest force (see :func:`force_pdf`).
LOG_FLOOR = 1e-12


def force_pdf(
    contacts,
    *,
    component: str = "normal",
    scale: str = "linear",
    bins: int = 50,
    normalise: bool = True,
    range: tuple | None = None,
    mean_over: str = "all",
) -> ForcePDF:
    r"""Probability density of normal (or tangential) forces, with fits and moments.

    ``x = f_n/<f_n>`` (``component="normal"``) or ``x = |f_t|/<|f_t|>``
    (``"tangential"``; 2D: the signed ``f_t`` taken in absolute value).

    Binning: ``scale="linear"``: ``bins`` equal bins over ``range`` (default
    ``[min(x, 0), max(x)]``); ``scale="log"``: ``bins`` geometric bins over
    ``range`` (default ``[min(x > 0), max(x)]``), the natural choice for the
    weak (power-law) part; contacts with ``x <= 0`` cannot be placed on a log
    axis and are counted in ``n_excluded``, as are, by default, forces below
    ``LOG_FLOOR`` (1e-12) times the largest one.  ``density = counts/(N width)``.

    Fits (maximum likelihood on the raw values, independent of binning;
    seed section 6: a nearly uniform or power-law weak part below the mean,
    an exponential decay above it):

    .. math:: \hat\alpha = -1 - \frac{n_w}{\sum_{0<x_i<1}\ln x_i}, \qquad
              \hat\beta = \frac{1}{\langle x-1\rangle_{x\ge1}}

    Parameters
    ----------
    contacts : ContactSet or Frame
    component : {"normal", "tangential"}
    scale : {"linear", "log"}
    bins : int
    normalise : bool
        Divide by the mean (``mean_over`` for the normal force); the fits
        assume normalised values.
    range : (float, float), optional
    mean_over : {"all", "force-bearing"}

    Raises
    ------
    InsufficientDataError
        Empty set, non-positive mean, or no value to bin.
    MissingFieldError
        ``component="tangential"`` without tangential forces.
    """
    c = _contacts_of(contacts, "force_pdf")
    if component not in ("normal", "tangential"):
        raise ValueError(f"component must be 'normal' or 'tangential', got {component!r}")
    if scale not in ("linear", "log"):
        raise ValueError(f"scale must be 'linear' or 'log', got {scale!r}")
    if int(bins) < 1:
        raise ValueError(f"bins must be a positive integer, got {bins!r}")
    bins = int(bins)
    if len(c) == 0:
        raise InsufficientDataError("force PDF undefined: the contact set is empty")
    if component == "normal":
        x = c.f_n
        norm = mean_normal_force(c, mean_over=mean_over) if normalise else 1.0
    else:
        x = np.abs(c.f_t)
        norm = float(x.mean()) if normalise else 1.0
        if not norm > 0:
            raise InsufficientDataError("tangential force PDF undefined: every tangential force is zero")
    x = x / norm
    N = x.size
    if scale == "linear":
        lo, hi = (min(float(x.min()), 0.0), float(x.max())) if range is None else map(float, range)
        if not hi > lo:
            raise InsufficientDataError(f"force PDF undefined: empty range [{lo:g}, {hi:g}] (all forces equal zero?)")
        edges = np.linspace(lo, hi, bins + 1)
        centres = 0.5 * (edges[1:] + edges[:-1])
        inside = (x >= lo) & (x <= hi)
    else:
        pos = x > 0
        if not pos.any():
            raise InsufficientDataError("log-binned force PDF undefined: no positive force")
        if range is None:
            hi = float(x[pos].max())
            # forces below LOG_FLOOR x the largest (round-off of a solver, denormals) would stretch the
            # log axis over hundreds of decades: they fall below the range and count in n_excluded
            lo = max(float(x[pos].min()), hi * LOG_FLOOR)
        else:
            lo, hi = map(float, range)
        if not (lo > 0 and hi > lo):
            if range is None and hi == lo:
                hi = lo * (1 + 1e-9)
            else:
                raise ValueError(f"log bins need 0 < low < high, got range ({lo:g}, {hi:g})")
        edges = np.geomspace(lo, hi, bins + 1)
        centres = np.sqrt(edges[1:] * edges[:-1])
        inside = pos & (x >= lo) & (x <= hi)
    xi_ = x[inside]
    idx = np.clip(np.searchsorted(edges, xi_, side="right") - 1, 0, bins - 1)
    counts = np.bincount(idx, minlength=bins).astype(np.int64)
    density = counts / (N * np.diff(edges))
    mean = float(x.mean())
    std = float(x.std())
    m2 = float(np.mean(x * x))
    if std > 0:
        z = (x - mean) / std
        skew, kurt = float(np.mean(z**3)), float(np.mean(z**4) - 3)
    else:
        skew = kurt = 0.0
    moments = {
        "mean": mean,
        "std": std,
        "m2": m2,
        "m2_over_mean2": m2 / mean**2 if mean != 0 else None,
        "skewness": skew,
        "excess_kurtosis": kurt,
        "median": float(np.median(x)),
        "max": float(x.max()),
        "fraction_below_mean": float(np.mean(x < mean)),
    }
    weak = x[(x > 0) & (x < 1)]
    slog = float(np.log(weak).sum()) if weak.size else 0.0
    alpha = -1.0 - weak.size / slog if weak.size >= 2 and slog < 0 else None
    strong = x[x >= 1]
    excess = float((strong - 1).mean()) if strong.size else 0.0
    beta = 1.0 / excess if strong.size >= 2 and excess > 0 else None
    return ForcePDF(
        component,
        scale,
        edges,
        centres,
        counts,
        density,
        N,
        int(N - inside.sum()),
        float(norm),
        moments,
        float(np.sum((x >= 0) & (x < 1)) / N),
        alpha,
        beta,
    )


# --------------------------------------------------------------------------
# friction mobilisation
# --------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class Sliding:
    r"""Sliding contacts and friction mobilisation (see :func:`sliding`).

    Attributes
    ----------
    mu_s, tol : float
        Friction coefficient and relative tolerance used.
    mask : ndarray of bool (N,)
        Sliding contacts: ``f_n > 0`` and ``|f_t| >= (1 - tol) mu_s f_n``.
    n_sliding, n_force_bearing, n_zero_force : int
        ``n_zero_force`` counts contacts with ``f_n <= 0``: they carry no
        normal force, cannot be said to slide and have no mobilisation.
    fraction : float
        ``n_sliding / N`` (all contacts).
    fraction_of_force_bearing : float
        ``n_sliding / n_force_bearing``.
    weak_share : float or None
        Share of the sliding contacts that are weak (``f_n < xi <f_n>``); the
        seed: nearly all sliding contacts are in the weak network.  None
        when no contact slides.
    weak_sliding_fraction, strong_sliding_fraction : float
        Sliding fraction inside each network (0 for an empty network).
    mobilisation : ndarray (n_force_bearing,)
        :math:`|f_t|/(\mu_s f_n)` of the force-bearing contacts (may exceed 1
        slightly in solver output).
    mobilisation_edges, mobilisation_density : ndarray
        Histogram of the mobilisation on ``[0, max(1, max)]``, density over
        the force-bearing contacts.
    mean_mobilisation : float or None
    """

    mu_s: float
    tol: float
    xi: float
    mask: np.ndarray
    n_sliding: int
    n_force_bearing: int
    n_zero_force: int
    fraction: float
    fraction_of_force_bearing: float
    weak_share: float | None
    weak_sliding_fraction: float
    strong_sliding_fraction: float
    mobilisation: np.ndarray
    mobilisation_edges: np.ndarray
    mobilisation_density: np.ndarray
    mean_mobilisation: float | None

    def to_dict(self) -> dict:
        return {
            "mu_s": self.mu_s,
            "sliding_tol": self.tol,
            "n_sliding": self.n_sliding,
            "n_force_bearing": self.n_force_bearing,
            "n_zero_force": self.n_zero_force,
            "sliding_fraction": self.fraction,
            "sliding_fraction_of_force_bearing": self.fraction_of_force_bearing,
            "sliding_weak_share": self.weak_share,
            "weak_sliding_fraction": self.weak_sliding_fraction,
            "strong_sliding_fraction": self.strong_sliding_fraction,
            "mean_mobilisation": self.mean_mobilisation,
        }


def _mu_s(obj, mu_s):
    if mu_s is None:
        meta = obj.metadata if isinstance(obj, Frame) else {}
        if "mu_s" not in meta:
            raise MissingFieldError(
                "mu_s",
                "the sliding criterion |f_t| >= mu_s f_n",
                "pass mu_s= or give a Frame whose metadata holds 'mu_s'",
            )
        mu_s = meta["mu_s"]
    mu = float(mu_s)
    if not (np.isfinite(mu) and mu >= 0):
        raise ValueError(f"mu_s must be finite and non-negative, got {mu_s!r}")
    if mu == 0:
        raise InsufficientDataError(
            "sliding undefined for frictionless contacts (mu_s = 0): every force-bearing contact is at the Coulomb limit"
        )
    return mu


def sliding(
    contacts,
    *,
    mu_s: float | None = None,
    tol: float = 1e-6,
    xi: float = 1.0,
    bins: int = 20,
    mean_over: str = "all",
) -> Sliding:
    r"""Sliding contacts, their place in the weak network, and friction mobilisation.

    A contact slides when it is at the Coulomb limit within ``tol``:

    .. math:: f_n > 0 \quad\text{and}\quad |f_t| \ge (1 - \mathrm{tol})\,\mu_s f_n

    and its mobilisation is :math:`|f_t|/(\mu_s f_n)` (seed section 6:
    sliding contacts are concentrated in the weak network; the tangential
    share of the deviator, :math:`q_t(\xi)/q`, is in :func:`xi_curve`).

    Parameters
    ----------
    contacts : ContactSet or Frame
        Needs full force vectors.
    mu_s : float, optional
        Interparticle friction coefficient; default ``frame.metadata['mu_s']``.
    tol : float
        Relative tolerance on the Coulomb limit.
    xi : float
        Weak/strong threshold in units of ``<f_n>``.
    bins : int
        Bins of the mobilisation histogram.

    Raises
    ------
    MissingFieldError
        No ``mu_s`` anywhere, or no tangential forces.
    InsufficientDataError
        Empty set, ``mu_s = 0``, or no force-bearing contact.
    """
    c = _contacts_of(contacts, "sliding")
    mu = _mu_s(contacts, mu_s)
    if not (np.isfinite(tol) and 0 <= tol < 1):
        raise ValueError(f"tol must be in [0, 1), got {tol!r}")
    if len(c) == 0:
        raise InsufficientDataError("sliding fraction undefined: the contact set is empty")
    ft = np.abs(c.f_t)
    fn = c.f_n
    bearing = fn > 0
    nb = int(bearing.sum())
    if nb == 0:
        raise InsufficientDataError("sliding undefined: no contact carries a positive normal force")
    mask = bearing & (ft >= (1 - tol) * mu * fn)
    mask.setflags(write=False)
    weak = fn < float(xi) * mean_normal_force(c, mean_over=mean_over)
    ns = int(mask.sum())
    mob = ft[bearing] / (mu * fn[bearing])
    mob.setflags(write=False)
    top = max(1.0, float(mob.max()))
    edges = np.linspace(0.0, top, int(bins) + 1)
    idx = np.clip(np.searchsorted(edges, mob, side="right") - 1, 0, int(bins) - 1)
    dens = np.bincount(idx, minlength=int(bins)) / (nb * np.diff(edges))
    nw, nst = int(weak.sum()), int((~weak).sum())
    return Sliding(
        mu,
        float(tol),
        float(xi),
        mask,
        ns,
        nb,
        len(c) - nb,
        ns / len(c),
        ns / nb,
        (int((mask & weak).sum()) / ns) if ns else None,
        int((mask & weak).sum()) / nw if nw else 0.0,
        int((mask & ~weak).sum()) / nst if nst else 0.0,
        mob,
        edges,
        dens,
        float(mob.mean()),
    )


# --------------------------------------------------------------------------
# coordination and rattlers
# --------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class Coordination:
    r"""Coordination numbers, rattlers and connectivity (see :func:`coordination`).

    Attributes
    ----------
    n_particles : int
        Particles counted: all of ``particles`` when given, else those seen
        in the contact ids.
    particles_known : bool
        False without particle data: particles touching nothing are then
        invisible (``unseen`` says so) and ``z`` is over the seen ones only.
    unseen : str or None
        What could not be seen (None with particle data).
    n_isolated : int
        Particles (from ``particles``) with no contact at all; rattlers.
    n_contacts, n_force_bearing, n_zero_force : int
        Contacts, contacts with ``|f_n| > force_tol``, and the rest
        (zero-force contacts: counted in ``z_geometric``, not in the
        force network).
    z_geometric : float
        ``2 N_c / N_p`` with every contact and every particle.
    z : float
        ``2 N_c^f / N_p`` with the force-bearing contacts and every particle.
    z_nonrattler : float
        ``2 N_c^* / N_p^*`` on the backbone left after iterative rattler
        removal (``z*``; 0 when nothing is left, see ``n_backbone``).
    min_contacts : int
        Rattler threshold used: particles with fewer force-bearing contacts
        than this are removed, repeatedly, until none is left.
    iterations : int
        Removal rounds.
    rattler_ids, backbone_ids : ndarray of int
    n_rattlers, n_backbone, n_backbone_contacts : int
    rattler_fraction : float
        ``x_0 = n_rattlers / n_particles``.
    degree_ids, degree : ndarray of int
        Force-bearing contacts per particle (``degree_ids`` sorted).
    k, pk : ndarray
        Connectivity distribution ``P(k)`` over all counted particles.
    k_backbone, pk_backbone : ndarray
        ``P(k)`` over the backbone (degrees inside the backbone).
    n_clusters : int
        Connected components of the backbone.
    """

    n_particles: int
    particles_known: bool
    unseen: str | None
    n_isolated: int
    n_contacts: int
    n_force_bearing: int
    n_zero_force: int
    z_geometric: float
    z: float
    z_nonrattler: float
    min_contacts: int
    force_tol: float
    iterations: int
    rattler_ids: np.ndarray
    backbone_ids: np.ndarray
    n_rattlers: int
    n_backbone: int
    n_backbone_contacts: int
    rattler_fraction: float
    degree_ids: np.ndarray
    degree: np.ndarray
    k: np.ndarray
    pk: np.ndarray
    k_backbone: np.ndarray
    pk_backbone: np.ndarray
    n_clusters: int

    def to_dict(self) -> dict:
        return {
            "n_particles": self.n_particles,
            "particles_known": self.particles_known,
            "unseen": self.unseen,
            "n_isolated": self.n_isolated,
            "n_zero_force": self.n_zero_force,
            "z_geometric": self.z_geometric,
            "z": self.z,
            "z_nonrattler": self.z_nonrattler,
            "rattler_fraction": self.rattler_fraction,
            "n_rattlers": self.n_rattlers,
            "rattler_min_contacts": self.min_contacts,
            "rattler_iterations": self.iterations,
            "n_clusters": self.n_clusters,
            "pk": {int(k): float(p) for k, p in zip(self.k, self.pk)},
        }


def _pk(deg: np.ndarray):
    if deg.size == 0:
        return np.zeros(0, np.int64), np.zeros(0)
    cnt = np.bincount(deg)
    k = np.flatnonzero(cnt)
    return k, cnt[k] / deg.size


def remove_rattlers(i1: np.ndarray, i2: np.ndarray, n_nodes: int, min_contacts: int):
    """Iterative rattler removal on a multigraph (the k-core of the contact graph).

    Parameters
    ----------
    i1, i2 : ndarray of int, shape (M,)
        Node indices (``0 <= i < n_nodes``) of the force-bearing contacts.
    n_nodes : int
    min_contacts : int
        Nodes with fewer incident contacts are removed; repeated until every
        remaining node has at least ``min_contacts`` contacts among the
        remaining ones.

    Returns
    -------
    alive : ndarray of bool (n_nodes,)
    degree : ndarray of int (n_nodes,)
        Degree inside the remaining graph (meaningless for removed nodes).
    iterations : int

    Notes
    -----
    Sparse adjacency (``scipy.sparse`` CSR); each round removes the current
    under-connected nodes and decrements their neighbours' degrees from the
    removed rows only, so the total work is ``O(M + n_nodes)`` plus one
    vector operation per round.  The result (the ``min_contacts``-core) is
    unique: independent of node order, and idempotent.
    """
    import scipy.sparse as sp

    i1 = np.asarray(i1, np.int64)
    i2 = np.asarray(i2, np.int64)
    ones = np.ones(i1.size, np.int64)
    A = sp.coo_matrix(
        (np.concatenate([ones, ones]), (np.concatenate([i1, i2]), np.concatenate([i2, i1]))), shape=(n_nodes, n_nodes)
    ).tocsr()
    A.sum_duplicates()
    deg = np.bincount(i1, minlength=n_nodes) + np.bincount(i2, minlength=n_nodes)
    alive = np.ones(n_nodes, bool)
    remove = np.flatnonzero(deg < min_contacts)
    it = 0
    while remove.size:
        it += 1
        alive[remove] = False
        starts = A.indptr[remove]
        lens = A.indptr[remove + 1] - starts
        tot = int(lens.sum())
        pos = np.repeat(starts - (np.cumsum(lens) - lens), lens) + np.arange(tot)
        nb = A.indices[pos]
        np.subtract.at(deg, nb, A.data[pos])
        cand = np.unique(nb)
        remove = cand[alive[cand] & (deg[cand] < min_contacts)]
    return alive, deg, it


def coordination(
    contacts,
    particles: Particles | None = None,
    *,
    min_contacts: int | None = None,
    frictionless: bool = False,
    force_tol: float = 0.0,
) -> Coordination:
    r"""Coordination number ``z = 2 N_c/N_p`` with iterative rattler removal.

    Rattlers: particles with fewer than ``min_contacts`` force-bearing
    contacts (``|f_n| > force_tol``) are removed, with their contacts, and
    the rule is applied again until no such particle is left (default 2, the
    rule of contact-dynamics studies of frictional disk packings; ``d + 1``
    with ``frictionless=True``).  Then

    .. math:: z = \frac{2 N_c^f}{N_p}, \qquad z^* = \frac{2 N_c^*}{N_p^*},
              \qquad x_0 = 1 - \frac{N_p^*}{N_p}

    (seed section 5 uses ``z`` of the force-bearing backbone).  Contacts
    with ``|f_n| <= force_tol`` are counted apart (``n_zero_force``) and
    enter ``z_geometric`` only.  A contact is one contact whatever the pair:
    two contacts between the same two particles count twice.

    Parameters
    ----------
    contacts : ContactSet or Frame
        A Frame supplies ``particles`` when it has them.
    particles : Particles, optional
        Makes particles without any contact visible (they are rattlers).
        Without it, only particles seen in the contact ids are counted and
        the result says so (``unseen``).
    min_contacts : int, optional
    frictionless : bool
        Default threshold ``d + 1`` instead of 2.
    force_tol : float
        Contacts with ``|f_n| <= force_tol`` carry no force.

    Raises
    ------
    InsufficientDataError
        No particle at all (empty contact set and no particle data).
    ContactDataError
        A contact joins a particle to itself, or names an id missing from
        ``particles``.
    """
    c = _contacts_of(contacts, "coordination")
    if particles is None and isinstance(contacts, Frame):
        particles = contacts.particles
    d = c.dim
    kmin = int(min_contacts) if min_contacts is not None else (d + 1 if frictionless else 2)
    if kmin < 0:
        raise ValueError(f"min_contacts must be non-negative, got {min_contacts!r}")
    if not (np.isfinite(force_tol) and force_tol >= 0):
        raise ValueError(f"force_tol must be finite and non-negative, got {force_tol!r}")
    id1, id2 = c.id1, c.id2
    self_loop = id1 == id2
    if self_loop.any():
        i = int(np.flatnonzero(self_loop)[0])
        raise ContactDataError(f"contact {i} joins particle {id1[i]} to itself", field="id2", index=i)
    m = id1.size
    if particles is not None:
        pids = np.asarray(particles.ids)
        # one sort of all ids gives the compact index of every contact end
        ids, inv = np.unique(np.concatenate([pids, id1, id2]), return_inverse=True)
        known = True
        unseen = None
        if ids.size != pids.size:
            ps = np.sort(pids)
            for name, arr in (("id1", id1), ("id2", id2)):
                pos = np.searchsorted(ps, arr)
                ok = (
                    (pos < ps.size) & (ps[np.minimum(pos, max(ps.size - 1, 0))] == arr)
                    if ps.size
                    else np.zeros(arr.size, bool)
                )
                if not ok.all():
                    i = int(np.flatnonzero(~ok)[0])
                    raise ContactDataError(
                        f"contact {i}: {name} = {arr[i]} is not among the {ps.size} particles given",
                        field=name,
                        index=i,
                    )
        inv = inv[pids.size :]
    else:
        ids, inv = np.unique(np.concatenate([id1, id2]), return_inverse=True)
        known = False
        unseen = "no particle data: particles without any contact are invisible, z is over particles seen in contacts"
    P = int(ids.size)
    if P == 0:
        raise InsufficientDataError("coordination undefined: no particles (empty contact set and no particle data)")
    i1, i2 = inv[:m], inv[m:]
    bearing = np.abs(c.f_n) > force_tol
    nf = int(bearing.sum())
    alive, deg, it = remove_rattlers(i1[bearing], i2[bearing], P, kmin)
    full_deg = np.bincount(i1[bearing], minlength=P) + np.bincount(i2[bearing], minlength=P)
    b1, b2 = i1[bearing], i2[bearing]
    bb = alive[b1] & alive[b2]
    nbb = int(bb.sum())
    nalive = int(alive.sum())
    n_clusters = 0
    if nalive:
        import scipy.sparse as sp
        from scipy.sparse.csgraph import connected_components

        newidx = np.cumsum(alive) - 1
        A = sp.coo_matrix((np.ones(nbb), (newidx[b1[bb]], newidx[b2[bb]])), shape=(nalive, nalive))
        n_clusters = int(connected_components(A, directed=False)[0])
    n_isolated = int(np.sum((np.bincount(i1, minlength=P) + np.bincount(i2, minlength=P)) == 0))
    k, pk = _pk(full_deg)
    kb, pkb = _pk(deg[alive])
    ro = lambda a: _readonly_copy(a)  # noqa: E731
    return Coordination(
        n_particles=P,
        particles_known=known,
        unseen=unseen,
        n_isolated=n_isolated,
        n_contacts=len(c),
        n_force_bearing=nf,
        n_zero_force=len(c) - nf,
        z_geometric=2 * len(c) / P,
        z=2 * nf / P,
        z_nonrattler=(2 * nbb / nalive) if nalive else 0.0,
        min_contacts=kmin,
        force_tol=float(force_tol),
        iterations=it,
        rattler_ids=ro(ids[~alive]),
        backbone_ids=ro(ids[alive]),
        n_rattlers=P - nalive,
        n_backbone=nalive,
        n_backbone_contacts=nbb,
        rattler_fraction=(P - nalive) / P,
        degree_ids=ro(ids),
        degree=ro(full_deg),
        k=ro(k),
        pk=ro(pk),
        k_backbone=ro(kb),
        pk_backbone=ro(pkb),
        n_clusters=n_clusters,
    )


def _readonly_copy(a):
    a = np.array(a)
    a.setflags(write=False)
    return a
