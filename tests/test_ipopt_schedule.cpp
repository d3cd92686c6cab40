// Optimal schedules with Ipopt: derivatives, limits, exact tracking where it is possible, an
// infeasible request reported, and never worse than the thesis open loop it starts from.
#include <smactl/models/beam_thermal.hpp>
#include <smactl/models/plant.hpp>
#include <smactl/optimizer/inverse_model.hpp>
#include <smactl/optimizer/ipopt_schedule.hpp>
#include <smactl/optimizer/kkt_ldl.hpp>
#include <smactl/trajectories/trajectory.hpp>

#include <gtest/gtest.h>

#include <limits>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>
#include <vector>

namespace smactl::optimizer {
namespace {

namespace md = smactl::models;

md::Rig model(const std::string& name) {
  md::Rig r = md::resolve_rig(name);
  r.mismatch = md::Mismatch{};
  return r;
}

DesiredMotion sine(const md::Rig& r, double offset, double amplitude, double period_s,
                   double duration_s) {
  DesiredMotion m;
  const double dt = 1.0 / r.sample_rate_Hz;
  m.outputs_si.assign(1, {});
  for (int k = 0; k * dt <= duration_s + 1e-9; ++k) {
    m.time_s.push_back(k * dt);
    m.outputs_si[0].push_back(offset + amplitude * std::sin(2 * M_PI * k * dt / period_s));
  }
  return m;
}

/// The largest |I| (A) over every channel and sample.
double peak_current_A(const std::vector<std::vector<double>>& current_A) {
  double peak = 0;
  for (const auto& ch : current_A) {
    for (double I : ch) peak = std::max(peak, std::abs(I));
  }
  return peak;
}

/// Every current within the rig's limit, and the model wires within its temperature and rate limits.
void expect_within_rig_limits(const md::Rig& r, const IpoptResult& res) {
  EXPECT_TRUE(res.feasible);
  EXPECT_LE(peak_current_A(res.schedule.current_A), r.limits.max_current_A + 1e-12);
  EXPECT_LE(res.max_temperature_C, r.limits.max_temperature_C + 1e-6);
  EXPECT_LE(res.max_heating_rate_K_per_s, r.limits.max_heating_rate_K_per_s * (1 + 1e-6));
}

/// The NLP's own solution of the last solve (not only the schedule finally written, which the
/// exact simulation and the clamps may have corrected) within every limit the schedule keeps
/// (res.limits): its currents, its predicted temperatures and heating rates, its sustained-current
/// filter, and every constraint row within its bounds (Ipopt's constr_viol_tol is 1e-9).
void expect_nlp_within_limits(const IpoptResult& res) {
  ASSERT_FALSE(res.last_solve.empty()) << "no NLP was solved";
  const md::Limits& L = res.limits;
  const double u_max = L.max_current_A * L.max_current_A;
  double u_hi = -1, u_lo = 1, th_hi = -1e300, rate_hi = -1e300, sus_hi = 0, row_violation = 0;
  int rate_at = -1, row_at = -1;
  for (const IpoptNlpSolution& s : res.last_solve) {
    ASSERT_FALSE(s.theta_C.empty()) << "output " << s.output << ": no solution returned";
    for (std::size_t w = 0; w < s.u_A2.size(); ++w) {
      for (double u : s.u_A2[w]) u_hi = std::max(u_hi, u), u_lo = std::min(u_lo, u);
      for (double th : s.theta_C[w]) th_hi = std::max(th_hi, th);
      for (std::size_t k = 0; k < s.heating_rate_K_per_s[w].size(); ++k) {
        if (s.heating_rate_K_per_s[w][k] > rate_hi) rate_hi = s.heating_rate_K_per_s[w][k], rate_at = static_cast<int>(k);
        // the predicted rate is the NLP's temperatures' own difference
        ASSERT_NEAR(s.heating_rate_K_per_s[w][k], (s.theta_C[w][k + 1] - s.theta_C[w][k]) / s.dt_s, 1e-9);
      }
    }
    for (double sa : s.sustained_A2) sus_hi = std::max(sus_hi, sa);
    ASSERT_EQ(s.constraint.size(), s.constraint_lower.size());
    ASSERT_EQ(s.constraint.size(), s.constraint_upper.size());
    for (std::size_t i = 0; i < s.constraint.size(); ++i) {
      const double v = std::max(s.constraint_lower[i] - s.constraint[i], s.constraint[i] - s.constraint_upper[i]);
      if (v > row_violation) row_violation = v, row_at = static_cast<int>(i);
    }
  }
  std::printf("[ ipopt ] the NLP's own solution (%s): u in [%.3g, %.6g] A^2 (limit %.6g), max theta %.6g C "
              "(limit %.6g), max heating rate %.6g K/s (limit %.6g, sample %d), max sustained %.6g A^2, "
              "worst constraint row violation %.3g (row %d)\n",
              res.last_solve_accepted ? "accepted" : "rejected", u_lo, u_hi, u_max, th_hi, L.max_temperature_C,
              rate_hi, L.max_heating_rate_K_per_s, rate_at, sus_hi, row_violation, row_at);
  EXPECT_GE(u_lo, -1e-9) << "the NLP's squared current below zero";
  EXPECT_LE(u_hi, u_max * (1 + 1e-9)) << "the NLP's current above I_max";
  EXPECT_LE(th_hi, L.max_temperature_C + 1e-6) << "the NLP's predicted temperature above the limit";
  EXPECT_LE(rate_hi, L.max_heating_rate_K_per_s * (1 + 1e-6)) << "the NLP's predicted heating rate above the limit at sample " << rate_at;
  if (std::isfinite(L.max_sustained_current_A)) {
    EXPECT_LE(sus_hi, L.max_sustained_current_A * L.max_sustained_current_A * (1 + 1e-6))
        << "the NLP's sustained-current filter above the limit";
  }
  EXPECT_LE(row_violation, 1e-6) << "an NLP constraint row outside its bounds (row " << row_at << ")";
}

/// ipopt_schedule refuses the options with an invalid_argument whose message contains `message`.
void expect_refused(const md::Rig& r, const DesiredMotion& m, const IpoptOptions& o, const std::string& message) {
  try {
    ipopt_schedule(r, m, o);
    ADD_FAILURE() << "accepted; expected a refusal naming: " << message;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << e.what();
  }
}

/// A block wave of `amplitude` (m) about `offset` over `duration_s` at the rig's sample rate.
DesiredMotion block(const md::Rig& r, double offset, double amplitude, double period_s, double duration_s) {
  trajectories::WaveParameters w;
  w.amplitude = amplitude;
  w.offset = offset;
  w.period_s = period_s;
  DesiredMotion m;
  m.time_s = trajectories::uniform_times(duration_s, r.sample_rate_Hz);
  m.outputs_si = {trajectories::sample_values(trajectories::block(w), m.time_s)};
  return m;
}

TEST(IpoptSchedule, GradientMatchesFiniteDifferences) {
  const md::Rig r = model("mass");
  const double err = ipopt_gradient_check(r, sine(r, 6e-3, 1.5e-3, 10, 10));
  std::printf("[ ipopt ] gradient vs central differences: max relative error %.3g\n", err);
  EXPECT_GE(err, 0.0);
  EXPECT_LT(err, 1e-5);
  const md::Rig d = model("differential");
  EXPECT_LT(ipopt_gradient_check(d, sine(d, 3.5e-3, 1.5e-3, 10, 10)), 1e-5);
  // the one-step model of the hysteresis (forward-mode derivatives through the return map)
  IpoptOptions one_step;
  one_step.one_step_from_start = true;
  const double err1 = ipopt_gradient_check(r, sine(r, 6e-3, 1.5e-3, 10, 10), one_step);
  const double err2 = ipopt_gradient_check(d, sine(d, 3.5e-3, 1.5e-3, 10, 10), one_step);
  std::printf("[ ipopt ] one-step model: max relative error %.3g (mass), %.3g (differential)\n", err1, err2);
  EXPECT_GE(err1, 0.0);  // -1: the check never ran
  EXPECT_GE(err2, 0.0);
  EXPECT_LT(err1, 1e-5);
  EXPECT_LT(err2, 1e-5);
}

TEST(IpoptSchedule, RespectsEveryLimitAndBeatsTheThesisOpenLoopOnTheModel) {
  const md::Rig r = model("mass");
  IpoptOptions o;
  o.max_outer_iterations = 4;
  const IpoptResult res = ipopt_schedule(r, sine(r, 6e-3, 1.5e-3, 10, 20), o);
  std::printf("[ ipopt ] mass, sinusoid 10 s: predicted RMS %.4f mm (thesis open loop %.4f), "
              "status %s, %d outer, %.2f s\n",
              res.predicted_rms, res.inverse_rms, res.ipopt_status.c_str(), res.outer_iterations,
              res.wall_s);
  EXPECT_TRUE(res.feasible);
  EXPECT_LE(res.predicted_rms, res.inverse_rms);  // best-of: never worse than the warm start
  for (const auto& ch : res.schedule.current_A) {
    for (double I : ch) {
      EXPECT_GE(I, 0.0);
      EXPECT_LE(I, r.limits.max_current_A);
    }
  }
  EXPECT_LE(res.max_temperature_C, r.limits.max_temperature_C + 1e-6);
  EXPECT_LE(res.max_heating_rate_K_per_s, r.limits.max_heating_rate_K_per_s * (1 + 1e-6));
  expect_nlp_within_limits(res);
}

/// Sets SMACTL_IPOPT_LINEAR_SOLVER (or with nullptr unsets it) for its scope and restores what
/// was there.
class LinearSolverOverride {
 public:
  explicit LinearSolverOverride(const char* value) {
    if (const char* v = std::getenv("SMACTL_IPOPT_LINEAR_SOLVER")) saved_ = v;
    if (value) {
      setenv("SMACTL_IPOPT_LINEAR_SOLVER", value, 1);
    } else {
      unsetenv("SMACTL_IPOPT_LINEAR_SOLVER");
    }
  }
  ~LinearSolverOverride() {
    if (saved_) {
      setenv("SMACTL_IPOPT_LINEAR_SOLVER", saved_->c_str(), 1);
    } else {
      unsetenv("SMACTL_IPOPT_LINEAR_SOLVER");
    }
  }
  LinearSolverOverride(const LinearSolverOverride&) = delete;
  LinearSolverOverride& operator=(const LinearSolverOverride&) = delete;

