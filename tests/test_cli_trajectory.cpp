// End-to-end tests of `smactl trajectory` (bin/cmd_trajectory.cpp): runs the built binary
// (SMACTL_BIN) and checks the trajectory files it writes (read back with the library), the
// rig-dependent defaults (the mass rig's rest position q0, the finger's circle 4.12, the frame
// sets of Table 5.10), the JSON summary and the exit codes (1 bad value, 2 usage).
#include "cli_helpers.hpp"

#include <smactl/models/finger.hpp>
#include <smactl/models/plant.hpp>
#include <smactl/models/reachability.hpp>
#include <smactl/models/rig.hpp>
#include <smactl/trajectories/csv.hpp>
#include <smactl/trajectories/trajectory.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <string>
#include <vector>

namespace {

using smactl::cli_test::CliTest;
using smactl::cli_test::Result;
namespace fs = std::filesystem;
namespace tr = smactl::trajectories;
namespace md = smactl::models;

/// A fresh directory per test (cli_helpers.hpp), and `smactl trajectory ... --json`.
class CliTrajectory : public CliTest {
 protected:
  /// `smactl trajectory <args> -o T.csv --json`, checked to succeed; returns the JSON.
  nlohmann::json run_json(const std::string& args) {
    const Result r = smactl("trajectory " + args + " -o " + qpath("T.csv") + " --json");
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(r.err, "");
    try {
      return nlohmann::json::parse(r.out);
    } catch (const std::exception& e) {
      ADD_FAILURE() << "not JSON: " << r.out;
      return {};
    }
  }
};

TEST_F(CliTrajectory, SinusoidForTheMassRigIsCentredInItsReach) {
  // Default offset = the middle of the mass rig's reach (models/reachability.hpp): between its rest
  // state, where the 1.63 kg mass stretches the martensitic wire to ~4.5 % of 178.5 mm (§3.2.2)
  // = 8.09 mm, and the wire held at 100 C. A wave around the rest state would ask for more than
  // the cold wire gives. Amplitude 1.5 mm and period 10 s by default (§3.2.2 experiments), 2
  // periods at 20 Hz.
  const md::Rig rig = md::resolve_rig("mass");
  const md::RigReach reach = md::rig_reach(rig);
  ASSERT_TRUE(reach.computed);
  const md::OutputReach& q_reach = reach.outputs.at(0);
  const nlohmann::json j = run_json("--shape sinusoid --rig mass");
  EXPECT_EQ(j["shape"], "sinusoid");
  EXPECT_EQ(j["rig"], "mass");
  EXPECT_EQ(j["columns"], nlohmann::json::array({"q_mm"}));
  EXPECT_EQ(j["rows"], 401);
  EXPECT_EQ(j["duration_s"].get<double>(), 20.0);
  EXPECT_EQ(j["rate_Hz"].get<double>(), 20.0);
  EXPECT_TRUE(j["unreachable"].empty()) << j.dump();
  const tr::Trajectory t = tr::read_trajectory_file(path("T.csv").string());
  const auto& q = t.column("q_mm");
  std::printf("[ cli trajectory ] mass rig rest %.6f mm, reach [%.6f, %.6f] mm, start %.6f mm\n",
              q_reach.rest, q_reach.lo, q_reach.hi, q.front());
  EXPECT_NEAR(q_reach.rest, 8.09, 0.01);
  EXPECT_NEAR(q.front(), 0.5 * (q_reach.lo + q_reach.hi), 1e-9);
  EXPECT_GT(j["min"]["q_mm"].get<double>(), q_reach.lo);
  EXPECT_LT(j["max"]["q_mm"].get<double>(), q_reach.hi);
  EXPECT_NEAR(j["start"]["q_mm"].get<double>(), q.front(), 1e-12);
  EXPECT_NEAR(j["max"]["q_mm"].get<double>() - j["min"]["q_mm"].get<double>(), 3.0, 1e-9);
  EXPECT_GT(q[1], q[0]);                      // going up first
  EXPECT_NEAR(q[50], q.front() + 1.5, 1e-9);  // t = T/4
  EXPECT_EQ(t.metadata.at("rig"), "mass");
  EXPECT_EQ(t.metadata.at("shape"), "sinusoid");
  EXPECT_CONTAINS(t.metadata.at("offset_default"), "the middle of the rig's reachable range");
  EXPECT_CONTAINS(t.metadata.at("unreachable_q_mm"), "none");
  // the one-line summary
  const Result r =
      smactl("trajectory --rig mass --amplitude 2 --period 20 --duration 40 -o " + qpath("S.csv"));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_CONTAINS(r.out, "trajectory: sinusoid for rig 'mass', 801 rows over 40 s at 20 Hz");
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1);
}

