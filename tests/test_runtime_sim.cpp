// The runtime on the simulated rig (runtime/sim): fault injection on the `sim` DAQ (a read
// error, a write error, a stuck sensor, a sensor jump, a stalled tick, SIGTERM), each ending in
// its declared policy with zero current and an intact log; the rig file's daq: and safety:
// sections; the runtime configuration built from a rig. Simulated time, the mass rig of thesis
// Table 3.3 at 20 Hz, schedules of 3 s.
#include <smactl/models/rig.hpp>
#include <smactl/models/virtual_rig.hpp>
#include <smactl/runtime/closed_loop.hpp>
#include <smactl/runtime/fault_daq.hpp>
#include <smactl/runtime/log_sink.hpp>
#include <smactl/runtime/loop.hpp>
#include <smactl/runtime/rig_config.hpp>
#include <smactl/runtime/sim_daq.hpp>

#include <gtest/gtest.h>

#include <csignal>
#include <cmath>
#include <fstream>
#include <sstream>

namespace {

namespace rt = smactl::runtime;
namespace md = smactl::models;

std::string mass_rig_text() {
  std::ifstream in(std::string(SMACTL_SOURCE_DIR) + "/examples/rigs/mass.yaml");
  std::stringstream ss;
  ss << in.rdbuf();
  // without the example's own daq: section (the tests append theirs)
  std::string text = ss.str();
  const auto from = text.find("\ndaq:\n"), to = text.find("\nassumptions:");
  if (from != std::string::npos && to != std::string::npos && to > from) text.erase(from, to - from);
  return text;
}

/// Records what reaches the simulated rig.
class RecordingDaq final : public rt::Daq {
 public:
  explicit RecordingDaq(rt::Daq& inner) : inner_(inner) {}
  const char* name() const override { return inner_.name(); }
  const std::vector<std::string>& diagnostic_names() const override { return inner_.diagnostic_names(); }
  void diagnostics(std::span<double> out) const override { inner_.diagnostics(out); }
  std::vector<double> written;  ///< channel 0 per write (reserved: no allocation in the loop)
  int zero_calls = 0;
  double last = -1;

 protected:
  rt::DaqStatus do_open() override {
    written.reserve(10000);
    return inner_.open();
  }
  rt::DaqStatus do_configure(const rt::RuntimeConfig& c) override { return inner_.configure(c); }
  rt::DaqStatus do_start() override { return inner_.start(); }
  rt::DaqStatus do_read(std::span<double> y) override { return inner_.read(y); }
  rt::DaqStatus do_write(std::span<const double> c, std::span<double> w) override {
    written.push_back(c[0]);
    last = c[0];
    return inner_.write(c, w);
  }
  rt::DaqStatus do_zero() override {
    ++zero_calls;
    last = 0;
    return inner_.stop();
  }
  void do_close() override { inner_.close(); }

