#!/usr/bin/env bash
# Installs, builds and runs the main job: a registration on the bundled egg phantom (US-US,
# the first of the paper's Table I initial errors), printing its result.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh --target usvs
build/bin/usvs register examples/us-us/pose1.json --out build/main-job
echo "pictures and iterations: build/main-job/"
