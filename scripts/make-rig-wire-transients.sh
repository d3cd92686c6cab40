#!/usr/bin/env bash
# Writes the heating transients of the thesis rigs' own wire for `smactl demo`
# (examples/logs/rig-wire/transient-*.csv): the lumped model 2.39 with the mass rig's Table 3.3
# values tau 4.0 s, c 250 K/A^2, theta_inf 22 C, exact zero-order hold (the current of a row held
# until the next); at rest 1 s, heated 30 s, cooling to 60 s; 20 Hz; Gaussian noise 0.1 K
# (awk Box-Muller, seeded per file). The tensile logs beside them come from
#   MATERIAL=examples/materials/niti-default.yaml OUT=examples/logs/rig-wire scripts/make-synthetic-logs.sh
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=${OUT:-$root/examples/logs/rig-wire}
mkdir -p "$out"
tau=4.0 c=250 ambient=22 sigma=0.1
seed=11
for I in 0.3 0.4 0.5; do
  awk -v I="$I" -v tau="$tau" -v c="$c" -v amb="$ambient" -v sigma="$sigma" -v seed="$seed" 'BEGIN {
    srand(seed); pi = atan2(0, -1); dt = 0.05; a = exp(-dt / tau); th = amb
    print "# what: synthetic wire transient, " I " A from 1 s to 31 s, then cooling"
    print "# generator: scripts/make-rig-wire-transients.sh (awk)"
    print "# model: lumped 2.39, exact zero-order hold, current of a row held until the next"
    print "# true_tau_s: " tau; print "# true_c_K_per_A2: " c; print "# true_ambient_C: " amb
    print "# noise_sigma_K: " sigma; print "# seed: " seed
    print "time_s,current_A,temperature_C"
    for (k = 0; k <= 1200; k++) {
      t = k * dt; cur = (t >= 1 - 1e-9 && t < 31 - 1e-9) ? I : 0
      do { u1 = rand() } while (u1 <= 0); u2 = rand()
      z = sqrt(-2 * log(u1)) * cos(2 * pi * u2)
      printf "%.2f,%s,%.4f\n", t, cur, th + sigma * z
      ss = amb + c * cur * cur; th = ss + (th - ss) * a
    }
  }' > "$out/transient-${I}A.csv"
  echo "wrote $out/transient-${I}A.csv"
  seed=$((seed + 1))
done
