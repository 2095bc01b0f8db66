"""Hypothesis strategies for granfabric objects (needs the ``test`` extra).

>>> from granfabric.strategies import contact_sets
>>> # @given(contact_sets(dim=2)) def test_something(cs): ...
"""

from __future__ import annotations

import numpy as np

try:
    from hypothesis import strategies as st
except ImportError as exc:  # pragma: no cover
    raise ImportError("granfabric.strategies needs hypothesis: pip install 'granfabric[test]'") from exc

from .contacts import ContactSet

__all__ = ["contact_sets", "rotations"]


@st.composite
def rotations(draw: st.DrawFn, dim: int) -> np.ndarray:
    """Proper rotation matrices in 2D (any angle) or 3D (z-y-z Euler angles).

    Built from angles, so no drawn value can give a singular or improper
    matrix (a QR of a random matrix can: an all-zero draw has no rotation).

    Parameters
    ----------
    dim : {2, 3}
        Dimension.

    Returns
    -------
    hypothesis.strategies.SearchStrategy
        Of ndarrays of shape (dim, dim).
    """

    def rz(t: float) -> np.ndarray:
        c, s = np.cos(t), np.sin(t)
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])

    angle = st.floats(0, 2 * np.pi)
    if dim == 2:
        return rz(draw(angle))[:2, :2]
    a, b, c = draw(angle), draw(st.floats(0, np.pi)), draw(angle)
    cb, sb = np.cos(b), np.sin(b)
    ry = np.array([[cb, 0.0, sb], [0.0, 1.0, 0.0], [-sb, 0.0, cb]])
    return rz(a) @ ry @ rz(c)


@st.composite
def contact_sets(
    draw: st.DrawFn, dim: int = 2, n: int | None = None, min_contacts: int = 3, max_contacts: int = 60
) -> ContactSet:
    """Random valid contact sets.

    Random directions, lengths in [0.5, 2], repulsive normal forces in
    [0.1, 10] and tangential forces up to 0.5 f_n, from a drawn seed.

    Parameters
    ----------
    dim : {2, 3}
        Dimension.
    n : int, optional
        Number of contacts; drawn from ``[min_contacts, max_contacts]`` when
        omitted.
    min_contacts, max_contacts : int
        Range of the drawn number of contacts.

    Returns
    -------
    hypothesis.strategies.SearchStrategy
        Of :class:`~granfabric.contacts.ContactSet` with a volume.
    """
    if n is None:
        n = draw(st.integers(min_contacts, max_contacts))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    nrm = rng.standard_normal((n, dim))
    nrm /= np.linalg.norm(nrm, axis=1)[:, None]
    length = rng.uniform(0.5, 2.0, n)
    fn = rng.uniform(0.1, 10.0, n)
    tang = rng.standard_normal((n, dim))
    tang -= np.einsum("ij,ij->i", tang, nrm)[:, None] * nrm
    tang *= (rng.uniform(0, 0.5, n) * fn / np.maximum(np.linalg.norm(tang, axis=1), 1e-12))[:, None]
    ids = np.arange(n)
    return ContactSet(
        ids, ids + n, nrm * length[:, None], nrm, fn[:, None] * nrm + tang, volume=float(rng.uniform(1, 100))
    )
