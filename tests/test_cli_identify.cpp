// End-to-end tests of `smactl identify tensile LOGS... -o material.yaml` (bin/cmd_identify.cpp):
// fits the shipped synthetic logs (examples/logs/, made by scripts/make-synthetic-logs.sh from
// examples/materials/niti-synthetic.yaml with 2 MPa noise), predicts the held-out 60 C log with
// `smactl model eval`, and checks the error paths (exit 1 naming file:line, 2 usage error).
#include "cli_helpers.hpp"

#include <smactl/models/material.hpp>
#include <smactl/trajectories/csv.hpp>

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <string>

#ifndef SMACTL_SOURCE_DIR
#error "SMACTL_SOURCE_DIR (the repository root) must be defined by the build"
#endif

namespace {

using smactl::cli_test::quote;
using smactl::cli_test::read_text;
using smactl::cli_test::Result;
using smactl::cli_test::write_text;
namespace fs = std::filesystem;
namespace tr = smactl::trajectories;

std::string example_log(int temperature_C) {
  return quote(std::string(SMACTL_SOURCE_DIR) + "/examples/logs/tensile-" +
               std::to_string(temperature_C) + "C.csv");
}

class CliIdentify : public smactl::cli_test::CliTest {};

TEST_F(CliIdentify, FitsTheShippedLogsAndPredictsTheHeldOutOne) {
  const fs::path mat = path("fitted.yaml");
  const Result r = smactl("identify tensile " + example_log(22) + " " + example_log(45) + " " +
                          example_log(75) + " -o " + quote(mat.string()) + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["rank"], 16);
  EXPECT_TRUE(j["unidentifiable"].empty());
  ASSERT_EQ(j["logs"].size(), 3u);
  for (const auto& l : j["logs"]) EXPECT_LT(l["rms_MPa"].get<double>(), 2.5) << l.dump();
  EXPECT_GT(j["residual_sigma_MPa"].get<double>(), 1.8);
  EXPECT_LT(j["residual_sigma_MPa"].get<double>(), 2.2);
  for (const auto& [name, p] : j["parameters"].items()) {
    EXPECT_TRUE(p["sigma"].is_number()) << name;
  }
  // Recovered vertices at the log temperatures: within 3 % of the truth (the material the logs
  // were made from), or within 2 sigma where that is larger.
  const auto truth = smactl::models::load_material_file(std::string(SMACTL_SOURCE_DIR) +
                                                        "/examples/materials/niti-synthetic.yaml");
  ASSERT_EQ(j["vertices"].size(), 12u);
  std::printf("  %-5s %-3s %10s %10s %7s %9s | %9s %9s %7s %6s\n", "T_C", "v", "strain", "true",
              "err%", "sigma", "p_MPa", "true", "err%", "sigma");
  for (const auto& v : j["vertices"]) {
    const double th = v["temperature_C"];
    const auto tv = smactl::models::vertices(smactl::models::coefficients_at(truth.coeffs, th));
    const std::string name = v["vertex"];
    const auto& t = name == "af" ? tv.af : name == "ms" ? tv.ms : name == "mf" ? tv.mf : tv.as;
    const double e = v["strain"], es = v["strain_sigma"], p = v["stress_MPa"],
                 ps = v["stress_sigma_MPa"], te = t.strain, tp = t.stress_Pa / 1e6;
    std::printf("  %-5.1f %-3s %10.6f %10.6f %7.3f %9.2e | %9.3f %9.3f %7.3f %6.3f\n", th,
                name.c_str(), e, te, 100 * (e - te) / te, es, p, tp, 100 * (p - tp) / tp, ps);
    EXPECT_LE(std::abs(e - te), std::max(0.03 * std::abs(te), 2 * es)) << name << " " << th;
    EXPECT_LE(std::abs(p - tp), std::max(0.03 * std::abs(tp), 2 * ps)) << name << " " << th;
  }
  // Plots: csv + png + svg per log.
  EXPECT_EQ(j["plots"].size(), 9u) << j["plots"].dump();
  for (const auto& f : j["plots"]) EXPECT_TRUE(fs::exists(f.get<std::string>())) << f;
  // The material file: header comment, loads and validates.
  const std::string text = read_text(mat);
  EXPECT_EQ(text.rfind("# Made by: smactl identify tensile", 0), 0u) << text;
  const Result check = smactl("material check " + quote(mat.string()));
  EXPECT_EQ(check.exit_code, 0) << check.err;

  // Held out: the 60 C log, strain and temperature through `model eval`, against its stress.
  const tr::CsvTable held =
      tr::read_csv_file(std::string(SMACTL_SOURCE_DIR) + "/examples/logs/tensile-60C.csv");
  std::string in = "strain,temperature_C\n";
  for (const auto& row : held.rows) {
    in += tr::format_number(row[held.require("strain")]) + "," +
          tr::format_number(row[held.require("temperature_C")]) + "\n";
  }
  write_text(path("held.csv"), in);
  const Result ev = smactl("model eval --material " + quote(mat.string()) + " --input " +
                           qpath("held.csv") + " -o " + qpath("pred.csv"));
  ASSERT_EQ(ev.exit_code, 0) << ev.err;
  const std::string pred_text = read_text(path("pred.csv"));
  // The eval output has text columns (branch, status): take the stress column by hand.
  std::istringstream is(pred_text);
  std::string line;
  std::size_t col = 0, row = 0;
  bool header = false;
  double ss = 0;
  while (std::getline(is, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> cells;
    std::stringstream ls(line);
    std::string c;
    while (std::getline(ls, c, ',')) cells.push_back(c);
    if (!header) {
      for (std::size_t k = 0; k < cells.size(); ++k)
        if (cells[k] == "stress_MPa") col = k;
      header = true;
      continue;
    }
    const double d = std::stod(cells[col]) - held.rows[row][held.require("stress_MPa")];
    ss += d * d;
    ++row;
  }
  ASSERT_EQ(row, held.rows.size());
  const double rms = std::sqrt(ss / static_cast<double>(row));
  std::cout << "  held-out 60 C (2000 samples): RMS " << rms << " MPa\n";
  EXPECT_LT(rms, 3.0);
}

TEST_F(CliIdentify, TextReportNamesUnidentifiableSlopesOfOneTemperature) {
  const Result r = smactl("identify tensile " + example_log(45) + " -o " + qpath("one.yaml") +
                          " --starts 2 --no-plots");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_CONTAINS(r.out, "identifiability: rank 8 of 16");
  EXPECT_CONTAINS(r.out, "p_a_MPa_per_K[0]");
  EXPECT_CONTAINS(r.out, "every log is at 45 C");
  EXPECT_CONTAINS(r.out, "residual RMS per log (MPa):");
  EXPECT_CONTAINS(r.out, "undetermined");
}

TEST_F(CliIdentify, MissingGnuplotSkipsPlotsWithANote) {
  const Result r = smactl(
      "identify tensile " + example_log(45) + " -o " + qpath("m.yaml") + " --starts 1 --json",
      "SMACTL_GNUPLOT=/nonexistent/gnuplot");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_CONTAINS(j["plot_note"].get<std::string>(), "not found");
  EXPECT_EQ(j["plots"].size(), 1u);  // the CSV of measured and fitted stress only
}

TEST_F(CliIdentify, ValidatePredictsAHeldOutLogAndReportsItsRms) {
  const Result r =
      smactl("identify tensile " + example_log(22) + " " + example_log(75) + " -o " +
             qpath("m.yaml") + " --starts 1 --no-plots --json --validate " + example_log(45));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["validation"].size(), 1u);
  const auto& v = j["validation"][0];
  EXPECT_CONTAINS(v["log"].get<std::string>(), "tensile-45C.csv");
  EXPECT_GT(v["samples"].get<int>(), 10);
  const double rms = v["rms_MPa"].get<double>();
  std::printf("[ identify ] held-out 45 C log: RMS %.4f MPa (fit on 22 C and 75 C)\n", rms);
  EXPECT_GT(rms, 0.0);
  EXPECT_LT(rms, 50.0);  // the material predicts the middle temperature, not noise
  // and in the text report
  const Result t =
      smactl("identify tensile " + example_log(22) + " " + example_log(75) + " -o " +
             qpath("m2.yaml") + " --starts 1 --no-plots --validate " + example_log(45));
  ASSERT_EQ(t.exit_code, 0) << t.err;
  EXPECT_CONTAINS(t.out, "validation (held out, not in the fit): ");
  EXPECT_CONTAINS(t.out, "tensile-45C.csv");
}

TEST_F(CliIdentify, MalformedLogIsRefusedWithFileAndLine) {
  write_text(path("bad.csv"),
             "time_s,strain,stress_MPa,temperature_C\n0,0.01,100,45\n0.2,0.02,200,45\n"
             "0.1,0.03,250,45\n");
  const Result r = smactl("identify tensile " + qpath("bad.csv") + " -o " + qpath("m.yaml"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_CONTAINS(r.err, "bad.csv:4:");
  EXPECT_CONTAINS(r.err, "not sorted by time");
  EXPECT_FALSE(fs::exists(path("m.yaml")));
}

TEST_F(CliIdentify, RawLogNeedsTheWireGeometry) {
  write_text(path("raw.csv"),
             "time_s,elongation_mm,force_N,temperature_C\n0,0,0,45\n1,1,5,45\n2,2,9,45\n");
  const Result r = smactl("identify tensile " + qpath("raw.csv") + " -o " + qpath("m.yaml") +
                          " --area-mm2 0.0314");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_CONTAINS(r.err, "raw.csv");
  EXPECT_CONTAINS(r.err, "--l-ref-mm");
}

TEST_F(CliIdentify, BadOptionsAreUserOrUsageErrors) {
  const std::string base =
      "identify tensile " + example_log(45) + " -o " + qpath("m.yaml") + " --no-plots";
  const Result loss = smactl(base + " --loss tukey");
  EXPECT_EQ(loss.exit_code, 1);
  EXPECT_CONTAINS(loss.err, "--loss tukey");
  const Result form = smactl(base + " --form transformation");
  EXPECT_EQ(form.exit_code, 1);
  EXPECT_CONTAINS(form.err, "--form transformation");
  const Result none = smactl("identify");
  EXPECT_EQ(none.exit_code, 2);
  const Result missing = smactl("identify tensile -o " + qpath("m.yaml"));
  EXPECT_EQ(missing.exit_code, 2);
}

}  // namespace
