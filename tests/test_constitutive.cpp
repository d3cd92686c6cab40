// Property tests of the bilinear SMA model (thesis ch. 2): shape memory effect and pseudoelasticity
// on the default material; loops, drivers inverting each other, partials, tangents and rates
// against finite differences and Jet derivatives on three materials (ModelProperty); the ZOH
// thermal step.
#include <smactl/models/constitutive.hpp>
#include <smactl/models/material.hpp>
#include <smactl/models/thesis_wire.hpp>
#include <smactl/models/wire.hpp>

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <cmath>
#include <ostream>
#include <sstream>
#include <random>
#include <string>
#include <vector>

namespace smactl::models {
namespace {

using S = WireState<double>;

const Material& mat() { return default_material(); }
const BilinearCoefficients<double>& C() { return mat().coeffs; }

// The elastic-martensite and -austenite continuations make admissible states: m in [0,1]; xi in
// [0,1] unless m is 0 (xi <= 1) or 1 (xi >= 0).
void expect_admissible(const S& s, double tol = 1e-12) {
  EXPECT_GE(s.m, -tol);
  EXPECT_LE(s.m, 1 + tol);
  if (s.m > tol) {
    EXPECT_GE(s.xi, -tol) << "xi < 0 needs m = 0, m = " << s.m;
  }
  if (s.m < 1 - tol) {
    EXPECT_LE(s.xi, 1 + tol) << "xi > 1 needs m = 1, m = " << s.m;
  }
}

// Strain path through the driver, returning the final result.
DriverResult<double> strain_path(S s, const std::vector<double>& strains, double theta) {
  DriverResult<double> r;
  for (double e : strains) {
    r = stress_from_strain(C(), s, e, theta);
    s = r.state;
  }
  return r;
}

std::vector<double> ramp(double a, double b, int n) {
  std::vector<double> v;
  for (int i = 1; i <= n; ++i) v.push_back(a + (b - a) * i / n);
  return v;
}

// Austenite zero-stress strain at theta: on the m = 0 line where p = 0.
double austenite_zero_stress_strain(double theta) {
  const auto at = coefficients_at(C(), theta);
  const double xi = -at.p[0] / at.p[1];
  return at.e[0] + at.e[1] * xi;
}

TEST(ShapeMemoryEffect, ResidualStrainAt22CIsRecoveredAboveAf) {
  // Load at 22 C (between Ms and As) from austenite to 5 % strain, unload to zero stress.
  const double room = 22.0;
  DriverResult<double> r = strain_path(S{0, 0, room}, ramp(0, 0.05, 100), room);
  ASSERT_DOUBLE_EQ(r.state.m, 1.0) << "5 % strain at 22 C is beyond mf";
  S s = r.state;
  for (double p : ramp(r.stress_Pa, 0.0, 100)) {
    r = strain_from_stress(C(), s, p, room);
    s = r.state;
  }
  const double residual = r.strain;
  EXPECT_GT(residual, 0.02) << "unloaded martensite keeps its transformation strain";
  EXPECT_DOUBLE_EQ(s.m, 1.0) << "As > 22 C: no reverse transformation at zero stress";
  // Heat at zero stress above Af.
  const double af = transformation_temperatures(mat()).Af_C;
  for (double th : ramp(room, af + 10, 200)) {
    r = strain_from_stress(C(), s, 0.0, th);
    s = r.state;
  }
  EXPECT_DOUBLE_EQ(s.m, 0.0) << "fully austenitic above Af";
  EXPECT_NEAR(r.strain, austenite_zero_stress_strain(af + 10), 1e-12);
  EXPECT_LT(std::abs(r.strain), 0.1 * residual) << "the shape is recovered";
  // Cooling back to 22 C at zero stress keeps austenite (22 C > Ms) and returns to l_ref.
  for (double th : ramp(af + 10, room, 200)) {
    r = strain_from_stress(C(), s, 0.0, th);
    s = r.state;
  }
  EXPECT_DOUBLE_EQ(s.m, 0.0);
  EXPECT_NEAR(r.strain, 0.0, 1e-12) << "l_ref is the unloaded austenite at 22 C (§3.2)";
}

TEST(Pseudoelasticity, LoopClosesAt75C) {
  const double hot = 75.0;
  const S start{0, 0, hot};
  const DriverResult<double> first = stress_from_strain(C(), start, 0.0, hot);
  std::vector<double> load = ramp(0.0, 0.06, 120), unload = ramp(0.06, 0.0, 120);
  S s = first.state;
  std::vector<double> p_load, p_unload;
  bool saw_am = false, saw_ma = false;
  for (double e : load) {
    const auto r = stress_from_strain(C(), s, e, hot);
    s = r.state;
    p_load.push_back(r.stress_Pa);
    saw_am |= r.branch == Branch::am;
  }
  EXPECT_DOUBLE_EQ(s.m, 1.0);
  for (double e : unload) {
    const auto r = stress_from_strain(C(), s, e, hot);
    s = r.state;
    p_unload.push_back(r.stress_Pa);
    saw_ma |= r.branch == Branch::ma;
  }
  EXPECT_TRUE(saw_am);
  EXPECT_TRUE(saw_ma);
  EXPECT_DOUBLE_EQ(s.m, 0.0) << "at 75 C (> Af) unloading retransforms completely";
  EXPECT_NEAR(p_unload.back(), first.stress_Pa, 1e-6) << "the loop closes (Pa)";
  // Hysteresis: at 3 % strain (index 59 of both ramps) unloading runs well below loading.
  ASSERT_NEAR(load[59], 0.03, 1e-15);
  ASSERT_NEAR(unload[59], 0.03, 1e-15);
  EXPECT_GT(p_load[59] - p_unload[59], 50e6) << "a hysteresis of tens of MPa";
}

// ---- property tests on several materials
//
// niti-default has the temperature slopes of e2, e4, p2 and p4 exactly zero, so that an error in
// any term they multiply cannot show on it. The same properties also run on niti-synthetic (all
// 16 coefficients non-zero) and on a held-out-style material whose elastic lines (moduli and
// transformation strain) move with temperature, over another temperature range.

struct MaterialCase {
  std::string label;
  Material material;
  double strain_target_max = 0;  ///< random strain targets of partial loops and cycles in [0, this]
  double strain_walk_max = 0;    ///< random histories clamp the strain to [0, this]
  double martensite_theta_C = 0; ///< a temperature where loading to martensite_strain ends at m = 1
  double martensite_strain = 0;
};

void PrintTo(const MaterialCase& c, std::ostream* os) { *os << c.label; }

/// Strain of the mf vertex (m = xi = 1) at theta.
double mf_strain(const Material& m, double theta) { return strain_stress(m.coeffs, S{1, 1, theta}).strain; }

/// Strain ranges of a material other than the default: beyond mf at the hot end of its range by
/// as much as the default's ranges are beyond its own.
MaterialCase derived_case(const std::string& label, const Material& m) {
  const double mf_hot = std::max(mf_strain(m, m.theta_min_C), mf_strain(m, m.theta_max_C));
  const double cold = m.theta_min_C + 2.0;
  return {label, m, mf_hot + 0.0008, mf_hot + 0.0058, cold, mf_strain(m, cold) + 0.015};
}

/// A material none of the model code was written against: datasheet terms of its own (with
/// thermal expansion), its vertices' slopes then moved so that the moduli and the transformation
/// strain change with temperature (all 16 coefficients non-zero), valid on 15-110 C.
Material held_out_material() {
  TransformationTerms t{28, 12, 33, 52, 7.6, 6.1, 62, 26, 0.043, 1.1e-5, 22.0};
  VertexLines v = vertices_from_coefficients(coefficients_from_transformation_terms(t));
  // (strain slope, stress slope) factors per vertex, and extra strain slopes (1/K) that make the
  // austenite and martensite moduli and the transformation strain depend on temperature
  const auto move = [](VertexLine& l, double fe, double fp, double de_per_K) {
    l.e0 -= de_per_K * 22.0;
    l.e_per_K = l.e_per_K * fe + de_per_K;
    l.p0_Pa += l.p_Pa_per_K * 22.0 * (1 - fp);
    l.p_Pa_per_K *= fp;
  };
  move(v.af, 1.05, 0.97, 2e-6);
  move(v.ms, 0.94, 1.06, 9e-6);
  move(v.mf, 1.03, 0.95, 1.6e-5);
  move(v.as, 0.96, 1.04, -4e-6);
  Material m;
  m.name = "held-out";
  m.theta_min_C = 15.0;
  m.theta_max_C = 110.0;
  m.coeffs = coefficients_from_vertices(v);
  validate(m, "held-out test material");
  return m;
}

std::vector<MaterialCase> material_cases() {
  std::vector<MaterialCase> cases;
  cases.push_back({"niti_default", default_material(), 0.065, 0.07, 22.0, 0.055});
  cases.push_back(derived_case(
      "niti_synthetic", load_material_file(std::string(SMACTL_SOURCE_DIR) + "/examples/materials/niti-synthetic.yaml")));
  cases.push_back(derived_case("held_out", held_out_material()));
  return cases;
}

class ModelProperty : public ::testing::TestWithParam<MaterialCase> {
 protected:
  const Material& material() const { return GetParam().material; }
  const BilinearCoefficients<double>& c() const { return GetParam().material.coeffs; }
  double lo() const { return material().theta_min_C; }
  double hi() const { return material().theta_max_C; }
  /// theta_min + fraction of the range
  double theta_at(double fraction) const { return lo() + (hi() - lo()) * fraction; }

