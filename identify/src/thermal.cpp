#include <smactl/common/input.hpp>
#include <smactl/identify/thermal.hpp>

#include <ceres/ceres.h>

#include <Eigen/Dense>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <memory>
#include <numeric>
#include <set>
#include <sstream>

namespace smactl::identify {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
/// |correlation| above this is reported as strong.
constexpr double kStrongCorrelation = 0.95;
/// Singular values of the column-normalised Jacobian below this times the largest span a
/// direction the logs do not determine.
constexpr double kRankTolerance = 1e-7;
/// An interval longer than this many median intervals is reported as a gap.
constexpr double kGapFactor = 10.0;

/// A log's file name without directory and extension, for parameter names.
std::string log_name(const std::string& source) {
  const std::string stem = std::filesystem::path(source).stem().string();
  return stem.empty() ? source : stem;
}

std::string num(double v, int precision = 6) {
  std::ostringstream os;
  os << std::setprecision(precision) << v;
  return os.str();
}

// ---------------------------------------------------------------------------------------------
// Tolerant reader for transient logs

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

struct Unit {
  const char* suffix;
  double scale;  // SI value = scale * value + offset
  double offset;
};

struct Quantity {
  const char* base;         // column name without the unit suffix
  std::vector<Unit> units;  // the first is the canonical unit
  bool missing_allowed;     // NaN / empty cells are missing samples (else refused)
};

const std::vector<Unit> kTimeUnits{{"s", 1, 0}, {"ms", 1e-3, 0}, {"min", 60, 0}};
const std::vector<Unit> kCurrentUnits{{"A", 1, 0}, {"mA", 1e-3, 0}};
const std::vector<Unit> kTemperatureUnits{{"C", 1, 0}, {"K", 1, -273.15}};

struct RawLog {
  std::string source;
  std::vector<std::vector<double>> values;  // [quantity][row]
  std::vector<int> line;
  std::map<std::string, std::string> metadata;
  std::vector<std::string> notes;
};

std::string unit_list(const std::vector<Unit>& units) {
  std::string s;
  for (const auto& u : units) s += (s.empty() ? "" : ", ") + std::string(u.suffix);
  return s;
}

struct Cell {
  std::string text;
  int column;  // 1-based character column
};

std::vector<Cell> split(const std::string& line) {
  std::vector<Cell> cells;
  std::size_t start = 0;
  while (true) {
    const auto comma = line.find(',', start);
    const std::string raw =
        line.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    const auto lead = raw.find_first_not_of(" \t");
    cells.push_back(
        {trim(raw), static_cast<int>(start + (lead == std::string::npos ? 0 : lead)) + 1});
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return cells;
}

bool is_nan_text(const std::string& s) {
  std::string l;
  for (char c : s) l += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return l == "nan" || l == "-nan" || l == "+nan";
}

RawLog read_log(const std::string& text, const std::string& source,
                const std::vector<Quantity>& quantities, const char* kind, const char* hint) {
  RawLog log;
  log.source = source;
  log.values.assign(quantities.size(), {});
  const auto where = [&](int line, int column) {
    return source + ":" + std::to_string(line) + (column > 0 ? ":" + std::to_string(column) : "");
  };
  const bool bom = text.size() >= 3 && text.compare(0, 3, "\xEF\xBB\xBF") == 0;
  std::istringstream in(bom ? text.substr(3) : text);
  std::string line;
  int line_no = 0, header_line = 0;
  std::vector<std::string> header;
  std::vector<int> column_of(quantities.size(), -1);  // header index per quantity
  std::vector<const Unit*> unit_of(quantities.size(), nullptr);
  bool crlf = false;
  int missing = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') {
      line.pop_back();
      crlf = true;
    }
    const std::string tl = trim(line);
    if (tl.empty()) continue;
    if (tl[0] == '#') {
      const std::string body = trim(tl.substr(1));
      const auto colon = body.find(':');
      if (colon != std::string::npos && colon > 0)
        log.metadata[trim(body.substr(0, colon))] = trim(body.substr(colon + 1));
      continue;
    }
    const std::vector<Cell> cells = split(line);
    if (header.empty()) {
      header_line = line_no;
      std::set<std::string> seen;
      for (const auto& c : cells) {
        if (c.text.empty()) {
          throw TransientLogError(where(line_no, c.column) + ": empty column name in the header");
        }
        if (!seen.insert(c.text).second) {
          throw TransientLogError(where(line_no, c.column) + ": duplicate column '" + c.text + "'");
        }
        header.push_back(c.text);
      }
      std::vector<std::string> extra;
      for (std::size_t j = 0; j < header.size(); ++j) {
        bool used = false;
        for (std::size_t q = 0; q < quantities.size(); ++q) {
          const std::string prefix = std::string(quantities[q].base) + "_";
          if (header[j].rfind(prefix, 0) != 0) continue;
          const std::string suffix = header[j].substr(prefix.size());
          if (suffix.find('_') != std::string::npos) continue;  // another quantity
          const Unit* unit = nullptr;
          for (const auto& u : quantities[q].units)
            if (suffix == u.suffix) unit = &u;
          if (unit == nullptr) {
            throw TransientLogError(where(line_no, cells[j].column) + ": column '" + header[j] +
                                    "': unknown unit '" + suffix + "' for " + quantities[q].base +
                                    " (accepted: " + unit_list(quantities[q].units) + ")");
          }
          if (column_of[q] >= 0) {
            throw TransientLogError(where(line_no, cells[j].column) + ": columns '" +
                                    header[column_of[q]] + "' and '" + header[j] + "' both give " +
                                    quantities[q].base);
          }
          column_of[q] = static_cast<int>(j);
          unit_of[q] = unit;
          used = true;
          if (unit != &quantities[q].units.front()) {
            log.notes.push_back("column '" + header[j] + "' converted to " + quantities[q].base +
                                "_" + quantities[q].units.front().suffix);
          }
        }
        if (!used) extra.push_back(header[j]);
      }
      for (std::size_t q = 0; q < quantities.size(); ++q) {
        if (column_of[q] >= 0) continue;
        std::string have;
        for (const auto& h : header) have += (have.empty() ? "" : ", ") + h;
        throw TransientLogError(where(line_no, 0) + ": missing column '" + quantities[q].base +
                                "_" + quantities[q].units.front().suffix +
                                "' (or another unit: " + unit_list(quantities[q].units) +
                                ") for a " + kind + " (columns: " + have + ")" + hint);
      }
      if (!extra.empty()) {
        std::string e;
        for (const auto& x : extra) e += (e.empty() ? "'" : ", '") + x + "'";
        log.notes.push_back("extra column" + std::string(extra.size() > 1 ? "s " : " ") + e +
                            " ignored");
      }
      continue;
    }
    if (cells.size() != header.size()) {
      throw TransientLogError(where(line_no, 0) + ": " + std::to_string(cells.size()) + " cell" +
                              (cells.size() == 1 ? "" : "s") + ", the header (line " +
                              std::to_string(header_line) + ") has " +
                              std::to_string(header.size()) +
                              " (a stray text line? comment it out with '#')");
    }
    bool row_missing = false;
    for (std::size_t q = 0; q < quantities.size(); ++q) {
      const Cell& c = cells[static_cast<std::size_t>(column_of[q])];
      const std::string& name = header[static_cast<std::size_t>(column_of[q])];
      double v = kNaN;
      if (c.text.empty() || is_nan_text(c.text)) {
        if (!quantities[q].missing_allowed) {
          throw TransientLogError(where(line_no, c.column) + " (column '" + name +
                                  "'): " + (c.text.empty() ? "empty cell" : "'" + c.text + "'") +
                                  ": a " + quantities[q].base +
                                  " is required in every row (only temperatures may be missing)");
        }
        row_missing = true;
      } else {
        const input::Number num = input::parse_number(c.text);
        if (!num) {
          throw TransientLogError(where(line_no, c.column) + " (column '" + name + "'): " +
                                  input::number_problem(c.text, num.error));
        }
        v = num.value;
        v = unit_of[q]->scale * v + unit_of[q]->offset;
      }
      log.values[q].push_back(v);
    }
    missing += row_missing;
    log.line.push_back(line_no);
  }
  if (header.empty()) throw TransientLogError(source + ": no header row (and no data)");
  if (crlf) log.notes.push_back("CRLF line endings");
  if (missing > 0) {
    log.notes.push_back(std::to_string(missing) + " row" + (missing == 1 ? "" : "s") +
                        " with a missing (NaN or empty) temperature: not fitted, the current "
                        "still drives the model");
  }
  // Time: never backwards; exact repeats dropped, repeated stamps kept; gaps reported.
  if (log.line.size() < 2) {
    throw TransientLogError(where(header_line, 0) + ": " + std::to_string(log.line.size()) +
                            " data row" + (log.line.size() == 1 ? "" : "s") +
                            "; a transient needs at least 2");
  }
  const auto same = [](double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); };
  int repeated = 0, dropped = 0, first_dropped = 0;
  {
    std::size_t kept = 1;
    for (std::size_t i = 1; i < log.line.size(); ++i) {
      const double ti = log.values[0][i], tp = log.values[0][kept - 1];
      if (ti < tp) {
        throw TransientLogError(where(log.line[i], 0) + ": time " + num(ti, 10) +
                                " s goes backwards (line " + std::to_string(log.line[kept - 1]) +
                                " has " + num(tp, 10) +
                                " s): sort the log if it was written out of order, or split it "
                                "if it joins two runs");
      }
      if (ti == tp) {
        bool identical = true;
        for (const auto& column : log.values) identical &= same(column[i], column[kept - 1]);
        if (identical) {
          if (dropped++ == 0) first_dropped = log.line[i];
          continue;
        }
        ++repeated;
      }
      for (auto& column : log.values) column[kept] = column[i];
      log.line[kept] = log.line[i];
      ++kept;
    }
    for (auto& column : log.values) column.resize(kept);
    log.line.resize(kept);
  }
  if (dropped > 0) {
    log.notes.push_back("dropped " + std::to_string(dropped) + " repeated row" +
                        (dropped == 1 ? "" : "s") +
                        " (same time stamp and values as the row before), the first at line " +
                        std::to_string(first_dropped));
  }
  const std::vector<double>& t = log.values[0];
  std::vector<double> dt;
  for (std::size_t i = 1; i < t.size(); ++i)
    if (t[i] > t[i - 1]) dt.push_back(t[i] - t[i - 1]);
  if (dt.empty()) {
    throw TransientLogError(where(log.line.back(), 0) + ": every row has the same time stamp");
  }
  if (repeated > 0) {
    log.notes.push_back(std::to_string(repeated) + " repeated time stamp" +
                        (repeated == 1 ? "" : "s") +
                        " with different values (a current step or two readings at one instant): "
                        "kept as zero-length intervals, every sample fitted");
  }
  std::vector<double> sorted = dt;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2),
                   sorted.end());
  const double median = sorted[sorted.size() / 2];
  int gaps = 0;
  std::string first_gaps;
  for (std::size_t i = 1; i < t.size(); ++i) {
    if (t[i] - t[i - 1] > kGapFactor * median) {
      if (++gaps <= 3) {
        first_gaps += (first_gaps.empty() ? "" : "; ") + num(t[i] - t[i - 1], 4) +
                      " s between lines " + std::to_string(log.line[i - 1]) + " and " +
                      std::to_string(log.line[i]);
      }
    }
  }
  if (gaps > 0) {
    log.notes.push_back(std::to_string(gaps) + " gap" + (gaps == 1 ? "" : "s") + " longer than " +
                        num(kGapFactor, 2) + " x the median step " + num(median, 4) + " s (" +
                        first_gaps + (gaps > 3 ? "; ..." : "") +
                        "): the current of the row before a gap is assumed held over it");
  }
  return log;
}

