"""granfabric: particle-scale origins of shear strength in granular media.

From contact data (branch vectors, normals, forces) granfabric computes the
Love-Weber stress, fabric and force anisotropies and the stress-force-fabric
laws of F. Radjai, "Particle-scale origins of shear strength in granular
media" (the seed paper of this project).
"""

from .contacts import Cell, ContactSet, Frame, Particles, WallContacts, Walls
from .errors import (
    ContactDataError,
    FormatError,
    GranfabricError,
    InsufficientDataError,
    MissingFieldError,
)

__version__ = "0.1.0"

__all__ = [
    "Cell",
    "ContactSet",
    "Frame",
    "Particles",
    "WallContacts",
    "Walls",
    "ContactDataError",
    "FormatError",
    "GranfabricError",
    "InsufficientDataError",
    "MissingFieldError",
]