  // Strain path through the driver, returning the final result.
  DriverResult<double> strain_path(S s, const std::vector<double>& strains, double theta) const {
    DriverResult<double> r;
    for (double e : strains) {
      r = stress_from_strain(c(), s, e, theta);
      s = r.state;
    }
    return r;
  }

  // Outer loop at theta: stress bounds at strain e from the two envelopes (loading from
  // austenite, unloading from martensite).
  std::pair<double, double> envelope(double e, double theta) const {
    const double lower = stress_from_strain(c(), S{1, 1, theta}, e, theta).stress_Pa;
    const double upper = stress_from_strain(c(), S{0, 0, theta}, e, theta).stress_Pa;
    return {lower, upper};
  }

  // A random walk in (strain, temperature) through the loop, with the driver's states, starting
  // in austenite 20 K above the cold end of the range.
  struct History {
    std::vector<double> e, p, theta;
    std::vector<S> states;
  };
  S history_start() const { return S{0, 0, lo() + 20}; }
  History random_history(unsigned seed, int n) const {
    std::mt19937 rng(seed);
    std::normal_distribution<double> de(0.0, 0.0015), dth(0.0, 1.5);
    History h;
    S s = history_start();
    double e = 0.01, th = s.theta_C;
    for (int i = 0; i < n; ++i) {
      e = std::clamp(e + de(rng), 0.0, GetParam().strain_walk_max);
      th = std::clamp(th + dth(rng), lo(), hi());
      const auto r = stress_from_strain(c(), s, e, th);
      s = r.state;
      h.e.push_back(e);
      h.p.push_back(r.stress_Pa);
      h.theta.push_back(th);
      h.states.push_back(s);
    }
    return h;
  }
};

INSTANTIATE_TEST_SUITE_P(Materials, ModelProperty, ::testing::ValuesIn(material_cases()),
                         [](const ::testing::TestParamInfo<MaterialCase>& i) { return i.param.label; });

TEST_P(ModelProperty, MaterialHasWhatTheSuiteRunsOn) {
  // the other materials' slopes of e2, e4, p2, p4 are non-zero (default: exactly zero)
  const BilinearCoefficients<double>& k = c();
  if (GetParam().label == "niti_default") {
    for (int i : {1, 3}) {
      EXPECT_EQ(k.e_per_K[i], 0.0);
      EXPECT_EQ(k.p_Pa_per_K[i], 0.0);
    }
    return;
  }
  for (int i = 0; i < 4; ++i) {
    EXPECT_NE(k.e_per_K[i], 0.0) << i;
    EXPECT_NE(k.e[i], 0.0) << i;
    EXPECT_NE(k.p_Pa_per_K[i], 0.0) << i;
    EXPECT_NE(k.p_Pa[i], 0.0) << i;
  }
  // the elastic moduli of both pure phases change with temperature by more than 0.1 % over the range
  for (double m : {0.0, 1.0}) {
    const double at_lo = fem_modulus(k, S{m, 0.5, lo()}, Branch::elastic);
    const double at_hi = fem_modulus(k, S{m, 0.5, hi()}, Branch::elastic);
    EXPECT_GT(std::abs(at_hi - at_lo), 1e-3 * std::abs(at_lo)) << "m = " << m;
  }
}

TEST_P(ModelProperty, PartialLoopsStayInsideTheOuterLoopAndKeepMInRange) {
  std::mt19937 rng(7);
  for (double theta : {lo() + 2, lo() + 30, lo() + 55}) {  // default: 22, 50, 75 C
    S s{0, 0, theta};
    std::uniform_real_distribution<double> target(0.0, GetParam().strain_target_max);
    double e = 0;
    for (int cycle = 0; cycle < 40; ++cycle) {
      const double goal = target(rng);
      for (double ei : ramp(e, goal, 25)) {
        const auto r = stress_from_strain(c(), s, ei, theta);
        s = r.state;
        expect_admissible(s);
        const auto [lower, upper] = envelope(ei, theta);
        EXPECT_GE(r.stress_Pa, lower - 1e-3) << "theta " << theta << " strain " << ei;
        EXPECT_LE(r.stress_Pa, upper + 1e-3) << "theta " << theta << " strain " << ei;
      }
      e = goal;
    }
  }
}

TEST_P(ModelProperty, ClosedStrainCycleReturnsToItsStartState) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 50; ++trial) {
    const double theta = theta_at(u(rng));
    // A start state anywhere in the loop, reached by a strain path.
    S s = strain_path(S{0, 0, theta}, ramp(0, GetParam().strain_target_max * u(rng), 30), theta).state;
    const double e0 = strain_stress(c(), s).strain;
    const double e_hi = e0 + 0.03 * u(rng), e_lo = std::max(0.0, e0 - 0.03 * u(rng));
    std::vector<double> cycle = ramp(e0, e_hi, 20);
    for (double x : ramp(e_hi, e_lo, 40)) cycle.push_back(x);
    for (double x : ramp(e_lo, e0, 20)) cycle.push_back(x);
    const S after_one = strain_path(s, cycle, theta).state;
    const S after_two = strain_path(after_one, cycle, theta).state;
    // After one cycle the state sits on the cycle's closed loop: the next cycle returns to it.
    EXPECT_NEAR(after_two.m, after_one.m, 1e-12);
    EXPECT_NEAR(after_two.xi, after_one.xi, 1e-9);
  }
  // From a pure phase an elastic cycle returns at once.
  const double th = GetParam().martensite_theta_C;
  const S mart = strain_path(S{0, 0, th}, ramp(0, GetParam().martensite_strain, 50), th).state;
  ASSERT_DOUBLE_EQ(mart.m, 1.0);
  const double e0 = strain_stress(c(), mart).strain;
  std::vector<double> cyc = ramp(e0, e0 + 0.005, 10);
  for (double x : ramp(e0 + 0.005, e0, 10)) cyc.push_back(x);
  const S back = strain_path(mart, cyc, th).state;
  EXPECT_DOUBLE_EQ(back.m, 1.0);
  EXPECT_NEAR(back.xi, mart.xi, 1e-12);
}

