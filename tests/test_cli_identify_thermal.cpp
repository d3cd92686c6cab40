// End-to-end tests of `smactl identify thermal` and `smactl identify beam-thermal`
// (bin/cmd_identify_thermal.cpp, docs/identification.md): the shipped synthetic transients in,
// the parameter file, the --json summary, per-log fit CSV and plots out; user errors exit 1
// naming the file and line or the flag, usage errors exit 2.
#include "cli_helpers.hpp"

#include <smactl/trajectories/csv.hpp>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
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

std::string example(const std::string& name) {
  return quote(std::string(SMACTL_SOURCE_DIR) + "/examples/logs/" + name);
}

std::string wire_logs() {
  return example("transient-0.3A.csv") + " " + example("transient-0.5A.csv") + " " +
         example("transient-0.7A.csv");
}

class CliIdentifyThermal : public smactl::cli_test::CliTest {
 protected:
  /// `env VAR=... smactl args`.
  nlohmann::json json_of(const Result& r) const {
    EXPECT_EQ(r.exit_code, 0) << r.err;
    try {
      return nlohmann::json::parse(r.out);
    } catch (const std::exception& e) {
      ADD_FAILURE() << "not JSON: " << e.what() << "\n" << r.out;
      return {};
    }
  }
  /// A shipped beam log thinned to every `stride`-th row, as a file here.
  std::string thinned_beam_log(const std::string& name, int stride) const {
    std::istringstream in(read_text(std::string(SMACTL_SOURCE_DIR) + "/examples/logs/" + name));
    std::string line, out;
    bool header = false;
    int k = 0;
    while (std::getline(in, line)) {
      if (line.empty() || line[0] == '#' || !header) {
        header = header || !(line.empty() || line[0] == '#');
        out += line + "\n";
      } else if (k++ % stride == 0) {
        out += line + "\n";
      }
    }
    write_text(path(name), out);
    return quote(path(name).string());
  }
};

bool have_gnuplot() {
  return std::system("command -v gnuplot > /dev/null 2>&1") == 0;
}

// tau and c within 2 %, theta_inf within 0.2 K from the three shipped transients.
TEST_F(CliIdentifyThermal, FitsShippedTransientsWritesYamlJsonAndPlots) {
  const Result r =
      smactl("identify thermal " + wire_logs() + " -o " + qpath("thermal.yaml") + " --json");
  const nlohmann::json j = json_of(r);
  ASSERT_TRUE(j.is_object());
  EXPECT_EQ(j["command"], "identify thermal");
  EXPECT_TRUE(j["converged"].get<bool>());
  EXPECT_NEAR(j["model"]["tau_s"].get<double>(), 5.2, 0.02 * 5.2);
  EXPECT_NEAR(j["model"]["c_K_per_A2"].get<double>(), 230, 0.02 * 230);
  EXPECT_NEAR(j["model"]["ambient_C"].get<double>(), 23.5, 0.2);
  EXPECT_GT(j["parameters"]["tau_s"]["sigma"].get<double>(), 0);
  EXPECT_TRUE(j["unidentifiable"].empty());
  ASSERT_EQ(j["logs"].size(), 3u);
  for (const auto& l : j["logs"]) {
    EXPECT_NEAR(l["rms_K"].get<double>(), 0.1, 0.01);
    EXPECT_TRUE(fs::exists(l["data"].get<std::string>()));
    if (have_gnuplot()) {
      ASSERT_EQ(l["plots"].size(), 2u);
      for (const auto& p : l["plots"]) EXPECT_GT(fs::file_size(p.get<std::string>()), 1000u);
    }
  }
  const std::string yaml = read_text(path("thermal.yaml"));
  EXPECT_CONTAINS(yaml, "format: smactl-thermal/1\n");
  EXPECT_CONTAINS(yaml, "\ntau_s: 5.2");
  EXPECT_CONTAINS(yaml, "sigma_c_K_per_A2: ");
  // The fit CSV is a valid smactl CSV with measured and fitted columns.
  const auto table =
      smactl::trajectories::read_csv_file(path("thermal-plots/thermal-transient-0.5A.csv"));
  EXPECT_TRUE(table.find("measured_temperature_C").has_value());
  EXPECT_TRUE(table.find("fitted_temperature_C").has_value());
  EXPECT_EQ(table.rows.size(), 1201u);
}

TEST_F(CliIdentifyThermal, TextReportAndPhysicsFitOfH) {
  // d 0.1 mm, NiTi-like rho c_p r_el: tau = rho c_p d / (4 H) = 5.2 s gives H.
  const Result r = smactl("identify thermal " + wire_logs() + " -o " + qpath("h.yaml") +
                          " --diameter-mm 0.1 --density 6450 --specific-heat 837"
                          " --resistivity 8.2e-7 --no-plots");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_CONTAINS(r.out, "H fitted with tau and c from the wire's physics");
  EXPECT_CONTAINS(r.out, "heat_transfer_W_per_m2K");
  EXPECT_CONTAINS(r.out, "wrote ");
  const std::string yaml = read_text(path("h.yaml"));
  EXPECT_CONTAINS(yaml, "heat_transfer_W_per_m2K: ");
  EXPECT_FALSE(fs::exists(path("h-plots")));  // --no-plots
}

