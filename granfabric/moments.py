r"""The moment engine: second-order moment sums of contact sets and their inversion into anisotropies.

Every anisotropy, partial stress and bootstrap replicate of granfabric is a
function of a few sums over contacts of per-contact tensors.  This module
computes those sums once, in one pass, for a whole family of contact
subsets at a time, and turns sums into anisotropies; :mod:`granfabric.fabric`,
:mod:`granfabric.networks` and :mod:`granfabric.uncertainty` call it.

Sums
----
For a frame direction :math:`\boldsymbol u` per contact (``frame="normal"``:
the contact normal :math:`\boldsymbol n`; ``frame="branch"``: the unit
branch vector :math:`\boldsymbol l/|\boldsymbol l|`, the frame in which
anisotropies of non-circular particles are also reported), with
:math:`f_u = \boldsymbol f\cdot\boldsymbol u` and :math:`\ell = |\boldsymbol l|`,
:func:`moment_sums` returns, for each group :math:`g` of contacts,

.. math::
    W = \sum w,\quad \sum w f_u,\quad \sum w\,\ell,\quad
    \sum w\, \boldsymbol l\otimes\boldsymbol f,\quad
    \sum w f_u\, \boldsymbol l\otimes\boldsymbol u,\quad
    \sum w\, \boldsymbol u\otimes\boldsymbol u,\quad
    \sum w f_u\, \boldsymbol u\otimes\boldsymbol u,\quad
    \sum w\,\ell\, \boldsymbol u\otimes\boldsymbol u,\quad
    \sum w\, \mathrm{sym}(\boldsymbol u\otimes\boldsymbol f)

where the groups are given by an integer label per contact (the
:math:`\xi` intervals of :mod:`granfabric.networks`, contact types, ...)
and the weights :math:`w` are 1, or rows of a multiplicity matrix (the
replicates of a bootstrap).  Without force vectors (normal forces only),
:math:`\boldsymbol f = f_n \boldsymbol n` and the last sum is absent.
With numba the pass is one compiled loop (:mod:`granfabric._kernels`) for
large sets; below ``_kernels.COMPILE_MIN`` contacts numpy walks the contacts
in chunks.  The layout of the summed columns is :class:`Layout`.

Inversion
---------
:func:`anisotropies_from_sums` turns the sums of every group into the
fabric, normal-force, tangential-force and branch-length anisotropies,
from the moment tensors :math:`F = \langle u\otimes u\rangle`,
:math:`\chi_n = \sum f_u\, u\otimes u/\sum f_u`,
:math:`\chi_t = \sum(\mathrm{sym}(u\otimes f) - f_u\, u\otimes u)/\sum f_u`,
:math:`\chi_\ell = \sum \ell\, u\otimes u/\sum\ell`, inverted exactly for the
harmonic forms of seed eq. Pff (2D) and the axisymmetric 3D forms, or to
first order (``method="linear"``); the formulas are in
:func:`granfabric.fabric.anisotropies`.  In 3D the first-order deviatoric
anisotropy tensors (any symmetry) come with them.
"""

from __future__ import annotations

import dataclasses
from functools import cache, cached_property
from typing import TYPE_CHECKING, Any

import numpy as np

from . import _kernels
from .errors import ContactDataError, OptionError, check_choice

if TYPE_CHECKING:
    from .contacts import ContactSet

__all__ = [
    "FRAMES",
    "METHODS",
    "AnisotropyArrays",
    "ContactMoments",
    "Layout",
    "MomentSums",
    "anisotropies_from_sums",
    "contact_moments",
    "features",
    "moment_sums",
]

#: Frames in which the moments are taken: contact normals, or unit branch vectors.
FRAMES = ("normal", "branch")
#: Inversions of the moment tensors into anisotropies.
METHODS = ("exact", "linear")


# --------------------------------------------------------------------------
# layout of the summed columns
# --------------------------------------------------------------------------
def _sym_pairs(d: int) -> list[tuple[int, int]]:
    return [(i, j) for i in range(d) for j in range(d) if i <= j]


