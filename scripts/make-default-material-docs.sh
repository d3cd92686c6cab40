#!/usr/bin/env bash
# Writes docs/results/default-material.md: the default material's side-by-side comparison with the
# thesis's wire facts and its coefficients (docs/design/default-material.md says how it was made).
# Usage: scripts/make-default-material-docs.sh [BUILD_DIR]
# To re-fit the material itself first: BUILD/bin/smactl material fit-thesis -o examples/materials/niti-default.yaml
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
build=${1:-$root/build}
smactl=$build/bin/smactl
[ -x "$smactl" ] || { echo "build smactl first (cmake --build $build)" >&2; exit 1; }
. scripts/results.sh
results_begin docs/results/default-material.md "The default material niti-default against the thesis" "$build"
echo "What \`niti-default\` (examples/materials/niti-default.yaml) reproduces of the thesis's wire"
echo "(\`smactl material thesis-table --markdown\`; definitions in docs/design/default-material.md)."
echo
"$smactl" material thesis-table --markdown
echo
echo "Coefficients (\`smactl material show\`):"
echo
echo '```'
"$smactl" material show
echo '```'
echo
echo "## The same fit with E_A >= E_M"
echo
echo "examples/materials/niti-austenite-stiffer.yaml, made by"
echo "\`smactl material fit-thesis --austenite-stiffer\` (E_M kept at most E_A, as in real NiTi);"
echo "niti-default has E_A < E_M. The fit's first lines:"
echo
echo '```'
grep '^#' examples/materials/niti-austenite-stiffer.yaml
echo '```'
echo
"$smactl" material thesis-table --markdown --material examples/materials/niti-austenite-stiffer.yaml
results_end
