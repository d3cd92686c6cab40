#!/usr/bin/env bash
# The Ipopt schedules' tracking table (docs/results/ipopt-tracking.md): on the simulated rigs with their default mismatch, RMS tracking error over the
# last two periods for PI alone, the thesis open loop + PI, Ipopt + PI (with the PI reference the
# schedule advises, then on the plan and on the reference whatever it advises) and Ipopt alone;
# the thesis open loop's and the Ipopt schedule's own predicted RMS on the model (what the
# optimiser could reach without mismatch); Ipopt + PI with the schedule made for the rig's true
# plant (--fold-mismatch, mass and bias spring: how much of the error is model error); last
# column the Ipopt wall time.
#  - mass, bias-spring, differential, differential-per-wire (examples/rigs/differential-per-wire.yaml:
#    one amplifier per wire, both wires may be heated at once): sawtooth / sinusoid / block of 1.5 mm at periods 5, 10, 15 s,
#    four periods; error in mm;
#  - finger, finger-per-wire (examples/rigs/finger-per-wire.yaml): sinusoids of 0.2 rad on joint 1 and on joint 2 (§4.7.1) and the tip circle 4.12, all
#    at T = 20 s, three periods; error in degrees, RMS over both joints and all samples;
#  - frame: saddle with sawtooth and sinusoid curvature of 0.2 1/m (Table 5.10) at 10 s, three
#    periods; error in 1/m, RMS over all four beams and all samples.
# Usage:
#   scripts/ipopt-tracking.sh [rig ...]   (default: mass bias-spring differential differential-per-wire
#                                          finger finger-per-wire frame)
#   scripts/ipopt-tracking.sh --seeds N [rig ...]   (default: differential differential-per-wire)
#     the differential's mismatch has random parts per wire (tau, c, prestrain, from `seed:`):
#     thesis OL + PI and Ipopt + PI (advised) on the 1.5 mm waves for mismatch seeds 1..N, the
#     same schedules every time (they are made on the nominal model); a table of both RMS per seed
#     and how often Ipopt + PI is worse. The rig files use seed 3.
#   scripts/ipopt-tracking.sh --sensitivity [rig ...]   (default: mass bias-spring)
#     the thermal model's error alone: the sawtooth and sinusoid at 10 s (schedules made on the
#     nominal model) on rig copies whose only mismatch is tau and c scaled by 0.9 ... 1.1; thesis
#     OL + PI and Ipopt + PI on the plan and on the reference.
# IPOPT_FLAGS (environment): more flags for every `smactl schedule --method ipopt`, e.g.
#   IPOPT_FLAGS="--one-step-iterations 6" (docs/design/branch-fixing.md, the one-step model).
# Run over the default rigs and without IPOPT_FLAGS, each mode writes its file in docs/results/
# (ipopt-tracking.md, ipopt-tracking-seeds.md, ipopt-tracking-sensitivity.md) and prints it;
# with a list of rigs or IPOPT_FLAGS it only prints (a study, not the table).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
smactl=${SMACTL:-build/bin/smactl}
work=out/ipopt-tracking
mkdir -p "$work"
seeds=0
sensitivity=0
if [ "${1:-}" = --seeds ]; then
  seeds=$2
  shift 2
  explicit_rigs=$#
  [ $# -eq 0 ] && set -- differential differential-per-wire
fi
if [ "${1:-}" = --sensitivity ]; then
  sensitivity=1
  shift
  explicit_rigs=$#
  [ $# -eq 0 ] && set -- mass bias-spring
fi
rigs=("$@")
explicit_rigs=${explicit_rigs:-${#rigs[@]}}
[ ${#rigs[@]} -eq 0 ] && rigs=(mass bias-spring differential differential-per-wire finger finger-per-wire frame)
. scripts/results.sh
if [ "$explicit_rigs" -gt 0 ] || [ -n "${IPOPT_FLAGS:-}" ]; then RESULTS_WRITE=0; fi
build=$(dirname "$(dirname "$smactl")")

# rms LOG PERIOD KIND SCALE FORMAT -> RMS of ref_* - KIND_* (KIND true or pred) over the last two
# periods, pooled over every output column (both joints, all four beams), times SCALE; a run log's
# final zero-current row (late_us -1, docs/runtime.md) is no tick and left out. A run that
# a safety policy stopped (the rig files' temperature: stop) is marked "stopped T s (kind)": its
# RMS is over the last two periods it ran, not comparable with a whole run (with the rig copies'
# temperature: hold below, none should be).
rms() {
  awk -F, -v period="$2" -v kind="$3" -v scale="$4" -v fmt="$5" '
    /^# event:.*action=stop/ {split($0, f, " ")
                             for (i in f) {if (f[i] ~ /^time_s=/) st = substr(f[i], 8); if (f[i] ~ /^kind=/) sk = substr(f[i], 6)}}
    /^#/ {next}
    !hdr {for (i = 1; i <= NF; i++) {if ($i == "late_us") late = i
            if ($i ~ /^ref_/) {name = substr($i, 5)
            for (j = 1; j <= NF; j++) if ($j == kind "_" name) {k++; r[k] = i; c[k] = j}}}
          hdr = 1; next}
    late && $late < 0 {next}  # a run log final zero-current row: no tick
    {t[n] = $1; for (i = 1; i <= k; i++) e[i, n] = $r[i] - $c[i]; n++}
    END {t_end = t[n-1]; s = 0; m = 0
         for (j = 0; j < n; j++) if (t[j] > t_end - 2 * period + 1e-9)
           for (i = 1; i <= k; i++) {s += e[i, j]^2; m++}
         printf fmt, scale * sqrt(s / m)
         if (st != "") printf " stopped %s s (%s)", st, sk}' "$1"
}
# row RIG LABEL PERIOD BASE SCALE FORMAT: schedules and simulations of BASE-traj.csv, one table row
row() {
  local name=$1 label=$2 period=$3 b=$4 scale=$5 fmt=$6 start secs mode rig=$work/rigs/$1.yaml
  "$smactl" schedule --rig "$rig" --trajectory "$b-traj.csv" -o "$b-inv.csv" >/dev/null
  start=$(date +%s.%N)
  "$smactl" schedule --rig "$rig" --method ipopt ${IPOPT_FLAGS:-} --trajectory "$b-traj.csv" -o "$b-ipopt.csv" >/dev/null
  secs=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN {printf "%.1f", b - a}')
  for mode in pi ol+pi; do
    "$smactl" simulate --rig "$rig" --schedule "$b-inv.csv" --controller "$mode" -o "$b-inv-$mode.csv" >/dev/null
  done
  for mode in ol ol+pi; do
    "$smactl" simulate --rig "$rig" --schedule "$b-ipopt.csv" --controller "$mode" -o "$b-ipopt-$mode.csv" >/dev/null
  done
  # the PI on the reference and on the plan, whatever the schedule advises (--pi-reference auto)
  "$smactl" simulate --rig "$rig" --schedule "$b-ipopt.csv" --pi-reference desired -o "$b-ipopt-ol+pi-ref.csv" >/dev/null
  "$smactl" simulate --rig "$rig" --schedule "$b-ipopt.csv" --pi-reference planned -o "$b-ipopt-ol+pi-plan.csv" >/dev/null
  # a study: Ipopt for the rig's true plant (mismatch folded in; only the deterministic ones)
  local oracle="—"
  case $name in
    mass | bias-spring)
      "$smactl" schedule --rig "$rig" --method ipopt --fold-mismatch --trajectory "$b-traj.csv" -o "$b-oracle.csv" >/dev/null
      "$smactl" simulate --rig "$rig" --schedule "$b-oracle.csv" -o "$b-oracle-ol+pi.csv" >/dev/null
      oracle=$(rms "$b-oracle-ol+pi.csv" "$period" true "$scale" "$fmt") ;;
  esac
  local advice
  advice=$(sed -n 's/^# pi_reference: //p' "$b-ipopt.csv")
  echo "| $name | $label | $period | $(rms "$b-inv-pi.csv" "$period" true "$scale" "$fmt") | $(rms "$b-inv-ol+pi.csv" "$period" true "$scale" "$fmt") | $(rms "$b-ipopt-ol+pi.csv" "$period" true "$scale" "$fmt") ($advice) | $(rms "$b-ipopt-ol+pi-plan.csv" "$period" true "$scale" "$fmt") | $(rms "$b-ipopt-ol+pi-ref.csv" "$period" true "$scale" "$fmt") | $(rms "$b-ipopt-ol.csv" "$period" true "$scale" "$fmt") | $(rms "$b-inv.csv" "$period" pred "$scale" "$fmt") | $(rms "$b-ipopt.csv" "$period" pred "$scale" "$fmt") | $oracle | $secs |"
}

# The rig files with `safety: temperature: hold`: a run whose PI would take a wire's estimate past
# limits.max_temperature_C is held at the limit instead of stopped (the files' default), so that
# every run is whole and the rows compare (docs/runtime.md, Safety; docs/ipopt.md).
mkdir -p "$work/rigs"
for f in mass bias-spring differential differential-per-wire finger finger-per-wire frame; do
  { cat "examples/rigs/$f.yaml"; printf '\nsafety:\n  temperature: hold\n'; } > "$work/rigs/$f.yaml"
done
# seed_row RIG LABEL PERIOD BASE: the seeds table's row for BASE-traj.csv
seed_row() {
  local name=$1 label=$2 period=$3 b=$4 rig=$work/rigs/$1.yaml n worse=0 inv ip sum_inv=0 sum_ip=0 cells=""
  "$smactl" schedule --rig "$rig" --trajectory "$b-traj.csv" -o "$b-seeds-inv.csv" >/dev/null
  "$smactl" schedule --rig "$rig" --method ipopt ${IPOPT_FLAGS:-} --trajectory "$b-traj.csv" -o "$b-seeds-ipopt.csv" >/dev/null
  for ((n = 1; n <= seeds; n++)); do
    sed "s/^  seed: .*/  seed: $n/" "$rig" > "$work/rigs/$name-seed.yaml"
    "$smactl" simulate --rig "$work/rigs/$name-seed.yaml" --schedule "$b-seeds-inv.csv" --controller ol+pi -o "$b-seed-inv.csv" >/dev/null
    "$smactl" simulate --rig "$work/rigs/$name-seed.yaml" --schedule "$b-seeds-ipopt.csv" --controller ol+pi -o "$b-seed-ipopt.csv" >/dev/null
    inv=$(rms "$b-seed-inv.csv" "$period" true 1 %.3f)
    ip=$(rms "$b-seed-ipopt.csv" "$period" true 1 %.3f)
    cells="$cells $inv / $ip |"
    worse=$(awk -v a="$inv" -v b="$ip" -v w="$worse" 'BEGIN {print w + (b > a)}')
    sum_inv=$(awk -v s="$sum_inv" -v a="$inv" 'BEGIN {print s + a}')
    sum_ip=$(awk -v s="$sum_ip" -v a="$ip" 'BEGIN {print s + a}')
  done
  echo "| $name | $label | $period |$cells $(awk -v a="$sum_inv" -v n="$seeds" 'BEGIN {printf "%.3f", a / n}') / $(awk -v a="$sum_ip" -v n="$seeds" 'BEGIN {printf "%.3f", a / n}') | $worse of $seeds |"
}

if [ "$sensitivity" -eq 1 ]; then
  results_args="--sensitivity"
  results_begin docs/results/ipopt-tracking-sensitivity.md "Ipopt schedules: sensitivity to the thermal model's error" "$build"
  echo "Schedules made on the nominal model, run on rig copies whose only mismatch is tau and c"
  echo "scaled; RMS error (mm) over the last two periods."
  echo
  echo "| rig | shape | period (s) | tau scale | c scale | thesis OL + PI | Ipopt + PI on the plan | Ipopt + PI on the reference |"
  echo "|---|---|---:|---:|---:|---:|---:|---:|"
  for rig in "${rigs[@]}"; do
    case $rig in
      mass | bias-spring) ;;
      *) echo "--sensitivity: mass or bias-spring (one lumped wire), not $rig" >&2; exit 2 ;;
    esac
    for shape in sawtooth sinusoid; do
      period=10
      b=$work/$rig-$shape-$period
      "$smactl" trajectory --rig "$rig" --shape "$shape" --amplitude 1.5 --offset 6.0 \
        --period "$period" --duration $((4 * period)) -o "$b-traj.csv" >/dev/null
      "$smactl" schedule --rig "$work/rigs/$rig.yaml" --trajectory "$b-traj.csv" -o "$b-sens-inv.csv" >/dev/null
      "$smactl" schedule --rig "$work/rigs/$rig.yaml" --method ipopt ${IPOPT_FLAGS:-} --trajectory "$b-traj.csv" \
        -o "$b-sens-ipopt.csv" >/dev/null
      for tau in 0.9 0.95 1.05 1.1; do
        for c in 0.9 0.95 1.05 1.1; do
          # the rig copy with its mismatch section replaced by the two scales alone
          awk -v tau="$tau" -v c="$c" '/^mismatch:/ {skip = 1; print; print "  tau_scale: " tau; print "  c_scale: " c; next}
                                       skip && /^[^ #]/ {skip = 0} !skip' "$work/rigs/$rig.yaml" > "$work/rigs/$rig-sens.yaml"
          "$smactl" simulate --rig "$work/rigs/$rig-sens.yaml" --schedule "$b-sens-inv.csv" --controller ol+pi \
            -o "$b-sens-inv-ol+pi.csv" >/dev/null
          "$smactl" simulate --rig "$work/rigs/$rig-sens.yaml" --schedule "$b-sens-ipopt.csv" --pi-reference planned \
            -o "$b-sens-plan.csv" >/dev/null
          "$smactl" simulate --rig "$work/rigs/$rig-sens.yaml" --schedule "$b-sens-ipopt.csv" --pi-reference desired \
            -o "$b-sens-ref.csv" >/dev/null
          echo "| $rig | $shape | $period | $tau | $c | $(rms "$b-sens-inv-ol+pi.csv" "$period" true 1 %.3f) | $(rms "$b-sens-plan.csv" "$period" true 1 %.3f) | $(rms "$b-sens-ref.csv" "$period" true 1 %.3f) |"
        done
      done
    done
  done
  results_end
  exit 0
fi

if [ "$seeds" -gt 0 ]; then
  results_args="--seeds $seeds"
  results_begin docs/results/ipopt-tracking-seeds.md "Ipopt schedules: the differential's mismatch seeds" "$build"
  echo "Thesis OL + PI / Ipopt + PI (advised PI reference), RMS error (mm) over the last two periods,"
  echo "the same schedules on mismatch seeds 1..$seeds (the rig files use seed 3)."
  echo
  header="| rig | shape | period (s) |"
  rule="|---|---|---:|"
  for ((n = 1; n <= seeds; n++)); do header="$header seed $n: thesis OL + PI / Ipopt + PI |"; rule="$rule---:|"; done
  echo "$header mean | Ipopt + PI worse |"
  echo "$rule---:|---:|"
  for rig in "${rigs[@]}"; do
    case $rig in
      differential | differential-per-wire) ;;
      *) echo "--seeds: differential or differential-per-wire (the other rigs' mismatches have no random parts), not $rig" >&2; exit 2 ;;
    esac
    for shape in sawtooth sinusoid block; do
      for period in 5 10 15; do
        b=$work/$rig-$shape-$period
        "$smactl" trajectory --rig differential --shape "$shape" --amplitude 1.5 --offset 3.8 \
          --period "$period" --duration $((4 * period)) -o "$b-traj.csv" >/dev/null
        seed_row "$rig" "$shape" "$period" "$b"
      done
    done
  done
  results_end
  exit 0
fi

results_begin docs/results/ipopt-tracking.md "Ipopt schedules: tracking on the simulated rigs" "$build"
echo "RMS tracking error over the last two periods on the simulated rigs with their default"
echo "mismatch (mm; finger: degrees over both joints; frame: 1/m over the four beams). Columns: docs/ipopt.md."
echo

echo "| rig | shape | period (s) | PI alone | thesis OL + PI | Ipopt + PI (advised PI reference) | Ipopt + PI on the plan | Ipopt + PI on the reference | Ipopt alone | model: thesis OL | model: Ipopt | Ipopt for the true plant + PI | Ipopt s |"
echo "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
for rig in "${rigs[@]}"; do
  case $rig in
    mass | bias-spring | differential | differential-per-wire)
      [ "${rig%-per-wire}" = differential ] && offset=3.8 || offset=6.0
      for shape in sawtooth sinusoid block; do
        for period in 5 10 15; do
          b=$work/$rig-$shape-$period
          "$smactl" trajectory --rig "${rig%-per-wire}" --shape "$shape" --amplitude 1.5 --offset "$offset" \
            --period "$period" --duration $((4 * period)) -o "$b-traj.csv" >/dev/null
          row "$rig" "$shape" "$period" "$b" 1 %.3f
        done
      done ;;
    finger | finger-per-wire)  # errors in degrees
      period=20
      for joint in phi1 phi2; do
        b=$work/$rig-$joint-sinusoid-$period
        "$smactl" trajectory --rig finger --shape sinusoid --output-column "${joint}_rad" --amplitude 0.2 \
          --period "$period" --duration $((3 * period)) -o "$b-traj.csv" >/dev/null
        row "$rig" "$joint sinusoid 0.2 rad" "$period" "$b" 57.29578 %.3f
      done
      b=$work/$rig-circle-$period
      "$smactl" trajectory --rig finger --shape circle --period "$period" --duration $((3 * period)) \
        -o "$b-traj.csv" >/dev/null
      row "$rig" "tip circle 4.12" "$period" "$b" 57.29578 %.3f ;;
    frame)  # errors in 1/m
      period=10
      for wave in saddle-sawtooth saddle-sinusoid; do
        b=$work/frame-$wave-$period
        "$smactl" trajectory --rig frame --shape "frame-${wave%-*}" --waveform "${wave#*-}" --amplitude 0.2 \
          --period "$period" --duration $((3 * period)) -o "$b-traj.csv" >/dev/null
        row frame "${wave%-*} ${wave#*-} 0.2 1/m" "$period" "$b" 1 %.4f
      done ;;
    *) echo "unknown rig $rig (mass, bias-spring, differential, differential-per-wire, finger, finger-per-wire, frame)" >&2; exit 2 ;;
  esac
done
results_end
