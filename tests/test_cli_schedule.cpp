// End-to-end tests of `smactl schedule --method inverse|ipopt` and `smactl simulate --schedule`.
#include "cli_helpers.hpp"

#include <smactl/trajectories/schedule.hpp>

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

namespace {

using smactl::cli_test::CliTest;
using smactl::cli_test::quote;
using smactl::cli_test::read_text;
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

// An open loop needs no reference: a schedule without its ref_ column runs, and the JSON has no
// tracking error for that output (before: "rms": null, the NaN references summed in).
TEST_F(CliSchedule, OpenLoopScheduleWithoutAReferenceHasNoTrackingError) {
  trajectory();
  ASSERT_EQ(smactl("schedule --rig mass --trajectory " + qpath("t.csv") + " -o " + qpath("s.csv")).exit_code, 0);
  std::string kept;
  std::vector<std::size_t> cols;
  std::istringstream in(read_text(path("s.csv")));
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("#", 0) == 0) {
      kept += line + "\n";
      continue;
    }
    std::vector<std::string> cells;
    std::istringstream ls(line);
    for (std::string c; std::getline(ls, c, ',');) cells.push_back(c);
    if (cols.empty()) {  // the header: keep time_s and the currents
      for (std::size_t i = 0; i < cells.size(); ++i) {
        if (cells[i].rfind("ref_", 0) != 0 && cells[i].rfind("pred_", 0) != 0) cols.push_back(i);
      }
    }
    for (std::size_t i = 0; i < cols.size(); ++i) kept += (i ? "," : "") + cells[cols[i]];
    kept += "\n";
  }
  ASSERT_EQ(kept.find("ref_"), std::string::npos);
  smactl::cli_test::write_text(path("noref.csv"), kept);
  const auto r = smactl("simulate --rig mass --schedule " + qpath("noref.csv") + " --controller ol -o " +
                        qpath("run.csv") + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto k = nlohmann::json::parse(r.out);
  EXPECT_FALSE(k.contains("tracking") && k["tracking"].contains("q_mm")) << r.out;
  // the pi controller needs the reference and says which column
  const auto pi = smactl("simulate --rig mass --schedule " + qpath("noref.csv") + " --controller pi -o " +
                         qpath("run2.csv"));
  EXPECT_NE(pi.exit_code, 0);
  EXPECT_CONTAINS(pi.err, "ref_q_mm");
}

