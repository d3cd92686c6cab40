#include <smactl/identify/tensile.hpp>
#include <smactl/models/constitutive.hpp>
#include <smactl/trajectories/csv.hpp>
#include <smactl/trajectories/plot.hpp>

#include <ceres/ceres.h>
#include <Eigen/Dense>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <random>
#include <set>
#include <sstream>

namespace smactl::identify {

namespace {

namespace fs = std::filesystem;
using models::BilinearCoefficients;
using models::Material;
using models::WireState;

constexpr int kBlock = 8;  // parameters per block (values at theta_ref, slopes)
constexpr int kParams = 2 * kBlock;
constexpr double kPercent = 100.0;  // internal strain unit: percent
constexpr double kMPa = 1e6;        // internal stress unit: MPa
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

using Block = std::array<double, kBlock>;

/// Internal parameters <-> coefficients (see the header's layout comment, eq. 2.26).
template <class T>
BilinearCoefficients<T> coefficients_from_parameters(const T* xv, const T* xs, double theta_ref) {
  BilinearCoefficients<T> c;
  for (int k = 0; k < 4; ++k) {
    c.e_per_K[k] = xs[k] / kPercent;
    c.e[k] = (xv[k] - xs[k] * theta_ref) / kPercent;
    c.p_Pa_per_K[k] = xs[4 + k] * kMPa;
    c.p_Pa[k] = (xv[4 + k] - xs[4 + k] * theta_ref) * kMPa;
  }
  return c;
}

void parameters_from_coefficients(const BilinearCoefficients<double>& c, double theta_ref,
                                  Block& xv, Block& xs) {
  for (int k = 0; k < 4; ++k) {
    xs[k] = c.e_per_K[k] * kPercent;
    xv[k] = (c.e_per_K[k] * theta_ref + c.e[k]) * kPercent;
    xs[4 + k] = c.p_Pa_per_K[k] / kMPa;
    xv[4 + k] = (c.p_Pa_per_K[k] * theta_ref + c.p_Pa[k]) / kMPa;
  }
}

const char* const kParameterNames[kParams] = {
    "e_at_ref[0]",      "e_at_ref[1]",      "e_at_ref[2]",      "e_at_ref[3]",
    "p_at_ref_MPa[0]",  "p_at_ref_MPa[1]",  "p_at_ref_MPa[2]",  "p_at_ref_MPa[3]",
    "e_a_per_K[0]",     "e_a_per_K[1]",     "e_a_per_K[2]",     "e_a_per_K[3]",
    "p_a_MPa_per_K[0]", "p_a_MPa_per_K[1]", "p_a_MPa_per_K[2]", "p_a_MPa_per_K[3]"};

/// The strain driver along a log's history (2.20-2.26), committed state carried row to row.
/// Calls `emit(i, stress_Pa)` per row; stops early when emit returns false.
template <class T, class Emit>
bool run_history(const BilinearCoefficients<T>& c, const TensileLog& log, double initial_m,
                 Emit&& emit) {
  WireState<T> state{T(initial_m), T(initial_m >= 1.0 ? 1.0 : 0.0), T(log.temperature_C[0])};
  for (std::size_t i = 0; i < log.size(); ++i) {
    const auto step =
        models::stress_from_strain(c, state, T(log.strain[i]), T(log.temperature_C[i]));
    state = step.state;
    if (!emit(i, step.stress_Pa)) return false;
  }
  return true;
}

/// Per-sample robust loss as a residual transform: returns sign(r) sqrt(rho(r^2)).
template <class T>
T robust(const T& r, LossKind loss, double delta) {
  using std::abs;
  using std::log;
  using std::sqrt;
  if (loss == LossKind::none) return r;
  const T a = abs(r);
  const double av = models::detail::value_of(a);
  const double sign = models::detail::value_of(r) < 0 ? -1.0 : 1.0;
  if (loss == LossKind::huber) {
    if (av <= delta) return r;
    return sign * sqrt(T(2.0 * delta) * a - T(delta * delta));
  }
  // Cauchy; below 1e-3 delta sqrt(rho) = |r| (1 - r^2/(4 delta^2) + ...) = r to 3e-7.
  if (av < 1e-3 * delta) return r;
  const T u = r / delta;
  return sign * T(delta) * sqrt(log(T(1.0) + u * u));
}

/// One residual block per log: n residuals (p_model - p_logged) / 1 MPa, robust-transformed.
struct TensileLogResidual {
  const TensileLog* log;
  double theta_ref;
  double initial_m;
  LossKind loss;
  double delta_MPa;

