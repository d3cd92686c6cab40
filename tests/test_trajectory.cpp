// Desired-motion generators and trajectory files (trajectories/trajectory.hpp): the waves of
// §3.2.2 / §4.7.1 / §5.6 and their phase conventions, exact derivatives against finite
// differences, the finger-tip circle (4.12) through the inverse of 4.2, the loaded finger
// (4.14-4.15), the frame shape sets of Table 5.10 and the CSV format of docs/trajectories.md.
#include <smactl/models/finger.hpp>
#include <smactl/trajectories/csv.hpp>
#include <smactl/trajectories/trajectory.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace tr = smactl::trajectories;
namespace md = smactl::models;
using std::numbers::pi;

#define EXPECT_CONTAINS(haystack, needle) \
  EXPECT_NE(std::string(haystack).find(needle), std::string::npos) << "text:\n" << (haystack)

/// The message of the exception `f` throws (fails the test if it throws none or another type).
template <class E, class F>
std::string message_of(F&& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  }
  ADD_FAILURE() << "no exception thrown";
  return "";
}

/// Largest |exact - central difference| of a waveform sampled at step h over [0, duration].
double max_difference_error(const tr::Waveform& w, double duration_s, double h_s) {
  const std::vector<double> t = tr::uniform_times(duration_s, 1.0 / h_s);
  const std::vector<double> d = tr::central_differences(t, tr::sample_values(w, t));
  double e = 0;
  for (std::size_t k = 0; k < t.size(); ++k) e = std::max(e, std::abs(d[k] - w.derivative(t[k])));
  return e;
}

// ------------------------------------------------------------------------------- waveforms

TEST(Waveform, SinusoidStartsAtOffsetGoingUpWithPeriodAndAmplitude) {
  // y = O + A sin(2 pi t / T + phase): closed form, to 1e-12 (rounding of sin).
  const tr::WaveParameters p{1.5, 8.0, 10.0, 0.0};
  const tr::Waveform w = tr::sinusoid(p);
  EXPECT_NEAR(w(0.0), 8.0, 1e-12);
  EXPECT_GT(w.derivative(0.0), 0.0);
  EXPECT_NEAR(w.derivative(0.0), 1.5 * 2 * pi / 10.0, 1e-12);
  EXPECT_NEAR(w(2.5), 9.5, 1e-12);  // maximum at T/4
  EXPECT_NEAR(w(7.5), 6.5, 1e-12);  // minimum at 3T/4
  for (double t : {0.3, 1.7, 4.2, 9.9}) EXPECT_NEAR(w(t + 10.0), w(t), 1e-12) << t;
  // phase pi/2 advances the wave by a quarter period
  const tr::Waveform shifted = tr::sinusoid({1.5, 8.0, 10.0, pi / 2});
  EXPECT_NEAR(shifted(0.0), 9.5, 1e-12);
  for (double t : {0.3, 1.7, 4.2}) EXPECT_NEAR(shifted(t), w(t + 2.5), 1e-12) << t;
}

TEST(Waveform, SawtoothIsATriangleInPhaseWithTheSinusoid) {
  // rise_fraction 0.5: symmetric triangle, offset at s = 0 going up, peak at T/4, trough at 3T/4
  // (same extremes as the sinusoid), slope +-4A/T. Piecewise linear: exact to 1e-12.
  const double A = 1.5, O = 8.0, T = 10.0;
  const tr::Waveform w = tr::sawtooth({A, O, T, 0.0});
  EXPECT_NEAR(w(0.0), O, 1e-12);
  EXPECT_NEAR(w.derivative(0.0), 4 * A / T, 1e-12);
  EXPECT_NEAR(w(2.5), O + A, 1e-12);
  EXPECT_NEAR(w(5.0), O, 1e-12);
  EXPECT_NEAR(w.derivative(5.0), -4 * A / T, 1e-12);
  EXPECT_NEAR(w(7.5), O - A, 1e-12);
  EXPECT_NEAR(w(1.25), O + A / 2, 1e-12);
  for (double t : {0.3, 3.7, 8.2}) EXPECT_NEAR(w(t + T), w(t), 1e-12) << t;
  // range over a fine grid: [O - A, O + A]
  const std::vector<double> y = tr::sample_values(w, tr::uniform_times(T, 1000.0));
  EXPECT_NEAR(*std::max_element(y.begin(), y.end()), O + A, 1e-12);
  EXPECT_NEAR(*std::min_element(y.begin(), y.end()), O - A, 1e-12);
}