TEST_F(CliSchedule, IpoptScheduleReportsItsSolve) {
  unsetenv("SMACTL_IPOPT_LINEAR_SOLVER");  // the default solver (the override is for comparisons)
  trajectory();
  const auto s = smactl("schedule --rig mass --method ipopt --trajectory " + qpath("t.csv") + " -o " +
                        qpath("s.csv") + " --json --progress");
  ASSERT_EQ(s.exit_code, 0) << s.err;
  const auto j = nlohmann::json::parse(s.out);
  ASSERT_TRUE(j.contains("ipopt"));
  // --progress: a line per outer iteration on stderr, with the RMS's unit; the JSON on stdout
  EXPECT_CONTAINS(s.err, "ipopt: outer iteration 1 of 12: predicted RMS ");
  EXPECT_CONTAINS(s.err, " mm, ");
  int lines = 0;
  for (std::size_t at = s.err.find("ipopt: outer iteration "); at != std::string::npos;
       at = s.err.find("ipopt: outer iteration ", at + 1)) {
    ++lines;
  }
  EXPECT_EQ(lines, j["ipopt"]["outer_iterations"].get<int>());
  EXPECT_TRUE(j["ipopt"]["feasible"].get<bool>());
  EXPECT_LE(j["ipopt"]["predicted_rms"].get<double>(), j["ipopt"]["inverse_model_rms"].get<double>());
  EXPECT_LE(j["ipopt"]["max_temperature_C"].get<double>(), 100.0);
  EXPECT_EQ(j["ipopt"]["one_step_outer_iterations"].get<int>(), 0);  // opt-in
  EXPECT_FALSE(j["ipopt"]["started_from_closed_loop"].get<bool>());   // opt-in
  EXPECT_EQ(j["ipopt"]["closed_loop_start_rms"].get<double>(), 0.0);
  EXPECT_EQ(j["ipopt"]["linear_solver"], "ldl");  // the wire rigs' (docs/design/kkt-ldl.md)
  // the NLP's own prediction: numbers where a solve's schedule is written, null where not
  const auto& nlp_rms = j["ipopt"]["nlp_model_rms"];
  const auto& nlp_max = j["ipopt"]["nlp_model_max_abs"];
  EXPECT_EQ(nlp_rms.is_null(), nlp_max.is_null());
  if (j["ipopt"]["kept_warm_start"].get<bool>()) {
    EXPECT_TRUE(nlp_rms.is_null());
  }
  if (!nlp_rms.is_null() && !nlp_max.is_null()) {
    EXPECT_GE(nlp_rms.get<double>(), 0.0);
    EXPECT_GE(nlp_max.get<double>(), nlp_rms.get<double>());
  }
  const tr::Schedule sched = tr::read_schedule_file(path("s.csv").string());
  EXPECT_EQ(sched.metadata.at("method"), "ipopt");
  // one word for what happened, consistent with the flags beside it
  const std::string outcome = j["ipopt"]["outcome"].get<std::string>();
  if (!j["ipopt"]["feasible"].get<bool>())
    EXPECT_EQ(outcome, "infeasible");
  else if (j["ipopt"]["converged"].get<bool>())
    EXPECT_TRUE(outcome == "converged" || outcome == "skipped") << outcome;
  else
    EXPECT_EQ(outcome, "unconverged");
}

TEST_F(CliSchedule, AReferenceTheRigCannotFollowIsNamedWithItsSpans) {
  // 1.5 mm around the rest state: the crests ask for more than the cold wire gives
  const auto t = smactl(
      "trajectory --rig mass --shape sinusoid --amplitude 1.5 --offset 8.09 --period 10 "
      "--duration 20 -o " +
      qpath("t.csv"));
  ASSERT_EQ(t.exit_code, 0) << t.err;
  EXPECT_CONTAINS(t.err, "warning: rig 'mass' cannot follow q_mm at ");
  EXPECT_CONTAINS(t.err, "beyond the rest state (cold, no current)");
  EXPECT_CONTAINS(read_text(path("t.csv")), "# unreachable_q_mm: ");
  const auto s =
      smactl("schedule --rig mass --trajectory " + qpath("t.csv") + " -o " + qpath("s.csv"));
  ASSERT_EQ(s.exit_code, 0) << s.err;
  EXPECT_CONTAINS(s.out, "reach of q_mm: [");
  EXPECT_CONTAINS(s.out, "UNREACHABLE ");
  EXPECT_CONTAINS(s.out, "beyond the rest state (cold, no current)");
  const tr::Schedule sched = tr::read_schedule_file(path("s.csv").string());
  EXPECT_CONTAINS(sched.metadata.at("unreachable_q_mm"),
                  "beyond the rest state (cold, no current)");
  const auto js = smactl("schedule --rig mass --trajectory " + qpath("t.csv") + " -o " +
                         qpath("s2.csv") + " --json");
  ASSERT_EQ(js.exit_code, 0) << js.err;
  const auto j = nlohmann::json::parse(js.out)["reachability"];
  EXPECT_TRUE(j["checked"].get<bool>());
  ASSERT_FALSE(j["unreachable"].empty()) << js.out;
  const auto& first = j["unreachable"][0];
  EXPECT_EQ(first["output"], "q_mm");
  EXPECT_EQ(first["kind"], "past_rest");
  EXPECT_NEAR(first["worst"].get<double>(), 1.5, 0.02);  // the crest past the rest state
  EXPECT_LT(first["from_s"].get<double>(), first["to_s"].get<double>());

  // the default offset lies inside the reach: nothing to warn about, and the schedule agrees
  const auto d = smactl("trajectory --rig mass -o " + qpath("d.csv"));
  ASSERT_EQ(d.exit_code, 0) << d.err;
  EXPECT_EQ(d.err, "");
  const auto sd =
      smactl("schedule --rig mass --trajectory " + qpath("d.csv") + " -o " + qpath("sd.csv"));
  ASSERT_EQ(sd.exit_code, 0) << sd.err;
  EXPECT_CONTAINS(sd.out, ": the reference stays within it");
  EXPECT_EQ(sd.out.find("UNREACHABLE"), std::string::npos) << sd.out;
}

