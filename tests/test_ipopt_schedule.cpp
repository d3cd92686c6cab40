// Optimal schedules with Ipopt: derivatives, limits, exact tracking where it is possible, an
// infeasible request reported, and never worse than the thesis open loop it starts from.
#include <smactl/models/plant.hpp>
#include <smactl/optimizer/ipopt_schedule.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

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

TEST(IpoptSchedule, GradientMatchesFiniteDifferences) {
  const md::Rig r = model("mass");
  const double err = ipopt_gradient_check(r, sine(r, 6e-3, 1.5e-3, 10, 10));
  std::printf("[ ipopt ] gradient vs central differences: max relative error %.3g\n", err);
  EXPECT_GE(err, 0.0);
  EXPECT_LT(err, 1e-5);
  const md::Rig d = model("differential");
  EXPECT_LT(ipopt_gradient_check(d, sine(d, 3.5e-3, 1.5e-3, 10, 10)), 1e-5);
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
}

TEST(IpoptSchedule, FollowsAFollowableTrajectory) {
  // a slow sinusoid the model can follow: the result is within the LVDT resolution (6 um)
  md::Rig r = model("mass");
  r.limits.max_current_A = 10;
  IpoptOptions o;
  o.max_outer_iterations = 2;
  const IpoptResult res = ipopt_schedule(r, sine(r, 6e-3, 1.5e-3, 200, 100), o);
  std::printf("[ ipopt ] slow sinusoid: predicted max |error| %.3g mm\n", res.predicted_max_abs);
  EXPECT_LT(res.predicted_max_abs, 0.006);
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

TEST(IpoptSchedule, RefusesTheBeamForNow) {
  const md::Rig r = model("beam");
  EXPECT_THROW(ipopt_schedule(r, sine(r, 0.0, 0.2, 10, 5)), std::invalid_argument);
}

}  // namespace
}  // namespace smactl::optimizer
