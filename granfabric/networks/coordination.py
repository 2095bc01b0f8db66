r"""Coordination numbers, the connectivity distribution P(k) and rattlers (seed section 4)."""

from __future__ import annotations

import dataclasses

import numpy as np

from ..contacts import Frame, Particles
from ..errors import ContactDataError, InsufficientDataError, OptionError
from .threshold import contacts_of

__all__ = ["Coordination", "coordination", "remove_rattlers"]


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
        """Flat JSON-ready dict of the scalars and P(k) (the CLI's coordination keys)."""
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
            "pk": {int(k): float(p) for k, p in zip(self.k, self.pk, strict=True)},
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
    c = contacts_of(contacts, "coordination")
    if particles is None and isinstance(contacts, Frame):
        particles = contacts.particles
    d = c.dim
    kmin = int(min_contacts) if min_contacts is not None else (d + 1 if frictionless else 2)
    if kmin < 0:
        raise OptionError(
            f"min_contacts must be non-negative, got {min_contacts!r}", option="min_contacts", value=min_contacts
        )
    if not (np.isfinite(force_tol) and force_tol >= 0):
        raise OptionError(
            f"force_tol must be finite and non-negative, got {force_tol!r}", option="force_tol", value=force_tol
        )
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
    # a geometric set (contacts from positions) has no forces: every contact counts
    bearing = np.abs(c.f_n) > force_tol if c.forces_known else np.ones(len(c), bool)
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
