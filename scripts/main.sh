#!/usr/bin/env bash
# Installs, builds and runs the main job: a registration on the bundled egg phantom (US-US,
# the first of the paper's Table I initial errors), printing its result.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh --target usvs
# The egg is a body of revolution: its roll about its axis cannot be registered, so the
# status is never `converged` and the exit status is 1 (docs/cli.md); the pose is right up to
# that roll ("pose error without the roll"). Anything else but 0 or 1 is a failure of the job.
status=0
build/bin/usvs register examples/us-us/pose1.json --out build/main-job || status=$?
[ "$status" -le 1 ] || exit "$status"
echo "pictures and iterations: build/main-job/ (they end at the T_reg printed above)"
