#!/usr/bin/env bash
# The README's test command: installs what is missing, builds with warnings as errors, runs the
# whole test suite, then builds and runs it again with AddressSanitizer + UndefinedBehaviorSanitizer.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
bash scripts/install-deps.sh
jobs=$(nproc)
# Both builds together take about 1.3 GB (3.2 GB before -gz and the ASan build's -g1).
free_mb() { df -Pm "$root" | awk 'NR == 2 { print $4 }'; }
echo "test: $(free_mb) MB free on $(df -P "$root" | awk 'NR == 2 { print $6 }')"
mb=$(free_mb || true)
if [ -n "$mb" ] && [ "$mb" -lt 1500 ]; then
  echo "test: warning: under 1500 MB free; the two builds may run out of disk" >&2
fi

echo "== build (RelWithDebInfo, -Werror) =="
cmake -S . -B build -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSMACTL_WERROR=ON >/dev/null
cmake --build build -j"$jobs"
echo "== tests =="
(cd build && ctest --output-on-failure -j"$jobs")

echo "== build (ASan + UBSan) == ($(free_mb) MB free)"
# -O1, as the sanitizers' authors advise: the suite runs in 174 s instead of 342-590 s at -O0.
# -g1 (line tables) is what the sanitizers' stack traces need: 0.7 GB instead of 1.8 GB.
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="-O1 -g1" -DSMACTL_WERROR=ON \
  -DSMACTL_SANITIZE=ON -DSMACTL_BENCH=OFF >/dev/null
cmake --build build-asan -j"$jobs"
echo "== tests under ASan + UBSan =="
(cd build-asan && ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --output-on-failure -j"$jobs")