TEST(Waveform, ClassicSawtoothRisesOverThePeriodAndDropsAtHalfCycle) {
  // rise_fraction 1: from the offset up with slope 2A/T to O + A at s = 1/2, drop to O - A,
  // up again to O at s = 1.
  const double A = 2.0, O = 0.0, T = 4.0;
  const tr::Waveform w = tr::sawtooth({A, O, T, 0.0}, 1.0);
  EXPECT_NEAR(w(0.0), O, 1e-12);
  EXPECT_NEAR(w.derivative(0.0), 2 * A / T, 1e-12);
  EXPECT_NEAR(w(1.0), O + A / 2, 1e-12);
  EXPECT_NEAR(w(2.0 - 1e-9), O + A, 1e-8);
  EXPECT_NEAR(w(2.0), O - A, 1e-12);  // the drop
  EXPECT_NEAR(w(3.0), O - A / 2, 1e-12);
  EXPECT_NEAR(w.derivative(3.0), 2 * A / T, 1e-12);
  // rise_fraction 0.25: peak at s = r/2 = 0.125, trough at s = 1 - r/2 = 0.875
  const tr::Waveform q = tr::sawtooth({A, O, T, 0.0}, 0.25);
  EXPECT_NEAR(q(0.125 * T), O + A, 1e-12);
  EXPECT_NEAR(q(0.875 * T), O - A, 1e-12);
  EXPECT_NEAR(q.derivative(0.0), 2 * A / (0.25 * T), 1e-12);
  EXPECT_NEAR(q.derivative(0.5 * T), -2 * A / (0.75 * T), 1e-12);
  for (double r : {0.0, -0.5, 1.5, std::nan("")}) {
    EXPECT_CONTAINS(message_of<tr::TrajectoryError>([&] {
                      tr::sawtooth({A, O, T, 0.0}, r);
                    }),
                    "rise_fraction");
  }
}

TEST(Waveform, BlockStartsHighWithDutyOneHalf) {
  // Square wave: O + A for s in [0, 1/2), O - A for s in [1/2, 1); exact values.
  const double A = 1.5, O = 8.0, T = 10.0;
  const tr::Waveform w = tr::block({A, O, T, 0.0});
  EXPECT_EQ(w(0.0), O + A);
  EXPECT_EQ(w(4.999), O + A);
  EXPECT_EQ(w(5.0), O - A);
  EXPECT_EQ(w(15.0), O - A);
  EXPECT_EQ(w(20.0), O + A);
  EXPECT_EQ(w.derivative(2.0), 0.0);
  // duty: over one period sampled at 1 kHz (10000 samples in [0, T)), exactly half are high
  std::vector<double> t = tr::uniform_times(T, 1000.0);
  t.pop_back();
  const std::vector<double> y = tr::sample_values(w, t);
  const auto high = std::count(y.begin(), y.end(), O + A);
  const auto low = std::count(y.begin(), y.end(), O - A);
  EXPECT_EQ(high, 5000);
  EXPECT_EQ(low, 5000);
  // in phase with the sinusoid's sign
  const tr::Waveform s = tr::sinusoid({A, O, T, 0.0});
  for (double tt : {0.5, 2.5, 4.5, 5.5, 7.5, 9.5}) EXPECT_EQ(w(tt) > O, s(tt) > O) << tt;
}

TEST(Waveform, ExactDerivativesMatchCentralDifferencesToSecondOrder) {
  // Second-order differences: the error falls 4x when h halves (ratio in [3.6, 4.4]) and stays
  // below A w^3 h^2 / 3 (the one-sided end formula's leading term; central: / 6).
  const double A = 1.5, T = 10.0, w = 2 * pi / T;
  const tr::Waveform s = tr::sinusoid({A, 8.0, T, 0.3});
  const double e1 = max_difference_error(s, 20.0, 0.05), e2 = max_difference_error(s, 20.0, 0.025);
  std::printf(
      "[ waveform ] sinusoid: max |exact - central| = %.3g (h = 0.05 s), %.3g (0.025 s), "
      "ratio %.3f\n",
      e1, e2, e1 / e2);
  EXPECT_LT(e1, A * w * w * w * 0.05 * 0.05 / 3.0 * 1.01);
  EXPECT_GT(e1 / e2, 3.6);
  EXPECT_LT(e1 / e2, 4.4);
  // smooth profile: quintic blends (C2) are smooth enough for the same order; bound
  // max|y'''| h^2 / 3 with |y'''| <= 60 |target - from| / move_s^3 (4 over 3 s: 8.9 per s^3)
  const tr::Waveform p = tr::smooth_profile(1.0, {{1.0, 3.0, 4.0}, {2.0, -1.0, 3.0}});
  const double p1 = max_difference_error(p, 12.0, 0.05), p2 = max_difference_error(p, 12.0, 0.025);
  std::printf("[ waveform ] smooth profile: %.3g, %.3g, ratio %.3f\n", p1, p2, p1 / p2);
  EXPECT_LT(p1, 60.0 * 4.0 / 27.0 * 0.05 * 0.05 / 3.0);
  EXPECT_GT(p1 / p2, 3.0);
  // sawtooth: on each linear piece the differences are exact (rounding only, 1e-9) away from
  // the corners (one sample either side)
  const tr::Waveform tri = tr::sawtooth({A, 0.0, T, 0.0}, 0.5);
  const std::vector<double> t = tr::uniform_times(T, 20.0);
  const std::vector<double> d = tr::central_differences(t, tr::sample_values(tri, t));
  for (std::size_t k = 0; k < t.size(); ++k) {
    const double s_cycle = std::fmod(t[k] / T + 0.25, 0.5);  // 0 at the corners T/4, 3T/4
    if (std::min(s_cycle, 0.5 - s_cycle) * T > 0.051) {
      EXPECT_NEAR(d[k], tri.derivative(t[k]), 1e-9) << t[k];
    }
  }
}

