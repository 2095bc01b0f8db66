"""The seed's figures from the bundled LAMMPS data: xi-curve, force network, roses, force PDFs, 3D density.

python examples/figures.py [OUTDIR]      (or GRANFABRIC_OUTPUT=OUTDIR; default: the current directory)
"""

import os
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from granfabric import plot
from granfabric.io import read

DATA = pathlib.Path(__file__).resolve().parents[1] / "reference_data" / "lammps"
out = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else os.environ.get("GRANFABRIC_OUTPUT", "."))
out.mkdir(parents=True, exist_ok=True)

disks = read(DATA / "biax2d.atoms_full.dump.gz", contacts=DATA / "biax2d.contacts_full.dump.gz")
spheres = read(DATA / "shear3d_triclinic.atoms_full.dump.gz", contacts=DATA / "shear3d_triclinic.contacts_full.dump.gz")

ax = plot.xi_figure(disks.contacts)  # seed Fig. qxi: q(xi)/p ~ 0 below xi = 1
ax.figure.savefig(out / "xi_curve.png", dpi=120)

ax = plot.force_network(disks)  # seed Fig. forces: weak and strong networks in two grey levels
ax.figure.savefig(out / "force_network.png", dpi=120)

fig, axes = plt.subplots(1, 3, subplot_kw={"projection": "polar"}, figsize=(10, 3.6), layout="constrained")
for ax, kind in zip(axes, ("P", "fn", "ft"), strict=True):  # seed eq. Pff with the fitted harmonic forms
    plot.rose(disks.contacts, kind=kind, ax=ax)
fig.savefig(out / "roses.png", dpi=120)

plot.force_pdf_figure(disks).savefig(out / "force_pdf.png", dpi=120)
plot.direction_density(spheres, axis="major").figure.savefig(out / "lambert_3d.png", dpi=120)

for name in ("xi_curve", "force_network", "roses", "force_pdf", "lambert_3d"):
    f = out / f"{name}.png"
    print(f"wrote {f} ({f.stat().st_size // 1024} kB)")
