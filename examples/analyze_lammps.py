"""Read a LAMMPS 2D disk packing (dump custom + dump local) and print the stress-force-fabric analysis.

python examples/analyze_lammps.py
"""

import pathlib

from granfabric.analysis import analyze
from granfabric.io import read
from granfabric.networks import coordination, weak_strong

DATA = pathlib.Path(__file__).resolve().parents[1] / "reference_data" / "lammps"

frame = read(DATA / "biax2d.atoms_full.dump.gz", contacts=DATA / "biax2d.contacts_full.dump.gz")
print(frame)
res = analyze(frame.contacts)
d = res.to_dict()
print(f"p = {d['p']:.4g}, q = {d['q']:.4g}, phi = {d['phi_deg']:.3g} deg")
print(f"q/p measured                     = {d['q_over_p']:.4f}")
print(
    f"q/p = (a + a_n + a_t)/2 (eq. qcp) = {d['q_over_p_predicted']:.4f}   "
    f"a = {d['a']:.3f}, a_n = {d['a_n']:.3f}, a_t = {d['a_t']:.3f}"
)
print(f"q/p exact harmonic law           = {d['q_over_p_exact']:.4f}")
co = coordination(frame)
ws = weak_strong(frame.contacts)
print(f"z = {co.z:.3f} (z* = {co.z_nonrattler:.3f} without {co.n_rattlers} rattlers)")
print(
    f"weak network: {100 * ws.weak_fraction:.0f}% of the contacts carry {100 * ws.weak_p_share:.0f}% of p "
    f"and q_w/p = {ws.q_weak_over_p:+.3f}"
)
