// Thermal identification from heating transients (docs/identification.md):
//
// * free wire, lumped model 2.39: tau theta_dot + theta - theta_inf = c I^2, fitted with the
//   exact zero-order-hold recursion (current held from one row to the next) from each log's
//   first temperature; Ceres with automatic differentiation. Optionally H (W/(m^2 K)) instead
//   of tau and c, tied by LumpedThermal::from_physics for a round wire of known d, rho, c_p, r_el.
// * embedded wires, 2D FEM of the beam cross-section (5.17-5.28): the polypropylene's c_p and
//   kappa and the convection coefficient H (and theta_inf) from surface temperatures; positive
//   parameters fitted in log space, derivatives by central differences (the FEM is rebuilt and
//   refactored for every parameter set).
//
// Every fit reports residual RMS per log, standard deviations from ceres::Covariance scaled by
// s^2 = SSR / (n - p), correlations above 0.95, parameters the logs cannot determine (with the
// reason), and the solver's convergence status.
#pragma once

#include <smactl/models/beam_thermal.hpp>
#include <smactl/models/wire.hpp>

#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace smactl::identify {

/// A user-facing error in a transient log: what() is "FILE:LINE[:COLUMN]: reason".
class TransientLogError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A wire transient log (docs/formats.md: `time_s, current_A, temperature_C`), converted to s, A, deg C.
/// Rows are in file order with non-decreasing time. A missing temperature (NaN or empty cell) is
/// stored as NaN: the row's current still drives the model, the row is not fitted.
struct TransientLog {
  std::string source;
  std::vector<double> time_s, current_A, temperature_C;
  std::vector<int> line;                        ///< 1-based file line of each row
  std::map<std::string, std::string> metadata;  ///< '# key: value' lines
  std::vector<std::string> notes;               ///< what the reader handled (units, gaps, ...)
};

/// A beam transient log (docs/formats.md: `time_s, current_top_A, current_bottom_A, surface_top_C,
/// surface_bottom_C`), converted to s, A, deg C; missing surface temperatures are NaN.
struct BeamTransientLog {
  std::string source;
  std::vector<double> time_s, current_top_A, current_bottom_A, surface_top_C, surface_bottom_C;
  std::vector<int> line;
  std::map<std::string, std::string> metadata;
  std::vector<std::string> notes;
};

/// Parses a transient log. Accepted: CRLF, a UTF-8 BOM, blank lines, '#' metadata, extra columns
/// (ignored, noted), unit suffixes time_s|time_ms|time_min, current_A|current_mA,
/// temperature_C|temperature_K, NaN/empty temperatures (not fitted, noted), repeated time stamps
/// (a zero-length interval; both samples fitted), gaps (current held over them, noted). Refused
/// with TransientLogError naming file, line and reason: no header, a missing or duplicate
/// column, an unknown unit suffix, a row with too few or too many cells (a stray text line), a
/// non-numeric cell, NaN/inf/empty time or current, time going backwards, no fitted samples.
TransientLog parse_transient_log(const std::string& text, const std::string& source);
TransientLog read_transient_log(const std::string& path);
/// The same rules for beam logs (surface_*_C|_K, current_*_A|_mA).
BeamTransientLog parse_beam_transient_log(const std::string& text, const std::string& source);
BeamTransientLog read_beam_transient_log(const std::string& path);

/// One fitted parameter: value and standard deviation in its unit (sigma = inf when the logs
/// cannot determine it).
struct ThermalParameter {
  std::string name;  ///< the output key, e.g. "tau_s"
  double value = 0;
  double sigma = 0;
  bool identifiable = true;
};

/// Measured against fitted values of one log, for plots; `channels` names each series.
struct TransientFit {
  std::string source;
  int samples = 0;                                    ///< fitted residuals
  double rms_K = 0;                                   ///< residual RMS
  std::vector<std::string> channels;                  ///< e.g. {"temperature"}
  std::vector<double> time_s;                         ///< every row
  std::vector<std::vector<double>> measured, fitted;  ///< [channel][row], measured may be NaN
};

