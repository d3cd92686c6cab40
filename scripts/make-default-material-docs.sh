#!/usr/bin/env bash
# Writes docs/default-material.md: the default material's coefficients and its side-by-side
# comparison with the thesis's wire facts. Usage: scripts/make-default-material-docs.sh [BUILD_DIR]
# To re-fit the material itself first: BUILD/bin/smactl material fit-thesis -o examples/materials/niti-default.yaml
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build}
smactl=$build/bin/smactl
[ -x "$smactl" ] || { echo "build smactl first (cmake --build $build)" >&2; exit 1; }
out=$root/docs/default-material.md
{
cat <<'TXT'
# The default material `niti-default`

Table 2.1 of the thesis, as reproduced in the reference text, cannot be used (DESIGN.md): taken
literally it puts p_as = -431 MPa below p_af = -225 MPa at 22 °C and gives e_mf = 14 %,
p_mf = 1.4 GPa at 75 °C. `niti-default` (`examples/materials/niti-default.yaml`, compiled into
smactl) is instead a physically consistent material fitted to what the thesis *reports* about its
wire in chapter 3.

## How it was made

`smactl material fit-thesis -o examples/materials/niti-default.yaml` (optimizer/src/material_design.cpp):
a weighted least-squares fit (NLopt, Subplex and Nelder–Mead with seeded restarts) of the 16
coefficients in the structure of Table 2.1 (e2a = e4a = p2a = p4a = 0: moduli and loop widths
independent of temperature, so the elastic temperature inverse is linear), with two facts built into
the parametrisation:

- the unloaded austenite at 22 °C has zero strain (the definition of l_ref in §3.2);
- 22 °C lies between Ms and As, with a 3 K margin (Ms ≤ 19 °C, As ≥ 25 °C; the thesis gives no values).

The residuals are the relative errors of the rows below marked "within"; weights: martensite
fraction of the hanging mass 10, its strain 10, the bias-spring rig states 5, pre-strain 3,
ξ of the hanging mass 0.5, all others 1. Every candidate must pass the material-file validation
(proper, convex loop over 20–100 °C).

Definitions used for the comparison (models/src/thesis_wire.cpp):

- The mass rig: 1.63 kg (g = 9.81 m/s²) on l_ref = 178.5 mm, A_ref = 0.06 mm², loaded
  quasi-statically from austenite at 22 °C.
- Table 3.2 extremes over 0 ≤ m, ξ ≤ 1 and 20–100 °C: the elastic pair is the maximum π_e and the
  minimum π_θ over all states with m held fixed; the transformation pair the minimum π_e and the
  maximum π_θ on the AM (ξ = 1) and MA (ξ = 0) sides ("large π_e,el and small π_θ,el … small
  π_e,tr and large π_θ,tr", §3.2.1).
- The bias spring (§3.3): the spring line through vertex af at 75 °C and vertex mf at 22 °C, with
  l_ref = 209 mm and the 0.080 kg block of Table 3.4 hanging on the wire as well
  (f_wire = f_spring + Mg, eq. 3.11 at rest). The stroke is q(mf, 22 °C) − q(af, 75 °C) (§3.5).
- The bias-spring rig states: the thesis's spring (3800 N/m, 9.6 mm) and block loaded at 22 °C from
  austenite, then heated quasi-statically to 75 °C.

## Side by side

TXT
"$smactl" material thesis-table --markdown
cat <<'TXT'

## What it cannot reproduce, and why

The thesis's facts are not mutually consistent within the bilinear model; the fit trades them off:

- **Strain of the hanging mass vs. moduli vs. stroke.** With a maximum elastic modulus of 16.4 GPa
  (Table 3.2) the martensite line through the hanging-mass point (4.5 %, 255 MPa) and the spring's
  mf point fixes where mf lies at 22 °C; the spring through mf and af then needs af at 75 °C at
  about 520 MPa and 0.6 % strain. That austenite is far stiffer than 16.4 GPa, and a stroke of
  6.3 mm needs a larger strain difference than the hanging mass allows. The fit keeps the mass
  strain within 3 % (4.63 % vs 4.5 %) and the spring within 10 %, and pays with the elastic
  maximum (about 24 GPa instead of 16.4), the stroke (4.9 mm instead of 6.3) and pre-strain
  (m ≈ 0.62 instead of 0.5 at 2.2 %).
- **Transformation π_e and π_θ (Table 3.2).** A steep MA side at 75 °C is needed for the spring
  design; it raises the maximum transformation π_θ above 6.5 MPa/K and lowers the minimum
  transformation π_e below 2.9 GPa. The tuning commands take Table 3.2's moduli directly
  (`--moduli`), so the thesis's gains do not depend on this mismatch.

- **Unloaded austenite contracts on heating.** The austenite vertices' strain rises more slowly
  with temperature than their stress divided by the modulus, so the zero-stress austenite strain
  falls by about 7e-5 /K: about −0.4 % at 75 °C (a strain cycle to zero strain at 75 °C ends at
  +78 MPa). Table 2.1 has the same feature (about −1.4e-4 /K); it is an artefact of fitting
  straight lines to tensile curves, not thermal expansion.

The elastic π_θ stays above 1.4 MPa/K everywhere, so the temperature driver is never degenerate
with this material.
TXT
echo
echo "Coefficients (\`smactl material show\`):"
echo
echo '```'
"$smactl" material show
echo '```'
} > "$out"
echo "wrote $out"
