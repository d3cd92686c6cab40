// Unit tests of the runtime core (runtime/): DAQ lifecycle, the log ring, schedule validation
// (one test per kind of error), the loop against a small first-order plant behind a fake DAQ
// (closed-form checks of the PI steady state and of the lumped temperature estimate 2.39), the
// hard current clamp, and the safety policies. Everything runs in simulated time (no sleeping).
#include <smactl/runtime/clock.hpp>
#include <smactl/runtime/daq.hpp>
#include <smactl/runtime/log_sink.hpp>
#include <smactl/runtime/loop.hpp>
#include <smactl/runtime/ring.hpp>
#include <smactl/runtime/schedule.hpp>

#include <gtest/gtest.h>

#include "first_order_daq.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace {

namespace rt = smactl::runtime;

/// The first-order plant behind the DAQ interface, with its default pole a = 0.8 per sample.
using FakeDaq = smactl::test::FirstOrderDaq;

rt::RuntimeConfig config() { return smactl::test::first_order_config(); }

rt::ScheduleData schedule(std::size_t rows, double current_A, double ref_m) {
  rt::ScheduleData s;
  s.source = "s.csv";
  s.format = "smactl-schedule/1";
  s.rig = "fake";
  s.sample_rate_Hz = 100;
  s.header_line = 4;
  s.ref_si.assign(1, {});
  s.current_A.assign(1, {});
  for (std::size_t r = 0; r < rows; ++r) {
    s.line.push_back(static_cast<int>(r) + 5);
    s.time_s.push_back(static_cast<double>(r) * 0.01);
    s.ref_si[0].push_back(ref_m);
    s.current_A[0].push_back(current_A);
  }
  return s;
}

std::size_t col(const rt::MemoryLogSink& m, const std::string& name) {
  const auto it = std::find(m.columns.begin(), m.columns.end(), name);
  EXPECT_NE(it, m.columns.end()) << name;
  return static_cast<std::size_t>(it - m.columns.begin());
}

TEST(RuntimeDaq, LifecycleRefusesCallsInTheWrongState) {
  FakeDaq d;
  double y[1], c[1] = {0.5}, w[1];
  EXPECT_EQ(d.state(), rt::DaqState::unopened);
  EXPECT_EQ(d.read(y), rt::DaqStatus::wrong_state);
  EXPECT_EQ(d.start(), rt::DaqStatus::wrong_state);
  EXPECT_EQ(d.open(), rt::DaqStatus::ok);
  EXPECT_EQ(d.open(), rt::DaqStatus::wrong_state);
  EXPECT_EQ(d.write(c, w), rt::DaqStatus::wrong_state);
  EXPECT_EQ(d.configure(config()), rt::DaqStatus::ok);
  EXPECT_EQ(d.state(), rt::DaqState::configured);
  EXPECT_EQ(d.start(), rt::DaqStatus::ok);
  EXPECT_EQ(d.read(y), rt::DaqStatus::ok);
  double two[2];
  EXPECT_EQ(d.read(two), rt::DaqStatus::read_error);  // size: 2 values for 1 configured output
  EXPECT_EQ(d.write(c, w), rt::DaqStatus::ok);
  EXPECT_EQ(d.stop(), rt::DaqStatus::ok);
  EXPECT_EQ(d.zero_calls, 1);
  EXPECT_EQ(d.state(), rt::DaqState::configured);
  EXPECT_EQ(d.close(), rt::DaqStatus::ok);
  EXPECT_EQ(d.state(), rt::DaqState::closed);
  EXPECT_EQ(d.write(c, w), rt::DaqStatus::wrong_state);
  EXPECT_NE(std::string(d.error_message()).find("not active"), std::string::npos) << d.error_message();
}

