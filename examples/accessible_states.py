"""The accessible-states model (seed section 5) against the (z, a) trajectory of a LAMMPS shear run.

python examples/accessible_states.py [OUTDIR]      (or GRANFABRIC_OUTPUT=OUTDIR)
"""

import os
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")

from granfabric import plot
from granfabric.io import iter_frames
from granfabric.series import analyze_series
from granfabric.states import a_max, classify_states, critical_point, fit_accessible_states

DATA = pathlib.Path(__file__).resolve().parents[1] / "reference_data" / "lammps"
out = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else os.environ.get("GRANFABRIC_OUTPUT", "."))
out.mkdir(parents=True, exist_ok=True)

zc, ac = critical_point(3, 4)
print(f"seed's worked example: z_min = 3, z_max = 4 -> z_c = {zc:.3g}, a_c = {ac:.4g}")

frames = iter_frames(DATA / "biax2d.atoms_frames.dump.gz", contacts=DATA / "biax2d.contacts_frames.dump.gz")
df = analyze_series(frames, progress=False)
print(df[["strain_q", "z", "a", "q_over_p"]].to_string(index=False, float_format="{:.4f}".format))

fit = fit_accessible_states(df["z"], df["a"], z_min=3.0, method="envelope")  # tightest domain holding the points
print(f"z_max = {fit.z_max:.3f} -> z_c = {fit.z_c:.3f}, a_c = {fit.a_c:.3f}")
print("states:", classify_states(df["z"], df["a"], fit.z_min, fit.z_max, tol=0.02).tolist())
print("a_max at the measured z:", [round(float(v), 3) for v in a_max(df["z"], fit.z_min, fit.z_max)])

ax = plot.accessible_states(fit, trajectories=[df], labels=["LAMMPS biax2d, 4 frames"])
ax.figure.savefig(out / "accessible_states.png", dpi=120)
fig = plot.series_figure(df)
fig.savefig(out / "series.png", dpi=120)
print(f"wrote {out / 'accessible_states.png'} and {out / 'series.png'}")
