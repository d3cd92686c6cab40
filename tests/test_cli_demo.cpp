// End-to-end tests of `smactl demo` and `smactl report` (the whole chain in one command).
#include "cli_helpers.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <regex>

using namespace smactl::cli_test;

namespace {

class CliDemo : public CliTest {};

/// Every number-looking cell of the report's result rows must be finite ("nan"/"inf" never).
void expect_finite_table(const std::string& md) {
  std::istringstream in(md);
  std::string line;
  int rows = 0;
  while (std::getline(in, line)) {
    if (line.rfind("| mass |", 0) != 0 && line.rfind("| bias-spring |", 0) != 0 &&
        line.rfind("| differential |", 0) != 0) {
      continue;
    }
    ++rows;
    EXPECT_EQ(line.find("nan"), std::string::npos) << line;
    EXPECT_EQ(line.find("inf"), std::string::npos) << line;
  }
  EXPECT_GT(rows, 0) << md;
}

}  // namespace

// The quick demo: identification, tuning, inverse and Ipopt schedules, runs, report.
TEST_F(CliDemo, QuickDemoWritesTheReportAndIpoptBeatsPiAloneOnSmoothTrajectories) {
  const Result r = smactl("demo --quick --json -o " + qpath("demo"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  nlohmann::json j;
  ASSERT_NO_THROW(j = nlohmann::json::parse(r.out)) << r.out;
  // progress: step, rig and elapsed time on stderr
  EXPECT_CONTAINS(r.err, "step 1/4 identify");
  EXPECT_CONTAINS(r.err, "step 3/4 mass sinusoid T=10 s: Ipopt schedule");
  EXPECT_CONTAINS(r.err, "step 4/4");
  ASSERT_TRUE(fs::exists(path("demo/report.md")));
  ASSERT_TRUE(fs::exists(path("demo/report.html")));
  ASSERT_TRUE(fs::exists(path("demo/identify/material.yaml")));
  const std::string md = read_text(path("demo/report.md"));
  expect_finite_table(md);
  EXPECT_CONTAINS(read_text(path("demo/report.html")), "<table>");

  // identification found the true thermal parameters (tau 4.0 s, c 250 K/A^2: the logs' truth)
  EXPECT_NEAR(j["identify"]["tau_s"].get<double>(), 4.0, 0.05);
  EXPECT_NEAR(j["identify"]["c_K_per_A2"].get<double>(), 250, 2.0);
  EXPECT_LT(j["identify"]["tensile_rms_MPa"].get<double>(), 3.0);  // logs' noise sigma 2 MPa

  // per smooth trajectory: Ipopt + PI has a smaller RMS than PI alone; every number finite
  std::map<std::string, std::map<std::string, double>> rms;
  for (const auto& run : j["runs"]) {
    for (const auto& [name, v] : run["outputs"].items()) {
      ASSERT_TRUE(std::isfinite(v["rms"].get<double>())) << run.dump();
      ASSERT_TRUE(std::isfinite(v["max_abs"].get<double>())) << run.dump();
    }
    ASSERT_TRUE(run["limits_ok"].is_boolean()) << run.dump();
    if (!run["smooth"].get<bool>()) continue;
    const std::string key = run["rig"].get<std::string>() + " " + run["shape"].get<std::string>();
    rms[key][run["controller"].get<std::string>()] = run["outputs"]["q_mm"]["rms"].get<double>();
  }
  ASSERT_EQ(rms.size(), 2u) << j.dump();  // quick: mass sinusoid and sawtooth
  for (const auto& [key, by] : rms) {
    ASSERT_EQ(by.size(), 3u) << key;
    EXPECT_LT(by.at("Ipopt + PI"), by.at("PI alone")) << key;
  }
  // the plots exist where gnuplot does (the CI machine has it: scripts/install-deps.sh)
  if (std::system("command -v gnuplot > /dev/null 2>&1") == 0) {
    EXPECT_TRUE(fs::exists(path("demo/plots/mass-sinusoid-10-compare.png")));
    EXPECT_TRUE(fs::exists(path("demo/plots/mass-sinusoid-10-ipopt-pi-hysteresis.svg")));
    EXPECT_TRUE(fs::exists(path("demo/plots/thermal-fit.png")));
    EXPECT_CONTAINS(md, "](plots/mass-sinusoid-10-compare.png)");
  }
}

TEST_F(CliDemo, ReportSummarisesARunLogAgainstTheRigLimits) {
  // a schedule and a PI run on the simulated mass rig, then the report of that log
  ASSERT_EQ(smactl("trajectory --rig mass --shape sinusoid --amplitude 1.5 --offset 6 --period 10 "
                   "--duration 20 -o " + qpath("t.csv")).exit_code, 0);
  ASSERT_EQ(smactl("schedule --rig mass --trajectory " + qpath("t.csv") + " -o " + qpath("s.csv"))
                .exit_code, 0);
  const Result sim = smactl("simulate --rig mass --schedule " + qpath("s.csv") +
                            " --controller ol+pi -o " + qpath("run.csv"));
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  const Result r = smactl("report " + qpath("run.csv") + " --rig mass --skip-s 10 --json -o " +
                          qpath("rep"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["runs"].size(), 1u);
  const auto& run = j["runs"][0];
  EXPECT_EQ(run["compared_with"], "true");
  EXPECT_EQ(run["skip_s"], 10.0);
  const double rms = run["outputs"]["q_mm"]["rms"].get<double>();
  const double mx = run["outputs"]["q_mm"]["max_abs"].get<double>();
  EXPECT_GT(rms, 0.0);
  EXPECT_LE(rms, mx);
  EXPECT_LE(run["max_current_A"].get<double>(), 1.0 + 2.5e-4);  // mass rig I_max 1 A
  EXPECT_TRUE(run["limits_ok"].is_boolean());
  EXPECT_TRUE(fs::exists(path("rep/report.md")));
  EXPECT_CONTAINS(read_text(path("rep/report.md")), "| run |");
}

TEST_F(CliDemo, ReportRecomputesTheRmsFromTheLog) {
  // a hand-made log: reference 0, truth 0.1 then 0.3 -> RMS sqrt((0.01 + 0.09) / 2), max 0.3
  write_text(path("log.csv"),
             "# preparation_s: 1\ntime_s,ref_q_mm,meas_q_mm,true_q_mm,current_wire_A,temperature_wire_C\n"
             "0,0,9,9,0.5,30\n1,0,0.1,0.1,0.5,40\n2,0,0.3,0.3,0.6,45\n");
  const Result r = smactl("report " + qpath("log.csv") + " --no-plots --json -o " + qpath("rep"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  const auto& run = j["runs"][0];
  EXPECT_EQ(run["skip_s"], 1.0);  // from the log's preparation_s
  EXPECT_NEAR(run["outputs"]["q_mm"]["rms"].get<double>(), std::sqrt(0.05), 1e-12);
  EXPECT_NEAR(run["outputs"]["q_mm"]["max_abs"].get<double>(), 0.3, 1e-12);
  EXPECT_NEAR(run["max_current_A"].get<double>(), 0.6, 1e-12);
  EXPECT_NEAR(run["max_temperature_C"].get<double>(), 45, 1e-12);
  EXPECT_NEAR(run["max_heating_rate_K_per_s"].get<double>(), 10, 1e-12);  // 30 -> 40 C in 1 s
  EXPECT_TRUE(run["limits_ok"].is_null());  // no --rig
}

TEST_F(CliDemo, ReportRefusesWhatIsNotARunLog) {
  write_text(path("t.csv"), "time_s,q_mm\n0,1\n1,2\n");
  Result r = smactl("report " + qpath("t.csv") + " -o " + qpath("rep"));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_CONTAINS(r.err, "t.csv");
  EXPECT_CONTAINS(r.err, "no ref_<output> column");
  r = smactl("report " + qpath("missing.csv") + " -o " + qpath("rep"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_CONTAINS(r.err, "missing.csv: no such file");
  write_text(path("bad.csv"), "time_s,ref_q_mm,meas_q_mm\n0,1,x\n");
  r = smactl("report " + qpath("bad.csv") + " -o " + qpath("rep"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_CONTAINS(r.err, "bad.csv:2");
}

TEST_F(CliDemo, DemoNeedsItsSampleLogs) {
  const Result r = smactl("demo --quick --examples " + qpath("nowhere") + " -o " + qpath("d"));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_CONTAINS(r.err, "nowhere/logs/rig-wire: sample log directory not found");
}
