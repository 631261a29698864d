#!/usr/bin/env bash
# Installs, builds and runs the main job on the bundled phantom.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh --target usvs
build/bin/usvs servo --mesh meshes/four_spheres.ply --start=4,-3,5,15,-10,8 --goal=0,0,0,0,0,0 --out build/main-job