TEST_F(CliSchedule, ThePreparationIsAsLongAsTheHelpSays) {
  // the help names the hold after the move; the schedule's preparation_s is their sum
  const auto h = smactl("schedule --help");
  EXPECT_CONTAINS(h.out, "a 2 s hold at the start value follows it");
  EXPECT_CONTAINS(h.out, "preparation_s is this + 2 s");
  trajectory();
  for (const char* move : {"10", "4"}) {
    const auto s = smactl("schedule --rig mass --trajectory " + qpath("t.csv") + " -o " +
                          qpath("s.csv") + " --preparation-s " + move);
    ASSERT_EQ(s.exit_code, 0) << s.err;
    const double expected = std::stod(move) + 2.0;
    const tr::Schedule sched = tr::read_schedule_file(path("s.csv").string());
    EXPECT_NEAR(std::stod(sched.metadata.at("preparation_s")), expected, 1e-9);
    EXPECT_CONTAINS(s.out, std::string(" s preparation: ") + move + " s move from rest, 2 s hold");
  }
}

TEST_F(CliSchedule, IpoptTakesTighterLimitsFromFlagsAndRefusesLooserOnes) {
  trajectory();
  // the current: 0.4 A binds (the schedule reaches 0.97 A without it)
  const auto s = smactl("schedule --rig mass --method ipopt --max-current-A 0.4 --trajectory " + qpath("t.csv") +
                        " -o " + qpath("s.csv") + " --json");
  ASSERT_EQ(s.exit_code, 0) << s.err;
  const auto j = nlohmann::json::parse(s.out);
  EXPECT_TRUE(j["ipopt"]["feasible"].get<bool>());
  EXPECT_EQ(j["ipopt"]["limits"]["max_current_A"].get<double>(), 0.4);
  EXPECT_EQ(j["ipopt"]["limits"]["max_temperature_C"].get<double>(), 100.0);  // the rig file's
  EXPECT_TRUE(j["ipopt"]["limits"]["max_sustained_current_A"].is_null());     // the mass rig has none
  EXPECT_TRUE(j["ipopt"]["limits"]["sustained_window_s"].is_null());
  EXPECT_GT(j["ipopt"]["active"]["current_max"].get<int>(), 0);
  EXPECT_LE(j["max_current_A"]["wire"].get<double>(), 0.4 + 1e-12);
  const tr::Schedule sched = tr::read_schedule_file(path("s.csv").string());
  EXPECT_EQ(sched.metadata.at("max_current_A"), "0.4");
  EXPECT_EQ(sched.metadata.at("max_temperature_C"), "100");
  for (double I : sched.current_A[0]) EXPECT_LE(std::abs(I), 0.4 + 1e-12);

  // the temperature and the heating rate: 50 C and 10 K/s both bind (57 C and 60 K/s without)
  const auto t = smactl("schedule --rig mass --method ipopt --max-temperature-C 50 --max-heating-rate-K-per-s 10 "
                        "--trajectory " + qpath("t.csv") + " -o " + qpath("s.csv") + " --json");
  ASSERT_EQ(t.exit_code, 0) << t.err;
  const auto k = nlohmann::json::parse(t.out);
  EXPECT_TRUE(k["ipopt"]["feasible"].get<bool>());
  EXPECT_EQ(k["ipopt"]["limits"]["max_temperature_C"].get<double>(), 50.0);
  EXPECT_EQ(k["ipopt"]["limits"]["max_heating_rate_K_per_s"].get<double>(), 10.0);
  EXPECT_GT(k["ipopt"]["active"]["temperature_max"].get<int>(), 0);
  EXPECT_GT(k["ipopt"]["active"]["heating_rate"].get<int>(), 0);
  EXPECT_LE(k["ipopt"]["max_temperature_C"].get<double>(), 50.0 + 1e-4);
  EXPECT_LE(k["ipopt"]["max_heating_rate_K_per_s"].get<double>(), 10.0 * (1 + 1e-4));
  EXPECT_EQ(tr::read_schedule_file(path("s.csv").string()).metadata.at("max_heating_rate_K_per_s"), "10");

  // looser than the rig file's (1 A, 100 C, 60 K/s; the beam's 0.7 A sustained): refused, naming
  // the flag, the value and the file's limit; and a temperature limit at or below ambient
  const std::string beam_traj = qpath("b.csv");
  ASSERT_EQ(smactl("trajectory --rig beam --shape sinusoid --amplitude 0.2 --period 10 --duration 2 -o " + beam_traj)
                .exit_code,
            0);
  const std::pair<std::string, std::string> refused[] = {
      {"--rig mass --max-current-A 2 --trajectory " + qpath("t.csv"), "--max-current-A 2 A is above the rig file's limit 1 A"},
      {"--rig mass --max-temperature-C 120 --trajectory " + qpath("t.csv"),
       "--max-temperature-C 120 C is above the rig file's limit 100 C"},
      {"--rig mass --max-heating-rate-K-per-s 90 --trajectory " + qpath("t.csv"),
       "--max-heating-rate-K-per-s 90 K/s is above the rig file's limit 60 K/s"},
      {"--rig beam --max-sustained-current-A 0.95 --trajectory " + beam_traj,
       "--max-sustained-current-A 0.95 A is above the rig file's limit 0.7 A"},
      {"--rig mass --max-temperature-C 20 --trajectory " + qpath("t.csv"),
       "--max-temperature-C 20 C must be above the rig's ambient 22 C"},
  };
  for (const auto& [args, message] : refused) {
    const auto r = smactl("schedule --method ipopt " + args + " -o " + qpath("s2.csv"));
    EXPECT_EQ(r.exit_code, 1) << args;
    EXPECT_CONTAINS(r.err, message);
  }
  // the thesis open loop does not take them: refused rather than ignored
  for (const char* flag : {"--max-current-A 0.5", "--max-temperature-C 80", "--max-heating-rate-K-per-s 30",
                           "--max-sustained-current-A 0.5", "--sustained-window-s 5"}) {
    const auto r = smactl(std::string("schedule --rig mass ") + flag + " --trajectory " + qpath("t.csv") + " -o " +
                          qpath("s2.csv"));
    EXPECT_EQ(r.exit_code, 1) << flag;
    EXPECT_CONTAINS(r.err, "limits of --method ipopt");
  }
  EXPECT_FALSE(std::filesystem::exists(path("s2.csv")));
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
  const auto os = smactl("schedule --rig mass --method ipopt --one-step-iterations -2 --trajectory " + qpath("t.csv") +
                         " -o " + qpath("s.csv"));
  EXPECT_EQ(os.exit_code, 2);
  EXPECT_CONTAINS(os.err, "--one-step-iterations: Value -2 not in range 0 to 1000");
  // the wire rigs' hysteresis options on a beam: refused, not silently ignored
  for (const std::string flag : {"--one-step-iterations 3", "--closed-loop-warm-start"}) {
    const auto wb = smactl("schedule --rig beam --method ipopt " + flag + " --trajectory " + qpath("b.csv") + " -o " +
                           qpath("s.csv"));
    EXPECT_EQ(wb.exit_code, 1) << flag;
    EXPECT_CONTAINS(wb.err, flag.substr(0, flag.find(' ')) + ": wire rigs only");
    // and Ipopt's options with the thesis open loop
    const auto wi = smactl("schedule --rig mass " + flag + " --trajectory " + qpath("t.csv") + " -o " + qpath("s.csv"));
    EXPECT_EQ(wi.exit_code, 1) << flag;
    EXPECT_CONTAINS(wi.err, "are options of --method ipopt");
  }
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
  // within the file's limits the thesis open loop is exact on the model: no NLP is solved
  EXPECT_EQ(j["ipopt"]["status"], "Not_Run_Warm_Start_Within_Sensor_Resolution");
  EXPECT_EQ(j["ipopt"]["linear_solver"], "none");
  EXPECT_TRUE(j["ipopt"]["nlp_model_rms"].is_null());  // no NLP solved
  EXPECT_TRUE(j["ipopt"]["nlp_model_max_abs"].is_null());
  const tr::Schedule sched = tr::read_schedule_file(path("s.csv").string());
  EXPECT_EQ(sched.metadata.at("max_sustained_current_A"), "0.7");
}

