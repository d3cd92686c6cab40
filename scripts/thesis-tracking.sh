#!/usr/bin/env bash
# The tracking experiments of the thesis on the simulated rigs with their default mismatch:
#  - §3.2.2, §3.3.2, §3.4.3 (Figs. 3.11, 3.16, 3.21): mass, bias spring, differential; sawtooth
#    and sinusoid of 1.5 mm at periods 5, 10, 15 s; PI alone, quasi-static open loop + PI (3.10),
#    full open loop + PI (3.5);
#  - §4.7 (Figs. 4.14, 4.17): the finger tip circle 4.12 at T = 20, 60, 100 s and the finger
#    held at 45/45 deg under the spring tip load 4.14-4.15 (T = 10, 20 s); PI vs open loop + PI;
#  - §5.6 (Fig. 5.19): the frame's sphere, cylinder and saddle with sinusoid and sawtooth
#    curvature of 0.2 1/m at 5 and 10 s; open loop alone, PI, open loop + PI.
# RMS of the true output's error over the last two periods (the thesis took the 3rd and 4th
# cycle). Writes docs/results/thesis-tracking.md and prints it; work files go to out/tracking/. The runs use copies of the rig
# files with `safety: temperature: hold` (out/tracking/rigs/), so that a PI whose corrections take
# a wire's estimate past limits.max_temperature_C is held there instead of stopping the run (the
# files' default): with `stop`, the differential's sinusoid at 5 s stopped at 25.7 and 27.8 s, and
# its RMS was that of a truncated run. A run that still stops is marked "stopped T s (kind)".
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
smactl=${SMACTL:-build/bin/smactl}
work=out/tracking
mkdir -p "$work/rigs"
for f in mass bias-spring differential finger frame; do
  { cat "examples/rigs/$f.yaml"; printf '\nsafety:\n  temperature: hold\n'; } > "$work/rigs/$f.yaml"
done

# rms LOG PERIOD SCALE -> RMS of ref_* - true_* over the last two periods, per output, times
# SCALE, space separated in column order; " stopped T s (kind)" after a run a safety policy stopped
rms() {
  awk -F, -v period="$2" -v scale="$3" '
    /^# event:.*action=stop/ {split($0, f, " ")
                             for (i in f) {if (f[i] ~ /^time_s=/) st = substr(f[i], 8); if (f[i] ~ /^kind=/) sk = substr(f[i], 6)}}
    /^#/ {next}
    !hdr {for (i = 1; i <= NF; i++) if ($i ~ /^ref_/) {name = substr($i, 5); r[++k] = i
            for (j = 1; j <= NF; j++) if ($j == "true_" name) tc[k] = j}
          hdr = 1; next}
    {t[n] = $1; for (i = 1; i <= k; i++) e[i, n] = $r[i] - $tc[i]; n++}
    END {t_end = t[n-1]
         for (i = 1; i <= k; i++) {s = 0; m = 0
           for (j = 0; j < n; j++) if (t[j] > t_end - 2 * period + 1e-9) {s += e[i, j]^2; m++}
           printf "%s%.3f", (i > 1 ? " " : ""), scale * sqrt(s / m)}
         if (st != "") printf " stopped %s s (%s)", st, sk}' "$1"
}
# tip_rms LOG PERIOD -> RMS of the tip position error (mm) from the joint angles through 4.2
tip_rms() {
  awk -F, -v period="$2" '
    function tip(p1, p2, c) { return c == 1 ? 77 * sin(p1) + 85 * sin(p1 + p2) : 80 + 77 * cos(p1) + 85 * cos(p1 + p2) }
    /^#/ {next}
    !hdr {for (i = 1; i <= NF; i++) col[$i] = i; hdr = 1; next}
    {t[n] = $1
     rx = tip($col["ref_phi1_rad"], $col["ref_phi2_rad"], 1); ry = tip($col["ref_phi1_rad"], $col["ref_phi2_rad"], 2)
     x = tip($col["true_phi1_rad"], $col["true_phi2_rad"], 1); y = tip($col["true_phi1_rad"], $col["true_phi2_rad"], 2)
     ex[n] = rx - x; ey[n] = ry - y; n++}
    END {t_end = t[n-1]; sx = 0; sy = 0; m = 0
         for (j = 0; j < n; j++) if (t[j] > t_end - 2 * period + 1e-9) {sx += ex[j]^2; sy += ey[j]^2; m++}
         printf "%.2f %.2f", sqrt(sx / m), sqrt(sy / m)}' "$1"
}
# schedules TRAJ BASE [extra schedule args] ; simulate BASE-SCHED MODE LOG
# (rig: a rig file, the hold copies above)
schedule() { "$smactl" schedule --rig "$rig" --trajectory "$1" -o "$2" "${@:3}" >/dev/null; }
simulate() { "$smactl" simulate --rig "$rig" --schedule "$1" --controller "$2" -o "$3" >/dev/null; }