TEST(RuntimeRing, KeepsOrderAndRefusesWhenFull) {
  rt::SpscRing<double> ring(3, 2);
  for (double v = 0; v < 3; ++v) {
    const double r[2] = {v, -v};
    EXPECT_TRUE(ring.try_push(r));
  }
  const double extra[2] = {9, 9};
  EXPECT_FALSE(ring.try_push(extra));
  double out[2];
  for (double v = 0; v < 3; ++v) {
    ASSERT_TRUE(ring.try_pop(out));
    EXPECT_EQ(out[0], v);
    EXPECT_EQ(out[1], -v);
  }
  EXPECT_FALSE(ring.try_pop(out));
  EXPECT_TRUE(ring.empty());
}

// --- schedule validation: one test per kind of error ---

std::string refusal(rt::ScheduleData s, const rt::RuntimeConfig& c = config()) {
  try {
    rt::validate_schedule(c, s);
  } catch (const rt::ScheduleError& e) {
    return e.what();
  }
  return "(accepted)";
}

TEST(RuntimeSchedule, RefusesAnotherFormatVersion) {
  rt::ScheduleData s = schedule(10, 0.2, 0);
  s.format = "smactl-schedule/2";
  EXPECT_EQ(refusal(s), "s.csv: format 'smactl-schedule/2', expected 'smactl-schedule/1'");
}

TEST(RuntimeSchedule, RefusesAnotherRig) {
  rt::ScheduleData s = schedule(10, 0.2, 0);
  s.rig = "finger";
  EXPECT_EQ(refusal(s), "s.csv: '# rig: finger': the schedule was made for rig 'finger', expected 'fake'");
}

TEST(RuntimeSchedule, RefusesAnotherSampleRate) {
  rt::ScheduleData s = schedule(10, 0.2, 0);
  s.sample_rate_Hz = 20;
  EXPECT_EQ(refusal(s), "s.csv: sample_rate_Hz 20 differs from the rig's 100 Hz");
}

TEST(RuntimeSchedule, RefusesTimeGoingBackOrSkipping) {
  rt::ScheduleData s = schedule(10, 0.2, 0);
  s.time_s[4] = s.time_s[3];
  EXPECT_EQ(refusal(s), "s.csv:9: time_s 0.03 is not after the previous row's 0.03 (times must increase)");
  s = schedule(10, 0.2, 0);
  s.time_s[4] = 0.05;
  for (std::size_t r = 5; r < 10; ++r) s.time_s[r] += 0.01;
  EXPECT_EQ(refusal(s), "s.csv:9: time_s 0.05 is 0.02 s after the previous row, expected the sample period 0.01 s");
}

TEST(RuntimeSchedule, RefusesNonFiniteValues) {
  rt::ScheduleData s = schedule(10, 0.2, 0);
  s.current_A[0][2] = std::nan("");
  EXPECT_EQ(refusal(s), "s.csv:7: current_wire_A nan is not a finite number");
  s = schedule(10, 0.2, 0);
  s.ref_si[0][3] = INFINITY;
  EXPECT_EQ(refusal(s), "s.csv:8: ref_q_mm inf is not a finite number");
}

TEST(RuntimeSchedule, RefusesANegativeCurrentOnASingleWire) {
  rt::ScheduleData s = schedule(10, 0.2, 0);
  s.current_A[0][6] = -0.1;
  EXPECT_NE(refusal(s).find("s.csv:11: current_wire_A -0.1 A is negative"), std::string::npos) << refusal(s);
}

TEST(RuntimeSchedule, RefusesMissingReferenceForFeedbackAndEmptySchedules) {
  rt::ScheduleData s = schedule(10, 0.2, 0);
  s.ref_si[0].clear();
  EXPECT_EQ(refusal(s), "s.csv:4: feedback (ol+pi) needs the column ref_q_mm");
  rt::RuntimeConfig ol = config();
  ol.mode = rt::ControllerMode::open_loop;
  EXPECT_EQ(refusal(s, ol), "(accepted)");
  EXPECT_EQ(refusal(schedule(0, 0.2, 0)), "s.csv: the schedule has no rows");
}

