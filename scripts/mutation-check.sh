#!/usr/bin/env bash
# Mutation check: applies each of a listed set of one-line mutations (plausible bugs in the model,
# the PI, the limits, the fits) to a copy of the tree, one at a time, rebuilds incrementally the
# test binaries that cover the mutated code, runs them and reports per mutation whether a test
# failed (caught) or none did (survived), and which tests failed. Writes
# docs/results/mutation-check.md (the machine, the build, the run time).
#
#   scripts/mutation-check.sh [--only ID[,ID..]] [--full] [--jobs N] [--tree DIR] [--build DIR]
#                             [--deadline EPOCH_S] [--no-write]
#
# --only      run these mutations (IDs of the table below), e.g. --only M1,M8
# --full      run every test binary in full for every mutation (default: the suites that cover the
#             mutated code, see FILTER below: far shorter on a small machine)
# --tree/--build  where the copy of the tree and its build go (default: mutation/src and
#             mutation/build next to the repository, kept between runs so that a rerun is
#             incremental; with ccache a build dir next to the repository's own build reuses
#             its cache when the relative layout matches)
# --deadline  skip the mutations not started by this time (seconds since the epoch)
# --report-from LOG  build and run nothing: write docs/results/mutation-check.md from the console
#             output LOG of runs (e.g. an interrupted one and a rerun with --only, concatenated;
#             a mutation's last result counts; the mutations not finished marked so)
# --no-write  print only, do not write docs/results/mutation-check.md (with --only, the rows of
#             those mutations are replaced in the existing file)
#
# Each mutation replaces one exact line fragment in one file; the script stops with an error when
# the fragment is not found exactly once (the code moved: update the table). The copy is restored
# from the repository after each mutation. A mutant that does not compile is reported as such.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"

only="" full=0 jobs=2 tree="" build="" deadline=0 write=1 report_from=""
while [[ $# -gt 0 ]]; do
  case "$1" in
    --only) only="$2"; shift 2 ;;
    --full) full=1; shift ;;
    --jobs) jobs="$2"; shift 2 ;;
    --tree) tree="$2"; shift 2 ;;
    --build) build="$2"; shift 2 ;;
    --deadline) deadline="$2"; shift 2 ;;
    --no-write) write=0; shift ;;
    --report-from) report_from="$2"; shift 2 ;;
    *) echo "mutation-check: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
tree=${tree:-$(dirname "$root")/mutation/src}
build=${build:-$(dirname "$root")/mutation/build}

