#!/usr/bin/env bash
# An organ larger than the image: CGAL's liver (Debian's libcgal-demo data, not vendored)
# meshed into build/liver/, five cases with the paper's Table I initial errors seen through a
# convex probe's fan (60 degrees, r 20-160 mm), registered by VVS and ICP (docs/registration.md).
set -euo pipefail
cd "$(dirname "$0")/.."
usvs=build/bin/usvs
dir=build/liver
mkdir -p "$dir/cases"
liver=$(bash scripts/fetch-liver.sh)
[ -f "$dir/liver.ply" ] || "$usvs" mesh --volume "$liver" --iso 50 --facet-size 3 --out "$dir/liver.ply" >/dev/null
fov='fan:0,-80,30,20,160'
truth='[125, 95, 110, 20, -10, 15]'
i=0
while read -r e; do
  i=$((i + 1))
  cat > "$dir/cases/liver$i.json" <<JSON
{ "preop": { "mesh": "../liver.ply" },
  "intraop": { "mesh": "../liver.ply", "probe_pose": $truth },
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
"$usvs" table "$dir"/cases/liver*.json --methods vvs-full,icp --markdown --title "Liver, fan $fov"
