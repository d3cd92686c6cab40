#include <smactl/common/input.hpp>
#include <smactl/trajectories/trajectory.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <numbers>
#include <set>
#include <sstream>
#include <utility>

namespace smactl::trajectories {

namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr std::size_t kMaxRows = 10'000'000;

std::string num(double v) {
  return format_number(v);
}

/// A length in m as mm with 6 significant digits, for messages.
std::string mm(double m) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", 1e3 * m);
  return buf;
}

/// A known output column: its quantity (the name without the unit), unit, SI per unit and the
/// rig family it belongs to.
struct ColumnSpec {
  const char* name;
  const char* quantity;
  const char* unit;
  double si_per_unit;
  const char* family;
};

const std::vector<ColumnSpec>& specs() {
  static const std::vector<ColumnSpec> s = {
      {"q_mm", "q", "mm", 1e-3, "translational rig"},
      {"phi1_rad", "phi1", "rad", 1.0, "finger"},
      {"phi2_rad", "phi2", "rad", 1.0, "finger"},
      {"x_mm", "x", "mm", 1e-3, "finger"},
      {"y_mm", "y", "mm", 1e-3, "finger"},
      {"tip_force_x_N", "tip_force_x", "N", 1.0, "finger"},
      {"tip_force_y_N", "tip_force_y", "N", 1.0, "finger"},
      {"curvature_per_m", "curvature", "per_m", 1.0, "beam"},
      {"curvature1_per_m", "curvature1", "per_m", 1.0, "frame"},
      {"curvature2_per_m", "curvature2", "per_m", 1.0, "frame"},
      {"curvature3_per_m", "curvature3", "per_m", 1.0, "frame"},
      {"curvature4_per_m", "curvature4", "per_m", 1.0, "frame"},
  };
  return s;
}

const ColumnSpec* spec(const std::string& name) {
  for (const ColumnSpec& s : specs())
    if (name == s.name) return &s;
  return nullptr;
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

std::string unknown_column_message(const std::string& name) {
  // A known quantity with another unit, or none: say which unit the column takes.
  for (const ColumnSpec& s : specs()) {
    const std::string q = s.quantity;
    if (name == q || name.rfind(q + "_", 0) == 0) {
      return "output column '" + name + "' has an unknown unit: the column for " + q + " is '" +
             s.name + "' (in " + s.unit + ")";
    }
  }
  return "unknown output column '" + name + "' (known: " + join(known_output_columns()) + ")";
}

void require_finite(const std::string& what, const std::string& name, double v) {
  if (!std::isfinite(v)) {
    throw TrajectoryError(what + ": " + name + " = " + num(v) + ": must be a finite number");
  }
}

void require_positive(const std::string& what, const std::string& name, double v) {
  if (!(std::isfinite(v) && v > 0)) {
    throw TrajectoryError(what + ": " + name + " = " + num(v) +
                          ": must be a positive finite number");
  }
}

void check_wave(const std::string& what, const WaveParameters& p) {
  require_finite(what, "amplitude", p.amplitude);
  require_finite(what, "offset", p.offset);
  require_positive(what, "period_s", p.period_s);
  require_finite(what, "phase_rad", p.phase_rad);
}

/// Cycle position s = frac(t / T + phase / (2 pi)) in [0, 1). Within 1e-12 of a half cycle it
/// snaps onto it, so that grid times meant to fall on a jump (block, classic sawtooth) do.
double cycle_position(const WaveParameters& p, double t_s) {
  double x = t_s / p.period_s + p.phase_rad / kTwoPi;
  const double halves = std::round(2.0 * x);
  if (std::abs(2.0 * x - halves) < 1e-12 * std::max(1.0, std::abs(2.0 * x))) x = halves / 2.0;
  return x - std::floor(x);
}

/// Cell start column (1-based) of the j-th comma-separated cell of a line (as parse_csv).
int cell_column(const std::string& line, std::size_t j) {
  std::size_t start = 0;
  for (std::size_t k = 0; k < j; ++k) {
    const auto comma = line.find(',', start);
    if (comma == std::string::npos) return static_cast<int>(line.size()) + 1;
    start = comma + 1;
  }
  while (start < line.size() && (line[start] == ' ' || line[start] == '\t')) ++start;
  return static_cast<int>(start) + 1;
}

std::vector<std::string> text_lines(const std::string& text) {
  const bool bom = text.size() >= 3 && text.compare(0, 3, "\xEF\xBB\xBF") == 0;
  std::istringstream in(bom ? text.substr(3) : text);
  std::vector<std::string> lines;
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines.push_back(line);
  }
  return lines;
}

}  // namespace

// --------------------------------------------------------------------------- Trajectory

std::optional<std::size_t> Trajectory::find(const std::string& column) const {
  for (std::size_t i = 0; i < columns.size(); ++i)
    if (columns[i] == column) return i;
  return std::nullopt;
}

