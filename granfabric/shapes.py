r"""Non-circular particles: contact types, double contacts and the two frames of the anisotropies.

Contact types
-------------
A contact set may carry a type code per contact point
(:attr:`ContactSet.contact_type <granfabric.contacts.ContactSet>`) and a
group id saying which points make one contact
(:attr:`ContactSet.contact_group <granfabric.contacts.ContactSet>`).  The
standard codes (:data:`granfabric.contacts.CONTACT_TYPES`) count the points of
one contact, the classification of Azéma et al. for polygons and polyhedra:

====  ========  ==========================================  ==========================
code  name      2D (polygons)                               3D (polyhedra)
====  ========  ==========================================  ==========================
0     simple    vertex-edge (one point); disk contacts       vertex-face, edge-edge crossing
1     double    edge-edge, side to side (two points)         edge-face (two points)
2     triple    --                                           face-face (three or more points)
====  ========  ==========================================  ==========================

Integer codes rather than strings: they are the group labels of the moment
engine (:func:`granfabric.moments.moment_sums` ``groups=``) as they stand,
cost one ``int64`` per point, and a reader maps a simulator's own type
names to them once at the boundary.

Double contacts: points or contacts
-----------------------------------
An edge-edge contact is two points with one normal.  Two counts are offered
and every function here says which one it uses:

* **points** (``count="points"``, the rows as they are): each point is a
  contact.  :func:`granfabric.networks.coordination` and the fabric count
  rows, so a double contact adds 2 to the contact count of each of its
  particles and has weight 2 in the fabric tensor.
* **contacts** (``count="contacts"``, :func:`merge_groups`): the points of
  a group become one contact carrying their summed force at their centre of
  pressure, as Azéma et al. do; z then counts each double contact once and
  the fabric gives it weight 1.

The stress is the same either way (the points of one contact share the
branch vector, so :math:`\sum \boldsymbol l\otimes\boldsymbol f` is
unchanged), and so are the particles' force and torque balances.
The other analyses take the rows as they are: merge first to have
:func:`granfabric.networks.xi_curve`, the force PDFs or the bootstrap of
:mod:`granfabric.uncertainty` (which resamples rows) work on contacts.

Per-type statistics
-------------------
:func:`by_type` gives, for every type, the number of contacts, the shares of
the weak and strong networks (:math:`f_n` below or above
:math:`\langle f_n\rangle`, as in :mod:`granfabric.networks`), the shares of
``p`` and ``q`` (partial stresses, seed eq. sigw's additive decomposition),
and the anisotropies of the type's contacts signed along the total stress's
major principal direction, in the normal or the branch frame.

The two frames
--------------
For disks and spheres the normal :math:`\boldsymbol n` is the branch
direction; for polygons and polyhedra it is not, and the anisotropies
depend on the frame in which they are taken (:func:`both_frames`):

* **normal frame**: directions are the contact normals, ``f_n = f . n``,
  ``f_t`` across ``n``; ``a`` (written :math:`a_c`) is the fabric of the
  normals, ``a_l`` the anisotropy of the branch lengths :math:`|\boldsymbol l|`
  over the normal directions.  :math:`q/p \simeq \tfrac12(a_c + a_\ell + a_n + a_t)`
  (Azéma et al.), which neglects the part of the branch vectors across the
  normals.
* **branch frame** (seed eq. Pff as printed: radial and orthoradial forces):
  directions are the unit branch vectors :math:`\boldsymbol u = \boldsymbol l/|\boldsymbol l|`,
  ``f_n = f . u`` along and ``f_t`` across the branch; ``a`` (:math:`a_b`) is
  the fabric of the branch directions and ``a_n, a_t`` are the issue's
  :math:`a_{\ell n}, a_{\ell t}`; with :math:`\boldsymbol l = |\boldsymbol l|\boldsymbol u`
  the stress integral is exact here, and
  :math:`q/p \simeq \tfrac12(a_b + a_\ell + a_{\ell n} + a_{\ell t})`
  (:math:`a_\ell = 0` for uncorrelated lengths, the seed's assumption).

Both first-order sums, and the exact coaxial forms with their cross terms
(:func:`granfabric.laws.qp_exact_coaxial_length_2d`, derived in
:func:`granfabric.symbolic.stress_fabric_length_relation`), are reported
beside the measured q/p.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

import numpy as np

from .contacts import CONTACT_TYPES, ContactSet
from .errors import InsufficientDataError, MissingFieldError, check_choice
from .fabric import Anisotropies, anisotropies
from .laws import qp_exact_coaxial_length_2d, qp_exact_coaxial_length_3d
from .moments import FRAMES, METHODS, anisotropies_from_sums, moment_sums, principal_directions
from .networks.threshold import MEAN_OVER, contacts_of, mean_normal_force

__all__ = [
    "COUNTS",
    "SHAPE_STATISTICS",
    "BothFrames",
    "FrameLaw",
    "TypeStatistics",
    "both_frames",
    "by_type",
    "merge_groups",
    "shape_statistics",
]

#: How the points of one contact are counted: as they are, or merged into one contact per group.
COUNTS = ("points", "contacts")


def _require_groups(c: ContactSet, what: str) -> np.ndarray:
    if c.contact_group is None:
        raise MissingFieldError(
            "contact_group", what, "give the contact set contact_group= (the points of one contact share a group id)"
        )
    return c.contact_group


def merge_groups(contacts) -> ContactSet:
    r"""Merge the points of each contact group into one contact at the centre of pressure.

    For a group :math:`G` of points :math:`i` (the two ends of an edge-edge
    overlap), listed with particle 1 and 2 as the group's first point lists
    them (points listed the other way round are turned, ``l, n, f -> -l,
    -n, -f``):

    .. math::
        \boldsymbol f_G = \sum_i \boldsymbol f_i, \qquad
        \boldsymbol n_G = \frac{\sum_i \boldsymbol n_i}{|\sum_i \boldsymbol n_i|}, \qquad
        \boldsymbol l_G = \frac{1}{|G|}\sum_i \boldsymbol l_i, \qquad
        \boldsymbol c_G = \frac{\sum_i f_{n,i}\, \boldsymbol c_i}{\sum_i f_{n,i}}

    (the points of one contact share their normal and their branch vector,
    so these are that normal and that branch).  ``c_G`` is the centre of
    pressure: for points on one edge with a common normal, the summed force
    placed there exerts the same torque on each particle as the points do
    (tangential forces along the edge have the same moment wherever they
    act on it).  Where :math:`\sum_i f_{n,i} = 0` (no force, or a pure
    couple) the centre of pressure does not exist and ``c_G`` is the mean of
    the points.

    Parameters
    ----------
    contacts : ContactSet or Frame
        With ``contact_group``.  A point alone in its group is kept as it is.

    Returns
    -------
    ContactSet
        One contact per group, in the order of each group's first point;
        ``contact_type`` and ``contact_group`` carried (one group id per
        contact); the same volume.  Its Love-Weber stress equals the input's
        (to round-off); its coordination number counts each double contact
        once.

    Raises
    ------
    MissingFieldError
        Without ``contact_group``.
    """
    c = contacts_of(contacts, "merge_groups")
    group = _require_groups(c, "merge_groups")
    n, d = len(c), c.dim
    if n == 0:
        return c
    _, first, inv = np.unique(group, return_index=True, return_inverse=True)
    order = np.argsort(first, kind="stable")  # merged contacts in the order of their groups' first points
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    lab = rank[inv]  # merged index of every point
    K = len(order)
    lead = first[order]  # the first point of each merged contact
    flip = np.where(c.id1 != c.id1[lead][lab], -1.0, 1.0)

    def gsum(x: np.ndarray) -> np.ndarray:
        if x.ndim == 1:
            return np.bincount(lab, weights=x, minlength=K)
        return np.stack([np.bincount(lab, weights=x[:, k], minlength=K) for k in range(x.shape[1])], axis=1)

    size = np.bincount(lab, minlength=K).astype(float)
    branch = gsum(c.branch * flip[:, None]) / size[:, None]
    nsum = gsum(c.normal * flip[:, None])
    normal = nsum / np.linalg.norm(nsum, axis=1)[:, None]
    force = None if c.force is None else gsum(c.force * flip[:, None])
    normal_force = None if c.normal_force is None else gsum(c.normal_force)
    point = None
    if c.contact_point is not None:
        fn = np.zeros(n) if c.geometric else c.f_n
        sfn = gsum(fn)
        weighted = gsum(c.contact_point * fn[:, None])
        mean = gsum(c.contact_point) / size[:, None]
        has = sfn != 0
        point = np.where(has[:, None], weighted / np.where(has, sfn, 1.0)[:, None], mean)
    return ContactSet(
        id1=c.id1[lead],
        id2=c.id2[lead],
        branch=branch,
        normal=normal,
        force=force,
        normal_force=normal_force,
        contact_point=point,
        volume=c.volume,
        dim=d,
        geometric=c.geometric,
        contact_type=None if c.contact_type is None else c.contact_type[lead],
        contact_group=group[lead],
        check_orientation=False,
        copy=False,
    )


@dataclasses.dataclass(frozen=True)
class TypeStatistics:
    r"""Statistics of the contacts of each type (see :func:`by_type`); arrays of shape (K,), one entry per type.

    Attributes
    ----------
    codes : ndarray of int
        The type codes present, ascending.
    names : tuple of str
        Their names (:data:`granfabric.contacts.CONTACT_TYPES` or ``names=``;
        ``"type <code>"`` for codes without one).
    count : {"points", "contacts"}
        Whether the points of a group were counted one by one, or merged
        into one contact per group (:func:`merge_groups`).
    frame : {"normal", "branch"}
        Frame of the anisotropies.
    n_contacts : ndarray of int
        Contacts (points, or merged contacts) of each type.
    fraction : ndarray
        Their share of all contacts.
    strong_fraction : ndarray
        Share of each type's contacts that are strong (:math:`f_n \ge \langle f_n\rangle`).
    share_of_strong, share_of_weak : ndarray
        Each type's share of the strong and of the weak network (each sums to
        1 over the types; 0 for a type without such contacts).
    p_share : ndarray
        :math:`p_k/p`, with :math:`\sigma_k = \frac1V\sum_{c\in k}\boldsymbol l\otimes\boldsymbol f`
        the type's partial stress and :math:`p_k = \mathrm{tr}\,\sigma_k/d` (sums to 1).
    q_over_p : ndarray
        :math:`q_k/p`: the partial deviator measured in the principal frame
        of the total stress (2D ``(m_1 . s_k . m_1 - m_2 . s_k . m_2)/2``, 3D the
        same over 3 with the minor direction), signed; sums to ``q/p``.
    q_share : ndarray or None
        :math:`q_k/q` (sums to 1); None when the total deviator is zero.
    mean_force_ratio : ndarray
        Mean normal force of the type's contacts over the threshold
        :attr:`mean_normal_force`.
    a, a_n, a_t, a_l : ndarray
        Anisotropies of each type's contacts (:func:`granfabric.moments.anisotropies_from_sums`)
        signed along the total stress's major principal direction, in
        ``frame``; ``a_t`` is None without tangential forces.  NaN where
        ``defined`` is False.
    defined : ndarray of bool
        False for a type whose anisotropies cannot be computed (no positive
        total normal force, or a non-finite inversion).
    q_over_p_total : float
        ``q/p`` of all contacts.
    mean_normal_force : float
        The threshold :math:`\langle f_n\rangle` (``mean_over`` of :func:`by_type`).
    n_total : int
        All contacts (points or merged contacts).
    """

    codes: np.ndarray
    names: tuple[str, ...]
    count: str
    frame: str
    n_contacts: np.ndarray
    fraction: np.ndarray
    strong_fraction: np.ndarray
    share_of_strong: np.ndarray
    share_of_weak: np.ndarray
    p_share: np.ndarray
    q_over_p: np.ndarray
    q_share: np.ndarray | None
    mean_force_ratio: np.ndarray
    a: np.ndarray
    a_n: np.ndarray
    a_t: np.ndarray | None
    a_l: np.ndarray
    defined: np.ndarray
    q_over_p_total: float
    mean_normal_force: float
    n_total: int

    _COLUMNS = (
        "n_contacts", "fraction", "strong_fraction", "share_of_strong", "share_of_weak", "p_share",
        "q_over_p", "q_share", "mean_force_ratio", "a", "a_n", "a_t", "a_l", "defined",
    )  # fmt: skip

    def to_dict(self) -> dict:
        """JSON-ready dict of equal-length lists (the CLI's ``by_type`` key), undefined values as None.

        Returns
        -------
        dict
            ``type`` (names), ``code`` and the columns of :meth:`to_dataframe`
            as lists; the scalars ``count``, ``frame``, ``q_over_p_total``,
            ``mean_normal_force``, ``n_total``.
        """
        out: dict[str, Any] = {"type": list(self.names), "code": self.codes.tolist()}
        for k in self._COLUMNS:
            v = getattr(self, k)
            out[k] = None if v is None else [None if isinstance(x, float) and x != x else x for x in v.tolist()]
        out.update(
            count=self.count,
            frame=self.frame,
            q_over_p_total=self.q_over_p_total,
            mean_normal_force=self.mean_normal_force,
            n_total=self.n_total,
        )
        return out

    def to_dataframe(self) -> Any:
        """One row per type, indexed by name (pandas).

        Returns
        -------
        pandas.DataFrame
            Columns ``code, n_contacts, fraction, strong_fraction,
            share_of_strong, share_of_weak, p_share, q_over_p, q_share,
            mean_force_ratio, a, a_n, a_t, a_l, defined``.
        """
        import pandas as pd

        cols: dict[str, Any] = {"code": self.codes}
        for k in self._COLUMNS:
            v = getattr(self, k)
            cols[k] = v if v is not None else [None] * len(self.codes)
        return pd.DataFrame(cols, index=pd.Index(list(self.names), name="type"))


def by_type(
    contacts,
    *,
    names: Mapping[int, str] | None = None,
    count: str = "points",
    frame: str = "normal",
    method: str = "exact",
    mean_over: str = "all",
) -> TypeStatistics:
    r"""Number, network shares, stress shares and anisotropies of the contacts of each type.

    Parameters
    ----------
    contacts : ContactSet or Frame
        With ``contact_type`` (and ``contact_group`` for ``count="contacts"``).
    names : mapping of int to str, optional
        Names of the codes, over :data:`granfabric.contacts.CONTACT_TYPES`.
    count : {"points", "contacts"}
        ``"points"``: every row is a contact (a double contact counts twice,
        in the numbers, the networks and the anisotropies); ``"contacts"``:
        the points of each group are merged first (:func:`merge_groups`),
        so a double contact counts once, with its summed force (the strong
        threshold is then the mean force per merged contact).
    frame : {"normal", "branch"}
        Frame of the anisotropies (:func:`granfabric.moments.moment_sums`).
    method : {"exact", "linear"}
        Inversion of the moment tensors.
    mean_over : {"all", "force-bearing"}
        Normalisation of the weak/strong threshold (:func:`granfabric.networks.mean_normal_force`).

    Returns
    -------
    TypeStatistics

    Raises
    ------
    MissingFieldError
        Without ``contact_type`` (or ``contact_group`` for ``count="contacts"``),
        or for a geometric contact set (no forces).
    InsufficientDataError
        An empty set, a non-positive mean normal force or mean stress.
    OptionError
        An unknown ``count``, ``frame``, ``method`` or ``mean_over``.

    Notes
    -----
    Partial stresses add up: :math:`\sigma = \sum_k \sigma_k`, so the shares
    of ``p`` and ``q`` sum to 1 over the types; ``q_over_p`` of a type is its
    contribution to the total ``q/p`` (as ``q(xi)/p`` in :func:`granfabric.networks.xi_curve`).
    """
    check_choice("count", count, COUNTS)
    check_choice("frame", frame, FRAMES)
    check_choice("method", method, METHODS)
    check_choice("mean_over", mean_over, MEAN_OVER)
    c = contacts_of(contacts, "by_type")
    if c.contact_type is None:
        raise MissingFieldError("contact_type", "by_type", "give the contact set contact_type= (a code per contact)")
    c.require_forces("by_type")
    if count == "contacts":
        c = merge_groups(c)
    if len(c) == 0:
        raise InsufficientDataError("by_type undefined: the contact set is empty")
    assert c.contact_type is not None  # merge_groups carries it
    codes, lab = np.unique(c.contact_type, return_inverse=True)
    K = len(codes)
    lookup = {**dict(CONTACT_TYPES), **dict(names or {})}
    type_names = tuple(lookup.get(int(k), f"type {int(k)}") for k in codes)
    fmean = mean_normal_force(c, mean_over=mean_over)
    strong = c.f_n >= fmean
    n_k = np.bincount(lab, minlength=K)
    s_k = np.bincount(lab, weights=strong, minlength=K)
    w_k = n_k - s_k
    sums = moment_sums(c, groups=lab, n_groups=K, frame=frame)
    total = sums.total()
    vals, vecs = (x[0] for x in principal_directions(total))
    d = c.dim
    p_unit = float(vals.mean())
    if not p_unit > 0:
        raise InsufficientDataError(
            f"by_type: the stress shares are undefined: the mean stress is not positive (tr(sum l f)/d = {p_unit:g})"
        )
    m1, md = vecs[:, 0], vecs[:, -1]
    sym = 0.5 * (sums.lf + np.swapaxes(sums.lf, -1, -2))
    div = 2 if d == 2 else 3
    q_k = (np.einsum("i,kij,j->k", m1, sym, m1) - np.einsum("i,kij,j->k", md, sym, md)) / div
    q_unit = float((vals[0] - vals[-1]) / div)
    p_k = np.trace(sums.lf, axis1=-2, axis2=-1) / d
    an = anisotropies_from_sums(sums, m1, method=method)
    sum_fn = np.bincount(lab, weights=c.f_n, minlength=K)
    n_strong, n_weak = int(strong.sum()), int((~strong).sum())
    return TypeStatistics(
        codes=codes,
        names=type_names,
        count=count,
        frame=frame,
        n_contacts=n_k,
        fraction=n_k / len(c),
        strong_fraction=s_k / n_k,
        share_of_strong=s_k / n_strong if n_strong else np.zeros(K),
        share_of_weak=w_k / n_weak if n_weak else np.zeros(K),
        p_share=p_k / p_unit,
        q_over_p=q_k / p_unit,
        q_share=q_k / q_unit if q_unit > 0 else None,
        mean_force_ratio=sum_fn / n_k / fmean,
        a=an.a,
        a_n=an.a_n,
        a_t=an.a_t,
        a_l=an.a_l,
        defined=an.defined,
        q_over_p_total=q_unit / p_unit,
        mean_normal_force=fmean,
        n_total=len(c),
    )


@dataclasses.dataclass(frozen=True)
class FrameLaw:
    r"""The anisotropies of one frame and the q/p they predict (see :func:`both_frames`).

    Attributes
    ----------
    frame : {"normal", "branch"}
    a, a_l, a_n, a_t : float
        Fabric, branch-length, normal-force and tangential-force
        anisotropies of the frame, signed along the major principal stress
        direction (2D: the ``*_signed`` values, seed eq. qa's projections; 3D:
        the axisymmetric values along it).
    first_order : float
        2D :math:`\tfrac12(a + a_\ell + a_n + a_t)`; 3D :math:`\tfrac25(a + a_\ell + a_n + a_t)`.
    exact : float
        The exact coaxial form with the cross terms
        (:func:`granfabric.laws.qp_exact_coaxial_length_2d` / ``_3d``) of
        the signed values: exact for coaxial harmonic forms.
    anisotropies : Anisotropies
        The full result of :func:`granfabric.fabric.anisotropies` in this frame.
    """

    frame: str
    a: float
    a_l: float
    a_n: float
    a_t: float
    first_order: float
    exact: float
    anisotropies: Anisotropies


@dataclasses.dataclass(frozen=True)
class BothFrames:
    """The anisotropy decomposition of the stress in the normal and the branch frame (see :func:`both_frames`).

    Attributes
    ----------
    dim : int
    q_over_p : float
        Measured from the Love-Weber stress (2D ``q = (s1 - s2)/2``; 3D
        ``q = (s1 - s3)/3``, the seed's).
    normal, branch : FrameLaw
        The two decompositions.
    """

    dim: int
    q_over_p: float
    normal: FrameLaw
    branch: FrameLaw

    def to_dict(self) -> dict:
        """JSON-ready dict (the CLI's ``both_frames`` key).

        Returns
        -------
        dict
            ``frame`` (``["normal", "branch"]``) and the lists ``a, a_l, a_n,
            a_t, first_order, exact`` in that order; the scalar ``q_over_p``.
        """
        fl = (self.normal, self.branch)
        out: dict[str, Any] = {"frame": [f.frame for f in fl]}
        for k in ("a", "a_l", "a_n", "a_t", "first_order", "exact"):
            out[k] = [float(getattr(f, k)) for f in fl]
        out["q_over_p"] = self.q_over_p
        return out

    def to_dataframe(self) -> Any:
        """One row per frame (pandas): ``a, a_l, a_n, a_t, first_order, exact, q_over_p``.

        Returns
        -------
        pandas.DataFrame
            Indexed by frame name.
        """
        import pandas as pd

        rows = {
            f.frame: {
                "a": f.a, "a_l": f.a_l, "a_n": f.a_n, "a_t": f.a_t,
                "first_order": f.first_order, "exact": f.exact, "q_over_p": self.q_over_p,
            }
            for f in (self.normal, self.branch)
        }  # fmt: skip
        return pd.DataFrame.from_dict(rows, orient="index").rename_axis("frame")


def both_frames(contacts, *, method: str = "exact") -> BothFrames:
    r"""Anisotropies in the normal frame and in the branch frame, with the q/p each predicts.

    Normal frame: :math:`q/p \simeq \tfrac12(a_c + a_\ell + a_n + a_t)`;
    branch frame (seed eq. Pff, forces along and across the branch vector):
    :math:`q/p \simeq \tfrac12(a_b + a_\ell + a_{\ell n} + a_{\ell t})`; 3D the same
    with 2/5.  Each frame also gets the exact coaxial form.  See the module
    docstring for the definitions.

    Parameters
    ----------
    contacts : ContactSet or Frame
        With force vectors.
    method : {"exact", "linear"}
        Inversion of the moment tensors (:func:`granfabric.fabric.anisotropies`).

    Returns
    -------
    BothFrames

    Raises
    ------
    MissingFieldError
        Without force vectors (``a_t`` needs the tangential forces).
    InsufficientDataError
        Empty set, non-positive mean normal force or mean stress.
    OptionError
        Unknown ``method``.

    Notes
    -----
    For disks and spheres the two frames coincide.  In the branch frame the
    stress integral is exact (:math:`\boldsymbol l = |\boldsymbol l|\boldsymbol u`),
    so for coaxial harmonic data the exact form reproduces q/p to round-off;
    in the normal frame it neglects the branch vectors' components across
    the normals.
    """
    from .stress import invariants

    c = contacts_of(contacts, "both_frames")
    check_choice("method", method, METHODS)
    if len(c) == 0:
        raise InsufficientDataError("both_frames undefined: the contact set is empty")
    f = c.require_force("both_frames (a_t needs the tangential forces)")
    del f
    lf = c.moments.lf
    assert lf is not None  # force vectors known
    if not np.trace(lf) > 0:
        raise InsufficientDataError(
            f"both_frames: q/p undefined: the mean stress is not positive (tr(sum l f)/d = {np.trace(lf) / c.dim:g})"
        )
    qp = float(invariants(lf).q_over_p)
    m = anisotropies(c).direction
    law = qp_exact_coaxial_length_2d if c.dim == 2 else qp_exact_coaxial_length_3d
    k = 0.5 if c.dim == 2 else 0.4

    def one(frame: str) -> FrameLaw:
        an = anisotropies(c, method=method, direction=m, frame=frame)
        at = an.a_t_signed
        assert at is not None  # force vectors known
        vals = (an.a_signed, an.a_l_signed, an.a_n_signed, at)
        return FrameLaw(frame, *vals, k * sum(vals), float(law(*vals)), an)

    return BothFrames(c.dim, qp, one("normal"), one("branch"))


#: The keys of :func:`shape_statistics`, in order (the last two only with contact types and groups).
SHAPE_STATISTICS = (
    "a_c", "a_l", "a_n", "a_t", "first_order_normal",
    "a_b", "a_l_branch", "a_ln", "a_lt", "first_order_branch",
    "double_fraction", "double_share_of_strong",
)  # fmt: skip


def shape_statistics(contacts, *, method: str = "exact") -> dict[str, float]:
    r"""The per-frame figures of the seed's section 6 (pentagons against disks): both frames and edge-edge shares.

    The contacts are counted as Azéma et al. count them: the points of each
    group (the two ends of an edge-edge contact) are merged into one contact
    at the centre of pressure first (:func:`merge_groups`; a set without
    ``contact_group``, e.g. disks, is taken as it is).  Then

    * normal frame (:func:`both_frames`): ``a_c`` (fabric of the contact
      normals), ``a_l``, ``a_n``, ``a_t`` and ``first_order_normal`` =
      :math:`\tfrac12(a_c + a_\ell + a_n + a_t)` (2D; 2/5 in 3D);
    * branch frame: ``a_b`` (fabric of the branch directions),
      ``a_l_branch``, ``a_ln``, ``a_lt`` and ``first_order_branch``;
    * with ``contact_type`` and ``contact_group``: ``double_fraction``, the
      share of the (merged) contacts that are double (edge-edge, code 1),
      and ``double_share_of_strong``, their share of the strong network
      (:math:`f_n \ge \langle f_n\rangle`, the mean over the merged
      contacts), both from :func:`by_type` with ``count="contacts"``; 0
      when no contact is double.  Without types these two keys are absent.

    Anisotropies are signed along the direction of :func:`both_frames`.

    Parameters
    ----------
    contacts : ContactSet or Frame
        With force vectors.
    method : {"exact", "linear"}
        Inversion of the moment tensors.

    Returns
    -------
    dict of str to float
        The keys of :data:`SHAPE_STATISTICS` present for this set.

    Raises
    ------
    MissingFieldError
        Without force vectors.
    InsufficientDataError
        Empty set, non-positive mean normal force or mean stress.
    OptionError
        Unknown ``method``.
    """
    c = contacts_of(contacts, "shape_statistics")
    merged = merge_groups(c) if c.contact_group is not None else c
    bf = both_frames(merged, method=method)
    out = {
        "a_c": bf.normal.a, "a_l": bf.normal.a_l, "a_n": bf.normal.a_n, "a_t": bf.normal.a_t,
        "first_order_normal": bf.normal.first_order,
        "a_b": bf.branch.a, "a_l_branch": bf.branch.a_l, "a_ln": bf.branch.a_n, "a_lt": bf.branch.a_t,
        "first_order_branch": bf.branch.first_order,
    }  # fmt: skip
    out = {k: float(v) for k, v in out.items()}
    if c.contact_type is not None and c.contact_group is not None:
        st = by_type(c, count="contacts", method=method)
        codes = list(st.codes)
        if 1 in codes:
            k = codes.index(1)
            out["double_fraction"] = float(st.fraction[k])
            out["double_share_of_strong"] = float(st.share_of_strong[k])
        else:
            out["double_fraction"] = out["double_share_of_strong"] = 0.0
    return out
