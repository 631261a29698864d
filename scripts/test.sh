#!/usr/bin/env bash
# Installs, builds and runs the whole test suite, in the Release tree and under the sanitizers.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
# ctest, then pytest (tests/python) on the module in build/python and the CLI just built;
# `cd build && ctest` runs the same pytest suite as its test `python`.
(cd build && ctest --output-on-failure -j"$(nproc)" -E '^python$')
PYTHONPATH="$PWD/build/python" USVS_CLI="$PWD/build/bin/usvs" /usr/bin/python3 -m pytest -q -p no:cacheprovider tests/python
# The same suite under ASan + UBSan with assertions on (build-asan), then a few seconds of each
# fuzz target (build-fuzz, clang): README "Tests", docs/fuzzing.md.
bash scripts/sanitize.sh
bash scripts/fuzz.sh all 5