/// Everything a fit reports besides the values.
struct ThermalFitReport {
  std::vector<ThermalParameter> parameters;
  std::vector<std::vector<double>> correlation;  ///< parameters x parameters (NaN if unknown)
  /// "a/b: +0.97" for |correlation| > 0.95.
  std::vector<std::string> strong_correlations;
  /// Names of parameters the logs cannot determine, and why (one sentence each).
  std::vector<std::string> unidentifiable, unidentifiable_reasons;
  bool converged = false;
  std::string termination;  ///< Ceres' termination type and message
  int iterations = 0;
  int residuals = 0;            ///< n
  double residual_sigma_K = 0;  ///< s = sqrt(SSR / (n - p))
  double seconds = 0;           ///< solver wall time
  std::vector<TransientFit> logs;
  std::vector<std::string> notes;  ///< readers' notes, per log, prefixed with the source
};

/// Known physics of a round wire: with them the fit estimates H (W/(m^2 K)) and theta_inf, tau
/// and c following from LumpedThermal::from_physics.
struct WireGeometryMaterial {
  double diameter_m = 0, density_kg_per_m3 = 0, specific_heat_J_per_kgK = 0, resistivity_ohm_m = 0;
};

struct ThermalFitOptions {
  std::optional<WireGeometryMaterial> physics;
  int max_iterations = 200;
};

struct ThermalFit {
  models::LumpedThermal model;
  std::optional<double> heat_transfer_W_per_m2K;  ///< when fitted from physics
  ThermalFitReport report;
};

/// Fits tau, c, theta_inf (or H, theta_inf) of 2.39 to one or more logs. Throws
/// std::invalid_argument for an empty set or a log without fitted samples.
ThermalFit fit_lumped_thermal(const std::vector<TransientLog>& logs,
                              const ThermalFitOptions& options = {});

/// The lumped model along a log from `theta0_C` at the log's first row: exact ZOH, the current
/// of row k held until row k + 1. Returns one temperature per row.
std::vector<double> simulate_lumped(const models::LumpedThermal& model,
                                    const std::vector<double>& time_s,
                                    const std::vector<double>& current_A, double theta0_C);

/// `format: smactl-thermal/1` with tau_s, c_K_per_A2, ambient_C (heat_transfer_W_per_m2K) and
/// their sigma_* keys, the fit summary as comments.
std::string to_thermal_yaml(const ThermalFit& fit);

struct BeamThermalFitOptions {
  int refinement = 1;        ///< FEM mesh level (1 coarse, as in the thesis)
  double max_step_s = 0.25;  ///< FEM step: the log's step divided until at most this
  int max_iterations = 50;
};

struct BeamThermalFit {
  models::BeamThermalProperties properties;  ///< the rig's, with c_p, kappa, H, ambient fitted
  int refinement = 1;
  double step_s = 0;        ///< FEM step used
  ThermalFitReport report;  ///< parameters: specific_heat, conductivity, heat_transfer, ambient_C
};

/// Fits the matrix c_p, kappa, the convection H and theta_inf through the FEM of `section`
/// starting from `initial` (the rig's values; also supplies densities and the wire data). Each
/// log must start with the section at a uniform temperature (the mean of its first row's two
/// surfaces), e.g. at rest.
BeamThermalFit fit_beam_thermal(const std::vector<BeamTransientLog>& logs,
                                const models::BeamCrossSection& section,
                                const models::BeamThermalProperties& initial,
                                const BeamThermalFitOptions& options = {});

/// Surface temperatures of the FEM along a beam log's time stamps and currents (current of row
/// k held until row k + 1), from a uniform `theta0_C`. `step_s` is the FEM step; every interval
/// must be a whole number of steps within 10 % of a step. Returns {top, bottom} per row.
std::vector<std::vector<double>> simulate_beam_surfaces(const models::BeamCrossSection& section,
                                                        const models::BeamThermalProperties& props,
                                                        int refinement, double step_s,
                                                        const std::vector<double>& time_s,
                                                        const std::vector<double>& current_top_A,
                                                        const std::vector<double>& current_bottom_A,
                                                        double theta0_C);

/// The FEM step fit_beam_thermal uses for a log: its median interval divided into equal parts of
/// at most max_step_s.
double beam_fem_step(const BeamTransientLog& log, double max_step_s);

/// The fitted values under the rig file's `beam:` key names (to paste into a rig file), with
/// sigma_* comments and the fit summary.
std::string to_beam_thermal_yaml(const BeamThermalFit& fit, const std::string& rig_name);

}  // namespace smactl::identify
