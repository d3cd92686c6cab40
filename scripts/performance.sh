#!/usr/bin/env bash
# Every speed figure smactl claims, in one table: builds every Google Benchmark program of bench/
# in Release (build-bench/), runs each, times `smactl demo --quick`, and writes
# docs/results/performance.md (docs/performance.md says what each benchmark measures).
# Usage: scripts/performance.sh [--min-time 0.5] [--no-write]   (prints the table either way)
#        BUILD=dir scripts/performance.sh   uses an existing build directory as it is (its build
#        type goes into the table) instead of configuring and building build-bench/ in Release.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
min_time=0.5 write=1
while [ $# -gt 0 ]; do
  case $1 in
    --min-time) min_time=$2; shift 2 ;;
    --no-write) write=0; shift ;;
    *) echo "usage: scripts/performance.sh [--min-time S] [--no-write]" >&2; exit 2 ;;
  esac
done
build=${BUILD:-}
if [ -z "$build" ]; then
  build=build-bench
  cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=Release -DSMACTL_BENCH=ON >/dev/null
  cmake --build "$build" -j"$(nproc)" >/dev/null
fi
. scripts/results.sh
[ "$write" = 1 ] || RESULTS_WRITE=0
[ "$min_time" = 0.5 ] || results_args="--min-time $min_time"
results_begin docs/results/performance.md "Speed of every benchmark" "$build"
{
  echo "Wall time per iteration (Google Benchmark's CPU column counts the main thread only)."
  echo "A shared virtual machine without real-time guarantees gives noise of a few percent, more"
  echo "for the runtime's lateness figures; run it on a quiet machine."
  echo
  echo "| program | benchmark | wall time per iteration | counters |"
  echo "|---|---|---:|---|"
  for prog in "$build"/bench/smactl_bench_*; do
    [ -x "$prog" ] || continue
    name=$(basename "$prog")
    echo "running $name" >&2
    # console format (the CSV reporter refuses benchmarks whose counters differ): name, real
    # time, unit, CPU time, unit, iterations, then the counters as key=value
    "$prog" --benchmark_min_time="$min_time" --benchmark_format=console --benchmark_color=false \
        2>/dev/null | awk -v prog="$name" '
      NF >= 6 && $3 ~ /^(ns|us|ms|s)$/ && $5 ~ /^(ns|us|ms|s)$/ {
        c = ""; for (i = 7; i <= NF; i++) c = c $i " "
        printf "| %s | %s | %s %s (CPU %s %s) | %s |\n", prog, $1, $2, $3, $4, $5, c }'
  done
  start=$(date +%s.%N)
  "$build"/bin/smactl demo --quick -o "$build"/demo-quick >/dev/null
  echo "| smactl | demo --quick (identify, tune, 2 Ipopt schedules, 6 runs, report) | $(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN {printf "%.1f", b - a}') s | |"
}
results_end