# ID | file | exact fragment | replacement | test binary | suites (gtest filter) | what it breaks
# Fields are separated by ' | '; fragments must not contain that separator. Run in this order:
# the mutations of widely included headers (constitutive.hpp, wire.hpp) rebuild most of the
# tree and come last.
read -r -d '' MUTATIONS <<'EOF' || true
M9 | runtime/src/loop.cpp | u = pi_[c].update(pi_ref, y_good_[out], u_ol_[c], lo, hi); | u = pi_[c].update(pi_ref, y_good_[out], u_ol_[c], lo, std::min(rate_room_A2(2 * c), sus_room)); | smactl_runtime_tests | PiAntiWindup.*:PiCurrentLimit.*:RuntimeLoop.* | loop: I_max^2 removed from the sample's upper limit on the PI path
M8 | runtime/include/smactl/runtime/pi.hpp | const bool winding = (high && s * e > 0) || (low && s * e < 0); | const bool winding = high && s * e > 0; (void)low; | smactl_runtime_tests | PiAntiWindup.*:PiCurrentLimit.*:RuntimeLoop.* | PI anti-windup only at the upper limit
M10 | runtime/src/loop.cpp | if (daq.state() == DaqState::active) daq.stop(); | /* the final daq.stop() removed */ | smactl_runtime_tests | RuntimeLoop.*:RuntimeDaq.*:RuntimeSim*.*:*Fault*.* | loop: the final daq.stop() removed
M6 | models/src/plant.cpp | damping_[j] = 2.0 * fp.damping_ratio[j] * std::sqrt | damping_[j] = fp.damping_ratio[j] * std::sqrt | smactl_tests | MotionLoad.*:FingerRig.*:FingerDynamics.* | finger damping 2 zeta sqrt(KM) -> zeta sqrt(KM)
M11 | optimizer/src/ipopt_schedule.cpp | gu[rate_row(w, k)] = p_.rate_max * p_.dt - (shift(k + 1) - shift(k)); | gu[rate_row(w, k)] = kInf; | smactl_tests | IpoptSchedule.RespectsEveryLimit*:IpoptSchedule.TighterLimits*:IpoptSchedule.ATighterCurrentLimit*:IpoptSchedule.FrameKeepsEveryLimit | Ipopt NLP: heating-rate bound removed
M4 | models/src/plant.cpp | return {s[0] - rig_.damping_N_s_per_m * v[0], 0}; | (void)v; return {s[0], 0}; | smactl_tests | MotionLoad.*:MassRig.*:Resonances.* | mass rig: damping removed from dynamic_load
M5 | models/src/plant.cpp | return bending_stiffness_N_m2_ * psi - 2.0 * d * (et->force_N - eb->force_N); | return bending_stiffness_N_m2_ * psi - d * (et->force_N - eb->force_N); | smactl_tests | BeamRig.*:FrameRig.* | beam moment balance 5.33: 2 d -> d
M7 | optimizer/src/inverse_model.cpp | r.state.theta_C + theta_dot * dt, dt); | r.state.theta_C - theta_dot * dt, dt); | smactl_tests | InverseModel.* | inverse model: theta_d + theta_dot dt -> theta_d - theta_dot dt
M12 | identify/src/tensile.cpp | problem.AddParameterBlock(xs.data(), kBlock); | problem.AddParameterBlock(xs.data(), kBlock); problem.SetParameterBlockConstant(xs.data()); | smactl_tests | IdentifyTensile.*:TensileLog.* | tensile fit: temperature slopes held constant
M13 | identify/src/thermal.cpp | problem.AddResidualBlock(cost, nullptr, x.data(), &theta0[l]); | problem.AddResidualBlock(cost, nullptr, x.data(), &theta0[l]); problem.SetParameterBlockConstant(&theta0[l]); | smactl_tests | IdentifyThermalLumped.*:IdentifyThermalSynthetic.*:IdentifyThermalLogs.* | thermal fit: each log's initial temperature pinned
M1 | models/include/smactl/models/constitutive.hpp | d.p_theta = at.dp_dtheta[0] + at.dp_dtheta[1] * s.xi | d.p_theta = at.dp_dtheta[0] - at.dp_dtheta[1] * s.xi | smactl_tests | */ModelProperty.*:ShapeMemoryEffect.*:Pseudoelasticity.*:TemperatureDriver.*:InverseModel.*:IdentifyTensile.* | partials(): the +dp_dtheta[1]*xi term of p_theta negated
M2 | models/include/smactl/models/constitutive.hpp | const double xi_lo = m0 <= 0.0 ? -inf : 0.0; | const double xi_lo = m0 >= 1.0 ? -inf : 0.0; | smactl_tests | */ModelProperty.*:ShapeMemoryEffect.*:Pseudoelasticity.*:TemperatureDriver.*:InverseModel.* | temperature driver: the xi < 0 extension given to martensite instead of austenite
M3 | models/include/smactl/models/wire.hpp | double decay(double dt_s) const { return std::exp(-dt_s / tau_s); } | double decay(double dt_s) const { return std::exp(-dt_s * tau_s); } | smactl_tests | LumpedThermal.*:MassRig.*:InverseModel.* | lumped thermal step: exp(-dt/tau) -> exp(-dt*tau)
EOF

if [[ -n "$report_from" ]]; then
  mkdir -p docs/results
  machine="\`$(uname -srm)\`, nproc $(nproc), $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//')"
  compiler="$(${CXX:-c++} --version | head -n1)"
  printf '%s\n' "$MUTATIONS" | python3 -c '