@dataclasses.dataclass(frozen=True)
class Layout:
    """Column layout of the summed moments for one dimension and force data.

    Attributes
    ----------
    dim : int
    has_force : bool
        Whether force vectors are known (else only normal forces).
    names : tuple of str
        Column names in order (``count, sum_fn, sum_ell, lf00, ..., uf..``).
    """

    dim: int
    has_force: bool
    names: tuple[str, ...]

    @property
    def ncol(self) -> int:
        """Number of columns."""
        return len(self.names)

    def slice(self, block: str) -> slice:
        """Columns of one block: ``count, sum_fn, sum_ell`` (one column) or ``lf, lfu, uu, fuu, euu, uf``."""
        idx = [k for k, nm in enumerate(self.names) if nm == block or (nm.rstrip("0123456789") == block)]
        if not idx:
            blocks = sorted({nm.rstrip("0123456789") for nm in self.names})
            raise OptionError(f"block must be one of {', '.join(blocks)}; got {block!r}", option="block", value=block)
        return slice(idx[0], idx[-1] + 1)


@cache
def layout(d: int, has_force: bool) -> Layout:
    """The :class:`Layout` of dimension ``d`` (cached)."""
    return Layout(d, has_force, tuple(name for name, _ in _kernels.column_terms(d, has_force)))


def _unpack_sym(flat: np.ndarray, d: int) -> np.ndarray:
    """(..., d(d+1)/2) upper-triangle components -> (..., d, d) symmetric tensors."""
    out = np.zeros((*flat.shape[:-1], d, d))
    for k, (i, j) in enumerate(_sym_pairs(d)):
        out[..., i, j] = flat[..., k]
        out[..., j, i] = flat[..., k]
    return out


# --------------------------------------------------------------------------
# the sums
# --------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class MomentSums:
    """Moment sums over a family of K contact groups (see :func:`moment_sums`).

    Tensor attributes have shape (K, d, d), scalars (K,); ``u`` is the frame
    direction (the normal, or the unit branch vector).

    Attributes
    ----------
    dim : int
    frame : {"normal", "branch"}
    has_force : bool
        Force vectors known; without them ``f = f_n n`` and :attr:`uf` is None.
    data : ndarray, shape (K, ncol)
        The summed columns, in the order of :attr:`layout`.
    """

    dim: int
    frame: str
    has_force: bool
    data: np.ndarray

    @property
    def layout(self) -> Layout:
        """The column layout of :attr:`data`."""
        return layout(self.dim, self.has_force)

    def __len__(self) -> int:
        return self.data.shape[0]

    def _scalar(self, name: str) -> np.ndarray:
        return self.data[:, self.layout.names.index(name)]

    def _full(self, block: str) -> np.ndarray:
        d = self.dim
        return self.data[:, self.layout.slice(block)].reshape(len(self), d, d)

    def _sym(self, block: str) -> np.ndarray:
        return _unpack_sym(self.data[:, self.layout.slice(block)], self.dim)

    @property
    def count(self) -> np.ndarray:
        """``sum w``: contacts in each group (or the sum of their weights), (K,)."""
        return self._scalar("count")

    @property
    def sum_fn(self) -> np.ndarray:
        """``sum w f_u``, (K,)."""
        return self._scalar("sum_fn")

    @property
    def sum_ell(self) -> np.ndarray:
        """``sum w |l|``, (K,)."""
        return self._scalar("sum_ell")

    @cached_property
    def lf(self) -> np.ndarray:
        """``sum w l (x) f`` (the Love-Weber stress times V), (K, d, d)."""
        return self._full("lf")

    @cached_property
    def lfu(self) -> np.ndarray:
        """``sum w f_u l (x) u`` (the normal part of the stress in the normal frame), (K, d, d)."""
        return self._full("lfu")

    @cached_property
    def uu(self) -> np.ndarray:
        """``sum w u (x) u``, (K, d, d)."""
        return self._sym("uu")

    @cached_property
    def fuu(self) -> np.ndarray:
        """``sum w f_u u (x) u``, (K, d, d)."""
        return self._sym("fuu")

    @cached_property
    def euu(self) -> np.ndarray:
        """``sum w |l| u (x) u``, (K, d, d)."""
        return self._sym("euu")

    @cached_property
    def uf(self) -> np.ndarray | None:
        """``sum w sym(u (x) f)``, (K, d, d); None without force vectors."""
        return self._sym("uf") if self.has_force else None

    def _new(self, data: np.ndarray) -> MomentSums:
        return MomentSums(self.dim, self.frame, self.has_force, data)

    def total(self) -> MomentSums:
        """The sums over all groups together (K = 1)."""
        return self._new(self.data.sum(axis=0, keepdims=True))

    def cumulative(self) -> MomentSums:
        """Cumulative sums along the groups: group k holds groups 0..k."""
        return self._new(np.cumsum(self.data, axis=0))

    def __getitem__(self, index) -> MomentSums:
        """Groups selected by an index, a slice or a mask (always K' groups, never squeezed)."""
        data = self.data[index]
        return self._new(data.reshape(-1, self.data.shape[1]))

    def __sub__(self, other: MomentSums) -> MomentSums:
        return self._new(self.data - other.data)

    def __add__(self, other: MomentSums) -> MomentSums:
        return self._new(self.data + other.data)


