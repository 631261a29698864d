#!/usr/bin/env bash
# CGAL's labelled liver image (438 x 353 x 165 voxels, values 0/84/85/127/255): fetched into
# build/data/ by scripts/fetch-liver.sh, meshed at default settings into build/.
set -euo pipefail
cd "$(dirname "$0")/../.."
liver=$(bash scripts/fetch-liver.sh)
build/bin/usvs mesh --volume "$liver" --iso 50 --out build/liver_iso50.ply
build/bin/usvs mesh --volume "$liver" --label 127 --out build/liver_label127.ply
