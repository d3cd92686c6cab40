// End-to-end tests of `smactl tune --method simulate` (bin/cmd_tune.cpp, optimizer/pi_tuning.hpp):
// runs the built binary (SMACTL_BIN) on the mass rig's default test set with a small evaluation
// budget, and the error paths (exit 1 naming the flag).
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#ifndef SMACTL_BIN
#error "SMACTL_BIN (path of the smactl binary) must be defined by the build"
#endif

namespace {

namespace fs = std::filesystem;

// The helpers of test_cli.cpp live in its anonymous namespace; the few needed are repeated.
struct Result {
  int exit_code = -1;
  std::string out, err;
};

std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

#define EXPECT_CONTAINS(haystack, needle) \
  EXPECT_NE(std::string(haystack).find(needle), std::string::npos) << "text:\n" << (haystack)

class CliTuneSimulate : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("smactl_cli_tune_simulate_" + std::to_string(::getpid())) /
           info->name();
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    if (!HasFailure()) {
      fs::remove_all(dir_, ec);
      fs::remove(dir_.parent_path(), ec);  // only succeeds once empty
    } else {
      std::cerr << "kept " << dir_ << " for inspection\n";
    }
  }

  Result smactl(const std::string& args) {
    const fs::path out = dir_ / "stdout.txt", err = dir_ / "stderr.txt";
    const std::string cmd = quote(SMACTL_BIN) + " " + args + " > " + quote(out.string()) + " 2> " +
                            quote(err.string()) + " < /dev/null";
    const int status = std::system(cmd.c_str());
    Result r;
    r.exit_code = status != -1 && WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = read_text(out);
    r.err = read_text(err);
    return r;
  }

  fs::path dir_;
};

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