def _check_frame(frame: str) -> None:
    check_choice("frame", frame, FRAMES)


def _direction_and_force(branch, normal, force, normal_force, frame):
    """Per-contact frame direction u, force vector f, f.n, f.u and |l| of one chunk (numpy path)."""
    if force is not None:
        f = force
        fn = np.einsum("ij,ij->i", f, normal)
    else:
        fn = normal_force
        f = normal * fn[:, None]
    ell = np.sqrt(np.einsum("ij,ij->i", branch, branch))
    if frame == "normal":
        return normal, f, fn, fn, ell
    u = branch / ell[:, None]
    return u, f, fn, np.einsum("ij,ij->i", f, u), ell


def _chunk_columns(branch, normal, force, normal_force, frame, has_force) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(ncol, m) per-contact columns of one chunk, and its f.n and |l| (m,)."""
    d = branch.shape[1]
    u, f, fn, fu, ell = _direction_and_force(branch, normal, force, normal_force, frame)
    m_ = u * fu[:, None]
    q = u * ell[:, None]
    m = branch.shape[0]
    X = np.empty((layout(d, has_force).ncol, m))
    X[0] = 1.0
    X[1] = fu
    X[2] = ell
    k = 3
    for a, b in ((branch, f), (branch, m_)):
        for i in range(d):
            for j in range(d):
                np.multiply(a[:, i], b[:, j], out=X[k])
                k += 1
    pairs = _sym_pairs(d)
    for a in (u, m_, q):
        for i, j in pairs:
            np.multiply(a[:, i], u[:, j], out=X[k])
            k += 1
    if has_force:
        for i, j in pairs:
            np.multiply(u[:, i], f[:, j], out=X[k])
            if i != j:
                X[k] += u[:, j] * f[:, i]
                X[k] *= 0.5
            k += 1
    return X, fn, ell


def _chunk_total(branch, normal, force, normal_force, frame, has_force) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(ncol,) column sums of one chunk by matrix products (the ungrouped numpy path), and its f.n and |l|."""
    d = branch.shape[1]
    u, f, fn, fu, ell = _direction_and_force(branch, normal, force, normal_force, frame)
    m_ = u * fu[:, None]
    q = u * ell[:, None]
    iu = tuple(np.array(ix) for ix in zip(*_sym_pairs(d), strict=True))
    parts = [
        np.array([float(branch.shape[0]), fu.sum(), ell.sum()]),
        (branch.T @ f).ravel(),
        (branch.T @ m_).ravel(),
        (u.T @ u)[iu],
        (m_.T @ u)[iu],
        (q.T @ u)[iu],
    ]
    if has_force:
        uf = u.T @ f
        parts.append((0.5 * (uf + uf.T))[iu])
    return np.concatenate(parts), fn, ell


def _arrays(contacts: ContactSet):
    has_force = contacts.force is not None
    fn = contacts.normal_force
    if fn is None and not has_force:  # a geometric set: the force sums are zeros, its users check forces_known
        fn = np.zeros(len(contacts))
    return contacts.branch, contacts.normal, contacts.force, fn, has_force