TEST(RuntimeSchedule, OverLimitCurrentsAreRefusedOrClampedAsThePolicySays) {
  rt::ScheduleData s = schedule(10, 0.2, 0);
  for (std::size_t r = 3; r < 6; ++r) s.current_A[0][r] = 1.5;
  EXPECT_EQ(refusal(s), "s.csv:8: current_wire_A 1.5 A exceeds the channel limit 1 A (limits.max_current_A; "
                        "safety.schedule_current: refuse)");
  rt::RuntimeConfig c = config();
  c.safety.schedule_current = rt::SchedulePolicy::clamp;
  rt::ScheduleData clamped = s;
  const auto ranges = rt::validate_schedule(c, clamped);
  ASSERT_EQ(ranges.size(), 1u);
  EXPECT_EQ(ranges[0].first_row, 3u);
  EXPECT_EQ(ranges[0].last_row, 5u);
  EXPECT_EQ(ranges[0].worst_A, 1.5);
  EXPECT_EQ(clamped.current_A[0][4], 1.0);
  // ... and never sent: open loop, nothing but the schedule drives the DA
  c.mode = rt::ControllerMode::open_loop;
  FakeDaq d;
  ASSERT_EQ(d.open(), rt::DaqStatus::ok);
  rt::SimulatedClock clock;
  rt::MemoryLogSink log;
  const rt::RunSummary sum = rt::run(c, s, d, clock, log);
  EXPECT_TRUE(sum.completed);
  EXPECT_EQ(d.max_abs_written, 1.0);  // exactly the limit: clamped, not exceeded
  ASSERT_EQ(log.events.size(), 1u);
  EXPECT_EQ(log.events[0], "time_s=0.03 tick=3 kind=schedule_clamped channel=wire value_A=1.5 limit_A=1 action=warn");
  // refused by run() as well, before anything is written
  FakeDaq d2;
  ASSERT_EQ(d2.open(), rt::DaqStatus::ok);
  rt::MemoryLogSink log2;
  EXPECT_THROW(rt::run(config(), s, d2, clock, log2), rt::ScheduleError);
  EXPECT_EQ(d2.writes, 0);
}

// --- the loop ---

TEST(RuntimeLoop, PiReachesTheReferenceAndEndsWithZeroCurrent) {
  FakeDaq d;
  ASSERT_EQ(d.open(), rt::DaqStatus::ok);
  rt::SimulatedClock clock;
  rt::MemoryLogSink log;
  rt::RunOptions opt;
  const rt::RunSummary sum = rt::run(config(), schedule(400, 0.0, 2e-3), d, clock, log, opt);
  EXPECT_TRUE(sum.completed);
  EXPECT_EQ(sum.outcome, "completed");
  EXPECT_EQ(sum.ticks, 400u);
  ASSERT_EQ(log.rows.size(), 401u);  // 400 ticks and the zero current after the last
  EXPECT_TRUE(log.ended);
  // integral action: the plant's steady state y = gain I^2 must equal the reference, so the
  // current tends to sqrt(2e-3 / 0.01) = 0.4472 A; after 4 s (20 integral times) within 0.5 %
  const std::size_t ci = col(log, "current_wire_A"), cm = col(log, "meas_q_mm");
  EXPECT_NEAR(log.rows[399][ci], std::sqrt(0.2), 0.005 * std::sqrt(0.2));
  EXPECT_NEAR(log.rows[399][cm], 2.0, 0.01);  // mm: 0.5 % of the reference
  EXPECT_EQ(log.rows.back()[0], 4.0);         // the last row's period held, then zero
  EXPECT_EQ(log.rows.back()[ci], 0.0);
  EXPECT_EQ(log.rows.back()[cm], log.rows[399][cm]);  // not read again: the last reading
  EXPECT_TRUE(sum.zero_confirmed);
  EXPECT_EQ(sum.zero_attempts, 1);
  EXPECT_EQ(d.zero_calls, 1);
  EXPECT_EQ(d.last_written, 0.0);
  EXPECT_EQ(sum.late_max_us, 0.0);  // simulated time: never late
  EXPECT_EQ(sum.overruns, 0);
}