  template <class T>
  bool operator()(const T* xv, const T* xs, T* residuals) const {
    const BilinearCoefficients<T> c = coefficients_from_parameters(xv, xs, theta_ref);
    return run_history(c, *log, initial_m, [&](std::size_t i, const T& p_Pa) {
      const T r = robust(p_Pa / kMPa - T(log->stress_Pa[i] / kMPa), loss, delta_MPa);
      if (!std::isfinite(models::detail::value_of(r))) return false;
      residuals[i] = r;
      return true;
    });
  }
};

struct LogSetup {
  const TensileLog* log;
  double initial_m;
};

void build_problem(ceres::Problem& problem, const std::vector<LogSetup>& logs, double theta_ref,
                   const TensileFitOptions& o, Block& xv, Block& xs) {
  problem.AddParameterBlock(xv.data(), kBlock);
  problem.AddParameterBlock(xs.data(), kBlock);
  for (const auto& l : logs) {
    auto* cost =
        new ceres::AutoDiffCostFunction<TensileLogResidual, ceres::DYNAMIC, kBlock, kBlock>(
            new TensileLogResidual{l.log, theta_ref, l.initial_m, o.loss, o.loss_scale_MPa},
            static_cast<int>(l.log->size()));
    problem.AddResidualBlock(cost, nullptr, xv.data(), xs.data());
  }
}

std::string fmt(double v, int precision = 6) {
  std::ostringstream os;
  os.precision(precision);
  os << v;
  return os.str();
}

/// A deterministic perturbation of the start's loop in vertex form: every vertex strain and
/// stress at theta_ref scaled by (1 + spread u), u uniform in [-1, 1], plus a common scale of
/// all strains and of all stresses; slopes scaled likewise by half the spread.
Material perturbed(const Material& start, double theta_ref, double spread, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double common_e = 1.0 + spread * u(rng), common_p = 1.0 + spread * u(rng);
  models::VertexLines v = models::vertices_from_coefficients(start.coeffs);
  for (models::VertexLine* l : {&v.af, &v.ms, &v.mf, &v.as}) {
    const double e_ref = (l->e_per_K * theta_ref + l->e0) * common_e * (1.0 + spread * u(rng));
    const double p_ref =
        (l->p_Pa_per_K * theta_ref + l->p0_Pa) * common_p * (1.0 + spread * u(rng));
    l->e_per_K *= 1.0 + 0.5 * spread * u(rng);
    l->p_Pa_per_K *= 1.0 + 0.5 * spread * u(rng);
    l->e0 = e_ref - l->e_per_K * theta_ref;
    l->p0_Pa = p_ref - l->p_Pa_per_K * theta_ref;
  }
  Material m = start;
  m.coeffs = models::coefficients_from_vertices(v);
  return m;
}

bool is_valid(const Material& m, std::string* why) {
  try {
    models::validate(m, "fitted material");
    return true;
  } catch (const models::MaterialError& e) {
    if (why) *why = e.what();
    return false;
  }
}

const char* termination_name(ceres::TerminationType t) {
  switch (t) {
    case ceres::CONVERGENCE:
      return "convergence";
    case ceres::NO_CONVERGENCE:
      return "no_convergence (iteration limit)";
    case ceres::FAILURE:
      return "failure";
    case ceres::USER_SUCCESS:
      return "user_success";
    case ceres::USER_FAILURE:
      return "user_failure";
  }
  return "?";
}

std::string join(const std::vector<std::string>& v, const std::string& sep = ", ") {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : sep) + x;
  return s;
}

}  // namespace

