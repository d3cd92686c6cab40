#!/usr/bin/env bash
# Builds the Google Benchmark programs of bench/ in Release (build dir build-bench) and runs
# them, printing their output (a quick look; scripts/performance.sh writes the table of every
# benchmark into docs/results/performance.md).
# Extra arguments go to the benchmark program, e.g. scripts/bench.sh --benchmark_filter=Stress
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"

cmake -S . -B build-bench -DCMAKE_BUILD_TYPE=Release -DSMACTL_BENCH=ON >/dev/null
cmake --build build-bench -j"$(nproc)" --target smactl_bench_drivers smactl_bench_plants smactl_bench_identify smactl_bench_identify_thermal

echo "== machine =="
echo "nproc: $(nproc)"
echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//')"
echo "kernel: $(uname -srm)"
echo "compiler: $(${CXX:-c++} --version | head -n1)"
echo "build type: Release"
echo "== bench/bench_drivers (one step = one call, 4096-step history per iteration) =="
build-bench/bench/smactl_bench_drivers --benchmark_min_time=0.5 --benchmark_format=console "$@"
echo "== bench/bench_plants (one iteration = one sample period of the rig; sim_s_per_s = real-time factor) =="
build-bench/bench/smactl_bench_plants --benchmark_min_time=0.5 --benchmark_format=console "$@"
echo "== bench/bench_identify (tensile fit: 3 logs x 2000 samples) =="
build-bench/bench/smactl_bench_identify --benchmark_min_time=0.5 --benchmark_format=console "$@"
echo "== bench/bench_identify_thermal (lumped and beam thermal fits) =="
build-bench/bench/smactl_bench_identify_thermal --benchmark_min_time=0.5 --benchmark_format=console "$@"
