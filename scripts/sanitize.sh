#!/usr/bin/env bash
# Builds the test suite with AddressSanitizer + UndefinedBehaviorSanitizer and assertions on
# (build-asan/, cmake/sanitize.cmake; no benchmarks, no Python module) and runs it with ctest.
# Any sanitizer finding fails its test. Usage: scripts/sanitize.sh [ctest options]
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
export CCACHE_BASEDIR="$PWD" CCACHE_NOHASHDIR=1  # cache hits across clones, -g1 included
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=Release -DUSVS_SANITIZE=ON -DUSVS_BUILD_BENCH=OFF \
      -DUSVS_BUILD_PYTHON=OFF >/dev/null
cmake --build build-asan -j"$(nproc)"
ctest --test-dir build-asan --output-on-failure -j"$(nproc)" "$@"
