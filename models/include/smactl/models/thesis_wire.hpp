// What the thesis reports about its NiTi wire (chapter 3) evaluated for any material: the
// hanging mass of §3.2, the transformation temperatures, the pre-strain of §3.4, the moduli
// extremes of Table 3.2 and the bias-spring design of §3.3 / §3.5. Used to choose and document
// the default material (docs/design/default-material.md) and by its tests.
#pragma once

#include <smactl/models/material.hpp>
#include <smactl/models/wire.hpp>

#include <string>
#include <vector>

namespace smactl::models {

inline constexpr double kStandardGravity_m_per_s2 = 9.81;

/// Quasi-static equilibrium of a wire pulled by a force that may depend on its elongation q:
/// force_N(q) = constant_N + stiffness_N_per_m * (pretension_m - q) (a mass, or a bias spring plus
/// a mass, eq. 3.11-3.13 at rest).
struct WireLoad {
  double constant_N = 0;
  double stiffness_N_per_m = 0;
  double pretension_m = 0;
  double force_N(double q_m) const { return constant_N + stiffness_N_per_m * (pretension_m - q_m); }
};

struct WireEquilibrium {
  WireState<double> state;
  double strain = 0, stress_Pa = 0, force_N = 0, q_m = 0;
};

/// Equilibrium at theta_C reached from `previous` in one return-mapping step (the previous
/// state supplies m). The wire force grows with strain, the load falls or stays: one root.
WireEquilibrium wire_equilibrium(const Material& mat, const WireGeometry& g, const WireLoad& load,
                                 const WireState<double>& previous, double theta_C);

/// Ramps a load (scaled 0..1 over `steps`) or a temperature from a start state, quasi-statically.
WireEquilibrium ramp_load(const Material& mat, const WireGeometry& g, const WireLoad& load,
                          WireState<double> start, double theta_C, int steps = 200);
WireEquilibrium ramp_temperature(const Material& mat, const WireGeometry& g, const WireLoad& load,
                                 WireState<double> start, double theta_from_C, double theta_to_C,
                                 int steps = 200);

/// Zero-stress transformation temperatures (where each vertex stress line crosses 0), deg C.
struct TransformationTemperatures {
  double Ms_C, Mf_C, As_C, Af_C;
};
TransformationTemperatures transformation_temperatures(const Material& mat);

/// Extremes of pi_e and pi_theta over 0 <= m, xi <= 1 and the given temperature range: elastic
/// over the whole square (m fixed), transformation on the AM (xi = 1) and MA (xi = 0) sides.
struct ModuliExtremes {
  double pi_e_elastic_max_Pa, pi_e_transformation_min_Pa;
  double pi_theta_elastic_min_Pa_per_K, pi_theta_transformation_max_Pa_per_K;
};
ModuliExtremes moduli_extremes(const Material& mat, double theta_min_C = 20.0,
                               double theta_max_C = 100.0);

/// §3.3: the spring line through vertex af at theta_hot and vertex mf at theta_cold, for a wire
/// that also carries a hanging mass. stroke = q(mf, cold) - q(af, hot).
struct SpringDesign {
  double stiffness_N_per_m, pretension_m, stroke_m;
};
SpringDesign bias_spring_design(const Material& mat, const WireGeometry& g, double mass_kg,
                                double theta_cold_C, double theta_hot_C);

/// One line of the side-by-side table.
struct ThesisComparison {
  std::string quantity;
  std::string source;   ///< where the thesis says it
  std::string unit;
  double thesis = 0;
  double model = 0;
  std::string relation;  ///< "=", "<", ">": how model should relate to thesis
  bool holds = false;    ///< relation holds (for "=": within `tolerance` relative)
  double tolerance = 0;
};

/// The thesis facts about its wire (§3.2-§3.5, Table 3.2-3.4) evaluated for `mat`.
std::vector<ThesisComparison> compare_with_thesis(const Material& mat);

/// The comparison as a Markdown table (docs/results/default-material.md embeds it verbatim).
std::string thesis_table_markdown(const Material& mat);

/// The rigs' wire data used by compare_with_thesis.
struct ThesisWireData {
  static constexpr double ambient_C = 22.0;
  static constexpr double hot_C = 75.0;
  static constexpr double mass_rig_l_ref_m = 178.5e-3;  // Table 3.3
  static constexpr double a_ref_m2 = 0.06e-6;           // Table 3.3
  static constexpr double mass_kg = 1.63;               // Table 3.3
  static constexpr double bias_l_ref_m = 209e-3;        // Table 3.4
  static constexpr double bias_mass_kg = 0.080;         // Table 3.4
  static constexpr double spring_N_per_m = 3800;        // §3.3, theoretical design
  static constexpr double spring_pretension_m = 9.6e-3; // §3.3
  static constexpr double stroke_m = 6.3e-3;            // §3.5, Table 3.6
  static constexpr double prestrain = 0.022;            // §3.4: 2.2 % at zero stress
};

}  // namespace smactl::models