std::size_t Trajectory::require(const std::string& column) const {
  if (auto i = find(column)) return *i;
  throw TrajectoryError((source.empty() ? "trajectory" : source) + ": no column '" + column +
                        "' (columns: time_s" + (columns.empty() ? "" : ", " + join(columns)) + ")");
}

const std::vector<double>& Trajectory::column(const std::string& name) const {
  return values.at(require(name));
}

void Trajectory::add_column(const std::string& name, std::vector<double> column_values) {
  if (name == "time_s" || find(name)) {
    throw TrajectoryError("trajectory: duplicate column '" + name + "'");
  }
  if (column_values.size() != time_s.size()) {
    throw TrajectoryError("trajectory: column '" + name + "' has " +
                          std::to_string(column_values.size()) + " values, expected " +
                          std::to_string(time_s.size()) + " (one per time)");
  }
  columns.push_back(name);
  values.push_back(std::move(column_values));
}

double Trajectory::sample_period_s() const {
  if (time_s.size() < 2) {
    throw TrajectoryError("trajectory: a sample period needs at least two rows, it has " +
                          std::to_string(time_s.size()));
  }
  return (time_s.back() - time_s.front()) / static_cast<double>(time_s.size() - 1);
}

double Trajectory::duration_s() const {
  return time_s.empty() ? 0.0 : time_s.back() - time_s.front();
}

const std::vector<std::string>& known_output_columns() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n;
    for (const ColumnSpec& s : specs()) n.push_back(s.name);
    return n;
  }();
  return names;
}

double si_per_unit(const std::string& column) {
  if (const ColumnSpec* s = spec(column)) return s->si_per_unit;
  throw TrajectoryError(unknown_column_message(column));
}

std::string output_columns_problem(const std::vector<std::string>& columns, std::size_t& bad) {
  bad = 0;
  if (columns.empty()) return "no output column (known: " + join(known_output_columns()) + ")";
  std::set<std::string> seen;
  const ColumnSpec* first = nullptr;
  for (std::size_t i = 0; i < columns.size(); ++i) {
    bad = i;
    const ColumnSpec* s = spec(columns[i]);
    if (columns[i] == "time_s") return "duplicate column 'time_s'";
    if (!s) return unknown_column_message(columns[i]);
    if (!seen.insert(columns[i]).second) return "duplicate output column '" + columns[i] + "'";
    if (!first) {
      first = s;
    } else if (std::string(first->family) != s->family) {
      return "output column '" + columns[i] + "' (" + s->family + ") cannot be combined with '" +
             first->name + "' (" + first->family + ") in one trajectory";
    }
  }
  const auto index = [&](const char* n) {
    return static_cast<std::size_t>(std::find(columns.begin(), columns.end(), n) - columns.begin());
  };
  const auto has = [&](const char* n) { return seen.count(n) > 0; };
  const std::vector<std::pair<const char*, const char*>> pairs = {
      {"phi1_rad", "phi2_rad"}, {"x_mm", "y_mm"}, {"tip_force_x_N", "tip_force_y_N"}};
  for (const auto& [a, b] : pairs) {
    if (has(a) != has(b)) {
      bad = index(has(a) ? a : b);
      return "output column '" + std::string(has(a) ? a : b) + "' needs its partner '" +
             (has(a) ? b : a) + "'";
    }
  }
  if (has("tip_force_x_N") && !has("phi1_rad") && !has("x_mm")) {
    bad = index("tip_force_x_N");
    return "a tip force (tip_force_x_N, tip_force_y_N) needs the finger's desired motion: "
           "phi1_rad, phi2_rad or x_mm, y_mm";
  }
  if (std::string(first->family) == "frame") {
    for (const char* c :
         {"curvature1_per_m", "curvature2_per_m", "curvature3_per_m", "curvature4_per_m"}) {
      if (!has(c)) {
        bad = 0;
        return "a frame trajectory needs all four beams' curvatures: '" + std::string(c) +
               "' is missing";
      }
    }
  }
  return "";
}

void check_output_columns(const std::vector<std::string>& columns) {
  std::size_t bad = 0;
  const std::string problem = output_columns_problem(columns, bad);
  if (!problem.empty()) throw TrajectoryError("trajectory: " + problem);
}