std::string read_file_text(const std::string& path) {
  return input::read_file<TransientLogError>(path, input::kMaxCsvBytes, "transient log");
}

int finite_count(const std::vector<double>& v) {
  return static_cast<int>(
      std::count_if(v.begin(), v.end(), [](double x) { return std::isfinite(x); }));
}

// ---------------------------------------------------------------------------------------------
// Lumped model

/// Exact ZOH recursion of 2.39 along a log from its row `first`, templated on the scalar so
/// Ceres Jets differentiate it. Parameter layout: {tau_s, c_K_per_A2, ambient_C}.
template <class T>
void lumped_recursion(const TransientLog& log, std::size_t first, const T& tau, const T& c,
                      const T& ambient, const T& theta0,
                      T* theta_out /* one per row from first */) {
  using std::exp;
  T theta = theta0;
  theta_out[0] = theta;
  for (std::size_t i = first; i + 1 < log.time_s.size(); ++i) {
    const double dt = log.time_s[i + 1] - log.time_s[i];
    const double i2 = log.current_A[i] * log.current_A[i];
    const T decay = exp(-dt / tau);
    const T steady = ambient + c * i2;
    theta = steady + (theta - steady) * decay;
    theta_out[i + 1 - first] = theta;
  }
}

/// Residuals model - measured for the rows from `first` with a finite temperature. Parameters:
/// kPhysics false: {tau_s, c_K_per_A2, ambient_C}; true: {H_W_per_m2K, ambient_C} with
/// tau = tau_times_h / H, c = c_times_h / H (from_physics is proportional to 1/H); then the log's
/// initial temperature {theta0_C} (at row `first`).
template <bool kPhysics>
struct LumpedResidual {
  const TransientLog* log;
  std::size_t first;
  double tau_times_h = 0, c_times_h = 0;