TEST(RuntimeLoop, HardClampHoldsWhateverThePiAsks) {
  rt::RuntimeConfig c = config();
  c.channels[0].kp = 1e6;  // absurd gain: the PI asks for far more than 1 A
  FakeDaq d;
  ASSERT_EQ(d.open(), rt::DaqStatus::ok);
  rt::SimulatedClock clock;
  rt::MemoryLogSink log;
  const rt::RunSummary sum = rt::run(c, schedule(50, 0.0, 5e-3), d, clock, log);
  EXPECT_LE(d.max_abs_written, 1.0);
  EXPECT_EQ(d.max_abs_written, 1.0);
  EXPECT_GT(sum.saturated_ticks, 0u);
  EXPECT_NEAR(sum.saturated_s, sum.saturated_ticks * 0.01, 1e-12);
}

TEST(RuntimeLoop, TemperatureEstimateFollowsTheLumpedModel) {
  // a constant current I from rest: theta_k = theta_inf + c I^2 (1 - a^k), a = exp(-dt/tau)
  // (2.39 under zero-order hold, exact); the logged value is the estimate at the end of tick k
  rt::RuntimeConfig c = config();
  c.mode = rt::ControllerMode::open_loop;
  FakeDaq d;
  ASSERT_EQ(d.open(), rt::DaqStatus::ok);
  rt::SimulatedClock clock;
  rt::MemoryLogSink log;
  rt::run(c, schedule(300, 0.5, 0), d, clock, log);
  const std::size_t ce = col(log, "est_temperature_wire_C");
  const double a = std::exp(-0.01 / 4.0);
  for (std::size_t k = 0; k < log.rows.size(); k += 37) {
    const double expected = 22 + 250 * 0.25 * (1 - std::pow(a, static_cast<double>(k + 1)));
    EXPECT_NEAR(log.rows[k][ce], expected, 1e-9) << "tick " << k;
  }
}

TEST(RuntimeLoop, TemperatureLimitStopsWithZeroCurrentAndAnEvent) {
  // 1 A on this wire heads for 22 + 250 = 272 C: the estimate crosses 100 C after
  // k = ln(1 - 78/250) / ln(a) = 149.6 ticks, i.e. at tick 149 (0-based)
  rt::RuntimeConfig c = config();
  c.mode = rt::ControllerMode::open_loop;
  FakeDaq d;
  ASSERT_EQ(d.open(), rt::DaqStatus::ok);
  rt::SimulatedClock clock;
  rt::MemoryLogSink log;
  const rt::RunSummary sum = rt::run(c, schedule(400, 1.0, 0), d, clock, log);
  EXPECT_FALSE(sum.completed);
  EXPECT_EQ(sum.outcome, "stopped: temperature");
  ASSERT_EQ(log.rows.size(), 150u);  // ticks 0..148, the zero at tick 149
  EXPECT_EQ(log.rows.back()[0], 1.49);
  EXPECT_EQ(log.rows.back()[col(log, "current_wire_A")], 0.0);
  ASSERT_EQ(log.events.size(), 1u);
  EXPECT_NE(log.events[0].find("time_s=1.49 tick=149 kind=temperature wire=wire value_C=100."), std::string::npos)
      << log.events[0];
  EXPECT_NE(log.events[0].find("limit_C=100 action=stop"), std::string::npos) << log.events[0];
  EXPECT_EQ(d.last_written, 0.0);
  EXPECT_EQ(d.zero_calls, 1);
  EXPECT_TRUE(log.ended);
}

TEST(RuntimeLoop, TemperatureHoldKeepsTheEstimateAtTheLimit) {
  rt::RuntimeConfig c = config();
  c.mode = rt::ControllerMode::open_loop;
  c.safety.temperature = rt::Policy::hold;
  FakeDaq d;
  ASSERT_EQ(d.open(), rt::DaqStatus::ok);
  rt::SimulatedClock clock;
  rt::MemoryLogSink log;
  const rt::RunSummary sum = rt::run(c, schedule(400, 1.0, 0), d, clock, log);
  EXPECT_TRUE(sum.completed);
  EXPECT_NEAR(sum.max_estimated_temperature_C, 100.0, 1e-9);
  // held at the limit: I^2 = (100 - 22) / 250 at steady state -> 0.5586 A
  EXPECT_NEAR(log.rows[399][col(log, "current_wire_A")], std::sqrt(78.0 / 250.0), 1e-6);
  EXPECT_EQ(log.events.size(), 1u);  // one event when the condition starts, not one per tick
}