TEST(Waveform, RampHoldAndSmoothProfile) {
  const tr::Waveform h = tr::hold(3.25);
  EXPECT_EQ(h(0.0), 3.25);
  EXPECT_EQ(h(100.0), 3.25);
  EXPECT_EQ(h.derivative(1.0), 0.0);
  // ramp 2 -> 6 over [1, 3] s: slope 2 per s, exact
  const tr::Waveform r = tr::ramp(2.0, 6.0, 1.0, 2.0);
  EXPECT_EQ(r(0.5), 2.0);
  EXPECT_NEAR(r(2.0), 4.0, 1e-12);
  EXPECT_EQ(r(3.5), 6.0);
  EXPECT_EQ(r.derivative(2.0), 2.0);
  EXPECT_EQ(r.derivative(3.5), 0.0);
  // profile: hold 1 for 1 s, move to 3 over 4 s, hold 2 s, move to -1 over 3 s, hold.
  // Quintic blend: p(1/2) = 1/2 and the peak slope 30/16 = 1.875 (target - from) / move_s.
  const tr::Waveform p = tr::smooth_profile(1.0, {{1.0, 3.0, 4.0}, {2.0, -1.0, 3.0}});
  EXPECT_EQ(p(0.0), 1.0);
  EXPECT_EQ(p(1.0), 1.0);
  EXPECT_NEAR(p(3.0), 2.0, 1e-12);
  EXPECT_NEAR(p.derivative(3.0), 1.875 * 2.0 / 4.0, 1e-12);
  EXPECT_EQ(p(5.0), 3.0);
  EXPECT_EQ(p(6.9), 3.0);
  EXPECT_NEAR(p(8.5), 1.0, 1e-12);
  EXPECT_NEAR(p.derivative(8.5), -1.875 * 4.0 / 3.0, 1e-12);
  EXPECT_EQ(p(10.0), -1.0);
  EXPECT_EQ(p(50.0), -1.0);
  // C1 at the junctions: the slope tends to 0 at both ends of a move (30 u^2 (1-u)^2)
  for (double tj : {1.0, 5.0, 7.0, 10.0}) {
    EXPECT_NEAR(p.derivative(tj - 1e-6), 0.0, 1e-9) << tj;
    EXPECT_NEAR(p.derivative(tj + 1e-6), 0.0, 1e-9) << tj;
    EXPECT_NEAR(p(tj - 1e-6), p(tj + 1e-6), 1e-9) << tj;
  }
}

TEST(Waveform, RefusesBadParametersNamingThem) {
  EXPECT_CONTAINS(message_of<tr::TrajectoryError>([] {
                    tr::sinusoid({1, 0, -5, 0});
                  }),
                  "period_s = -5");
  EXPECT_CONTAINS(message_of<tr::TrajectoryError>([] { tr::block({1, 0, 0, 0}); }), "period_s");
  EXPECT_CONTAINS(message_of<tr::TrajectoryError>([] {
                    tr::sinusoid({std::nan(""), 0, 1, 0});
                  }),
                  "amplitude");
  EXPECT_CONTAINS(message_of<tr::TrajectoryError>([] { tr::ramp(0, 1, 0, 0); }), "duration_s");
  EXPECT_CONTAINS(message_of<tr::TrajectoryError>([] {
                    tr::smooth_profile(0, {{-1, 1, 1}});
                  }),
                  "move 1: hold_s = -1");
}

// ------------------------------------------------------------------- trajectory, sampling

TEST(Trajectory, UniformGridAndSamplePeriod) {
  const tr::Trajectory t = tr::sample(tr::sinusoid({1.5, 8.0, 10.0, 0.0}), 20.0, 20.0);
  ASSERT_EQ(t.rows(), 401u);  // 20 s at 20 Hz, both ends
  EXPECT_EQ(t.time_s.front(), 0.0);
  EXPECT_EQ(t.time_s.back(), 20.0);
  EXPECT_NEAR(t.sample_period_s(), 0.05, 1e-15);
  EXPECT_EQ(t.duration_s(), 20.0);
  EXPECT_EQ(t.columns, std::vector<std::string>{"q_mm"});
  EXPECT_NO_THROW(tr::check_trajectory(t));
  EXPECT_EQ(tr::uniform_times(1.03, 10.0).size(), 11u);  // the end is off the grid
  EXPECT_CONTAINS(message_of<tr::TrajectoryError>([] { tr::uniform_times(10, 0); }), "rate_Hz = 0");
  EXPECT_CONTAINS(message_of<tr::TrajectoryError>([] { tr::uniform_times(-1, 20); }),
                  "duration_s = -1");
  EXPECT_CONTAINS(message_of<tr::TrajectoryError>([] { tr::uniform_times(1e6, 1e3); }), "at most");
  // require names what exists
  EXPECT_CONTAINS(message_of<tr::TrajectoryError>([&] { t.require("phi1_rad"); }),
                  "columns: time_s, q_mm");
  EXPECT_EQ(tr::si_per_unit("q_mm"), 1e-3);
  EXPECT_EQ(tr::si_per_unit("curvature3_per_m"), 1.0);
}

