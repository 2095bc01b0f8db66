#!/bin/sh
# Regenerates the YADE fixtures of this folder from scratch (Debian package `yade`, binary yade).
# Deterministic: fixed seeds, one thread (-j1).  Usage: sh generate.sh [case ...]
# The scripts import adapters/yade_export.py (plain python, copied next to them here).
# YADE opens its usual python/XMLRPC info ports on localhost while it runs.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
# GF_FIXTURE_OUT=DIR writes the files to DIR instead of this folder (used by the regeneration test)
out=${GF_FIXTURE_OUT:-$here}
mkdir -p "$out"
cases=${*:-"peri3d_shear walls3d_triax vtk_ids"}
for case in $cases; do
    work=$(mktemp -d)
    cp "$here/$case.py" "$here/../../adapters/yade_export.py" "$work/"
    (cd "$work" && yade -j1 -n -x "$case.py" > "$case.log" 2>&1)
    for f in "$work/$case".*; do
        case "$f" in
            *.py|*.json) ;;
            *) gzip -n -9 -c "$f" > "$out/$(basename "$f").gz" ;;
        esac
    done
    cp "$work/$case.expected.json" "$out/"
    rm -rf "$work"
    if [ "$out" = "$here" ] && [ -f "$here/check_$case.py" ]; then python3 "$here/check_$case.py" | tail -n 1; fi
done