TEST_P(ModelProperty, DriversInvertEachOtherOnRandomHistories) {
  // The stress driver gives the strain driver's history back at every step; so does the
  // temperature driver (strain + stress -> temperature), here step by step from its own states.
  // On niti-default every step must invert exactly. On the other materials each step that does
  // not is counted by kind, reported, and the walk resumes from the history's state (every other
  // step is still checked):
  //  - out_of_range: the elastic trial's root lies outside the material's range and the
  //    transformation sides were not tried (a mended defect: must stay at zero);
  //  - no_solution although the history's state is one: of the elastic trial's two roots the one
  //    nearest the previous temperature was taken although its xi left [0, 1] (mended: zero);
  //  - another preimage: the elastic trial at the previous m has an admissible root that gives
  //    the same strain and stress (checked) at a temperature far from the previous one, and
  //    §2.4.3 takes it first although the history moved along a transformation side near the
  //    previous temperature (where austenite's elastic line slides almost along itself with
  //    temperature, pi_theta near zero, the elastic root is ill-conditioned). The inverse is not
  //    unique there; the test is then marked skipped with the count.
  const TemperatureDriverOptions topt = material().temperature_driver_options();
  const bool strict = GetParam().label == "niti_default";
  int transformation_steps = 0, out_of_range = 0, missed = 0, other_preimage = 0;
  std::string first_out_of_range, first_missed, first_other_preimage;
  for (unsigned seed = 1; seed <= 20; ++seed) {
    const History h = random_history(seed, 400);
    S from_stress = history_start(), from_temp = history_start();
    for (std::size_t i = 0; i < h.e.size(); ++i) {
      const auto rs = strain_from_stress(c(), from_stress, h.p[i], h.theta[i]);
      ASSERT_NEAR(rs.strain, h.e[i], 1e-9) << "seed " << seed << " step " << i;
      ASSERT_NEAR(rs.state.m, h.states[i].m, 1e-9);
      from_stress = rs.state;
      const auto rt = temperature_from_strain_stress(c(), from_temp, h.e[i], h.p[i], topt);
      const auto where = [&] {
        std::ostringstream os;
        os.precision(17);
        os << "seed " << seed << " step " << i << ": e " << h.e[i] << ", p " << h.p[i] << " Pa from (m "
           << from_temp.m << ", xi " << from_temp.xi << ", theta " << from_temp.theta_C << "): driver (m "
           << rt.state.m << ", xi " << rt.state.xi << ", theta " << rt.state.theta_C << ", " << to_string(rt.branch)
           << ", " << to_string(rt.status) << "), history (m " << h.states[i].m << ", xi " << h.states[i].xi
           << ", theta " << h.theta[i] << ")";
        return os.str();
      };
      const bool inverted = rt.status == DriverStatus::ok && std::abs(rt.state.theta_C - h.theta[i]) <= 1e-9 &&
                            std::abs(rt.state.m - h.states[i].m) <= 1e-9 && std::abs(rt.state.xi - h.states[i].xi) <= 1e-9;
      if (!inverted && !strict) {
        if (rt.status == DriverStatus::out_of_range) {
          if (out_of_range++ == 0) first_out_of_range = where();
          from_temp = h.states[i];
          continue;
        }
        if (rt.status == DriverStatus::no_solution) {
          if (missed++ == 0) first_missed = where();
          from_temp = h.states[i];
          continue;
        }
        const auto back = strain_stress(c(), rt.state);
        const bool admissible = rt.state.m >= -1e-12 && rt.state.m <= 1 + 1e-12 &&
                                (rt.state.m <= 1e-12 || rt.state.xi >= -1e-12) &&
                                (rt.state.m >= 1 - 1e-12 || rt.state.xi <= 1 + 1e-12);
        if (rt.status == DriverStatus::ok && admissible && std::abs(back.strain - h.e[i]) <= 1e-12 &&
            std::abs(back.stress_Pa - h.p[i]) <= 1e-3) {
          if (other_preimage++ == 0) first_other_preimage = where();
          from_temp = h.states[i];
          continue;
        }
      }
      ASSERT_EQ(rt.status, DriverStatus::ok) << where();
      ASSERT_NEAR(rt.state.theta_C, h.theta[i], 1e-9) << where();
      ASSERT_NEAR(rt.state.m, h.states[i].m, 1e-9) << where();
      ASSERT_NEAR(rt.state.xi, h.states[i].xi, 1e-9) << where();
      transformation_steps += rt.branch != Branch::elastic;
      from_temp = rt.state;
    }
  }
  EXPECT_GT(transformation_steps, 200) << "the histories must exercise AM and MA";
  // The first two are defects of the driver, mended: they must not come back.
  EXPECT_EQ(out_of_range, 0) << first_out_of_range;
  EXPECT_EQ(missed, 0) << first_missed;
  if (out_of_range + missed + other_preimage > 0) {
    GTEST_SKIP() << GetParam().label << ": the temperature driver does not invert " << out_of_range + missed + other_preimage
                 << " of 8000 steps (every other step inverts): " << out_of_range
                 << " out_of_range without trying the transformation sides"
                 << (out_of_range ? " (first: " + first_out_of_range + ")" : std::string()) << "; " << missed
                 << " no_solution, the admissible root of the elastic trial's quadratic not tried"
                 << (missed ? " (first: " + first_missed + ")" : std::string()) << "; " << other_preimage
                 << " another admissible preimage far from the previous temperature taken by the elastic trial"
                 << (other_preimage ? " (first: " + first_other_preimage + ")" : std::string());
  }
}