TEST_F(CliTrajectory, CircleForTheFinger) {
  // The finger rig defaults to the circle of 4.12 (T = 20 s, two periods at the rig's 20 Hz);
  // forward kinematics (4.2) of the written joint angles gives the circle to 1e-9 m.
  const nlohmann::json j = run_json("--rig finger");
  EXPECT_EQ(j["shape"], "circle");
  EXPECT_EQ(j["columns"], nlohmann::json::array({"phi1_rad", "phi2_rad", "x_mm", "y_mm"}));
  EXPECT_EQ(j["rows"], 801);
  EXPECT_NEAR(j["min"]["x_mm"].get<double>(), 125.0, 1e-9);
  EXPECT_NEAR(j["max"]["y_mm"].get<double>(), 155.0, 1e-9);
  const tr::Trajectory t = tr::read_trajectory_file(path("T.csv").string());
  const md::FingerGeometry g = md::resolve_rig("finger").finger->geometry;
  double worst = 0;
  for (std::size_t k = 0; k < t.rows(); ++k) {
    const double a = 2 * std::numbers::pi * t.time_s[k] / 20.0;
    const auto r = md::finger_tip(g, t.column("phi1_rad")[k], t.column("phi2_rad")[k]);
    worst = std::max({worst, std::abs(r.x - (0.135 + 0.01 * std::cos(a))),
                      std::abs(r.y - (0.145 + 0.01 * std::sin(a)))});
  }
  EXPECT_LT(worst, 1e-9);
  // a joint wave for the finger: phi1 around its rest, phi2 held at its rest
  const nlohmann::json w = run_json("--rig finger --shape sawtooth --output-column phi1_rad");
  EXPECT_EQ(w["columns"], nlohmann::json::array({"phi1_rad", "phi2_rad"}));
  EXPECT_NEAR(w["min"]["phi2_rad"].get<double>(), w["max"]["phi2_rad"].get<double>(), 0);
  EXPECT_NEAR(w["max"]["phi1_rad"].get<double>() - w["min"]["phi1_rad"].get<double>(), 0.4, 1e-9);
  // the loaded finger (4.14-4.15)
  const nlohmann::json l = run_json("--rig finger --shape tip-load --duration 10");
  EXPECT_EQ(l["columns"], nlohmann::json::array({"phi1_rad", "phi2_rad", "x_mm", "y_mm",
                                                 "tip_force_x_N", "tip_force_y_N"}));
  EXPECT_NEAR(l["max"]["tip_force_y_N"].get<double>(), 0.1422111 + 0.016, 1e-6);
}

TEST_F(CliTrajectory, FrameSaddle) {
  // Table 5.10 saddle: beams 1, 3 follow Psi_d, beams 2, 4 its negative; §5.6 sawtooth of
  // amplitude 0.2 1/m (default), period 5 s.
  const nlohmann::json j =
      run_json("--shape frame-saddle --waveform sawtooth --period 5 --duration 10 --rig frame");
  EXPECT_EQ(j["shape"], "frame-saddle");
  EXPECT_EQ(j["columns"], nlohmann::json::array({"curvature1_per_m", "curvature2_per_m",
                                                 "curvature3_per_m", "curvature4_per_m"}));
  EXPECT_NEAR(j["max"]["curvature1_per_m"].get<double>(), 0.2, 1e-12);
  EXPECT_NEAR(j["min"]["curvature2_per_m"].get<double>(), -0.2, 1e-12);
  const tr::Trajectory t = tr::read_trajectory_file(path("T.csv").string());
  for (std::size_t k = 0; k < t.rows(); ++k) {
    EXPECT_EQ(t.values[1][k], -t.values[0][k]);
    EXPECT_EQ(t.values[2][k], t.values[0][k]);
    EXPECT_EQ(t.values[3][k], -t.values[0][k]);
  }
  EXPECT_NEAR(t.values[0][25], 0.2, 1e-12);  // sawtooth peak at T/4 = 1.25 s
}