const char* to_string(LossKind k) {
  switch (k) {
    case LossKind::none:
      return "none";
    case LossKind::huber:
      return "huber";
    case LossKind::cauchy:
      return "cauchy";
  }
  return "?";
}

std::vector<double> predict_stress_Pa(const Material& material, const TensileLog& log,
                                      double initial_m) {
  std::vector<double> p(log.size());
  run_history(material.coeffs, log, initial_m, [&](std::size_t i, double s) {
    p[i] = s;
    return true;
  });
  return p;
}

double rms_stress_error_MPa(const Material& material, const TensileLog& log, double initial_m) {
  const auto p = predict_stress_Pa(material, log, initial_m);
  double ss = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double d = (p[i] - log.stress_Pa[i]) / kMPa;
    ss += d * d;
  }
  return p.empty() ? 0.0 : std::sqrt(ss / static_cast<double>(p.size()));
}

TensileFitResult fit_tensile(const std::vector<TensileLog>& logs, const TensileFitOptions& o) {
  if (logs.empty()) throw FitError("identify tensile: no logs given");
  if (o.starts < 1)
    throw FitError("identify tensile: starts = " + std::to_string(o.starts) +
                   " must be at least 1");
  if (o.loss != LossKind::none && !(o.loss_scale_MPa > 0)) {
    throw FitError("identify tensile: loss scale " + fmt(o.loss_scale_MPa) +
                   " MPa must be positive");
  }
  if (o.initial_m && (*o.initial_m < 0 || *o.initial_m > 1)) {
    throw FitError("identify tensile: initial m " + fmt(*o.initial_m) + " must lie in [0, 1]");
  }
  const Material start = o.start ? *o.start : models::default_material();

  // Log set: initial states, temperatures, theta_ref.
  std::vector<LogSetup> setup;
  double sum_theta = 0, theta_lo = std::numeric_limits<double>::infinity(), theta_hi = -theta_lo;
  std::size_t n = 0;
  for (const auto& l : logs) {
    if (l.size() == 0 || l.temperature_C.size() != l.size() || l.stress_Pa.size() != l.size()) {
      throw FitError(l.source + ": log has inconsistent or no samples");
    }
    setup.push_back({&l, o.initial_m ? *o.initial_m : l.initial_m.value_or(0.0)});
    for (double t : l.temperature_C) {
      sum_theta += t;
      theta_lo = std::min(theta_lo, t);
      theta_hi = std::max(theta_hi, t);
    }
    n += l.size();
  }
  const double theta_ref = sum_theta / static_cast<double>(n);

  TensileFitResult res;
  res.theta_ref_C = theta_ref;
  res.residuals = n;
  Material shape = start;
  shape.name = o.name;
  if (o.temperature_range_C) {
    shape.theta_min_C = o.temperature_range_C->first;
    shape.theta_max_C = o.temperature_range_C->second;
  } else {
    shape.theta_min_C = std::min(start.theta_min_C, std::floor(theta_lo));
    shape.theta_max_C = std::max(start.theta_max_C, std::ceil(theta_hi));
  }

  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  so.max_num_iterations = o.max_iterations;
  so.function_tolerance = 1e-10;
  so.gradient_tolerance = 1e-12;
  so.parameter_tolerance = 1e-10;
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  so.num_threads = 1;

  std::mt19937 rng(o.seed);
  Block best_v{}, best_s{};
  double best_cost = std::numeric_limits<double>::infinity();
  const int max_starts = 2 * o.starts;
  for (int k = 0; k < max_starts; ++k) {
    if (k >= o.starts && res.best_start >= 0) break;  // extra starts only while none is valid
    StartOutcome so_out;
    Material init = start;
    if (k == 0) {
      so_out.description = "start material";
    } else {
      // Redraw until the perturbed loop is itself valid (bounded).
      for (int attempt = 0; attempt < 100; ++attempt) {
        init = perturbed(start, theta_ref, o.perturbation, rng);
        if (is_valid(init, nullptr)) break;
      }
      so_out.description = "perturbed #" + std::to_string(k);
    }
    Block xv{}, xs{};
    parameters_from_coefficients(init.coeffs, theta_ref, xv, xs);
    ceres::Problem problem;
    build_problem(problem, setup, theta_ref, o, xv, xs);
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    so_out.initial_cost = summary.initial_cost;
    so_out.final_cost = summary.final_cost;
    so_out.iterations = static_cast<int>(summary.iterations.size());
    so_out.termination = termination_name(summary.termination_type);
    so_out.converged = summary.termination_type == ceres::CONVERGENCE;
    Material m = shape;
    m.coeffs = coefficients_from_parameters(xv.data(), xs.data(), theta_ref);
    if (!summary.IsSolutionUsable()) {
      so_out.invalid_reason = "Ceres: " + summary.message;
    } else {
      so_out.valid = is_valid(m, &so_out.invalid_reason);
    }
    if (so_out.valid && summary.final_cost < best_cost) {
      best_cost = summary.final_cost;
      best_v = xv;
      best_s = xs;
      res.best_start = k;
      res.converged = so_out.converged;
      res.termination = so_out.termination;
    }
    res.starts.push_back(std::move(so_out));
  }
  if (res.best_start < 0) {
    std::string why;
    for (std::size_t k = 0; k < res.starts.size(); ++k) {
      why += "\n  start " + std::to_string(k) + " (" + res.starts[k].description +
             "): " + res.starts[k].invalid_reason;
    }
    throw FitError("identify tensile: no start gave a valid material over " +
                   fmt(shape.theta_min_C) + ".." + fmt(shape.theta_max_C) + " C:" + why);
  }
  res.material = shape;
  res.material.coeffs = coefficients_from_parameters(best_v.data(), best_s.data(), theta_ref);

  // Residuals per log (plain, without the robust transform).
  double ss_all = 0;
  for (const auto& l : setup) {
    LogFit f;
    f.source = l.log->source;
    f.samples = l.log->size();
    f.initial_m = l.initial_m;
    f.temperature_min_C =
        *std::min_element(l.log->temperature_C.begin(), l.log->temperature_C.end());
    f.temperature_max_C =
        *std::max_element(l.log->temperature_C.begin(), l.log->temperature_C.end());
    f.fitted_stress_Pa = predict_stress_Pa(res.material, *l.log, l.initial_m);
    double ss = 0;
    for (std::size_t i = 0; i < f.samples; ++i) {
      const double d = (f.fitted_stress_Pa[i] - l.log->stress_Pa[i]) / kMPa;
      ss += d * d;
      f.max_abs_MPa = std::max(f.max_abs_MPa, std::abs(d));
    }
    ss_all += ss;
    f.rms_MPa = std::sqrt(ss / static_cast<double>(f.samples));
    res.logs.push_back(std::move(f));
  }
  res.rms_MPa = std::sqrt(ss_all / static_cast<double>(n));

  // Jacobian at the optimum: rank and null space (column-normalised SVD).
  Block xv = best_v, xs = best_s;
  ceres::Problem problem;
  build_problem(problem, setup, theta_ref, o, xv, xs);
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = {xv.data(), xs.data()};
  double cost = 0;
  std::vector<double> r;
  ceres::CRSMatrix crs;
  problem.Evaluate(eo, &cost, &r, nullptr, &crs);
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(crs.num_rows, crs.num_cols);
  for (int i = 0; i < crs.num_rows; ++i) {
    for (int p = crs.rows[i]; p < crs.rows[i + 1]; ++p) J(i, crs.cols[p]) = crs.values[p];
  }
  Eigen::VectorXd norms = J.colwise().norm().transpose();
  const double max_norm = norms.maxCoeff();
  std::vector<bool> unident(kParams, false);
  std::vector<int> live;
  for (int j = 0; j < kParams; ++j) {
    if (norms[j] <= 1e-12 * max_norm) {
      unident[j] = true;
    } else {
      live.push_back(j);
    }
  }
  int null_dims = kParams - static_cast<int>(live.size());
  std::vector<std::vector<std::string>> combos;  // null directions among the live columns
  if (!live.empty()) {
    Eigen::MatrixXd Jn(J.rows(), static_cast<Eigen::Index>(live.size()));
    for (std::size_t c = 0; c < live.size(); ++c) {
      Jn.col(static_cast<Eigen::Index>(c)) = J.col(live[c]) / norms[live[c]];
    }
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(Jn, Eigen::ComputeThinV);
    const Eigen::VectorXd s = svd.singularValues();
    for (Eigen::Index i = 0; i < s.size(); ++i) {
      if (s[i] >= o.null_space_tolerance * s[0]) continue;
      ++null_dims;
      std::vector<std::string> names;
      const Eigen::VectorXd v = svd.matrixV().col(i);
      for (Eigen::Index c = 0; c < v.size(); ++c) {
        if (std::abs(v[c]) > 0.2) {
          unident[static_cast<std::size_t>(live[static_cast<std::size_t>(c)])] = true;
          names.push_back(kParameterNames[live[static_cast<std::size_t>(c)]]);
        }
      }
      combos.push_back(names);
    }
  }
  res.rank = kParams - null_dims;
  const double dof = static_cast<double>(n) - res.rank;
  res.residual_variance_MPa2 = dof > 0 ? 2.0 * cost / dof : kNaN;  // SSR/(n - p)

  // Notes on what cannot be determined and why.
  {
    std::vector<std::string> zero_slopes, zero_other;
    for (int j = 0; j < kParams; ++j) {
      if (norms[j] > 1e-12 * max_norm) continue;
      (j >= kBlock ? zero_slopes : zero_other).push_back(kParameterNames[j]);
    }
    if (!zero_slopes.empty()) {
      const bool one_temperature = theta_hi - theta_lo < 1e-9;
      res.identifiability_notes.push_back(
          join(zero_slopes) + ": unidentifiable — " +
          (one_temperature
               ? "every log is at " + fmt(theta_lo, 4) +
                     " C, so these temperature slopes multiply (theta - theta_ref) = 0 in every "
                     "sample; logs at two or more temperatures are needed"
               : std::string("no sample depends on them")) +
          "; kept at the start material's values");
    }
    if (!zero_other.empty()) {
      res.identifiability_notes.push_back(
          join(zero_other) +
          ": unidentifiable — no sample depends on them (the logs never reach the part of the "
          "loop they shape); kept at the start material's values");
    }
    for (const auto& c : combos) {
      res.identifiability_notes.push_back(
          "the combination of " + join(c) +
          " is unidentifiable — the logs determine these only together (rank-deficient "
          "Jacobian, e.g. a loop side or vertex no log reaches, or temperatures too close to "
          "separate slope from value)");
    }
  }
  for (int j = 0; j < kParams; ++j)
    if (unident[j]) res.unidentifiable.push_back(kParameterNames[j]);

  // Covariance (dense SVD, null space dropped) scaled by sigma^2 = SSR/(n - rank).
  Eigen::MatrixXd C = Eigen::MatrixXd::Constant(kParams, kParams, kNaN);
  {
    ceres::Covariance::Options co;
    co.algorithm_type = ceres::DENSE_SVD;
    co.null_space_rank = -1;
    co.min_reciprocal_condition_number = 1e-14;
    ceres::Covariance cov(co);
    const std::vector<std::pair<const double*, const double*>> blocks = {
        {xv.data(), xv.data()}, {xv.data(), xs.data()}, {xs.data(), xs.data()}};
    if (cov.Compute(blocks, &problem)) {
      Eigen::Matrix<double, kParams, kParams, Eigen::RowMajor> cm;
      if (cov.GetCovarianceMatrix({xv.data(), xs.data()}, cm.data())) {
        C = cm * res.residual_variance_MPa2;
        res.covariance_ok = std::isfinite(res.residual_variance_MPa2);
      }
    }
  }
  const auto sigma_of = [&](const Eigen::VectorXd& g) {
    for (int j = 0; j < kParams; ++j)
      if (unident[j] && g[j] != 0.0) return kNaN;
    return res.covariance_ok ? std::sqrt(std::max(0.0, g.dot(C * g))) : kNaN;
  };
  const auto unit_vec = [](int j) {
    Eigen::VectorXd g = Eigen::VectorXd::Zero(kParams);
    g[j] = 1.0;
    return g;
  };
  const Eigen::Map<const Eigen::Matrix<double, kBlock, 1>> mv(best_v.data()), ms(best_s.data());
  for (int j = 0; j < kParams; ++j) {
    ParameterEstimate pe;
    pe.name = kParameterNames[j];
    const bool slope = j >= kBlock, stress = (j % kBlock) >= 4;
    pe.unit = stress ? (slope ? "MPa/K" : "MPa") : (slope ? "percent/K" : "percent");
    pe.value = slope ? ms[j - kBlock] : mv[j];
    pe.sigma = sigma_of(unit_vec(j));
    pe.identifiable = !unident[j];
    res.parameters.push_back(pe);
  }
  // File-form coefficients: e_a = xs/100, e_b = (xv - xs theta_ref)/100, p_a = xs, p_b = xv - xs
  // theta_ref.
  for (int group = 0; group < 4; ++group) {
    static const char* const keys[4] = {"e_a_per_K", "e_b", "p_a_MPa_per_K", "p_b_MPa"};
    static const char* const units[4] = {"1/K", "1", "MPa/K", "MPa"};
    for (int k = 0; k < 4; ++k) {
      const bool stress = group >= 2, slope_key = group % 2 == 0;
      const int idx = (stress ? 4 : 0) + k;
      const double scale = stress ? 1.0 : 1.0 / kPercent;
      Eigen::VectorXd g = Eigen::VectorXd::Zero(kParams);
      if (slope_key) {
        g[kBlock + idx] = scale;
      } else {
        g[idx] = scale;
        g[kBlock + idx] = -theta_ref * scale;
      }
      ParameterEstimate pe;
      pe.name = std::string(keys[group]) + "[" + std::to_string(k) + "]";
      pe.unit = units[group];
      pe.value = slope_key ? ms[idx] * scale : (mv[idx] - ms[idx] * theta_ref) * scale;
      pe.sigma = sigma_of(g);
      pe.identifiable = std::isfinite(pe.sigma) || !res.covariance_ok;
      res.coefficients.push_back(pe);
    }
  }
  // Vertices at each distinct log temperature (rounded to 0.1 K).
  std::set<double> temps;
  for (const auto& l : logs)
    for (double t : l.temperature_C) temps.insert(std::round(t * 10.0) / 10.0);
  const std::pair<const char*, std::array<double, 2>> corners[] = {
      {"af", {0, 0}}, {"ms", {0, 1}}, {"mf", {1, 1}}, {"as", {1, 0}}};
  for (double th : temps) {
    const auto at = models::coefficients_at(res.material.coeffs, th);
    for (const auto& [name, mx] : corners) {
      const double w[4] = {1.0, mx[1], mx[0], mx[0] * mx[1]};  // 1, xi, m, xi m
      Eigen::VectorXd ge = Eigen::VectorXd::Zero(kParams), gp = ge;
      for (int k = 0; k < 4; ++k) {
        ge[k] = w[k] / kPercent;
        ge[kBlock + k] = w[k] * (th - theta_ref) / kPercent;
        gp[4 + k] = w[k];
        gp[kBlock + 4 + k] = w[k] * (th - theta_ref);
      }
      const auto ss = models::strain_stress(at, mx[0], mx[1]);
      res.vertices.push_back(
          {name, th, ss.strain, sigma_of(ge), ss.stress_Pa / kMPa, sigma_of(gp)});
    }
  }
  // Strong correlations among the identifiable internal parameters.
  if (res.covariance_ok) {
    for (int a = 0; a < kParams; ++a) {
      for (int b = a + 1; b < kParams; ++b) {
        if (unident[a] || unident[b]) continue;
        const double d = std::sqrt(C(a, a) * C(b, b));
        if (!(d > 0)) continue;
        const double rr = C(a, b) / d;
        if (std::abs(rr) > o.correlation_threshold) {
          res.correlations.push_back({kParameterNames[a], kParameterNames[b], rr});
        }
      }
    }
  }
  return res;
}

