"""Make the bundled synthetic contact tables and their known answers.

Run from the repository root:  python reference_data/synthetic/make_synthetic.py

Each table is a *quadrature* contact set (granfabric.testing): directions and
forces follow the harmonic forms of the seed paper (eq. Pff and its 3D
analogue) so exactly that every second-order moment, hence a, a_n, a_t and
q/p, is known in closed form.  The answers in the JSON files are computed
here from the formulas, not by granfabric's analysis.
"""

import json
import math
import pathlib

from granfabric.io import write_contacts_csv
from granfabric.testing import harmonic_contacts_2d, harmonic_contacts_3d

HERE = pathlib.Path(__file__).parent

# 2D: 2000 contacts, unit branch length, <f> = 10, area 500
a, a_n, a_t, th = 0.3, 0.4, 0.1, math.pi / 3
N, f0, ell, V = 2000, 10.0, 1.0, 500.0
cs = harmonic_contacts_2d(a, a_n, a_t, theta_b=th, n=N, f0=f0, length=ell, volume=V)
write_contacts_csv(
    cs, HERE / "contacts_2d.csv", metadata={"source": "granfabric.testing.harmonic_contacts_2d (quadrature)"}
)
p = N * ell * f0 / V * (1 + a * a_n / 2) / 2
qp = (a + a_n + a_t) / (2 + a * a_n)
answers = {
    "dim": 2,
    "n_contacts": N,
    "volume": V,
    "a": a,
    "a_n": a_n,
    "a_t": a_t,
    "theta_b": th,
    "theta_n": th,
    "theta_t": th,
    "theta_sigma": th,
    "p": p,
    "q": qp * p,
    "q_over_p": qp,
    "q_over_p_predicted": (a + a_n + a_t) / 2,
    "q_over_p_exact": qp,
    "formulas": "p = N l <f> (1 + a a_n/2) / (2 V); q/p = (a + a_n + a_t)/(2 + a a_n); first order (a + a_n + a_t)/2",
}
(HERE / "contacts_2d.expected.json").write_text(json.dumps(answers, indent=2) + "\n")

# 3D: axisymmetric about (1, 1, 1)/sqrt(3), 4 x 128 x 4 contacts, <f> = 10, volume 1000
a, a_n, a_t = 0.25, 0.35, 0.12
axis = (1.0, 1.0, 1.0)
cs = harmonic_contacts_3d(a, a_n, a_t, axis=axis, n_azimuth=128, repeats=4, f0=f0, length=ell, volume=1000.0)
N, V = len(cs), 1000.0
write_contacts_csv(
    cs, HERE / "contacts_3d.csv", metadata={"source": "granfabric.testing.harmonic_contacts_3d (quadrature)"}
)
p = N * ell * f0 / V * (1 + 0.8 * a * a_n) / 3
qp = (0.4 * (a + a_n + a_t) + 8 / 35 * a * a_n + 4 / 35 * a * a_t) / (1 + 0.8 * a * a_n)
answers = {
    "dim": 3,
    "n_contacts": N,
    "volume": V,
    "axis": [1 / math.sqrt(3)] * 3,
    "a": a,
    "a_n": a_n,
    "a_t": a_t,
    "p": p,
    "q": qp * p,
    "q_over_p": qp,
    "q_over_p_predicted": 0.4 * (a + a_n + a_t),
    "q_over_p_exact": qp,
    "formulas": "p = N l <f> (1 + 4 a a_n/5)/(3 V); q = (s1 - s3)/3; q/p = [2/5(a+a_n+a_t) + 8/35 a a_n + 4/35 a a_t]/(1 + 4/5 a a_n)",
}
(HERE / "contacts_3d.expected.json").write_text(json.dumps(answers, indent=2) + "\n")
print("wrote", sorted(p.name for p in HERE.glob("contacts_*")))
