#include <smactl/trajectories/plot.hpp>
#include <smactl/trajectories/report.hpp>
#include <smactl/trajectories/tracking.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <sstream>

namespace fs = std::filesystem;

namespace smactl::trajectories {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool starts_with(const std::string& s, const std::string& p) { return s.rfind(p, 0) == 0; }
bool ends_with(const std::string& s, const std::string& p) {
  return s.size() >= p.size() && s.compare(s.size() - p.size(), p.size(), p) == 0;
}

std::vector<std::size_t> columns_like(const CsvTable& t, const std::string& prefix,
                                      const std::string& suffix) {
  std::vector<std::size_t> out;
  for (std::size_t j = 0; j < t.columns.size(); ++j) {
    if (starts_with(t.columns[j], prefix) && ends_with(t.columns[j], suffix)) out.push_back(j);
  }
  return out;
}

std::string html_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      default: o += c;
    }
  }
  return o;
}

/// The run's output pairs: reference column and the column it is compared with.
struct OutputPair {
  std::string name;
  std::size_t ref = 0, actual = 0, meas = 0;
  bool has_meas = false;
};

std::vector<OutputPair> output_pairs(const CsvTable& log, std::string& compared_with) {
  std::vector<OutputPair> pairs;
  compared_with.clear();
  for (std::size_t j : columns_like(log, "ref_", "")) {
    const std::string name = log.columns[j].substr(4);
    OutputPair p;
    p.name = name;
    p.ref = j;
    const auto truth = log.find("true_" + name), meas = log.find("meas_" + name);
    if (meas) {
      p.meas = *meas;
      p.has_meas = true;
    }
    if (truth) {
      p.actual = *truth;
      compared_with = "true";
    } else if (meas) {
      p.actual = *meas;
      if (compared_with.empty()) compared_with = "meas";
    } else {
      continue;
    }
    pairs.push_back(p);
  }
  return pairs;
}

}  // namespace

std::string fixed(double v, int digits) {
  if (std::isnan(v)) return "nan";
  std::ostringstream os;
  os << std::fixed << std::setprecision(digits) << v;
  return os.str();
}

RunSummary summarize_run(const CsvTable& log, double skip_s, const std::optional<RunLimits>& limits) {
  RunSummary s;
  s.source = log.source;
  const std::size_t time = log.require("time_s");
  const std::vector<OutputPair> pairs = output_pairs(log, s.compared_with);
  if (pairs.empty()) {
    throw CsvError(log.source + ": no ref_<output> column with a true_<output> or meas_<output> "
                   "partner: is this a run log (smactl simulate --schedule, smactl run)?");
  }
  if (log.rows.empty()) throw CsvError(log.source + ": the run log has no rows");
  if (skip_s < 0) {
    try {
      skip_s = preparation_of(log.metadata, log.source);
    } catch (const std::invalid_argument& e) {
      throw CsvError(e.what());
    }
    if (const auto v = metadata_number(log.metadata, "skip_s", log.source)) skip_s = *v;  // smactl demo's
  }
  s.skip_s = skip_s;
  const double t0 = log.rows.front()[time];
  s.duration_s = log.rows.back()[time] - t0;
  for (const OutputPair& p : pairs) {
    const TrackingError e = tracking_error_after(log.columns, log.rows, p.name, skip_s);
    if (e.samples == 0) {
      throw CsvError(log.source + ": no rows with a reference after the skipped " +
                     fixed(skip_s, 3) + " s (the run lasts " + fixed(s.duration_s, 3) + " s)");
    }
    s.outputs.push_back(p.name);
    s.rms.push_back(e.rms);
    s.max_abs.push_back(e.max_abs);
    s.definitions.push_back(e.definition());
  }
  for (std::size_t j : columns_like(log, "current_", "_A")) {
    for (const auto& row : log.rows) s.max_current_A = std::max(s.max_current_A, std::abs(row[j]));
  }
  const std::vector<std::size_t> temps = columns_like(log, "temperature_", "_C");
  s.max_temperature_C = temps.empty() ? kNaN : -std::numeric_limits<double>::infinity();
  s.max_heating_rate_K_per_s = temps.empty() ? kNaN : 0.0;
  for (std::size_t j : temps) {
    for (std::size_t i = 0; i < log.rows.size(); ++i) {
      s.max_temperature_C = std::max(s.max_temperature_C, log.rows[i][j]);
      if (i == 0) continue;
      const double dt = log.rows[i][time] - log.rows[i - 1][time];
      if (dt > 0) {
        s.max_heating_rate_K_per_s =
            std::max(s.max_heating_rate_K_per_s, (log.rows[i][j] - log.rows[i - 1][j]) / dt);
      }
    }
  }
  if (limits) {
    std::vector<std::string> bad;
    // the DA's 0.5 mA steps round to the nearest step: allow half a step
    if (s.max_current_A > limits->max_current_A + 2.5e-4 + 1e-12) {
      bad.push_back("current " + fixed(s.max_current_A, 4) + " A > " +
                    fixed(limits->max_current_A, 4) + " A");
    }
    if (!temps.empty() && s.max_temperature_C > limits->max_temperature_C + 1e-9) {
      bad.push_back("temperature " + fixed(s.max_temperature_C, 2) + " C > " +
                    fixed(limits->max_temperature_C, 2) + " C");
    }
    if (!temps.empty() && limits->max_heating_rate_K_per_s > 0 &&
        s.max_heating_rate_K_per_s > limits->max_heating_rate_K_per_s * (1 + 1e-9)) {
      bad.push_back("heating rate " + fixed(s.max_heating_rate_K_per_s, 1) + " K/s > " +
                    fixed(limits->max_heating_rate_K_per_s, 1) + " K/s");
    }
    s.limits_ok = bad.empty();
    for (std::size_t i = 0; i < bad.size(); ++i) s.limit_violations += (i ? "; " : "") + bad[i];
  }
  return s;
}