/// Runs `s` with `c` on a fresh FakeDaq in simulated time; the log comes back in `log`.
rt::RunSummary run_on_fake_daq(const rt::RuntimeConfig& c, const rt::ScheduleData& s, rt::MemoryLogSink& log) {
  FakeDaq d;
  EXPECT_EQ(d.open(), rt::DaqStatus::ok);
  rt::SimulatedClock clock;
  return rt::run(c, s, d, clock, log);
}

TEST(RuntimeLoop, HeatingRateLimitHoldsTheEstimateToTheRateEveryTick) {
  // 1 A from rest would heat this wire at 250 (1 - a) / dt = 62.4 K/s; with a 20 K/s limit the
  // command is the largest current whose estimate rises 20 K/s * 0.01 s = 0.2 K per tick (2.39
  // under ZOH), so theta_k = 22 + 0.2 (k + 1) until 1 A itself is slower (theta > 192 C)
  rt::RuntimeConfig c = config();
  c.mode = rt::ControllerMode::open_loop;
  c.safety.max_temperature_C = 300;
  c.safety.max_heating_rate_K_per_s = 20;
  rt::MemoryLogSink log;
  const rt::RunSummary sum = run_on_fake_daq(c, schedule(300, 1.0, 0), log);
  EXPECT_TRUE(sum.completed);
  const std::size_t ce = col(log, "est_temperature_wire_C"), ci = col(log, "current_wire_A");
  ASSERT_EQ(log.rows.size(), 301u);
  for (std::size_t k = 0; k < 300; ++k) {
    EXPECT_NEAR(log.rows[k][ce], 22 + 0.2 * static_cast<double>(k + 1), 1e-9) << "tick " << k;
  }
  EXPECT_LT(log.rows.front()[ci], 0.6);  // sqrt(0.2 / (250 (1 - a))) = 0.566 A
  EXPECT_NEAR(log.rows.front()[ci], std::sqrt(0.2 / (250 * (1 - std::exp(-0.01 / 4.0)))), 1e-12);
  // one limited stretch: one event, with the rate the schedule asked for
  ASSERT_EQ(log.events.size(), 1u);
  EXPECT_NE(log.events[0].find("kind=heating_rate wire=wire value_K_per_s=62.4"), std::string::npos) << log.events[0];
  // without the limit the same schedule heats at the full rate
  c.safety.max_heating_rate_K_per_s = std::numeric_limits<double>::infinity();
  rt::MemoryLogSink log2;
  run_on_fake_daq(c, schedule(10, 1.0, 0), log2);
  EXPECT_NEAR(log2.rows.front()[ce] - 22, 250 * (1 - std::exp(-0.01 / 4.0)), 1e-9);
  EXPECT_TRUE(log2.events.empty());
}

