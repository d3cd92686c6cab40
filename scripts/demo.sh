#!/usr/bin/env bash
# The README's first command: installs what is missing, builds, and runs `smactl demo` on the
# built-in thesis rigs: identification from the sample logs, PI tuning, thesis open-loop and Ipopt
# schedules, runs on the simulated rigs (PI alone, thesis open loop + PI, Ipopt + PI) and a report
# with plots in out/demo/report.html (and report.md). Pass --quick for the one-minute subset.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
bash scripts/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build build -j"$(nproc)" --target smactl
build/bin/smactl demo -o out/demo "$@"
echo "open out/demo/report.html (or out/demo/report.md)"
