#!/usr/bin/env bash
# A tour of the model and the virtual rigs, verb by verb (the README's first command is
# scripts/demo.sh, which runs `smactl demo`): the default material against the thesis, a
# shape-memory and a pseudoelastic history through `smactl model eval`, currents through the
# simulated thesis rigs (`smactl simulate`), and trajectory -> schedule (thesis open loop, Ipopt)
# -> PI runs on the mass rig, with plots. Output goes to ./out/.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
bash scripts/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build build -j"$(nproc)"
smactl=build/bin/smactl
mkdir -p out
echo "== the default material against the thesis's wire (docs/results/default-material.md) =="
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
echo "== the virtual rigs (docs/rigs.md): simulate currents through the built-in thesis rigs =="
"$smactl" simulate --rig mass --input examples/currents/mass-heat-cool.csv -o out/mass-simulate.csv
"$smactl" simulate --rig finger --input examples/currents/finger-sine-fig4.4.csv -o out/finger-simulate.csv
"$smactl" simulate --rig beam --input examples/currents/beam-fig5.10.csv -o out/beam-simulate.csv
"$smactl" simulate --rig frame --input examples/currents/frame-saddle.csv -o out/frame-simulate.csv
if command -v gnuplot >/dev/null; then
  gnuplot -e "set terminal pngcairo size 900,600 noenhanced; set output 'out/mass-simulate.png'; \
    set datafile separator ','; set key autotitle columnhead; set multiplot layout 2,1; \
    set ylabel 'q (mm)'; plot 'out/mass-simulate.csv' using 1:3 with lines title 'true q', '' using 1:2 with points pt 7 ps 0.3 title 'LVDT'; \
    set ylabel 'wire (C)'; set xlabel 'time (s)'; plot '' using 1:5 with lines title 'temperature'; unset multiplot" \
    && echo "plot: out/mass-simulate.png"
  gnuplot -e "set terminal pngcairo size 900,600 noenhanced; set output 'out/beam-simulate.png'; \
    set datafile separator ','; set key autotitle columnhead; set multiplot layout 2,1; \
    set ylabel 'curvature (1/m)'; plot 'out/beam-simulate.csv' using 1:3 with lines title 'true', '' using 1:2 with points pt 7 ps 0.3 title 'camera'; \
    set ylabel 'wires (C)'; set xlabel 'time (s)'; plot '' using 1:5 with lines title 'top', '' using 1:8 with lines title 'bottom'; unset multiplot" \
    && echo "plot: out/beam-simulate.png"
fi
echo "== the chain on the default rig: trajectory -> schedule (thesis open loop, Ipopt) -> rig with PI =="
"$smactl" trajectory --rig mass --shape sinusoid --amplitude 1.5 --offset 6 --period 10 --duration 40 -o out/mass-trajectory.csv
"$smactl" schedule --rig mass --method inverse --trajectory out/mass-trajectory.csv -o out/mass-schedule-inverse.csv
"$smactl" schedule --rig mass --method ipopt --trajectory out/mass-trajectory.csv -o out/mass-schedule-ipopt.csv
"$smactl" simulate --rig mass --schedule out/mass-schedule-inverse.csv --controller pi -o out/mass-run-pi.csv
"$smactl" simulate --rig mass --schedule out/mass-schedule-inverse.csv --controller ol+pi -o out/mass-run-inverse.csv
"$smactl" simulate --rig mass --schedule out/mass-schedule-ipopt.csv --controller ol+pi -o out/mass-run-ipopt.csv
if command -v gnuplot >/dev/null; then
  gnuplot -e "set terminal pngcairo size 900,500 noenhanced; set output 'out/mass-tracking.png'; \
    set datafile separator ','; set key autotitle columnhead; set xlabel 'time (s)'; set ylabel 'q (mm)'; \
    plot 'out/mass-run-pi.csv' using 1:2 with lines lw 2 title 'reference', \
         '' using 1:4 with lines title 'PI alone', \
         'out/mass-run-inverse.csv' using 1:4 with lines title 'thesis open loop + PI', \
         'out/mass-run-ipopt.csv' using 1:4 with lines title 'Ipopt + PI'" && echo "plot: out/mass-tracking.png"
fi
echo "done: results in out/"
