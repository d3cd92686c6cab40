// End-to-end tests of `smactl tune --method simulate` (bin/cmd_tune.cpp, optimizer/pi_tuning.hpp):
// runs the built binary (SMACTL_BIN) on the mass rig's default test set with a small evaluation
// budget, and the error paths (exit 1 naming the flag).
#include "cli_helpers.hpp"

#include <nlohmann/json.hpp>

#include <string>

namespace {

using smactl::cli_test::Result;

class CliTuneSimulate : public smactl::cli_test::CliTest {};

TEST_F(CliTuneSimulate, MassJsonIsNeverWorseThanTheStart) {
  const Result r = smactl("tune --method simulate --rig mass --evaluations 10 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  nlohmann::json j;
  ASSERT_NO_THROW(j = nlohmann::json::parse(r.out)) << r.out;
  EXPECT_EQ(j["rig"], "mass");
  EXPECT_EQ(j["method"], "simulate");
  EXPECT_EQ(j["controller"], "ol+pi");
  EXPECT_EQ(j["min_gain_margin"], 2.5);
  EXPECT_LE(j["evaluations"].get<int>(), 10);
  ASSERT_TRUE(j["pi"].contains("wire")) << j.dump();
  EXPECT_GT(j["pi"]["wire"]["kp_A2_per_m"].get<double>(), 0.0);
  EXPECT_GT(j["pi"]["wire"]["ti_s"].get<double>(), 0.0);
  ASSERT_TRUE(j["start_gains"].contains("wire"));
  EXPECT_LE(j["rms_after"].get<double>(), j["rms_before"].get<double>());
  EXPECT_GT(j["rms_before"].get<double>(), 0.0);
  ASSERT_EQ(j["schedules"].size(), 2u);
  EXPECT_EQ(j["schedules"][0]["trajectory"], "sinusoid");
  EXPECT_EQ(j["schedules"][1]["trajectory"], "sawtooth");
  EXPECT_GE(j["margins"]["wire"]["transformation"]["gain_margin"].get<double>(), 2.5 - 1e-6);
  EXPECT_GE(j["margins"]["wire"]["transformation"]["phase_margin_deg"].get<double>(), 45 - 1e-6);
  // one progress line per evaluation on stderr
  EXPECT_CONTAINS(r.err, "evaluation 1:");
}

TEST_F(CliTuneSimulate, ZeroEvaluationsIsAUserError) {
  const Result r = smactl("tune --method simulate --rig mass --evaluations 0");
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  EXPECT_CONTAINS(r.err, "--evaluations 0");
}

TEST_F(CliTuneSimulate, BadValuesNameTheFlag) {
  Result r = smactl("tune --method simulate --rig mass --gain-margin -1");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_CONTAINS(r.err, "--gain-margin");
  r = smactl("tune --method simulate --rig mass --phase-margin-deg 200");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_CONTAINS(r.err, "--phase-margin-deg");
  r = smactl("tune --method simulate --rig mass --controller ol");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_CONTAINS(r.err, "--controller");
  r = smactl("tune --method gain-margin --rig mass --evaluations 5");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_CONTAINS(r.err, "--evaluations does not apply to --method gain-margin");
}

}  // namespace