void check_trajectory(const Trajectory& t) {
  const std::string what = t.source.empty() ? "trajectory" : t.source;
  check_output_columns(t.columns);
  if (t.values.size() != t.columns.size()) {
    throw TrajectoryError(what + ": " + std::to_string(t.columns.size()) + " columns but " +
                          std::to_string(t.values.size()) + " value columns");
  }
  if (t.time_s.empty()) throw TrajectoryError(what + ": no rows");
  for (std::size_t r = 0; r < t.time_s.size(); ++r) {
    if (!std::isfinite(t.time_s[r])) {
      throw TrajectoryError(what + ": row " + std::to_string(r) + ": time_s = " + num(t.time_s[r]) +
                            " is not finite");
    }
    if (r > 0 && !(t.time_s[r] > t.time_s[r - 1])) {
      throw TrajectoryError(what + ": row " + std::to_string(r) + ": time_s " + num(t.time_s[r]) +
                            " is not after the previous row's " + num(t.time_s[r - 1]) +
                            " (times must increase strictly)");
    }
  }
  for (std::size_t c = 0; c < t.columns.size(); ++c) {
    if (t.values[c].size() != t.time_s.size()) {
      throw TrajectoryError(what + ": column '" + t.columns[c] + "' has " +
                            std::to_string(t.values[c].size()) + " values, expected " +
                            std::to_string(t.time_s.size()) + " (one per time)");
    }
    for (std::size_t r = 0; r < t.time_s.size(); ++r) {
      if (!std::isfinite(t.values[c][r])) {
        throw TrajectoryError(what + ": column '" + t.columns[c] + "', row " + std::to_string(r) +
                              " (time_s " + num(t.time_s[r]) + "): value " + num(t.values[c][r]) +
                              " is not finite");
      }
    }
  }
}

// --------------------------------------------------------------------------- files

Trajectory parse_trajectory(const std::string& text, const std::string& source) {
  const CsvTable tab = parse_csv(text, source);
  const std::vector<std::string> lines = text_lines(text);
  const auto line_of = [&](int line_no) -> const std::string& {
    static const std::string empty;
    return line_no >= 1 && static_cast<std::size_t>(line_no) <= lines.size() ? lines[line_no - 1]
                                                                             : empty;
  };
  const auto at = [&](int line_no, int col) {
    return source + ":" + std::to_string(line_no) + ":" + std::to_string(col);
  };
  const std::size_t tcol = tab.require("time_s");
  Trajectory t;
  t.source = source;
  t.metadata = tab.metadata;
  std::vector<std::size_t> file_index;
  for (std::size_t j = 0; j < tab.columns.size(); ++j) {
    if (j == tcol) continue;
    t.columns.push_back(tab.columns[j]);
    file_index.push_back(j);
  }
  std::size_t bad = 0;
  const std::string problem = output_columns_problem(t.columns, bad);
  if (!problem.empty()) {
    const int col = t.columns.empty() ? 1 : cell_column(line_of(tab.header_line), file_index[bad]);
    throw CsvError(at(tab.header_line, col) + ": " + problem);
  }
  if (tab.rows.empty())
    throw CsvError(source + ":" + std::to_string(tab.header_line) +
                   ": no data rows after the header");
  t.values.assign(t.columns.size(), {});
  for (auto& v : t.values) v.reserve(tab.rows.size());
  t.time_s.reserve(tab.rows.size());
  for (std::size_t r = 0; r < tab.rows.size(); ++r) {
    const double time = tab.rows[r][tcol];
    if (r > 0 && !(time > t.time_s.back())) {
      const int line_no = tab.line_numbers[r];
      throw CsvError(at(line_no, cell_column(line_of(line_no), tcol)) +
                     " (column 'time_s'): " + "time_s " + num(time) +
                     " is not after the previous row's " + num(t.time_s.back()) + " (line " +
                     std::to_string(tab.line_numbers[r - 1]) + "): times must increase strictly");
    }
    t.time_s.push_back(time);
    for (std::size_t c = 0; c < t.columns.size(); ++c) {
      t.values[c].push_back(tab.rows[r][file_index[c]]);
    }
  }
  return t;
}

Trajectory read_trajectory_file(const std::string& path) {
  return parse_trajectory(input::read_file<CsvError>(path, input::kMaxCsvBytes, "trajectory file"), path);
}

void write_trajectory(std::ostream& os, const Trajectory& t,
                      const std::map<std::string, std::string>& metadata) {
  check_trajectory(t);
  std::map<std::string, std::string> meta = t.metadata;
  for (const auto& [k, v] : metadata) meta[k] = v;
  std::vector<std::string> header = {"time_s"};
  header.insert(header.end(), t.columns.begin(), t.columns.end());
  std::vector<std::vector<std::string>> rows;
  rows.reserve(t.rows());
  for (std::size_t r = 0; r < t.rows(); ++r) {
    std::vector<std::string> cells;
    cells.reserve(header.size());
    cells.push_back(num(t.time_s[r] + 0.0));  // + 0.0: a negative zero is written as 0
    for (const auto& v : t.values) cells.push_back(num(v[r] + 0.0));
    rows.push_back(std::move(cells));
  }
  write_csv(os, header, rows, meta);
}

