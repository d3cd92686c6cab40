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
results_end