  template <class T>
  bool operator()(const T* const p, const T* const theta0, T* residuals) const {
    T tau, c, ambient;
    if constexpr (kPhysics) {
      tau = T(tau_times_h) / p[0];
      c = T(c_times_h) / p[0];
      ambient = p[1];
    } else {
      tau = p[0];
      c = p[1];
      ambient = p[2];
    }
    std::vector<T> theta(log->time_s.size() - first);
    lumped_recursion(*log, first, tau, c, ambient, theta0[0], theta.data());
    int k = 0;
    for (std::size_t i = first; i < log->time_s.size(); ++i) {
      if (std::isfinite(log->temperature_C[i]))
        residuals[k++] = theta[i - first] - log->temperature_C[i];
    }
    return true;
  }
};

std::size_t first_finite(const std::vector<double>& v) {
  for (std::size_t i = 0; i < v.size(); ++i)
    if (std::isfinite(v[i])) return i;
  return v.size();
}

// ---------------------------------------------------------------------------------------------
// Statistics shared by both fits

struct ParameterInfo {
  std::string name;
  bool log_space = false;  // the solver's variable is log(value)
  bool offset = false;     // a temperature offset (theta_inf): scaled per 1 K, not relatively
};

/// Fills parameters, sigmas, correlations and identifiability from the solved problem with one
/// parameter block `x` of size p.
void analyse(ceres::Problem& problem, const std::vector<std::pair<double*, int>>& blocks,
             const std::vector<ParameterInfo>& info, ThermalFitReport& report) {
  const int p = static_cast<int>(info.size());
  std::vector<double> x;  // all parameters in block order
  std::vector<double*> block_ptrs;
  std::vector<const double*> const_ptrs;
  for (const auto& [ptr, size] : blocks) {
    block_ptrs.push_back(ptr);
    const_ptrs.push_back(ptr);
    x.insert(x.end(), ptr, ptr + size);
  }
  double cost = 0;
  ceres::CRSMatrix crs;
  std::vector<double> residuals;
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = block_ptrs;
  problem.Evaluate(eo, &cost, &residuals, nullptr, &crs);
  const int n = static_cast<int>(residuals.size());
  report.residuals = n;
  const double ssr = 2 * cost;
  const double s2 = n > p ? ssr / (n - p) : kNaN;
  report.residual_sigma_K = std::sqrt(s2);
  Eigen::MatrixXd j = Eigen::MatrixXd::Zero(n, p);
  for (int r = 0; r < crs.num_rows; ++r)
    for (int k = crs.rows[r]; k < crs.rows[r + 1]; ++k) j(r, crs.cols[k]) = crs.values[k];

  // Identifiability: SVD of the Jacobian with columns in a common unit, K per relative change
  // of the parameter (log-space parameters already are; others times |value|, or per 1 K for an
  // offset such as theta_inf), so that a tiny column means "no effect" and not "large unit".
  Eigen::VectorXd norms(p);
  std::vector<bool> identifiable(p, true);
  std::vector<Eigen::VectorXd> null_directions;
  for (int k = 0; k < p; ++k) {
    norms[k] = info[k].log_space ? 1.0 : info[k].offset ? 1.0 : std::max(std::abs(x[k]), 1e-300);
    if (j.col(k).squaredNorm() == 0) {
      identifiable[k] = false;
      Eigen::VectorXd e = Eigen::VectorXd::Zero(p);
      e[k] = 1;
      null_directions.push_back(e);
    }
  }
  const Eigen::MatrixXd jn = j * norms.asDiagonal();
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(jn, Eigen::ComputeFullV);
  const Eigen::VectorXd sv = svd.singularValues();
  for (int k = 0; k < p; ++k) {
    if (sv[k] < kRankTolerance * sv[0]) {
      const Eigen::VectorXd v = svd.matrixV().col(k);
      bool known = false;
      for (int q = 0; q < p; ++q) known |= !identifiable[q] && std::abs(v[q]) > 0.999;
      if (known) continue;
      null_directions.push_back(v);
      for (int q = 0; q < p; ++q)
        if (std::abs(v[q]) > 0.1) identifiable[q] = false;
    }
  }
  const bool deficient = !null_directions.empty();

  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.null_space_rank = deficient ? -1 : 0;
  ceres::Covariance covariance(co);
  std::vector<std::pair<const double*, const double*>> pairs;
  for (std::size_t a = 0; a < blocks.size(); ++a)
    for (std::size_t b = a; b < blocks.size(); ++b)
      pairs.emplace_back(blocks[a].first, blocks[b].first);
  Eigen::MatrixXd cov = Eigen::MatrixXd::Constant(p, p, kNaN);
  bool have_cov = covariance.Compute(pairs, &problem);
  if (!have_cov && !deficient) {  // Ceres' own rank test is on unscaled J^T J
    co.null_space_rank = -1;
    ceres::Covariance retry(co);
    have_cov = retry.Compute(pairs, &problem);
    if (have_cov) have_cov = retry.GetCovarianceMatrix(const_ptrs, cov.data());
  } else if (have_cov) {
    have_cov = covariance.GetCovarianceMatrix(const_ptrs, cov.data());
  }
  // Ceres' covariance is (J^T J)^-1: scale by s^2. Matrix is symmetric, storage order moot.
  if (have_cov) cov *= s2;

  report.parameters.clear();
  report.correlation.assign(p, std::vector<double>(p, kNaN));
  for (int k = 0; k < p; ++k) {
    ThermalParameter e;
    e.name = info[k].name;
    e.value = info[k].log_space ? std::exp(x[k]) : x[k];
    e.identifiable = identifiable[k];
    double sigma = have_cov ? std::sqrt(std::max(0.0, cov(k, k))) : kNaN;
    if (info[k].log_space) sigma *= e.value;  // delta method: d value = value d log(value)
    e.sigma = identifiable[k] ? sigma : kInf;
    report.parameters.push_back(e);
  }
  report.strong_correlations.clear();
  for (int a = 0; a < p; ++a) {
    for (int b = 0; b < p; ++b) {
      if (have_cov && identifiable[a] && identifiable[b] && cov(a, a) > 0 && cov(b, b) > 0) {
        report.correlation[a][b] = cov(a, b) / std::sqrt(cov(a, a) * cov(b, b));
      }
    }
    report.correlation[a][a] = identifiable[a] ? 1.0 : kNaN;
  }
  for (int a = 0; a < p; ++a) {
    for (int b = a + 1; b < p; ++b) {
      const double r = report.correlation[a][b];
      if (std::isfinite(r) && std::abs(r) > kStrongCorrelation) {
        report.strong_correlations.push_back(info[a].name + "/" + info[b].name + ": " +
                                             (r > 0 ? "+" : "") + num(r, 4));
      }
    }
  }
  report.unidentifiable.clear();
  for (int k = 0; k < p; ++k)
    if (!identifiable[k]) report.unidentifiable.push_back(info[k].name);
  // Generic reasons from the null directions; the fits may replace them with specific ones.
  report.unidentifiable_reasons.clear();
  for (const auto& v : null_directions) {
    std::string combo;
    int members = 0;
    for (int q = 0; q < p; ++q) {
      if (std::abs(v[q]) > 0.1) {
        combo += (combo.empty() ? "" : ", ") + info[q].name;
        ++members;
      }
    }
    report.unidentifiable_reasons.push_back(
        members == 1 ? combo + ": the logs do not depend on it at all"
                     : combo + ": the logs determine only a combination of these (changing " +
                           "them together along one direction leaves every fitted sample "
                           "unchanged)");
  }
}