def features(contacts: ContactSet, *, frame: str = "normal") -> np.ndarray:
    """Per-contact moment columns, shape (N, ncol), in the order of :class:`Layout`.

    Any weighted sum of the moments is a product with this matrix: for a
    (B, N) multiplicity matrix ``W``, ``MomentSums(d, frame, has_force, W @
    features(c))`` holds B bootstrap replicates.  Memory ``8 N ncol`` bytes
    (ncol = 17 in 2D, 39 in 3D with force vectors).
    """
    _check_frame(frame)
    b, n, f, fnrm, has_force = _arrays(contacts)
    X = np.empty((len(contacts), layout(contacts.dim, has_force).ncol))
    for s in range(0, len(contacts), _kernels.CHUNK):
        sl = slice(s, s + _kernels.CHUNK)
        cols, _, _ = _chunk_columns(
            b[sl], n[sl], None if f is None else f[sl], None if fnrm is None else fnrm[sl], frame, has_force
        )
        X[sl] = cols.T
    return X


def _sums(branch, normal, force, normal_force, frame, groups, n_groups, fn_out, ell_out) -> np.ndarray:
    """(K, ncol) sums; fills ``fn_out``/``ell_out`` (normal force and branch length per contact) when they are given."""
    n, d = branch.shape
    has_force = force is not None
    K = 1 if groups is None else n_groups
    out = np.zeros((K, layout(d, has_force).ncol))
    store = fn_out is not None
    if _kernels.USE_NUMBA and n >= _kernels.COMPILE_MIN:
        kern = _kernels.compiled_kernel(d, has_force, frame, groups is not None, store)
        args = (
            branch,
            normal,
            force if has_force else np.zeros((0, d)),
            normal_force if not has_force else np.zeros(0),
            fn_out if store else np.zeros(0),
            ell_out if store else np.zeros(0),
        )
        if groups is None:
            kern(*args, out[0])
        else:
            kern(*args, groups, out)
        return out
    for s in range(0, n, _kernels.CHUNK):
        sl = slice(s, s + _kernels.CHUNK)
        args = (
            branch[sl], normal[sl], None if force is None else force[sl],
            None if normal_force is None else normal_force[sl], frame, has_force,
        )  # fmt: skip
        if groups is None:
            row, fn, ell = _chunk_total(*args)
            out[0] += row
        else:
            X, fn, ell = _chunk_columns(*args)
            g = groups[sl]
            for k in range(X.shape[0]):
                out[:, k] += np.bincount(g, weights=X[k], minlength=K)
        if store:
            fn_out[sl] = fn
            ell_out[sl] = ell
    return out


def _check_groups(groups, n_groups, n: int) -> tuple[np.ndarray, int]:
    g = np.asarray(groups)
    if g.shape != (n,):
        raise ContactDataError(f"groups: expected shape ({n},), got {g.shape}", field="groups")
    if g.size and not np.issubdtype(g.dtype, np.integer):
        raise ContactDataError(f"groups: expected integer labels, got dtype {g.dtype}", field="groups")
    g = np.ascontiguousarray(g, dtype=np.int64)
    if n_groups is None:
        n_groups = int(g.max()) + 1 if g.size else 1
    n_groups = int(n_groups)
    if n_groups < 1:
        raise OptionError(f"n_groups must be at least 1, got {n_groups}", option="n_groups", value=n_groups)
    if g.size:
        lo, hi = int(g.min()), int(g.max())
        if lo < 0 or hi >= n_groups:
            bad = int(np.flatnonzero((g < 0) | (g >= n_groups))[0])
            raise ContactDataError(
                f"groups: label {int(g[bad])} of contact {bad} is outside [0, {n_groups})", field="groups", index=bad
            )
    return g, n_groups


