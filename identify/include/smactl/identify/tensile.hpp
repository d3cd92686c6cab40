// Fitting a material (the 16 bilinear coefficients, eqs. 2.22-2.26) to tensile logs with Ceres
// (`smactl identify tensile`, docs/identification.md).
//
// The residual runs the constitutive model along each log's history — the strain driver
// (return mapping 2.20-2.21 with the committed state carried from row to row, hysteresis and
// all), driven by the logged strain and temperature — and compares with the logged stress:
//   r_i = (p_model(e_1..e_i, theta_1..theta_i; x) - p_i) / 1 MPa,      one residual per sample.
// Initial state per log: m = 0 (austenite) unless the options or the log's '# initial_m:' say.
// Derivatives: ceres::Jet through the templated model (models/constitutive.hpp).
//
// Parameter layout (16, in two blocks of 8 so that slopes and values decouple):
//   values at theta_ref: x_v = [e1..e4 (percent), p1..p4 (MPa)] evaluated at theta_ref,
//   slopes:              x_s = [e1a..e4a (percent/K), p1a..p4a (MPa/K)],
// so e_k(theta) = (x_v[k] + x_s[k] (theta - theta_ref)) / 100 and p_k likewise in MPa (2.26).
// theta_ref is the sample-weighted mean temperature of the logs: slopes and values are then
// nearly uncorrelated, and with logs at one temperature the slopes' Jacobian columns vanish
// exactly — they are reported as unidentifiable by name, and stay at the start's values.
//
// Robust losses act per sample: the residual is replaced by sign(r) sqrt(rho(r^2)), whose square
// is rho (Huber: rho = r^2 for |r| <= delta, 2 delta |r| - delta^2 beyond; Cauchy:
// rho = delta^2 log(1 + r^2/delta^2)); Ceres's own LossFunction would act on a whole log.
//
// Validity: after every solve the material is checked with models::validate over the result's
// temperature range; invalid solutions are discarded and further starts are run. Starts: the
// start material, then deterministic perturbations of its loop (seeded generator).
#pragma once

#include <smactl/identify/logs.hpp>
#include <smactl/models/material.hpp>

#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace smactl::identify {

/// A fit that found no valid material, or was asked something impossible.
class FitError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class LossKind { none, huber, cauchy };
const char* to_string(LossKind k);

struct TensileFitOptions {
  /// The first start; the others perturb its loop. Default: models::default_material().
  std::optional<models::Material> start;
  int starts = 8;              ///< total number of starts (>= 1)
  unsigned seed = 1;           ///< for the perturbed starts
  double perturbation = 0.15;  ///< relative spread of the perturbed starts' vertices
  LossKind loss = LossKind::none;
  double loss_scale_MPa = 5.0;  ///< delta of the robust loss, MPa
  /// Initial martensite fraction for every log, overriding the logs' '# initial_m:'; default 0.
  std::optional<double> initial_m;
  /// Range the result is valid and checked on; default: the start's range widened to the logs'.
  std::optional<std::pair<double, double>> temperature_range_C;
  int max_iterations = 200;     ///< per start
  std::string name = "fitted";  ///< material name in the result
  double correlation_threshold = 0.95;
  /// A direction of parameter space is unidentifiable when its singular value of the
  /// column-normalised Jacobian is below this times the largest.
  double null_space_tolerance = 1e-7;
};

/// Outcome of one start.
struct StartOutcome {
  std::string description;  ///< "start material", "perturbed #3", ...
  double initial_cost = 0;  ///< 0.5 sum r^2, MPa^2
  double final_cost = 0;
  int iterations = 0;
  std::string termination;  ///< Ceres termination type
  bool converged = false;
  bool valid = false;
  std::string invalid_reason;  ///< models::validate's message
};

struct LogFit {
  std::string source;
  std::size_t samples = 0;
  double temperature_min_C = 0, temperature_max_C = 0;
  double initial_m = 0;
  double rms_MPa = 0;  ///< of p_model - p_logged
  double max_abs_MPa = 0;
  std::vector<double> fitted_stress_Pa;
};

/// One parameter with its standard deviation (sigma^2 = SSR/(n - rank) times the covariance).
struct ParameterEstimate {
  std::string name;  ///< e.g. "p_at_ref_MPa[1]", "e_a_per_K[0]", "p_b_MPa[2]"
  std::string unit;  ///< "1", "1/K", "MPa", "MPa/K"
  double value = 0;
  double sigma = 0;  ///< NaN when the covariance could not be computed
  bool identifiable = true;
};

/// A loop vertex at one temperature (af, ms, mf, as: Fig. 2.5) with standard deviations.
struct VertexEstimate {
  std::string vertex;
  double temperature_C = 0;
  double strain = 0, strain_sigma = 0;
  double stress_MPa = 0, stress_sigma_MPa = 0;
};

struct Correlation {
  std::string a, b;
  double r = 0;
};

struct TensileFitResult {
  models::Material material;  ///< the best valid fit
  double theta_ref_C = 0;
  bool converged = false;   ///< of the best start
  std::string termination;  ///< of the best start
  int best_start = -1;      ///< index into starts
  std::vector<StartOutcome> starts;
  std::size_t residuals = 0;          ///< n
  int rank = 0;                       ///< numerical rank of the Jacobian (<= 16)
  double rms_MPa = 0;                 ///< over all samples
  double residual_variance_MPa2 = 0;  ///< sigma^2 = SSR/(n - rank)
  bool covariance_ok = false;
  std::vector<LogFit> logs;
  /// Internal parameters (values at theta_ref, slopes): sigma from the covariance.
  std::vector<ParameterEstimate> parameters;
  /// The material file's 16 coefficients, sigma propagated linearly.
  std::vector<ParameterEstimate> coefficients;
  std::vector<VertexEstimate> vertices;     ///< at every distinct log temperature (rounded 0.1 K)
  std::vector<Correlation> correlations;    ///< |r| > threshold among the internal parameters
  std::vector<std::string> unidentifiable;  ///< parameter names
  std::vector<std::string> identifiability_notes;  ///< which and why
};

/// Fits. Throws FitError when no start gives a valid material (the message names the rules).
TensileFitResult fit_tensile(const std::vector<TensileLog>& logs,
                             const TensileFitOptions& options = {});

/// The model's stress along a log (strain driver, committed state carried row to row), Pa.
std::vector<double> predict_stress_Pa(const models::Material& material, const TensileLog& log,
                                      double initial_m = 0.0);
/// RMS of predicted minus logged stress, MPa.
double rms_stress_error_MPa(const models::Material& material, const TensileLog& log,
                            double initial_m = 0.0);

/// Files written by write_fit_plots, or why none were.
struct PlotOutput {
  std::vector<std::string> files;
  std::string note;  ///< e.g. "gnuplot not found: plots skipped"
};

/// Per log: `<dir>/<stem>-<log stem>.csv` (strain, measured and fitted stress) and, when gnuplot
/// is available (program from $SMACTL_GNUPLOT, default `gnuplot`), `.png` (pngcairo) and `.svg`
/// of measured and fitted stress against strain.
PlotOutput write_fit_plots(const TensileFitResult& fit, const std::vector<TensileLog>& logs,
                           const std::string& dir, const std::string& stem);

/// The header comment for the material file: how it was made, the numbers that qualify it.
std::string material_file_header(const TensileFitResult& fit, const std::string& command_line);

}  // namespace smactl::identify
