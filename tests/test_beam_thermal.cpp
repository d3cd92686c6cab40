// The 2D thermal FEM of the beam cross-section (thesis §5.3.4, eq. 5.17-5.28) against closed
// forms (steady 1D conduction with convection, decay of a cosine mode), its own energy balance,
// mesh refinement, the thesis' steady-state observations (§5.3.3) and input validation.
#include <smactl/models/beam_thermal.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

namespace smactl::models {
namespace {

constexpr double kPi = std::numbers::pi;

// Test 1. Homogeneous slab -T/2 < y < T/2 with uniform source q, convection H on top and bottom,
// adiabatic sides: theta(y) = theta_inf + q (T/2) / H + q / (2 kappa) ((T/2)^2 - y^2). The
// profile is quadratic, so the quadratic elements hold it exactly; only rounding remains.
TEST(BeamThermalClosedForm, SteadySlabWithSourceAndConvectionIsExact) {
  const double t2 = 0.8e-3, kappa = 0.15, rho_cp = 900.0 * 2500.0, h = 22, q = 1e6, amb = 22;
  // Deliberately non-uniform grid lines.
  const std::vector<double> x{0, 0.3e-3, 1.1e-3, 1.7e-3, 3.0e-3};
  const std::vector<double> y{-t2, -0.75e-3, -0.65e-3, -0.1e-3, 0.4e-3, 0.65e-3, 0.75e-3, t2};
  const auto sys = detail::assemble_rectangle(
      x, y,
      [&](double, double) {
        return detail::ThermalCell{rho_cp, kappa, 0};
      },
      1, h, detail::ConvectiveEdges{.left = false, .right = false, .bottom = true, .top = true});
  ASSERT_EQ(sys.elements.size(), 4u * 7u);
  ASSERT_EQ(sys.nodes_m.rows(), 9 * 15 - 4 * 7);
  const double area = 3.0e-3 * 2 * t2;
  // Integrals of constants are exact: 1^T C 1 = rho c_p A, 1^T R / q = A, sum Q / theta = 2 H a.
  const Eigen::VectorXd ones = Eigen::VectorXd::Ones(sys.nodes_m.rows());
  EXPECT_NEAR(ones.dot(sys.capacity * ones), rho_cp * area, 1e-12 * rho_cp * area);
  EXPECT_NEAR(sys.unit_sources[0].sum(), area, 1e-14 * area);
  EXPECT_NEAR(sys.convection_weights.sum(), 2 * h * 3.0e-3, 1e-14 * h);
  // Conduction annihilates constants, row by row: Lambda 1 = closed int H N (so 1^T Lambda theta
  // is the convected power). Entries of Lambda are O(1) W/(m K); measured ~1e-16.
  const Eigen::VectorXd row_sums = sys.conductance * ones;
  EXPECT_LT((row_sums - sys.convection_weights).cwiseAbs().maxCoeff(), 1e-12);

  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(sys.conductance);
  ASSERT_EQ(ldlt.info(), Eigen::Success);
  const Eigen::VectorXd theta = ldlt.solve(q * sys.unit_sources[0] + amb * sys.convection_weights);
  const double rise_max = q * t2 / h + q / (2 * kappa) * t2 * t2;
  double worst = 0;
  for (int k = 0; k < theta.size(); ++k) {
    const double yk = sys.nodes_m(k, 1);
    const double exact = amb + q * t2 / h + q / (2 * kappa) * (t2 * t2 - yk * yk);
    worst = std::max(worst, std::abs(theta[k] - exact) / rise_max);
  }
  // Measured 1.9e-13 (rounding); tolerance 1e-9 of the rise.
  std::printf("[ steady slab ] max |theta_h - theta| / rise = %.3g (rise %.4f K)\n", worst,
              rise_max);
  EXPECT_LT(worst, 1e-9);
}

// Uniform (PP) section, insulated (H = 0), so the FEM solves theta_t = alpha theta_xx on
// [0, W/2] x [-T/2, T/2] with zero flux everywhere.
BeamThermalProperties uniform_insulated() {
  BeamThermalProperties p;
  p.wire_density_kg_per_m3 = p.matrix_density_kg_per_m3;
  p.wire_specific_heat_J_per_kgK = p.matrix_specific_heat_J_per_kgK;
  p.wire_conductivity_W_per_mK = p.matrix_conductivity_W_per_mK;
  p.heat_transfer_W_per_m2K = 0;
  return p;
}

// Max nodal error at t_end of the decay of theta_inf + A cos(pi x / L), L = W/2, against
// theta_inf + A cos(pi x / L) * decay.
struct CosineRun {
  double error_vs_continuous_K, error_vs_time_discrete_K;
};
CosineRun cosine_decay(int refinement, double dt, double t_end) {
  const BeamCrossSection s;
  const BeamThermalProperties p = uniform_insulated();
  CrossSectionThermal fem(s, p, refinement, dt);
  const double len = 0.5 * s.width_m, amp = 10, amb = p.ambient_C;
  const double lambda = p.matrix_conductivity_W_per_mK /
                        (p.matrix_density_kg_per_m3 * p.matrix_specific_heat_J_per_kgK) *
                        (kPi / len) * (kPi / len);
  const auto& xy = fem.node_coordinates_m();
  Eigen::VectorXd mode(fem.node_count());
  for (int k = 0; k < mode.size(); ++k) mode[k] = std::cos(kPi * xy(k, 0) / len);
  fem.set_temperatures_C(amb + amp * mode.array());
  const int n = static_cast<int>(std::lround(t_end / dt));
  for (int i = 0; i < n; ++i) fem.step(0, 0);
  const double continuous = std::exp(-lambda * n * dt);
  const double discrete = std::pow(1 + lambda * dt, -n);  // implicit Euler on the exact mode
  const Eigen::ArrayXd rise = fem.temperatures_C().array() - amb;
  return {(rise - amp * continuous * mode.array()).abs().maxCoeff(),
          (rise - amp * discrete * mode.array()).abs().maxCoeff()};
}

// Test 2. alpha = 6.67e-8 m^2/s, (pi/L)^2 = 5.46e5 m^-2: the mode decays with rate 0.0364 1/s;
// t = 20 s (amplitude down to 0.48).
TEST(BeamThermalClosedForm, CosineModeDecaysAtTheExactRate) {
  const double t_end = 20;
  // Spatial error: against the time-discrete solution (1 + lambda dt)^-n of the exact mode, so
  // that the Euler error drops out. Measured: 6.2e-5, 4.0e-6, 2.5e-7 K (ratios 15.6, 15.9: h^4
  // at the nodes).
  std::vector<double> spatial;
  for (int r = 1; r <= 3; ++r)
    spatial.push_back(cosine_decay(r, 1.0, t_end).error_vs_time_discrete_K);
  std::printf("[ cosine mode ] spatial error (dt 1 s) r=1,2,3: %.3g %.3g %.3g K\n", spatial[0],
              spatial[1], spatial[2]);
  EXPECT_LT(spatial[0], 1e-3);  // 1e-4 of the 10 K amplitude at the coarse mesh
  EXPECT_GT(spatial[0] / spatial[1], 8.0);
  EXPECT_GT(spatial[1] / spatial[2], 8.0);

  // Time error on the refinement-2 mesh (spatial error 4e-6 K): first order, ratio 2 per halving
  // of dt.
  std::vector<double> temporal;
  for (double dt : {1.0, 0.5, 0.25})
    temporal.push_back(cosine_decay(2, dt, t_end).error_vs_continuous_K);
  std::printf("[ cosine mode ] error vs exp(-lambda t), dt=1,0.5,0.25 s: %.4g %.4g %.4g K\n",
              temporal[0], temporal[1], temporal[2]);
  for (int k = 0; k + 1 < 3; ++k) {
    const double order = std::log2(temporal[k] / temporal[k + 1]);
    EXPECT_NEAR(order, 1.0, 0.05) << "observed order in dt";
  }
  // Measured 0.0629, 0.0317, 0.0159 K (orders 0.99, 0.99); Euler's leading error
  // A (lambda^2 dt t / 2) exp(-lambda t) is 0.0160 K at dt = 0.25 s.
  EXPECT_LT(temporal[2], 0.02);
}

// The thesis' transient (§5.3.4): 0.7 A in the top wires for 10 s, then in the bottom wires for
// 10 s, from ambient.
struct TopThenBottom {
  int elements = 0, nodes = 0;
  double top_10_C = 0, bottom_10_C = 0, top_20_C = 0, bottom_20_C = 0;
  double joule_J_per_m = 0, convected_J_per_m = 0, stored_J_per_m = 0;
};
TopThenBottom top_then_bottom(int refinement, double dt) {
  CrossSectionThermal fem(BeamCrossSection{}, BeamThermalProperties{}, refinement, dt);
  TopThenBottom r;
  r.elements = fem.element_count();
  r.nodes = fem.node_count();
  const int n = static_cast<int>(std::lround(10 / dt));
  for (int phase = 0; phase < 2; ++phase) {
    const double i_top = phase == 0 ? 0.7 : 0, i_bottom = phase == 0 ? 0 : 0.7;
    for (int i = 0; i < n; ++i) {
      fem.step(i_top, i_bottom);
      r.joule_J_per_m += fem.joule_power_W_per_m(i_top, i_bottom) * dt;
      r.convected_J_per_m += fem.convected_power_W_per_m() * dt;  // end-of-step, as in 5.28
    }
    (phase == 0 ? r.top_10_C : r.top_20_C) = fem.wire_temperature_C(BeamSide::top);
    (phase == 0 ? r.bottom_10_C : r.bottom_20_C) = fem.wire_temperature_C(BeamSide::bottom);
  }
  r.stored_J_per_m = fem.stored_energy_J_per_m();
  return r;
}

// Test 3. Summing 1^T x 5.28 over the steps gives exactly joule = stored + convected, because
// conduction conserves heat (1^T Lambda_conduction = 0) and the shape functions sum to 1.
TEST(BeamThermalEnergy, TopThenBottomHeatingBalances) {
  const TopThenBottom r = top_then_bottom(2, 0.05);
  const double residual = r.joule_J_per_m - r.stored_J_per_m - r.convected_J_per_m;
  std::printf("[ energy ] joule %.6f J/m = stored %.6f + convected %.6f, relative residual %.2g\n",
              r.joule_J_per_m, r.stored_J_per_m, r.convected_J_per_m, residual / r.joule_J_per_m);
  std::printf(
      "[ energy ] wires: top %.4f / bottom %.4f C at 10 s, top %.4f / bottom %.4f C at 20 s\n",
      r.top_10_C, r.bottom_10_C, r.top_20_C, r.bottom_20_C);
  // Per phase 2 wires x (0.7 A)^2 x 25 ohm/m x 10 s = 245 J/m; two phases.
  EXPECT_NEAR(r.joule_J_per_m, 490.0, 1e-9);
  EXPECT_LT(std::abs(residual) / r.joule_J_per_m, 1e-10);  // measured 8e-12
  EXPECT_GT(r.convected_J_per_m, 0);
}

// Test 4. Wire temperatures at 10 s and 20 s under mesh refinement, all with dt = 0.25 s so that
// the differences are spatial (and the finest mesh stays cheap under the sanitizers). Measured:
//   refinement 1: top 59.1010 / bottom 27.1501 C at 10 s, top 35.5015 / bottom 66.4396 C at 20 s
//   refinement 4: top 59.8893 / bottom 27.1544 C at 10 s, top 35.5263 / bottom 67.2364 C at 20 s
// successive differences of the heated wires 0.50, 0.20, 0.08 K.
// The heated wire converges with ratio 2.5 = 2^(4/3) per level, not the 2^3..2^4 of smooth
// problems: the wire corners are corners of a near-perfect conductor (kappa ratio 373) in PP,
// where the field goes like r^(2/3). The unheated wire at 10 s changes by < 0.005 K.
TEST(BeamThermalRefinement, WireTemperaturesConverge) {
  const double dt = 0.25;
  std::vector<TopThenBottom> runs;
  for (int r = 1; r <= 4; ++r) runs.push_back(top_then_bottom(r, dt));
  for (int r = 1; r <= 4; ++r) {
    const auto& x = runs[r - 1];
    std::printf(
        "[ refinement %d ] %d elements, %d nodes: top %.4f / bottom %.4f C at 10 s, top "
        "%.4f / bottom %.4f C at 20 s\n",
        r, x.elements, x.nodes, x.top_10_C, x.bottom_10_C, x.top_20_C, x.bottom_20_C);
    // x: 4 + 2 + 4 elements, y: 1 + 1 + 3 + 1 + 1 at refinement 1, doubling per level.
    const int nx = 10 << (r - 1), ny = 7 << (r - 1);
    EXPECT_EQ(x.elements, nx * ny);
    EXPECT_EQ(x.nodes, (2 * nx + 1) * (2 * ny + 1) - nx * ny);
  }
  const auto field = [](const TopThenBottom& x, int k) {
    return k == 0 ? x.top_10_C : k == 1 ? x.bottom_10_C : k == 2 ? x.top_20_C : x.bottom_20_C;
  };
  const char* names[4] = {"top 10 s", "bottom 10 s", "top 20 s", "bottom 20 s"};
  const double amb = BeamThermalProperties{}.ambient_C;
  for (int k = 0; k < 4; ++k) {
    const double d12 = std::abs(field(runs[1], k) - field(runs[0], k));
    const double d23 = std::abs(field(runs[2], k) - field(runs[1], k));
    const double d34 = std::abs(field(runs[3], k) - field(runs[2], k));
    std::printf("[ refinement ] %-11s |diff| 1-2 %.3g, 2-3 %.3g, 3-4 %.3g K (ratios %.2f, %.2f)\n",
                names[k], d12, d23, d34, d12 / d23, d23 / d34);
    if (k == 1) {
      // Unheated wire, 5 K above ambient: differences at the 1e-4 K level, not monotone.
      EXPECT_LT(std::max({d12, d23, d34}), 0.01) << names[k];
    } else {
      EXPECT_GT(d12 / d23, 2.0) << names[k];
      EXPECT_GT(d23 / d34, 2.0) << names[k];
    }
    // Refinement 2 within 1 % of the finest (temperature rise over ambient).
    EXPECT_LT(std::abs(field(runs[1], k) - field(runs[3], k)), 0.01 * (field(runs[3], k) - amb))
        << names[k];
  }
  // dt = 0.25 s is close enough to converged in time for this: on the coarse mesh it differs
  // from dt = 0.02 s by 0.14 K (0.3 % of the rise) at most (measured).
  const TopThenBottom fine_dt = top_then_bottom(1, 0.02);
  for (int k = 0; k < 4; ++k) {
    const double diff = std::abs(field(fine_dt, k) - field(runs[0], k));
    std::printf("[ refinement ] %-11s dt 0.25 vs 0.02 s on refinement 1: %.3g K\n", names[k], diff);
    EXPECT_LT(diff, 0.01 * (field(fine_dt, k) - amb)) << names[k];
  }
}

// Test 5. §5.3.3: steady state with only the top wires heated. The thesis's 60 C at 0.6 A is where
// Table 5.9's resistivity with H = 22 W/m^2K puts the section's surface: in the steady state all
// the Joule heat leaves through the perimeter, and H was fitted to measured surface transients
// (Fig. 5.4) with that resistivity. The wires sit well above the surface (PP conducts 0.15 W/mK);
// the thesis's 3D mesh, 4 elements across the 1.6 mm with the wires as trusses, could not resolve
// that, which is why it turns to the 2D section "with a higher accuracy" (§5.3.3). docs/rigs.md.
TEST(BeamThermalSteadyState, TopWiresHeatedThesisPlausibility) {
  const BeamCrossSection geometry;
  const BeamThermalProperties props;
  CrossSectionThermal fem(geometry, props, 3, 0.02);
  const double amb = props.ambient_C;
  fem.set_steady_state(0.3, 0);
  const double top3 = fem.wire_temperature_C(BeamSide::top);
  const double bottom3 = fem.wire_temperature_C(BeamSide::bottom);
  const double surf_top3 = fem.surface_temperature_C(BeamSide::top);
  const double surf_bottom3 = fem.surface_temperature_C(BeamSide::bottom);
  fem.set_steady_state(0.6, 0);
  const double top6 = fem.wire_temperature_C(BeamSide::top);
  const double bottom6 = fem.wire_temperature_C(BeamSide::bottom);
  const double surf_top6 = fem.surface_temperature_C(BeamSide::top);
  const double surf_bottom6 = fem.surface_temperature_C(BeamSide::bottom);
  std::printf(
      "[ steady ] 0.3 A: top wire %.3f C, bottom wire %.3f C, surface top %.3f / bottom "
      "%.3f C\n",
      top3, bottom3, surf_top3, surf_bottom3);
  std::printf(
      "[ steady ] 0.6 A: top wire %.3f C, bottom wire %.3f C, surface top %.3f / bottom "
      "%.3f C\n",
      top6, bottom6, surf_top6, surf_bottom6);
  // Energy balance of the section: two wires' Joule heat per metre over H times the perimeter.
  const double heat_W_per_m = 2 * 0.6 * 0.6 * props.wire_resistivity_ohm_m / geometry.wire_area_m2();
  const double perimeter_m = 2 * (geometry.width_m + geometry.thickness_m);
  const double mean_surface_C = amb + heat_W_per_m / (props.heat_transfer_W_per_m2K * perimeter_m);
  // The resistivity that would put the top wires at 60 C instead (the rise is linear in r_el).
  const double r_el_for_60C = props.wire_resistivity_ohm_m * (60.0 - amb) / (top6 - amb);
  std::printf(
      "[ steady ] 0.6 A: %.2f W/m of Joule heat, perimeter-mean surface %.2f C (energy balance); "
      "top wires at 60 C would need r_el = %.3g ohm m, whose surface would be at %.2f / %.2f C\n",
      heat_W_per_m, mean_surface_C, r_el_for_60C,
      amb + (surf_top6 - amb) * r_el_for_60C / props.wire_resistivity_ohm_m,
      amb + (surf_bottom6 - amb) * r_el_for_60C / props.wire_resistivity_ohm_m);
  EXPECT_NEAR(surf_top6, 60.0, 2.0) << "the thesis's 60 C, on the surface";
  EXPECT_NEAR(surf_bottom6, 60.0, 2.0);
  EXPECT_GT(top6 - amb, 20.0);
  EXPECT_GT(top6, top3);
  EXPECT_GT(top3, bottom3);
  EXPECT_GT(top6, bottom6);
  EXPECT_GT(bottom3, amb);
  EXPECT_NEAR((top6 - amb) / (top3 - amb), 4.0, 4e-9);  // linear in I^2
  EXPECT_NEAR((bottom6 - amb) / (bottom3 - amb), 4.0, 4e-9);

  // The steady state is a fixed point of the implicit Euler step.
  const Eigen::VectorXd before = fem.temperatures_C();
  fem.step(0.6, 0);
  EXPECT_LT((fem.temperatures_C() - before).cwiseAbs().maxCoeff(), 1e-9);
}

// The hand-written step against Eigen's own solve of 5.28 with the public matrices, from a
// non-uniform field.
TEST(BeamThermalStep, MatchesADirectSolveOf528) {
  CrossSectionThermal fem(BeamCrossSection{}, BeamThermalProperties{}, 2, 0.02);
  fem.set_steady_state(0.5, 0.2);
  const Eigen::VectorXd before = fem.temperatures_C();
  fem.step(0.1, 0.7);
  const auto& c = fem.capacity_matrix();
  const Eigen::SparseMatrix<double> a = c / fem.dt_s() + fem.conductance_matrix();
  const Eigen::VectorXd rhs = 0.01 * fem.source_per_A2(BeamSide::top) +
                              0.49 * fem.source_per_A2(BeamSide::bottom) + fem.ambient_load() +
                              c * before / fem.dt_s();
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(a);
  const Eigen::VectorXd expected = ldlt.solve(rhs);
  EXPECT_LT((fem.temperatures_C() - expected).cwiseAbs().maxCoeff(), 1e-10);
  EXPECT_GT((fem.temperatures_C() - before).cwiseAbs().maxCoeff(), 0.1);  // it did move
}

// Test 6. Validation errors name the parameter and its value.
void expect_invalid(const std::function<void()>& f, const std::string& name) {
  try {
    f();
    ADD_FAILURE() << "no exception for " << name;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
  }
}

TEST(BeamThermalValidation, ErrorsNameTheParameter) {
  const BeamThermalProperties p;
  const auto with_section = [&](auto edit) {
    return [=] {
      BeamCrossSection s;
      edit(s);
      CrossSectionThermal(s, p, 1, 0.02);
    };
  };
  expect_invalid(with_section([](BeamCrossSection& s) { s.width_m = 0; }), "width_m = 0");
  expect_invalid(with_section([](BeamCrossSection& s) { s.thickness_m = -1e-3; }),
                 "thickness_m = -0.001");
  expect_invalid(with_section([](BeamCrossSection& s) {
                   s.wire_thickness_m = std::numeric_limits<double>::quiet_NaN();
                 }),
                 "wire_thickness_m = nan");
  expect_invalid(with_section([](BeamCrossSection& s) { s.wire_centre_x_m = 4.0e-3; }),
                 "wire_centre_x_m = 0.004");
  expect_invalid(with_section([](BeamCrossSection& s) { s.wire_centre_x_m = 0.2e-3; }),
                 "wire_centre_x_m = 0.0002");
  expect_invalid(with_section([](BeamCrossSection& s) { s.wire_offset_m = 0.78e-3; }),
                 "wire_offset_m = 0.00078");
  expect_invalid(with_section([](BeamCrossSection& s) { s.wire_offset_m = 0.04e-3; }),
                 "wire_offset_m = 4e-05");
  const auto with_props = [&](auto edit) {
    return [=] {
      BeamThermalProperties q;
      edit(q);
      CrossSectionThermal(BeamCrossSection{}, q, 1, 0.02);
    };
  };
  expect_invalid(with_props([](BeamThermalProperties& q) { q.matrix_conductivity_W_per_mK = 0; }),
                 "matrix_conductivity_W_per_mK = 0");
  expect_invalid(with_props([](BeamThermalProperties& q) { q.wire_resistivity_ohm_m = -1; }),
                 "wire_resistivity_ohm_m = -1");
  expect_invalid(with_props([](BeamThermalProperties& q) { q.heat_transfer_W_per_m2K = -22; }),
                 "heat_transfer_W_per_m2K = -22");
  expect_invalid([&] { CrossSectionThermal(BeamCrossSection{}, p, 0, 0.02); }, "refinement = 0");
  expect_invalid([&] { CrossSectionThermal(BeamCrossSection{}, p, 7, 0.02); }, "refinement = 7");
  expect_invalid([&] { CrossSectionThermal(BeamCrossSection{}, p, 1, 0); }, "dt_s = 0");
  CrossSectionThermal fem(BeamCrossSection{}, p, 1, 0.02);
  expect_invalid([&] { fem.set_temperatures_C(Eigen::VectorXd::Zero(3)); }, "nodal_C.size() = 3");
  CrossSectionThermal insulated(BeamCrossSection{}, uniform_insulated(), 1, 0.02);
  expect_invalid([&] { insulated.set_steady_state(0.3, 0); }, "heat_transfer_W_per_m2K = 0");
  expect_invalid([&] { fem.step(0.7, std::numeric_limits<double>::infinity()); },
                 "current_bottom_A = inf");
  expect_invalid([&] { fem.reset(std::numeric_limits<double>::quiet_NaN()); }, "uniform_C = nan");
}

}  // namespace
}  // namespace smactl::models