def moment_sums(
    contacts: ContactSet,
    *,
    groups=None,
    n_groups: int | None = None,
    weights=None,
    frame: str = "normal",
) -> MomentSums:
    """Sum the moments of a contact set over groups of contacts in one pass.

    Parameters
    ----------
    contacts : ContactSet
    groups : array_like of int, shape (N,), optional
        Group label of every contact, in ``[0, n_groups)``.  Default: one
        group holding every contact.
    n_groups : int, optional
        Number of groups K (default ``max(groups) + 1``); empty groups get zero sums.
    weights : array_like, shape (B, N), optional
        Multiplicities (e.g. bootstrap draws): group b sums ``weights[b, c]``
        times the moments of contact c.  Not together with ``groups``.
    frame : {"normal", "branch"}
        Direction ``u`` of the moments: the contact normal, or the unit
        branch vector (they coincide for disks and spheres).

    Returns
    -------
    MomentSums
        K groups (B with ``weights``, 1 by default).

    Raises
    ------
    OptionError
        An unknown frame, ``groups`` and ``weights`` together, ``n_groups`` < 1.
    ContactDataError
        Labels or weights of the wrong shape, labels out of range.
    """
    _check_frame(frame)
    b, n, f, fnrm, has_force = _arrays(contacts)
    N = len(contacts)
    if weights is not None:
        if groups is not None:
            raise OptionError("give groups or weights, not both", option="weights")
        W = np.asarray(weights, dtype=float)
        if W.ndim != 2 or W.shape[1] != N:
            raise ContactDataError(f"weights: expected shape (B, {N}), got {W.shape}", field="weights")
        out = np.zeros((W.shape[0], layout(contacts.dim, has_force).ncol))
        for s in range(0, N, _kernels.CHUNK):
            sl = slice(s, s + _kernels.CHUNK)
            X, _, _ = _chunk_columns(
                b[sl], n[sl], None if f is None else f[sl], None if fnrm is None else fnrm[sl], frame, has_force
            )
            out += W[:, sl] @ X.T
        return MomentSums(contacts.dim, frame, has_force, out)
    g = None
    if groups is not None:
        g, n_groups = _check_groups(groups, n_groups, N)
    data = _sums(b, n, f, fnrm, frame, g, n_groups, None, None)
    return MomentSums(contacts.dim, frame, has_force, data)


# --------------------------------------------------------------------------
# the single-group view cached on a contact set
# --------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class ContactMoments:
    """Sums over all contacts of a set in the normal frame (:attr:`ContactSet.moments`).

    ``lf = sum l (x) f``, ``l_fn_n = sum f_n l (x) n``, ``nn = sum n (x) n``,
    ``fn_nn = sum f_n n (x) n``, ``nf = sum sym(n (x) f)``,
    ``ell_nn = sum |l| n (x) n``, ``sum_fn``, ``sum_ell``; ``lf`` and ``nf``
    are None without force vectors.  ``sums`` is the same as a one-group
    :class:`MomentSums`, for :func:`anisotropies_from_sums`.
    """

    n: int
    sum_fn: float
    sum_ell: float
    lf: np.ndarray | None
    l_fn_n: np.ndarray
    nn: np.ndarray
    fn_nn: np.ndarray
    nf: np.ndarray | None
    ell_nn: np.ndarray
    sums: MomentSums = dataclasses.field(repr=False)


def contact_moments(contacts: ContactSet, fn_out: np.ndarray, ell_out: np.ndarray) -> ContactMoments:
    """The :class:`ContactMoments` of a contact set in one pass, filling ``fn_out`` with the normal forces and ``ell_out`` with the branch lengths."""
    b, n, f, fnrm, has_force = _arrays(contacts)
    data = _sums(b, n, f, fnrm, "normal", None, None, fn_out, ell_out)
    s = MomentSums(contacts.dim, "normal", has_force, data)
    return ContactMoments(
        n=len(contacts),
        sum_fn=float(s.sum_fn[0]),
        sum_ell=float(s.sum_ell[0]),
        lf=s.lf[0] if has_force else None,
        l_fn_n=s.lfu[0],
        nn=s.uu[0],
        fn_nn=s.fuu[0],
        nf=None if s.uf is None else s.uf[0],
        ell_nn=s.euu[0],
        sums=s,
    )


# --------------------------------------------------------------------------
# inversion
# --------------------------------------------------------------------------
def devvec2(x: np.ndarray) -> np.ndarray:
    """``(x_xx - x_yy, x_xy + x_yx)`` of (..., 2, 2) tensors: the 2D harmonic part of a symmetric tensor."""
    return np.stack([x[..., 0, 0] - x[..., 1, 1], x[..., 0, 1] + x[..., 1, 0]], axis=-1)


