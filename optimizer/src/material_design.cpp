#include <smactl/optimizer/material_design.hpp>
#include <smactl/models/thesis_wire.hpp>

#include <nlopt.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace smactl::optimizer {

namespace {

using models::Material;
constexpr double kMPa = 1e6, kGPa = 1e9, kRef_C = 22.0, kMargin_K = 3.0;

// Parameters (all unconstrained): log p_ms(22) MPa, log -p_as(22) MPa, log(p_as - p_af) MPa,
// log(p_mf - p_ms) MPa, log E_A GPa, log (e_as - e_af), log E_M GPa, log austenite stress slope
// MPa/K, log martensite stress slope MPa/K, austenite strain slope 1e-4/K, martensite strain
// slope 1e-4/K.
constexpr int kParams = 11;

Material material_from_params(const double* x) {
  const double p_ms = std::exp(x[0]) * kMPa;
  const double p_as = -std::exp(x[1]) * kMPa;
  const double p_af = p_as - std::exp(x[2]) * kMPa;
  const double p_mf = p_ms + std::exp(x[3]) * kMPa;
  const double E_A = std::exp(x[4]) * kGPa;
  const double e_af = p_af / E_A;  // unloaded austenite at 22 C has zero strain (l_ref, §3.2)
  const double e_ms = e_af + (p_ms - p_af) / E_A;
  const double e_as = e_af + std::exp(x[5]);
  const double E_M = std::exp(x[6]) * kGPa;
  const double e_mf = e_as + (p_mf - p_as) / E_M;
  const double pA = std::exp(x[7]) * kMPa, pM = std::exp(x[8]) * kMPa;
  const double eA = x[9] * 1e-4, eM = x[10] * 1e-4;
  const auto line = [](double e22, double de, double p22, double dp) {
    return models::VertexLine{de, e22 - de * kRef_C, dp, p22 - dp * kRef_C};
  };
  models::VertexLines v;
  v.af = line(e_af, eA, p_af, pA);
  v.ms = line(e_ms, eA, p_ms, pA);
  v.mf = line(e_mf, eM, p_mf, pM);
  v.as = line(e_as, eM, p_as, pM);
  Material m;
  m.name = models::kDefaultMaterialName;
  m.theta_min_C = 20.0;
  m.theta_max_C = 100.0;
  m.coeffs = models::coefficients_from_vertices(v);
  // The Table 2.1 structure: these are zero by construction; remove rounding residue.
  m.coeffs.e_per_K[1] = m.coeffs.e_per_K[3] = 0.0;
  m.coeffs.p_Pa_per_K[1] = m.coeffs.p_Pa_per_K[3] = 0.0;
  return m;
}

// Weights per '=' row of compare_with_thesis, by quantity; relative errors are weighted.
double weight_for(const std::string& q) {
  if (q.find("martensite fraction") != std::string::npos) return 10.0;
  if (q.find("bias spring rig") != std::string::npos) return 5.0;
  if (q.find(": strain") != std::string::npos) return 10.0;  // the mass rig starts here (§3.2)
  if (q.find("pre-strain") != std::string::npos) return 3.0;
  if (q.find(": xi") != std::string::npos) return 0.5;
  if (q.find("elongation") != std::string::npos) return 0.0;  // the same fact as the strain
  return 1.0;
}

// ThesisFitOptions::austenite_at_least_as_stiff: martensite 1 % stiffer than austenite costs 1e4,
// far above any objective the facts give (about 1), so E_M <= E_A to within rounding.
double stiffness_penalty(const double* x) {
  const double excess = std::max(0.0, x[6] - x[4]);  // log(E_M / E_A)
  return 1e8 * excess * excess;
}

}  // namespace

double thesis_objective(const Material& mat) {
  try {
    models::validate(mat, "fit");
  } catch (const models::MaterialError&) {
    return 1e6;
  }
  double f = 0;
  // 22 C between Ms and As with a margin of kMargin_K, so that room temperature is robustly inside
  // the hysteresis (the thesis gives no values).
  const models::TransformationTemperatures tt = models::transformation_temperatures(mat);
  const double over_ms = std::max(0.0, tt.Ms_C - (kRef_C - kMargin_K));
  const double under_as = std::max(0.0, (kRef_C + kMargin_K) - tt.As_C);
  f += over_ms * over_ms + under_as * under_as;
  for (const auto& r : models::compare_with_thesis(mat)) {
    if (r.relation != "=") {
      if (!r.holds) f += 100.0;
      continue;
    }
    const double scale = r.thesis != 0 ? std::abs(r.thesis) : 1.0;
    const double err = (r.model - r.thesis) / scale;
    if (!std::isfinite(err)) return 1e6;
    const double w = weight_for(r.quantity);
    f += w * w * err * err;
  }
  return f;
}