TEST(Trajectory, CheckRefusesBadTables) {
  tr::Trajectory t = tr::sample(tr::hold(1.0), 1.0, 10.0);
  t.time_s[5] = t.time_s[4];
  EXPECT_CONTAINS(message_of<tr::TrajectoryError>([&] { tr::check_trajectory(t); }),
                  "row 5: time_s 0.4 is not after the previous row's 0.4");
  t = tr::sample(tr::hold(1.0), 1.0, 10.0);
  t.values[0][3] = std::nan("");
  EXPECT_CONTAINS(message_of<tr::TrajectoryError>([&] { tr::check_trajectory(t); }),
                  "column 'q_mm', row 3");
  t = tr::sample(tr::hold(1.0), 1.0, 10.0);
  EXPECT_CONTAINS(
      message_of<tr::TrajectoryError>([&] { t.add_column("q_mm", std::vector<double>(11)); }),
      "duplicate column 'q_mm'");
  EXPECT_CONTAINS(
      message_of<tr::TrajectoryError>([&] { t.add_column("x_mm", std::vector<double>(3)); }),
      "3 values, expected 11");
}

TEST(TrajectoryDerivative, SecondDifferencesAreExactForQuadraticsAndSecondOrderOnAUniformGrid) {
  // the three-point second difference: exact for degree 2 on any grid, the ends included
  const std::vector<double> t = {0.0, 0.1, 0.35, 0.4, 0.9, 1.0, 1.6};
  std::vector<double> y;
  for (double x : t) y.push_back(3 * x * x - 2 * x + 1);
  for (double d : tr::second_differences(t, y)) EXPECT_NEAR(d, 6.0, 1e-8);
  // sin on a uniform grid: the error falls fourfold when the step halves (inside)
  const auto max_error = [](int n) {
    std::vector<double> tu, yu;
    for (int k = 0; k <= n; ++k) tu.push_back(1.0 * k / n), yu.push_back(std::sin(3 * tu.back()));
    const std::vector<double> d = tr::second_differences(tu, yu);
    double e = 0;
    for (int k = 1; k < n; ++k) e = std::max(e, std::abs(d[k] + 9 * std::sin(3 * tu[k])));
    return e;
  };
  EXPECT_NEAR(max_error(40) / max_error(80), 4.0, 0.05);
  EXPECT_THROW(tr::second_differences({0.0, 1.0}, {1, 2}), tr::TrajectoryError);
  EXPECT_THROW(tr::second_differences({0.0, 1.0, 1.0}, {1, 2, 3}), tr::TrajectoryError);
  EXPECT_THROW(tr::second_differences({0.0, 1.0, 2.0}, {1, 2}), tr::TrajectoryError);
}

TEST(TrajectoryDerivative, CentralDifferencesAreExactForQuadraticsOnANonUniformGrid) {
  // Three-point formulas are exact for polynomials of degree 2 (rounding: 1e-10).
  const std::vector<double> t = {0.0, 0.1, 0.35, 0.4, 0.9, 1.0, 1.6};
  std::vector<double> y;
  for (double x : t) y.push_back(3 * x * x - 2 * x + 1);
  const std::vector<double> d = tr::central_differences(t, y);
  for (std::size_t k = 0; k < t.size(); ++k) EXPECT_NEAR(d[k], 6 * t[k] - 2, 1e-10) << k;
  const std::vector<double> two = tr::central_differences({0.0, 0.5}, {1.0, 2.0});
  EXPECT_EQ(two, (std::vector<double>{2.0, 2.0}));
  EXPECT_THROW(tr::central_differences({0.0, 0.0, 1.0}, {1, 2, 3}), tr::TrajectoryError);
  EXPECT_THROW(tr::central_differences({0.0}, {1}), tr::TrajectoryError);
  // time_derivatives: one per column
  const tr::Trajectory s = tr::sample(tr::ramp(0.0, 1.0, 0.0, 10.0), 5.0, 4.0);
  const auto dd = tr::time_derivatives(s);
  ASSERT_EQ(dd.size(), 1u);
  for (double v : dd[0]) EXPECT_NEAR(v, 0.1, 1e-12);
}

// --------------------------------------------------------------------------- finger circle