namespace {

std::string data_ref(const std::string& path) { return gp_quote(path); }

std::string unit_of(const std::string& output) {
  const auto u = output.rfind('_');
  if (u == std::string::npos) return "";
  std::string unit = output.substr(u + 1);
  if (unit == "per") unit = "1/m";
  if (ends_with(output, "_per_m")) unit = "1/m";
  return unit;
}

const char* kHeader =
    "set datafile separator ','\nset datafile columnheaders\nset grid\nset key below\n";

}  // namespace

RunPlots write_run_plots(const CsvTable& log, const std::string& log_path, const std::string& dir,
                         const std::string& stem, const std::string& title) {
  RunPlots plots;
  if (!have_gnuplot()) {
    plots.note = "gnuplot ('" + gnuplot_program() + "') not found: plots skipped";
    return plots;
  }
  std::error_code ec;
  fs::create_directories(dir, ec);
  std::string compared;
  const std::vector<OutputPair> pairs = output_pairs(log, compared);
  const std::size_t time = log.require("time_s") + 1;  // gnuplot columns are 1-based
  const std::string data = data_ref(log_path);
  const std::string base = (fs::path(dir) / stem).string();
  auto attempt = [&](const std::string& suffix, const std::string& body) -> std::string {
    const std::string b = base + "-" + suffix;
    if (run_gnuplot(std::string(kHeader) + png_and_svg(b, body, 1000, 650), b + ".gp")) {
      return b + ".png";
    }
    plots.note = "gnuplot failed on " + b + ".gp (kept for inspection)";
    return "";
  };

  {  // desired against realised, one panel per output (at most four)
    const std::size_t n = std::min<std::size_t>(pairs.size(), 4);
    std::ostringstream gp;
    gp << "set multiplot layout " << n << ",1 title " << gp_quote(title) << "\n";
    for (std::size_t k = 0; k < n; ++k) {
      const OutputPair& p = pairs[k];
      gp << "set ylabel " << gp_quote(p.name + " (" + unit_of(p.name) + ")") << "\n"
         << (k + 1 == n ? "set xlabel 'time (s)'\n" : "unset xlabel\n") << "plot " << data
         << " using " << time << ":" << p.ref + 1 << " with lines lw 2 lc rgb '#000000' title 'desired'";
      if (p.has_meas) {
        gp << ", '' using " << time << ":" << p.meas + 1
           << " with points pt 7 ps 0.25 lc rgb '#1f77b4' title 'measured'";
      }
      if (compared == "true") {
        gp << ", '' using " << time << ":" << p.actual + 1
           << " with lines lw 1.5 lc rgb '#d62728' title 'realised (plant)'";
      }
      gp << "\n";
    }
    gp << "unset multiplot";
    plots.tracking = attempt("tracking", gp.str());
  }
  const std::vector<std::size_t> currents = columns_like(log, "current_", "_A");
  const std::vector<std::size_t> temps = columns_like(log, "temperature_", "_C");
  {  // currents and wire temperatures
    std::ostringstream gp;
    gp << "set multiplot layout " << (temps.empty() ? 1 : 2) << ",1 title " << gp_quote(title)
       << "\nset ylabel 'current (A)'\n"
       << (temps.empty() ? "set xlabel 'time (s)'\n" : "unset xlabel\n") << "plot ";
    for (std::size_t i = 0; i < currents.size(); ++i) {
      gp << (i ? ", " : "") << data << " using " << time << ":" << currents[i] + 1
         << " with steps lw 1.2 title " << gp_quote(series_label(log.columns[currents[i]]));
    }
    gp << "\n";
    if (!temps.empty()) {
      gp << "set ylabel 'wire temperature (C)'\nset xlabel 'time (s)'\nplot ";
      for (std::size_t i = 0; i < temps.size(); ++i) {
        gp << (i ? ", " : "") << data << " using " << time << ":" << temps[i] + 1
           << " with lines lw 1.2 title " << gp_quote(series_label(log.columns[temps[i]]));
      }
      gp << "\n";
    }
    gp << "unset multiplot";
    plots.inputs = attempt("inputs", gp.str());
  }
  if (!temps.empty() && !pairs.empty()) {  // hysteresis: the output against each wire's temperature
    const OutputPair& p = pairs.front();
    std::ostringstream gp;
    gp << "set title " << gp_quote(title + ": hysteresis") << "\nset xlabel 'wire temperature (C)'\n"
       << "set ylabel " << gp_quote(p.name + " (" + unit_of(p.name) + ")") << "\nplot ";
    for (std::size_t i = 0; i < temps.size(); ++i) {
      gp << (i ? ", " : "") << data << " using " << temps[i] + 1 << ":" << p.actual + 1
         << " with lines lw 1.2 title " << gp_quote(series_label(log.columns[temps[i]]));
    }
    plots.hysteresis = attempt("hysteresis", gp.str());
  }
  return plots;
}

