// The temperature driver (strain + stress -> temperature, §2.4.3) on materials whose elastic lines
// move with temperature: an elastic trial whose only root lies outside the material's range is not
// admissible, and the driver must go on to the transformation sides, as the forward drivers do.
#include <smactl/models/constitutive.hpp>
#include <smactl/models/material.hpp>

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace smactl::models {
namespace {

struct Row {
  double strain, stress_Pa, theta_C, m;
};

// Constrained recovery: a wire in austenite at 22 C stretched to 3 % strain in one step, then
// heated to the top of the range with the strain held, as a wire clamped between two fixed ends.
std::vector<Row> constrained_recovery(const Material& mat) {
  WireState<double> s{0.0, 0.0, 22.0};
  std::vector<Row> rows;
  for (double theta = 22.0; theta <= mat.theta_max_C + 1e-9; theta += 0.5) {
    const DriverResult<double> r = stress_from_strain(mat.coeffs, s, 0.03, theta);
    s = r.state;
    rows.push_back({0.03, r.stress_Pa, theta, r.state.m});
  }
  return rows;
}

// A material of the datasheet form with thermal expansion: the elastic lines of both pure phases
// move with temperature (no degenerate line anywhere).
Material expanding_material() {
  TransformationTerms t;
  t.Ms_C = 18;
  t.Mf_C = 8;
  t.As_C = 30;
  t.Af_C = 42;
  t.slope_M_MPa_per_K = 7.0;
  t.slope_A_MPa_per_K = 7.5;
  t.E_A_GPa = 40;
  t.E_M_GPa = 25;
  t.transformation_strain = 0.045;
  t.thermal_expansion_per_K = 1.1e-5;
  t.reference_temperature_C = 22;
  Material m;
  m.name = "expanding";
  m.theta_min_C = 0;
  m.theta_max_C = 100;
  m.coeffs = coefficients_from_transformation_terms(t);
  validate(m, "expanding_material()");
  return m;
}

void expect_driver_reproduces(const Material& mat) {
  const std::vector<Row> rows = constrained_recovery(mat);
  ASSERT_GT(rows.front().m, 0.3) << "3 % at 22 C is well into the AM transformation";
  ASSERT_GT(rows.back().theta_C, 90.0);
  ASSERT_LT(rows.back().m, rows.front().m) << "heating recovers part of the transformation strain";
  WireState<double> s{0.0, 0.0, 22.0};
  int wrong = 0;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const DriverResult<double> r =
        temperature_from_strain_stress(mat.coeffs, s, rows[i].strain, rows[i].stress_Pa,
                                       mat.temperature_driver_options());
    if (r.status != DriverStatus::ok || std::abs(r.state.theta_C - rows[i].theta_C) > 1e-6 ||
        std::abs(r.state.m - rows[i].m) > 1e-9) {
      if (++wrong <= 3) {
        ADD_FAILURE() << mat.name << " row " << i << " (strain " << rows[i].strain << ", stress "
                      << rows[i].stress_Pa * 1e-6 << " MPa): forward " << rows[i].theta_C
                      << " C, m " << rows[i].m << "; temperature driver " << r.state.theta_C
                      << " C, m " << r.state.m << ", xi " << r.state.xi << ", "
                      << to_string(r.status);
      }
    }
    s = r.state;
  }
  EXPECT_EQ(wrong, 0) << "rows of " << rows.size() << " not reproduced on " << mat.name;
}

// On this material the (strain, stress) of the heating rows has a second admissible state inside
// the loop from 43 C on (the elastic trial at the previous m, tried first by §2.4.3), so the walk
// need not retrace the forward states; every row must still be solved inside the range, with a
// state that gives back the row's strain and stress.
TEST(TemperatureDriver, SolvesConstrainedRecoveryInsideTheRangeWhereTheElasticRootLeavesIt) {
  const Material mat = expanding_material();
  const std::vector<Row> rows = constrained_recovery(mat);
  WireState<double> s{0.0, 0.0, 22.0};
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const DriverResult<double> r = temperature_from_strain_stress(
        mat.coeffs, s, rows[i].strain, rows[i].stress_Pa, mat.temperature_driver_options());
    ASSERT_EQ(r.status, DriverStatus::ok)
        << "row " << i << ": " << r.state.theta_C << " C, m " << r.state.m << ", xi " << r.state.xi;
    EXPECT_GE(r.state.theta_C, mat.theta_min_C - detail::kRangeSlack_K);
    EXPECT_LE(r.state.theta_C, mat.theta_max_C + detail::kRangeSlack_K);
    const StrainStress<double> back = strain_stress(mat.coeffs, r.state);
    EXPECT_NEAR(back.strain, rows[i].strain, 1e-12) << "row " << i;
    EXPECT_NEAR(back.stress_Pa, rows[i].stress_Pa, 1e-3) << "row " << i;
    if (i == 0) {
      EXPECT_NEAR(r.state.m, rows[0].m, 1e-9) << "the stretch at 22 C transforms";
      EXPECT_NEAR(r.state.theta_C, 22.0, 1e-6);
    }
    s = r.state;
  }
}

TEST(TemperatureDriver, ReproducesConstrainedRecoveryOnTheSyntheticMaterial) {
  expect_driver_reproduces(
      load_material_file(std::string(SMACTL_SOURCE_DIR) + "/examples/materials/niti-synthetic.yaml"));
}

TEST(TemperatureDriver, ReproducesConstrainedRecoveryOnTheDefaultMaterial) {
  expect_driver_reproduces(default_material());
}

}  // namespace
}  // namespace smactl::models