import re, sys
log, machine, compiler, jobs = sys.argv[1:5]
table = [l.split(" | ") for l in sys.stdin.read().splitlines() if l.strip()]
res, started, base = {}, [], None
cur = None
for l in open(log).read().splitlines():
    m = re.match(r"== (M\d+): (.*)", l)
    if m:
        cur = m.group(1); started.append(cur)
        if m.group(2) == "not run (deadline)": res[cur] = ("not run (deadline)", "", "")
        continue
    m = re.match(r"   baseline built and run in (\d+) s", l)
    if m: base = (base or 0) + int(m.group(1)); continue
    m = re.match(r"   (caught \(\d+\)|\*\*survived\*\*|does not compile)(?:: (.*))? \((\d+) s\)$", l)
    if m and cur: res[cur] = (m.group(1), m.group(2) or "", m.group(3))
rows, total = [], (base or 0)
count = {"caught": 0, "survived": 0, "compile": 0, "other": 0}
for t in table:
    i, f, what = t[0], t[1], t[6]
    r = res.get(i) or (("interrupted (the run was stopped during it)", "", "") if i in started else ("not run", "", ""))
    total += int(r[2] or 0)
    k = "caught" if r[0].startswith("caught") else "survived" if "survived" in r[0] else "compile" if "compile" in r[0] else "other"
    count[k] += 1
    rows.append(f"| {i} | `{f}` | {what} | {r[0]} | {r[1]} | {r[2]} |")
print("# Mutation check\n")
print("Written by `scripts/mutation-check.sh --report-from` from the console output of runs of")
print("`scripts/mutation-check.sh` (one stopped before its end; for a mutation run twice, its last run):")
print("each one-line mutation below was applied")
print("alone to a copy of the tree, the test binary that covers it rebuilt (incrementally, ccache) and run on")
print("the suites that cover the mutated code (the filter in the script); a mutation is caught when a test")
print("fails that passes on the unmutated tree.\n")
print(f"- machine: {machine}")
print(f"- build: RelWithDebInfo, {compiler}, ccache, `cmake --build -j{jobs}`, on a machine shared with other builds")
slow = max((int(r[2]), i) for i, r in res.items() if r[2])
print(f"- run time: {total} s for the baselines (build and run of the unmutated tree, {base} s in all) and the finished mutations; a mutation of")
print(f"  constitutive.hpp or wire.hpp rebuilds most of the tree (the slowest: {slow[1]}, {slow[0]} s)")
print("- result: %d caught, %d survived, %d do not compile, %d not finished, of %d" % (count["caught"], count["survived"], count["compile"], count["other"], len(table)))
print("\n| id | file | mutation | result | failing tests | s |\n|---|---|---|---|---|---|")
print("\n".join(rows))
' "$report_from" "$machine" "$compiler" "$jobs" >docs/results/mutation-check.md
  echo "wrote docs/results/mutation-check.md from $report_from"
  exit 0
fi

field() { awk -F' [|] ' -v n="$2" '{print $n}' <<<"$1"; }
now() { date +%s; }
t_start=$(now)

# ---- the copy of the tree: the repository's tracked files as they are in the working tree. Only
# files whose content differs are written (with a new mtime, so that make rebuilds them): a
# rerun, or a run after an interrupted one, rebuilds only what changed.
mkdir -p "$tree" "$build"
sync_tree() {
  git ls-files -z | python3 -c '
import os, shutil, sys
src, dst = sys.argv[1], sys.argv[2]
for rel in sys.stdin.buffer.read().decode().split("\0"):
    if not rel or not os.path.isfile(os.path.join(src, rel)):
        continue
    a, b = os.path.join(src, rel), os.path.join(dst, rel)
    if os.path.isfile(b) and open(a, "rb").read() == open(b, "rb").read():
        continue
    os.makedirs(os.path.dirname(b), exist_ok=True)
    shutil.copyfile(a, b)
    shutil.copymode(a, b)
' "$root" "$tree"
}
sync_tree
# after a mutation: the original back with a new mtime (an old one would leave the mutant's objects)
restore() { cp "$root/$1" "$tree/$1"; }

