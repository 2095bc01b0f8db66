"""pandas options shared by granfabric's readers."""

from __future__ import annotations

import pandas as pd

#: Keyword arguments that make ``pandas.read_csv`` parse floats correctly
#: rounded (bit for bit what ``float()`` gives).  pandas 3 does so by
#: default and deprecates ``float_precision``; pandas 2's default "high"
#: converter can be one unit in the last place off on 17-digit text.
EXACT_FLOATS: dict = {} if int(pd.__version__.split(".")[0]) >= 3 else {"float_precision": "round_trip"}
