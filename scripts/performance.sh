#!/usr/bin/env bash
# docs/performance.md's table of every speed figure smactl claims: builds every Google Benchmark
# program of bench/ in Release (build-bench/), runs each (CSV output), times `smactl demo --quick`,
# and writes one Markdown table with the machine it was measured on between the markers
# <!-- performance-table --> ... <!-- /performance-table --> of docs/performance.md.
# Usage: scripts/performance.sh [--min-time 0.5] [--no-write]   (prints the table either way)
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
cmake -S . -B build-bench -DCMAKE_BUILD_TYPE=Release -DSMACTL_BENCH=ON >/dev/null
cmake --build build-bench -j"$(nproc)" >/dev/null
table=$(mktemp)
trap 'rm -f "$table"' EXIT
{
  echo "| program | benchmark | time per iteration | counters |"
  echo "|---|---|---:|---|"
  for prog in build-bench/bench/smactl_bench_*; do
    [ -x "$prog" ] || continue
    name=$(basename "$prog")
    echo "running $name" >&2
    "$prog" --benchmark_min_time="$min_time" --benchmark_format=csv 2>/dev/null | awk -F, -v prog="$name" '
      # Google Benchmark CSV: name,iterations,real_time,cpu_time,time_unit,bytes_per_second,
      # items_per_second,label,error_occurred,error_message[,user counters...]
      !hdr && $1 == "name" { for (i = 1; i <= NF; i++) col[i] = $i; n = NF; hdr = 1; next }
      !hdr { next }
      { gsub(/"/, "", $1); c = ""
        if ($7 != "") c = c sprintf("items/s %.4g; ", $7)
        for (i = 11; i <= n; i++) if ($i != "") c = c sprintf("%s %.4g; ", col[i], $i)
        printf "| %s | %s | %.4g %s | %s |\n", prog, $1, $3, $5, c }'
  done
  start=$(date +%s.%N)
  build-bench/bin/smactl demo --quick -o build-bench/demo-quick >/dev/null
  echo "| smactl | demo --quick (identify, tune, 2 Ipopt schedules, 6 runs, report) | $(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN {printf "%.1f", b - a}') s | |"
  echo
  echo "Machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//'),"
  echo "$(${CXX:-c++} --version | head -n1), Release, load average $(cut -d' ' -f1-3 /proc/loadavg) at the end,"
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