 private:
  rt::Daq& inner_;
};

rt::SimulatedClock* g_clock = nullptr;
void advance_clock(double s) { g_clock->advance_ns(static_cast<std::int64_t>(s * 1e9)); }

/// 3 s at 20 Hz: ref at the rest position 8.09 mm, current ramping 0 -> 0.6 A from 0.5 s.
smactl::trajectories::Schedule mass_schedule() {
  smactl::trajectories::Schedule s;
  s.source = "ramp.csv";
  s.metadata = {{"format", "smactl-schedule/1"}, {"rig", "mass"}, {"sample_rate_Hz", "20"}};
  s.ref_columns = {"q_mm"};
  s.channels = {"wire"};
  s.ref.assign(1, {});
  s.current_A.assign(1, {});
  for (int k = 0; k < 60; ++k) {
    const double t = k * 0.05;
    s.time_s.push_back(t);
    s.line_numbers.push_back(k + 5);
    s.ref[0].push_back(8.09);
    s.current_A[0].push_back(t < 0.5 ? 0.0 : 0.6 * (t - 0.5) / 2.5);
  }
  return s;
}

struct FaultRun {
  rt::RunSummary summary;
  rt::MemoryLogSink log;
  int zero_calls = 0;
  double last = -1;
  std::vector<double> written;
};

FaultRun run_with(const std::vector<rt::Fault>& faults, const std::string& safety_yaml,
                  const rt::RunOptions& opt = {}) {
  const md::Rig rig = md::parse_rig(mass_rig_text() + safety_yaml, "mass-test.yaml");
  md::VirtualRig vr(rig);
  const rt::RuntimeConfig cfg = rt::runtime_config(vr);
  rt::SimDaq sim(vr);
  RecordingDaq rec(sim);
  rt::SimulatedClock clock;
  g_clock = &clock;
  rt::FaultInjectingDaq daq(rec, faults, advance_clock);
  EXPECT_EQ(daq.open(), rt::DaqStatus::ok);
  FaultRun r;
  r.summary = rt::run(cfg, rt::schedule_data(mass_schedule(), cfg), daq, clock, r.log, opt);
  daq.close();
  r.zero_calls = rec.zero_calls;
  r.last = rec.last;
  r.written = rec.written;
  return r;
}

void expect_stopped_safely(const FaultRun& r, const std::string& kind, std::size_t rows) {
  EXPECT_FALSE(r.summary.completed);
  EXPECT_EQ(r.summary.outcome, "stopped: " + kind);
  EXPECT_EQ(r.zero_calls, 1) << "zero current written once, on the way out";
  EXPECT_EQ(r.last, 0.0);
  EXPECT_TRUE(r.log.ended) << "log flushed";
  ASSERT_EQ(r.log.rows.size(), rows + 1) << "the ticks up to the stop, then the zero current";
  for (std::size_t i = 0; i <= rows; ++i) {
    EXPECT_EQ(r.log.rows[i][0], 0.05 * static_cast<double>(i)) << "row " << i << " of an intact log";
  }
  EXPECT_EQ(r.log.rows.back()[std::find(r.log.columns.begin(), r.log.columns.end(), "current_wire_A") -
                              r.log.columns.begin()],
            0.0);
  ASSERT_FALSE(r.log.events.empty());
  EXPECT_NE(r.log.events.back().find("kind=" + kind), std::string::npos) << r.log.events.back();
  EXPECT_NE(r.log.events.back().find("action=stop"), std::string::npos) << r.log.events.back();
}

TEST(RuntimeSim, NoFaultCompletes) {
  const FaultRun r = run_with({}, "");
  EXPECT_TRUE(r.summary.completed);
  EXPECT_EQ(r.log.rows.size(), 61u);  // and the zero
  EXPECT_EQ(r.zero_calls, 1);
  EXPECT_EQ(r.summary.events, 0u);
}

TEST(RuntimeSim, ReadErrorStops) {
  const FaultRun r = run_with({rt::parse_fault("read-error@10")}, "");
  expect_stopped_safely(r, "daq_read_error", 10);
  EXPECT_NE(r.log.events.back().find("time_s=0.5 tick=10 kind=daq_read_error status=read error"), std::string::npos);
}

TEST(RuntimeSim, ReadErrorHoldRepeatsThePreviousCommand) {
  const FaultRun r = run_with({rt::parse_fault("read-error@30x3")}, "safety: {daq_error: hold}\n");
  EXPECT_TRUE(r.summary.completed);
  ASSERT_EQ(r.written.size(), 60u);
  // what the DA held at tick 29 (its quantised current), sent again
  const std::size_t ci = static_cast<std::size_t>(
      std::find(r.log.columns.begin(), r.log.columns.end(), "current_wire_A") - r.log.columns.begin());
  for (int k = 30; k < 33; ++k) EXPECT_EQ(r.written[k], r.log.rows[29][ci]) << "tick " << k;
  EXPECT_NE(r.written[33], r.written[29]);  // feedback and the ramp resume
  EXPECT_EQ(r.log.events.size(), 1u);
}

TEST(RuntimeSim, WriteErrorStops) {
  expect_stopped_safely(run_with({rt::parse_fault("write-error@12")}, ""), "daq_write_error", 12);
}

TEST(RuntimeSim, StuckSensorStops) {
  // 6 um noise (one LSB) so that a healthy sensor never repeats itself for 10 ticks
  // (probability 0.38 per tick, 6e-5 for ten)
  const std::string yaml = "safety: {sensor_stuck: {policy: stop, ticks: 10, min_change_A: 0.05}}\n";
  const md::Rig rig0 = md::parse_rig(mass_rig_text() + yaml, "x");
  EXPECT_EQ(rig0.safety.stuck_ticks, 10);
  std::string text = mass_rig_text();
  const std::string from = "noise_mm: 0.002";
  text.replace(text.find(from), from.size(), "noise_mm: 0.006");
  const md::Rig rig = md::parse_rig(text + yaml, "mass-noisy.yaml");
  md::VirtualRig vr(rig);
  const rt::RuntimeConfig cfg = rt::runtime_config(vr);
  rt::SimDaq sim(vr);
  RecordingDaq rec(sim);
  rt::SimulatedClock clock;
  rt::FaultInjectingDaq daq(rec, {rt::parse_fault("stuck@20")});
  ASSERT_EQ(daq.open(), rt::DaqStatus::ok);
  rt::MemoryLogSink log;
  const rt::RunSummary s = rt::run(cfg, rt::schedule_data(mass_schedule(), cfg), daq, clock, log);
  EXPECT_EQ(s.outcome, "stopped: sensor_stuck");
  // stuck from tick 20: ten identical readings by tick 29 at the latest (20 if tick 20 happened to repeat 19)
  EXPECT_GE(log.rows.size(), 21u);  // and the zero
  EXPECT_LE(log.rows.size(), 30u);
  EXPECT_EQ(rec.zero_calls, 1);
  EXPECT_EQ(rec.last, 0.0);
  ASSERT_EQ(log.events.size(), 1u);
  EXPECT_NE(log.events[0].find("kind=sensor_stuck output=q ticks=10"), std::string::npos) << log.events[0];
}

TEST(RuntimeSim, SensorJumpStops) {
  const std::string yaml = "daq:\n  inputs:\n    q: {max_step_mm: 0.5, valid_mm: [0, 30]}\n";
  const FaultRun r = run_with({rt::parse_fault("jump@25:0.002")}, yaml);  // +2 mm in one tick
  expect_stopped_safely(r, "sensor_jump", 25);
  EXPECT_NE(r.log.events[0].find("limit_mm=0.5"), std::string::npos) << r.log.events[0];
}

TEST(RuntimeSim, SensorOutOfRangeStops) {
  const std::string yaml = "daq:\n  inputs:\n    q: {valid_mm: [0, 9]}\n";
  expect_stopped_safely(run_with({rt::parse_fault("jump@25x5:0.002")}, yaml), "sensor_range", 25);
}

TEST(RuntimeSim, StalledTickCountsOverrunsAndStopsPastTheCount) {
  // a 0.3 s stall in tick 15 at 20 Hz: ticks 16..20 start 250, 200, 150, 100, 50 ms late,
  // five overruns (late by at least one period), then the loop is on time again
  const FaultRun warn = run_with({rt::parse_fault("stall@15:0.3")}, "safety: {overruns: {policy: warn, max_count: 2}}\n");
  EXPECT_TRUE(warn.summary.completed);
  EXPECT_EQ(warn.summary.overruns, 5);
  EXPECT_NEAR(warn.summary.late_max_us, 250000.0, 1e-3);
  EXPECT_EQ(warn.summary.late_p50_us, 0.0);
  const FaultRun stop = run_with({rt::parse_fault("stall@15:0.3")}, "safety: {overruns: {policy: stop, max_count: 2}}\n");
  expect_stopped_safely(stop, "overrun", 18);  // the third overrun, at tick 18, is past the count
}

TEST(RuntimeSim, SigtermStops) {
  rt::install_stop_signals();
  *rt::process_stop_flag() = 0;
  rt::RunOptions opt;
  opt.after_read = [](std::int64_t tick) {
    if (tick == 7) std::raise(SIGTERM);
  };
  const FaultRun r = run_with({}, "", opt);
  expect_stopped_safely(r, "signal", 8);
  EXPECT_NE(r.log.events.back().find("signal=15"), std::string::npos);
  *rt::process_stop_flag() = 0;
}

TEST(RuntimeSim, RigFileDaqAndSafetySections) {
  const std::string yaml =
      "daq:\n"
      "  device: /dev/comedi3\n"
      "  inputs:\n"
      "    q: {subdevice: 0, channel: 2, range: 1, aref: diff, offset_mm: -1.5, mm_per_V: 2.5, valid_mm: [0, 20]}\n"
      "  outputs:\n"
      "    wire: {subdevice: 1, channel: 0, A_per_V: 0.2}\n"
      "safety:\n"
      "  temperature: hold\n"
      "  tracking_error: {policy: stop, max_mm: 1.5}\n";
  const md::Rig rig = md::parse_rig(mass_rig_text() + yaml, "m.yaml");
  md::VirtualRig vr(rig);
  const rt::RuntimeConfig c = rt::runtime_config(vr);
  EXPECT_EQ(c.daq_device, "/dev/comedi3");
  ASSERT_EQ(c.outputs.size(), 1u);
  EXPECT_EQ(c.outputs[0].daq.subdevice, 0);
  EXPECT_EQ(c.outputs[0].daq.channel, 2);
  EXPECT_EQ(c.outputs[0].daq.range, 1);
  EXPECT_EQ(c.outputs[0].daq.aref, 2);  // AREF_DIFF
  EXPECT_EQ(c.outputs[0].daq.offset, -1.5);
  EXPECT_EQ(c.outputs[0].daq.per_volt, 2.5);
  EXPECT_DOUBLE_EQ(c.outputs[0].max_si, 0.02);
  EXPECT_DOUBLE_EQ(c.outputs[0].max_tracking_error_si, 1.5e-3);
  EXPECT_EQ(c.channels[0].daq.subdevice, 1);
  EXPECT_EQ(c.channels[0].daq.per_volt, 0.2);
  EXPECT_EQ(c.safety.temperature, rt::Policy::hold);
  EXPECT_EQ(c.safety.tracking, rt::Policy::stop);
  EXPECT_EQ(c.safety.stuck_ticks, 40);  // default: 2 s at 20 Hz, at least 40
  // the lumped estimate takes the rig's wire (Table 3.3)
  EXPECT_EQ(c.channels[0].positive_wire.tau_s, 4.0);
  EXPECT_EQ(c.channels[0].positive_wire.c_K_per_A2, 250.0);
  EXPECT_EQ(c.channels[0].max_current_A, 1.0);
}

TEST(RuntimeSim, RigFileErrorsNameLineAndKey) {
  const std::string base = mass_rig_text();
  const int lines = static_cast<int>(std::count(base.begin(), base.end(), '\n'));
  const auto error = [&](const std::string& yaml) {
    try {
      md::parse_rig(base + yaml, "m.yaml");
    } catch (const md::RigError& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  EXPECT_EQ(error("safety: {temperature: explode}\n"),
            "m.yaml:" + std::to_string(lines + 1) +
                ":23: key 'safety.temperature': value 'explode' is not a policy (expected warn, hold or stop)");
  EXPECT_NE(error("daq:\n  inputs:\n    q: {aref: floating}\n").find(
                "m.yaml:" + std::to_string(lines + 3) + ":15: key 'daq.inputs.q.aref': value 'floating' is not one of"),
            std::string::npos);
  EXPECT_NE(error("daq:\n  inputs:\n    phi1: {channel: 0}\n").find("unknown key 'daq.inputs.phi1'"), std::string::npos);
  EXPECT_NE(error("safety: {schedule_current: maybe}\n").find("is not refuse or clamp"), std::string::npos);
}

TEST(RuntimeSim, ScheduleColumnsAreMatchedToTheRig) {
  const md::Rig rig = md::resolve_rig("finger");
  md::VirtualRig vr(rig);
  const rt::RuntimeConfig cfg = rt::runtime_config(vr);
  smactl::trajectories::Schedule s;
  s.source = "f.csv";
  s.header_line = 4;
  s.metadata = {{"format", "smactl-schedule/1"}, {"sample_rate_Hz", "20"}};
  s.channels = {"joint1"};
  s.current_A = {{0.1}};
  s.time_s = {0};
  try {
    rt::schedule_data(s, cfg);
    FAIL() << "accepted a one-channel schedule for the finger";
  } catch (const rt::ScheduleError& e) {
    EXPECT_EQ(std::string(e.what()),
              "f.csv:4: the schedule has 1 current columns (current_joint1_A), expected 2 for rig 'finger'");
  }
}

TEST(RuntimeSim, ScheduleFilePlanAndPiReferenceAdvice) {
  // pred_q_mm becomes the plan (SI), '# method:' and '# pi_reference:' the advice; an advice
  // other than planned / desired is refused with the file and header line
  const md::Rig rig = md::resolve_rig("mass");
  md::VirtualRig vr(rig);
  const rt::RuntimeConfig cfg = rt::runtime_config(vr);
  smactl::trajectories::Schedule s = mass_schedule();
  s.header_line = 4;
  s.pred_columns = {"q_mm", "temperature_wire_C"};
  s.pred = {std::vector<double>(s.rows(), 8.0), std::vector<double>(s.rows(), 22.0)};
  s.metadata["method"] = "ipopt";
  s.metadata["pi_reference"] = "desired";
  const rt::ScheduleData d = rt::schedule_data(s, cfg);
  ASSERT_EQ(d.plan_si.size(), 1u);
  ASSERT_EQ(d.plan_si[0].size(), s.rows());
  EXPECT_DOUBLE_EQ(d.plan_si[0][7], 8.0e-3);
  EXPECT_EQ(d.method, "ipopt");
  EXPECT_EQ(d.pi_reference, "desired");
  s.metadata["pi_reference"] = "plan";
  try {
    rt::schedule_data(s, cfg);
    FAIL() << "accepted '# pi_reference: plan'";
  } catch (const rt::ScheduleError& e) {
    EXPECT_EQ(std::string(e.what()), "ramp.csv:4: '# pi_reference: plan' is not one of planned, desired");
  }
}

// Per-wire amplifiers (rig key amplifier: per-wire): the pair's one PI routes its feedback by
// taking current from the wire that works against it first. With one wire heated at a time by
// the schedule, that is exactly the single amplifier's signed I = sign(u) sqrt|u| (3.15): the
// same signed schedule, split over the two channels, must give the same currents and motion.
TEST(RuntimeSim, PerWireAmplifiersWithOneWireHeatedActLikeTheSignedPair) {
  const std::string dir = std::string(SMACTL_SOURCE_DIR) + "/examples/rigs/";
  // a heating-rate limit of 20 K/s (the rig files: 60) that the schedule's rises meet
  md::Rig r1 = md::load_rig_file(dir + "differential.yaml"), r2 = md::load_rig_file(dir + "differential-per-wire.yaml");
  r1.limits.max_heating_rate_K_per_s = r2.limits.max_heating_rate_K_per_s = 20;
  md::VirtualRig single(r1), per_wire(r2);
  ASSERT_EQ(per_wire.channels().size(), 2u);
  const rt::RuntimeConfig cfg = rt::runtime_config(per_wire);
  EXPECT_EQ(cfg.channels[0].partner, 1);
  EXPECT_EQ(cfg.channels[1].partner, 0);
  // 20 s at 20 Hz: a signed current switching wires every 2.5 s, a reference the PI must chase
  smactl::trajectories::Schedule s1;
  s1.metadata = {{"format", "smactl-schedule/1"}, {"rig", "differential"}, {"sample_rate_Hz", "20"}};
  s1.ref_columns = {"q_mm"};
  s1.channels = {"pair"};
  s1.ref.assign(1, {});
  s1.current_A.assign(1, {});
  for (int k = 0; k < 400; ++k) {
    const double t = k * 0.05;
    s1.time_s.push_back(t);
    s1.ref[0].push_back(3.6 + 0.8 * std::sin(2 * M_PI * t / 10));
    // near-square, up to I_max: the heating-rate limit clips the schedule at each rise
    s1.current_A[0].push_back(std::tanh(3 * std::sin(2 * M_PI * t / 5)));
  }
  smactl::trajectories::Schedule s2 = s1;
  s2.channels = {"wire1", "wire2"};
  s2.metadata["rig"] = "differential-per-wire";
  s2.current_A.assign(2, std::vector<double>(400, 0.0));
  for (int k = 0; k < 400; ++k) s2.current_A[s1.current_A[0][k] >= 0 ? 0 : 1][k] = std::abs(s1.current_A[0][k]);
  const rt::ClosedLoopResult a = rt::run_schedule(single, s1, rt::ControllerMode::open_loop_pi);
  const rt::ClosedLoopResult b = rt::run_schedule(per_wire, s2, rt::ControllerMode::open_loop_pi);
  ASSERT_EQ(a.log.rows.size(), b.log.rows.size());
  const std::size_t ip = a.log.column("current_pair_A"), i1 = b.log.column("current_wire1_A"),
                    i2 = b.log.column("current_wire2_A"), qa = a.log.column("true_q_mm"), qb = b.log.column("true_q_mm");
  double worst_current = 0, worst_q = 0, feedback = 0;
  int both = 0, switches = 0;
  for (std::size_t k = 0; k < a.log.rows.size(); ++k) {
    const double I = a.log.rows[k][ip], w1 = b.log.rows[k][i1], w2 = b.log.rows[k][i2];
    worst_current = std::max(worst_current, std::abs(I - (w1 - w2)));
    worst_q = std::max(worst_q, std::abs(a.log.rows[k][qa] - b.log.rows[k][qb]));
    both += w1 > 0 && w2 > 0;
    feedback = std::max(feedback, std::abs(a.log.rows[k][a.log.column("u_fb_pair_A2")]));
    if (k > 0) switches += (I > 0) != (a.log.rows[k - 1][ip] > 0);
  }
  std::printf("[ per-wire ] signed pair vs per-wire channels: max current difference %.3g A, max q difference "
              "%.3g mm; PI feedback up to %.3f A^2, %d wire switches, %zu saturated ticks\n",
              worst_current, worst_q, feedback, switches, static_cast<std::size_t>(a.summary.saturated_ticks));
  EXPECT_GT(feedback, 0.05) << "the PI must be doing something for the comparison to mean anything";
  EXPECT_GE(switches, 6);
  EXPECT_GT(a.summary.saturated_ticks, 10u) << "the limits must be met for the comparison to cover them";
  EXPECT_EQ(a.summary.saturated_ticks, b.summary.saturated_ticks);
  EXPECT_EQ(both, 0) << "the pair's PI never heats both wires when the schedule heats one";
  EXPECT_LT(worst_current, 1e-9);
  EXPECT_LT(worst_q, 1e-9);
}

// The same for the finger's two joints (amplifier: per-wire: channels joint1_pos, joint1_neg,
// joint2_pos, joint2_neg), each pair with its own PI: the four channels pair up by joint.
TEST(RuntimeSim, PerWireFingerWithOneWireHeatedPerJointActsLikeTheSignedJoints) {
  std::ifstream in(std::string(SMACTL_SOURCE_DIR) + "/examples/rigs/finger.yaml");
  std::stringstream ss;
  ss << in.rdbuf();
  std::string text = ss.str();
  const auto replace = [&](const std::string& from, const std::string& to) {
    const auto at = text.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
  };
  md::Rig r1 = md::parse_rig(text, "finger.yaml");
  replace("type: finger\n", "type: finger\namplifier: per-wire\n");
  replace("  joint1: {", "  joint1_pos: {");
  replace("  joint2: {", "  joint2_pos: {");
  md::Rig r2 = md::parse_rig(text, "finger-per-wire.yaml");
  r1.limits.max_heating_rate_K_per_s = r2.limits.max_heating_rate_K_per_s = 20;
  md::VirtualRig single(r1), per_wire(r2);
  const rt::RuntimeConfig cfg = rt::runtime_config(per_wire);
  ASSERT_EQ(cfg.channels.size(), 4u);
  EXPECT_EQ(cfg.channels[0].partner, 1);
  EXPECT_EQ(cfg.channels[2].partner, 3);
  EXPECT_EQ(cfg.channels[2].kp, r1.pi[1].kp);  // joint 2's pair has joint 2's gains
  smactl::trajectories::Schedule s1;
  s1.metadata = {{"format", "smactl-schedule/1"}, {"rig", r1.name}, {"sample_rate_Hz", "20"}};
  s1.ref_columns = {"phi1_rad", "phi2_rad"};
  s1.channels = {"joint1", "joint2"};
  s1.ref.assign(2, {});
  s1.current_A.assign(2, {});
  const double I_max = r1.limits.max_current_A;
  for (int k = 0; k < 400; ++k) {
    const double t = k * 0.05;
    s1.time_s.push_back(t);
    s1.ref[0].push_back(0.8 + 0.2 * std::sin(2 * M_PI * t / 10));
    s1.ref[1].push_back(0.8 - 0.2 * std::sin(2 * M_PI * t / 8));
    s1.current_A[0].push_back(I_max * std::tanh(3 * std::sin(2 * M_PI * t / 5)));
    s1.current_A[1].push_back(I_max * std::tanh(3 * std::cos(2 * M_PI * t / 4)));
  }
  smactl::trajectories::Schedule s2 = s1;
  s2.channels = {"joint1_pos", "joint1_neg", "joint2_pos", "joint2_neg"};
  s2.metadata["rig"] = r2.name;
  s2.current_A.assign(4, std::vector<double>(400, 0.0));
  for (int j = 0; j < 2; ++j) {
    for (int k = 0; k < 400; ++k) s2.current_A[2 * j + (s1.current_A[j][k] >= 0 ? 0 : 1)][k] = std::abs(s1.current_A[j][k]);
  }
  const rt::ClosedLoopResult a = rt::run_schedule(single, s1, rt::ControllerMode::open_loop_pi);
  const rt::ClosedLoopResult b = rt::run_schedule(per_wire, s2, rt::ControllerMode::open_loop_pi);
  ASSERT_EQ(a.log.rows.size(), b.log.rows.size());
  double worst_current = 0, worst_phi = 0, feedback = 0;
  for (int j = 0; j < 2; ++j) {
    const std::string joint = "joint" + std::to_string(j + 1), phi = "true_phi" + std::to_string(j + 1) + "_rad";
    const std::size_t ip = a.log.column("current_" + joint + "_A"), ipos = b.log.column("current_" + joint + "_pos_A"),
                      ineg = b.log.column("current_" + joint + "_neg_A"), pa = a.log.column(phi), pb = b.log.column(phi);
    for (std::size_t k = 0; k < a.log.rows.size(); ++k) {
      worst_current = std::max(worst_current, std::abs(a.log.rows[k][ip] - (b.log.rows[k][ipos] - b.log.rows[k][ineg])));
      worst_phi = std::max(worst_phi, std::abs(a.log.rows[k][pa] - b.log.rows[k][pb]));
      feedback = std::max(feedback, std::abs(a.log.rows[k][a.log.column("u_fb_" + joint + "_A2")]));
    }
  }
  std::printf("[ per-wire ] finger, signed joints vs per-wire channels: max current difference %.3g A, max angle "
              "difference %.3g rad; PI feedback up to %.3g A^2, %zu saturated ticks\n",
              worst_current, worst_phi, feedback, static_cast<std::size_t>(a.summary.saturated_ticks));
  EXPECT_GT(feedback, 1e-3);
  EXPECT_GT(a.summary.saturated_ticks, 10u);
  EXPECT_LT(worst_current, 1e-9);
  EXPECT_LT(worst_phi, 1e-9);
}

}  // namespace