// --------------------------------------------------------------------------- waveforms

Waveform::Waveform(std::string description, Function value, Function derivative)
    : description_(std::move(description)),
      value_(std::move(value)),
      derivative_(std::move(derivative)) {}

Waveform sinusoid(const WaveParameters& p) {
  check_wave("sinusoid", p);
  const double w = kTwoPi / p.period_s;  // rad/s
  return Waveform(
      "sinusoid: " + num(p.offset) + " + " + num(p.amplitude) + " sin(2 pi t / " + num(p.period_s) +
          " s + " + num(p.phase_rad) + ")",
      [p, w](double t) { return p.offset + p.amplitude * std::sin(w * t + p.phase_rad); },
      [p, w](double t) { return p.amplitude * w * std::cos(w * t + p.phase_rad); });
}

Waveform sawtooth(const WaveParameters& p, double rise_fraction) {
  check_wave("sawtooth", p);
  if (!(rise_fraction > 0 && rise_fraction <= 1)) {
    throw TrajectoryError("sawtooth: rise_fraction = " + num(rise_fraction) +
                          ": must be in (0, 1] (0.5 a symmetric triangle, 1 a classic sawtooth)");
  }
  const double r = rise_fraction;
  // u: position from the trough; the cycle (s = 0) starts half way up the rise.
  const auto u_of = [p, r](double t) {
    const double u = cycle_position(p, t) + 0.5 * r;
    return u >= 1.0 ? u - 1.0 : u;
  };
  return Waveform(
      "sawtooth: offset " + num(p.offset) + ", amplitude " + num(p.amplitude) + ", period " +
          num(p.period_s) + " s, rise fraction " + num(r),
      [p, r, u_of](double t) {
        const double u = u_of(t);
        if (u < r) return p.offset - p.amplitude + 2.0 * p.amplitude * u / r;
        return p.offset + p.amplitude - 2.0 * p.amplitude * (u - r) / (1.0 - r);
      },
      [p, r, u_of](double t) {
        const double u = u_of(t);
        if (u < r) return 2.0 * p.amplitude / (r * p.period_s);
        return -2.0 * p.amplitude / ((1.0 - r) * p.period_s);
      });
}

Waveform block(const WaveParameters& p) {
  check_wave("block", p);
  return Waveform(
      "block: offset " + num(p.offset) + ", amplitude " + num(p.amplitude) + ", period " +
          num(p.period_s) + " s, duty 0.5",
      [p](double t) {
        return cycle_position(p, t) < 0.5 ? p.offset + p.amplitude : p.offset - p.amplitude;
      },
      [](double) { return 0.0; });
}

Waveform hold(double value) {
  require_finite("hold", "value", value);
  return Waveform(
      "hold at " + num(value), [value](double) { return value; }, [](double) { return 0.0; });
}

Waveform ramp(double from, double to, double start_s, double duration_s) {
  require_finite("ramp", "from", from);
  require_finite("ramp", "to", to);
  require_finite("ramp", "start_s", start_s);
  require_positive("ramp", "duration_s", duration_s);
  const double slope = (to - from) / duration_s;
  const double end_s = start_s + duration_s;
  return Waveform(
      "ramp from " + num(from) + " to " + num(to) + " over [" + num(start_s) + ", " + num(end_s) +
          "] s",
      [=](double t) {
        if (t <= start_s) return from;
        if (t >= end_s) return to;
        return from + slope * (t - start_s);
      },
      [=](double t) { return t >= start_s && t < end_s ? slope : 0.0; });
}

Waveform sum_of(const std::vector<Waveform>& terms, double offset) {
  require_finite("sum", "offset", offset);
  if (terms.empty()) throw TrajectoryError("sum: needs at least one term");
  std::string d = "sum: " + num(offset);
  for (const Waveform& w : terms) d += " + (" + w.description() + ")";
  return Waveform(
      d,
      [terms, offset](double t) {
        double y = offset;
        for (const Waveform& w : terms) y += w.value(t);
        return y;
      },
      [terms](double t) {
        double y = 0;
        for (const Waveform& w : terms) y += w.derivative(t);
        return y;
      });
}

double total_duration_s(const std::vector<Piece>& pieces) {
  double t = 0;
  for (const Piece& p : pieces) t += p.duration_s;
  return t;
}

