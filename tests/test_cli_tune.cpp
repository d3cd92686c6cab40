// End-to-end tests of `smactl tune --method gain-margin --rig R [--moduli ...] [--gain-margin G]
// [--bode out.csv] [--thesis-tau-in-inertia] [--json]` (bin/cmd_tune.cpp): runs the built binary
// (SMACTL_BIN) and checks the summary, the pi: block, the Bode CSV and the error paths (exit 1
// user error naming the flag and value, 2 usage error).
#include "cli_helpers.hpp"

#include <smactl/trajectories/csv.hpp>

#include <nlohmann/json.hpp>

#include <cmath>
#include <string>

#ifndef SMACTL_SOURCE_DIR
#error "SMACTL_SOURCE_DIR (the repository root) must be defined by the build"
#endif

namespace {

using smactl::cli_test::CliTest;
using smactl::cli_test::quote;
using smactl::cli_test::Result;
namespace tr = smactl::trajectories;

constexpr const char* kTable32 = "--moduli 16.4,2.9,1.5,6.5";

/// A fresh directory per test (cli_helpers.hpp), and the JSON of a run.
class CliTune : public CliTest {
 protected:
  nlohmann::json json_of(const Result& r) {
    EXPECT_EQ(r.exit_code, 0) << r.err;
    try {
      return nlohmann::json::parse(r.out);
    } catch (const std::exception& e) {
      ADD_FAILURE() << "not JSON: " << e.what() << "\n" << r.out;
      return {};
    }
  }
};

TEST_F(CliTune, MassWithTable3_2GivesTheThesisGain) {
  // §3.2.1: K_p = 72 A^2/m (transformation), tau_i = tau = 4 s; tolerance 10 % (the model
  // gives 68.7, test_linear_models.cpp explains the -5 %).
  const nlohmann::json j =
      json_of(smactl(std::string("tune --method gain-margin --rig mass ") + kTable32 + " --json"));
  ASSERT_TRUE(j.contains("channels")) << j.dump();
  EXPECT_EQ(j["rig"], "mass");
  EXPECT_EQ(j["method"], "gain-margin");
  EXPECT_EQ(j["target_gain_margin"], 2.5);
  EXPECT_EQ(j["moduli"]["pi_e_elastic_GPa"], 16.4);
  ASSERT_EQ(j["channels"].size(), 1u);
  const auto& c = j["channels"][0];
  EXPECT_EQ(c["name"], "wire");
  EXPECT_EQ(c["equation"], "3.7");
  EXPECT_NEAR(c["kp"].get<double>(), 72.0, 7.2);
  EXPECT_NEAR(c["elastic"]["kp_A2_per_m"].get<double>(), 1800.0, 180.0);
  EXPECT_NEAR(c["transformation"]["resonance_rad_per_s"].get<double>(), 25.0, 2.5);
  EXPECT_NEAR(c["transformation"]["bandwidth_at_chosen_kp_rad_per_s"].get<double>(), 1.8, 0.18);
  EXPECT_NEAR(c["elastic"]["bandwidth_at_chosen_kp_rad_per_s"].get<double>(), 0.07, 0.007);
  EXPECT_NEAR(c["transformation"]["gain_margin_at_chosen_kp"].get<double>(), 2.5, 1e-6);
  EXPECT_EQ(j["pi"]["wire"]["kp_A2_per_m"], c["kp"]);
  EXPECT_EQ(j["pi"]["wire"]["ti_s"], 4.0);
}

TEST_F(CliTune, TextOutputEndsWithAPiBlockInTheRigFormat) {
  const Result r = smactl(std::string("tune --method gain-margin --rig mass ") + kTable32);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_CONTAINS(r.out, "channel 'wire'");
  EXPECT_CONTAINS(r.out, "elastic");
  EXPECT_CONTAINS(r.out, "transformation");
  EXPECT_CONTAINS(r.out, "pi:\n  wire: {kp_A2_per_m: 68.");
  EXPECT_CONTAINS(r.out, ", ti_s: 4}");
  // --method defaults to gain-margin
  const Result d = smactl(std::string("tune --rig mass ") + kTable32);
  EXPECT_EQ(d.exit_code, 0) << d.err;
  EXPECT_EQ(d.out, r.out);
}

TEST_F(CliTune, EveryTunableRigHasItsChannels) {
  const struct {
    const char* rig;
    std::vector<std::string> channels;
    const char* key;
  } cases[] = {{"bias-spring", {"wire"}, "kp_A2_per_m"},
               {"differential", {"pair"}, "kp_A2_per_m"},
               {"finger", {"joint1", "joint2"}, "kp_A2_per_rad"}};
  for (const auto& c : cases) {
    const nlohmann::json j =
        json_of(smactl(std::string("tune --rig ") + c.rig + " " + kTable32 + " --json"));
    ASSERT_EQ(j["channels"].size(), c.channels.size()) << c.rig;
    for (std::size_t i = 0; i < c.channels.size(); ++i) {
      EXPECT_EQ(j["channels"][i]["name"], c.channels[i]);
      EXPECT_GT(j["pi"][c.channels[i]][c.key].get<double>(), 0.0) << c.rig;
    }
  }
  // §3.4.2: 3400 A^2/m for the differential, 10 %
  const nlohmann::json d =
      json_of(smactl(std::string("tune --rig differential ") + kTable32 + " --json"));
  EXPECT_NEAR(d["pi"]["pair"]["kp_A2_per_m"].get<double>(), 3400.0, 340.0);
  // the finger's reading of 4.11: the printed M_ii tau divides K_p by tau (= 4)
  const nlohmann::json f =
      json_of(smactl(std::string("tune --rig finger ") + kTable32 + " --json"));
  const nlohmann::json ft = json_of(
      smactl(std::string("tune --rig finger --thesis-tau-in-inertia ") + kTable32 + " --json"));
  EXPECT_EQ(f["thesis_tau_in_inertia"], false);
  EXPECT_EQ(ft["thesis_tau_in_inertia"], true);
  EXPECT_NEAR(ft["pi"]["joint1"]["kp_A2_per_rad"].get<double>(),
              f["pi"]["joint1"]["kp_A2_per_rad"].get<double>() / 4.0, 1e-9);
  const Result text = smactl(std::string("tune --rig finger ") + kTable32);
  EXPECT_CONTAINS(text.out, "pi:\n  joint1: {kp_A2_per_rad: ");
  EXPECT_CONTAINS(text.out, "\n  joint2: {kp_A2_per_rad: ");
}

TEST_F(CliTune, DefaultModuliComeFromTheRigsMaterial) {
  const nlohmann::json j = json_of(smactl("tune --rig mass --json"));
  EXPECT_CONTAINS(j["moduli"]["source"].get<std::string>(), "material");
  EXPECT_GT(j["pi"]["wire"]["kp_A2_per_m"].get<double>(), 0.0);
  // a different target margin scales the gain inversely (L is proportional to K_p)
  const nlohmann::json h = json_of(smactl("tune --rig mass --gain-margin 5 --json"));
  EXPECT_NEAR(h["pi"]["wire"]["kp_A2_per_m"].get<double>(),
              j["pi"]["wire"]["kp_A2_per_m"].get<double>() / 2.0,
              1e-9 * j["pi"]["wire"]["kp_A2_per_m"].get<double>());
}

TEST_F(CliTune, BodeCsvHasThePlantOpenAndClosedLoopsOfBothModels) {
  const std::string csv = path("bode.csv").string();
  const Result r = smactl(std::string("tune --rig mass ") + kTable32 + " --bode " + quote(csv));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const tr::CsvTable t = tr::read_csv_file(csv);
  for (const char* col : {"omega_rad_per_s", "wire_el_G_mag_dB", "wire_tr_L_phase_deg",
                          "wire_tr_Gcl_mag_dB", "wire_el_Gcl_phase_deg"}) {
    EXPECT_TRUE(t.find(col).has_value()) << col;
  }
  ASSERT_GT(t.rows.size(), 100u);
  const std::size_t w = t.require("omega_rad_per_s"), g = t.require("wire_tr_Gcl_mag_dB");
  for (std::size_t i = 1; i < t.rows.size(); ++i) EXPECT_GT(t.rows[i][w], t.rows[i - 1][w]);
  EXPECT_NEAR(t.rows.front()[g], 0.0, 0.01);  // |G_cl(0)| = 1 (PI)
  EXPECT_LT(t.rows.back()[g], -40.0);
  EXPECT_EQ(t.metadata.at("rig"), "mass");
  EXPECT_TRUE(t.metadata.count("wire_kp_A2_per_m"));
}

TEST_F(CliTune, UserErrorsExit1NamingTheFlagAndValue) {
  const struct {
    std::string args, needle;
  } cases[] = {
      {"tune --rig mass --moduli 16.4,2.9,1.5", "--moduli '16.4,2.9,1.5': 3 value(s)"},
      {"tune --rig mass --moduli 16.4,-2.9,1.5,6.5", "value 2 (pi_e,tr (GPa)) is -2.9"},
      {"tune --rig mass --moduli 16.4,2.9,0,6.5", "value 3 (pi_theta,el (MPa/K)) is 0"},
      {"tune --rig mass --moduli 16.4,2.9,x,6.5", "value 3 (pi_theta,el (MPa/K)) 'x' is not a"},
      {"tune --rig mass --moduli 16.4,2.9,1.5e,6.5", "'1.5e' is not a number"},
      {"tune --rig mass --gain-margin 0", "--gain-margin 0"},
      {"tune --rig mass --gain-margin -2", "--gain-margin -2"},
      {"tune --rig beam", "§5.6"},
      {"tune --rig frame", "not first order"},
      {"tune --rig mass --thesis-tau-in-inertia", "--thesis-tau-in-inertia applies to the finger"},
      {"tune --rig no-such-rig.yaml", "no-such-rig"},
  };
  for (const auto& c : cases) {
    const Result r = smactl(c.args);
    EXPECT_EQ(r.exit_code, 1) << c.args << "\n" << r.err;
    EXPECT_CONTAINS(r.err, c.needle);
    EXPECT_TRUE(r.out.empty()) << c.args << ": " << r.out;
  }
}

TEST_F(CliTune, UsageErrorsExit2) {
  for (const std::string args :
       {"tune", "tune --method bogus --rig mass", "tune --method bogus --rig mass",
        "tune --rig mass --bogus", "tune --rig mass --gain-margin abc"}) {
    const Result r = smactl(args);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.err;
    EXPECT_FALSE(r.err.empty()) << args;
  }
}

}  // namespace