def invert_2d(A: np.ndarray, D: np.ndarray, exact: bool) -> np.ndarray:
    """Harmonic 2-vector X from ``D = 2 devvec(chi)``, chi built from P(A) and the weight form X; (..., 2).

    Exact for the harmonic forms of seed eq. Pff:
    ``X = (D - A) + D/2 A.(D - A) / (1 - A.D/2)``; first order ``D - A``.
    """
    if not exact:
        return D - A

    def dot(x, y):
        return np.sum(x * y, axis=-1, keepdims=True)

    return (D - A) + 0.5 * D * dot(A, D - A) / (1.0 - 0.5 * dot(A, D))


def tangential_2d(A: np.ndarray, An: np.ndarray, Dt: np.ndarray, exact: bool) -> np.ndarray:
    """A_t from ``D_t = 2 devvec(chi_t)``: exact ``D_t (2 + A.A_n)/2``, first order ``D_t``; (..., 2)."""
    if not exact:
        return Dt
    return 0.5 * Dt * (2 + np.sum(A * An, axis=-1, keepdims=True))


def invert_3d_axi(a, dmm, exact: bool):
    """a_n (or a_l) from ``m . dev(chi) . m = dmm``, exact for the axisymmetric 3D forms (elementwise)."""
    if not exact:
        return 15.0 / 4.0 * dmm - a
    return (dmm - 4 * a / 15) / (4 / 15 + 16 * a / 105 - 4 * a * dmm / 5)


def tangential_3d(a, an, tmm, exact: bool):
    """a_t from ``m . chi_t . m = tmm``, exact for the axisymmetric 3D forms (elementwise)."""
    if not exact:
        return 15.0 / 4.0 * tmm
    return tmm * (1 + 0.8 * a * an) / (4 / 15 + 8 * a / 105)


def _dev3(x: np.ndarray) -> np.ndarray:
    return x - np.trace(x, axis1=-2, axis2=-1)[..., None, None] / 3 * np.eye(3)


def _sym(x: np.ndarray) -> np.ndarray:
    return 0.5 * (x + np.swapaxes(x, -1, -2))