TEST(CircleTrajectory, ForwardKinematicsReproducesTheCircle) {
  // 4.12 with T = 20 s at 20 Hz; the joint angles through 4.2 give the circle back to 1e-9 m
  // (inverse kinematics in closed form: rounding only).
  const md::FingerGeometry g;
  const tr::TipCircle c;  // centre (135, 145) mm, radius 10 mm, T = 20 s
  for (tr::ElbowBranch b : {tr::ElbowBranch::positive, tr::ElbowBranch::negative}) {
    const tr::Trajectory t = tr::finger_circle(c, 20.0, 20.0, g, b);
    ASSERT_EQ(t.rows(), 401u);
    EXPECT_EQ(t.columns, (std::vector<std::string>{"phi1_rad", "phi2_rad", "x_mm", "y_mm"}));
    const auto& phi1 = t.column("phi1_rad");
    const auto& phi2 = t.column("phi2_rad");
    double worst_m = 0;
    for (std::size_t k = 0; k < t.rows(); ++k) {
      const double a = 2 * pi * t.time_s[k] / 20.0;
      const md::Vec2<double> r = md::finger_tip(g, phi1[k], phi2[k]);
      worst_m = std::max({worst_m, std::abs(r.x - (0.135 + 0.010 * std::cos(a))),
                          std::abs(r.y - (0.145 + 0.010 * std::sin(a)))});
      EXPECT_NEAR(t.column("x_mm")[k], 1e3 * r.x, 1e-9 * 1e3);
      EXPECT_NEAR(t.column("y_mm")[k], 1e3 * r.y, 1e-9 * 1e3);
      if (b == tr::ElbowBranch::positive) {
        EXPECT_GE(phi2[k], 0.0);
      } else {
        EXPECT_LE(phi2[k], 0.0);
      }
      if (k > 0) {
        EXPECT_LT(std::abs(phi1[k] - phi1[k - 1]), 0.1) << "phi1 continuous at " << k;
      }
    }
    EXPECT_LT(worst_m, 1e-9);
    const auto [lo1, hi1] = std::minmax_element(phi1.begin(), phi1.end());
    const auto [lo2, hi2] = std::minmax_element(phi2.begin(), phi2.end());
    std::printf(
        "[ circle ] %s branch: phi1 in [%.2f, %.2f] deg, phi2 in [%.2f, %.2f] deg, "
        "max tip error %.2g m\n",
        b == tr::ElbowBranch::positive ? "positive" : "negative", *lo1 * 180 / pi, *hi1 * 180 / pi,
        *lo2 * 180 / pi, *hi2 * 180 / pi, worst_m);
    if (b == tr::ElbowBranch::positive) {
      // The thesis's branch stays near phi_m = 45 deg: within 30 deg (0.52 rad), inside the
      // finger rig's ~0.6 rad wire stroke (examples/rigs/finger.yaml assumptions); measured
      // phi1 in [31.3, 54.7] deg, phi2 in [18.8, 60.7] deg (closed form, to 0.01 deg).
      EXPECT_NEAR(*lo1 * 180 / pi, 31.30, 0.01);
      EXPECT_NEAR(*hi1 * 180 / pi, 54.73, 0.01);
      EXPECT_NEAR(*lo2 * 180 / pi, 18.79, 0.01);
      EXPECT_NEAR(*hi2 * 180 / pi, 60.73, 0.01);
      for (std::size_t k = 0; k < t.rows(); ++k) {
        EXPECT_LT(std::abs(phi1[k] - pi / 4), 30 * pi / 180);
        EXPECT_LT(std::abs(phi2[k] - pi / 4), 30 * pi / 180);
      }
    }
  }
}

TEST(CircleTrajectory, JointRatesMatchCentralDifferences) {
  // phi_dot = J^-1 r_dot (4.3) against second-order differences of the generated angles at
  // 20 Hz: error O(h^2) ~ phi''' h^2 / 3 < 1e-4 rad/s for T = 20 s.
  const md::FingerGeometry g;
  const tr::TipCircle c;
  const tr::Trajectory t = tr::finger_circle(c, 20.0, 20.0, g);
  const auto d = tr::time_derivatives(t);
  const double w = 2 * pi / c.period_s;
  double worst = 0;
  for (std::size_t k = 0; k < t.rows(); ++k) {
    const double a = w * t.time_s[k];
    const auto rates =
        tr::finger_joint_rates(g, t.values[0][k], t.values[1][k], -c.radius_m * w * std::sin(a),
                               c.radius_m * w * std::cos(a));
    worst = std::max({worst, std::abs(rates[0] - d[0][k]), std::abs(rates[1] - d[1][k])});
  }
  std::printf("[ circle ] max |J^-1 r_dot - central difference| = %.3g rad/s\n", worst);
  EXPECT_LT(worst, 1e-4);
  EXPECT_THROW(tr::finger_joint_rates(g, 0.3, 0.0, 0.01, 0.0), tr::TrajectoryError);
}

TEST(CircleTrajectory, UnreachablePointThrowsWithTimeAndPoint) {
  // Radius 14 mm around (135, 145) mm, starting at the far left (phase pi): the first grid time
  // whose point lies beyond L1 + L2 = 162 mm from joint 1 must be named.
  const md::FingerGeometry g;
  tr::TipCircle c;
  c.radius_m = 0.014;
  c.phase_rad = pi;
  double t_fail = -1, x_fail = 0, y_fail = 0;
  for (double t : tr::uniform_times(20.0, 20.0)) {
    const double a = 2 * pi * t / 20.0 + pi;
    const double x = 0.135 + 0.014 * std::cos(a), y = 0.145 + 0.014 * std::sin(a);
    if (std::hypot(x, y - g.L0_m) > g.L1_m + g.L2_m) {
      t_fail = t;
      x_fail = x;
      y_fail = y;
      break;
    }
  }
  ASSERT_GT(t_fail, 0.0);
  const std::string msg =
      message_of<tr::TrajectoryError>([&] { tr::finger_circle(c, 20.0, 20.0, g); });
  std::printf("[ circle ] %s\n", msg.c_str());
  EXPECT_CONTAINS(msg, "out of reach");
  EXPECT_CONTAINS(msg, "t = " + tr::format_number(t_fail) + " s");
  char point[64];
  std::snprintf(point, sizeof point, "(%.6g, %.6g) mm", 1e3 * x_fail, 1e3 * y_fail);
  EXPECT_CONTAINS(msg, point);
  EXPECT_CONTAINS(msg, "[8, 162] mm");
  c.radius_m = -0.001;
  EXPECT_CONTAINS(message_of<tr::TrajectoryError>([&] { tr::finger_circle(c, 1, 20, g); }),
                  "radius_m");
}

