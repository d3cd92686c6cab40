// `smactl identify`: fit material and thermal parameters to logs (docs/identification.md). This file owns the
// `identify` verb and `identify tensile`; `thermal` and `beam-thermal` come from
// cmd_identify_thermal.cpp when it is built (SMACTL_HAVE_IDENTIFY_THERMAL).
#include "commands.hpp"

#include <smactl/identify/logs.hpp>
#include <smactl/identify/tensile.hpp>
#include <smactl/models/material.hpp>

#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

namespace smactl::cli {

namespace {

namespace fs = std::filesystem;
namespace id = smactl::identify;

struct TensileCliOptions {
  std::vector<std::string> logs;
  std::string output;
  std::string start = models::kDefaultMaterialName;
  std::string name;
  std::string form = "coefficients";
  std::string loss = "none";
  double loss_scale_MPa = 5.0;
  std::optional<double> l_ref_mm, area_mm2, initial_m;
  std::vector<double> temperature_range_C;
  int starts = 8;
  unsigned seed = 1;
  std::string plot_dir;
  std::vector<std::string> validate;  ///< held-out logs: predicted with the fit, RMS reported
  bool no_plots = false;
  bool json = false;
};

/// NaN -> null in JSON.
nlohmann::json num(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
}

std::string fixed(double v, int digits) {
  if (!std::isfinite(v)) return "n/a";
  std::ostringstream os;
  os << std::setprecision(digits) << v;
  return os.str();
}

std::string command_line(const TensileCliOptions& o) {
  std::string s = "smactl identify tensile";
  for (const auto& l : o.logs) s += " " + l;
  s += " -o " + o.output;
  if (o.start != models::kDefaultMaterialName) s += " --start " + o.start;
  if (o.l_ref_mm) s += " --l-ref-mm " + fixed(*o.l_ref_mm, 10);
  if (o.area_mm2) s += " --area-mm2 " + fixed(*o.area_mm2, 10);
  if (o.initial_m) s += " --initial-m " + fixed(*o.initial_m, 10);
  if (o.loss != "none")
    s += " --loss " + o.loss + " --loss-scale-MPa " + fixed(o.loss_scale_MPa, 10);
  if (o.starts != 8) s += " --starts " + std::to_string(o.starts);
  if (o.seed != 1) s += " --seed " + std::to_string(o.seed);
  if (o.temperature_range_C.size() == 2) {
    s += " --temperature-range-C " + fixed(o.temperature_range_C[0], 10) + " " +
         fixed(o.temperature_range_C[1], 10);
  }
  return s;
}

void run_tensile(const TensileCliOptions& o) {
  if (o.form != "coefficients") {
    throw UserError("--form " + o.form +
                    ": only the coefficient form is implemented so far (the 16 coefficients of "
                    "eq. 2.26); convert the result with `smactl material convert` if needed");
  }
  id::TensileFitOptions fo;
  if (o.loss == "none") {
    fo.loss = id::LossKind::none;
  } else if (o.loss == "huber") {
    fo.loss = id::LossKind::huber;
  } else if (o.loss == "cauchy") {
    fo.loss = id::LossKind::cauchy;
  } else {
    throw UserError("--loss " + o.loss + ": expected none, huber or cauchy");
  }
  if (!(o.loss_scale_MPa > 0)) {
    throw UserError("--loss-scale-MPa " + fixed(o.loss_scale_MPa, 6) + ": must be positive");
  }
  if (o.initial_m && (*o.initial_m < 0 || *o.initial_m > 1)) {
    throw UserError("--initial-m " + fixed(*o.initial_m, 6) + ": must lie in [0, 1]");
  }
  if (o.starts < 1) throw UserError("--starts " + std::to_string(o.starts) + ": at least 1");
  fo.loss_scale_MPa = o.loss_scale_MPa;
  fo.initial_m = o.initial_m;
  fo.starts = o.starts;
  fo.seed = o.seed;
  fo.start = models::resolve_material(o.start);
  fo.name = o.name.empty() ? fs::path(o.output).stem().string() : o.name;
  if (o.temperature_range_C.size() == 2) {
    fo.temperature_range_C = std::make_pair(o.temperature_range_C[0], o.temperature_range_C[1]);
  }

  id::TensileLogOptions lo;
  lo.l_ref_mm = o.l_ref_mm;
  lo.area_mm2 = o.area_mm2;
  std::vector<id::TensileLog> logs;
  for (const auto& path : o.logs) logs.push_back(id::read_tensile_log(path, lo));

  // held-out logs, read before the fit so that a bad one is refused before any work
  std::vector<id::TensileLog> held_out;
  for (const auto& path : o.validate) held_out.push_back(id::read_tensile_log(path, lo));

  const id::TensileFitResult fit = id::fit_tensile(logs, fo);
  // the fitted material's prediction of each held-out log (strain driver; initial m as the fit's
  // logs)
  std::vector<double> held_out_rms_MPa;
  for (const auto& l : held_out) {
    held_out_rms_MPa.push_back(id::rms_stress_error_MPa(
        fit.material, l, o.initial_m ? *o.initial_m : l.initial_m.value_or(0.0)));
  }

  // The material file.
  {
    std::ofstream out(o.output);
    if (!out) throw UserError(o.output + ": cannot write the material file");
    out << id::material_file_header(fit, command_line(o)) << models::to_yaml(fit.material);
    out.close();
    if (!out) throw UserError(o.output + ": write failed");
  }
  id::PlotOutput plots;
  if (!o.no_plots) {
    const fs::path out_path(o.output);
    const std::string dir =
        o.plot_dir.empty()
            ? (out_path.parent_path() / (out_path.stem().string() + "-plots")).string()
            : o.plot_dir;
    plots = id::write_fit_plots(fit, logs, dir, out_path.stem().string());
  }

  if (o.json) {
    nlohmann::json j;
    j["output"] = o.output;
    j["material"] = fit.material.name;
    j["converged"] = fit.converged;
    j["termination"] = fit.termination;
    j["best_start"] = fit.best_start;
    j["theta_ref_C"] = fit.theta_ref_C;
    j["samples"] = fit.residuals;
    j["rank"] = fit.rank;
    j["rms_MPa"] = fit.rms_MPa;
    j["residual_sigma_MPa"] = num(std::sqrt(fit.residual_variance_MPa2));
    j["covariance_ok"] = fit.covariance_ok;
    j["loss"] = o.loss;
    j["temperature_range_C"] = {fit.material.theta_min_C, fit.material.theta_max_C};
    for (std::size_t k = 0; k < fit.logs.size(); ++k) {
      const auto& l = fit.logs[k];
      j["logs"].push_back({{"source", l.source},
                           {"samples", l.samples},
                           {"temperature_min_C", l.temperature_min_C},
                           {"temperature_max_C", l.temperature_max_C},
                           {"initial_m", l.initial_m},
                           {"rms_MPa", l.rms_MPa},
                           {"max_abs_MPa", l.max_abs_MPa},
                           {"raw", logs[k].raw},
                           {"dropped_duplicate_rows", logs[k].dropped_duplicate_rows},
                           {"gaps", logs[k].gaps.size()},
                           {"ignored_columns", logs[k].ignored_columns},
                           {"notes", logs[k].notes}});
    }
    for (const auto& s : fit.starts) {
      j["starts"].push_back({{"description", s.description},
                             {"initial_cost", s.initial_cost},
                             {"final_cost", s.final_cost},
                             {"iterations", s.iterations},
                             {"termination", s.termination},
                             {"valid", s.valid},
                             {"invalid_reason", s.invalid_reason}});
    }
    for (const auto& p : fit.parameters) {
      j["parameters"][p.name] = {{"value", p.value},
                                 {"sigma", num(p.sigma)},
                                 {"unit", p.unit},
                                 {"identifiable", p.identifiable}};
    }
    for (const auto& p : fit.coefficients) {
      j["coefficients"][p.name] = {{"value", p.value}, {"sigma", num(p.sigma)}, {"unit", p.unit}};
    }
    for (const auto& v : fit.vertices) {
      j["vertices"].push_back({{"vertex", v.vertex},
                               {"temperature_C", v.temperature_C},
                               {"strain", v.strain},
                               {"strain_sigma", num(v.strain_sigma)},
                               {"stress_MPa", v.stress_MPa},
                               {"stress_sigma_MPa", num(v.stress_sigma_MPa)}});
    }
    j["unidentifiable"] = fit.unidentifiable;
    j["identifiability_notes"] = fit.identifiability_notes;
    j["correlations"] = nlohmann::json::array();
    for (const auto& c : fit.correlations)
      j["correlations"].push_back({{"a", c.a}, {"b", c.b}, {"r", c.r}});
    j["plots"] = plots.files;
    if (!plots.note.empty()) j["plot_note"] = plots.note;
    j["validation"] = nlohmann::json::array();
    for (std::size_t k = 0; k < held_out.size(); ++k) {
      j["validation"].push_back({{"log", held_out[k].source},
                                 {"samples", held_out[k].size()},
                                 {"rms_MPa", held_out_rms_MPa[k]},
                                 {"error", "predicted - logged stress, not in the fit"}});
    }
    std::cout << j.dump() << "\n";
    return;
  }

  std::cout << "identify tensile: " << fit.logs.size() << " log(s), " << fit.residuals
            << " samples -> " << o.output << " (material '" << fit.material.name << "', valid on "
            << fit.material.theta_min_C << ".." << fit.material.theta_max_C << " C)\n";
  for (std::size_t k = 0; k < logs.size(); ++k) {
    std::cout << "  log " << logs[k].source << ": " << logs[k].size() << " samples"
              << (logs[k].raw ? " (raw, converted by eq. 2.19)" : "") << "\n";
    for (const auto& n : logs[k].notes) std::cout << "    " << n << "\n";
  }
  std::cout << "status: " << fit.termination << " (best of " << fit.starts.size()
            << " starts: " << fit.starts[static_cast<std::size_t>(fit.best_start)].description
            << ")\n";
  for (const auto& s : fit.starts) {
    std::cout << "  start " << s.description << ": cost " << fixed(s.initial_cost, 6) << " -> "
              << fixed(s.final_cost, 6) << " MPa^2 in " << s.iterations << " iterations, "
              << s.termination << (s.valid ? "" : ", invalid: " + s.invalid_reason) << "\n";
  }
  std::cout << "residual RMS per log (MPa):\n";
  for (const auto& l : fit.logs) {
    std::cout << "  " << l.source << ": " << fixed(l.rms_MPa, 4) << " (max "
              << fixed(l.max_abs_MPa, 4) << ", " << fixed(l.temperature_min_C, 4) << ".."
              << fixed(l.temperature_max_C, 4) << " C)\n";
  }
  std::cout << "residual sigma " << fixed(std::sqrt(fit.residual_variance_MPa2), 4)
            << " MPa (SSR/(n - " << fit.rank << ")); theta_ref " << fixed(fit.theta_ref_C, 5)
            << " C\n";
  std::cout << "parameters (value +- sigma):\n";
  for (const auto& p : fit.parameters) {
    std::cout << "  " << std::left << std::setw(18) << p.name << std::right << " "
              << fixed(p.value, 6) << " +- "
              << (p.identifiable ? fixed(p.sigma, 3) : std::string("undetermined")) << " " << p.unit
              << "\n";
  }
  std::cout << "vertices (strain, stress MPa, +- sigma):\n";
  for (const auto& v : fit.vertices) {
    std::cout << "  " << fixed(v.temperature_C, 4) << " C " << v.vertex << ": "
              << fixed(v.strain, 5) << " +- " << fixed(v.strain_sigma, 2) << ", "
              << fixed(v.stress_MPa, 5) << " +- " << fixed(v.stress_sigma_MPa, 2) << "\n";
  }
  if (fit.unidentifiable.empty()) {
    std::cout << "identifiability: all 16 parameters determined (Jacobian rank 16)\n";
  } else {
    std::cout << "identifiability: rank " << fit.rank << " of 16\n";
    for (const auto& n : fit.identifiability_notes) std::cout << "  " << n << "\n";
  }
  for (const auto& c : fit.correlations) {
    std::cout << "  strongly correlated: " << c.a << " and " << c.b << " (r = " << fixed(c.r, 4)
              << ")\n";
  }
  for (std::size_t k = 0; k < held_out.size(); ++k) {
    std::cout << "validation (held out, not in the fit): " << held_out[k].source << ": "
              << held_out[k].size() << " samples, RMS " << fixed(held_out_rms_MPa[k], 4)
              << " MPa of predicted - logged stress\n";
  }
  for (const auto& f : plots.files) std::cout << "plot: " << f << "\n";
  if (!plots.note.empty()) std::cout << "plots: " << plots.note << "\n";
}

}  // namespace

void add_identify_commands(CLI::App& app) {
  auto* identify = app.add_subcommand("identify", "Fit material and thermal parameters to logs");
  identify->require_subcommand(1);

  auto o = std::make_shared<TensileCliOptions>();
  auto* t = identify->add_subcommand(
      "tensile",
      "Fit the 16 bilinear coefficients (eq. 2.26) to tensile logs: the model runs along each "
      "logged strain/temperature history and is compared with the logged stress");
  t->add_option("logs", o->logs,
                "Tensile logs (CSV: strain,stress_MPa,temperature_C or "
                "time_s,elongation_mm,force_N,temperature_C)")
      ->required()
      ->check(CLI::ExistingFile);
  t->add_option("-o,--output", o->output, "Material file to write (YAML)")->required();
  t->add_option("--start", o->start, "Start material: file or 'niti-default'")
      ->capture_default_str();
  t->add_option("--name", o->name, "Name of the fitted material (default: the output's stem)");
  t->add_option("--form", o->form, "Parameter form: coefficients (transformation: not yet)")
      ->capture_default_str();
  t->add_option("--l-ref-mm", o->l_ref_mm, "Wire reference length for raw logs, mm");
  t->add_option("--area-mm2", o->area_mm2, "Wire reference cross-section for raw logs, mm^2");
  t->add_option("--initial-m", o->initial_m,
                "Initial martensite fraction of every log (default: '# initial_m:' or 0)");
  t->add_option("--loss", o->loss, "Robust loss: none, huber, cauchy")->capture_default_str();
  t->add_option("--loss-scale-MPa", o->loss_scale_MPa, "Scale of the robust loss, MPa")
      ->capture_default_str();
  t->add_option("--starts", o->starts, "Number of starts (start material + perturbed)")
      ->capture_default_str();
  t->add_option("--seed", o->seed, "Seed of the perturbed starts")->capture_default_str();
  t->add_option("--temperature-range-C", o->temperature_range_C,
                "Range the result is valid on (default: the start's, widened to the logs')")
      ->expected(2);
  t->add_option("--plot-dir", o->plot_dir, "Where the plots go (default: <output stem>-plots/)");
  t->add_option(
       "--validate", o->validate,
       "A held-out tensile log (repeatable): predicted with the fitted material, its RMS reported")
      ->check(CLI::ExistingFile);
  t->add_flag("--no-plots", o->no_plots, "Write no plots");
  t->add_flag("--json", o->json, "Print a one-object JSON summary");
  t->callback([o] { run_tensile(*o); });

#ifdef SMACTL_HAVE_IDENTIFY_THERMAL
  add_identify_thermal_subcommands(identify);
#endif
}

}  // namespace smactl::cli
