#!/usr/bin/env bash
# Installs, builds and runs the whole test suite, in the Release tree and under the sanitizers.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
(cd build && ctest --output-on-failure -j"$(nproc)")
# The same suite under ASan + UBSan with assertions on (build-asan), then a few seconds of each
# fuzz target (build-fuzz, clang): README "Tests", docs/fuzzing.md.
bash scripts/sanitize.sh
bash scripts/fuzz.sh case,segment,image 5