// One amplifier per wire (examples/rigs/differential-per-wire.yaml): the schedule has a current
// column per wire, both may be heated at one sample, and it runs through simulate and run; tune
// writes the pair's one PI under pi.wire1.
TEST_F(CliSchedule, PerWireDifferentialSchedulesRunsAndTunes) {
  const std::string rig = quote(std::string(SMACTL_SOURCE_DIR) + "/examples/rigs/differential-per-wire.yaml");
  const auto t = smactl("trajectory --rig differential --shape sawtooth --amplitude 1.5 --period 5 --duration 10 -o " +
                        qpath("t.csv"));
  ASSERT_EQ(t.exit_code, 0) << t.err;
  const auto s = smactl("schedule --rig " + rig + " --method ipopt --preparation-s 0 --trajectory " + qpath("t.csv") +
                        " -o " + qpath("s.csv") + " --json");
  ASSERT_EQ(s.exit_code, 0) << s.err;
  const auto j = nlohmann::json::parse(s.out);
  EXPECT_TRUE(j["ipopt"]["feasible"].get<bool>());
  const tr::Schedule sched = tr::read_schedule_file(path("s.csv").string());
  ASSERT_EQ(sched.channels, (std::vector<std::string>{"wire1", "wire2"}));
  for (const auto& ch : sched.current_A) {
    for (double I : ch) {
      EXPECT_GE(I, 0.0);
      EXPECT_LE(I, 1.0);
    }
  }
  const auto sim = smactl("simulate --rig " + rig + " --schedule " + qpath("s.csv") + " -o " + qpath("sim.csv"));
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  const auto run = smactl("run --rig " + rig + " --schedule " + qpath("s.csv") + " -o " + qpath("run.csv") + " --json");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_TRUE(nlohmann::json::parse(run.out)["completed"].get<bool>());
  EXPECT_CONTAINS(read_text(path("run.csv")), "current_wire1_A,current_wire2_A");
  const auto tune = smactl("tune --rig " + rig);
  ASSERT_EQ(tune.exit_code, 0) << tune.err;
  EXPECT_CONTAINS(tune.out, "  wire1: {kp_A2_per_m: 1799, ti_s: 4}");
  const auto tune_sim = smactl("tune --rig " + rig + " --method simulate --evaluations 2");
  EXPECT_NE(tune_sim.exit_code, 0);
  EXPECT_CONTAINS(tune_sim.err, "has one amplifier per wire");
}

}  // namespace
