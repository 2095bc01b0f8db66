"""granfabric: particle-scale origins of shear strength in granular media.

From contact data (branch vectors, normals, forces) granfabric computes the
Love-Weber stress, fabric and force anisotropies and the stress-force-fabric
laws of F. Radjai, "Particle-scale origins of shear strength in granular
media" (the seed paper of this project).
"""

from . import analysis, fabric, laws, moments, networks, states, stress
from .contacts import Cell, ContactSet, Frame, Particles, WallContacts, Walls
from .errors import (
    ContactDataError,
    FormatError,
    GranfabricError,
    InputTypeError,
    InsufficientDataError,
    MissingFieldError,
    OptionError,
)
from .io import iter_frames, read

__version__ = "0.1.0"

__all__ = [
    "Cell",
    "ContactDataError",
    "ContactSet",
    "FormatError",
    "Frame",
    "GranfabricError",
    "InputTypeError",
    "InsufficientDataError",
    "MissingFieldError",
    "OptionError",
    "Particles",
    "WallContacts",
    "Walls",
    "analysis",
    "fabric",
    "iter_frames",
    "laws",
    "moments",
    "networks",
    "read",
    "states",
    "stress",
]
