"""``python -m granfabric.cli``: the ``granfabric`` command."""

import sys

from .main import main

sys.exit(main())
