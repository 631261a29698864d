#!/usr/bin/env bash
# Builds the libFuzzer targets (build-fuzz/, clang-14, ASan + UBSan; cmake/sanitize.cmake) and
# runs TARGET (mesh, volume, case, segment, image, a comma-separated list of them, or all) for
# SECONDS each, from
# the seeds in tests/fuzz/corpus/TARGET; new inputs go to build-fuzz/corpus/TARGET, a crashing
# input to build-fuzz/crashes/TARGET/ (keep it in tests/fuzz/regressions/TARGET/: docs/fuzzing.md).
# Exits non-zero on the first crash, leak, timeout (10 s an input) or 2 GB of memory.
# Usage: scripts/fuzz.sh TARGET|all SECONDS [libFuzzer options]
set -euo pipefail
cd "$(dirname "$0")/.."
target=${1:?usage: scripts/fuzz.sh TARGET|all SECONDS [libFuzzer options]}
seconds=${2:?usage: scripts/fuzz.sh TARGET|all SECONDS [libFuzzer options]}
shift 2
all=(mesh volume case segment image)
if [ "$target" = all ]; then targets=("${all[@]}"); else IFS=, read -r -a targets <<< "$target"; fi
for t in "${targets[@]}"; do
  [ -d "tests/fuzz/corpus/$t" ] || { echo "fuzz: no target '$t' (one of: ${all[*]} all)" >&2; exit 2; }
done

bash scripts/install-deps.sh
export CCACHE_BASEDIR="$PWD" CCACHE_NOHASHDIR=1
cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=Release -DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14 \
      -DUSVS_FUZZ=ON -DUSVS_BUILD_TESTS=OFF -DUSVS_BUILD_APPS=OFF -DUSVS_BUILD_BENCH=OFF -DUSVS_BUILD_PYTHON=OFF >/dev/null
cmake --build build-fuzz -j"$(nproc)" --target usvs_fuzz

for t in "${targets[@]}"; do
  mkdir -p "build-fuzz/corpus/$t" "build-fuzz/crashes/$t" "build-fuzz/tmp"
  echo "fuzz: $t for ${seconds} s" >&2
  # The targets' scratch files go under build-fuzz/tmp (a crash leaves its folder there).
  TMPDIR="$PWD/build-fuzz/tmp" "build-fuzz/bin/fuzz_$t" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
    -print_final_stats=1 -artifact_prefix="build-fuzz/crashes/$t/" "$@" \
    "build-fuzz/corpus/$t" "tests/fuzz/corpus/$t" 2> "build-fuzz/fuzz_$t.log" || {
    tail -n 60 "build-fuzz/fuzz_$t.log" >&2
    echo "fuzz: $t failed; the input is in build-fuzz/crashes/$t/ (log: build-fuzz/fuzz_$t.log)" >&2
    exit 1
  }
  # The last status line (executions, coverage) and the final counts.
  grep -E "^#[0-9]+ +DONE|^stat::number_of_executed_units|^stat::peak_rss_mb" "build-fuzz/fuzz_$t.log" >&2 || true
done
