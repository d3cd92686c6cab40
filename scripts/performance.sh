#!/usr/bin/env bash
# docs/performance.md's table of every speed figure smactl claims: builds every Google Benchmark
# program of bench/ in Release (build-bench/), runs each (CSV output), times `smactl demo --quick`,
# and writes one Markdown table with the machine it was measured on between the markers
# <!-- performance-table --> ... <!-- /performance-table --> of docs/performance.md.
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
build_type=$(sed -n 's/^CMAKE_BUILD_TYPE:STRING=//p' "$build/CMakeCache.txt")
table=$(mktemp)
trap 'rm -f "$table"' EXIT
{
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
  echo
  echo "Machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//'),"
  echo "$(${CXX:-c++} --version | head -n1), build type $build_type, load average $(cut -d' ' -f1-3 /proc/loadavg) at the end,"
  echo "$(date -u +%Y-%m-%d), commit $(git rev-parse --short HEAD 2>/dev/null || echo '?')$(git diff --quiet 2>/dev/null || echo ' (with uncommitted changes)')."
  echo "A shared virtual machine without real-time guarantees: expect noise of a few percent, more"
  echo "for the runtime's lateness figures."
} > "$table"
cat "$table"
if [ "$write" = 1 ]; then
  doc=docs/performance.md
  awk -v tbl="$table" '
    /<!-- performance-table -->/ { print; while ((getline l < tbl) > 0) print l; skip = 1; next }
    /<!-- \/performance-table -->/ { skip = 0 }
    !skip { print }' "$doc" > "$doc.new" && mv "$doc.new" "$doc"
  echo "wrote the table into $doc" >&2
fi