std::string write_comparison_plot(const std::vector<std::string>& log_paths,
                                  const std::vector<CsvTable>& logs,
                                  const std::vector<std::string>& labels, const std::string& dir,
                                  const std::string& stem, const std::string& title) {
  if (logs.empty() || !have_gnuplot()) return "";
  std::error_code ec;
  fs::create_directories(dir, ec);
  std::string compared;
  const std::vector<OutputPair> first = output_pairs(logs.front(), compared);
  if (first.empty()) return "";
  std::ostringstream gp;
  gp << "set title " << gp_quote(title) << "\nset xlabel 'time (s)'\nset ylabel "
     << gp_quote(first.front().name + " (" + unit_of(first.front().name) + ")") << "\nplot "
     << data_ref(log_paths.front()) << " using " << logs.front().require("time_s") + 1 << ":"
     << first.front().ref + 1 << " with lines lw 3 lc rgb '#000000' title 'desired'";
  for (std::size_t k = 0; k < logs.size(); ++k) {
    std::string c;
    const std::vector<OutputPair> pairs = output_pairs(logs[k], c);
    if (pairs.empty()) continue;
    gp << ", " << data_ref(log_paths[k]) << " using " << logs[k].require("time_s") + 1 << ":"
       << pairs.front().actual + 1 << " with lines lw 1.5 title " << gp_quote(labels[k]);
  }
  const std::string b = (fs::path(dir) / stem).string();
  return run_gnuplot(std::string(kHeader) + png_and_svg(b, gp.str(), 1000, 500), b + ".gp")
             ? b + ".png"
             : "";
}