TEST_F(CliTrajectory, BadValuesExitOneUsageErrorsExitTwo) {
  const std::string o = " -o " + qpath("T.csv");
  Result r = smactl("trajectory --shape sinusoid --period -5" + o);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_CONTAINS(r.err, "--period -5");
  r = smactl("trajectory --rig mass --rate-Hz 0" + o);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_CONTAINS(r.err, "--rate-Hz 0");
  r = smactl("trajectory --rig finger --shape circle --amplitude 15" + o);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_CONTAINS(r.err, "--amplitude 15");
  EXPECT_CONTAINS(r.err, "out of reach");
  EXPECT_CONTAINS(r.err, "at t = 0 s");
  r = smactl("trajectory --shape circle --rig mass" + o);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_CONTAINS(r.err, "--shape circle needs a finger rig");
  r = smactl("trajectory --shape circle --offset 3" + o);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_CONTAINS(r.err, "--offset does not apply to --shape circle");
  r = smactl("trajectory --rig mass --output-column phi1_rad" + o);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_CONTAINS(r.err, "--output-column phi1_rad is not an output of rig 'mass'");
  r = smactl("trajectory --shape sawtooth --rise-fraction 1.5" + o);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_CONTAINS(r.err, "--rise-fraction 1.5");
  r = smactl("trajectory --rig no-such-rig" + o);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_FALSE(fs::exists(path("T.csv")));
  // usage: unknown shape, non-number, missing -o
  r = smactl("trajectory --shape bogus" + o);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_CONTAINS(r.err, "bogus");
  r = smactl("trajectory --amplitude abc" + o);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  r = smactl("trajectory --shape sinusoid");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_CONTAINS(r.err, "--output");
}

}  // namespace

namespace {

TEST_F(CliTrajectory, MultiSineAndSequenceNeedNoHandWrittenCsv) {
  const nlohmann::json j = run_json(
      "--rig mass --shape sum --offset 5.5 --wave sinusoid:amplitude=1,period=12 --wave "
      "sinusoid:amplitude=0.5,period=5");
  EXPECT_EQ(j["rows"], 481);  // two periods of the longest term at 20 Hz
  const tr::Trajectory t = tr::read_trajectory_file(path("T.csv").string());
  const auto& q = t.column("q_mm");
  for (std::size_t k = 0; k < t.rows(); k += 37) {
    const double s = t.time_s[k];
    EXPECT_NEAR(q[k], 5.5 + std::sin(2 * M_PI * s / 12) + 0.5 * std::sin(2 * M_PI * s / 5), 1e-12)
        << s;
  }
  EXPECT_EQ(t.metadata.at("waves"), "2");
  const nlohmann::json p = run_json(
      "--rig mass --shape sequence --piece hold:value=6,duration=5 --piece "
      "sinusoid:offset=6,amplitude=1,period=10,duration=20");
  EXPECT_EQ(p["duration_s"].get<double>(), 25.0);
  EXPECT_NEAR(p["max"]["q_mm"].get<double>(), 7.0, 1e-9);
  // refused: a shape's own flags, a spec's wrong key
  Result r = smactl("trajectory --shape sum --amplitude 1 --wave sinusoid -o " + qpath("x.csv"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_CONTAINS(r.err, "--amplitude does not apply to --shape sum");
  r = smactl("trajectory --shape sequence --piece sinusoid:amplitude=1 -o " + qpath("x.csv"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_CONTAINS(r.err, "needs duration=");
  r = smactl("trajectory --shape sinusoid --wave sinusoid -o " + qpath("x.csv"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_CONTAINS(r.err, "--wave applies to --shape sum only");
}

}  // namespace