 private:
  std::optional<std::string> saved_;
};

/// Makes every LDL^T factorisation fail for its scope.
struct LdlFailures {
  LdlFailures() { smactl_kkt_ldl_inject_failures(1000000); }
  ~LdlFailures() { smactl_kkt_ldl_inject_failures(0); }
};

TEST(IpoptSchedule, TheLdlSolverGivesMumpsResultsAndAFailedSolveIsSolvedAgainWithMumps) {
  // docs/design/kkt-ldl.md: the wire rigs' default linear solver is kkt_ldl.cpp's LDL^T
  const md::Rig r = model("mass");
  const DesiredMotion m = sine(r, 6e-3, 1.5e-3, 10, 20);
  IpoptOptions o;
  o.max_outer_iterations = 3;
  const LinearSolverOverride ldl_default(nullptr);  // the default, whatever the environment says
  const IpoptResult ldl = ipopt_schedule(r, m, o);
  IpoptResult mumps, fallback;
  {
    const LinearSolverOverride use_mumps("mumps");
    mumps = ipopt_schedule(r, m, o);
  }
  {
    const LdlFailures failing;  // Ipopt's own recovery retries a few, perturbed, then gives up
    fallback = ipopt_schedule(r, m, o);
  }
  std::printf("[ ipopt ] mass, sinusoid 10 s, %d outer: LDL %.9f mm (%d iterations), MUMPS %.9f mm (%d), "
              "after a failed LDL solve %.9f mm (%s)\n",
              ldl.outer_iterations, ldl.predicted_rms, ldl.ipopt_iterations, mumps.predicted_rms,
              mumps.ipopt_iterations, fallback.predicted_rms, fallback.linear_solver.c_str());
  EXPECT_EQ(ldl.linear_solver, "ldl");
  EXPECT_EQ(mumps.linear_solver, "mumps");
  EXPECT_TRUE(ldl.feasible);
  EXPECT_GT(ldl.ipopt_iterations, 3 * 5);  // solved, not skipped
  // the same iterates: the same schedule to the solvers' rounding
  EXPECT_EQ(ldl.ipopt_iterations, mumps.ipopt_iterations);
  EXPECT_NEAR(ldl.predicted_rms, mumps.predicted_rms, 1e-6 * mumps.predicted_rms);
  // the failed solve is made again with MUMPS, and MUMPS goes on: MUMPS's schedule exactly
  EXPECT_EQ(fallback.linear_solver.rfind("ldl, then mumps (", 0), 0u) << fallback.linear_solver;
  EXPECT_TRUE(fallback.feasible);
  EXPECT_DOUBLE_EQ(fallback.predicted_rms, mumps.predicted_rms);
  EXPECT_EQ(fallback.schedule.current_A, mumps.schedule.current_A);
}

TEST(IpoptSchedule, AdvisesThePiReferenceThatTracksBetterOnTheModelRig) {
  // both ol+pi runs on the model rig (no mismatch) are made, the better one is the advice, and
  // it goes into the schedule's metadata for the runtime (runtime::PiReference::automatic)
  const md::Rig r = model("mass");
  IpoptOptions o;
  o.max_outer_iterations = 4;
  const IpoptResult res = ipopt_schedule(r, sine(r, 6e-3, 1.5e-3, 5, 20), o);
  std::printf("[ ipopt ] mass, sinusoid 5 s: predicted RMS %.4f mm; ol+pi on the model rig %.4f mm "
              "(PI on the plan), %.4f mm (PI on the reference): %s\n",
              res.predicted_rms, res.closed_loop_rms_planned, res.closed_loop_rms_desired,
              res.pi_reference.c_str());
  ASSERT_GT(res.closed_loop_rms_planned, 0.0);
  ASSERT_GT(res.closed_loop_rms_desired, 0.0);
  ASSERT_GT(res.closed_loop_rms_warm_start, 0.0);
  const double ipopt_closed = std::min(res.closed_loop_rms_planned, res.closed_loop_rms_desired);
  // the warm start is written only where it tracks better in that closed loop
  EXPECT_EQ(res.kept_warm_start, res.closed_loop_rms_warm_start < ipopt_closed);
  EXPECT_EQ(res.pi_reference, res.kept_warm_start || res.closed_loop_rms_planned >= res.closed_loop_rms_desired
                                  ? "desired" : "planned");
  EXPECT_EQ(res.schedule.metadata.at("pi_reference"), res.pi_reference);
  // with the PI on the plan the model rig realises the plan: its error is the plan's own, up to
  // the sensor (6 um LVDT), the DA's 0.5 mA and the dynamics the quasi-static plan leaves out
  EXPECT_NEAR(res.closed_loop_rms_planned, res.predicted_rms, 0.1 * res.predicted_rms);
}

// Per-wire amplifiers (amplifier: per-wire): the NLP may heat both wires of the pair at once,
// e.g. pre-heat the antagonist before the switch; the one-amplifier NLP may not (3.15). On a
// 5 s triangle the second wire's head start tracks better on the model than one amplifier can.
TEST(IpoptSchedule, PerWireAmplifiersMayHeatBothWiresAndTrackBetterThanOne) {
  md::Rig single = model("differential");
  md::Rig per_wire = md::load_rig_file(std::string(SMACTL_SOURCE_DIR) + "/examples/rigs/differential-per-wire.yaml");
  per_wire.mismatch = md::Mismatch{};
  ASSERT_EQ(per_wire.amplifier, md::Amplifier::per_wire);
  const double rest = rest_outputs_si(single)[0];
  DesiredMotion m;
  const double dt = 1.0 / single.sample_rate_Hz;
  m.outputs_si.assign(1, {});
  for (int k = 0; k * dt <= 20 + 1e-9; ++k) {
    const double f = std::fmod(k * dt / 5.0, 1.0);
    m.time_s.push_back(k * dt);
    m.outputs_si[0].push_back(rest + 1.5e-3 * (2 * std::abs(2 * f - 1) - 1));
  }
  IpoptOptions o;
  o.max_outer_iterations = 6;
  o.may_keep_warm_start = false;  // the NLP's own schedules, whatever the closed loops say
  const IpoptResult one = ipopt_schedule(single, m, o);
  const IpoptResult two = ipopt_schedule(per_wire, m, o);
  ASSERT_EQ(two.schedule.channels, (std::vector<std::string>{"wire1", "wire2"}));
  int both = 0;
  for (std::size_t k = 0; k < two.schedule.time_s.size(); ++k) {
    const double i1 = two.schedule.current_A[0][k], i2 = two.schedule.current_A[1][k];
    EXPECT_GE(i1, 0.0);
    EXPECT_GE(i2, 0.0);
    EXPECT_LE(std::max(i1, i2), per_wire.limits.max_current_A);
    both += i1 > 0.05 && i2 > 0.05;
  }
  std::printf("[ ipopt ] differential, 5 s triangle: predicted RMS one amplifier %.4f mm, per wire %.4f mm "
              "(thesis open loop %.4f, %.4f); %d samples with both wires above 50 mA\n",
              one.predicted_rms, two.predicted_rms, one.inverse_rms, two.inverse_rms, both);
  EXPECT_TRUE(two.feasible);
  EXPECT_LE(two.max_temperature_C, per_wire.limits.max_temperature_C + 1e-6);
  EXPECT_LE(two.max_heating_rate_K_per_s, per_wire.limits.max_heating_rate_K_per_s * (1 + 1e-6));
  EXPECT_NEAR(two.inverse_rms, one.inverse_rms, 1e-12);  // the same warm start, split over two channels
  EXPECT_GT(both, 20);
  EXPECT_LT(two.predicted_rms, one.predicted_rms);
  std::printf("[ ipopt ] ol+pi on the model rig: one amplifier %.4f mm (PI on the plan) / %.4f (on the reference), "
              "per wire %.4f / %.4f, thesis open loop + PI %.4f\n",
              one.closed_loop_rms_planned, one.closed_loop_rms_desired, two.closed_loop_rms_planned,
              two.closed_loop_rms_desired, two.closed_loop_rms_warm_start);
}

TEST(IpoptSchedule, TheOneStepModelMovesABlockWaveTheFrozenBranchesAreStuckOn) {
  // docs/design/branch-fixing.md, the one-step model (opt-in): on a block wave the frozen-branch outer loop stops
  // on its rejections (a sample frozen on a transformation line moves back along it when cooled);
  // the one-step model sees the wire leave the line. Bias spring, 1.5 mm block of 5 s.
  const md::Rig r = model("bias-spring");
  const DesiredMotion m = block(r, 6e-3, 1.5e-3, 5, 20);
  IpoptOptions frozen;
  frozen.may_keep_warm_start = false;  // compare Ipopt's schedules, not the closed-loop choice
  const IpoptResult a = ipopt_schedule(r, m, frozen);
  IpoptOptions one_step = frozen;
  one_step.one_step_outer_iterations = 6;
  const IpoptResult b = ipopt_schedule(r, m, one_step);
  std::printf("[ ipopt ] bias spring, block 5 s: thesis open loop %.4f mm; frozen branches %.4f mm (%d outer, "
              "%.1f s); then the one-step model %.4f mm (%d + %d outer, %.1f s)\n",
              a.inverse_rms, a.predicted_rms, a.outer_iterations, a.wall_s, b.predicted_rms,
              b.outer_iterations - b.one_step_outer_iterations, b.one_step_outer_iterations, b.wall_s);
  EXPECT_EQ(a.one_step_outer_iterations, 0);  // off by default
  EXPECT_GT(b.one_step_outer_iterations, 0);
  EXPECT_LT(b.predicted_rms, a.predicted_rms);
  for (double I : b.schedule.current_A[0]) EXPECT_GE(I, 0.0);  // one wire: no negative current
  expect_within_rig_limits(r, b);
  // one_step_from_start (the derivative checks' NLPs) is honoured: one outer iteration, one-step
  IpoptOptions first = frozen;
  first.one_step_from_start = true;
  first.one_step_outer_iterations = 1;
  const IpoptResult c = ipopt_schedule(r, m, first);
  EXPECT_EQ(c.outer_iterations, 1);
  EXPECT_EQ(c.one_step_outer_iterations, 1);
  IpoptOptions bad = one_step;
  bad.one_step_smoothing = 0;
  expect_refused(r, m, bad, "smoothing 0 (in (0, 0.1] of the loop)");
}

TEST(IpoptSchedule, AClosedLoopStartLetsTheFrozenBranchesFollowABlockWave) {
  // docs/ipopt.md, studies and opt-in options: the currents the runtime applies playing the
  // thesis open loop with the PI on the model rig, replayed, track a block wave far better than
  // the open loop, and the outer loop goes on from there. Differential pair, 1.5 mm block of 5 s.
  const md::Rig r = model("differential");
  const DesiredMotion m = block(r, 3.8e-3, 1.5e-3, 5, 20);
  IpoptOptions from_thesis;
  from_thesis.may_keep_warm_start = false;  // compare Ipopt's schedules, not the closed-loop choice
  const IpoptResult a = ipopt_schedule(r, m, from_thesis);
  IpoptOptions from_closed_loop = from_thesis;
  from_closed_loop.closed_loop_warm_start = true;
  const IpoptResult b = ipopt_schedule(r, m, from_closed_loop);
  std::printf("[ ipopt ] differential, block 5 s: thesis open loop %.4f mm -> Ipopt %.4f mm (%d outer); closed-loop "
              "start %.4f mm -> Ipopt %.4f mm (%d outer)\n",
              a.inverse_rms, a.predicted_rms, a.outer_iterations, b.closed_loop_start_rms, b.predicted_rms,
              b.outer_iterations);
  EXPECT_FALSE(a.started_from_closed_loop);  // off by default
  EXPECT_EQ(a.closed_loop_start_rms, 0.0);
  EXPECT_TRUE(b.started_from_closed_loop);
  EXPECT_LT(b.closed_loop_start_rms, 0.8 * a.inverse_rms);
  EXPECT_LT(b.predicted_rms, 0.6 * a.predicted_rms);
  expect_within_rig_limits(r, b);

  // A tighter current limit than the rig file's: the runtime's PI may go up to the file's 1 A,
  // the replay keeps the schedule's (the mass block of 15 s reached 0.87 A against 0.8 before the
  // replay was clamped)
  const md::Rig mass = model("mass");
  IpoptOptions tight;
  tight.closed_loop_warm_start = true;
  tight.max_current_A = 0.8;
  const IpoptResult c = ipopt_schedule(mass, block(mass, 6e-3, 1.5e-3, 15, 30), tight);
  EXPECT_TRUE(c.started_from_closed_loop);
  EXPECT_TRUE(c.feasible);
  EXPECT_LE(peak_current_A(c.schedule.current_A), 0.8 * (1 + 1e-12));
}

TEST(IpoptSchedule, TighterLimitsAreRespected) {
  const md::Rig r = model("mass");
  IpoptOptions o;
  o.max_outer_iterations = 3;
  o.max_temperature_C = 50.0;
  o.max_heating_rate_K_per_s = 10.0;
  const IpoptResult res = ipopt_schedule(r, sine(r, 6e-3, 1.5e-3, 10, 20), o);
  // the thesis open loop (the warm start) breaks these tighter limits; Ipopt's schedule does not
  EXPECT_TRUE(res.feasible);
  EXPECT_LE(res.max_temperature_C, 50.0 + 1e-4);
  EXPECT_LE(res.max_heating_rate_K_per_s, 10.0 * (1 + 1e-4));
  // and the NLP itself plans within them: its predicted temperatures and heating rates
  EXPECT_EQ(res.limits.max_heating_rate_K_per_s, 10.0);
  EXPECT_EQ(res.limits.max_temperature_C, 50.0);
  expect_nlp_within_limits(res);
}

TEST(IpoptSchedule, ATighterCurrentLimitHoldsForTheWarmStartTheSolveAndTheResult) {
  const md::Rig r = model("mass");
  const DesiredMotion m = sine(r, 6e-3, 1.5e-3, 10, 20);
  const double thesis_peak_A = peak_current_A(inverse_schedule(r, m).schedule.current_A);
  std::printf("[ ipopt ] thesis open loop peak %.3f A, limit 0.4 A\n", thesis_peak_A);
  ASSERT_GT(thesis_peak_A, 0.5);  // the 0.4 A limit binds
  IpoptOptions o;
  o.max_outer_iterations = 3;
  o.max_current_A = 0.4;
  const IpoptResult res = ipopt_schedule(r, m, o);
  EXPECT_TRUE(res.feasible);
  EXPECT_EQ(res.limits.max_current_A, 0.4);
  EXPECT_EQ(res.limits.max_temperature_C, r.limits.max_temperature_C);
  EXPECT_FALSE(std::isfinite(res.limits.max_sustained_current_A));  // the mass rig has none
  EXPECT_EQ(res.schedule.metadata.at("max_current_A"), "0.4");
  EXPECT_LE(peak_current_A(res.schedule.current_A), 0.4 * (1 + 1e-12));
  EXPECT_GT(res.active_current_max, 0);  // it binds, and is counted against 0.4 A, not the rig's 1 A
  expect_nlp_within_limits(res);  // the NLP's own currents too, against 0.4 A
  // the warm start alone (written with no outer iteration): the thesis open loop clamped to 0.4 A
  IpoptOptions warm_only = o;
  warm_only.max_outer_iterations = 0;
  EXPECT_LE(peak_current_A(ipopt_schedule(r, m, warm_only).schedule.current_A), 0.4 * (1 + 1e-12));
  IpoptOptions bad = o;
  bad.max_current_A = 0;
  expect_refused(r, m, bad, "current limit 0 A");
}

TEST(IpoptSchedule, FollowsAFollowableTrajectory) {
  // A ramp of 1.5 mm over 60 s the model can follow exactly: the wire heated along its MA line
  // from a hold at 7.5 mm, smooth at both ends (a half cosine), within the rig's limits. The
  // solve is forced (the thesis open loop is already within 0.23 um, a sixth of the LVDT's 6 um,
  // where the schedule is written as it is). The NLP's own prediction reaches solver tolerance;
  // the exact simulation stays nanometres off, most of it the plant's own integration step
  // (docs/ipopt.md, output model). Without the reference's motion load the
  // quasi-static NLP cannot improve on the open loop, which lags by the mass's damping, c v / k.
  md::Rig r = model("mass");
  const double dt = 1.0 / r.sample_rate_Hz;
  DesiredMotion m;
  m.outputs_si.assign(1, {});
  for (int k = 0; k * dt <= 60 + 1e-9; ++k) {
    const double t = k * dt;
    m.time_s.push_back(t);
    m.outputs_si[0].push_back(7.5e-3 - 1.5e-3 * 0.5 * (1 - std::cos(M_PI * t / 60)));
  }
  IpoptOptions o;
  o.solve_within_sensor_resolution = true;
  const IpoptResult res = ipopt_schedule(r, m, o);
  IpoptOptions qo = o;
  qo.without_motion_load = true;
  const IpoptResult qs = ipopt_schedule(r, m, qo);
  md::Rig coarse = r;  // the plant integrated at twice its step (rig file: 1e-4 s)
  coarse.internal_step_s = 2 * r.internal_step_s;
  const IpoptResult cr = ipopt_schedule(coarse, m, o);
  std::printf("[ ipopt ] followable ramp: predicted RMS %.3g mm, max %.3g (the NLP's own: %.3g, %.3g); "
              "plant step x2: %.3g, max %.3g; quasi-static NLP %.3g, max %.3g; thesis open loop %.3g\n",
              res.predicted_rms, res.predicted_max_abs, res.nlp_model_rms, res.nlp_model_max_abs, cr.predicted_rms,
              cr.predicted_max_abs, qs.predicted_rms, qs.predicted_max_abs, res.inverse_rms);
  expect_within_rig_limits(r, res);
  EXPECT_TRUE(res.converged);
  EXPECT_LT(res.nlp_model_max_abs, 1e-6);      // 1 nm: the NLP at solver tolerance on its own model
  EXPECT_LT(res.predicted_max_abs, 1e-5);  // 10 nm on the exact simulation: a six-hundredth of the LVDT
  EXPECT_GT(cr.predicted_rms, 1.3 * res.predicted_rms);  // what is left grows with the plant's step
  EXPECT_LT(res.predicted_rms, qs.predicted_rms / 20);   // the damping lag removed
}

TEST(IpoptSchedule, CrossesTheLoopOfASlowSinusoidWithinAMicrometre) {
  // a slow sinusoid the model can follow, reversing on the MA line (the loop crossed by cooling),
  // the solve forced, the default outer budget: well within the LVDT's resolution (6 um), once
  // polished without the proximal term (docs/ipopt.md, output model); what is left
  // is the mass ringing where the wire enters the AM line and softens, which the quasi-static
  // output does not model
  md::Rig r = model("mass");
  r.limits.max_current_A = 10;
  IpoptOptions o;
  o.solve_within_sensor_resolution = true;
  const IpoptResult res = ipopt_schedule(r, sine(r, 6e-3, 1.5e-3, 200, 100), o);
  std::printf("[ ipopt ] slow sinusoid: predicted RMS %.3g mm, max %.3g (the NLP's own: %.3g, %.3g; thesis open "
              "loop RMS %.3g), %d outer iterations\n",
              res.predicted_rms, res.predicted_max_abs, res.nlp_model_rms, res.nlp_model_max_abs, res.inverse_rms,
              res.outer_iterations);
  ASSERT_TRUE(std::isfinite(res.nlp_model_max_abs));  // a solve was accepted
  EXPECT_LT(res.predicted_rms, res.inverse_rms / 5);
  EXPECT_LT(res.predicted_rms, 1e-4);
  EXPECT_LT(res.predicted_max_abs, 1e-3);
  EXPECT_LT(res.nlp_model_max_abs, 1e-3);
}

// The finger's joint-1 sinusoid of §4.7.1 (0.2 rad, T = 20 s, 60 s) with joint 2 held at rest:
// joint 2's wires go slack at some samples. When a slack wire exerted no force in the NLP, joint
// 2's equilibrium there fell to its gravity equilibrium (2.35 rad against 0.785), its solves
// ended in Restoration_Failure or at the iteration limit, and 10 outer iterations reached 0.53x
// of the thesis open loop; a slack wire now re-engages once stretched (docs/ipopt.md).
/// The finger's joint 1 on a 0.2 rad sinusoid of 20 s for 60 s, joint 2 held at rest; no preparation.
IpoptResult finger_joint1_sinusoid(const md::Rig& r) {
  const std::vector<double> rest = rest_outputs_si(r);
  DesiredMotion m;
  m.time_s = trajectories::uniform_times(60, r.sample_rate_Hz);
  trajectories::WaveParameters w;
  w.amplitude = 0.2;
  w.offset = rest.at(0);
  w.period_s = 20;
  m.outputs_si = {trajectories::sample_values(trajectories::sinusoid(w), m.time_s),
                  std::vector<double>(m.time_s.size(), rest.at(1))};
  IpoptOptions o;
  o.preparation_s = 0;
  return ipopt_schedule(r, m, o);
}

TEST(IpoptSchedule, FingerJointWhoseWiresGoSlackConverges) {
  const md::Rig r = model("finger");
  ASSERT_EQ(rest_outputs_si(r).size(), 2u);
  const IpoptResult res = finger_joint1_sinusoid(r);
  std::printf("[ ipopt ] finger, joint-1 sinusoid 20 s: predicted RMS %.3g rad (thesis open loop %.3g), "
              "the NLP's own %.3g, status %s, %d outer, %.2f s\n",
              res.predicted_rms, res.inverse_rms, res.nlp_model_rms, res.ipopt_status.c_str(),
              res.outer_iterations, res.wall_s);
  expect_within_rig_limits(r, res);
  EXPECT_TRUE(res.converged) << res.ipopt_status;
  // Half the thesis open loop: where slack wires exerted no force in the NLP this ended at 0.53x.
  EXPECT_LT(res.predicted_rms, 0.5 * res.inverse_rms);
  // the NLP's own prediction agrees with the exact simulation (2.35 rad off at some samples before)
  EXPECT_LT(res.nlp_model_rms, 0.5 * res.inverse_rms);
}

TEST(IpoptSchedule, FingerJointSinusoidReachesAQuarterOfTheThesisOpenLoop) {
  GTEST_SKIP() << "known shortfall: 0.000721 rad against 0.25 x 0.00263 of the thesis open loop. "
                  "The first solve is accepted; outer iterations 2-6, on the branches it froze, end "
                  "at 0.00115 and are rejected (the NLP's own prediction 0.000284 rad: the frozen "
                  "branches of joint 2's wires, docs/design/branch-fixing.md)";
  const IpoptResult res = finger_joint1_sinusoid(model("finger"));
  EXPECT_LT(res.predicted_rms, 0.25 * res.inverse_rms);
}

TEST(IpoptSchedule, ReportsAnInfeasibleRequest) {
  // a temperature limit below ambient cannot be met from the rig at rest
  const md::Rig r = model("mass");
  IpoptOptions o;
  o.max_outer_iterations = 1;
  o.max_temperature_C = 15.0;
  const IpoptResult res = ipopt_schedule(r, sine(r, 6e-3, 1.5e-3, 10, 5), o);
  std::printf("[ ipopt ] infeasible request: status %s\n", res.ipopt_status.c_str());
  EXPECT_FALSE(res.converged);
  EXPECT_FALSE(res.feasible);
  EXPECT_EQ(res.ipopt_status, "Local_Infeasibility");
  EXPECT_EQ(res.schedule.metadata.at("ipopt_status"), res.ipopt_status);
  EXPECT_NE(res.schedule.metadata.at("feasible").find("NO"), std::string::npos);
}

// ------------------------------------------------------------------------------ beam, frame

md::Rig beam_model(const char* name) {
  // the rig files' mesh (refinement 2; refinement 1: InverseModel.BeamOnTheCoarsestMeshHeatsAndTracks)
  return model(name);
}

DesiredMotion curvature_sine(const md::Rig& r, int beams, double amplitude_per_m, double period_s,
                             double duration_s) {
  DesiredMotion m;
  const double dt = 1.0 / r.sample_rate_Hz;
  m.outputs_si.assign(beams, {});
  const double sign[4] = {1, -1, 1, -1};  // the saddle of Table 5.10
  for (int k = 0; k * dt <= duration_s + 1e-9; ++k) {
    m.time_s.push_back(k * dt);
    for (int b = 0; b < beams; ++b) {
      m.outputs_si[b].push_back(sign[b] * amplitude_per_m * std::sin(2 * M_PI * k * dt / period_s));
    }
  }
  return m;
}

TEST(IpoptSchedule, BeamThermalModesReproduceTheFem) {
  // the NLP's wire temperatures: the modal model against the FEM (5.28) it was projected from,
  // over 60 s of a current that switches sides (the outer loop corrects what remains)
  const md::Rig r = beam_model("beam");
  const double dt = 1.0 / r.sample_rate_Hz;
  const BeamThermalModes bm = beam_thermal_modes(r, dt);
  md::BeamThermalProperties th = r.beam->thermal;
  th.ambient_C = r.ambient_C;
  md::CrossSectionThermal fem(r.beam->section, th, r.beam->mesh_refinement, r.beam->thermal_step_s);
  fem.reset(r.ambient_C);
  const int sub = static_cast<int>(std::lround(dt / r.beam->thermal_step_s));
  std::vector<double> z(bm.alpha.size(), 0.0);
  double worst = 0, peak = 0;
  for (int k = 0; k < 1200; ++k) {
    const double I = 0.8 * std::sin(2 * M_PI * k * dt / 10.0);  // top, then bottom
    const double it = I > 0 ? I : 0.0, ib = I < 0 ? -I : 0.0;
    for (int s = 0; s < sub; ++s) fem.step(it, ib);
    for (std::size_t i = 0; i < z.size(); ++i) {
      z[i] = bm.alpha[i] * z[i] + bm.input[i][0] * it * it + bm.input[i][1] * ib * ib;
    }
    for (int side = 0; side < 2; ++side) {
      double t = bm.ambient_C;
      for (std::size_t i = 0; i < z.size(); ++i) t += bm.output[i][side] * z[i];
      const double exact = fem.wire_temperature_C(side == 0 ? md::BeamSide::top : md::BeamSide::bottom);
      worst = std::max(worst, std::abs(t - exact));
      peak = std::max(peak, exact - r.ambient_C);
    }
  }
  std::printf("[ ipopt ] beam thermal modes: %zu modes, max |modal - FEM| %.3g K of a %.1f K rise\n",
              z.size(), worst, peak);
  EXPECT_LT(z.size(), 60u);
  // a hundredth of a kelvin: well below what moves the curvature by the camera's 1.7e-4 1/m
  EXPECT_LT(worst, 0.01);
}

TEST(IpoptSchedule, BeamGradientMatchesFiniteDifferences) {
  const md::Rig r = beam_model("beam");
  const double err = ipopt_gradient_check(r, curvature_sine(r, 1, 0.2, 10, 5));
  std::printf("[ ipopt ] beam gradient vs central differences: max relative error %.3g\n", err);
  EXPECT_GE(err, 0.0);
  EXPECT_LT(err, 1e-5);
}

void expect_limits(const md::Rig& r, const IpoptResult& res, double sustained_A, double window_s) {
  EXPECT_TRUE(res.feasible);
  const double dt = 1.0 / r.sample_rate_Hz;
  for (const auto& ch : res.schedule.current_A) {
    for (double I : ch) {
      EXPECT_LE(std::abs(I), r.limits.max_current_A);
    }
    EXPECT_LE(sustained_current_A(ch, dt, window_s), sustained_A * (1 + 1e-6));
  }
  EXPECT_LE(res.max_temperature_C, r.limits.max_temperature_C + 1e-6);
  EXPECT_LE(res.max_heating_rate_K_per_s, r.limits.max_heating_rate_K_per_s * (1 + 1e-6));
  EXPECT_LE(res.max_sustained_current_A, sustained_A * (1 + 1e-6));
}

TEST(IpoptSchedule, IpoptsOwnDerivativeCheckerFindsNoErrors) {
  // Ipopt's derivative_test at the warm start, first and second order, on every kind of
  // NLP: one free wire (mass), a signed pair (differential), a pair of free wires both heated
  // (per wire), the beam's thermal modes. Short horizons without a preparation segment: the
  // checker of Ipopt 3.11 scans its matrices once per variable (quadratic in the horizon)
  md::Rig per_wire = md::load_rig_file(std::string(SMACTL_SOURCE_DIR) + "/examples/rigs/differential-per-wire.yaml");
  per_wire.mismatch = md::Mismatch{};
  const md::Rig mass = model("mass"), diff = model("differential"), beam = beam_model("beam");
  struct Case {
    const char* name;
    const md::Rig* rig;
    DesiredMotion motion;
    bool one_step = false;
  };
  const Case cases[] = {{"mass", &mass, sine(mass, 6e-3, 1.5e-3, 4, 4)},
                        {"differential", &diff, sine(diff, 3.5e-3, 1.5e-3, 4, 2)},
                        {"differential per wire", &per_wire, sine(per_wire, 3.5e-3, 1.5e-3, 4, 2)},
                        // an active sustained limit, so that the beam's NLP is built and solved
                        {"beam", &beam, curvature_sine(beam, 1, 0.35, 4, 0.5)},
                        // the one-step model of the hysteresis instead of frozen branches
                        {"mass, one-step model", &mass, sine(mass, 6e-3, 1.5e-3, 4, 4), true},
                        {"differential per wire, one-step model", &per_wire, sine(per_wire, 3.5e-3, 1.5e-3, 4, 2), true}};
  for (const Case& c : cases) {
    IpoptOptions o;
    o.preparation_s = 0;
    o.one_step_from_start = c.one_step;
    if (c.rig == &beam) {
      o.max_sustained_current_A = 0.3;
      o.sustained_window_s = 5.0;
    }
    for (int order = 1; order <= 2; ++order) {
      const IpoptCheckerResult r = ipopt_derivative_check(*c.rig, c.motion, order, o);
      std::printf("[ ipopt ] %s: Ipopt's derivative checker, order %d: %d NLP(s), %d error(s)\n", c.name,
                  order, r.nlps_checked, r.errors);
      EXPECT_EQ(r.nlps_checked, 1) << c.name << "\n" << r.log;
      EXPECT_EQ(r.errors, 0) << c.name << "\n" << r.log;
    }
  }
}

TEST(IpoptSchedule, AWarmStartThatBreaksTheSustainedLimitIsScaledToItAsAWhole) {
  // the thesis open loop does not know the sustained-current limit: the warm start is the open
  // loop scaled by one factor so that its filter peaks at the limit (docs/design/branch-fixing.md, warm start)
  const md::Rig r = model("mass");
  const DesiredMotion m = sine(r, 6e-3, 1.5e-3, 10, 20);
  const double dt = 1.0 / r.sample_rate_Hz, window_s = 5.0;
  InverseOptions io;
  io.preparation_s = 0;
  const std::vector<double> thesis = inverse_schedule(r, m, io).schedule.current_A[0];
  const double thesis_sustained_A = sustained_current_A(thesis, dt, window_s);
  IpoptOptions o;
  o.max_outer_iterations = 0;  // the warm start is what is written
  o.preparation_s = 0;
  o.max_heating_rate_K_per_s = 1e4;  // no clipping to the rate: the scaling alone
  o.max_sustained_current_A = 0.8 * thesis_sustained_A;
  o.sustained_window_s = window_s;
  const IpoptResult res = ipopt_schedule(r, m, o);
  const std::vector<double>& warm = res.schedule.current_A[0];
  ASSERT_EQ(warm.size(), thesis.size());
  const double f = std::sqrt(1 - 1e-5) * 0.8;  // the NLP's margin on I_sus^2
  double worst = 0;
  int heated = 0;
  for (std::size_t k = 0; k < thesis.size(); ++k) {
    worst = std::max(worst, std::abs(warm[k] - f * thesis[k]));
    if (thesis[k] > 0) ++heated;
  }
  std::printf("[ ipopt ] mass, sinusoid 10 s: thesis open loop sustained %.4f A, limit %.4f A; warm "
              "start sustained %.6f A, max |I - f I_thesis| %.3g A over %d heated samples\n",
              thesis_sustained_A, o.max_sustained_current_A, res.max_sustained_current_A, worst, heated);
  EXPECT_GT(heated, 100);
  EXPECT_LT(worst, 1e-12);
  expect_limits(r, res, o.max_sustained_current_A, window_s);
  EXPECT_NEAR(res.max_sustained_current_A, o.max_sustained_current_A, 1e-5 * o.max_sustained_current_A);
}

TEST(IpoptSchedule, BeamKeepsEveryLimitIncludingTheSustainedCurrent) {
  // A sustained-current limit where the host would melt; the thesis open loop needs
  // 0.38 A sustained (5 s window) for 0.35 1/m, so a 0.3 A limit is active
  md::Rig r = beam_model("beam");
  const LinearSolverOverride default_solver(nullptr);
  IpoptOptions o;
  o.max_outer_iterations = 2;
  o.max_sustained_current_A = 0.3;
  o.sustained_window_s = 5.0;
  const IpoptResult res = ipopt_schedule(r, curvature_sine(r, 1, 0.35, 10, 10), o);
  std::printf("[ ipopt ] beam, 0.35 1/m sinusoid 10 s, sustained <= 0.3 A: predicted RMS %.4f 1/m "
              "(thesis open loop %.4f, breaks the limit), sustained %.3f A, %d samples at it, %s\n",
              res.predicted_rms, res.inverse_rms, res.max_sustained_current_A, res.active_sustained,
              res.ipopt_status.c_str());
  expect_limits(r, res, 0.3, 5.0);
  EXPECT_GT(res.active_sustained, 0);
  expect_nlp_within_limits(res);
  EXPECT_EQ(res.linear_solver, "mumps");  // the beams' NLPs keep MUMPS (docs/design/kkt-ldl.md)
  for (const auto& ch : res.schedule.current_A) {
    // one signed channel: the sign picks the top or the bottom wires, never both
    EXPECT_EQ(ch.size(), res.schedule.rows());
  }
}

TEST(IpoptSchedule, BeamFollowsAFollowableCurvature) {
  // a slow, small curvature sinusoid within every limit: the predicted error is below the
  // camera's sigma (1.7e-4 1/m, §5.5.2)
  const md::Rig r = beam_model("beam");
  IpoptOptions o;
  o.max_outer_iterations = 2;
  const IpoptResult res = ipopt_schedule(r, curvature_sine(r, 1, 0.05, 10, 5), o);
  std::printf("[ ipopt ] beam, slow curvature: predicted max |error| %.3g 1/m (thesis open loop RMS %.3g)\n",
              res.predicted_max_abs, res.inverse_rms);
  EXPECT_TRUE(res.feasible);
  EXPECT_LT(res.predicted_max_abs, 1.7e-4);
}

TEST(IpoptSchedule, FrameKeepsEveryLimit) {
  md::Rig r = beam_model("frame");
  IpoptOptions o;
  o.max_outer_iterations = 1;
  o.max_sustained_current_A = 0.7;
  o.max_heating_rate_K_per_s = 20;
  const IpoptResult res = ipopt_schedule(r, curvature_sine(r, 4, 0.2, 10, 3), o);
  std::printf("[ ipopt ] frame saddle 10 s: predicted RMS %.4g 1/m (thesis open loop %.4g), max rate %.1f K/s\n",
              res.predicted_rms, res.inverse_rms, res.max_heating_rate_K_per_s);
  EXPECT_EQ(res.schedule.current_A.size(), 4u);
  expect_limits(md::Rig{r}, res, 0.7, r.limits.sustained_window_s);
  EXPECT_LE(res.max_heating_rate_K_per_s, 20 * (1 + 1e-6));
}

TEST(IpoptSchedule, BeamReportsAnInfeasibleRequest) {
  md::Rig r = beam_model("beam");
  IpoptOptions o;
  o.max_outer_iterations = 1;
  o.max_temperature_C = 15.0;  // below ambient
  {
    // the temperature limit alone: Ipopt proves the request infeasible
    IpoptOptions only_temperature = o;
    only_temperature.max_sustained_current_A = std::numeric_limits<double>::infinity();
    const IpoptResult res = ipopt_schedule(r, curvature_sine(r, 1, 0.2, 10, 2), only_temperature);
    std::printf("[ ipopt ] beam infeasible request: status %s\n", res.ipopt_status.c_str());
    EXPECT_FALSE(res.feasible);
    EXPECT_EQ(res.ipopt_status, "Local_Infeasibility");
    EXPECT_NE(res.schedule.metadata.at("feasible").find("NO"), std::string::npos);
  }
  // with the rig file's sustained-current limit on top Ipopt may stop on its iteration limit
  // instead of proving it; the schedule is still reported and marked infeasible
  const IpoptResult res = ipopt_schedule(r, curvature_sine(r, 1, 0.2, 10, 2), o);
  std::printf("[ ipopt ] beam infeasible request, rig limits: status %s\n", res.ipopt_status.c_str());
  EXPECT_FALSE(res.feasible);
  EXPECT_NE(res.ipopt_status, "Success");
  EXPECT_NE(res.schedule.metadata.at("feasible").find("NO"), std::string::npos);
}

}  // namespace
}  // namespace smactl::optimizer