std::string run_label(const CsvTable& log, const std::string& fallback) {
  const auto get = [&](const char* key) {
    const auto it = log.metadata.find(key);
    return it == log.metadata.end() ? std::string() : it->second;
  };
  const std::string method = get("schedule_method"), controller = get("controller");
  std::string ol;
  if (starts_with(method, "inverse (quasi-static"))
    ol = "thesis OL (quasi-static)";
  else if (starts_with(method, "inverse"))
    ol = "thesis OL";
  else if (starts_with(method, "ipopt"))
    ol = "Ipopt OL";
  if (controller == "pi") return "PI alone";
  if (ol.empty()) return controller.empty() ? fallback : fallback + " (" + controller + ")";
  if (controller == "ol+pi") return ol + " + PI";
  return ol;
}

std::string series_label(const std::string& column) {
  const auto middle = [&](const std::string& pre, const std::string& suf) {
    return column.substr(pre.size(), column.size() - pre.size() - suf.size());
  };
  if (starts_with(column, "est_temperature_") && ends_with(column, "_C")) {
    return "estimated temperature of wire " + middle("est_temperature_", "_C");
  }
  if (starts_with(column, "temperature_") && ends_with(column, "_C")) {
    return "temperature of wire " + middle("temperature_", "_C");
  }
  if (starts_with(column, "current_") && ends_with(column, "_A")) {
    return "current of channel " + middle("current_", "_A");
  }
  return column;
}

std::vector<std::string> write_overlay_plots(const std::vector<std::string>& log_paths,
                                             const std::vector<CsvTable>& logs,
                                             const std::vector<std::string>& labels, double skip_s,
                                             const std::string& dir, const std::string& stem,
                                             const std::string& title) {
  std::vector<std::string> out;
  if (logs.empty() || !have_gnuplot()) return out;
  std::error_code ec;
  fs::create_directories(dir, ec);
  std::string compared;
  const std::vector<OutputPair> first = output_pairs(logs.front(), compared);
  for (std::size_t o = 0; o < first.size() && o < 4; ++o) {
    const std::string& name = first[o].name;
    const std::string unit = unit_of(name);
    std::ostringstream gp;
    gp << "set multiplot layout 2,1 title " << gp_quote(title + ": " + name) << "\n";
    if (skip_s > 0) {  // the preparation, shaded in both panels
      gp << "set object 1 rect from graph 0, graph 0 to first " << skip_s
         << ", graph 1 behind fc rgb '#e8e8e8' fs solid noborder\n"
         << "set label 1 'preparation' at first " << 0.5 * skip_s << ", graph 0.93 center\n";
    }
    gp << "set ylabel " << gp_quote(name + " (" + unit + ")") << "\nunset xlabel\nplot "
       << data_ref(log_paths.front()) << " using " << logs.front().require("time_s") + 1 << ":"
       << first[o].ref + 1 << " with lines lw 3 lc rgb '#000000' title 'desired'";
    std::ostringstream err;
    err << "set ylabel " << gp_quote("error, desired - realised (" + unit + ")")
        << "\nset xlabel 'time (s)'\nplot ";
    bool any = false;
    for (std::size_t k = 0; k < logs.size(); ++k) {
      std::string c;
      const std::vector<OutputPair> pairs = output_pairs(logs[k], c);
      const auto it = std::find_if(pairs.begin(), pairs.end(),
                                   [&](const OutputPair& p) { return p.name == name; });
      if (it == pairs.end()) continue;
      const bool truth = logs[k].columns[it->actual].rfind("true_", 0) == 0;
      const std::string label = labels[k] + (truth ? "" : " (measured)");
      const std::size_t t = logs[k].require("time_s") + 1;
      gp << ", " << data_ref(log_paths[k]) << " using " << t << ":" << it->actual + 1
         << " with lines lw 1.5 lc " << k + 1 << " title " << gp_quote(label);
      err << (any ? ", " : "") << data_ref(log_paths[k]) << " using " << t << ":(column("
          << it->ref + 1 << ") - column(" << it->actual + 1 << ")) with lines lw 1.2 lc " << k + 1
          << " title " << gp_quote(label);
      any = true;
    }
    if (!any) continue;
    gp << "\n" << err.str() << "\nunset multiplot";
    const std::string b = (fs::path(dir) / (stem + "-" + name)).string();
    if (run_gnuplot(std::string(kHeader) + png_and_svg(b, gp.str(), 1000, 750), b + ".gp")) {
      out.push_back(b + ".png");
    }
  }
  return out;
}