Waveform sequence_of(const std::vector<Piece>& pieces) {
  if (pieces.empty()) throw TrajectoryError("sequence: needs at least one piece");
  std::string d = "sequence:";
  for (std::size_t i = 0; i < pieces.size(); ++i) {
    require_positive("sequence, piece " + std::to_string(i + 1), "duration_s",
                     pieces[i].duration_s);
    d += (i ? "; then " : " ") + num(pieces[i].duration_s) + " s of (" +
         pieces[i].wave.description() + ")";
  }
  // the piece at t and t on its clock; past the end, the last piece at its end
  const auto locate = [pieces](double t, double& local) -> const Piece& {
    double start = 0;
    for (const Piece& p : pieces) {
      if (t < start + p.duration_s) {
        local = std::max(0.0, t - start);
        return p;
      }
      start += p.duration_s;
    }
    local = pieces.back().duration_s;
    return pieces.back();
  };
  const double end_s = total_duration_s(pieces);
  return Waveform(
      d,
      [locate](double t) {
        double local = 0;
        const Piece& p = locate(t, local);
        return p.wave.value(local);
      },
      [locate, end_s](double t) {
        if (t >= end_s) return 0.0;  // held
        double local = 0;
        const Piece& p = locate(t, local);
        return p.wave.derivative(local);
      });
}

