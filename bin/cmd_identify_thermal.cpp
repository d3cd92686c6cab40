// `smactl identify thermal` and `smactl identify beam-thermal` (docs/identification.md): read
// transient logs, fit the lumped model 2.39 or the beam cross-section FEM, write the parameter
// file, a measured-against-fitted CSV and plot per log, and print the summary (or --json).
#include "commands.hpp"

#include <smactl/identify/thermal.hpp>
#include <smactl/models/rig.hpp>
#include <smactl/trajectories/csv.hpp>
#include <smactl/trajectories/plot.hpp>

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>

namespace smactl::cli {

namespace {

namespace fs = std::filesystem;
namespace id = smactl::identify;
namespace md = smactl::models;
namespace tr = smactl::trajectories;

std::string num(double v, int precision = 5) {
  std::ostringstream os;
  os << std::setprecision(precision) << v;
  return os.str();
}

struct CommonOptions {
  std::vector<std::string> logs;
  std::string output;
  std::string plot_dir;  ///< default: the output file's directory
  bool no_plots = false;
  bool json = false;
};

void write_file(const std::string& path, const std::string& text, const char* flag) {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw UserError(std::string(flag) + " " + path + ": cannot write output file");
  out << text;
  if (!out) throw UserError(std::string(flag) + " " + path + ": write failed");
}

using tr::have_gnuplot;

std::string cell(double v) {
  return std::isfinite(v) ? tr::format_number(v) : "nan";
}

struct PlotFiles {
  std::string csv, png, svg;
};

/// Writes <dir>/<stem>.csv (time, currents, measured and fitted per channel) and, with gnuplot,
/// <stem>.png and <stem>.svg. `currents` are {name, values}.
PlotFiles write_fit_plot(const fs::path& dir, const std::string& stem, const id::TransientFit& fit,
                         const std::vector<std::pair<std::string, std::vector<double>>>& currents,
                         bool gnuplot, const std::string& title) {
  PlotFiles files;
  const fs::path csv = dir / (stem + ".csv");
  files.csv = csv.string();
  std::vector<std::string> columns{"time_s"};
  for (const auto& c : currents) columns.push_back(c.first);
  for (const auto& ch : fit.channels) {
    columns.push_back("measured_" + ch + "_C");
    columns.push_back("fitted_" + ch + "_C");
  }
  std::vector<std::vector<std::string>> rows;
  for (std::size_t i = 0; i < fit.time_s.size(); ++i) {
    std::vector<std::string> r{cell(fit.time_s[i])};
    for (const auto& c : currents) r.push_back(cell(c.second[i]));
    for (std::size_t k = 0; k < fit.channels.size(); ++k) {
      r.push_back(cell(fit.measured[k][i]));
      r.push_back(cell(fit.fitted[k][i]));
    }
    rows.push_back(std::move(r));
  }
  {
    std::ofstream out(csv, std::ios::binary);
    if (!out) throw UserError("plot data " + csv.string() + ": cannot write");
    tr::write_csv(out, columns, rows,
                  {{"log", fit.source}, {"rms_K", num(fit.rms_K, 4)}, {"what", title}});
    if (!out) throw UserError("plot data " + csv.string() + ": write failed");
  }
  if (!gnuplot) return files;
  std::vector<tr::PlotSeries> series;
  std::size_t col = 2;
  double max_current_A = 0;
  for (const auto& c : currents) {
    for (double v : c.second) max_current_A = std::max(max_current_A, std::abs(v));
    series.push_back({col++, c.first, true, false, "#999999"});
  }
  const char* measured_colours[] = {"#1f77b4", "#2ca02c"};
  const char* fitted_colours[] = {"#d62728", "#ff7f0e"};
  for (std::size_t k = 0; k < fit.channels.size(); ++k) {
    series.push_back({col++, "measured " + fit.channels[k], false, true, measured_colours[k % 2]});
    series.push_back({col++, "fitted " + fit.channels[k], false, false, fitted_colours[k % 2]});
  }
  const std::string base = (dir / stem).string();
  if (!tr::plot_against_time(csv.string(), base, title + " (RMS " + num(fit.rms_K, 3) + " K)",
                             "temperature (C)", "current (A)", max_current_A, series)) {
    throw UserError("gnuplot failed to plot " + csv.string() + " (script kept: " + base + ".gp)");
  }
  files.png = base + ".png";
  files.svg = base + ".svg";
  return files;
}

/// Unique plot stems: <output stem>-<log stem>, numbered when two logs share a name.
std::vector<std::string> plot_stems(const std::string& output,
                                    const std::vector<std::string>& logs) {
  const std::string base = fs::path(output).stem().string();
  std::vector<std::string> stems;
  for (std::size_t i = 0; i < logs.size(); ++i) {
    std::string s = base + "-" + fs::path(logs[i]).stem().string();
    for (std::size_t j = 0; j < i; ++j) {
      if (stems[j] == s) {
        s += "-" + std::to_string(i + 1);
        break;
      }
    }
    stems.push_back(s);
  }
  return stems;
}

/// --plot-dir, else <output stem>-plots/ beside the output (as `identify tensile`'s).
fs::path plot_directory(const CommonOptions& o) {
  const fs::path out(o.output);
  fs::path dir = o.plot_dir.empty() ? out.parent_path() / (out.stem().string() + "-plots")
                                    : fs::path(o.plot_dir);
  if (dir.empty()) dir = ".";
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (!fs::is_directory(dir)) throw UserError("--plot-dir " + dir.string() + ": not a directory");
  return dir;
}

nlohmann::json report_json(const id::ThermalFitReport& r) {
  nlohmann::json j;
  nlohmann::json params = nlohmann::json::object();
  for (const auto& p : r.parameters) {
    params[p.name] = {{"value", p.value},
                      {"sigma", std::isfinite(p.sigma) ? nlohmann::json(p.sigma) : nullptr},
                      {"identifiable", p.identifiable}};
  }
  j["parameters"] = params;
  j["converged"] = r.converged;
  j["termination"] = r.termination;
  j["iterations"] = r.iterations;
  j["residuals"] = r.residuals;
  j["residual_sigma_K"] = r.residual_sigma_K;
  j["seconds"] = r.seconds;
  j["strong_correlations"] = r.strong_correlations;
  j["unidentifiable"] = r.unidentifiable;
  j["unidentifiable_reasons"] = r.unidentifiable_reasons;
  j["notes"] = r.notes;
  return j;
}

void print_report(const id::ThermalFitReport& r, const std::vector<PlotFiles>& plots,
                  const std::string& output, bool gnuplot) {
  std::cout << "fit " << (r.converged ? "converged" : "did NOT converge") << " after "
            << r.iterations << " iterations in " << num(r.seconds * 1e3, 3) << " ms ("
            << r.termination << ")\n";
  for (const auto& p : r.parameters) {
    std::cout << "  " << std::left << std::setw(34) << p.name << std::right << std::setw(12)
              << num(p.value, 6) << "  +- "
              << (p.identifiable && std::isfinite(p.sigma) ? num(p.sigma, 3)
                                                           : std::string("(not identifiable)"))
              << "\n";
  }
  std::cout << "residual sigma " << num(r.residual_sigma_K, 4) << " K over " << r.residuals
            << " samples\n";
  for (std::size_t i = 0; i < r.logs.size(); ++i) {
    std::cout << "  " << r.logs[i].source << ": RMS " << num(r.logs[i].rms_K, 4) << " K ("
              << r.logs[i].samples << " samples)";
    if (i < plots.size() && !plots[i].png.empty()) std::cout << ", plot " << plots[i].png;
    std::cout << "\n";
  }
  for (const auto& c : r.strong_correlations) std::cout << "strongly correlated: " << c << "\n";
  for (const auto& u : r.unidentifiable_reasons) std::cout << "NOT IDENTIFIABLE: " << u << "\n";
  for (const auto& n : r.notes) std::cout << "note: " << n << "\n";
  if (!gnuplot && !plots.empty())
    std::cout << "note: gnuplot not found: plots skipped (data in " << plots.front().csv
              << ", ...)\n";
  std::cout << "wrote " << output << "\n";
}

template <class F>
auto read_logs(const std::vector<std::string>& paths, F reader) {
  std::vector<decltype(reader(std::string()))> logs;
  for (const auto& p : paths) {
    if (!fs::exists(p)) throw UserError(p + ": no such file");
    try {
      logs.push_back(reader(p));
    } catch (const id::TransientLogError& e) {
      throw UserError(e.what());
    }
  }
  return logs;
}

struct ThermalOptions : CommonOptions {
  std::optional<double> diameter_mm, density, specific_heat, resistivity;
};

void run_thermal(const ThermalOptions& o) {
  std::optional<id::WireGeometryMaterial> physics;
  const int given = o.diameter_mm.has_value() + o.density.has_value() +
                    o.specific_heat.has_value() + o.resistivity.has_value();
  if (given > 0 && given < 4) {
    std::string missing;
    if (!o.diameter_mm) missing += " --diameter-mm";
    if (!o.density) missing += " --density";
    if (!o.specific_heat) missing += " --specific-heat";
    if (!o.resistivity) missing += " --resistivity";
    throw UserError(
        "fitting H needs all of --diameter-mm, --density, --specific-heat, "
        "--resistivity; missing:" +
        missing);
  }
  if (given == 4) {
    const auto positive = [](const char* flag, double v) {
      if (!(v > 0) || !std::isfinite(v))
        throw UserError(std::string(flag) + " " + num(v) + ": must be a positive number");
    };
    positive("--diameter-mm", *o.diameter_mm);
    positive("--density", *o.density);
    positive("--specific-heat", *o.specific_heat);
    positive("--resistivity", *o.resistivity);
    physics = id::WireGeometryMaterial{*o.diameter_mm * 1e-3, *o.density, *o.specific_heat,
                                       *o.resistivity};
  }
  const auto logs =
      read_logs(o.logs, [](const std::string& p) { return id::read_transient_log(p); });
  id::ThermalFitOptions fo;
  fo.physics = physics;
  const id::ThermalFit fit = id::fit_lumped_thermal(logs, fo);
  write_file(o.output, id::to_thermal_yaml(fit), "-o");

  std::vector<PlotFiles> plots;
  const bool gnuplot = !o.no_plots && have_gnuplot();
  if (!o.no_plots) {
    const fs::path dir = plot_directory(o);
    const auto stems = plot_stems(o.output, o.logs);
    for (std::size_t i = 0; i < logs.size(); ++i) {
      plots.push_back(write_fit_plot(dir, stems[i], fit.report.logs[i],
                                     {{"current_A", logs[i].current_A}}, gnuplot,
                                     "identify thermal: " + logs[i].source));
    }
  }
  if (o.json) {
    nlohmann::json j = report_json(fit.report);
    j["command"] = "identify thermal";
    j["output"] = o.output;
    j["model"] = {{"tau_s", fit.model.tau_s},
                  {"c_K_per_A2", fit.model.c_K_per_A2},
                  {"ambient_C", fit.model.ambient_C}};
    if (fit.heat_transfer_W_per_m2K)
      j["model"]["heat_transfer_W_per_m2K"] = *fit.heat_transfer_W_per_m2K;
    j["plots_skipped"] = !gnuplot;
    nlohmann::json jl = nlohmann::json::array();
    for (std::size_t i = 0; i < fit.report.logs.size(); ++i) {
      const auto& l = fit.report.logs[i];
      nlohmann::json e{{"source", l.source}, {"samples", l.samples}, {"rms_K", l.rms_K}};
      if (i < plots.size()) {
        e["data"] = plots[i].csv;
        if (!plots[i].png.empty()) e["plots"] = {plots[i].png, plots[i].svg};
      }
      jl.push_back(e);
    }
    j["logs"] = jl;
    std::cout << j.dump() << "\n";
    return;
  }
  std::cout << "identify thermal: " << logs.size() << " log" << (logs.size() == 1 ? "" : "s")
            << (physics ? ", H fitted with tau and c from the wire's physics" : "") << "\n";
  print_report(fit.report, plots, o.output, gnuplot || o.no_plots);
}

struct BeamOptions : CommonOptions {
  std::string rig;
  int refinement = 1;
  double max_step_s = 0.25;
  int max_iterations = 50;
};

void run_beam_thermal(const BeamOptions& o) {
  const md::Rig rig = md::resolve_rig(o.rig);
  if (!rig.beam) {
    throw UserError("--rig " + o.rig + ": rig '" + rig.name + "' is a " + md::to_string(rig.type) +
                    " rig; identify beam-thermal needs a beam or frame rig (a beam: section)");
  }
  if (o.refinement < 1 || o.refinement > 4)
    throw UserError("--refinement " + std::to_string(o.refinement) + ": must be 1..4");
  if (!(o.max_step_s > 0) || !std::isfinite(o.max_step_s))
    throw UserError("--max-step " + num(o.max_step_s) + ": must be a positive number of seconds");
  const auto logs =
      read_logs(o.logs, [](const std::string& p) { return id::read_beam_transient_log(p); });
  id::BeamThermalFitOptions fo;
  fo.refinement = o.refinement;
  fo.max_step_s = o.max_step_s;
  fo.max_iterations = o.max_iterations;
  id::BeamThermalFit fit;
  try {
    fit = id::fit_beam_thermal(logs, rig.beam->section, rig.beam->thermal, fo);
  } catch (const id::TransientLogError& e) {
    throw UserError(e.what());
  }
  write_file(o.output, id::to_beam_thermal_yaml(fit, rig.name), "-o");

  std::vector<PlotFiles> plots;
  const bool gnuplot = !o.no_plots && have_gnuplot();
  if (!o.no_plots) {
    const fs::path dir = plot_directory(o);
    const auto stems = plot_stems(o.output, o.logs);
    for (std::size_t i = 0; i < logs.size(); ++i) {
      plots.push_back(write_fit_plot(dir, stems[i], fit.report.logs[i],
                                     {{"current_top_A", logs[i].current_top_A},
                                      {"current_bottom_A", logs[i].current_bottom_A}},
                                     gnuplot, "identify beam-thermal: " + logs[i].source));
    }
  }
  if (o.json) {
    nlohmann::json j = report_json(fit.report);
    j["command"] = "identify beam-thermal";
    j["rig"] = rig.name;
    j["output"] = o.output;
    j["refinement"] = fit.refinement;
    j["step_s"] = fit.step_s;
    j["beam"] = {{"matrix.specific_heat_J_per_kgK", fit.properties.matrix_specific_heat_J_per_kgK},
                 {"matrix.conductivity_W_per_mK", fit.properties.matrix_conductivity_W_per_mK},
                 {"heat_transfer_W_per_m2K", fit.properties.heat_transfer_W_per_m2K},
                 {"ambient_C", fit.properties.ambient_C}};
    j["plots_skipped"] = !gnuplot;
    nlohmann::json jl = nlohmann::json::array();
    for (std::size_t i = 0; i < fit.report.logs.size(); ++i) {
      const auto& l = fit.report.logs[i];
      nlohmann::json e{{"source", l.source}, {"samples", l.samples}, {"rms_K", l.rms_K}};
      if (i < plots.size()) {
        e["data"] = plots[i].csv;
        if (!plots[i].png.empty()) e["plots"] = {plots[i].png, plots[i].svg};
      }
      jl.push_back(e);
    }
    j["logs"] = jl;
    std::cout << j.dump() << "\n";
    return;
  }
  std::cout << "identify beam-thermal: " << logs.size() << " log" << (logs.size() == 1 ? "" : "s")
            << " through the FEM of rig '" << rig.name << "' (refinement " << fit.refinement
            << ", step " << num(fit.step_s, 4) << " s)\n";
  print_report(fit.report, plots, o.output, gnuplot || o.no_plots);
}

void add_common(CLI::App* sub, CommonOptions& o) {
  sub->add_option("logs", o.logs, "Transient log CSV files")->required();
  sub->add_option("-o,--output", o.output, "Parameter file to write (YAML)")->required();
  sub->add_option("--plot-dir", o.plot_dir,
                  "Directory for the per-log fit CSV and PNG/SVG plots (default: <output "
                  "stem>-plots/ beside -o)");
  sub->add_flag("--no-plots", o.no_plots, "Write no fit CSV or plots");
  sub->add_flag("--json", o.json, "Print a one-object JSON summary");
}

}  // namespace

void add_identify_thermal_subcommands(CLI::App* identify) {
  auto thermal_opts = std::make_shared<ThermalOptions>();
  auto* thermal = identify->add_subcommand(
      "thermal",
      "Fit tau, c and theta_inf of the lumped wire model (2.39) to transient logs "
      "(time_s, current_A, temperature_C); with the wire's physics, H instead of tau and c");
  add_common(thermal, *thermal_opts);
  thermal->add_option("--diameter-mm", thermal_opts->diameter_mm, "Round wire diameter, mm");
  thermal->add_option("--density", thermal_opts->density, "Wire density, kg/m^3");
  thermal->add_option("--specific-heat", thermal_opts->specific_heat,
                      "Wire specific heat, J/(kg K)");
  thermal->add_option("--resistivity", thermal_opts->resistivity,
                      "Wire resistivity (specific resistance), ohm m");
  thermal->callback([thermal_opts] { run_thermal(*thermal_opts); });

  auto beam_opts = std::make_shared<BeamOptions>();
  auto* beam = identify->add_subcommand(
      "beam-thermal",
      "Fit the beam matrix's c_p and kappa and the convection H through the cross-section FEM "
      "to beam transient logs (time_s, current_top_A, current_bottom_A, surface_top_C, "
      "surface_bottom_C)");
  add_common(beam, *beam_opts);
  beam->add_option("--rig", beam_opts->rig, "Beam or frame rig file or built-in name")->required();
  beam->add_option("--refinement", beam_opts->refinement,
                   "FEM mesh refinement for the fit (1 coarse .. 4)")
      ->capture_default_str();
  beam->add_option("--max-step", beam_opts->max_step_s,
                   "Largest FEM step, s (the log's step is divided until at most this)")
      ->capture_default_str();
  beam->add_option("--max-iterations", beam_opts->max_iterations, "Solver iteration limit")
      ->capture_default_str();
  beam->callback([beam_opts] { run_beam_thermal(*beam_opts); });
}

}  // namespace smactl::cli
