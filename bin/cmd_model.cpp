#include "commands.hpp"

#include <smactl/models/history.hpp>
#include <smactl/trajectories/csv.hpp>

#include <nlohmann/json.hpp>

#include <fstream>
#include <iostream>
#include <map>

namespace smactl::cli {

namespace {

using models::HistoryDriver;
namespace tr = smactl::trajectories;

struct EvalOptions {
  std::string material = models::kDefaultMaterialName;
  std::string input, output;
  double initial_m = 0.0;
  double initial_temperature_C = 22.0;
  bool json = false;
};

void run_eval(const EvalOptions& o) {
  const models::Material mat = models::resolve_material(o.material);
  const tr::CsvTable in = tr::read_csv_file(o.input);
  const bool has_e = in.find("strain").has_value(), has_p = in.find("stress_MPa").has_value(),
             has_t = in.find("temperature_C").has_value();
  HistoryDriver driver;
  std::size_t c0, c1;
  double s0 = 1.0, s1 = 1.0;
  if (has_e && has_t && !has_p) {
    driver = HistoryDriver::stress_from_strain_temperature;
    c0 = in.require("strain");
    c1 = in.require("temperature_C");
  } else if (has_p && has_t && !has_e) {
    driver = HistoryDriver::strain_from_stress_temperature;
    c0 = in.require("stress_MPa");
    c1 = in.require("temperature_C");
    s0 = 1e6;
  } else if (has_e && has_p && !has_t) {
    driver = HistoryDriver::temperature_from_strain_stress;
    c0 = in.require("strain");
    c1 = in.require("stress_MPa");
    s1 = 1e6;
  } else {
    std::string have;
    for (const auto& c : in.columns) have += (have.empty() ? "" : ", ") + c;
    throw tr::CsvError(in.source + ":" + std::to_string(in.header_line) +
                       ": expected exactly two of the columns strain, stress_MPa, temperature_C"
                       " (columns: " + have + ")");
  }
  if (o.initial_m < 0 || o.initial_m > 1) throw UserError("--initial-m must lie in [0, 1]");
  std::vector<std::array<double, 2>> inputs;
  inputs.reserve(in.rows.size());
  for (const auto& r : in.rows) inputs.push_back({r[c0] * s0, r[c1] * s1});
  const models::WireState<double> initial{o.initial_m, o.initial_m >= 1 ? 1.0 : 0.0, o.initial_temperature_C};
  const auto hist = models::evaluate_history(mat, driver, inputs, initial);

  std::vector<std::string> cols = in.columns;
  const char* computed = driver == HistoryDriver::stress_from_strain_temperature   ? "stress_MPa"
                         : driver == HistoryDriver::strain_from_stress_temperature ? "strain"
                                                                                    : "temperature_C";
  cols.insert(cols.end(), {computed, "m", "xi", "branch", "status"});
  std::vector<std::vector<std::string>> rows;
  std::map<std::string, int> branches, statuses;
  for (std::size_t i = 0; i < hist.size(); ++i) {
    std::vector<std::string> r;
    for (double v : in.rows[i]) r.push_back(tr::format_number(v));
    const auto& h = hist[i];
    const double value = driver == HistoryDriver::stress_from_strain_temperature   ? h.stress_Pa / 1e6
                         : driver == HistoryDriver::strain_from_stress_temperature ? h.strain
                                                                                    : h.theta_C;
    r.push_back(tr::format_number(value));
    r.push_back(tr::format_number(h.m));
    r.push_back(tr::format_number(h.xi));
    r.push_back(models::to_string(h.branch));
    r.push_back(models::to_string(h.status));
    ++branches[models::to_string(h.branch)];
    ++statuses[models::to_string(h.status)];
    rows.push_back(std::move(r));
  }
  std::ofstream out(o.output);
  if (!out) throw UserError(o.output + ": cannot write output file");
  tr::write_csv(out, cols, rows, {{"material", mat.name}, {"source", o.input}});
  out.close();
  if (!out) throw UserError(o.output + ": write failed");

  if (o.json) {
    nlohmann::json j;
    j["input"] = o.input;
    j["output"] = o.output;
    j["material"] = mat.name;
    j["computed"] = computed;
    j["rows"] = hist.size();
    j["branches"] = branches;
    j["statuses"] = statuses;
    if (!hist.empty()) {
      j["final"] = {{"m", hist.back().m}, {"xi", hist.back().xi}, {"strain", hist.back().strain},
                    {"stress_MPa", hist.back().stress_Pa / 1e6}, {"temperature_C", hist.back().theta_C}};
    }
    std::cout << j.dump() << "\n";
  } else {
    std::cout << "model eval: " << hist.size() << " rows, computed " << computed << " -> " << o.output << "\n";
    for (const auto& [k, v] : branches) std::cout << "  branch " << k << ": " << v << " rows\n";
    for (const auto& [k, v] : statuses)
      if (k != "ok") std::cout << "  status " << k << ": " << v << " rows\n";
  }
}

}  // namespace

void add_model_commands(CLI::App& app) {
  auto* model = app.add_subcommand("model", "Evaluate the SMA wire model");
  model->require_subcommand(1);
  auto opts = std::make_shared<EvalOptions>();
  auto* eval = model->add_subcommand(
      "eval",
      "Walk a CSV history row by row: strain,temperature_C -> stress_MPa; stress_MPa,temperature_C "
      "-> strain; strain,stress_MPa -> temperature_C; always with m, xi, branch");
  eval->add_option("--material", opts->material, "Material file or 'niti-default'")->capture_default_str();
  eval->add_option("--input", opts->input, "History CSV")->required()->check(CLI::ExistingFile);
  eval->add_option("-o,--output", opts->output, "Output CSV")->required();
  eval->add_option("--initial-m", opts->initial_m, "Initial martensite fraction (default austenite, 0)")
      ->capture_default_str();
  eval->add_option("--initial-temperature-C", opts->initial_temperature_C,
                   "Temperature the temperature driver starts from")
      ->capture_default_str();
  eval->add_flag("--json", opts->json, "Print a one-object JSON summary");
  eval->callback([opts] { run_eval(*opts); });
}

}  // namespace smactl::cli