// ------------------------------------------------------------------------------ tip load

TEST(TrajectoryTipLoad, HoldsAt45DegreesAndFollows415) {
  // At phi1 = phi2 = 45 deg, 4.2 gives r_x = L1/sqrt2 + L2 = 139.447 mm and
  // r_y = L0 + L1/sqrt2 = 134.447 mm; F_y = k_s (r_s(t) + l_s,ref - r_yd) with
  // r_s = 120 + 4 sin(2 pi t / 10) mm, k_s = 4 N/m, l_s,ref = 50 mm (4.14-4.15).
  const md::TipSpringLoad load;  // the thesis's values
  const tr::Trajectory t = tr::finger_tip_load(load, 20.0, 20.0);
  EXPECT_EQ(t.columns, (std::vector<std::string>{"phi1_rad", "phi2_rad", "x_mm", "y_mm",
                                                 "tip_force_x_N", "tip_force_y_N"}));
  const double ryd_mm = 80.0 + 77.0 / std::sqrt(2.0);
  for (std::size_t k = 0; k < t.rows(); ++k) {
    EXPECT_EQ(t.column("phi1_rad")[k], pi / 4);
    EXPECT_EQ(t.column("phi2_rad")[k], pi / 4);
    EXPECT_NEAR(t.column("x_mm")[k], 77.0 / std::sqrt(2.0) + 85.0, 1e-12);
    EXPECT_NEAR(t.column("y_mm")[k], ryd_mm, 1e-12);
    EXPECT_EQ(t.column("tip_force_x_N")[k], 0.0);
  }
  EXPECT_NEAR(ryd_mm, 134.447222, 1e-6);
  // F_y at t = 0, 2.5, 5, 7.5 s (rows 0, 50, 100, 150): 0.142211, +0.016, +0, -0.016 N
  const auto& fy = t.column("tip_force_y_N");
  EXPECT_NEAR(fy[0], 4.0 * (0.170 - 1e-3 * ryd_mm), 1e-12);
  EXPECT_NEAR(fy[0], 0.1422111114, 1e-9);
  EXPECT_NEAR(fy[50], 4.0 * (0.174 - 1e-3 * ryd_mm), 1e-12);
  EXPECT_NEAR(fy[100], 4.0 * (0.170 - 1e-3 * ryd_mm), 1e-12);
  EXPECT_NEAR(fy[150], 4.0 * (0.166 - 1e-3 * ryd_mm), 1e-12);
  // the exact rate against central differences: O(h^2), at most k a w^3 h^2 / 3 = 3.3e-6 N/s
  // (one-sided ends; central: / 6) for h = 0.05 s, w = 2 pi / 10 s
  const auto d = tr::time_derivatives(t);
  const double w3 = std::pow(2 * pi / 10.0, 3);
  for (std::size_t k = 0; k < t.rows(); ++k) {
    EXPECT_NEAR(d[5][k], tr::tip_force_y_rate_N_per_s(load, t.time_s[k]),
                4.0 * 0.004 * w3 * 0.05 * 0.05 / 3.0 * 1.01)
        << k;
  }
  // the torques the load exerts (4.6) follow from the columns
  const auto w = md::tip_force_torques(md::FingerGeometry{}, pi / 4, pi / 4, 0.0, fy[0]);
  EXPECT_LT(w[0], 0.0);  // F_y > 0 pulls the tip up: negative torque about joint 1
}

// --------------------------------------------------------------------------- frame shapes

TEST(FrameShapes, Table510Signs) {
  // Table 5.10: sphere all Psi_d; cylinder 1, 3: Psi_d, 2, 4: 0; saddle 1, 3: Psi_d, 2, 4: -Psi_d.
  EXPECT_EQ(tr::frame_shape_signs(tr::FrameShape::sphere), (std::array<double, 4>{1, 1, 1, 1}));
  EXPECT_EQ(tr::frame_shape_signs(tr::FrameShape::cylinder), (std::array<double, 4>{1, 0, 1, 0}));
  EXPECT_EQ(tr::frame_shape_signs(tr::FrameShape::saddle), (std::array<double, 4>{1, -1, 1, -1}));
  // §5.6: Psi_d a sinusoid or sawtooth of amplitude 0.2 1/m, period 5 or 10 s
  for (const bool saw : {false, true}) {
    const tr::WaveParameters p{0.2, 0.0, 5.0, 0.0};
    const tr::Waveform psi = saw ? tr::sawtooth(p) : tr::sinusoid(p);
    for (tr::FrameShape s :
         {tr::FrameShape::sphere, tr::FrameShape::cylinder, tr::FrameShape::saddle}) {
      const tr::Trajectory t = tr::frame_trajectory(s, psi, 10.0, 20.0);
      ASSERT_EQ(t.columns.size(), 4u);
      EXPECT_EQ(t.columns[0], "curvature1_per_m");
      EXPECT_EQ(t.columns[3], "curvature4_per_m");
      EXPECT_NO_THROW(tr::check_trajectory(t));
      const auto sign = tr::frame_shape_signs(s);
      for (std::size_t k = 0; k < t.rows(); ++k) {
        const double v = psi(t.time_s[k]);
        for (int b = 0; b < 4; ++b) {
          EXPECT_EQ(t.values[b][k], sign[b] * v) << tr::to_string(s) << " beam " << b + 1;
          if (sign[b] == 0) {
            EXPECT_FALSE(std::signbit(t.values[b][k]));  // +0, never -0
          }
        }
      }
      // at the quarter period the first beam is at +0.2 1/m
      EXPECT_NEAR(t.values[0][25], 0.2, 1e-12);
      EXPECT_NEAR(t.values[1][25], sign[1] * 0.2, 1e-12);
    }
  }
}