void solve(ceres::Problem& problem, int max_iterations, ThermalFitReport& report) {
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = max_iterations;
  so.function_tolerance = 1e-12;
  so.gradient_tolerance = 1e-12;
  so.parameter_tolerance = 1e-10;
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  ceres::Solver::Summary summary;
  const auto t0 = std::chrono::steady_clock::now();
  ceres::Solve(so, &problem, &summary);
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  report.converged = summary.termination_type == ceres::CONVERGENCE;
  report.termination = std::string(ceres::TerminationTypeToString(summary.termination_type)) +
                       ": " + summary.message;
  report.iterations = static_cast<int>(summary.iterations.size()) - 1;
}

double rms(const std::vector<double>& measured, const std::vector<double>& fitted,
           std::size_t first, int& count) {
  double s = 0;
  count = 0;
  for (std::size_t i = first; i < measured.size(); ++i) {
    if (std::isfinite(measured[i]) && std::isfinite(fitted[i])) {
      s += (fitted[i] - measured[i]) * (fitted[i] - measured[i]);
      ++count;
    }
  }
  return count > 0 ? std::sqrt(s / count) : kNaN;
}

/// Initial tau, c, theta_inf: for tau on a log grid the recursion is affine in (theta_inf, c),
/// so each tau has a linear least-squares optimum; the best tau wins.
void lumped_initial_guess(const std::vector<TransientLog>& logs,
                          const std::vector<std::size_t>& first, double& tau, double& c,
                          double& ambient) {
  double dt_min = kInf, duration = 0;
  for (const auto& log : logs) {
    for (std::size_t i = 1; i < log.time_s.size(); ++i) {
      const double d = log.time_s[i] - log.time_s[i - 1];
      if (d > 0) dt_min = std::min(dt_min, d);
    }
    duration = std::max(duration, log.time_s.back() - log.time_s.front());
  }
  const double lo = std::log(std::max(0.1 * dt_min, 1e-4)), hi = std::log(10 * duration);
  double best = kInf;
  tau = std::exp(0.5 * (lo + hi));
  c = 0;
  ambient = logs.front().temperature_C[first.front()];
  constexpr int kGrid = 48;
  for (int g = 0; g <= kGrid; ++g) {
    const double tau_g = std::exp(lo + (hi - lo) * g / kGrid);
    // theta_k = g0_k + g1_k theta_inf + g2_k c
    Eigen::Matrix2d a = Eigen::Matrix2d::Zero();
    Eigen::Vector2d b = Eigen::Vector2d::Zero();
    double yy = 0;
    for (std::size_t l = 0; l < logs.size(); ++l) {
      const TransientLog& log = logs[l];
      double g0 = log.temperature_C[first[l]], g1 = 0, g2 = 0;
      for (std::size_t i = first[l]; i + 1 < log.time_s.size(); ++i) {
        const double decay = std::exp(-(log.time_s[i + 1] - log.time_s[i]) / tau_g);
        g0 *= decay;
        g1 = decay * g1 + (1 - decay);
        g2 = decay * g2 + (1 - decay) * log.current_A[i] * log.current_A[i];
        const double y = log.temperature_C[i + 1];
        if (!std::isfinite(y)) continue;
        const Eigen::Vector2d row(g1, g2);
        a += row * row.transpose();
        b += row * (y - g0);
        yy += (y - g0) * (y - g0);
      }
    }
    const Eigen::Vector2d sol = a.completeOrthogonalDecomposition().solve(b);
    const double ssr = yy - 2 * sol.dot(b) + sol.dot(a * sol);
    if (ssr < best && std::isfinite(sol[0]) && std::isfinite(sol[1])) {
      best = ssr;
      tau = tau_g;
      ambient = sol[0];
      c = sol[1];
    }
  }
  if (!(c > 0)) c = 1.0;  // a positive start for the bound
}

