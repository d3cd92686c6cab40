// The thesis open loop (inverse model, 2.52-2.66) on the model plants, and the runtime's PI law
// (3.6) with saturation and anti-windup.
#include <smactl/models/plant.hpp>
#include <smactl/optimizer/inverse_model.hpp>
#include <smactl/runtime/pi.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

namespace smactl::optimizer {
namespace {

namespace md = smactl::models;

/// A built-in rig without mismatch, noise, DA steps or a current limit ("without
/// mismatch, noise or limits").
md::Rig unlimited(const std::string& name) {
  md::Rig r = md::resolve_rig(name);
  r.mismatch = md::Mismatch{};
  r.limits.max_current_A = 10.0;
  r.da_resolution_A = 0;
  for (md::SensorParameters& s : r.sensors) s = {};
  return r;
}

DesiredMotion sine(const md::Rig& r, double offset, double amplitude, double period_s,
                   double duration_s, int output = 0) {
  DesiredMotion m;
  const double dt = 1.0 / r.sample_rate_Hz;
  const std::vector<double> rest = rest_outputs_si(r);
  m.outputs_si.assign(rest.size(), {});
  for (int k = 0; k * dt <= duration_s + 1e-9; ++k) {
    m.time_s.push_back(k * dt);
    for (std::size_t o = 0; o < rest.size(); ++o) {
      m.outputs_si[o].push_back(static_cast<int>(o) == output
                                    ? offset + amplitude * std::sin(2 * M_PI * k * dt / period_s)
                                    : rest[o]);
    }
  }
  return m;
}

/// max |ref - pred| of output o after the preparation segment, file units.
double worst_prediction_error(const InverseResult& r, std::size_t o = 0) {
  const trajectories::Schedule& s = r.schedule;
  double worst = 0;
  for (std::size_t k = 0; k < s.rows(); ++k) {
    if (s.time_s[k] - s.time_s[0] < r.preparation_s) continue;
    worst = std::max(worst, std::abs(s.ref[o][k] - s.pred[o][k]));
  }
  return worst;
}

TEST(InverseModel, OpenLoopAloneTracksASlowSinusoidToSensorResolution) {
  // On the simulated rig without mismatch, noise or limits, open loop alone tracks a
  // slow sinusoid to within sensor resolution. "Slow": the loop crossing at the lower reversal
  // needs the wire to cool by the loop's width at the passive rate (tau = 4 s, §3.2.2), so the
  // trajectory must barely move in those seconds: period 400 s.
  struct Case {
    const char* rig;
    double offset_mm;
    double resolution;  // file units: the sensor's quantisation step
  };
  for (const Case& c : {Case{"mass", 6.0, 0.006}, Case{"bias-spring", 6.5, 0.006},
                        Case{"differential", 3.5, 0.006}}) {
    const md::Rig r = unlimited(c.rig);
    const InverseResult res = inverse_schedule(r, sine(r, c.offset_mm * 1e-3, 1.5e-3, 400, 400));
    const double worst = worst_prediction_error(res);
    std::printf("[ open loop ] %s: max |q_d - q| = %.3g mm after %.0f s preparation\n", c.rig, worst,
                res.preparation_s);
    EXPECT_LT(worst, c.resolution) << c.rig;
    EXPECT_EQ(res.driver_statuses.count("no_solution"), 0u) << c.rig;
  }
  const md::Rig f = unlimited("finger");
  for (int joint = 0; joint < 2; ++joint) {
    const InverseResult res = inverse_schedule(f, sine(f, M_PI / 4, 0.15, 400, 400, joint));
    const double worst = worst_prediction_error(res, joint);
    std::printf("[ open loop ] finger joint %d: max |phi_d - phi| = %.3g rad\n", joint + 1, worst);
    EXPECT_LT(worst, 7.2e-4);  // the finer potentiometer (§4.3)
  }
  const md::Rig b = unlimited("beam");
  const InverseResult res = inverse_schedule(b, sine(b, 0.0, 0.2, 100, 200));
  const double worst = worst_prediction_error(res);
  std::printf("[ open loop ] beam: max |Psi_d - Psi| = %.3g 1/m\n", worst);
  EXPECT_LT(worst, 1.7e-4);  // the camera's sigma (§5.5.2)
}

TEST(InverseModel, BeamOnTheCoarsestMeshHeatsAndTracks) {
  // mesh_refinement 1: the FEM cools the unheated side's wire a little over a period (an
  // undershoot of implicit Euler, -2e-3 K per A^2). The temperature limit once read that as
  // "no current keeps the far wire below theta_max": every sample clamped to zero current.
  md::Rig b = md::resolve_rig("beam");
  b.beam->mesh_refinement = 1;
  const InverseResult res = inverse_schedule(b, sine(b, 0.0, 0.2, 10, 20));
  double peak_A = 0;
  for (double I : res.schedule.current_A[0]) peak_A = std::max(peak_A, std::abs(I));
  const double worst = worst_prediction_error(res);
  std::printf("[ open loop ] beam, mesh refinement 1: max |Psi_d - Psi| = %.3g 1/m, peak %.3f A, %d clamped\n",
              worst, peak_A, res.clamped_samples);
  EXPECT_EQ(res.clamped_samples, 0);
  EXPECT_GT(peak_A, 0.3);
  EXPECT_LT(worst, 1.7e-4);  // the camera's sigma (§5.5.2)
}

TEST(InverseModel, PreparationSegmentStartsAtRest) {
  const md::Rig r = unlimited("mass");
  const InverseResult res = inverse_schedule(r, sine(r, 6e-3, 1.5e-3, 20, 40));
  const std::vector<double> rest = rest_outputs_si(r);
  EXPECT_GT(res.preparation_s, 0.0);
  EXPECT_NEAR(res.schedule.ref[0][0], rest[0] * 1e3, 1e-12);
  const int n_prep = static_cast<int>(std::round(res.preparation_s * r.sample_rate_Hz));
  EXPECT_NEAR(res.schedule.ref[0][n_prep], 6.0, 1e-12);  // then the trajectory from its start
  // a trajectory that starts at rest needs none
  const InverseResult none = inverse_schedule(r, sine(r, rest[0], 0.5e-3, 20, 40));
  EXPECT_EQ(none.preparation_s, 0.0);
}

TEST(InverseModel, DifferentialSelectionNeverHeatsTheWireThatMustLengthen) {
  // §3.4.2: wire 1 is tried first, wire 2 if wire 1 would need u_ol < 0. In the model the
  // selection is right when the heated wire never warms up while the motion lengthens it: a
  // lengthening wire may get current only to cool more slowly than it would by itself (q is
  // wire 1's elongation: wire 1 lengthens when q_d grows, wire 2 when it falls). And the model
  // follows the trajectory.
  const md::Rig r = unlimited("differential");
  const InverseResult res = inverse_schedule(r, sine(r, 3.5e-3, 1.5e-3, 60, 120));
  const trajectories::Schedule& s = res.schedule;
  std::size_t t1 = 0, t2 = 0;
  for (std::size_t i = 0; i < s.pred_columns.size(); ++i) {
    if (s.pred_columns[i] == "temperature_wire1_C") t1 = i;
    if (s.pred_columns[i] == "temperature_wire2_C") t2 = i;
  }
  ASSERT_GT(t1, 0u);
  ASSERT_GT(t2, 0u);
  int heated[2] = {0, 0}, lengthening_heated = 0;
  for (std::size_t k = 0; k + 1 < s.rows(); ++k) {
    const double I = s.current_A[0][k];
    if (I == 0) continue;
    const int w = I > 0 ? 0 : 1;
    ++heated[w];
    const double dq = s.ref[0][k + 1] - s.ref[0][k];
    const bool lengthens = w == 0 ? dq > 0 : dq < 0;
    if (!lengthens) continue;
    ++lengthening_heated;
    const std::vector<double>& T = s.pred[w == 0 ? t1 : t2];
    EXPECT_LT(T[k + 1], T[k]) << "sample " << k << ": wire " << w + 1 << " warms while it lengthens";
  }
  std::printf("[ selection ] wire 1 heated in %d samples, wire 2 in %d; %d of them on a "
              "lengthening wire, all cooling; %d retries with wire 2, %d zeroed\n",
              heated[0], heated[1], lengthening_heated, res.wrong_wire_retries, res.zeroed_samples);
  EXPECT_GT(heated[0], 100);
  EXPECT_GT(heated[1], 100);
  EXPECT_LT(worst_prediction_error(res), 0.012);  // two LVDT steps
}

/// Largest change of current between consecutive samples after the preparation segment.
double max_current_jump(const InverseResult& r) {
  const trajectories::Schedule& s = r.schedule;
  double worst = 0;
  for (std::size_t k = 1; k < s.rows(); ++k) {
    if (s.time_s[k] - s.time_s[0] < r.preparation_s + 1.0) continue;
    worst = std::max(worst, std::abs(s.current_A[0][k] - s.current_A[0][k - 1]));
  }
  return worst;
}

TEST(InverseModel, InterpolationRemovesTheCurrentSpikesAtTheStartOfTransformation) {
  // Fig. 2.12 / §2.4.3: inside the loop the elastic rate 2.62 is tiny in strain but needs a
  // large temperature rate; at the start of a transformation the rate jumps to 2.63 and the
  // current spikes. The interpolation 2.65-2.66 blends the two. Sinusoid of §3.2.2 (T = 20 s).
  const md::Rig r = md::resolve_rig("mass");
  md::Rig model = r;
  model.mismatch = md::Mismatch{};
  InverseOptions with, without;
  without.interpolate = false;
  const DesiredMotion m = sine(model, 6e-3, 2e-3, 20, 40);
  const double jump_with = max_current_jump(inverse_schedule(model, m, with));
  const double jump_without = max_current_jump(inverse_schedule(model, m, without));
  std::printf("[ interpolation ] largest current step between samples: %.3f A with 2.65, %.3f A "
              "without\n", jump_with, jump_without);
  EXPECT_LT(jump_with, 0.5 * jump_without);
}

TEST(InverseModel, ReversalSampleTakesTheElasticRate) {
  // §2.4.3: the rate is 2.62 (m fixed) unless the state is on a side and the motion goes on
  // transforming (2.63). Where a sawtooth turns round, the wire leaves its side into the loop, so
  // the current steps at the turn's own sample (the elastic rate), not one sample later: at the
  // lower turn (the wire starts to lengthen) the elastic rate asks for fast cooling, zero current.
  md::Rig r = md::resolve_rig("mass");
  r.mismatch = md::Mismatch{};
  const double dt = 1.0 / r.sample_rate_Hz, period_s = 10.0;
  DesiredMotion m;
  m.outputs_si.assign(1, {});
  for (int k = 0; k * dt <= 4 * period_s + 1e-9; ++k) {
    const double phase = std::fmod(k * dt / period_s, 1.0);
    m.time_s.push_back(k * dt);
    m.outputs_si[0].push_back(6e-3 + 1.5e-3 * (phase < 0.5 ? 4 * phase - 1 : 3 - 4 * phase));
  }
  const InverseResult res = inverse_schedule(r, m);
  const trajectories::Schedule& s = res.schedule;
  const std::size_t offset = s.rows() - m.time_s.size();  // the preparation's rows
  int lower = 0, upper = 0;
  for (std::size_t k = 1; k + 1 < m.time_s.size(); ++k) {
    const double before = m.outputs_si[0][k] - m.outputs_si[0][k - 1];
    const double after = m.outputs_si[0][k + 1] - m.outputs_si[0][k];
    if (before * after >= 0 || m.time_s[k] < period_s) continue;  // after the first period
    const double previous = s.current_A[0][offset + k - 1];
    const double current = s.current_A[0][offset + k];
    const double next = s.current_A[0][offset + k + 1];
    std::printf("[ reversal ] t = %.2f s: %.3f A (before %.3f A, after %.3f A)\n", m.time_s[k],
                current, previous, next);
    EXPECT_LT(std::abs(current - next), std::abs(current - previous))
        << "the turn at t = " << m.time_s[k] << " s: the current's step comes after the turn";
    if (after > 0) {
      EXPECT_EQ(current, 0.0) << "the lower turn at t = " << m.time_s[k] << " s";
      ++lower;
    } else {
      ++upper;
    }
  }
  EXPECT_EQ(lower, 3);
  EXPECT_EQ(upper, 3);
}

TEST(InverseModel, QuasiStaticOpenLoopLagsTheFullOne) {
  // 3.10 leaves out tau theta_dot: on the model it lags where the full open loop (3.5) does not
  const md::Rig r = unlimited("mass");
  const DesiredMotion m = sine(r, 6e-3, 1.5e-3, 400, 400);
  InverseOptions qs;
  qs.temperature_rate = false;
  const double full = worst_prediction_error(inverse_schedule(r, m));
  const double quasi = worst_prediction_error(inverse_schedule(r, m, qs));
  std::printf("[ quasi-static ] max error %.3g mm (3.10) vs %.3g mm (3.5)\n", quasi, full);
  EXPECT_GT(quasi, 5 * full);
}

TEST(InverseModel, RefusesAMotionAtAnotherRate) {
  const md::Rig r = unlimited("mass");
  DesiredMotion m = sine(r, 6e-3, 1e-3, 20, 5);
  m.time_s[3] += 0.01;
  EXPECT_THROW(inverse_schedule(r, m), std::invalid_argument);
}

// ----------------------------------------------------------------------------- PI (3.6)

TEST(PiController, SignProportionalAndIntegralAction) {
  runtime::PiConfig c;
  c.kp = 800;        // A^2/m (Table 3.3)
  c.ti_s = 1.0;
  c.output_sign = -1;  // mass rig: heating shortens q
  c.u_min_A2 = 0;
  c.u_max_A2 = 100;
  c.dt_s = 0.05;
  runtime::PiController pi(c);
  // the mass hangs 1 mm too low (q > q_d): heat
  const double e = -1e-3;  // q_d - q
  double u = 0;
  for (int k = 1; k <= 10; ++k) {
    u = pi.update(0.0, -e, 0.0);
    EXPECT_NEAR(u, -(c.kp * e + c.kp / c.ti_s * k * e * c.dt_s), 1e-12);  // 3.6
  }
  EXPECT_GT(u, 0.0);
  // open loop adds
  const double with_ol = pi.update(0.0, -e, 0.2);
  EXPECT_NEAR(with_ol, 0.2 + pi.feedback_A2(), 1e-12);
}

TEST(PiController, SaturatesAndDoesNotWindUp) {
  runtime::PiConfig c;
  c.kp = 800;
  c.ti_s = 1.0;
  c.output_sign = -1;
  c.u_min_A2 = 0;
  c.u_max_A2 = 1.0;  // I_max = 1 A
  c.dt_s = 0.05;
  runtime::PiController pi(c), naive(c);
  // a large error for 5 s saturates the output at I_max^2
  for (int k = 0; k < 100; ++k) {
    EXPECT_EQ(pi.update(0.0, 0.01, 0.0), 1.0);
    EXPECT_TRUE(pi.saturated());
  }
  const double held = pi.integral();
  EXPECT_LT(std::abs(held), 0.01 * 0.05 * 2);  // held after the first samples, not 5 s of error
  // the error reverses: the output leaves the limit at once (no integral to unwind)
  const double u = pi.update(0.0, -0.0005, 0.0);
  EXPECT_LT(u, 1.0);
  // a single wire cannot be cooled: negative inputs clamp to zero
  runtime::PiController p2(c);
  EXPECT_EQ(p2.update(0.0, -0.01, 0.0), 0.0);
}

TEST(PiController, CurrentRoutingOf3_15) {
  EXPECT_DOUBLE_EQ(runtime::current_from_input(0.25), 0.5);
  EXPECT_DOUBLE_EQ(runtime::current_from_input(-0.25), -0.5);
  for (double I : {-0.9, -0.1, 0.0, 0.3, 1.0}) {
    EXPECT_NEAR(runtime::current_from_input(runtime::input_from_current(I)), I, 1e-15);
  }
}

}  // namespace
}  // namespace smactl::optimizer