TEST_P(ModelProperty, StateInverseRoundTripsTheBilinearMap) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < 1000; ++i) {
    const S s{u(rng), u(rng), theta_at(u(rng))};
    const auto es = strain_stress(c(), s);
    const auto back = state_from_strain_stress(c(), es.strain, es.stress_Pa, s.theta_C);
    ASSERT_TRUE(back.has_value());
    EXPECT_NEAR(back->m, s.m, 1e-9);
    EXPECT_NEAR(back->xi, s.xi, 1e-9);
  }
}

// ---- partials, tangents and rates against finite differences of the drivers

TEST_P(ModelProperty, PartialsMatchFiniteDifferencesOfTheBilinearMap) {
  // 2.27-2.28 directly: every partial of (e, p) in (m, xi, theta)
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < 200; ++i) {
    const S s{u(rng), u(rng), theta_at(u(rng))};
    const Partials<double> d = partials(c(), s);
    const auto at = [&](double dm, double dxi, double dth) {
      return strain_stress(c(), S{s.m + dm, s.xi + dxi, s.theta_C + dth});
    };
    const double h = 1e-6, hth = 1e-3;
    const auto dm_p = at(h, 0, 0), dm_m = at(-h, 0, 0), dx_p = at(0, h, 0), dx_m = at(0, -h, 0);
    const auto dt_p = at(0, 0, hth), dt_m = at(0, 0, -hth);
    EXPECT_NEAR(d.e_m, (dm_p.strain - dm_m.strain) / (2 * h), 1e-8);
    EXPECT_NEAR(d.e_xi, (dx_p.strain - dx_m.strain) / (2 * h), 1e-8);
    EXPECT_NEAR(d.e_theta, (dt_p.strain - dt_m.strain) / (2 * hth), 1e-10);
    EXPECT_NEAR(d.p_m, (dm_p.stress_Pa - dm_m.stress_Pa) / (2 * h), 1e-6 * std::abs(d.p_m) + 1.0);
    EXPECT_NEAR(d.p_xi, (dx_p.stress_Pa - dx_m.stress_Pa) / (2 * h), 1e-6 * std::abs(d.p_xi) + 1.0);
    EXPECT_NEAR(d.p_theta, (dt_p.stress_Pa - dt_m.stress_Pa) / (2 * hth), 1e-6 * std::abs(d.p_theta) + 1e-2)
        << "m " << s.m << " xi " << s.xi << " theta " << s.theta_C;
  }
}

