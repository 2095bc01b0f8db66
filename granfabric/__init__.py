"""granfabric: particle-scale origins of shear strength in granular media.

From contact data (branch vectors, normals, forces) granfabric computes the
Love-Weber stress, fabric and force anisotropies and the stress-force-fabric
laws of F. Radjai, "Particle-scale origins of shear strength in granular
media" (the seed paper of this project).
"""

from . import _version, analysis, fabric, laws, moments, networks, shapes, states, stress
from .ase import from_ase
from .contacts import Cell, ContactSet, Frame, Particles, WallContacts, Walls
from .errors import (
    ContactDataError,
    FormatError,
    GranfabricError,
    InputTypeError,
    InsufficientDataError,
    MissingColumnError,
    MissingFieldError,
    OptionError,
)
from .io import iter_frames, read

#: The installed version of granfabric (PEP 440; ``granfabric --version`` prints it).
__version__ = _version.__version__

__all__ = [
    "Cell",
    "ContactDataError",
    "ContactSet",
    "FormatError",
    "Frame",
    "GranfabricError",
    "InputTypeError",
    "InsufficientDataError",
    "MissingColumnError",
    "MissingFieldError",
    "OptionError",
    "Particles",
    "WallContacts",
    "Walls",
    "__version__",
    "analysis",
    "fabric",
    "from_ase",
    "iter_frames",
    "laws",
    "moments",
    "networks",
    "read",
    "shapes",
    "states",
    "stress",
]
