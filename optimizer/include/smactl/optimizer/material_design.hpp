// Design study: choose a physically consistent material that reproduces what the thesis
// reports about its wire (models/thesis_wire.hpp), since Table 2.1 as printed is unusable
// (docs/design/default-material.md). A weighted least-squares fit with NLopt; the result is the shipped default.
#pragma once

#include <smactl/models/material.hpp>

#include <functional>

namespace smactl::optimizer {

struct ThesisMaterialFit {
  models::Material material;
  double objective = 0;     ///< weighted sum of squared relative errors
  int evaluations = 0;
  double austenite_modulus_GPa = 0;   ///< E_A: slope of the austenite line (m = 0)
  double martensite_modulus_GPa = 0;  ///< E_M: slope of the martensite line (m = 1)
};

struct ThesisFitOptions {
  /// Real NiTi has E_A > E_M; true keeps E_A >= E_M (a quadratic penalty on log(E_M / E_A) > 0).
  bool austenite_at_least_as_stiff = false;
};

/// Fits the 16 coefficients in the structure of Table 2.1 (e2a = e4a = p2a = p4a = 0: moduli and
/// loop widths independent of temperature) to the thesis facts, with 22 C between Ms and As and
/// the unloaded austenite at 22 C at zero strain (definition of l_ref, §3.2) built into the
/// parametrisation. `progress(evaluations, best_objective)` is called now and then.
ThesisMaterialFit fit_thesis_wire_material(int max_evaluations,
                                           const std::function<void(int, double)>& progress = {},
                                           const ThesisFitOptions& options = {});

/// The weighted residuals the fit minimises, one per '=' row of models::compare_with_thesis.
double thesis_objective(const models::Material& material);

}  // namespace smactl::optimizer
