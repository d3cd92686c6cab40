#!/usr/bin/env bash
# Writes the synthetic transient logs of examples/logs/ (docs/identification.md):
#   transient-0.3A.csv, -0.5A.csv, -0.7A.csv   free wire, lumped model 2.39 (exact ZOH) with
#       tau 5.2 s, c 230 K/A^2, theta_inf 23.5 C; at rest 1 s, heated 30 s, cooling to 60 s; 20 Hz
#   beam-transient-0.3A.csv, -0.61A.csv        the built-in beam rig's cross-section FEM
#       (refinement 2, implicit Euler 0.01 s) with Table 5.9 scaled: c_p 2875 J/(kg K) (+15 %),
#       kappa 0.135 W/(m K) (-10 %), H 26.4 W/(m^2 K) (+20 %), theta_inf 22.8 C; top wires heated
#       from 2 s to 152 s, cooling to 300 s; 5 Hz
# Each with Gaussian noise of 0.1 K (mt19937_64 + Box-Muller, seeded; the seeds and the true
# values are in the files' '# ' metadata).
#
# The generator is the test IdentifyThermalSynthetic.ShippedLogsMatchGenerator in
# tests/test_identify_thermal.cpp: with SMACTL_WRITE_SYNTHETIC_TRANSIENTS=1 it writes the files,
# without it it checks that the shipped files are what it generates.
#
# Usage: scripts/make-synthetic-transients.sh [BUILD_DIR]   (default build)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build}
cmake --build "$build" --target smactl_tests -j2 >/dev/null
mkdir -p "$root/examples/logs"
SMACTL_WRITE_SYNTHETIC_TRANSIENTS=1 "$build/tests/smactl_tests" \
  --gtest_filter='IdentifyThermalSynthetic.ShippedLogsMatchGenerator'