TEST(RuntimeLoop, SustainedCurrentLimitHoldsTheFilterToTheLimitEveryTick) {
  // limits.max_sustained_current_A 0.5 A over a 1 s window (a = exp(-0.01)): 1 A asked for; the
  // filter s_{k+1} = a s_k + (1 - a) I_k^2 (the NLP's, docs/ipopt.md) rises at 1 A until the room
  // (0.25 - a s_k) / (1 - a) drops below 1 A^2, then holds s at 0.25 A^2 with I = 0.5 A exactly
  rt::RuntimeConfig c = config();
  c.mode = rt::ControllerMode::open_loop;
  c.safety.max_temperature_C = 300;
  c.safety.max_sustained_current_A = 0.5;
  c.safety.sustained_window_s = 1.0;
  rt::MemoryLogSink log;
  const rt::RunSummary sum = run_on_fake_daq(c, schedule(400, 1.0, 0), log);
  EXPECT_TRUE(sum.completed);
  const std::size_t ci = col(log, "current_wire_A");
  const double a = std::exp(-0.01 / 1.0);
  double s = 0, worst = 0;
  int full = 0;
  for (const auto& row : log.rows) {
    const double I = row[ci];
    EXPECT_LE(I, 1.0 + 1e-12);
    full += I > 1.0 - 1e-12;
    s = a * s + (1 - a) * I * I;
    worst = std::max(worst, s);
  }
  std::printf("[ runtime ] sustained limit 0.5 A: %d ticks at 1 A, largest sustained RMS %.12f A, last current %.12f A\n",
              full, std::sqrt(worst), log.rows[399][ci]);
  EXPECT_LE(worst, 0.25 * (1 + 1e-12));
  // the unlimited stretch: the first tick k with a s_k + (1 - a) > 0.25, s_k = 1 - a^k
  const int expected_full = static_cast<int>(std::ceil(std::log(0.75) / std::log(a))) - 1;
  EXPECT_NEAR(full, expected_full, 1) << "closed form " << expected_full;
  EXPECT_NEAR(log.rows[399][ci], 0.5, 1e-9);
  EXPECT_EQ(log.rows.back()[ci], 0.0);
  for (const std::string& e : log.events) std::printf("  %s\n", e.c_str());
  ASSERT_EQ(log.events.size(), 1u);  // one limited stretch
  EXPECT_NE(log.events[0].find("kind=sustained_current channel=wire value_A="), std::string::npos) << log.events[0];
  EXPECT_NE(log.events[0].find("limit_A=0.5 action=warn"), std::string::npos) << log.events[0];
}

TEST(RuntimeLoop, HeatingRateLimitStopsThePiIntegralFromWindingUp) {
  // the PI asks for far more than the rate allows: the integral must hold while the command is
  // at the rate limit (anti-windup, §3.2.1), so it stays at zero while the error is positive
  rt::RuntimeConfig c = config();
  c.safety.max_temperature_C = 300;
  c.safety.max_heating_rate_K_per_s = 1;  // 0.01 K per tick: always limiting here
  FakeDaq d;
  ASSERT_EQ(d.open(), rt::DaqStatus::ok);
  rt::SimulatedClock clock;
  rt::MemoryLogSink log;
  rt::run(c, schedule(50, 0.0, 5e-3), d, clock, log);
  const std::size_t ce = col(log, "est_temperature_wire_C"), cf = col(log, "u_fb_wire_A2"),
                    cm = col(log, "meas_q_mm");
  ASSERT_EQ(log.rows.size(), 51u);
  for (std::size_t k = 0; k < 50; ++k) {
    const double before = k ? log.rows[k - 1][ce] : 22.0;
    EXPECT_NEAR(log.rows[k][ce] - before, 0.01, 1e-9) << "tick " << k;  // at the limit every tick
    // no integral: u_fb = kp e exactly, e = 5e-3 m - measured
    EXPECT_NEAR(log.rows[k][cf], 50 * (5e-3 - log.rows[k][cm] * 1e-3), 1e-12) << "tick " << k;
  }
}

