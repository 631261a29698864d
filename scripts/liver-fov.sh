#!/usr/bin/env bash
# An organ larger than the image: CGAL's liver (Debian's libcgal-demo data, not vendored:
# scripts/fetch-liver.sh) meshed by examples/liver/mesh.sh, seen through a convex probe's fan
# (60 degrees, r 20-160 mm) in every plane, registered by VVS and ICP (docs/registration.md):
#  1. examples/liver/pose1..5.json: the paper's Table I initial errors, US-CT style (images
#     sampled from the volume and segmented inside the fan);
#  2. the same errors on ideal data (the mesh sliced at the truth), cases in build/liver/;
#  3. the basin: usvs study on the mesh through the fan, N (default 100) random starts.
# Usage: bash scripts/liver-fov.sh [N]
set -euo pipefail
cd "$(dirname "$0")/.."
usvs=build/bin/usvs
n=${1:-100}
[ -f build/liver_iso50.ply ] || bash examples/liver/mesh.sh >/dev/null
fov='fan:0,-80,30,20,160'
"$usvs" table examples/liver/pose*.json --methods vvs-full,icp --markdown --title "Liver, US-CT style, $fov"

dir=build/liver
mkdir -p "$dir"
truth='[125, 95, 110, 20, -10, 15]'
i=0
while read -r e; do
  i=$((i + 1))
  cat > "$dir/ideal$i.json" <<JSON
{ "preop": { "mesh": "../liver_iso50.ply" },
  "intraop": { "mesh": "../liver_iso50.ply", "probe_pose": $truth },
  "init_error": $e, "truth": $truth,
  "fov": { "US0": "$fov", "US1": "$fov", "US2": "$fov" } }
JSON
done <<'ERRORS'
[-13.25, -1.5, 14.2, -11.5, -6.3, 9.7]
[-20.5, 22.6, 20.5, 8.0, 12.0, 10.3]
[-13.47, 12.6, 13.5, -11.5, -12.0, 9.7]
[4.7, 13.2, -2.5, 89.4, 1.4, 1.2]
[-6.5, 20.8, -14.5, 75.6, -1.0, 38.4]
ERRORS
"$usvs" table "$dir"/ideal*.json --methods vvs-full,icp --markdown --title "Liver, ideal data, $fov"

"$usvs" study --mesh build/liver_iso50.ply --fov "$fov" --n "$n" --t-max 25 --r-max 90 --methods vvs-full,icp \
  --seed 1 --out "$dir/study" --json