void Report::heading(const std::string& text) { blocks_.push_back({Block::heading, text, "", {}, {}}); }
void Report::paragraph(const std::string& text) {
  blocks_.push_back({Block::paragraph, text, "", {}, {}});
}
void Report::table(const std::vector<std::string>& header,
                   const std::vector<std::vector<std::string>>& rows) {
  blocks_.push_back({Block::table, "", "", header, rows});
}
void Report::figure(const std::string& path, const std::string& caption) {
  blocks_.push_back({Block::figure, path, caption, {}, {}});
}

std::string Report::markdown() const {
  std::ostringstream md;
  md << "# " << title_ << "\n\n";
  for (const Block& b : blocks_) {
    switch (b.kind) {
      case Block::heading: md << "## " << b.text << "\n\n"; break;
      case Block::paragraph: md << b.text << "\n\n"; break;
      case Block::figure: md << "![" << b.caption << "](" << b.text << ")\n\n"; break;
      case Block::table: {
        md << "|";
        for (const auto& h : b.header) md << " " << h << " |";
        md << "\n|";
        for (std::size_t i = 0; i < b.header.size(); ++i) md << "---|";
        md << "\n";
        for (const auto& r : b.rows) {
          md << "|";
          for (const auto& c : r) md << " " << c << " |";
          md << "\n";
        }
        md << "\n";
        break;
      }
    }
  }
  return md.str();
}

std::string Report::html() const {
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>" << html_escape(title_)
    << "</title>\n<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto;}"
       "table{border-collapse:collapse;font-size:90%;}td,th{border:1px solid #bbb;padding:2px 6px;"
       "text-align:right;}th{background:#eee;}td:first-child,td:nth-child(2),td:nth-child(3)"
       "{text-align:left;}img{max-width:100%;}figcaption{color:#555;}</style></head><body>\n<h1>"
    << html_escape(title_) << "</h1>\n";
  for (const Block& b : blocks_) {
    switch (b.kind) {
      case Block::heading: h << "<h2>" << html_escape(b.text) << "</h2>\n"; break;
      case Block::paragraph: h << "<p>" << html_escape(b.text) << "</p>\n"; break;
      case Block::figure:
        h << "<figure><img src=\"" << html_escape(b.text) << "\" alt=\"" << html_escape(b.caption)
          << "\"><figcaption>" << html_escape(b.caption) << "</figcaption></figure>\n";
        break;
      case Block::table:
        h << "<table>\n<tr>";
        for (const auto& c : b.header) h << "<th>" << html_escape(c) << "</th>";
        h << "</tr>\n";
        for (const auto& r : b.rows) {
          h << "<tr>";
          for (const auto& c : r) h << "<td>" << html_escape(c) << "</td>";
          h << "</tr>\n";
        }
        h << "</table>\n";
        break;
    }
  }
  h << "</body></html>\n";
  return h.str();
}

void Report::write(const std::string& dir) const {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error(dir + ": cannot create the report directory: " + ec.message());
  for (const auto& [name, text] : {std::pair<std::string, std::string>{"report.md", markdown()},
                                   {"report.html", html()}}) {
    const std::string path = (fs::path(dir) / name).string();
    std::ofstream out(path, std::ios::binary);
    if (!out) throw std::runtime_error(path + ": cannot write");
    out << text;
    if (!out) throw std::runtime_error(path + ": write failed");
  }
}

}  // namespace smactl::trajectories