TEST_P(ModelProperty, ElasticTangentsMatchFiniteDifferences) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.05, 0.95);
  for (int i = 0; i < 200; ++i) {
    const S s{u(rng), u(rng), theta_at(u(rng))};
    const double e = strain_stress(c(), s).strain;
    const double h = 1e-7, hth = 1e-4;
    const auto p = [&](double ee, double th) { return stress_from_strain(c(), s, ee, th).stress_Pa; };
    const Tangent<double> t = tangent(c(), s, Branch::elastic);
    const double fd_e = (p(e + h, s.theta_C) - p(e - h, s.theta_C)) / (2 * h);
    const double fd_th = (p(e, s.theta_C + hth) - p(e, s.theta_C - hth)) / (2 * hth);
    EXPECT_NEAR(t.pi_e_Pa, fd_e, 1e-6 * std::abs(fd_e));
    EXPECT_NEAR(t.pi_theta_Pa_per_K, fd_th, 1e-5 * std::abs(t.pi_e_Pa) * 1e-4 + 1e-3);
    EXPECT_DOUBLE_EQ(fem_modulus(c(), s, Branch::elastic), t.pi_e_Pa);  // 5.31 = 2.31's pi_e
  }
}

TEST_P(ModelProperty, TransformationTangentsMatchOneSidedFiniteDifferences) {
  std::mt19937 rng(6);
  std::uniform_real_distribution<double> u(0.05, 0.95);
  for (int i = 0; i < 200; ++i) {
    const double m = u(rng), th = theta_at(u(rng));
    for (const bool am : {true, false}) {
      const S s{m, am ? 1.0 : 0.0, th};
      const double e = strain_stress(c(), s).strain;
      // Moving into the transformation: AM loads (+e), MA unloads (-e).
      const double h = am ? 1e-7 : -1e-7;
      const auto r = stress_from_strain(c(), s, e + h, th);
      ASSERT_EQ(r.branch, am ? Branch::am : Branch::ma);
      const double p0 = strain_stress(c(), s).stress_Pa;
      const Tangent<double> t = tangent(c(), s, r.branch);
      EXPECT_NEAR(t.pi_e_Pa, (r.stress_Pa - p0) / h, 1e-6 * std::abs(t.pi_e_Pa));
      // pi_theta: heating at fixed strain on the AM side unloads elastically (xi drops), so the
      // transformation pi_theta is the rate at fixed strain of a state kept on the side: cooling
      // on the AM side, heating on the MA side.
      const double hth = am ? -1e-4 : 1e-4;
      const auto rt = stress_from_strain(c(), s, e, th + hth);
      ASSERT_EQ(rt.branch, am ? Branch::am : Branch::ma);
      EXPECT_NEAR(t.pi_theta_Pa_per_K, (rt.stress_Pa - p0) / hth, 1e-6 * std::abs(t.pi_theta_Pa_per_K) + 1.0);
      EXPECT_DOUBLE_EQ(fem_modulus(c(), s, r.branch), t.pi_e_Pa);  // 5.32
    }
  }
}

TEST_P(ModelProperty, ForceTangentsMatchFiniteDifferences) {
  const WireGeometry g{0.1785, 0.06e-6};
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> u(0.05, 0.95);
  for (int i = 0; i < 100; ++i) {
    const S s{u(rng), u(rng), theta_at(u(rng))};
    const auto es = strain_stress(c(), s);
    const double f = force_from_strain_stress(es.strain, es.stress_Pa, g);
    const auto force = [&](double e, double th) {
      return force_from_strain_stress(e, stress_from_strain(c(), s, e, th).stress_Pa, g);
    };
    const ForceTangent<double> F = force_tangent(tangent(c(), s, Branch::elastic), es.strain, f, g.a_ref_m2);
    const double h = 1e-7, hth = 1e-4;
    EXPECT_NEAR(F.F_e_N, (force(es.strain + h, s.theta_C) - force(es.strain - h, s.theta_C)) / (2 * h),
                1e-6 * std::abs(F.F_e_N));
    EXPECT_NEAR(F.F_theta_N_per_K,
                (force(es.strain, s.theta_C + hth) - force(es.strain, s.theta_C - hth)) / (2 * hth),
                1e-6 * std::abs(F.F_e_N) * 1e-4 + 1e-6);
  }
}