ThesisMaterialFit fit_thesis_wire_material(int max_evaluations,
                                           const std::function<void(int, double)>& progress,
                                           const ThesisFitOptions& options) {
  struct Ctx {
    int evals = 0;
    double best = std::numeric_limits<double>::infinity();
    const std::function<void(int, double)>* progress;
    bool austenite_stiffer;
  } ctx{0, std::numeric_limits<double>::infinity(), &progress, options.austenite_at_least_as_stiff};
  const auto objective = [](unsigned n, const double* x, double*, void* data) -> double {
    auto* c = static_cast<Ctx*>(data);
    (void)n;
    double f = thesis_objective(material_from_params(x));
    if (c->austenite_stiffer) f += stiffness_penalty(x);
    ++c->evals;
    c->best = std::min(c->best, f);
    if (*c->progress && c->evals % 500 == 0) (*c->progress)(c->evals, c->best);
    return f;
  };
  // Start: a datasheet-like wire (Ms 19 C, As 25 C, E_A 16 GPa, E_M 16 GPa, eps_L ~ 3 %).
  std::vector<double> x = {std::log(20.0), std::log(30.0), std::log(60.0), std::log(100.0),
                           std::log(16.0), std::log(0.03),  std::log(16.0), std::log(8.0),
                           std::log(8.0),  0.0,             0.0};
  double best_f = std::numeric_limits<double>::infinity();
  std::vector<double> best_x = x;
  // Restarts of a local derivative-free method: the first from the start, then from the best so
  // far perturbed by a seeded generator (reproducible), so one basin does not decide.
  std::mt19937 rng(20261212);
  std::normal_distribution<double> jitter(0.0, 0.25);
  const int rounds = 12;
  for (int round = 0; round < rounds; ++round) {
    if (round >= 4) {
      x = best_x;
      for (int i = 0; i < kParams; ++i) x[i] += jitter(rng) * (i >= 9 ? 2.0 : 1.0);
    }
    nlopt::opt opt(round % 2 == 0 ? nlopt::LN_SBPLX : nlopt::LN_NELDERMEAD, kParams);
    opt.set_min_objective(objective, &ctx);
    // Physically plausible box: stresses 1-300 MPa at 22 C, loop widths 5-1000 MPa, moduli
    // 5-100 GPa, transformation strain 0.5-10 %, stress slopes 1-30 MPa/K, strain slopes
    // within +-2e-3 /K.
    const std::vector<double> lower = {0.0, 0.0, std::log(5.0), std::log(5.0), std::log(5.0), std::log(0.005),
                                       std::log(5.0), 0.0, 0.0, -20.0, -20.0};
    const std::vector<double> upper = {std::log(300.0), std::log(300.0), std::log(1000.0), std::log(1000.0),
                                       std::log(100.0), std::log(0.1), std::log(100.0), std::log(30.0),
                                       std::log(30.0), 20.0, 20.0};
    opt.set_lower_bounds(lower);
    opt.set_upper_bounds(upper);
    for (int i = 0; i < kParams; ++i) x[i] = std::clamp(x[i], lower[i], upper[i]);
    opt.set_xtol_rel(1e-10);
    opt.set_ftol_abs(1e-14);
    opt.set_maxeval(max_evaluations / rounds);
    std::vector<double> step(kParams, 0.3);
    step[9] = step[10] = 1.0;
    opt.set_initial_step(step);
    double f = 0;
    try {
      opt.optimize(x, f);
    } catch (const std::exception&) {
      f = thesis_objective(material_from_params(x.data())) +
          (options.austenite_at_least_as_stiff ? stiffness_penalty(x.data()) : 0.0);
    }
    if (f < best_f) {
      best_f = f;
      best_x = x;
    }
  }
  ThesisMaterialFit out;
  out.material = material_from_params(best_x.data());
  out.objective = best_f;
  out.evaluations = ctx.evals;
  out.austenite_modulus_GPa = std::exp(best_x[4]);
  out.martensite_modulus_GPa = std::exp(best_x[6]);
  return out;
}

}  // namespace smactl::optimizer