/// The specific reasons a set of wire logs cannot determine tau, c or theta_inf.
void lumped_reasons(const std::vector<TransientLog>& logs, const std::vector<std::size_t>& first,
                    const models::LumpedThermal& fitted, bool physics, ThermalFitReport& report) {
  if (report.unidentifiable.empty()) return;
  std::set<double> squared;
  for (std::size_t l = 0; l < logs.size(); ++l)
    for (std::size_t i = first[l]; i + 1 < logs[l].time_s.size(); ++i)
      if (logs[l].time_s[i + 1] > logs[l].time_s[i])
        squared.insert(logs[l].current_A[i] * logs[l].current_A[i]);
  std::vector<std::string> reasons;
  const auto named = [&](const std::string& n) {
    return std::find(report.unidentifiable.begin(), report.unidentifiable.end(), n) !=
           report.unidentifiable.end();
  };
  if (squared.size() == 1) {
    const double i2 = *squared.begin();
    if (i2 == 0) {
      reasons.push_back(std::string(physics ? "heat_transfer_W_per_m2K" : "c_K_per_A2") +
                        ": no log heats the wire (every current is 0), so c I^2 is 0 throughout");
    } else if (!physics && named("c_K_per_A2") && named("ambient_C")) {
      reasons.push_back("c_K_per_A2, ambient_C: every log holds the same current (|I| = " +
                        num(std::sqrt(i2), 4) +
                        " A) throughout, so only the steady state "
                        "theta_inf + c I^2 = " +
                        num(fitted.steady_state_C(std::sqrt(i2)), 5) +
                        " C is determined; add a cooling phase (I = 0) or a log at another "
                        "current");
    }
  }
  if (named(physics ? "heat_transfer_W_per_m2K" : "tau_s")) {
    bool moves = false;
    for (const auto& log : logs) {
      double lo = kInf, hi = -kInf;
      for (double v : log.temperature_C)
        if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
      moves |= hi - lo > 1e-9;
    }
    if (!moves && !physics) {
      reasons.push_back(
          "tau_s: no log's temperature changes, so the time constant has no "
          "effect (each starts at its steady state and the current never changes)");
    }
  }
  if (!reasons.empty()) report.unidentifiable_reasons = reasons;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Readers

TransientLog parse_transient_log(const std::string& text, const std::string& source) {
  const std::vector<Quantity> q{{"time", kTimeUnits, false},
                                {"current", kCurrentUnits, false},
                                {"temperature", kTemperatureUnits, true}};
  RawLog raw = read_log(text, source, q, "wire transient log",
                        " (a beam log with current_top_A, ...? use `identify beam-thermal`)");
  TransientLog log;
  log.source = source;
  log.time_s = std::move(raw.values[0]);
  log.current_A = std::move(raw.values[1]);
  log.temperature_C = std::move(raw.values[2]);
  log.line = std::move(raw.line);
  log.metadata = std::move(raw.metadata);
  log.notes = std::move(raw.notes);
  if (finite_count(log.temperature_C) < 2) {
    throw TransientLogError(source + ": fewer than 2 rows with a temperature; nothing to fit");
  }
  return log;
}

TransientLog read_transient_log(const std::string& path) {
  return parse_transient_log(read_file_text(path), path);
}

BeamTransientLog parse_beam_transient_log(const std::string& text, const std::string& source) {
  const std::vector<Quantity> q{{"time", kTimeUnits, false},
                                {"current_top", kCurrentUnits, false},
                                {"current_bottom", kCurrentUnits, false},
                                {"surface_top", kTemperatureUnits, true},
                                {"surface_bottom", kTemperatureUnits, true}};
  RawLog raw = read_log(text, source, q, "beam transient log",
                        " (a wire log with current_A, temperature_C? use `identify thermal`)");
  BeamTransientLog log;
  log.source = source;
  log.time_s = std::move(raw.values[0]);
  log.current_top_A = std::move(raw.values[1]);
  log.current_bottom_A = std::move(raw.values[2]);
  log.surface_top_C = std::move(raw.values[3]);
  log.surface_bottom_C = std::move(raw.values[4]);
  log.line = std::move(raw.line);
  log.metadata = std::move(raw.metadata);
  log.notes = std::move(raw.notes);
  if (finite_count(log.surface_top_C) + finite_count(log.surface_bottom_C) < 4) {
    throw TransientLogError(source + ": fewer than 4 surface temperatures; nothing to fit");
  }
  return log;
}

BeamTransientLog read_beam_transient_log(const std::string& path) {
  return parse_beam_transient_log(read_file_text(path), path);
}

// ---------------------------------------------------------------------------------------------
// Lumped fit

std::vector<double> simulate_lumped(const models::LumpedThermal& model,
                                    const std::vector<double>& time_s,
                                    const std::vector<double>& current_A, double theta0_C) {
  if (time_s.size() != current_A.size()) {
    throw std::invalid_argument("simulate_lumped: " + std::to_string(time_s.size()) +
                                " times but " + std::to_string(current_A.size()) + " currents");
  }
  std::vector<double> theta(time_s.size());
  if (theta.empty()) return theta;
  theta[0] = theta0_C;
  for (std::size_t i = 0; i + 1 < time_s.size(); ++i)
    theta[i + 1] = model.step(theta[i], current_A[i], time_s[i + 1] - time_s[i]);
  return theta;
}

ThermalFit fit_lumped_thermal(const std::vector<TransientLog>& logs,
                              const ThermalFitOptions& options) {
  if (logs.empty()) throw std::invalid_argument("identify thermal: no logs");
  std::vector<std::size_t> first;
  ThermalFitReport report;
  for (const auto& log : logs) {
    if (log.time_s.size() != log.current_A.size() ||
        log.time_s.size() != log.temperature_C.size()) {
      throw std::invalid_argument(log.source + ": columns of different lengths");
    }
    const std::size_t f = first_finite(log.temperature_C);
    if (f + 1 >= log.time_s.size() || finite_count(log.temperature_C) < 2) {
      throw std::invalid_argument(log.source + ": fewer than 2 rows with a temperature");
    }
    first.push_back(f);
    for (const auto& n : log.notes) report.notes.push_back(log.source + ": " + n);
    if (f > 0) {
      report.notes.push_back(log.source + ": the first " + std::to_string(f) +
                             " rows have no temperature; the model starts at line " +
                             std::to_string(log.line.empty() ? 0 : log.line[f]));
    }
  }
  double tau0 = 0, c0 = 0, amb0 = 0;
  lumped_initial_guess(logs, first, tau0, c0, amb0);

  const bool physics = options.physics.has_value();
  double tau_times_h = 0, c_times_h = 0;
  std::vector<double> x;
  std::vector<ParameterInfo> info;
  if (physics) {
    const WireGeometryMaterial& w = *options.physics;
    models::WireThermalPhysics ph{w.density_kg_per_m3, w.specific_heat_J_per_kgK,
                                  w.resistivity_ohm_m, 1.0, w.diameter_m};
    const models::LumpedThermal unit_h = models::LumpedThermal::from_physics(ph, 0.0);
    tau_times_h = unit_h.tau_s;
    c_times_h = unit_h.c_K_per_A2;
    // Start H where the free fit's tau and c agree best (geometric mean).
    const double h0 = std::sqrt(tau_times_h / tau0 * c_times_h / std::max(c0, 1e-9));
    x = {std::isfinite(h0) && h0 > 0 ? h0 : 10.0, amb0};
    info = {{"heat_transfer_W_per_m2K"}, {"ambient_C", false, true}};
  } else {
    x = {tau0, c0, amb0};
    info = {{"tau_s"}, {"c_K_per_A2"}, {"ambient_C", false, true}};
  }
  // Each log's initial temperature is a parameter too, started at its first measured value:
  // pinning it to that noisy sample biases the early transient and makes the sigmas too small.
  std::vector<double> theta0(logs.size());
  ceres::Problem problem;
  for (std::size_t l = 0; l < logs.size(); ++l) {
    theta0[l] = logs[l].temperature_C[first[l]];
    const int n = finite_count(logs[l].temperature_C);
    ceres::CostFunction* cost = nullptr;
    if (physics) {
      cost = new ceres::AutoDiffCostFunction<LumpedResidual<true>, ceres::DYNAMIC, 2, 1>(
          new LumpedResidual<true>{&logs[l], first[l], tau_times_h, c_times_h}, n);
    } else {
      cost = new ceres::AutoDiffCostFunction<LumpedResidual<false>, ceres::DYNAMIC, 3, 1>(
          new LumpedResidual<false>{&logs[l], first[l]}, n);
    }
    problem.AddResidualBlock(cost, nullptr, x.data(), &theta0[l]);
  }
  // tau, c, H positive: lower bounds far below any physical value.
  problem.SetParameterLowerBound(x.data(), 0, physics ? 1e-9 : 1e-6);
  if (!physics) problem.SetParameterLowerBound(x.data(), 1, 0.0);
  solve(problem, options.max_iterations, report);
  std::vector<std::pair<double*, int>> blocks{{x.data(), static_cast<int>(x.size())}};
  for (std::size_t l = 0; l < logs.size(); ++l) {
    blocks.emplace_back(&theta0[l], 1);
    info.push_back({"initial_C[" + log_name(logs[l].source) + "]", false, true});
  }
  analyse(problem, blocks, info, report);

  ThermalFit fit;
  if (physics) {
    fit.model.tau_s = tau_times_h / x[0];
    fit.model.c_K_per_A2 = c_times_h / x[0];
    fit.model.ambient_C = x[1];
    fit.heat_transfer_W_per_m2K = x[0];
    // tau and c follow from H: report them with their (derived) sigma.
    const ThermalParameter h = report.parameters[0];  // a copy: push_back below reallocates
    report.parameters.push_back(
        {"tau_s", fit.model.tau_s, fit.model.tau_s * h.sigma / h.value, h.identifiable});
    report.parameters.push_back({"c_K_per_A2", fit.model.c_K_per_A2,
                                 fit.model.c_K_per_A2 * h.sigma / h.value, h.identifiable});
  } else {
    fit.model.tau_s = x[0];
    fit.model.c_K_per_A2 = x[1];
    fit.model.ambient_C = x[2];
  }
  lumped_reasons(logs, first, fit.model, physics, report);
  for (std::size_t l = 0; l < logs.size(); ++l) {
    const TransientLog& log = logs[l];
    TransientFit lf;
    lf.source = log.source;
    lf.channels = {"temperature"};
    lf.time_s = log.time_s;
    std::vector<double> fitted(log.time_s.size(), kNaN);
    const std::vector<double> tail_t(log.time_s.begin() + static_cast<long>(first[l]),
                                     log.time_s.end());
    const std::vector<double> tail_i(log.current_A.begin() + static_cast<long>(first[l]),
                                     log.current_A.end());
    const std::vector<double> sim = simulate_lumped(fit.model, tail_t, tail_i, theta0[l]);
    std::copy(sim.begin(), sim.end(), fitted.begin() + static_cast<long>(first[l]));
    lf.rms_K = rms(log.temperature_C, fitted, first[l], lf.samples);
    lf.measured = {log.temperature_C};
    lf.fitted = {fitted};
    report.logs.push_back(std::move(lf));
  }
  fit.report = std::move(report);
  return fit;
}

namespace {

void yaml_report(std::ostream& os, const ThermalFitReport& r) {
  os << "# fit: " << (r.converged ? "converged" : "NOT converged") << " after " << r.iterations
     << " iterations (" << r.termination << ")\n";
  os << "# residuals: " << r.residuals << ", sigma " << num(r.residual_sigma_K, 4) << " K\n";
  for (const auto& l : r.logs)
    os << "# log " << l.source << ": RMS " << num(l.rms_K, 4) << " K over " << l.samples
       << " samples\n";
  for (const auto& c : r.strong_correlations) os << "# strongly correlated: " << c << "\n";
  for (const auto& u : r.unidentifiable_reasons) os << "# NOT IDENTIFIABLE: " << u << "\n";
}

std::string sigma_text(const ThermalParameter& e) {
  return e.identifiable && std::isfinite(e.sigma) ? num(e.sigma, 4) : std::string(".inf");
}

const ThermalParameter* find_parameter(const ThermalFitReport& r, const std::string& name) {
  for (const auto& e : r.parameters)
    if (e.name == name) return &e;
  return nullptr;
}

}  // namespace

std::string to_thermal_yaml(const ThermalFit& fit) {
  std::ostringstream os;
  os << "# Lumped thermal model of a free wire (eq. 2.39): tau theta_dot + theta - theta_inf = "
        "c I^2,\n# identified by `smactl identify thermal`. sigma_*: one standard deviation "
        "(covariance\n# scaled by the residual variance); .inf: not determined by the logs.\n";
  os << "format: smactl-thermal/1\n";
  const auto key = [&](const std::string& name, double value, const char* comment) {
    const ThermalParameter* e = find_parameter(fit.report, name);
    os << name << ": " << num(value, 8) << "  # " << comment << "\n";
    if (e) os << "sigma_" << name << ": " << sigma_text(*e) << "\n";
  };
  key("tau_s", fit.model.tau_s, "thermal time constant, s");
  key("c_K_per_A2", fit.model.c_K_per_A2, "steady temperature rise per A^2, K/A^2");
  key("ambient_C", fit.model.ambient_C, "theta_inf, deg C");
  if (fit.heat_transfer_W_per_m2K) {
    key("heat_transfer_W_per_m2K", *fit.heat_transfer_W_per_m2K,
        "H; tau and c follow from it (LumpedThermal::from_physics)");
  }
  yaml_report(os, fit.report);
  return os.str();
}

// ---------------------------------------------------------------------------------------------
// Beam fit

namespace {

/// Steps of the FEM per interval of the log; refuses (file, line) an interval that is not a
/// whole number of steps within 10 %.
std::vector<int> beam_steps_per_interval(const std::vector<double>& time_s, double step_s,
                                         const std::string& source, const std::vector<int>& line) {
  std::vector<int> steps;
  for (std::size_t i = 0; i + 1 < time_s.size(); ++i) {
    const double d = (time_s[i + 1] - time_s[i]) / step_s;
    const double k = std::round(d);
    if (std::abs(d - k) > 0.1) {
      const std::string where = line.empty() ? source : source + ":" + std::to_string(line[i + 1]);
      throw TransientLogError(where + ": interval " + num(time_s[i + 1] - time_s[i], 6) +
                              " s is not a whole number of FEM steps of " + num(step_s, 6) +
                              " s (within 10 %); resample the log to a uniform step or choose "
                              "another --max-step");
    }
    steps.push_back(static_cast<int>(k));
  }
  return steps;
}

std::vector<std::vector<double>> simulate_surfaces(
    const models::BeamCrossSection& section, const models::BeamThermalProperties& props,
    int refinement, double step_s, const std::vector<int>& steps, const std::vector<double>& i_top,
    const std::vector<double>& i_bottom, std::size_t first, double theta0_C) {
  models::CrossSectionThermal fem(section, props, refinement, step_s);
  fem.reset(theta0_C);
  const std::size_t n = i_top.size();
  std::vector<std::vector<double>> out(2, std::vector<double>(n, kNaN));
  out[0][first] = fem.surface_temperature_C(models::BeamSide::top);
  out[1][first] = fem.surface_temperature_C(models::BeamSide::bottom);
  for (std::size_t i = first; i + 1 < n; ++i) {
    for (int s = 0; s < steps[i]; ++s) fem.step(i_top[i], i_bottom[i]);
    out[0][i + 1] = fem.surface_temperature_C(models::BeamSide::top);
    out[1][i + 1] = fem.surface_temperature_C(models::BeamSide::bottom);
  }
  return out;
}

/// Parameters {log c_p, log kappa, log H, theta_inf}.
models::BeamThermalProperties with_parameters(models::BeamThermalProperties p, const double* x) {
  p.matrix_specific_heat_J_per_kgK = std::exp(x[0]);
  p.matrix_conductivity_W_per_mK = std::exp(x[1]);
  p.heat_transfer_W_per_m2K = std::exp(x[2]);
  p.ambient_C = x[3];
  return p;
}

/// Residuals of one beam log; parameters {log c_p, log kappa, log H, theta_inf} and the log's
/// uniform initial temperature {theta0_C}.
struct BeamResidual {
  const BeamTransientLog* log;
  models::BeamCrossSection section;
  models::BeamThermalProperties base;
  int refinement;
  double step_s;
  std::vector<int> steps;
  std::size_t first;

  bool operator()(const double* const x, const double* const theta0, double* residuals) const {
    const models::BeamThermalProperties p = with_parameters(base, x);
    const auto s = simulate_surfaces(section, p, refinement, step_s, steps, log->current_top_A,
                                     log->current_bottom_A, first, theta0[0]);
    int k = 0;
    for (std::size_t i = first; i < log->time_s.size(); ++i) {
      if (std::isfinite(log->surface_top_C[i])) residuals[k++] = s[0][i] - log->surface_top_C[i];
      if (std::isfinite(log->surface_bottom_C[i]))
        residuals[k++] = s[1][i] - log->surface_bottom_C[i];
    }
    return true;
  }
};

std::size_t first_complete(const BeamTransientLog& log) {
  for (std::size_t i = 0; i < log.time_s.size(); ++i)
    if (std::isfinite(log.surface_top_C[i]) && std::isfinite(log.surface_bottom_C[i])) return i;
  return log.time_s.size();
}

}  // namespace

double beam_fem_step(const BeamTransientLog& log, double max_step_s) {
  if (!(max_step_s > 0)) throw std::invalid_argument("beam FEM step: max_step_s must be positive");
  std::vector<double> dt;
  for (std::size_t i = 1; i < log.time_s.size(); ++i)
    if (log.time_s[i] > log.time_s[i - 1]) dt.push_back(log.time_s[i] - log.time_s[i - 1]);
  if (dt.empty()) throw TransientLogError(log.source + ": no time step");
  std::nth_element(dt.begin(), dt.begin() + static_cast<long>(dt.size() / 2), dt.end());
  const double median = dt[dt.size() / 2];
  return median / std::ceil(median / max_step_s - 1e-9);
}

std::vector<std::vector<double>> simulate_beam_surfaces(const models::BeamCrossSection& section,
                                                        const models::BeamThermalProperties& props,
                                                        int refinement, double step_s,
                                                        const std::vector<double>& time_s,
                                                        const std::vector<double>& current_top_A,
                                                        const std::vector<double>& current_bottom_A,
                                                        double theta0_C) {
  if (time_s.size() != current_top_A.size() || time_s.size() != current_bottom_A.size()) {
    throw std::invalid_argument("simulate_beam_surfaces: columns of different lengths");
  }
  if (time_s.empty()) return {{}, {}};
  const auto steps = beam_steps_per_interval(time_s, step_s, "simulate_beam_surfaces", {});
  return simulate_surfaces(section, props, refinement, step_s, steps, current_top_A,
                           current_bottom_A, 0, theta0_C);
}

BeamThermalFit fit_beam_thermal(const std::vector<BeamTransientLog>& logs,
                                const models::BeamCrossSection& section,
                                const models::BeamThermalProperties& initial,
                                const BeamThermalFitOptions& options) {
  if (logs.empty()) throw std::invalid_argument("identify beam-thermal: no logs");
  ThermalFitReport report;
  // Parameter layout: {log c_p [J/(kg K)], log kappa [W/(m K)], log H [W/(m^2 K)], theta_inf [C]}.
  std::vector<double> x{std::log(initial.matrix_specific_heat_J_per_kgK),
                        std::log(initial.matrix_conductivity_W_per_mK),
                        std::log(std::max(initial.heat_transfer_W_per_m2K, 1e-3)),
                        initial.ambient_C};
  const std::vector<ParameterInfo> info{{"matrix.specific_heat_J_per_kgK", true},
                                        {"matrix.conductivity_W_per_mK", true},
                                        {"heat_transfer_W_per_m2K", true},
                                        {"ambient_C", false, true}};
  std::vector<double> steps_s;
  std::vector<double> theta0(logs.size());
  std::vector<ParameterInfo> all_info = info;
  ceres::Problem problem;
  for (std::size_t l = 0; l < logs.size(); ++l) {
    const BeamTransientLog& log = logs[l];
    const std::size_t first = first_complete(log);
    if (first + 1 >= log.time_s.size()) {
      throw TransientLogError(log.source +
                              ": no row with both surface temperatures to start the FEM from");
    }
    for (const auto& n : log.notes) report.notes.push_back(log.source + ": " + n);
    const double step = beam_fem_step(log, options.max_step_s);
    steps_s.push_back(step);
    // The section starts uniform (at rest); its temperature is fitted per log, started at the
    // mean of the first row's two surfaces, which also starts theta_inf.
    theta0[l] = 0.5 * (log.surface_top_C[first] + log.surface_bottom_C[first]);
    if (l == 0) x[3] = theta0[l];
    all_info.push_back({"initial_C[" + log_name(log.source) + "]", false, true});
    int n = 0;
    for (std::size_t i = first; i < log.time_s.size(); ++i)
      n += std::isfinite(log.surface_top_C[i]) + std::isfinite(log.surface_bottom_C[i]);
    auto* functor =
        new BeamResidual{&log,    section,
                         initial, options.refinement,
                         step,    beam_steps_per_interval(log.time_s, step, log.source, log.line),
                         first};
    ceres::NumericDiffOptions nd;
    nd.relative_step_size = 1e-5;
    problem.AddResidualBlock(
        new ceres::NumericDiffCostFunction<BeamResidual, ceres::CENTRAL, ceres::DYNAMIC, 4, 1>(
            functor, ceres::TAKE_OWNERSHIP, n, nd),
        nullptr, x.data(), &theta0[l]);
  }
  solve(problem, options.max_iterations, report);
  std::vector<std::pair<double*, int>> blocks{{x.data(), 4}};
  for (auto& t : theta0) blocks.emplace_back(&t, 1);
  analyse(problem, blocks, all_info, report);

  BeamThermalFit fit;
  fit.properties = with_parameters(initial, x.data());
  fit.refinement = options.refinement;
  fit.step_s = steps_s.front();
  for (std::size_t l = 0; l < logs.size(); ++l) {
    const BeamTransientLog& log = logs[l];
    const std::size_t first = first_complete(log);
    const auto s =
        simulate_surfaces(section, fit.properties, options.refinement, steps_s[l],
                          beam_steps_per_interval(log.time_s, steps_s[l], log.source, log.line),
                          log.current_top_A, log.current_bottom_A, first, theta0[l]);
    TransientFit lf;
    lf.source = log.source;
    lf.channels = {"surface_top", "surface_bottom"};
    lf.time_s = log.time_s;
    lf.measured = {log.surface_top_C, log.surface_bottom_C};
    lf.fitted = s;
    int n_top = 0, n_bottom = 0;
    const double r_top = rms(log.surface_top_C, s[0], first, n_top);
    const double r_bottom = rms(log.surface_bottom_C, s[1], first, n_bottom);
    lf.samples = n_top + n_bottom;
    lf.rms_K = std::sqrt((r_top * r_top * n_top + r_bottom * r_bottom * n_bottom) /
                         std::max(1, lf.samples));
    report.logs.push_back(std::move(lf));
  }
  if (!report.unidentifiable.empty()) {
    bool heated = false;
    for (const auto& log : logs)
      for (std::size_t i = 0; i < log.time_s.size(); ++i)
        heated |= log.current_top_A[i] != 0 || log.current_bottom_A[i] != 0;
    if (!heated) {
      report.unidentifiable_reasons.insert(
          report.unidentifiable_reasons.begin(),
          "no log heats the wires (every current is 0): the section stays at its initial "
          "temperature and only theta_inf can be seen");
    }
  }
  fit.report = std::move(report);
  return fit;
}

std::string to_beam_thermal_yaml(const BeamThermalFit& fit, const std::string& rig_name) {
  std::ostringstream os;
  const auto sigma = [&](const std::string& name) {
    const ThermalParameter* e = find_parameter(fit.report, name);
    return e ? sigma_text(*e) : std::string("?");
  };
  os << "# Beam cross-section thermal parameters identified by `smactl identify beam-thermal`\n"
        "# (2D FEM of thesis 5.17-5.28, refinement "
     << fit.refinement << ", step " << num(fit.step_s, 6) << " s) for rig '" << rig_name
     << "'.\n# Paste the beam: entries into the rig file. sigma: one standard deviation; "
        "densities\n# and the wire data were held at the rig's values (only rho c_p is seen, so "
        "c_p\n# assumes the rig's matrix density).\n";
  os << "format: smactl-beam-thermal/1\n";
  os << "rig: " << rig_name << "\n";
  os << "beam:\n";
  os << "  matrix: {specific_heat_J_per_kgK: "
     << num(fit.properties.matrix_specific_heat_J_per_kgK, 6)
     << ", conductivity_W_per_mK: " << num(fit.properties.matrix_conductivity_W_per_mK, 6) << "}\n";
  os << "  heat_transfer_W_per_m2K: " << num(fit.properties.heat_transfer_W_per_m2K, 6) << "\n";
  os << "ambient_C: " << num(fit.properties.ambient_C, 6) << "  # theta_inf during the logs\n";
  os << "sigma:\n";
  os << "  matrix.specific_heat_J_per_kgK: " << sigma("matrix.specific_heat_J_per_kgK") << "\n";
  os << "  matrix.conductivity_W_per_mK: " << sigma("matrix.conductivity_W_per_mK") << "\n";
  os << "  heat_transfer_W_per_m2K: " << sigma("heat_transfer_W_per_m2K") << "\n";
  os << "  ambient_C: " << sigma("ambient_C") << "\n";
  yaml_report(os, fit.report);
  return os.str();
}

}  // namespace smactl::identify