// ------------------------------------------------------------------------------- CSV files

TEST(TrajectoryCsv, RoundTripWriteRead) {
  // Shortest round-trip number text: the values come back to 1e-12 (in fact exactly).
  tr::Trajectory t = tr::finger_tip_load(md::TipSpringLoad{}, 5.0, 20.0);
  t.metadata["note"] = "kept";
  std::ostringstream os;
  tr::write_trajectory(os, t, {{"shape", "tip-load"}});
  const std::string text = os.str();
  EXPECT_EQ(text.rfind("# note: kept\n# shape: tip-load\ntime_s,phi1_rad,phi2_rad,x_mm", 0), 0u)
      << text.substr(0, 200);
  const tr::Trajectory back = tr::parse_trajectory(text, "mem.csv");
  EXPECT_EQ(back.source, "mem.csv");
  EXPECT_EQ(back.columns, t.columns);
  EXPECT_EQ(back.metadata.at("note"), "kept");
  EXPECT_EQ(back.metadata.at("shape"), "tip-load");
  ASSERT_EQ(back.rows(), t.rows());
  for (std::size_t k = 0; k < t.rows(); ++k) {
    EXPECT_NEAR(back.time_s[k], t.time_s[k], 1e-12);
    for (std::size_t c = 0; c < t.columns.size(); ++c) {
      EXPECT_NEAR(back.values[c][k], t.values[c][k], 1e-12);
    }
  }
  // column order in the file is free; time_s need not come first
  const tr::Trajectory q =
      tr::parse_trajectory("# a: b\nq_mm, time_s\n8.1, 0\n8.2, 0.05\n", "q.csv");
  EXPECT_EQ(q.columns, std::vector<std::string>{"q_mm"});
  EXPECT_EQ(q.time_s, (std::vector<double>{0.0, 0.05}));
  EXPECT_EQ(q.column("q_mm"), (std::vector<double>{8.1, 8.2}));
  EXPECT_EQ(q.metadata.at("a"), "b");
}

TEST(TrajectoryCsv, RefusesNonIncreasingTimeWithTheLine) {
  const std::string text = "# shape: test\ntime_s,q_mm\n0,8\n0.05,8.1\n0.05,8.2\n";
  const std::string msg = message_of<tr::CsvError>([&] { tr::parse_trajectory(text, "t.csv"); });
  EXPECT_CONTAINS(msg,
                  "t.csv:5:1 (column 'time_s'): time_s 0.05 is not after the previous "
                  "row's 0.05 (line 4)");
  // the time cell's column when time_s is not first
  EXPECT_CONTAINS(message_of<tr::CsvError>(
                      [] { tr::parse_trajectory("q_mm,  time_s\n1, 2\n1,   1\n", "u.csv"); }),
                  "u.csv:3:6");
  EXPECT_CONTAINS(message_of<tr::CsvError>([] { tr::parse_trajectory("time_s,q_mm\n", "e.csv"); }),
                  "e.csv:1: no data rows");
  EXPECT_CONTAINS(message_of<tr::CsvError>([] { tr::parse_trajectory("t,q_mm\n0,1\n", "m.csv"); }),
                  "missing column 'time_s'");
}