TEST_P(ModelProperty, ElasticAndTransformationRatesMatchDriverDifferences) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(0.05, 0.95), sgn(-1.0, 1.0);
  for (int i = 0; i < 200; ++i) {
    // Elastic (2.62): prescribe e_dot, theta_dot; p_dot from 2.35; recover theta_dot, xi_dot.
    const S s{u(rng), u(rng), theta_at(u(rng))};
    const double e_dot = 1e-3 * sgn(rng), th_dot = 2.0 * sgn(rng);
    const Tangent<double> t = tangent(c(), s, Branch::elastic);
    const double p_dot = t.pi_e_Pa * e_dot + t.pi_theta_Pa_per_K * th_dot;
    const StateRates<double> r = rates_for_strain_stress_rates(c(), s, Branch::elastic, e_dot, p_dot);
    EXPECT_NEAR(r.theta_dot_K_per_s, th_dot, 1e-9 * std::abs(th_dot) + 1e-9);
    const double dt = 1e-6;
    const double e = strain_stress(c(), s).strain;
    const auto next = stress_from_strain(c(), s, e + e_dot * dt, s.theta_C + th_dot * dt);
    EXPECT_NEAR(r.coordinate_dot, (next.state.xi - s.xi) / dt, 1e-5 * std::abs(r.coordinate_dot) + 1e-6);
    EXPECT_NEAR((next.stress_Pa - strain_stress(c(), s).stress_Pa) / dt, p_dot, 1e-5 * std::abs(p_dot) + 1.0);
  }
  for (int i = 0; i < 200; ++i) {
    // AM (2.63): on xi = 1 loading at fixed temperature.
    const S s{u(rng), 1.0, theta_at(u(rng))};
    const double e_dot = 1e-3;
    const Tangent<double> t = tangent(c(), s, Branch::am);
    const double p_dot = t.pi_e_Pa * e_dot;
    const StateRates<double> r = rates_for_strain_stress_rates(c(), s, Branch::am, e_dot, p_dot);
    EXPECT_NEAR(r.theta_dot_K_per_s, 0.0, 1e-9);
    const double dt = 1e-6, e = strain_stress(c(), s).strain;
    const auto next = stress_from_strain(c(), s, e + e_dot * dt, s.theta_C);
    EXPECT_NEAR(r.coordinate_dot, (next.state.m - s.m) / dt, 1e-5 * std::abs(r.coordinate_dot));
    EXPECT_EQ(branch_for_rates(c(), s, e_dot, 0.0), Branch::am);
    EXPECT_EQ(branch_for_rates(c(), s, -e_dot, 0.0), Branch::elastic);
  }
}

TEST_P(ModelProperty, InterpolatedTemperatureRateBlendsTowardsTheSideAhead) {
  // 2.65-2.66: a = xi when xi_dot < 0 (heading for the MA side), 1 - xi when xi_dot > 0 (the AM
  // side). Stress rising and falling at fixed strain: which way xi moves depends on the material.
  const double e_dot = 0.0;
  const double th = lo() + 30;  // default: 50 C
  int towards_ma = 0, towards_am = 0;
  for (double xi : {1.0, 0.75, 0.5, 0.25, 0.0}) {
    for (double p_dot : {1e6, -1e6}) {
      const S s{0.5, xi, th};
      const auto el = rates_for_strain_stress_rates(c(), s, Branch::elastic, e_dot, p_dot);
      ASSERT_NE(el.coordinate_dot, 0.0);
      const bool heads_ma = el.coordinate_dot < 0.0;
      const auto side = rates_for_strain_stress_rates(c(), s, heads_ma ? Branch::ma : Branch::am, e_dot, p_dot);
      const double a = heads_ma ? xi : 1 - xi;
      (heads_ma ? towards_ma : towards_am) += 1;
      const double blended = interpolated_temperature_rate(c(), s, Branch::elastic, e_dot, p_dot);
      EXPECT_NEAR(blended, a * el.theta_dot_K_per_s + (1 - a) * side.theta_dot_K_per_s,
                  1e-12 * std::abs(el.theta_dot_K_per_s))
          << "xi " << xi << " p_dot " << p_dot;
    }
  }
  EXPECT_EQ(towards_ma, 5);
  EXPECT_EQ(towards_am, 5);
  // Outside the loop and at pure phases heading for a side that cannot transform: pure 2.62.
  const S aust{0.0, -0.5, th};
  EXPECT_DOUBLE_EQ(interpolated_temperature_rate(c(), aust, Branch::elastic, 1e-3, 0.0),
                   rates_for_strain_stress_rates(c(), aust, Branch::elastic, 1e-3, 0.0).theta_dot_K_per_s);
  const S aust_in{0.0, 0.5, th};
  const S mart_in{1.0, 0.5, th};
  for (double p_dot : {1e6, -1e6}) {
    // m = 0 heading for xi = 0 (af), m = 1 heading for xi = 1 (mf): pure 2.62; the other way a blend
    for (const S& s : {aust_in, mart_in}) {
      const auto el = rates_for_strain_stress_rates(c(), s, Branch::elastic, 0.0, p_dot);
      const bool heads_ma = el.coordinate_dot < 0.0;
      const bool cannot = (heads_ma && s.m == 0.0) || (!heads_ma && s.m == 1.0);
      const double blended = interpolated_temperature_rate(c(), s, Branch::elastic, 0.0, p_dot);
      if (cannot) {
        EXPECT_DOUBLE_EQ(blended, el.theta_dot_K_per_s) << "m " << s.m << " p_dot " << p_dot;
      } else {
        const auto side = rates_for_strain_stress_rates(c(), s, heads_ma ? Branch::ma : Branch::am, 0.0, p_dot);
        EXPECT_NEAR(blended, 0.5 * el.theta_dot_K_per_s + 0.5 * side.theta_dot_K_per_s,
                    1e-12 * std::abs(el.theta_dot_K_per_s)) << "m " << s.m << " p_dot " << p_dot;
      }
    }
  }
}

// ---- Jet derivatives through the drivers equal finite differences

using J = ceres::Jet<double, 2>;

