// End-to-end tests of `smactl schedule --method inverse|ipopt` and `smactl simulate --schedule`.
#include "cli_helpers.hpp"

#include <smactl/trajectories/schedule.hpp>

#include <nlohmann/json.hpp>

namespace {

using smactl::cli_test::CliTest;
namespace tr = smactl::trajectories;

class CliSchedule : public CliTest {
 protected:
  void trajectory(const std::string& extra = "") {
    const auto r = smactl("trajectory --rig mass --shape sinusoid --amplitude 1.5 --offset 6 --period 10 "
                          "--duration 10 -o " + qpath("t.csv") + " " + extra);
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
};

TEST_F(CliSchedule, InverseScheduleRunsThroughTheControllers) {
  trajectory();
  const auto s = smactl("schedule --rig mass --trajectory " + qpath("t.csv") + " -o " + qpath("s.csv") + " --json");
  ASSERT_EQ(s.exit_code, 0) << s.err;
  const auto j = nlohmann::json::parse(s.out);
  EXPECT_EQ(j["rig"], "mass");
  EXPECT_GT(j["preparation_s"].get<double>(), 0.0);  // the rig rests at 8.09 mm, the sine starts at 6
  const tr::Schedule sched = tr::read_schedule_file(path("s.csv").string());
  EXPECT_EQ(sched.channels.size(), 1u);
  EXPECT_EQ(sched.ref_columns[0], "q_mm");
  for (const char* c : {"ol", "pi", "ol+pi"}) {
    const auto r = smactl("simulate --rig mass --schedule " + qpath("s.csv") + " --controller " + c +
                          " -o " + qpath("run.csv") + " --json");
    ASSERT_EQ(r.exit_code, 0) << c << "\n" << r.err;
    const auto k = nlohmann::json::parse(r.out);
    EXPECT_GT(k["tracking"]["q_mm"]["rms"].get<double>(), 0.0) << c;
  }
}

TEST_F(CliSchedule, IpoptScheduleReportsItsSolve) {
  trajectory();
  const auto s = smactl("schedule --rig mass --method ipopt --trajectory " + qpath("t.csv") + " -o " +
                        qpath("s.csv") + " --json");
  ASSERT_EQ(s.exit_code, 0) << s.err;
  const auto j = nlohmann::json::parse(s.out);
  ASSERT_TRUE(j.contains("ipopt"));
  EXPECT_TRUE(j["ipopt"]["feasible"].get<bool>());
  EXPECT_LE(j["ipopt"]["predicted_rms"].get<double>(), j["ipopt"]["inverse_model_rms"].get<double>());
  EXPECT_LE(j["ipopt"]["max_temperature_C"].get<double>(), 100.0);
  const tr::Schedule sched = tr::read_schedule_file(path("s.csv").string());
  EXPECT_EQ(sched.metadata.at("method"), "ipopt");
}

TEST_F(CliSchedule, Errors) {
  trajectory("--rate-Hz 50");
  const auto r = smactl("schedule --rig mass --trajectory " + qpath("t.csv") + " -o " + qpath("s.csv"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_CONTAINS(r.err, "20 Hz");
  const auto b = smactl("schedule --rig mass --method bogus --trajectory " + qpath("t.csv") + " -o " + qpath("s.csv"));
  EXPECT_EQ(b.exit_code, 2);
  const auto beam = smactl("trajectory --rig beam --shape sinusoid --amplitude 0.2 --period 10 --duration 2 -o " +
                           qpath("b.csv"));
  ASSERT_EQ(beam.exit_code, 0) << beam.err;
  const auto ib = smactl("schedule --rig beam --method ipopt --max-sustained-current-A -0.7 --trajectory " +
                         qpath("b.csv") + " -o " + qpath("s.csv"));
  EXPECT_EQ(ib.exit_code, 2);  // CLI11: not a positive number
  EXPECT_CONTAINS(ib.err, "-0.7");
}

TEST_F(CliSchedule, IpoptBeamScheduleKeepsTheSustainedCurrent) {
  const auto t = smactl("trajectory --rig beam --shape sinusoid --amplitude 0.2 --period 10 --duration 10 -o " +
                        qpath("b.csv"));
  ASSERT_EQ(t.exit_code, 0) << t.err;
  const auto s = smactl("schedule --rig beam --method ipopt --max-sustained-current-A 0.7 --trajectory " +
                        qpath("b.csv") + " -o " + qpath("s.csv") + " --json");
  ASSERT_EQ(s.exit_code, 0) << s.err;
  const auto j = nlohmann::json::parse(s.out);
  EXPECT_TRUE(j["ipopt"]["feasible"].get<bool>());
  EXPECT_LE(j["ipopt"]["max_sustained_current_A"].get<double>(), 0.7 * (1 + 1e-6));
  EXPECT_LE(j["ipopt"]["max_temperature_C"].get<double>(), 90.0);  // examples/rigs/beam.yaml
  const tr::Schedule sched = tr::read_schedule_file(path("s.csv").string());
  EXPECT_EQ(sched.metadata.at("max_sustained_current_A"), "0.7");
}

}  // namespace