if [[ ! -f "$build/CMakeCache.txt" ]]; then
  cmake -S "$tree" -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER_LAUNCHER=ccache \
    -DCMAKE_C_COMPILER_LAUNCHER=ccache -DSMACTL_WERROR=ON >"$build/configure.log" 2>&1 ||
    { cat "$build/configure.log" >&2; exit 1; }
fi

selected=()
while IFS= read -r line; do
  [[ -z "$line" ]] && continue
  id=$(field "$line" 1)
  if [[ -n "$only" && ",$only," != *",$id,"* ]]; then continue; fi
  selected+=("$line")
done <<<"$MUTATIONS"
[[ ${#selected[@]} -gt 0 ]] || { echo "mutation-check: no mutation selected" >&2; exit 2; }

# Checks every fragment before anything is built: it must occur exactly once.
for line in "${selected[@]}"; do
  file=$(field "$line" 2) frag=$(field "$line" 3)
  n=$(grep -cF -- "$frag" "$root/$file" || true)
  [[ "$n" == 1 ]] || { echo "mutation-check: $(field "$line" 1): '$frag' occurs $n times in $file (expected once)" >&2; exit 1; }
done

targets=$(for line in "${selected[@]}"; do field "$line" 5; done | sort -u | tr '\n' ' ')
filter_of() { if [[ $full == 1 ]]; then echo "*"; else field "$1" 6; fi; }

build_targets() {  # $1: log file; targets follow
  local log=$1; shift
  cmake --build "$build" -j"$jobs" --target "$@" >"$log" 2>&1
}
# runs binary $1 with filter $2, writes the failed test names to $3, returns 0
run_tests() {
  local bin=$1 filter=$2 out=$3 exe
  exe=$(find "$build" -name "$bin" -type f -perm -u+x | head -n1)
  [[ -n "$exe" ]] || { echo "mutation-check: $bin not built" >&2; exit 1; }
  (cd "$build/tests" && timeout 1800 "$exe" --gtest_filter="$filter" --gtest_brief=1 >"$out.log" 2>&1) || true
  grep -E '^\[  FAILED  \] [A-Za-z0-9_/.]+' "$out.log" | grep -v 'listed below' | sed -E 's/^\[  FAILED  \] ([^ ,]+).*/\1/' | sort -u >"$out" || true
  if ! grep -qE '^\[  (PASSED|FAILED)  \]' "$out.log"; then echo "(crashed or timed out: $(tail -n1 "$out.log"))" >>"$out"; fi
}

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

echo "== baseline: the unmutated tree ($targets)"
t0=$(now)
build_targets "$work/baseline-build.log" $targets || { tail -n 30 "$work/baseline-build.log" >&2; exit 1; }
declare -A baseline_failed
for line in "${selected[@]}"; do
  id=$(field "$line" 1) bin=$(field "$line" 5) filter=$(filter_of "$line")
  key="$bin|$filter"
  [[ -n "${baseline_failed[$key]+x}" ]] && continue
  run_tests "$bin" "$filter" "$work/base-$id"
  baseline_failed[$key]=$(tr '\n' ' ' <"$work/base-$id")
  [[ -s "$work/base-$id" ]] && echo "   baseline failures of $bin ($filter): ${baseline_failed[$key]}"
done
t_base=$(( $(now) - t0 ))
echo "   baseline built and run in ${t_base} s"

rows=() caught=0 survived=0 skipped=0 broken=0
for line in "${selected[@]}"; do
  id=$(field "$line" 1) file=$(field "$line" 2) frag=$(field "$line" 3) repl=$(field "$line" 4)
  bin=$(field "$line" 5) filter=$(filter_of "$line") what=$(field "$line" 7)
  if [[ $deadline -gt 0 && $(now) -ge $deadline ]]; then
    rows+=("| $id | \`$file\` | $what | not run (deadline) | | |")
    skipped=$((skipped + 1))
    echo "== $id: not run (deadline)"
    continue
  fi
  echo "== $id: $what ($file)"
  t0=$(now)
  FRAG="$frag" REPL="$repl" python3 - "$tree/$file" <<'PY'
import os, sys
p = sys.argv[1]
s = open(p).read()
frag, repl = os.environ["FRAG"], os.environ["REPL"]
if s.count(frag) != 1:
    sys.exit(f"mutation-check: fragment found {s.count(frag)} times in {p}")
open(p, "w").write(s.replace(frag, repl))
PY
  result="" by=""
  if ! build_targets "$work/$id-build.log" "$bin"; then
    result="does not compile"
    broken=$((broken + 1))
    by=$(grep -m1 -E 'error' "$work/$id-build.log" | cut -c1-160 || true)
  else
    run_tests "$bin" "$filter" "$work/$id"
    base=" ${baseline_failed[$bin|$filter]} "
    : >"$work/$id.new"
    while IFS= read -r t; do [[ "$base" == *" $t "* ]] || echo "$t" >>"$work/$id.new"; done <"$work/$id"
    n=$(wc -l <"$work/$id.new")
    if [[ $n -gt 0 ]]; then
      result="caught ($n)"
      caught=$((caught + 1))
      by=$(head -n 8 "$work/$id.new" | tr '\n' ' ' | sed 's/ $//; s/ /, /g')
      [[ $n -gt 8 ]] && by="$by, ..."
    else
      result="**survived**"
      survived=$((survived + 1))
    fi
  fi
  restore "$file"
  dt=$(( $(now) - t0 ))
  echo "   $result${by:+: $by} (${dt} s)"
  rows+=("| $id | \`$file\` | $what | $result | $by | $dt |")
done
t_total=$(( $(now) - t_start ))

summary="$caught caught, $survived survived, $broken do not compile, $skipped not run, of ${#selected[@]}"
echo "== $summary; total ${t_total} s"

results=docs/results/mutation-check.md
if [[ $write == 1 && -n "$only" && -f "$results" ]]; then
  # a rerun of some mutations: their rows replaced in the existing results, the rerun noted
  printf '%s\n' "${rows[@]}" | python3 -c '
import sys
path, note = sys.argv[1], sys.argv[2]
new = {l.split(" | ")[0]: l for l in sys.stdin.read().splitlines() if l.startswith("| ")}
out = []
for l in open(path).read().splitlines():
    key = l.split(" | ")[0]
    out.append(new.pop(key, l) if l.startswith("| M") else l)
    if l.startswith("- result:"):
        out.append(note)
out += list(new.values())
open(path, "w").write("\n".join(out) + "\n")
' "$results" "- rerun of ${only} alone (\`--only ${only}\`): ${t_total} s; its rows below are from that run"
  echo "updated $results"
elif [[ $write == 1 ]]; then
  mkdir -p docs/results
  {
    echo "# Mutation check"
    echo
    echo "Written by \`scripts/mutation-check.sh${only:+ --only $only}$( [[ $full == 1 ]] && echo ' --full')\`: each one-line"
    echo "mutation below is applied alone to a copy of the tree, the test binary that covers it is rebuilt"
    echo "(incrementally, ccache) and run$( [[ $full == 1 ]] && echo ' in full' || echo ' on the suites that cover the mutated code (the filter in the script)'); a"
    echo "mutation is caught when a test fails that passes on the unmutated tree."
    echo
    echo "- machine: \`$(uname -srm)\`, nproc $(nproc), $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//')"
    echo "- build: RelWithDebInfo, $(${CXX:-c++} --version | head -n1), ccache, \`cmake --build -j$jobs\`"
    echo "- run time: ${t_total} s in all (baseline build and run ${t_base} s)"
    echo "- result: $summary"
    echo
    echo "| id | file | mutation | result | failing tests | s |"
    echo "|---|---|---|---|---|---|"
    printf '%s\n' "${rows[@]}"
  } >"$results"
  echo "wrote $results"
fi
# leave the copy's binaries built from the tree as the repository has it (ccache: quick)
build_targets "$work/final-build.log" $targets || true
[[ $survived == 0 && $broken == 0 ]]