TEST_P(ModelProperty, JetStrainDriverMatchesFiniteDifferences) {
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> u(0.05, 0.95);
  for (int i = 0; i < 200; ++i) {
    const S s{u(rng), i % 3 == 0 ? 1.0 : u(rng), theta_at(u(rng))};
    const double e = strain_stress(c(), s).strain + (i % 3 == 0 ? 1e-4 : 0.0);
    const J ej(e, 0), thj(s.theta_C, 1);
    const WireState<J> sj{J(s.m), J(s.xi), J(s.theta_C)};
    const auto rj = stress_from_strain(c(), sj, ej, thj);
    const auto p = [&](double ee, double th) { return stress_from_strain(c(), s, ee, th).stress_Pa; };
    const double h = 1e-8, hth = 1e-5;
    EXPECT_NEAR(rj.stress_Pa.v[0], (p(e + h, s.theta_C) - p(e - h, s.theta_C)) / (2 * h),
                1e-5 * std::abs(rj.stress_Pa.v[0]));
    EXPECT_NEAR(rj.stress_Pa.v[1], (p(e, s.theta_C + hth) - p(e, s.theta_C - hth)) / (2 * hth),
                1e-5 * std::abs(rj.stress_Pa.v[1]) + 10.0);
    // the same value: to rounding, since a Jet divides by multiplying with the reciprocal
    EXPECT_NEAR(rj.stress_Pa.a, p(e, s.theta_C), 1e-14 * std::abs(p(e, s.theta_C)));
  }
}

TEST_P(ModelProperty, JetTemperatureDriverMatchesFiniteDifferences) {
  const TemperatureDriverOptions topt = material().temperature_driver_options();
  const History h = random_history(99, 300);
  S prev = history_start();
  int checked = 0;
  for (std::size_t i = 0; i < h.e.size(); ++i) {
    const WireState<J> pj{J(prev.m), J(prev.xi), J(prev.theta_C)};
    const auto rj = temperature_from_strain_stress(c(), pj, J(h.e[i], 0), J(h.p[i], 1), topt);
    const auto th = [&](double e, double p) {
      return temperature_from_strain_stress(c(), prev, e, p, topt).state.theta_C;
    };
    const auto base = temperature_from_strain_stress(c(), prev, h.e[i], h.p[i], topt);
    // Central differences are valid away from the branch switches.
    const double de = 1e-9, dp = 1e-2;
    const auto up = temperature_from_strain_stress(c(), prev, h.e[i] + de, h.p[i], topt);
    const auto dn = temperature_from_strain_stress(c(), prev, h.e[i] - de, h.p[i], topt);
    const auto upp = temperature_from_strain_stress(c(), prev, h.e[i], h.p[i] + dp, topt);
    const auto dnp = temperature_from_strain_stress(c(), prev, h.e[i], h.p[i] - dp, topt);
    if (up.branch == base.branch && dn.branch == base.branch && upp.branch == base.branch &&
        dnp.branch == base.branch) {
      const double fd_e = (th(h.e[i] + de, h.p[i]) - th(h.e[i] - de, h.p[i])) / (2 * de);
      const double fd_p = (th(h.e[i], h.p[i] + dp) - th(h.e[i], h.p[i] - dp)) / (2 * dp);
      EXPECT_NEAR(rj.state.theta_C.v[0], fd_e, 1e-4 * std::abs(fd_e) + 1e-3);
      EXPECT_NEAR(rj.state.theta_C.v[1], fd_p, 1e-4 * std::abs(fd_p) + 1e-12);
      ++checked;
    }
    prev = base.state;
  }
  EXPECT_GT(checked, 250);
}

TEST_P(ModelProperty, JetWithRespectToMaterialCoefficients) {
  // Identification differentiates the stress with respect to the 16 coefficients.
  const S s{0.4, 0.7, lo() + 25};  // default: 45 C
  const double e = strain_stress(c(), s).strain + 0.002;  // pushes onto AM
  for (int k = 0; k < 4; ++k) {
    BilinearCoefficients<J> cj = c().cast<J>();
    cj.p_Pa[k].v[0] = 1.0;
    cj.e[k].v[1] = 1.0;
    const WireState<J> sj{J(s.m), J(s.xi), J(s.theta_C)};
    const auto rj = stress_from_strain(cj, sj, J(e), J(s.theta_C));
    const auto stress_with = [&](double dp, double de) {
      BilinearCoefficients<double> cc = c();
      cc.p_Pa[k] += dp;
      cc.e[k] += de;
      return stress_from_strain(cc, s, e, s.theta_C).stress_Pa;
    };
    const double hp = 1e-1, he = 1e-9;
    EXPECT_NEAR(rj.stress_Pa.v[0], (stress_with(hp, 0) - stress_with(-hp, 0)) / (2 * hp), 1e-6);
    EXPECT_NEAR(rj.stress_Pa.v[1], (stress_with(0, he) - stress_with(0, -he)) / (2 * he),
                1e-5 * std::abs(rj.stress_Pa.v[1]) + 1e3);
  }
}

// ---- degenerate and two-root cases of the temperature driver

TEST(TemperatureDriver, DegenerateLineIsDetectedAndResolvedDeterministically) {
  // Moduli-only material: the austenite line does not move with temperature (pi_theta = 0).
  TransformationTerms t{15, 5, 25, 35, 7, 7, 40, 20, 0.04, 0.0, 22.0};
  Material m;
  m.coeffs = coefficients_from_transformation_terms(t);
  validate(m, "test");
  ASSERT_NEAR(tangent(m.coeffs, S{0, 0.3, 50}, Branch::elastic).pi_theta_Pa_per_K, 0.0, 1e-6);
  // A point on the austenite line at low stress: any theta where it is below the AM side works.
  const double e = 0.002, p = 40e9 * e;
  TemperatureDriverOptions opt;
  opt.target_C = 60.0;
  const auto r = temperature_from_strain_stress(m.coeffs, S{0, 0, 30}, e, p, opt);
  EXPECT_EQ(r.status, DriverStatus::degenerate);
  EXPECT_DOUBLE_EQ(r.state.theta_C, 60.0) << "the target, where admissible";
  // Target too cold: the point would lie beyond the AM side there; the nearest admissible theta
  // puts it exactly on the AM side (xi = 1).
  opt.target_C = -50.0;
  const auto r2 = temperature_from_strain_stress(m.coeffs, S{0, 0, 30}, e, p, opt);
  EXPECT_EQ(r2.status, DriverStatus::degenerate);
  EXPECT_NEAR(r2.state.xi, 1.0, 1e-12);
  const double theta_ms = t.Ms_C + p / (t.slope_M_MPa_per_K * 1e6);  // p_ms(theta) = p
  EXPECT_NEAR(r2.state.theta_C, theta_ms, 1e-9);
}