WaveSpec parse_wave_spec(const std::string& spec) {
  const std::string what = "wave '" + spec + "'";
  const auto colon = spec.find(':');
  const std::string kind = spec.substr(0, colon);
  std::map<std::string, double> v;
  if (colon != std::string::npos) {
    std::stringstream ss(spec.substr(colon + 1));
    std::string item;
    while (std::getline(ss, item, ',')) {
      const auto eq = item.find('=');
      if (eq == std::string::npos || eq == 0) {
        throw TrajectoryError(what + ": '" + item + "' is not key=value");
      }
      const std::string key = item.substr(0, eq), text = item.substr(eq + 1);
      double x = 0;
      std::size_t used = 0;
      try {
        x = std::stod(text, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used == 0 || used != text.size() || !std::isfinite(x)) {
        throw TrajectoryError(what + ": key '" + key + "': '" + text + "' is not a finite number");
      }
      if (!v.emplace(key, x).second)
        throw TrajectoryError(what + ": key '" + key + "' given twice");
    }
  }
  std::set<std::string> allowed = {"duration"};
  const bool periodic = kind == "sinusoid" || kind == "sawtooth" || kind == "block";
  if (periodic) allowed.insert({"amplitude", "offset", "period", "phase"});
  if (kind == "sawtooth") allowed.insert("rise");
  if (kind == "hold") allowed.insert("value");
  if (kind == "ramp") allowed.insert({"from", "to"});
  if (!periodic && kind != "hold" && kind != "ramp") {
    throw TrajectoryError(what + ": unknown kind '" + kind +
                          "' (sinusoid, sawtooth, block, hold, ramp)");
  }
  for (const auto& [key, x] : v) {
    if (!allowed.count(key)) {
      std::string list;
      for (const std::string& a : allowed) list += (list.empty() ? "" : ", ") + a;
      throw TrajectoryError(what + ": key '" + key + "' does not apply to " + kind + " (" + list +
                            ")");
    }
  }
  const auto get = [&](const std::string& key, double dflt) {
    const auto it = v.find(key);
    return it == v.end() ? dflt : it->second;
  };
  const auto need = [&](const std::string& key) {
    const auto it = v.find(key);
    if (it == v.end()) throw TrajectoryError(what + ": " + kind + " needs " + key + "=");
    return it->second;
  };
  const double duration_s = get("duration", 0);
  if (v.count("duration") && !(duration_s > 0)) {
    throw TrajectoryError(what + ": key 'duration': " + num(duration_s) + " must be > 0 (s)");
  }
  if (kind == "hold") return {hold(need("value")), duration_s, 0};
  if (kind == "ramp") {
    if (!(duration_s > 0))
      throw TrajectoryError(what + ": ramp needs duration= (s), the time it takes");
    return {ramp(need("from"), need("to"), 0.0, duration_s), duration_s, 0};
  }
  WaveParameters p;
  p.amplitude = get("amplitude", 1.0);
  p.offset = get("offset", 0.0);
  p.period_s = get("period", 10.0);
  p.phase_rad = get("phase", 0.0);
  try {
    const Waveform w = kind == "sinusoid"   ? sinusoid(p)
                       : kind == "sawtooth" ? sawtooth(p, get("rise", 0.5))
                                            : block(p);
    return {w, duration_s, p.period_s};
  } catch (const TrajectoryError& e) {
    throw TrajectoryError(what + ": " + e.what());
  }
}

Waveform smooth_profile(double start_value, const std::vector<ProfileMove>& moves) {
  require_finite("smooth profile", "start value", start_value);
  struct Piece {
    double t0_s, t1_s, from, to;
  };
  std::vector<Piece> pieces;  // the moves, in time order
  double t = 0, v = start_value;
  for (std::size_t i = 0; i < moves.size(); ++i) {
    const std::string what = "smooth profile, move " + std::to_string(i + 1);
    require_finite(what, "target", moves[i].target);
    if (!(std::isfinite(moves[i].hold_s) && moves[i].hold_s >= 0)) {
      throw TrajectoryError(what + ": hold_s = " + num(moves[i].hold_s) +
                            ": must be a finite number >= 0");
    }
    require_positive(what, "move_s", moves[i].move_s);
    t += moves[i].hold_s;
    pieces.push_back({t, t + moves[i].move_s, v, moves[i].target});
    t += moves[i].move_s;
    v = moves[i].target;
  }
  // The piece that is moving at t, or the value held there.
  const auto locate = [pieces, start_value](double time, const Piece*& moving) {
    moving = nullptr;
    double held = start_value;
    for (const Piece& p : pieces) {
      if (time < p.t0_s) break;
      if (time < p.t1_s) {
        moving = &p;
        break;
      }
      held = p.to;
    }
    return held;
  };
  return Waveform(
      "smooth profile from " + num(start_value) + " with " + std::to_string(moves.size()) +
          " moves",
      [locate](double time) {
        const Piece* p = nullptr;
        const double held = locate(time, p);
        if (!p) return held;
        const double u = (time - p->t0_s) / (p->t1_s - p->t0_s);
        return p->from + (p->to - p->from) * u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
      },
      [locate](double time) {
        const Piece* p = nullptr;
        locate(time, p);
        if (!p) return 0.0;
        const double d = p->t1_s - p->t0_s;
        const double u = (time - p->t0_s) / d;
        return (p->to - p->from) * 30.0 * u * u * (1.0 - u) * (1.0 - u) / d;
      });
}

std::vector<double> uniform_times(double duration_s, double rate_Hz) {
  if (!(std::isfinite(duration_s) && duration_s > 0)) {
    throw TrajectoryError("duration_s = " + num(duration_s) +
                          ": must be a positive finite number of seconds");
  }
  if (!(std::isfinite(rate_Hz) && rate_Hz > 0)) {
    throw TrajectoryError("rate_Hz = " + num(rate_Hz) + ": must be a positive finite rate");
  }
  const double intervals = std::floor(duration_s * rate_Hz + 1e-9);
  if (intervals + 1 > static_cast<double>(kMaxRows)) {
    throw TrajectoryError("duration_s " + num(duration_s) + " at rate_Hz " + num(rate_Hz) +
                          " gives " + num(intervals + 1) + " rows; at most " +
                          std::to_string(kMaxRows));
  }
  const auto n = static_cast<std::size_t>(intervals) + 1;
  std::vector<double> t(n);
  for (std::size_t k = 0; k < n; ++k) t[k] = static_cast<double>(k) / rate_Hz;
  return t;
}

std::vector<double> sample_values(const Waveform& w, const std::vector<double>& time_s) {
  std::vector<double> y(time_s.size());
  for (std::size_t k = 0; k < time_s.size(); ++k) y[k] = w.value(time_s[k]);
  return y;
}

std::vector<double> sample_derivative(const Waveform& w, const std::vector<double>& time_s) {
  std::vector<double> y(time_s.size());
  for (std::size_t k = 0; k < time_s.size(); ++k) y[k] = w.derivative(time_s[k]);
  return y;
}

Trajectory sample(const Waveform& w, double duration_s, double rate_Hz, const std::string& column) {
  Trajectory t;
  t.time_s = uniform_times(duration_s, rate_Hz);
  t.add_column(column, sample_values(w, t.time_s));
  return t;
}

// --------------------------------------------------------------------------- finger

bool finger_joint_angles(const models::FingerGeometry& g, double x_m, double y_m,
                         ElbowBranch branch, double& phi1_rad, double& phi2_rad) {
  double phi1 = 0, phi2 = 0;
  if (!models::finger_inverse_kinematics(g, x_m, y_m, phi1, phi2)) return false;
  if (branch == ElbowBranch::negative) {
    // the mirror solution of 4.2 about the line from joint 1 to the tip
    phi1 += 2.0 * std::atan2(g.L2_m * std::sin(phi2), g.L1_m + g.L2_m * std::cos(phi2));
    phi2 = -phi2;
  }
  phi1_rad = phi1;
  phi2_rad = phi2;
  return true;
}

std::array<double, 2> finger_joint_rates(const models::FingerGeometry& g, double phi1_rad,
                                         double phi2_rad, double x_dot_m_per_s,
                                         double y_dot_m_per_s) {
  const std::array<double, 4> J = models::finger_jacobian(g, phi1_rad, phi2_rad);  // 4.3
  const double det = J[0] * J[3] - J[1] * J[2];
  if (std::abs(det) < 1e-12) {
    throw TrajectoryError("finger at phi1 = " + num(phi1_rad) + " rad, phi2 = " + num(phi2_rad) +
                          " rad is singular (det J = " + num(det) +
                          " m^2): the tip velocity does not determine the joint rates");
  }
  return {(J[3] * x_dot_m_per_s - J[1] * y_dot_m_per_s) / det,
          (-J[2] * x_dot_m_per_s + J[0] * y_dot_m_per_s) / det};
}

Trajectory finger_circle(const TipCircle& c, double duration_s, double rate_Hz,
                         const models::FingerGeometry& g, ElbowBranch branch) {
  require_finite("finger tip circle", "centre_x_m", c.centre_x_m);
  require_finite("finger tip circle", "centre_y_m", c.centre_y_m);
  if (!(std::isfinite(c.radius_m) && c.radius_m >= 0)) {
    throw TrajectoryError("finger tip circle: radius_m = " + num(c.radius_m) +
                          ": must be a finite number >= 0");
  }
  require_positive("finger tip circle", "period_s", c.period_s);
  require_finite("finger tip circle", "phase_rad", c.phase_rad);
  Trajectory t;
  t.time_s = uniform_times(duration_s, rate_Hz);
  const std::size_t n = t.rows();
  std::vector<double> phi1(n), phi2(n), x_mm(n), y_mm(n);
  const double w = kTwoPi / c.period_s;
  for (std::size_t k = 0; k < n; ++k) {
    const double a = w * t.time_s[k] + c.phase_rad;
    const double x = c.centre_x_m + c.radius_m * std::cos(a);  // 4.12
    const double y = c.centre_y_m + c.radius_m * std::sin(a);
    double p1 = 0, p2 = 0;
    if (!finger_joint_angles(g, x, y, branch, p1, p2)) {
      const double d = std::hypot(x, y - g.L0_m);
      throw TrajectoryError("finger tip circle: the point (x, y) = (" + mm(x) + ", " + mm(y) +
                            ") mm at t = " + num(t.time_s[k]) + " s is out of reach: it lies " +
                            mm(d) + " mm from joint 1 at (0, " + mm(g.L0_m) +
                            ") mm, the finger reaches [" + mm(std::abs(g.L1_m - g.L2_m)) + ", " +
                            mm(g.L1_m + g.L2_m) + "] mm");
    }
    if (k > 0) p1 += kTwoPi * std::round((phi1[k - 1] - p1) / kTwoPi);  // continuous phi1
    phi1[k] = p1;
    phi2[k] = p2;
    x_mm[k] = 1e3 * x;
    y_mm[k] = 1e3 * y;
  }
  t.add_column("phi1_rad", std::move(phi1));
  t.add_column("phi2_rad", std::move(phi2));
  t.add_column("x_mm", std::move(x_mm));
  t.add_column("y_mm", std::move(y_mm));
  return t;
}

Trajectory finger_tip_load(const models::TipSpringLoad& load, double duration_s, double rate_Hz,
                           const models::FingerGeometry& g, std::array<double, 2> hold_phi_rad) {
  const std::string what = "finger tip load";
  require_finite(what, "stiffness_N_per_m", load.stiffness_N_per_m);
  require_finite(what, "rest_length_m", load.rest_length_m);
  require_finite(what, "end_mean_m", load.end_mean_m);
  require_finite(what, "end_amplitude_m", load.end_amplitude_m);
  require_positive(what, "period_s", load.period_s);
  require_finite(what, "phi1_rad", hold_phi_rad[0]);
  require_finite(what, "phi2_rad", hold_phi_rad[1]);
  Trajectory t;
  t.time_s = uniform_times(duration_s, rate_Hz);
  const std::size_t n = t.rows();
  const models::Vec2<double> r = models::finger_tip(g, hold_phi_rad[0], hold_phi_rad[1]);  // 4.2
  std::vector<double> fy(n);
  for (std::size_t k = 0; k < n; ++k) fy[k] = load.force_y_N(t.time_s[k], r.y);  // 4.14-4.15
  t.add_column("phi1_rad", std::vector<double>(n, hold_phi_rad[0]));
  t.add_column("phi2_rad", std::vector<double>(n, hold_phi_rad[1]));
  t.add_column("x_mm", std::vector<double>(n, 1e3 * r.x));
  t.add_column("y_mm", std::vector<double>(n, 1e3 * r.y));
  t.add_column("tip_force_x_N", std::vector<double>(n, 0.0));
  t.add_column("tip_force_y_N", std::move(fy));
  return t;
}

double tip_force_y_rate_N_per_s(const models::TipSpringLoad& load, double t_s) {
  const double w = kTwoPi / load.period_s;
  return load.stiffness_N_per_m * load.end_amplitude_m * w * std::cos(w * t_s);  // d/dt 4.15
}

// --------------------------------------------------------------------------- frame

const char* to_string(FrameShape s) {
  switch (s) {
    case FrameShape::sphere:
      return "sphere";
    case FrameShape::cylinder:
      return "cylinder";
    case FrameShape::saddle:
      return "saddle";
  }
  return "?";
}

std::array<double, 4> frame_shape_signs(FrameShape s) {
  switch (s) {  // Table 5.10
    case FrameShape::sphere:
      return {1, 1, 1, 1};
    case FrameShape::cylinder:
      return {1, 0, 1, 0};
    case FrameShape::saddle:
      return {1, -1, 1, -1};
  }
  return {0, 0, 0, 0};
}

Trajectory frame_trajectory(FrameShape s, const Waveform& psi_d_per_m, double duration_s,
                            double rate_Hz) {
  Trajectory t;
  t.time_s = uniform_times(duration_s, rate_Hz);
  const std::vector<double> psi = sample_values(psi_d_per_m, t.time_s);
  const std::array<double, 4> sign = frame_shape_signs(s);
  for (int b = 0; b < 4; ++b) {
    std::vector<double> v(t.rows(), 0.0);  // a zero sign gives +0, never -0
    if (sign[b] != 0) {
      for (std::size_t k = 0; k < v.size(); ++k) v[k] = sign[b] * psi[k] + 0.0;  // -0 -> +0
    }
    t.add_column("curvature" + std::to_string(b + 1) + "_per_m", std::move(v));
  }
  return t;
}

// --------------------------------------------------------------------------- derivatives

namespace {
/// The checks both difference schemes make, naming `what` in the message.
void check_difference_grid(const char* what, const std::vector<double>& time_s,
                           const std::vector<double>& y, std::size_t min_samples) {
  const std::size_t n = time_s.size();
  if (y.size() != n) {
    throw TrajectoryError(std::string(what) + ": " + std::to_string(y.size()) +
                          " values, expected " + std::to_string(n) + " (one per time)");
  }
  if (n < min_samples) {
    throw TrajectoryError(std::string(what) + ": need at least " + std::to_string(min_samples) +
                          " samples, got " + std::to_string(n));
  }
  for (std::size_t k = 1; k < n; ++k) {
    if (!(time_s[k] > time_s[k - 1])) {
      throw TrajectoryError(std::string(what) + ": time_s[" + std::to_string(k) +
                            "] = " + num(time_s[k]) + " is not after time_s[" +
                            std::to_string(k - 1) + "] = " + num(time_s[k - 1]));
    }
  }
}
}  // namespace

std::vector<double> central_differences(const std::vector<double>& time_s,
                                        const std::vector<double>& y) {
  check_difference_grid("central differences", time_s, y, 2);
  const std::size_t n = time_s.size();
  std::vector<double> d(n);
  if (n == 2) {
    d[0] = d[1] = (y[1] - y[0]) / (time_s[1] - time_s[0]);
    return d;
  }
  for (std::size_t k = 1; k + 1 < n; ++k) {
    const double h1 = time_s[k] - time_s[k - 1], h2 = time_s[k + 1] - time_s[k];
    d[k] = (-h2 / (h1 * (h1 + h2))) * y[k - 1] + ((h2 - h1) / (h1 * h2)) * y[k] +
           (h1 / (h2 * (h1 + h2))) * y[k + 1];
  }
  {
    const double h1 = time_s[1] - time_s[0], h2 = time_s[2] - time_s[1];
    d[0] = -(2.0 * h1 + h2) / (h1 * (h1 + h2)) * y[0] + (h1 + h2) / (h1 * h2) * y[1] -
           h1 / (h2 * (h1 + h2)) * y[2];
  }
  {
    const double h1 = time_s[n - 2] - time_s[n - 3], h2 = time_s[n - 1] - time_s[n - 2];
    d[n - 1] = h2 / (h1 * (h1 + h2)) * y[n - 3] - (h1 + h2) / (h1 * h2) * y[n - 2] +
               (h1 + 2.0 * h2) / (h2 * (h1 + h2)) * y[n - 1];
  }
  return d;
}

std::vector<double> second_differences(const std::vector<double>& time_s,
                                       const std::vector<double>& y) {
  check_difference_grid("second differences", time_s, y, 3);
  const std::size_t n = time_s.size();
  std::vector<double> d(n);
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t c = std::clamp<std::size_t>(k, 1, n - 2);  // the ends take their neighbour's
    const double h1 = time_s[c] - time_s[c - 1], h2 = time_s[c + 1] - time_s[c];
    d[k] = 2.0 * (y[c - 1] / (h1 * (h1 + h2)) - y[c] / (h1 * h2) + y[c + 1] / (h2 * (h1 + h2)));
  }
  return d;
}

std::vector<std::vector<double>> time_derivatives(const Trajectory& t) {
  std::vector<std::vector<double>> d;
  d.reserve(t.values.size());
  for (const auto& v : t.values) d.push_back(central_differences(t.time_s, v));
  return d;
}

}  // namespace smactl::trajectories
