#!/usr/bin/env bash
# The benchmarks of docs/benchmarks.md: builds, runs the Google Benchmark suite (sections,
# servo iterations, registrations against PCL's ICP, preparation, volume to mesh) pinned to
# one core, then the peak memory of a whole `usvs servo` run (load, prepare, servo) per mesh
# size. Arguments go to usvs_bench, e.g. --benchmark_filter=Registration.
# USVS_BENCH_CPU picks the core (default 0; on a shared virtual machine the cores may differ).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh --target usvs_bench usvs
cpu="${USVS_BENCH_CPU:-0}"
lscpu | grep -E "Model name|^CPU\(s\)" || true
taskset -c "$cpu" build/bin/usvs_bench --benchmark_min_time=0.3 --benchmark_repetitions=5 \
    --benchmark_enable_random_interleaving=true --benchmark_report_aggregates_only=true "$@"

echo "peak memory of usvs servo (load + prepare + servo), blob meshes:"
mkdir -p build/bench
for n in 22 71 224; do
  mesh="build/bench/blob_$n.ply"
  [ -f "$mesh" ] || build/bin/usvs phantom --kind blob --resolution "$n" --out "$mesh" >/dev/null
  taskset -c "$cpu" build/bin/usvs servo --mesh "$mesh" --start 2,-1.5,1.5,4,-3,6 --goal 0,0,0,0,0,0 --json 2>/dev/null |
    grep -oE '"(faces|prepare_ms|ms_per_iteration|peak_rss_mb)": [0-9.e+-]+' | tr '\n' ' '
  echo
done

echo "usvs mesh on real volumes (docs/benchmarks.md, meshing):"
bash scripts/bench-mesh.sh