TEST(TemperatureDriver, TwoRootsTakeTheInRangeRootNearestTheTarget) {
  // (theta - 30)(theta - 80) = 0 written as a fixed-m line: Ae = 0, Be = 1 (xi = e), Ap, Bp
  // chosen so that (p - Ap) Be - (e - Ae) Bp is that quadratic for e = 0.5, p = 0.
  detail::AffineLine<double> l{0, 0, 0, 1, 0, 0, 0, 0};
  // (p - (pa th + pb)) * 1 - e * (Pa th + Pb) with p = 0, e = 0.5 must be -(th^2 - 110 th + 2400)
  // -> needs a th^2 term: use Be = th (Ea = 1, Eb = 0) and Ae = 0: (p - Ap) th - e Bp.
  l = {0, 0, 1, 0, 1, -110, 0, 4800};  // (0 - th + 110) th - 0.5 (4800) = -(th^2 - 110 th + 2400)
  TemperatureDriverOptions opt;
  opt.theta_min_C = 20;
  opt.theta_max_C = 100;
  double theta = 0, xi = 0;
  auto c = detail::solve_line_temperature(l, 0.5, 0.0, -1e300, 1e300, 35.0, opt, theta, xi);
  ASSERT_TRUE(c.found);
  EXPECT_NEAR(theta, 30.0, 1e-9);
  c = detail::solve_line_temperature(l, 0.5, 0.0, -1e300, 1e300, 70.0, opt, theta, xi);
  EXPECT_NEAR(theta, 80.0, 1e-9);
  opt.theta_max_C = 50;  // 80 is now outside the range: the in-range root wins over nearness
  c = detail::solve_line_temperature(l, 0.5, 0.0, -1e300, 1e300, 79.0, opt, theta, xi);
  EXPECT_NEAR(theta, 30.0, 1e-9);
  EXPECT_TRUE(c.in_range);
}

// ---- lumped thermal model (2.39)

TEST(LumpedThermal, ZohStepEqualsTheAnalyticSolution) {
  const LumpedThermal th{4.0, 250.0, 22.0};  // Table 3.3
  double theta = 22.0;
  const double dt = 0.05, current = 0.3;
  for (int k = 0; k < 200; ++k) theta = th.step(theta, current, dt);
  const double ss = 22.0 + 250.0 * 0.09;
  EXPECT_NEAR(theta, ss + (22.0 - ss) * std::exp(-10.0 / 4.0), 1e-10);
  // Piecewise-constant currents against a fine RK4 of tau theta' = -(theta - amb) + c I^2.
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> ui(0.0, 0.6);
  double zoh = 30.0, rk = 30.0;
  for (int k = 0; k < 100; ++k) {
    const double i = ui(rng);
    zoh = th.step(zoh, i, dt);
    const auto f = [&](double x) { return (-(x - 22.0) + 250.0 * i * i) / 4.0; };
    const int n = 200;
    const double hh = dt / n;
    for (int j = 0; j < n; ++j) {
      const double k1 = f(rk), k2 = f(rk + hh / 2 * k1), k3 = f(rk + hh / 2 * k2), k4 = f(rk + hh * k3);
      rk += hh / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    }
  }
  EXPECT_NEAR(zoh, rk, 1e-9);
  // The inverse gives the current back.
  const double next = th.step(40.0, 0.4, dt);
  EXPECT_NEAR(th.squared_current_for_step(40.0, next, dt), 0.16, 1e-12);
}

TEST(LumpedThermal, FromPhysicalData) {
  // NiTi wire of 0.06 mm^2 (d = 0.2764 mm) in air.
  WireThermalPhysics w{6450, 837, 8.0e-7, 93.0, std::sqrt(4 * 0.06e-6 / M_PI)};
  const LumpedThermal t = LumpedThermal::from_physics(w, 22.0);
  const double A = 0.06e-6, ds = M_PI * w.diameter_m;
  EXPECT_NEAR(t.tau_s, 6450 * 837 * A / (93.0 * ds), 1e-12);
  EXPECT_NEAR(t.tau_s, 4.0, 0.1) << "Table 3.3's tau = 4 s for H of about 93 W/m^2K";
  EXPECT_NEAR(t.c_K_per_A2, 8.0e-7 / (93.0 * A * ds), 1e-9);
  // Dimensional check of c: the steady state balances Joule heat and convection per length.
  const double I = 0.5, dT = t.c_K_per_A2 * I * I;
  EXPECT_NEAR(I * I * w.resistivity_ohm_m / A, 93.0 * ds * dT, 1e-9);
  w.heat_transfer_W_per_m2K = 0;
  EXPECT_THROW(LumpedThermal::from_physics(w, 22.0), std::invalid_argument);
}

TEST(WireKinematics, StrainStressRoundTrip) {
  const WireGeometry g{0.1785, 0.06e-6};
  const double l = 0.1864, f = 16.0;
  const double e = strain_from_length(l, g);
  EXPECT_NEAR(length_from_strain(e, g), l, 1e-15);
  const double p = stress_from_force(f, l, g);
  EXPECT_NEAR(force_from_strain_stress(e, p, g), f, 1e-12);  // 2.36 inverts 2.19
  EXPECT_NEAR(e, 0.5 * ((l / 0.1785) * (l / 0.1785) - 1), 1e-15);
}

}  // namespace
}  // namespace smactl::models