PlotOutput write_fit_plots(const TensileFitResult& fit, const std::vector<TensileLog>& logs,
                           const std::string& dir, const std::string& stem) {
  PlotOutput out;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw FitError(dir + ": cannot create the plot directory: " + ec.message());
  const std::string gnuplot = trajectories::gnuplot_program();
  const bool have_gnuplot = trajectories::have_gnuplot();
  for (std::size_t k = 0; k < logs.size() && k < fit.logs.size(); ++k) {
    const TensileLog& log = logs[k];
    const LogFit& lf = fit.logs[k];
    const std::string base =
        (fs::path(dir) / (stem + "-" + fs::path(log.source).stem().string())).string();
    {
      std::ofstream csv(base + ".csv");
      if (!csv) throw FitError(base + ".csv: cannot write");
      csv << "# source: " << log.source << "\n# material: " << fit.material.name
          << "\nstrain,measured_stress_MPa,fitted_stress_MPa,temperature_C\n";
      for (std::size_t i = 0; i < log.size(); ++i) {
        csv << trajectories::format_number(log.strain[i]) << ","
            << trajectories::format_number(log.stress_Pa[i] / kMPa) << ","
            << trajectories::format_number(lf.fitted_stress_Pa[i] / kMPa) << ","
            << trajectories::format_number(log.temperature_C[i]) << "\n";
      }
      if (!csv) throw FitError(base + ".csv: write failed");
    }
    out.files.push_back(base + ".csv");
    if (!have_gnuplot) continue;
    const std::string script = base + ".gp";
    {
      std::ofstream gp(script);
      const std::string title =
          fs::path(log.source).filename().string() + ": RMS " + fmt(lf.rms_MPa, 3) + " MPa";
      gp << "set datafile separator ','\n"
         << "set key top left\nset grid\n"
         << "set xlabel 'strain (Green-Lagrange)'\nset ylabel 'stress (2nd PK), MPa'\n"
         << "set title \"" << title << "\" noenhanced\n";
      for (const auto& [term, ext] :
           {std::pair<const char*, const char*>{"pngcairo size 900,600", ".png"},
            {"svg size 900,600", ".svg"}}) {
        gp << "set terminal " << term << "\nset output '" << base << ext << "'\n"
           << "plot '" << base << ".csv' using 1:2 every ::1 with points pt 7 ps 0.3 "
           << "title 'measured', '' using 1:3 every ::1 with lines lw 2 title 'fitted'\n";
      }
    }
    const std::string cmd =
        trajectories::sh_quote(gnuplot) + " " + trajectories::sh_quote(script) + " >/dev/null 2>&1";
    if (std::system(cmd.c_str()) == 0) {
      out.files.push_back(base + ".png");
      out.files.push_back(base + ".svg");
      fs::remove(script, ec);
    } else {
      out.note = "gnuplot failed on " + script + " (kept for inspection)";
    }
  }
  if (!have_gnuplot) out.note = "gnuplot ('" + gnuplot + "') not found: PNG/SVG plots skipped";
  return out;
}

std::string material_file_header(const TensileFitResult& fit, const std::string& command_line) {
  std::ostringstream os;
  os << "# Made by: " << command_line << "\n";
  os << "# Fitted with Ceres to " << fit.logs.size() << " tensile log(s), " << fit.residuals
     << " samples; RMS " << fmt(fit.rms_MPa, 4) << " MPa; best of " << fit.starts.size()
     << " starts (" << fit.starts[static_cast<std::size_t>(fit.best_start)].description << ", "
     << fit.termination << ")\n";
  for (const auto& l : fit.logs) {
    os << "#   " << l.source << ": " << l.samples << " samples, " << fmt(l.temperature_min_C, 4)
       << ".." << fmt(l.temperature_max_C, 4) << " C, RMS " << fmt(l.rms_MPa, 4) << " MPa\n";
  }
  if (!fit.unidentifiable.empty()) {
    os << "# Not determined by these logs (kept at the start's values): "
       << join(fit.unidentifiable) << "\n";
  }
  return os.str();
}

}  // namespace smactl::identify
