#!/usr/bin/env bash
# Issue 5's table: on the simulated rigs with their default mismatch, sawtooth / sinusoid / block
# of 1.5 mm at periods 5, 10, 15 s: RMS tracking error (mm, last two periods) for PI alone, the
# thesis open loop + PI, Ipopt + PI and Ipopt alone, and the Ipopt schedule's own predicted RMS
# on the model (what the optimiser could reach without mismatch). Usage:
#   scripts/ipopt-tracking.sh [rig ...]        (default: mass bias-spring differential)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
smactl=${SMACTL:-build/bin/smactl}
work=out/ipopt-tracking
mkdir -p "$work"
rigs=("$@")
[ ${#rigs[@]} -eq 0 ] && rigs=(mass bias-spring differential)

rms() {
  awk -F, -v period="$2" '
    /^#/ {next}
    !hdr {for (i = 1; i <= NF; i++) col[$i] = i; hdr = 1; next}
    {t[n] = $1; e[n] = $col["ref_q_mm"] - $col["true_q_mm"]; n++}
    END {t_end = t[n-1]; s = 0; m = 0
         for (i = 0; i < n; i++) if (t[i] > t_end - 2 * period + 1e-9) {s += e[i]^2; m++}
         printf "%.3f", sqrt(s / m)}' "$1"
}
pred_rms() {
  awk -F, -v period="$2" '
    /^#/ {next}
    !hdr {for (i = 1; i <= NF; i++) col[$i] = i; hdr = 1; next}
    {t[n] = $1; e[n] = $col["ref_q_mm"] - $col["pred_q_mm"]; n++}
    END {t_end = t[n-1]; s = 0; m = 0
         for (i = 0; i < n; i++) if (t[i] > t_end - 2 * period + 1e-9) {s += e[i]^2; m++}
         printf "%.3f", sqrt(s / m)}' "$1"
}

echo "| rig | shape | period (s) | PI alone | thesis OL + PI | Ipopt + PI | Ipopt alone | model: thesis OL | model: Ipopt | Ipopt s |"
echo "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|"
for rig in "${rigs[@]}"; do
  case $rig in
    mass | bias-spring) offset=6.0 ;;
    differential) offset=3.8 ;;
  esac
  for shape in sawtooth sinusoid block; do
    for period in 5 10 15; do
      b=$work/$rig-$shape-$period
      "$smactl" trajectory --rig "$rig" --shape "$shape" --amplitude 1.5 --offset "$offset" \
        --period "$period" --duration $((4 * period)) -o "$b-traj.csv" >/dev/null
      "$smactl" schedule --rig "$rig" --trajectory "$b-traj.csv" -o "$b-inv.csv" >/dev/null
      start=$(date +%s.%N)
      "$smactl" schedule --rig "$rig" --method ipopt --trajectory "$b-traj.csv" -o "$b-ipopt.csv" >/dev/null
      secs=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN {printf "%.1f", b - a}')
      for mode in pi ol+pi; do
        "$smactl" simulate --rig "$rig" --schedule "$b-inv.csv" --controller "$mode" -o "$b-inv-$mode.csv" >/dev/null
      done
      for mode in ol ol+pi; do
        "$smactl" simulate --rig "$rig" --schedule "$b-ipopt.csv" --controller "$mode" -o "$b-ipopt-$mode.csv" >/dev/null
      done
      echo "| $rig | $shape | $period | $(rms "$b-inv-pi.csv" "$period") | $(rms "$b-inv-ol+pi.csv" "$period") | $(rms "$b-ipopt-ol+pi.csv" "$period") | $(rms "$b-ipopt-ol.csv" "$period") | $(pred_rms "$b-inv.csv" "$period") | $(pred_rms "$b-ipopt.csv" "$period") | $secs |"
    done
  done
done
