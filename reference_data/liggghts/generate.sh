#!/bin/sh
# Regenerates the LIGGGHTS fixtures of this folder from scratch (Debian package `liggghts`).
# Deterministic: fixed seeds, one MPI rank.  Usage: sh generate.sh
# (LIGGGHTS 3.8.0 crashes when reading a mesh with -screen none, hence -screen to a file.)
set -eu
here=$(cd "$(dirname "$0")" && pwd)
# GF_FIXTURE_OUT=DIR writes the files to DIR instead of this folder (used by the regeneration test)
out=${GF_FIXTURE_OUT:-$here}
mkdir -p "$out"
case=oedo3d_walls
# every simulator run, the version probe too, happens in the scratch folder: no simulator log
# lands in the folder the script is run from
work=$(mktemp -d)
version=$(cd "$work" && echo | liggghts -log none -screen /dev/stdout 2>/dev/null | sed -n 's/^LIGGGHTS (Version \(.*\))$/\1/p' | head -n 1)
cp "$here/in.$case" "$work/"
python3 "$here/make_walls.py" "$work"
(cd "$work" && liggghts -in "in.$case" -log "$case.log" -screen screen.txt)
(cd "$work" && python3 "$here/make_expected.py" "$case" "$case.log" "$version")
for f in "$work/$case".*.dump "$work/$case.log"; do
    gzip -n -9 -c "$f" > "$out/$(basename "$f").gz"
done
cp "$work/$case.expected.json" "$work/$case.frames_pressure.txt" "$out/"
# keyword-order probe: the same compute with the keywords in two orders
cp "$here/in.keyword_order" "$work/"
(cd "$work" && liggghts -in in.keyword_order -log ko_a.log -screen ko.txt -var kw "pos id force delta contactPoint" -var out keyword_order_a.dump \
            && liggghts -in in.keyword_order -log ko_b.log -screen ko.txt -var kw "contactPoint delta force id pos" -var out keyword_order_b.dump)
for f in "$work"/keyword_order_?.dump; do gzip -n -9 -c "$f" > "$out/$(basename "$f").gz"; done
rm -rf "$work"
if [ "$out" = "$here" ]; then python3 "$here/check_$case.py" | tail -n 1; fi
