#include <smactl/common/input.hpp>
#include <smactl/identify/logs.hpp>
#include <smactl/models/wire.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <sstream>

namespace smactl::identify {

namespace {

namespace tr = smactl::trajectories;

struct UnitEntry {
  const char* suffix;
  double scale;
  double offset;
};

struct QuantityInfo {
  Quantity q;
  const char* base;
  bool bare_allowed;  ///< the bare name (no suffix) is the SI unit (dimensionless quantities)
  std::vector<UnitEntry> units;
};

const std::vector<QuantityInfo>& quantity_table() {
  static const std::vector<QuantityInfo> t = {
      {Quantity::time, "time", false, {{"s", 1.0, 0.0}, {"ms", 1e-3, 0.0}, {"min", 60.0, 0.0}}},
      {Quantity::elongation,
       "elongation",
       false,
       {{"mm", 1e-3, 0.0}, {"um", 1e-6, 0.0}, {"m", 1.0, 0.0}}},
      {Quantity::force, "force", false, {{"N", 1.0, 0.0}, {"kN", 1e3, 0.0}, {"mN", 1e-3, 0.0}}},
      {Quantity::strain, "strain", true, {{"percent", 1e-2, 0.0}}},
      {Quantity::stress,
       "stress",
       false,
       {{"MPa", 1e6, 0.0}, {"GPa", 1e9, 0.0}, {"kPa", 1e3, 0.0}, {"Pa", 1.0, 0.0}}},
      {Quantity::temperature, "temperature", false, {{"C", 1.0, 0.0}, {"K", 1.0, -273.15}}},
      {Quantity::current, "current", false, {{"A", 1.0, 0.0}, {"mA", 1e-3, 0.0}}},
  };
  return t;
}

const QuantityInfo& info(Quantity q) {
  for (const auto& i : quantity_table())
    if (i.q == q) return i;
  std::abort();  // every enumerator is in the table
}

std::string fmt(double v) {
  std::ostringstream os;
  os.precision(10);
  os << v;
  return os.str();
}

std::string at_line(const std::string& source, int line) {
  return source + ":" + std::to_string(line);
}

std::string known_units(const QuantityInfo& qi) {
  std::string s;
  if (qi.bare_allowed) s = std::string("'") + qi.base + "' (SI)";
  for (const auto& u : qi.units) {
    s += (s.empty() ? "" : ", ") + std::string("'") + qi.base + "_" + u.suffix + "'";
  }
  return s;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

}  // namespace

const char* to_string(Quantity q) {
  return info(q).base;
}

ConvertedLog convert_log(const tr::CsvTable& table, const std::vector<Quantity>& wanted) {
  ConvertedLog out;
  out.source = table.source;
  out.metadata = table.metadata;
  const std::string header = at_line(table.source, table.header_line);

  // 1. Columns: which quantity, which unit.
  std::map<Quantity, std::size_t> index;
  for (std::size_t j = 0; j < table.columns.size(); ++j) {
    const std::string& name = table.columns[j];
    bool used = false;
    for (const Quantity q : wanted) {
      const QuantityInfo& qi = info(q);
      const std::string base = qi.base;
      std::optional<ColumnConversion> conv;
      if (name == base) {
        if (!qi.bare_allowed) {
          throw LogError(header + ": column '" + name + "' has no unit suffix; expected one of " +
                         known_units(qi));
        }
        conv = ColumnConversion{q, name, "", 1.0, 0.0};
      } else if (name.rfind(base + "_", 0) == 0) {
        const std::string suffix = name.substr(base.size() + 1);
        for (const auto& u : qi.units) {
          if (suffix == u.suffix) conv = ColumnConversion{q, name, suffix, u.scale, u.offset};
        }
        if (!conv) {
          throw LogError(header + ": column '" + name + "': unknown unit '" + suffix + "' for " +
                         base + " (known: " + known_units(qi) + ")");
        }
      }
      if (!conv) continue;
      if (index.count(q)) {
        throw LogError(header + ": columns '" + table.columns[index[q]] + "' and '" + name +
                       "' both give " + base + "; keep one");
      }
      index[q] = j;
      out.conversions[q] = *conv;
      // The first unit of the table is the file format's own (stress_MPa, force_N): only other
      // suffixes are worth a note.
      const UnitEntry& canonical = qi.units.front();
      const bool is_canonical =
          qi.bare_allowed ? conv->unit.empty() : conv->unit == canonical.suffix;
      if (!is_canonical) {
        const std::string to = qi.bare_allowed ? base : base + "_" + canonical.suffix;
        const double c_scale = qi.bare_allowed ? 1.0 : canonical.scale;
        const double c_offset = qi.bare_allowed ? 0.0 : canonical.offset;
        const double scale = conv->scale / c_scale;
        const double offset = (conv->offset - c_offset) / c_scale;
        out.notes.push_back("column '" + name + "' converted to " + to + " (x" + fmt(scale) +
                            (offset != 0.0 ? ", " + fmt(offset) : std::string()) + ")");
      }
      used = true;
      break;
    }
    if (!used) out.ignored_columns.push_back(name);
  }
  if (!out.ignored_columns.empty()) {
    std::string s;
    for (const auto& c : out.ignored_columns) s += (s.empty() ? "" : ", ") + c;
    out.notes.push_back("ignored columns: " + s);
  }

  // 2. Rows, with the time checks.
  for (const auto& [q, j] : index) out.values[q].reserve(table.rows.size());
  const auto time_it = index.find(Quantity::time);
  const bool has_time = time_it != index.end();
  const auto si_value = [&](std::size_t row, Quantity q) {
    const ColumnConversion& c = out.conversions.at(q);
    return table.rows[row][index.at(q)] * c.scale + c.offset;
  };
  std::optional<std::size_t> prev;  // previous kept row (table index)
  int first_dropped_line = 0;
  for (std::size_t i = 0; i < table.rows.size(); ++i) {
    const int line = table.line_numbers[i];
    if (has_time && prev) {
      const double t = si_value(i, Quantity::time), tp = si_value(*prev, Quantity::time);
      const std::string& tc = table.columns[time_it->second];
      if (t < tp) {
        throw LogError(
            at_line(table.source, line) + ": " + tc + " = " + fmt(table.rows[i][time_it->second]) +
            " is before the previous row's " + fmt(table.rows[*prev][time_it->second]) + " (line " +
            std::to_string(table.line_numbers[*prev]) + "): the log is not sorted by time");
      }
      if (t == tp) {
        std::string differs;
        for (const auto& [q, j] : index) {
          if (table.rows[i][j] != table.rows[*prev][j]) {
            differs = table.columns[j] + ": " + fmt(table.rows[*prev][j]) + " then " +
                      fmt(table.rows[i][j]);
            break;
          }
        }
        if (!differs.empty()) {
          throw LogError(at_line(table.source, line) + ": " + tc + " = " +
                         fmt(table.rows[i][time_it->second]) + " repeats line " +
                         std::to_string(table.line_numbers[*prev]) + " with different values (" +
                         differs + "): which row is right cannot be told");
        }
        if (out.dropped_duplicate_rows == 0) first_dropped_line = line;
        ++out.dropped_duplicate_rows;
        continue;
      }
    }
    for (const auto& [q, j] : index) out.values[q].push_back(si_value(i, q));
    out.line_numbers.push_back(line);
    prev = i;
  }
  if (out.dropped_duplicate_rows > 0) {
    out.notes.push_back("dropped " + std::to_string(out.dropped_duplicate_rows) +
                        " repeated row(s) (same time stamp and values as the row before), the "
                        "first at line " +
                        std::to_string(first_dropped_line));
  }

  // 3. Gaps.
  if (has_time && out.size() >= 3) {
    const auto& t = out.values.at(Quantity::time);
    std::vector<double> steps(t.size() - 1);
    for (std::size_t i = 1; i < t.size(); ++i) steps[i - 1] = t[i] - t[i - 1];
    out.median_step_s = median(steps);
    if (out.median_step_s > 0) {
      for (std::size_t i = 1; i < t.size(); ++i) {
        if (t[i] - t[i - 1] > 10.0 * out.median_step_s) {
          out.gaps.push_back({out.line_numbers[i], t[i - 1], t[i]});
        }
      }
    }
    for (const auto& g : out.gaps) {
      out.notes.push_back(
          "gap of " + fmt(g.to_s - g.from_s) + " s before line " + std::to_string(g.line) + " (" +
          fmt((g.to_s - g.from_s) / out.median_step_s) + " x the median step " +
          fmt(out.median_step_s) + " s); accepted: the model has no rate dependence");
    }
  }
  return out;
}

std::optional<double> metadata_number(const ConvertedLog& log, const std::string& key) {
  const auto it = log.metadata.find(key);
  if (it == log.metadata.end()) return std::nullopt;
  const std::string& s = it->second;
  const input::Number v = input::parse_number(s);
  if (!v) throw LogError(log.source + ": metadata '# " + key + ": " + input::escape(s) + "': " + input::number_problem(s, v.error));
  return v.value;
}

TensileLog tensile_log_from_table(const tr::CsvTable& table, const TensileLogOptions& options) {
  const ConvertedLog c =
      convert_log(table, {Quantity::time, Quantity::strain, Quantity::stress, Quantity::temperature,
                          Quantity::elongation, Quantity::force});
  TensileLog log;
  log.source = c.source;
  log.line_numbers = c.line_numbers;
  log.ignored_columns = c.ignored_columns;
  log.dropped_duplicate_rows = c.dropped_duplicate_rows;
  log.gaps = c.gaps;
  log.notes = c.notes;
  const std::string header = at_line(table.source, table.header_line);
  std::string have;
  for (const auto& col : table.columns) have += (have.empty() ? "" : ", ") + col;

  if (!c.has(Quantity::temperature)) {
    throw LogError(
        header + ": no temperature column (temperature_C or temperature_K; columns: " + have + ")");
  }
  const bool converted = c.has(Quantity::strain) && c.has(Quantity::stress);
  const bool raw = c.has(Quantity::elongation) && c.has(Quantity::force);
  if (!converted && !raw) {
    throw LogError(header +
                   ": expected a tensile log with strain, stress_MPa, temperature_C (converted) or "
                   "time_s, elongation_mm, force_N, temperature_C (raw); columns: " +
                   have);
  }
  log.temperature_C = c[Quantity::temperature];
  if (c.has(Quantity::time)) {
    log.time_s = c[Quantity::time];
  } else {
    log.notes.push_back("no time column: rows taken in file order");
  }
  if (converted) {
    log.strain = c[Quantity::strain];
    log.stress_Pa = c[Quantity::stress];
    if (raw) {
      log.notes.push_back(
          "both converted (strain, stress) and raw (elongation, force) columns: the converted "
          "ones were used");
    }
  } else {
    log.raw = true;
    const auto geometry_value = [&](const std::optional<double>& opt, const char* key,
                                    const char* flag, const char* what) {
      const std::optional<double> meta = metadata_number(c, key);
      double v = 0;
      if (opt) {
        v = *opt;
        if (meta && *meta != *opt) {
          log.notes.push_back(std::string(flag) + " " + fmt(*opt) +
                              " used instead of the log's '# " + key + ": " + fmt(*meta) + "'");
        }
      } else if (meta) {
        v = *meta;
      } else {
        throw LogError(table.source + ": a raw log (elongation, force) needs the wire's " + what +
                       ": give " + flag + " or a '# " + key + ": VALUE' line");
      }
      if (!(v > 0)) {
        throw LogError(table.source + ": " + key + " = " + fmt(v) + " must be positive");
      }
      return v;
    };
    const double l_ref_mm =
        geometry_value(options.l_ref_mm, "l_ref_mm", "--l-ref-mm", "reference length l_ref (mm)");
    const double area_mm2 = geometry_value(options.area_mm2, "area_mm2", "--area-mm2",
                                           "reference cross-section A_ref (mm^2)");
    const models::WireGeometry g{l_ref_mm * 1e-3, area_mm2 * 1e-6};
    const auto& dl = c[Quantity::elongation];
    const auto& f = c[Quantity::force];
    log.strain.resize(dl.size());
    log.stress_Pa.resize(dl.size());
    for (std::size_t i = 0; i < dl.size(); ++i) {
      const double l_m = g.l_ref_m + dl[i];
      if (!(l_m > 0)) {
        throw LogError(at_line(table.source, c.line_numbers[i]) + ": elongation " +
                       fmt(dl[i] * 1e3) + " mm gives a non-positive length with l_ref " +
                       fmt(l_ref_mm) + " mm");
      }
      log.strain[i] = models::strain_from_length(l_m, g);          // eq. 2.19
      log.stress_Pa[i] = models::stress_from_force(f[i], l_m, g);  // eq. 2.19
    }
    log.notes.push_back("raw log converted with l_ref " + fmt(l_ref_mm) + " mm, A_ref " +
                        fmt(area_mm2) +
                        " mm^2 (eq. 2.19: e = ((l/l_ref)^2 - 1)/2, p = f l_ref/(A_ref l))");
  }
  if (const auto m0 = metadata_number(c, "initial_m")) {
    if (*m0 < 0 || *m0 > 1) {
      throw LogError(table.source + ": metadata '# initial_m: " + fmt(*m0) +
                     "' must lie in [0, 1]");
    }
    log.initial_m = *m0;
  }
  if (log.size() < 2) {
    throw LogError(table.source + ": " + std::to_string(log.size()) +
                   " data row(s); a tensile log needs at least 2");
  }
  return log;
}

TensileLog parse_tensile_log(const std::string& text, const std::string& source,
                             const TensileLogOptions& options) {
  return tensile_log_from_table(tr::parse_csv(text, source), options);
}

TensileLog read_tensile_log(const std::string& path, const TensileLogOptions& options) {
  return tensile_log_from_table(tr::read_csv_file(path), options);
}

}  // namespace smactl::identify
