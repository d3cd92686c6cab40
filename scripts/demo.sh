#!/usr/bin/env bash
# The README's first command: installs what is missing, builds, and runs the most complete
# end-to-end job smactl has so far on the built-in default material (`smactl demo` comes later):
# the default material against the thesis, and a shape-memory and a pseudoelastic history through
# `smactl model eval`. Output goes to ./out/.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
bash scripts/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build build -j"$(nproc)"
smactl=build/bin/smactl
mkdir -p out
echo "== the default material against the thesis's wire (docs/default-material.md) =="
"$smactl" material thesis-table
for h in shape-memory-22C pseudoelastic-75C; do
  echo "== model eval: examples/histories/$h.csv -> out/$h.csv =="
  "$smactl" model eval --input "examples/histories/$h.csv" -o "out/$h.csv"
done
echo "== the same pseudoelastic loop driven by stress, and inverted to temperature =="
# columns of out/pseudoelastic-75C.csv: time_s,strain,temperature_C,stress_MPa,m,xi,branch,status
awk -F, '/^#/{next} $1=="time_s"{print "time_s,stress_MPa,temperature_C"; next} {print $1","$4","$3}' out/pseudoelastic-75C.csv > out/pe-stress.csv
"$smactl" model eval --input out/pe-stress.csv -o out/pe-strain.csv --json
awk -F, '/^#/{next} $1=="time_s"{print "time_s,strain,stress_MPa"; next} {print $1","$2","$4}' out/pseudoelastic-75C.csv > out/pe-strain-stress.csv
"$smactl" model eval --input out/pe-strain-stress.csv -o out/pe-temperature.csv --initial-temperature-C 75 --json
echo "done: results in out/"
