#include "commands.hpp"

#include <smactl/models/thesis_wire.hpp>
#include <smactl/optimizer/material_design.hpp>

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

namespace smactl::cli {

namespace {

std::string num(double v, int prec = 4) {
  std::ostringstream os;
  os << std::setprecision(prec) << v;
  return os.str();
}

void print_thesis_table(const models::Material& mat, bool markdown, bool json) {
  const auto rows = models::compare_with_thesis(mat);
  if (json) {
    nlohmann::json j = nlohmann::json::array();
    for (const auto& r : rows) {
      j.push_back({{"quantity", r.quantity}, {"source", r.source}, {"unit", r.unit},
                   {"thesis", r.thesis}, {"model", r.model}, {"relation", r.relation},
                   {"holds", r.holds}, {"tolerance", r.tolerance}});
    }
    std::cout << nlohmann::json{{"material", mat.name}, {"rows", j}}.dump() << "\n";
    return;
  }
  if (markdown) {
    std::cout << models::thesis_table_markdown(mat);
    return;
  }
  int held = 0;
  for (const auto& r : rows) {
    held += r.holds;
    const std::string req = r.relation == "=" ? "within " + num(100 * r.tolerance, 3) + " %"
                                              : "model " + r.relation + " thesis";
    {
      std::cout << std::left << std::setw(58) << r.quantity << std::right << std::setw(10)
                << num(r.thesis) << std::setw(12) << num(r.model) << "  " << std::left
                << std::setw(6) << r.unit << std::setw(18) << req << (r.holds ? "ok" : "MISSED")
                << "\n";
    }
  }
 std::cout << held << " of " << rows.size() << " thesis facts reproduced\n";
}

void print_material(const models::Material& mat, bool json) {
  const models::VertexLines v = models::vertices_from_coefficients(mat.coeffs);
  const models::TransformationTemperatures tt = models::transformation_temperatures(mat);
  if (json) {
    nlohmann::json j;
    j["name"] = mat.name;
    j["temperature_range_C"] = {mat.theta_min_C, mat.theta_max_C};
    j["transformation_temperatures_C"] = {{"Ms", tt.Ms_C}, {"Mf", tt.Mf_C}, {"As", tt.As_C}, {"Af", tt.Af_C}};
    std::cout << j.dump() << "\n";
    return;
  }
  std::cout << models::to_yaml(mat);
  std::cout << "# zero-stress transformation temperatures: Ms " << num(tt.Ms_C) << " C, Mf "
            << num(tt.Mf_C) << " C, As " << num(tt.As_C) << " C, Af " << num(tt.Af_C) << " C\n";
  std::cout << "# vertices (strain %, stress MPa):\n";
  for (double th : {mat.theta_min_C, 22.0, 75.0, mat.theta_max_C}) {
    const auto line = [&](const char* name, const models::VertexLine& l) {
      std::cout << "  " << name << " (" << num(100 * (l.e_per_K * th + l.e0)) << ", "
                << num((l.p_Pa_per_K * th + l.p0_Pa) / 1e6) << ")";
    };
    std::cout << "#  " << num(th) << " C:";
    line("af", v.af);
    line("ms", v.ms);
    line("mf", v.mf);
    line("as", v.as);
    std::cout << "\n";
  }
}

}  // namespace

void add_material_commands(CLI::App& app) {
  auto* material = app.add_subcommand("material", "Inspect, check, convert and design material files");
  material->require_subcommand(1);

  auto name = std::make_shared<std::string>(models::kDefaultMaterialName);
  auto json = std::make_shared<bool>(false);
  auto markdown = std::make_shared<bool>(false);

  auto* show = material->add_subcommand("show", "Print a material's coefficients, vertices and transformation temperatures");
  show->add_option("--material", *name, "Material file or 'niti-default'")->capture_default_str();
  show->add_flag("--json", *json, "Print a one-object JSON summary");
  show->callback([name, json] { print_material(models::resolve_material(*name), *json); });

  auto file = std::make_shared<std::string>();
  auto* check = material->add_subcommand("check", "Validate a material file (exit 1 with key, value and rule if broken)");
  check->add_option("file", *file, "Material file")->required();
  check->callback([file] {
    const models::Material m = models::load_material_file(*file);
    std::cout << *file << ": valid material '" << m.name << "' over [" << m.theta_min_C << ", "
              << m.theta_max_C << "] C\n";
  });

  auto out = std::make_shared<std::string>();
  auto* convert = material->add_subcommand("convert", "Write any material file (e.g. transformation terms) in coefficient form");
  convert->add_option("file", *file, "Material file")->required();
  convert->add_option("-o,--output", *out, "Output material file")->required();
  convert->callback([file, out] {
    const models::Material m = models::load_material_file(*file);
    std::ofstream os(*out);
    if (!os) throw UserError(*out + ": cannot write");
    os << models::to_yaml(m);
  });

  auto* table = material->add_subcommand("thesis-table", "Compare a material with what the thesis reports about its wire");
  table->add_option("--material", *name, "Material file or 'niti-default'")->capture_default_str();
  table->add_flag("--markdown", *markdown, "Print a Markdown table (docs/results/default-material.md)");
  table->add_flag("--json", *json, "Print JSON");
  table->callback([name, markdown, json] { print_thesis_table(models::resolve_material(*name), *markdown, *json); });

  auto evals = std::make_shared<int>(120000);
  auto* fit = material->add_subcommand("fit-thesis", "Fit a material to the thesis's wire facts (NLopt); how niti-default was made");
  fit->add_option("-o,--output", *out, "Output material file")->required();
  fit->add_option("--evaluations", *evals, "Objective evaluations")->capture_default_str();
  auto stiffer = std::make_shared<bool>(false);
  fit->add_flag("--austenite-stiffer", *stiffer,
                "Keep the austenite modulus E_A at least the martensite modulus E_M, as in real NiTi");
  fit->callback([out, evals, stiffer] {
    const auto t0 = std::chrono::steady_clock::now();
    optimizer::ThesisFitOptions options;
    options.austenite_at_least_as_stiff = *stiffer;
    const auto result = optimizer::fit_thesis_wire_material(*evals, [&](int n, double best) {
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::cerr << "fit-thesis: " << n << " evaluations, best objective " << best << ", " << num(s, 3) << " s\n";
    }, options);
    std::ofstream os(*out);
    if (!os) throw UserError(*out + ": cannot write");
    os << "# Made by: smactl material fit-thesis -o " << *out << " --evaluations " << *evals
       << (*stiffer ? " --austenite-stiffer" : "") << "\n";
    os << "# objective " << result.objective << " after " << result.evaluations << " evaluations\n";
    os << models::to_yaml(result.material);
    os.close();
    std::cout << "fit-thesis: objective " << result.objective << " after " << result.evaluations
              << " evaluations -> " << *out << "\n";
    std::cout << "fit-thesis: E_A " << num(result.austenite_modulus_GPa, 4) << " GPa, E_M "
              << num(result.martensite_modulus_GPa, 4) << " GPa\n";
    print_thesis_table(result.material, false, false);
  });
}

}  // namespace smactl::cli
