#!/usr/bin/env bash
# Meshing benchmarks of docs/benchmarks.md: `usvs mesh` at default settings on real volumes
# (CGAL's labelled liver, fetched by scripts/fetch-liver.sh; the freehand spine ultrasound
# volume of volumes/), wall time and peak memory (GNU time), faces, pieces and the distance
# to the iso-surface from the JSON. Expects build/bin/usvs (scripts/build.sh --target usvs).
set -euo pipefail
cd "$(dirname "$0")/.."
liver=$(bash scripts/fetch-liver.sh)
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
run() {  # name args...
  local name="$1"
  shift
  /usr/bin/time -f "%e %M" -o "$out/time" build/bin/usvs mesh "$@" --out "$out/m.ply" --json > "$out/j.json" 2> "$out/err"
  read -r s kb < "$out/time"
  python3 - "$name" "$s" "$kb" "$out/j.json" <<'PY'
import json, sys
name, s, kb, path = sys.argv[1], float(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
j = json.load(open(path))
f, p = j["fidelity"], j["pieces_report"]
print(f"| {name} | {s:.2f} s | {kb / 1024:.0f} MB | {j['faces']} | {p['found']} / {p['kept']} | "
      f"{f['vertices']['mean_mm']:.4f} / {f['vertices']['max_mm']:.4f} | {f['centroids']['mean_mm']:.3f} / {f['centroids']['max_mm']:.3f} | {f['voxel_mm']:.3g} |")
PY
}
echo "| volume, settings | wall time | peak memory | faces | pieces found / kept | vertex distance mean / max (mm) | centroid distance mean / max (mm) | voxel (mm) |"
echo "|---|---:|---:|---:|---:|---:|---:|---:|"
run "liver --iso 50" --volume "$liver" --iso 50
run "liver --label 127" --volume "$liver" --label 127
run "liver --iso 100" --volume "$liver" --iso 100
run "plus_spine --iso 104" --volume volumes/plus_spine.mha --iso 104
run "plus_spine --iso 100" --volume volumes/plus_spine.mha --iso 100
run "plus_spine --iso 100.5" --volume volumes/plus_spine.mha --iso 100.5
run "egg_ct --iso 70" --volume volumes/egg_ct.mha --iso 70
