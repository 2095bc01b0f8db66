"""granfabric: particle-scale origins of shear strength in granular media.

From contact data (branch vectors, normals, forces) granfabric computes the
Love-Weber stress, fabric and force anisotropies and the stress-force-fabric
laws of F. Radjai, "Particle-scale origins of shear strength in granular
media" (the seed paper of this project).
"""

import os as _os

# The simulator readers live in the top-level folder adapters/ and are
# installed as granfabric.adapters (pyproject.toml, package-dir).  When this
# package is imported from a source checkout instead (Python started in the
# repository root), let granfabric.adapters resolve to that folder too.
_here = _os.path.dirname(_os.path.abspath(__file__))
_root = _os.path.dirname(_here)
if (
    not _os.path.isdir(_os.path.join(_here, "adapters"))
    and _os.path.isfile(_os.path.join(_root, "adapters", "__init__.py"))
    and _os.path.isfile(_os.path.join(_root, "pyproject.toml"))
):
    __path__.append(_root)

from . import analysis, fabric, laws, networks, states, stress  # noqa: E402
from .contacts import Cell, ContactSet, Frame, Particles, WallContacts, Walls  # noqa: E402
from .errors import (  # noqa: E402
    ContactDataError,
    FormatError,
    GranfabricError,
    InsufficientDataError,
    MissingFieldError,
)
from .io import iter_frames, read  # noqa: E402

__version__ = "0.1.0"

__all__ = [
    "Cell",
    "ContactDataError",
    "ContactSet",
    "FormatError",
    "Frame",
    "GranfabricError",
    "InsufficientDataError",
    "MissingFieldError",
    "Particles",
    "WallContacts",
    "Walls",
    "analysis",
    "fabric",
    "iter_frames",
    "laws",
    "networks",
    "read",
    "states",
    "stress",
]
