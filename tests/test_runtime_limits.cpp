// The runtime's limits where the PI meets them: anti-windup at the lower limit u = 0 (a single
// wire asked to cool) and the current limit I_max on the PI path, both seen from the command the
// controller computes, not only from the current the last-line clamp writes.
#include <smactl/runtime/clock.hpp>
#include <smactl/runtime/log_sink.hpp>
#include <smactl/runtime/loop.hpp>
#include <smactl/runtime/pi.hpp>
#include <smactl/runtime/schedule.hpp>

#include <gtest/gtest.h>

#include "first_order_daq.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace {

namespace rt = smactl::runtime;

/// The first-order plant behind the DAQ (pole 0.8 per sample, 0.01 m per A^2 at steady state):
/// its output never exceeds 0.01 m at I_max = 1 A and never goes below 0.
using FakeDaq = smactl::test::FirstOrderDaq;

constexpr double kKp = smactl::test::kFirstOrderKp, kTi_s = smactl::test::kFirstOrderTi_s, kDt_s = 0.01;

rt::RuntimeConfig config() {
  rt::RuntimeConfig c = smactl::test::first_order_config();
  c.safety.max_temperature_C = 400;  // 1 A for seconds: the temperature limit is not under test
  return c;
}

/// A feedback-only schedule (zero open-loop current) whose reference is ref_before_m for the
/// first `step_row` rows and ref_after_m after.
rt::ScheduleData step_schedule(std::size_t rows, std::size_t step_row, double ref_before_m, double ref_after_m) {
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
    s.time_s.push_back(static_cast<double>(r) * kDt_s);
    s.ref_si[0].push_back(r < step_row ? ref_before_m : ref_after_m);
    s.current_A[0].push_back(0.0);
  }
  return s;
}

std::size_t col(const rt::MemoryLogSink& m, const std::string& name) {
  const auto it = std::find(m.columns.begin(), m.columns.end(), name);
  EXPECT_NE(it, m.columns.end()) << name;
  return static_cast<std::size_t>(it - m.columns.begin());
}

TEST(PiAntiWindup, AtTheLowerLimitTheIntegralHoldsAndHeatingResumesAtOnce) {
  // A single wire (u >= 0) asked to cool for 100 samples: the command sits at u = 0 while the
  // error keeps asking for less. The integral must hold there (§3.2.1), so that u rises in the
  // very sample the error turns positive.
  rt::PiConfig pc;
  pc.kp = kKp;
  pc.ti_s = kTi_s;
  pc.output_sign = 1;
  pc.u_min_A2 = 0;
  pc.u_max_A2 = 1;
  pc.dt_s = kDt_s;
  rt::PiController pi(pc);
  const double measured = 5e-3;
  double max_abs_integral = 0;
  for (int k = 0; k < 100; ++k) {
    const double u = pi.update(0.0, measured, 0.0);  // e = -5 mm: the PI asks to cool
    EXPECT_EQ(u, 0.0) << "sample " << k;
    EXPECT_TRUE(pi.saturated()) << "sample " << k;
    max_abs_integral = std::max(max_abs_integral, std::abs(pi.integral()));
  }
  // held from the first sample: 100 samples of e dt would be 5e-3 m s
  EXPECT_LE(max_abs_integral, 5e-3 * kDt_s) << "the integral wound up at the lower limit";
  // the error reverses: +1 mm
  const double u = pi.update(measured + 1e-3, measured, 0.0);
  EXPECT_GT(u, 0.0) << "heating must resume in the first sample after the error reverses";
  EXPECT_NEAR(u, kKp * 1e-3 + kKp / kTi_s * (pi.integral()), 1e-12);
  EXPECT_GE(u, kKp * 1e-3 * 0.9);
}

TEST(PiAntiWindup, AtTheLowerLimitInTheLoopTheCurrentRisesRightAfterTheErrorReverses) {
  // The same through the runtime's loop: a reference below anything the wire reaches (cooling
  // wanted, u held at 0) for 100 ticks, then one above the measurement.
  FakeDaq d;
  ASSERT_EQ(d.open(), rt::DaqStatus::ok);
  d.y = 4e-3;  // the plant starts displaced and relaxes towards 0 with no current
  rt::SimulatedClock clock;
  rt::MemoryLogSink log;
  rt::run(config(), step_schedule(130, 100, -2e-3, 5e-3), d, clock, log);
  ASSERT_EQ(log.rows.size(), 131u);  // 130 ticks and the final zero row
  const std::size_t ci = col(log, "current_wire_A"), cf = col(log, "u_fb_wire_A2"), cm = col(log, "meas_q_mm");
  for (std::size_t k = 0; k < 100; ++k) {
    EXPECT_EQ(log.rows[k][ci], 0.0) << "tick " << k;
    // no integral: the feedback is the proportional part alone, kp e with e = ref - measured
    EXPECT_NEAR(log.rows[k][cf], kKp * (-2e-3 - log.rows[k][cm] * 1e-3), 1e-12) << "tick " << k;
  }
  EXPECT_GT(log.rows[100][ci], 0.0) << "the first tick with a positive error heats";
  EXPECT_GT(log.rows[100][ci], std::sqrt(kKp * 5e-3 * 0.5)) << "with about kp e, not less";
}

TEST(PiCurrentLimit, AnUnreachableReferenceNeitherWindsUpThePiNorTripsTheHardClamp) {
  // 20 mm asked of a plant that reaches 10 mm at I_max = 1 A: the PI's own command must stop at
  // I_max^2 (the sample's upper limit), so that the last-line clamp never has anything to clamp
  // (no current_limit event) and the current falls as soon as the reference steps down to a
  // reachable 1 mm.
  FakeDaq d;
  ASSERT_EQ(d.open(), rt::DaqStatus::ok);
  rt::SimulatedClock clock;
  rt::MemoryLogSink log;
  const std::size_t step = 200;
  const rt::RunSummary sum = rt::run(config(), step_schedule(260, step, 20e-3, 1e-3), d, clock, log);
  EXPECT_TRUE(sum.completed);
  ASSERT_EQ(log.rows.size(), 261u);  // 260 ticks and the final zero row
  const std::size_t ci = col(log, "current_wire_A");
  for (const std::string& e : log.events) {
    EXPECT_EQ(e.find("kind=current_limit"), std::string::npos) << e;
  }
  // before the step the PI works at the limit: the integral grows only while the command is
  // below I_max^2, so the current hovers just under 1 A
  EXPECT_GT(log.rows[step - 1][ci], 0.95) << "near I_max before the step";
  EXPECT_LE(log.rows[step - 1][ci], 1.0);
  EXPECT_LT(log.rows[step + 5][ci], 0.9) << "five ticks after the step the PI has let go of I_max";
  EXPECT_EQ(d.max_abs_written, 1.0);
}

}  // namespace