TEST(TrajectoryCsv, RefusesUnknownOrIncompleteOutputColumns) {
  const auto err = [](const std::string& text) {
    return message_of<tr::CsvError>([&] { tr::parse_trajectory(text, "c.csv"); });
  };
  EXPECT_CONTAINS(err("time_s,q_m\n0,1\n"),
                  "c.csv:1:8: output column 'q_m' has an unknown unit: the column for q is 'q_mm'");
  EXPECT_CONTAINS(err("time_s,phi1_deg,phi2_rad\n0,1,2\n"), "c.csv:1:8: output column 'phi1_deg'");
  EXPECT_CONTAINS(err("time_s,force_N\n0,1\n"), "unknown output column 'force_N' (known: q_mm");
  EXPECT_CONTAINS(err("time_s,q_mm,q_mm\n0,1,1\n"), "duplicate column 'q_mm'");
  EXPECT_CONTAINS(err("time_s,phi1_rad\n0,1\n"), "'phi1_rad' needs its partner 'phi2_rad'");
  EXPECT_CONTAINS(err("time_s,q_mm,curvature_per_m\n0,1,1\n"),
                  "c.csv:1:13: output column 'curvature_per_m' (beam) cannot be combined with "
                  "'q_mm'");
  EXPECT_CONTAINS(err("time_s,curvature1_per_m,curvature2_per_m\n0,1,1\n"),
                  "'curvature3_per_m' is missing");
  EXPECT_CONTAINS(err("time_s,tip_force_x_N,tip_force_y_N\n0,0,1\n"),
                  "needs the finger's desired motion");
  EXPECT_CONTAINS(err("time_s\n0\n"), "no output column");
  EXPECT_CONTAINS(err("time_s,q_mm\n0,abc\n"), "c.csv:2:3 (column 'q_mm'): 'abc' is not a number");
}

TEST(TrajectoryCsv, ReadsAFile) {
  const std::string path = ::testing::TempDir() + "smactl_trajectory_test.csv";
  {
    std::ofstream out(path);
    tr::write_trajectory(out,
                         tr::sample(tr::sinusoid({0.2, 0, 5, 0}), 5.0, 20.0, "curvature_per_m"));
  }
  const tr::Trajectory t = tr::read_trajectory_file(path);
  EXPECT_EQ(t.rows(), 101u);
  EXPECT_NEAR(t.column("curvature_per_m")[25], 0.2, 1e-12);
  std::remove(path.c_str());
  EXPECT_CONTAINS(message_of<tr::CsvError>([] { tr::read_trajectory_file("/nonexistent/x.csv"); }),
                  "/nonexistent/x.csv: cannot open file");
}

}  // namespace

namespace {

// Composed shapes: a multi-sine as a sum of waves and a piecewise sequence, from their specs.
TEST(ComposedWaveform, MultiSineIsTheSumOfItsTerms) {
  const tr::WaveSpec a = tr::parse_wave_spec("sinusoid:amplitude=1,period=12");
  const tr::WaveSpec b = tr::parse_wave_spec("sinusoid:amplitude=0.5,period=5");
  EXPECT_EQ(a.period_s, 12.0);
  EXPECT_EQ(b.duration_s, 0.0);
  const tr::Waveform w = tr::sum_of({a.wave, b.wave}, 5.5);
  for (double t : {0.0, 0.7, 3.0, 11.95, 37.3}) {
    const double y = 5.5 + std::sin(2 * pi * t / 12) + 0.5 * std::sin(2 * pi * t / 5);
    const double dy =
        2 * pi / 12 * std::cos(2 * pi * t / 12) + 0.5 * 2 * pi / 5 * std::cos(2 * pi * t / 5);
    EXPECT_NEAR(w(t), y, 1e-12) << t;
    EXPECT_NEAR(w.derivative(t), dy, 1e-12) << t;
  }
}

TEST(ComposedWaveform, SequencePlaysEachPieceOnItsOwnClockThenHoldsTheLast) {
  std::vector<tr::Piece> pieces;
  for (const char* spec : {"hold:value=6,duration=5", "ramp:from=6,to=7,duration=2",
                           "sinusoid:offset=7,amplitude=0.5,period=4,duration=8"}) {
    const tr::WaveSpec s = tr::parse_wave_spec(spec);
    pieces.push_back({s.wave, s.duration_s});
  }
  EXPECT_EQ(tr::total_duration_s(pieces), 15.0);
  const tr::Waveform w = tr::sequence_of(pieces);
  EXPECT_EQ(w(0), 6.0);
  EXPECT_EQ(w(4.9), 6.0);
  EXPECT_NEAR(w(6), 6.5, 1e-12);  // half way up the ramp
  EXPECT_NEAR(w.derivative(6), 0.5, 1e-12);
  EXPECT_NEAR(w(7), 7.0, 1e-12);           // the sinusoid starts at its offset going up
  EXPECT_NEAR(w(8), 7.5, 1e-12);           // a quarter period in
  EXPECT_NEAR(w(20), w(15 - 1e-9), 1e-6);  // held at the end
  EXPECT_EQ(w.derivative(20), 0.0);
}

TEST(ComposedWaveform, SpecsAreRefusedNamingTheKey) {
  const auto msg = [](const std::string& spec) {
    try {
      tr::parse_wave_spec(spec);
    } catch (const tr::TrajectoryError& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  EXPECT_NE(msg("sine:amplitude=1").find("unknown kind 'sine'"), std::string::npos);
  EXPECT_NE(msg("sinusoid:amplitude=x").find("key 'amplitude': 'x' is not a finite number"),
            std::string::npos);
  EXPECT_NE(msg("sinusoid:value=1").find("key 'value' does not apply to sinusoid"),
            std::string::npos);
  EXPECT_NE(msg("hold:duration=2").find("hold needs value="), std::string::npos);
  EXPECT_NE(msg("sinusoid:period=-1").find("period"), std::string::npos);
  EXPECT_NE(msg("ramp:from=1,to=2").find("ramp needs duration="), std::string::npos);
}

}  // namespace
