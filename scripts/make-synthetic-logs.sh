#!/usr/bin/env bash
# Writes the synthetic tensile logs of examples/logs/ (docs/identification.md): `smactl model eval` walks a
# strain history at a constant temperature through the known material
# examples/materials/niti-synthetic.yaml (not the default), and awk adds seeded Gaussian noise of
# 2 MPa (Box-Muller on awk's rand(); the shipped files came from mawk/gawk as installed here, so
# a rerun elsewhere may differ in the noise draws, not in their size).
#
# Each log: time_s (0.05 s steps), strain, stress_MPa, temperature_C; 2000 samples: 1000 loading
# from the strain of zero stress in austenite to 6 %, 1000 unloading to where the stress returns
# to zero (pseudoelastic at 45-75 C, shape-memory with residual strain at 22 C).
# Fitted: 22, 45, 75 C. Held out: 60 C.
#
# Usage: scripts/make-synthetic-logs.sh [SMACTL_BINARY]   (default build/bin/smactl)
# MATERIAL=path and OUT=dir override the material and the output directory (the demo's logs of
# the thesis rigs' own wire: MATERIAL=examples/materials/niti-default.yaml OUT=examples/logs/rig-wire).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
smactl=${1:-$root/build/bin/smactl}
material=${MATERIAL:-$root/examples/materials/niti-synthetic.yaml}
material_name=$(basename "$material" .yaml)
out=${OUT:-$root/examples/logs}
noise_MPa=2
samples=2000
peak=0.06
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$out"

"$smactl" material check "$material" >/dev/null

for T in 22 45 60 75; do
  # Pass 1: a dense cycle -0.01 -> peak -> -0.01 to find where the stress crosses zero.
  awk -v T="$T" -v peak="$peak" 'BEGIN {
    print "strain,temperature_C"; n = 700
    for (i = 0; i <= n; i++) printf "%.9g,%s\n", -0.01 + (peak + 0.01) * i / n, T
    for (i = n - 1; i >= 0; i--) printf "%.9g,%s\n", -0.01 + (peak + 0.01) * i / n, T
  }' > "$tmp/dense.csv"
  "$smactl" model eval --material "$material" --input "$tmp/dense.csv" -o "$tmp/dense-out.csv" >/dev/null
  read -r e_start e_end < <(awk -F, -v peak="$peak" '
    /^#/ { next }
    !header { for (j = 1; j <= NF; j++) col[$j] = j; header = 1; next }
    { e = $col["strain"]; p = $col["stress_MPa"] }
    !loaded && !found_start && p >= 0 { s = (prev_p < 0 && NR > 1) ? prev_e + (e - prev_e) * (0 - prev_p) / (p - prev_p) : e; found_start = 1 }
    e >= peak - 1e-12 { loaded = 1 }
    loaded && e < peak && !found_end && p <= 0 { x = prev_e + (e - prev_e) * (0 - prev_p) / (p - prev_p); found_end = 1 }
    { prev_e = e; prev_p = p }
    END { printf "%.9g %.9g\n", s, x }' "$tmp/dense-out.csv")
  # Pass 2: the log's history.
  awk -v T="$T" -v a="$e_start" -v b="$e_end" -v peak="$peak" -v n="$samples" 'BEGIN {
    print "strain,temperature_C"; h = n / 2
    for (i = 0; i < h; i++) printf "%.9g,%s\n", a + (peak - a) * i / (h - 1), T
    for (i = 1; i <= h; i++) printf "%.9g,%s\n", peak + (b - peak) * i / h, T
  }' > "$tmp/history.csv"
  "$smactl" model eval --material "$material" --input "$tmp/history.csv" -o "$tmp/out.csv" >/dev/null
  awk -F, -v T="$T" -v sigma="$noise_MPa" -v seed="$T" -v mat="$material_name" '
    BEGIN { srand(seed); pi = atan2(0, -1)
            print "# source: synthetic, scripts/make-synthetic-logs.sh (smactl model eval + awk noise)"
            print "# material: " mat " (examples/materials/" mat ".yaml)"
            print "# noise: Gaussian, sigma " sigma " MPa on stress_MPa, seed " seed
            print "# initial_m: 0"
            print "time_s,strain,stress_MPa,temperature_C" }
    /^#/ { next }
    !header { for (j = 1; j <= NF; j++) col[$j] = j; header = 1; next }
    { do { u1 = rand() } while (u1 <= 0); u2 = rand()
      z = sqrt(-2 * log(u1)) * cos(2 * pi * u2)
      printf "%.2f,%.9g,%.6f,%s\n", i * 0.05, $col["strain"], $col["stress_MPa"] + sigma * z, T; i++ }
  ' "$tmp/out.csv" > "$out/tensile-${T}C.csv"
  echo "wrote $out/tensile-${T}C.csv ($samples samples, strain $e_start -> $peak -> $e_end)"
done