. scripts/results.sh
results_begin docs/results/thesis-tracking.md "The thesis's tracking experiments on the simulated rigs" "$(dirname "$(dirname "$smactl")")"
echo "RMS error of the true output over the last two periods, the rigs with their default mismatch"
echo "(docs/tracking.md explains it)."
echo
echo "### Translational rigs (Figs. 3.11, 3.16, 3.21): RMS position error, mm"
echo
echo "| rig | shape | period (s) | PI alone | quasi-static OL + PI | full OL + PI | PI / full |"
echo "|---|---|---:|---:|---:|---:|---:|"
for name in mass bias-spring differential; do
  rig=$work/rigs/$name.yaml
  case $name in
    mass | bias-spring) offset=6.0 ;;
    differential) offset=3.8 ;;
  esac
  for shape in sawtooth sinusoid; do
    for period in 5 10 15; do
      b=$work/$name-$shape-$period
      "$smactl" trajectory --rig "$name" --shape "$shape" --amplitude 1.5 --offset "$offset" \
        --period "$period" --duration $((4 * period)) -o "$b-traj.csv" >/dev/null
      schedule "$b-traj.csv" "$b-full.csv"
      schedule "$b-traj.csv" "$b-qs.csv" --quasi-static
      simulate "$b-full.csv" pi "$b-log-pi.csv"
      simulate "$b-qs.csv" ol+pi "$b-log-qs.csv"
      simulate "$b-full.csv" ol+pi "$b-log-full.csv"
      pi=$(rms "$b-log-pi.csv" "$period" 1); qs=$(rms "$b-log-qs.csv" "$period" 1)
      full=$(rms "$b-log-full.csv" "$period" 1)
      echo "| $name | $shape | $period | $pi | $qs | $full | $(awk -v a="${pi%% *}" -v b="${full%% *}" 'BEGIN {printf "%.2f", a / b}') |"
    done
  done
done

echo
echo "### Finger (Figs. 4.14, 4.17): RMS joint errors (deg) and tip errors (mm)"
echo
echo "| task | period (s) | PI: phi1, phi2 (deg) | OL + PI: phi1, phi2 (deg) | PI: tip x, y (mm) | OL + PI: tip x, y (mm) |"
echo "|---|---:|---:|---:|---:|---:|"
rig=$work/rigs/finger.yaml
for period in 20 60 100; do
  b=$work/finger-circle-$period
  "$smactl" trajectory --rig finger --shape circle --period "$period" --duration $((3 * period)) -o "$b-traj.csv" >/dev/null
  schedule "$b-traj.csv" "$b.csv"
  simulate "$b.csv" pi "$b-log-pi.csv"; simulate "$b.csv" ol+pi "$b-log-olpi.csv"
  echo "| circle 4.12 | $period | $(rms "$b-log-pi.csv" "$period" 57.29578) | $(rms "$b-log-olpi.csv" "$period" 57.29578) | $(tip_rms "$b-log-pi.csv" "$period") | $(tip_rms "$b-log-olpi.csv" "$period") |"
done
for period in 10 20; do
  b=$work/finger-load-$period
  rig=$work/finger-loaded-$period.yaml
  sed "s/^  damping_ratio: \[0.08, 0.09\].*/&\n  tip_load: {stiffness_N_per_m: 4, rest_length_mm: 50, end_mean_mm: 120, end_amplitude_mm: 4, period_s: $period}/" \
    "$work/rigs/finger.yaml" > "$rig"
  "$smactl" trajectory --rig "$rig" --shape tip-load --period "$period" --duration $((4 * period)) -o "$b-traj.csv" >/dev/null
  schedule "$b-traj.csv" "$b.csv"
  simulate "$b.csv" pi "$b-log-pi.csv"; simulate "$b.csv" ol+pi "$b-log-olpi.csv"
  echo "| tip load 4.14-4.15 | $period | $(rms "$b-log-pi.csv" "$period" 57.29578) | $(rms "$b-log-olpi.csv" "$period" 57.29578) | $(tip_rms "$b-log-pi.csv" "$period") | $(tip_rms "$b-log-olpi.csv" "$period") |"
done

echo
echo "### Frame (Fig. 5.19): RMS curvature error of beams 1-4, 1/m (amplitude 0.2 1/m)"
echo
echo "| shape | waveform | period (s) | OL alone | PI alone | OL + PI |"
echo "|---|---|---:|---:|---:|---:|"
rig=$work/rigs/frame.yaml
for shape in sphere cylinder saddle; do
  for wave in sinusoid sawtooth; do
    for period in 5 10; do
      b=$work/frame-$shape-$wave-$period
      "$smactl" trajectory --rig frame --shape "frame-$shape" --waveform "$wave" --amplitude 0.2 \
        --period "$period" --duration $((4 * period)) -o "$b-traj.csv" >/dev/null
      schedule "$b-traj.csv" "$b.csv"
      simulate "$b.csv" ol "$b-log-ol.csv"; simulate "$b.csv" pi "$b-log-pi.csv"; simulate "$b.csv" ol+pi "$b-log-olpi.csv"
      echo "| $shape | $wave | $period | $(rms "$b-log-ol.csv" "$period" 1) | $(rms "$b-log-pi.csv" "$period" 1) | $(rms "$b-log-olpi.csv" "$period" 1) |"
    done
  done
done
results_end