def _proj(m: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``m_k . x_k . m_k`` for (K, 3) directions and (K, 3, 3) tensors."""
    return np.einsum("ki,kij,kj->k", m, x, m)


def _major_dir(X: np.ndarray, absolute: bool = False) -> np.ndarray:
    """Unit eigenvector of the largest (or largest-|.|) eigenvalue of dev(X), (K, 3, 3) -> (K, 3)."""
    w, v = np.linalg.eigh(_sym(_dev3(X)))
    k = np.argmax(np.abs(w), axis=-1) if absolute else np.full(w.shape[0], 2)
    return np.take_along_axis(v, k[:, None, None], axis=2)[..., 0]


@dataclasses.dataclass(frozen=True)
class AnisotropyArrays:
    """Anisotropies of K contact groups (see :func:`anisotropies_from_sums`); arrays of shape (K,).

    Attributes
    ----------
    dim, method, frame
        Dimension, inversion (``"exact"``/``"linear"``) and moment frame.
    direction : ndarray (K, d)
        Reference direction of each group (unit).
    a, a_n, a_t, a_l : ndarray
        Components along the reference direction (2D: ``|A| cos 2(theta_ref
        - theta_b)``; 3D: the axisymmetric scalars along it), signed.
        ``a_t`` is None without force vectors.
    a_abs, a_n_abs, a_t_abs, a_l_abs : ndarray
        Magnitudes: 2D ``|A|``; 3D the absolute axisymmetric value along the
        eigenvector of largest ``|eigenvalue|`` of each deviator (the symmetry
        axis of the nearest axisymmetric form).
    dir_b, dir_n, dir_t, dir_l : ndarray (K, d)
        Privileged directions: 2D from the angles; 3D the eigenvector of the
        largest eigenvalue of ``dev F``, ``dev(chi_n - F)``, ``chi_t``,
        ``dev(chi_l - F)``.
    theta_ref, theta_b, theta_n, theta_t, theta_l : ndarray or None
        2D angles in ``[0, pi)``; None in 3D.
    vec_a, vec_a_n, vec_a_t, vec_a_l : ndarray
        2D: the harmonic 2-vectors ``a (cos 2 theta, sin 2 theta)`` (K, 2);
        3D: the first-order anisotropy tensors ``15/2 dev F``,
        ``15/2 dev chi_n - A``, ``15/2 chi_t``, ``15/2 dev chi_l - A`` (K, 3, 3).
    fabric : ndarray (K, d, d)
        ``F = <u (x) u>``.
    mean_normal_force, mean_branch_length : ndarray
        ``sum f_u / sum w`` and ``sum |l| / sum w``.
    defined : ndarray of bool
        False where a group is empty, carries no positive total normal force,
        or an inversion is not finite (a, a_n, a_t); values there are NaN.
    """

    dim: int
    method: str
    frame: str
    direction: np.ndarray
    a: np.ndarray
    a_n: np.ndarray
    a_t: np.ndarray | None
    a_l: np.ndarray
    a_abs: np.ndarray
    a_n_abs: np.ndarray
    a_t_abs: np.ndarray | None
    a_l_abs: np.ndarray
    dir_b: np.ndarray
    dir_n: np.ndarray
    dir_t: np.ndarray | None
    dir_l: np.ndarray
    theta_ref: np.ndarray | None
    theta_b: np.ndarray | None
    theta_n: np.ndarray | None
    theta_t: np.ndarray | None
    theta_l: np.ndarray | None
    vec_a: np.ndarray
    vec_a_n: np.ndarray
    vec_a_t: np.ndarray | None
    vec_a_l: np.ndarray
    fabric: np.ndarray
    mean_normal_force: np.ndarray
    mean_branch_length: np.ndarray
    defined: np.ndarray


def principal_directions(sums: MomentSums) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues (descending, (K, d)) and eigenvectors ((K, d, d), columns) of ``sym(sum l (x) f)``.

    The major principal stress direction of group k is ``vectors[k, :, 0]``.
    """
    w, v = np.linalg.eigh(_sym(sums.lf))
    return w[:, ::-1], v[:, :, ::-1]


def _directions(sums: MomentSums, direction) -> np.ndarray:
    K, d = len(sums), sums.dim
    if direction is None:
        return np.ascontiguousarray(principal_directions(sums)[1][:, :, 0])
    m = np.asarray(direction, dtype=float)
    if m.shape == (d,):
        m = np.broadcast_to(m, (K, d))
    if m.shape != (K, d):
        raise OptionError(f"direction must have shape ({d},) or ({K}, {d}), got {m.shape}", option="direction")
    return m


def _mag_theta(V: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return np.hypot(V[..., 0], V[..., 1]), np.mod(0.5 * np.arctan2(V[..., 1], V[..., 0]), np.pi)


def anisotropies_from_sums(sums: MomentSums, direction=None, *, method: str = "exact") -> AnisotropyArrays:
    r"""Fabric, normal-force, tangential-force and branch anisotropies of every group of a :class:`MomentSums`.

    Parameters
    ----------
    sums : MomentSums
    direction : array_like, shape (d,) or (K, d), optional
        Reference direction(s) (unit vectors) along which the signed values
        are taken, e.g. the major principal direction of the *total* stress
        for subnetworks.  Default: each group's own major principal
        direction of ``sym(sum l (x) f)``.
    method : {"exact", "linear"}
        Exact inversion of the harmonic (2D) / axisymmetric (3D) forms, or
        first order (see :func:`granfabric.fabric.anisotropies` for the formulas).

    Returns
    -------
    AnisotropyArrays
        NaN (and ``defined`` False) where a group cannot support the values.

    Raises
    ------
    OptionError
        Unknown method, or a direction of the wrong shape.
    """
    check_choice("method", method, METHODS)
    exact = method == "exact"
    d, K = sums.dim, len(sums)
    m = _directions(sums, direction)
    cnt, sfn, sel = sums.count, sums.sum_fn, sums.sum_ell
    ok = (cnt > 0) & (sfn > 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        F = sums.uu / cnt[:, None, None]
        chin = sums.fuu / sfn[:, None, None]
        chil = sums.euu / sel[:, None, None]
        chit = None if sums.uf is None else (sums.uf - sums.fuu) / sfn[:, None, None]
        if d == 2:
            A = 2 * devvec2(F)
            An = invert_2d(A, 2 * devvec2(chin), exact)
            Al = invert_2d(A, 2 * devvec2(chil), exact)
            At = None if chit is None else tangential_2d(A, An, 2 * devvec2(chit), exact)
            th_ref = np.mod(np.arctan2(m[:, 1], m[:, 0]), np.pi)
            e_ref = np.stack([np.cos(2 * th_ref), np.sin(2 * th_ref)], axis=-1)

            def signed(V):
                return None if V is None else np.sum(V * e_ref, axis=-1)

            (aa, tb), (ana, tn), (ala, tl) = _mag_theta(A), _mag_theta(An), _mag_theta(Al)
            ata, tt = (None, None) if At is None else _mag_theta(At)

            def unit(t):
                return None if t is None else np.stack([np.cos(t), np.sin(t)], axis=-1)

            vals = {"a": signed(A), "a_n": signed(An), "a_t": signed(At), "a_l": signed(Al)}
            abs_ = {"a_abs": aa, "a_n_abs": ana, "a_t_abs": ata, "a_l_abs": ala}
            dirs = {"dir_b": unit(tb), "dir_n": unit(tn), "dir_t": unit(tt), "dir_l": unit(tl)}
            angles = {"theta_ref": th_ref, "theta_b": tb, "theta_n": tn, "theta_t": tt, "theta_l": tl}
            vecs = {"vec_a": A, "vec_a_n": An, "vec_a_t": At, "vec_a_l": Al}
        else:

            def axi(mm):
                """Axisymmetric (a, a_n, a_t, a_l) along per-group directions mm (K, 3)."""
                a = 15 / 4 * _proj(mm, _dev3(F))
                an = invert_3d_axi(a, _proj(mm, _dev3(chin)), exact)
                al = invert_3d_axi(a, _proj(mm, _dev3(chil)), exact)
                at = None if chit is None else tangential_3d(a, an, _proj(mm, chit), exact)
                return a, an, at, al

            a, an, at, al = axi(m)
            finite_F = np.where(np.isfinite(F), F, 0.0)
            dn = np.where(np.isfinite(chin), chin, 0.0) - finite_F
            dl = np.where(np.isfinite(chil), chil, 0.0) - finite_F
            dt = None if chit is None else np.where(np.isfinite(chit), chit, 0.0)
            vals = {"a": a, "a_n": an, "a_t": at, "a_l": al}
            abs_ = {
                "a_abs": np.abs(axi(_major_dir(finite_F, absolute=True))[0]),
                "a_n_abs": np.abs(axi(_major_dir(dn, absolute=True))[1]),
                "a_t_abs": None if dt is None else np.abs(axi(_major_dir(dt, absolute=True))[2]),
                "a_l_abs": np.abs(axi(_major_dir(dl, absolute=True))[3]),
            }
            dirs = {
                "dir_b": _major_dir(finite_F),
                "dir_n": _major_dir(dn),
                "dir_t": None if dt is None else _major_dir(dt),
                "dir_l": _major_dir(dl),
            }
            angles = {"theta_ref": None, "theta_b": None, "theta_n": None, "theta_t": None, "theta_l": None}
            tA = 7.5 * _dev3(F)
            vecs = {
                "vec_a": tA,
                "vec_a_n": 7.5 * _dev3(chin) - tA,
                "vec_a_t": None if chit is None else 7.5 * chit,
                "vec_a_l": 7.5 * _dev3(chil) - tA,
            }
        fmean = sfn / cnt
        lmean = sel / cnt
    defined = ok.copy()
    for key in ("a", "a_n", "a_t"):
        for v in (vals[key], abs_[key + "_abs"]):
            if v is not None:
                defined &= np.isfinite(v)

    def nan_where_undefined(v):
        if v is None:
            return None
        mask = defined.reshape((K,) + (1,) * (v.ndim - 1))
        return np.where(mask, v, np.nan)

    fields: dict[str, Any] = {k: nan_where_undefined(v) for k, v in {**vals, **abs_, **dirs, **vecs, **angles}.items()}
    return AnisotropyArrays(
        dim=d,
        method=method,
        frame=sums.frame,
        direction=m,
        fabric=F,
        mean_normal_force=fmean,
        mean_branch_length=lmean,
        defined=defined,
        **fields,
    )
