"""Builds CASE.expected.json from the LIGGGHTS log of a fixture run (called by generate.sh).

LIGGGHTS 3.8.0 has no format-style variables, and "${v}" substitution prints 15 significant
digits, so the snapshot values are taken from the thermo line of the final "run 0", which the
input prints with thermo_modify format float %.17g between two marker lines.
Usage: python3 make_expected.py CASE LOGFILE VERSION
"""

import json
import sys

KEYS = ("step time atoms ke Pxx Pyy Pzz Pxy Pxz Pyz zsum vol xlo xhi ylo yhi zlo zhi Kxx Kyy Kzz Kxy Kxz Kyz").split()


def main(case, log, version):
    with open(log) as fh:
        lines = fh.read().splitlines()
    start = lines.index("SNAPSHOT-THERMO-NEXT")
    end = lines.index("SNAPSHOT-THERMO-DONE")
    rows = [ln.split() for ln in lines[start:end]]
    rows = [r for r in rows if len(r) == len(KEYS) and r[0].isdigit()]
    if len(rows) != 1:
        raise SystemExit(f"{log}: expected one thermo line of {len(KEYS)} values, got {rows}")
    v = dict(zip(KEYS, rows[0], strict=True))  # rows have len(KEYS) values
    f = {k: float(x) for k, x in v.items()}
    out = {
        "simulator": "LIGGGHTS",
        "version": version,
        "case": case,
        "step": int(v["step"]),
        "time": f["time"],
        "dimension": 3,
        "units": "si",
        "natoms": int(v["atoms"]),
        "box": {k: f[k] for k in ("xlo", "xhi", "ylo", "yhi", "zlo", "zhi")},
        "boundary": "p p f",
        "volume": f["vol"],
        "volume_note": "LIGGGHTS' vol and compute pressure use the simulation box (z from zlo to zhi), "
        "not the space between the walls; see README",
        "pressure_virial": {k: f["P" + k] for k in ("xx", "yy", "zz", "xy", "xz", "yz")},
        "pressure_kinetic": {k: f["K" + k] for k in ("xx", "yy", "zz", "xy", "xz", "yz")},
        "kinetic_energy": f["ke"],
        "contact_atom_sum": f["zsum"],
        "coordination_number_contact_atom": f["zsum"] / int(v["atoms"]),
        "source": "thermo line of the final run 0, %.17g; pressure_virial = compute pressure thermo_temp virial, "
        "pressure_kinetic = compute pressure thermo_temp ke, contact_atom_sum = reduce sum of compute contact/atom",
    }
    with open(f"{case}.expected.json", "w") as fh:
        json.dump(out, fh, indent=2)
        fh.write("\n")


if __name__ == "__main__":
    main(*sys.argv[1:4])
