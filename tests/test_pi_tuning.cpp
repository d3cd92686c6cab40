// PI tuning by simulation (optimizer/pi_tuning.hpp): never worse than the gain-margin start,
// the margin constraints hold at the result, deterministic. Short schedules and few evaluations
// (the suite also runs under ASan in Debug).
#include <smactl/models/rig.hpp>
#include <smactl/optimizer/inverse_model.hpp>
#include <smactl/optimizer/linear_models.hpp>
#include <smactl/optimizer/pi_tuning.hpp>
#include <smactl/trajectories/trajectory.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <vector>

namespace {

namespace md = smactl::models;
namespace op = smactl::optimizer;
namespace tr = smactl::trajectories;

/// One 5 s sinusoid period of 1 mm about rest - 2 mm, with a short (2 s + 0.5 s) preparation.
tr::Schedule short_mass_schedule(const md::Rig& rig) {
  tr::WaveParameters p;
  p.amplitude = 1.0;
  p.period_s = 5.0;
  p.offset = op::rest_outputs_si(rig).at(0) * 1e3 - 2.0;
  const tr::Trajectory t = tr::sample(tr::sinusoid(p), p.period_s, rig.sample_rate_Hz, "q_mm");
  op::InverseOptions io;
  io.preparation_s = 2.0;
  io.preparation_hold_s = 0.5;
  op::InverseResult r = op::inverse_schedule(rig, op::desired_motion_from_trajectory(rig, t), io);
  EXPECT_NEAR(r.preparation_s, 2.5, 1e-9);
  return r.schedule;  // its metadata carries preparation_s
}

op::SimulationTuningOptions options(const md::Rig& rig, double min_gain_margin) {
  op::SimulationTuningOptions o;
  o.schedules = {short_mass_schedule(rig)};
  o.min_gain_margin = min_gain_margin;
  o.max_evaluations = 15;
  return o;
}

TEST(PiTuning, MassNeverWorseThanTheStartWithinTheMarginsAndDeterministic) {
  const md::Rig rig = md::resolve_rig("mass");
  op::SimulationTuningOptions o = options(rig, 1.2);
  int calls = 0;
  o.progress = [&](const op::SimulationTuningProgress& p) {
    ++calls;
    EXPECT_EQ(p.evaluation, calls);
    EXPECT_EQ(p.gains.size(), 1u);
  };
  const op::SimulationTuningResult a = op::tune_by_simulation(rig, o);
  std::cout << "mass, min GM 1.2: start Kp " << a.start_gains[0].kp << " ti "
            << a.start_gains[0].ti_s << " RMS " << a.rms_before << " mm; result Kp "
            << a.gains[0].kp << " ti " << a.gains[0].ti_s << " RMS " << a.rms_after << " mm, "
            << a.evaluations << " evaluations, GM tr "
            << a.margins[0].transformation.margins.gain_margin << " PM tr "
            << a.margins[0].transformation.margins.phase_margin_deg << "\n";

  ASSERT_EQ(a.gains.size(), 1u);
  EXPECT_TRUE(a.constrained);
  EXPECT_EQ(a.channels.at(0), "wire");
  EXPECT_EQ(a.kp_keys.at(0), "kp_A2_per_m");
  EXPECT_LE(a.evaluations, 15);
  EXPECT_GE(a.evaluations, 2);
  EXPECT_EQ(calls, a.evaluations);
  EXPECT_TRUE(a.start_feasible);

  // the start is the gain-margin tuning at 1.2
  const op::ChannelTuning t = op::tune_gain_margin(op::linearised_channels(rig).at(0), 1.2);
  EXPECT_DOUBLE_EQ(a.start_gains[0].kp, t.chosen.kp);
  EXPECT_DOUBLE_EQ(a.start_gains[0].ti_s, t.chosen.ti_s);

  // never worse, and the objective is what it says
  EXPECT_GT(a.rms_before, 0.0);
  EXPECT_LE(a.rms_after, a.rms_before);
  const std::vector<double> direct = op::simulated_tracking_rms(rig, o.schedules, o.mode, a.gains);
  ASSERT_EQ(direct.size(), 1u);
  EXPECT_DOUBLE_EQ(direct[0], a.rms_after);
  EXPECT_DOUBLE_EQ(a.schedule_rms_after.at(0), a.rms_after);

  // bounds and constraints at the result
  EXPECT_GE(a.gains[0].kp, a.start_gains[0].kp / 30.0 * (1 - 1e-12));
  EXPECT_LE(a.gains[0].kp, a.start_gains[0].kp * 30.0 * (1 + 1e-12));
  EXPECT_GE(a.gains[0].ti_s, 0.25 * (1 - 1e-12));
  EXPECT_LE(a.gains[0].ti_s, 40.0 * (1 + 1e-12));
  ASSERT_EQ(a.margins.size(), 1u);
  for (const op::LoopAnalysis* l : {&a.margins[0].transformation, &a.margins[0].elastic}) {
    EXPECT_GE(l->margins.gain_margin, 1.2 - 1e-6);
    EXPECT_GE(l->margins.phase_margin_deg, 45.0 - 1e-6);
  }

  // deterministic
  o.progress = nullptr;
  const op::SimulationTuningResult b = op::tune_by_simulation(rig, o);
  EXPECT_EQ(b.gains[0].kp, a.gains[0].kp);
  EXPECT_EQ(b.gains[0].ti_s, a.gains[0].ti_s);
  EXPECT_EQ(b.rms_after, a.rms_after);
  EXPECT_EQ(b.evaluations, a.evaluations);
}

TEST(PiTuning, MassAtTheThesisMarginKeepsTheTransformationGainMargin) {
  const md::Rig rig = md::resolve_rig("mass");
  op::SimulationTuningOptions o = options(rig, 2.5);
  o.max_evaluations = 10;
  const op::SimulationTuningResult r = op::tune_by_simulation(rig, o);
  ASSERT_EQ(r.margins.size(), 1u);
  EXPECT_GE(r.margins[0].transformation.margins.gain_margin, 2.5 - 1e-6);
  EXPECT_GE(r.margins[0].elastic.margins.gain_margin, 2.5 - 1e-6);
  EXPECT_LE(r.rms_after, r.rms_before);
  // the start sits on the boundary by construction
  EXPECT_NEAR(r.start_margins.at(0).transformation.margins.gain_margin, 2.5, 1e-6);
}

TEST(PiTuning, BadOptionsAreRefused) {
  const md::Rig rig = md::resolve_rig("mass");
  op::SimulationTuningOptions o;
  EXPECT_THROW(op::tune_by_simulation(rig, o), std::invalid_argument);  // no schedules
  o = options(rig, 2.5);
  o.max_evaluations = 0;
  EXPECT_THROW(op::tune_by_simulation(rig, o), std::invalid_argument);
  o.max_evaluations = 5;
  o.min_gain_margin = 0;
  EXPECT_THROW(op::tune_by_simulation(rig, o), std::invalid_argument);
}

TEST(PiTuning, DefaultTestMotionsOfTheTranslationalRigs) {
  for (const char* name : {"mass", "bias-spring", "differential"}) {
    const md::Rig rig = md::resolve_rig(name);
    const std::vector<op::NamedMotion> m = op::default_test_motions(rig);
    ASSERT_EQ(m.size(), 2u) << name;
    EXPECT_EQ(m[0].name, "sinusoid");
    EXPECT_EQ(m[1].name, "sawtooth");
    const double rest = op::rest_outputs_si(rig).at(0);
    const double offset = rig.type == md::RigType::differential ? rest : rest - 2e-3;
    for (const op::NamedMotion& n : m) {
      ASSERT_EQ(n.motion.outputs_si.size(), 1u);
      EXPECT_EQ(n.motion.time_s.size(), 601u);  // 30 s at 20 Hz, both ends
      double lo = 1e9, hi = -1e9;
      for (double v : n.motion.outputs_si[0]) {
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
      EXPECT_NEAR(hi, offset + 1.5e-3, 1e-9) << name;
      EXPECT_NEAR(lo, offset - 1.5e-3, 1e-9) << name;
    }
  }
}

}  // namespace