TEST(RuntimeSchedule, PiFollowsThePlanWhenTheScheduleAdvisesItOrWhenAsked) {
  const auto decide = [](rt::PiReference ref, const std::string& method, bool plan, const std::string& advice = "") {
    rt::RuntimeConfig c = config();
    c.pi_reference = ref;
    rt::ScheduleData s = schedule(20, 0.1, 2e-3);
    s.method = method;
    s.pi_reference = advice;
    if (plan) s.plan_si.assign(1, std::vector<double>(20, 1e-3));
    rt::validate_schedule(c, s);
    return s.pi_follows_plan;
  };
  EXPECT_TRUE(decide(rt::PiReference::automatic, "ipopt", true));
  EXPECT_FALSE(decide(rt::PiReference::automatic, "inverse", true));
  EXPECT_FALSE(decide(rt::PiReference::automatic, "ipopt", false));
  EXPECT_FALSE(decide(rt::PiReference::desired, "ipopt", true));
  EXPECT_TRUE(decide(rt::PiReference::planned, "inverse", true));
  // the schedule's own advice ('# pi_reference:') decides under automatic, not under a choice
  EXPECT_FALSE(decide(rt::PiReference::automatic, "ipopt", true, "desired"));
  EXPECT_TRUE(decide(rt::PiReference::automatic, "inverse", true, "planned"));
  EXPECT_TRUE(decide(rt::PiReference::planned, "ipopt", true, "desired"));
  EXPECT_FALSE(decide(rt::PiReference::desired, "ipopt", true, "planned"));
  try {
    decide(rt::PiReference::planned, "inverse", false);
    ADD_FAILURE() << "a planned PI reference without a plan must be refused";
  } catch (const rt::ScheduleError& e) {
    EXPECT_NE(std::string(e.what()).find("s.csv:4: --pi-reference planned needs"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("pred_q_mm"), std::string::npos) << e.what();
  }
}

TEST(RuntimeLoop, PiFollowingThePlanSettlesOnThePlan) {
  // reference 2 mm, plan 1 mm: with the plan as the PI's reference the steady state is the plan,
  // while the logged ref_ column stays the desired output
  rt::RuntimeConfig c = config();
  c.pi_reference = rt::PiReference::planned;
  rt::ScheduleData s = schedule(400, 0.0, 2e-3);
  s.plan_si.assign(1, std::vector<double>(400, 1e-3));
  FakeDaq d;
  ASSERT_EQ(d.open(), rt::DaqStatus::ok);
  rt::SimulatedClock clock;
  rt::MemoryLogSink log;
  rt::run(c, s, d, clock, log);
  const std::size_t cm = col(log, "meas_q_mm"), cr = col(log, "ref_q_mm");
  EXPECT_NEAR(log.rows[399][cm], 1.0, 0.005);
  EXPECT_EQ(log.rows[399][cr], 2.0);
  const auto it = std::find_if(log.metadata.begin(), log.metadata.end(),
                               [](const auto& m) { return m.first == "pi_reference"; });
  ASSERT_NE(it, log.metadata.end());
  EXPECT_EQ(it->second.rfind("planned", 0), 0u) << it->second;
}

TEST(RuntimeLoop, StopFlagEndsTheRunLikeASignal) {
  static volatile std::sig_atomic_t flag = 0;
  flag = 0;
  rt::RunOptions opt;
  opt.stop_flag = &flag;
  opt.after_read = [](std::int64_t tick) {
    if (tick == 20) flag = SIGTERM;
  };
  FakeDaq d;
  ASSERT_EQ(d.open(), rt::DaqStatus::ok);
  rt::SimulatedClock clock;
  rt::MemoryLogSink log;
  const rt::RunSummary sum = rt::run(config(), schedule(100, 0.3, 1e-3), d, clock, log, opt);
  EXPECT_EQ(sum.outcome, "stopped: signal");
  EXPECT_EQ(log.rows.size(), 22u);  // ticks 0..20 complete; the flag is seen at tick 21: the zero
  ASSERT_EQ(log.events.size(), 1u);
  EXPECT_EQ(log.events[0], "time_s=0.21 tick=21 kind=signal signal=15 action=stop");
  EXPECT_EQ(d.last_written, 0.0);
}

TEST(RuntimeLoop, SimulatedClockRunsWithoutLateness) {
  rt::SimulatedClock clock;
  EXPECT_EQ(clock.now_ns(), 0);
  clock.sleep_until_ns(5'000'000);
  EXPECT_EQ(clock.now_ns(), 5'000'000);
  clock.sleep_until_ns(1'000);  // a past deadline returns at once
  EXPECT_EQ(clock.now_ns(), 5'000'000);
}

}  // namespace
