"""Bootstrap confidence intervals of q/p, the anisotropies and z for a LAMMPS packing.

python examples/bootstrap_table.py
"""

import pathlib

import pandas as pd

from granfabric.io import read
from granfabric.uncertainty import bootstrap

DATA = pathlib.Path(__file__).resolve().parents[1] / "reference_data" / "lammps"

for name in ("biax2d", "shear3d_triclinic"):
    frame = read(DATA / f"{name}.atoms_full.dump.gz", contacts=DATA / f"{name}.contacts_full.dump.gz")
    res = bootstrap(frame, n_boot=1000, seed=1)  # contacts resampled; z over particles
    print(f"{name}: {len(frame.contacts)} contacts, {res.n_boot} replicates, {100 * res.confidence:g}% intervals")
    with pd.option_context("display.float_format", "{:.4g}".format):
        print(res.to_dataframe())
    print()