TEST_F(CliIdentifyThermal, PartialPhysicsIsUserErrorNamingMissingFlags) {
  const Result r = smactl("identify thermal " + wire_logs() + " -o " + qpath("t.yaml") +
                          " --diameter-mm 0.1 --density 6450");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_CONTAINS(r.err, "missing: --specific-heat --resistivity");
}

TEST_F(CliIdentifyThermal, UnidentifiableCaseIsNamedInTheReport) {
  std::string log = "time_s,current_A,temperature_C\n";
  double theta = 22;
  for (int k = 0; k <= 200; ++k) {
    log += std::to_string(k * 0.1) + ",0.4," + std::to_string(theta) + "\n";
    theta = 22 + 36.8 + (theta - 22 - 36.8) * std::exp(-0.1 / 5.2);
  }
  write_text(path("heat-only.csv"), log);
  const Result r = smactl("identify thermal " + qpath("heat-only.csv") + " -o " + qpath("t.yaml") +
                          " --no-plots");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_CONTAINS(r.out, "NOT IDENTIFIABLE: c_K_per_A2, ambient_C: every log holds the same");
  EXPECT_CONTAINS(read_text(path("t.yaml")), "sigma_c_K_per_A2: .inf");
}

TEST_F(CliIdentifyThermal, MalformedLogIsUserErrorWithFileAndLine) {
  write_text(path("bad.csv"), "time_s,current_A,temperature_C\n0,0,20\n0.2,0,20\n0.1,0,20\n");
  const Result r = smactl("identify thermal " + qpath("bad.csv") + " -o " + qpath("t.yaml"));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_CONTAINS(r.err, "smactl: error: ");
  EXPECT_CONTAINS(r.err, "bad.csv:4: time 0.1 s goes backwards");
  EXPECT_FALSE(fs::exists(path("t.yaml")));
}

TEST_F(CliIdentifyThermal, MissingLogFileIsUserError) {
  const Result r = smactl("identify thermal " + qpath("nope.csv") + " -o " + qpath("t.yaml"));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_CONTAINS(r.err, "nope.csv: no such file");
}

TEST_F(CliIdentifyThermal, MissingOutputIsUsageError) {
  const Result r = smactl("identify thermal " + wire_logs());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_CONTAINS(r.err, "--output");
}

TEST_F(CliIdentifyThermal, MissingGnuplotSkipsPlotsWithANote) {
  const Result r =
      smactl("identify thermal " + example("transient-0.5A.csv") + " -o " + qpath("t.yaml"),
             "SMACTL_GNUPLOT=/nonexistent/gnuplot");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_CONTAINS(r.out, "note: gnuplot not found: plots skipped");
  EXPECT_TRUE(fs::exists(path("t-plots/t-transient-0.5A.csv")));
  EXPECT_FALSE(fs::exists(path("t-plots/t-transient-0.5A.png")));
}

// c_p, kappa, H within 5 %. The shipped beam logs thinned to 1 Hz and fitted with
// 0.5 s FEM steps keep this quick (the full-rate fit is in docs/identification.md).
TEST_F(CliIdentifyThermal, BeamThermalFitsShippedTransients) {
  const std::string logs = thinned_beam_log("beam-transient-0.3A.csv", 5) + " " +
                           thinned_beam_log("beam-transient-0.61A.csv", 5);
  const Result r = smactl("identify beam-thermal " + logs + " --rig beam --max-step 0.5 -o " +
                          qpath("beam-thermal.yaml") + " --json");
  const nlohmann::json j = json_of(r);
  ASSERT_TRUE(j.is_object());
  EXPECT_EQ(j["command"], "identify beam-thermal");
  EXPECT_EQ(j["rig"], "beam");
  EXPECT_DOUBLE_EQ(j["step_s"].get<double>(), 0.5);
  EXPECT_TRUE(j["converged"].get<bool>());
  EXPECT_NEAR(j["beam"]["matrix.specific_heat_J_per_kgK"].get<double>(), 2875, 0.05 * 2875);
  EXPECT_NEAR(j["beam"]["matrix.conductivity_W_per_mK"].get<double>(), 0.135, 0.05 * 0.135);
  EXPECT_NEAR(j["beam"]["heat_transfer_W_per_m2K"].get<double>(), 26.4, 0.05 * 26.4);
  ASSERT_EQ(j["logs"].size(), 2u);
  const std::string yaml = read_text(path("beam-thermal.yaml"));
  EXPECT_CONTAINS(yaml, "beam:\n  matrix: {specific_heat_J_per_kgK: ");
  EXPECT_CONTAINS(yaml, "  heat_transfer_W_per_m2K: ");
}

TEST_F(CliIdentifyThermal, BeamThermalNeedsABeamRig) {
  const Result r = smactl("identify beam-thermal " + example("beam-transient-0.3A.csv") +
                          " --rig mass -o " + qpath("b.yaml"));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_CONTAINS(r.err, "--rig mass: rig 'mass' is a mass rig");
}

TEST_F(CliIdentifyThermal, WireLogGivenToBeamThermalIsUserError) {
  const Result r = smactl("identify beam-thermal " + example("transient-0.3A.csv") +
                          " --rig beam -o " + qpath("b.yaml"));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_CONTAINS(r.err, "missing column 'current_top_A'");
  EXPECT_CONTAINS(r.err, "use `identify thermal`");
}

}  // namespace
