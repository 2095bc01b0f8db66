#!/bin/sh
# Regenerates the LAMMPS fixtures of this folder from scratch (Debian package `lammps`, binary lmp).
# Deterministic: fixed seeds, one MPI rank, one OpenMP thread.  Usage: sh generate.sh [case ...]
set -eu
here=$(cd "$(dirname "$0")" && pwd)
# GF_FIXTURE_OUT=DIR writes the files to DIR instead of this folder (used by the regeneration test)
out=${GF_FIXTURE_OUT:-$here}
mkdir -p "$out"
cases=${*:-"shear3d_triclinic biax2d"}
# every simulator run, the version probe too, happens in a scratch folder: no simulator log
# lands in the folder the script is run from
probe=$(mktemp -d)
version=$(cd "$probe" && lmp -h | sed -n 's/^Large-scale Atomic\/Molecular Massively Parallel Simulator - \(.*\)$/\1/p' | head -n 1)
rm -rf "$probe"
export OMP_NUM_THREADS=1
for case in $cases; do
    work=$(mktemp -d)
    cp "$here/in.$case" "$here/snapshot_json.lmp" "$work/"
    (cd "$work" && lmp -in "in.$case" -log "$case.log" -screen none -var lmpversion "$version")
    for f in "$work/$case".*.dump "$work/$case.log"; do
        gzip -n -9 -c "$f" > "$out/$(basename "$f").gz"
    done
    cp "$work/$case.expected.json" "$work/$case.frames_pressure.txt" "$out/"
    rm -rf "$work"
    if [ "$out" = "$here" ]; then python3 "$here/check_lammps.py" "$case" | tail -n 1; fi
done
