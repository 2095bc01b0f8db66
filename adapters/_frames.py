"""Frames of files that hold particles but no interactions (private).

YADE's sphere exporters (``export_bodies``, ``export.text``, ``VTKExporter``
spheres, ``VTKRecorder``) give particles only: their frames carry an empty
contact set *without force vectors* and ``contacts_known=False``, so that
the stress of such a frame raises MissingFieldError('force'), never a zero.
"""

from __future__ import annotations

import math

import numpy as np

from granfabric.contacts import ContactSet, Frame

__all__ = ["no_contacts", "particles_only"]


def particles_only(volume: float | None = None, **frame) -> Frame:
    """A frame from a file without interactions (contacts unknown, not absent).

    Parameters
    ----------
    volume : float, optional
        Control volume of the empty contact set (ignored unless finite and non-zero).
    **frame
        The other arguments of :class:`~granfabric.contacts.Frame` (``particles``,
        ``cell``, ``step``, ``time``, ``metadata``).

    Returns
    -------
    Frame
    """
    return Frame(no_contacts(volume), contacts_known=False, **frame)


def no_contacts(volume: float | None = None) -> ContactSet:
    """An empty 3D contact set without force vectors (normal forces only, none of them).

    Parameters
    ----------
    volume : float, optional
        Control volume (ignored unless finite and non-zero).

    Returns
    -------
    ContactSet
    """
    z = np.zeros((0, 3))
    return ContactSet(
        np.zeros(0, np.int64),
        np.zeros(0, np.int64),
        z,
        z,
        normal_force=np.zeros(0),
        volume=volume if volume and math.isfinite(volume) else None,
        dim=3,
    )
