#include <smactl/models/thesis_wire.hpp>

#include <cmath>
#include <iomanip>
#include <sstream>
#include <limits>

namespace smactl::models {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double wire_force(const Material& mat, const WireGeometry& g, const WireState<double>& prev,
                  double strain, double theta_C, WireState<double>* state_out, double* stress_out) {
  const DriverResult<double> r = stress_from_strain(mat.coeffs, prev, strain, theta_C);
  if (state_out) *state_out = r.state;
  if (stress_out) *stress_out = r.stress_Pa;
  return force_from_strain_stress(strain, r.stress_Pa, g);
}
}  // namespace

WireEquilibrium wire_equilibrium(const Material& mat, const WireGeometry& g, const WireLoad& load,
                                 const WireState<double>& previous, double theta_C) {
  // F(e) = f_wire(e) - load(q(e)) increases with e: bisection on a wide bracket.
  const auto residual = [&](double e) {
    const double q = length_from_strain(e, g) - g.l_ref_m;
    return wire_force(mat, g, previous, e, theta_C, nullptr, nullptr) - load.force_N(q);
  };
  double lo = -0.2, hi = 0.3;
  double f_lo = residual(lo);
  for (int it = 0; it < 200 && hi - lo > 1e-15; ++it) {
    const double mid = 0.5 * (lo + hi);
    const double f_mid = residual(mid);
    if ((f_mid < 0) == (f_lo < 0)) {
      lo = mid;
      f_lo = f_mid;
    } else {
      hi = mid;
    }
  }
  WireEquilibrium eq;
  eq.strain = 0.5 * (lo + hi);
  eq.force_N = wire_force(mat, g, previous, eq.strain, theta_C, &eq.state, &eq.stress_Pa);
  eq.q_m = length_from_strain(eq.strain, g) - g.l_ref_m;
  return eq;
}

WireEquilibrium ramp_load(const Material& mat, const WireGeometry& g, const WireLoad& load,
                          WireState<double> start, double theta_C, int steps) {
  WireEquilibrium eq;
  for (int i = 1; i <= steps; ++i) {
    const double s = static_cast<double>(i) / steps;
    const WireLoad scaled{load.constant_N * s, load.stiffness_N_per_m * s, load.pretension_m};
    eq = wire_equilibrium(mat, g, scaled, start, theta_C);
    start = eq.state;
  }
  return eq;
}

WireEquilibrium ramp_temperature(const Material& mat, const WireGeometry& g, const WireLoad& load,
                                 WireState<double> start, double theta_from_C, double theta_to_C,
                                 int steps) {
  WireEquilibrium eq;
  for (int i = 1; i <= steps; ++i) {
    const double th = theta_from_C + (theta_to_C - theta_from_C) * i / steps;
    eq = wire_equilibrium(mat, g, load, start, th);
    start = eq.state;
  }
  return eq;
}

TransformationTemperatures transformation_temperatures(const Material& mat) {
  const VertexLines v = vertices_from_coefficients(mat.coeffs);
  const auto zero = [](const VertexLine& l) { return l.p_Pa_per_K != 0 ? -l.p0_Pa / l.p_Pa_per_K : kNaN; };
  return {zero(v.ms), zero(v.mf), zero(v.as), zero(v.af)};
}

ModuliExtremes moduli_extremes(const Material& mat, double theta_min_C, double theta_max_C) {
  ModuliExtremes x{-std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
                   std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
  const int n = 20, nt = 80;
  for (int it = 0; it <= nt; ++it) {
    const double th = theta_min_C + (theta_max_C - theta_min_C) * it / nt;
    for (int i = 0; i <= n; ++i) {
      const double m = static_cast<double>(i) / n;
      for (int j = 0; j <= n; ++j) {
        const double xi = static_cast<double>(j) / n;
        const Tangent<double> t = tangent(mat.coeffs, WireState<double>{m, xi, th}, Branch::elastic);
        x.pi_e_elastic_max_Pa = std::max(x.pi_e_elastic_max_Pa, t.pi_e_Pa);
        x.pi_theta_elastic_min_Pa_per_K = std::min(x.pi_theta_elastic_min_Pa_per_K, t.pi_theta_Pa_per_K);
      }
      for (const double xi : {0.0, 1.0}) {
        const Tangent<double> t =
            tangent(mat.coeffs, WireState<double>{m, xi, th}, xi > 0.5 ? Branch::am : Branch::ma);
        x.pi_e_transformation_min_Pa = std::min(x.pi_e_transformation_min_Pa, t.pi_e_Pa);
        x.pi_theta_transformation_max_Pa_per_K =
            std::max(x.pi_theta_transformation_max_Pa_per_K, t.pi_theta_Pa_per_K);
      }
    }
  }
  return x;
}

SpringDesign bias_spring_design(const Material& mat, const WireGeometry& g, double mass_kg,
                                double theta_cold_C, double theta_hot_C) {
  const auto point = [&](double m, double xi, double th, double& q, double& f_spring) {
    const StrainStress<double> es = strain_stress(mat.coeffs, WireState<double>{m, xi, th});
    q = length_from_strain(es.strain, g) - g.l_ref_m;
    f_spring = force_from_strain_stress(es.strain, es.stress_Pa, g) - mass_kg * kStandardGravity_m_per_s2;
  };
  double q_af, f_af, q_mf, f_mf;
  point(0, 0, theta_hot_C, q_af, f_af);
  point(1, 1, theta_cold_C, q_mf, f_mf);
  SpringDesign d;
  d.stroke_m = q_mf - q_af;
  d.stiffness_N_per_m = (f_af - f_mf) / d.stroke_m;
  d.pretension_m = q_af + f_af / d.stiffness_N_per_m;
  return d;
}

std::vector<ThesisComparison> compare_with_thesis(const Material& mat) {
  using D = ThesisWireData;
  std::vector<ThesisComparison> rows;
  const auto add = [&](std::string q, std::string src, std::string unit, double thesis, double model,
                       std::string rel, double tol) {
    ThesisComparison c{std::move(q), std::move(src), std::move(unit), thesis, model, rel, false, tol};
    if (c.relation == "<") c.holds = model < thesis;
    else if (c.relation == ">") c.holds = model > thesis;
    else c.holds = std::abs(model - thesis) <= tol * std::max(std::abs(thesis), 1e-300) ||
                   (thesis == 0 && std::abs(model) <= tol);
    rows.push_back(std::move(c));
  };
  const WireState<double> austenite{0.0, 0.0, D::ambient_C};

  // §3.2: the 1.63 kg mass hangs on the 178.5 mm wire at 22 C, loaded from austenite.
  const WireGeometry mass_wire{D::mass_rig_l_ref_m, D::a_ref_m2};
  const WireLoad mass_load{D::mass_kg * kStandardGravity_m_per_s2, 0, 0};
  const WireEquilibrium hang = ramp_load(mat, mass_wire, mass_load, austenite, D::ambient_C);
  add("mass rig, 1.63 kg at 22 C: martensite fraction m", "§3.2, §3.2.2", "-", 1.0, hang.state.m, "=", 1e-9);
  add("mass rig, 1.63 kg at 22 C: strain", "§3.2.2 (Fig. 3.9)", "%", 4.5, 100 * hang.strain, "=", 0.02);
  add("mass rig, 1.63 kg at 22 C: xi", "§3.2.2 (Fig. 3.9)", "-", 2.5, hang.state.xi, "=", 0.2);
  add("mass rig, 1.63 kg at 22 C: elongation q = l - l_ref", "from 4.5 % via 2.19", "mm",
      1e3 * D::mass_rig_l_ref_m * (std::sqrt(1 + 2 * 0.045) - 1), 1e3 * hang.q_m, "=", 0.02);

  // §3.2: room temperature between Ms and As.
  const TransformationTemperatures tt = transformation_temperatures(mat);
  add("Ms (zero-stress martensite start)", "§3.2 (22 C between Ms and As)", "C", D::ambient_C, tt.Ms_C, "<", 0);
  add("As (zero-stress austenite start)", "§3.2 (22 C between Ms and As)", "C", D::ambient_C, tt.As_C, ">", 0);

  // §3.4: 2.2 % pre-strain at zero stress and 22 C is m = 0.5.
  const auto pre = state_from_strain_stress(mat.coeffs, D::prestrain, 0.0, D::ambient_C);
  add("pre-strain 2.2 % at zero stress, 22 C: m", "§3.4", "-", 0.5, pre ? pre->m : kNaN, "=", 0.1);

  // Table 3.2 extremes over 0 <= m, xi <= 1, 20-100 C.
  const ModuliExtremes mx = moduli_extremes(mat, 20.0, 100.0);
  add("pi_e elastic (maximum)", "Table 3.2", "GPa", 16.4, mx.pi_e_elastic_max_Pa / 1e9, "=", 0.1);
  add("pi_e transformation (minimum)", "Table 3.2", "GPa", 2.9, mx.pi_e_transformation_min_Pa / 1e9, "=", 0.1);
  add("pi_theta elastic (minimum)", "Table 3.2", "MPa/K", 1.5, mx.pi_theta_elastic_min_Pa_per_K / 1e6, "=", 0.1);
  add("pi_theta transformation (maximum)", "Table 3.2", "MPa/K", 6.5,
      mx.pi_theta_transformation_max_Pa_per_K / 1e6, "=", 0.1);

  // §3.3: the spring through af at 75 C and mf at 22 C.
  const WireGeometry bias_wire{D::bias_l_ref_m, D::a_ref_m2};
  const SpringDesign sd = bias_spring_design(mat, bias_wire, D::bias_mass_kg, D::ambient_C, D::hot_C);
  add("bias spring design: stiffness k_s", "§3.3", "N/m", D::spring_N_per_m, sd.stiffness_N_per_m, "=", 0.1);
  add("bias spring design: pretension", "§3.3", "mm", 1e3 * D::spring_pretension_m, 1e3 * sd.pretension_m, "=", 0.1);
  add("bias spring stroke q(22 C, mf) - q(75 C, af)", "§3.5, Table 3.6", "mm", 1e3 * D::stroke_m,
      1e3 * sd.stroke_m, "=", 0.1);

  // §3.3: with the thesis's spring (3800 N/m, 9.6 mm) and block (0.08 kg): m = 1 at 22 C,
  // m = 0 at 75 C after heating.
  const WireLoad spring{D::bias_mass_kg * kStandardGravity_m_per_s2, D::spring_N_per_m, D::spring_pretension_m};
  const WireEquilibrium cold = ramp_load(mat, bias_wire, spring, austenite, D::ambient_C);
  const WireEquilibrium hot = ramp_temperature(mat, bias_wire, spring, cold.state, D::ambient_C, D::hot_C);
  add("bias spring rig at 22 C: m", "§3.3", "-", 1.0, cold.state.m, "=", 0.05);
  add("bias spring rig heated to 75 C: m", "§3.3", "-", 0.0, hot.state.m, "=", 0.05);
  return rows;
}

namespace {
std::string num(double v) {
  std::ostringstream os;
  os << std::setprecision(4) << v;
  return os.str();
}
}  // namespace

std::string thesis_table_markdown(const Material& mat) {
  std::ostringstream os;
  os << "| quantity | thesis | " << mat.name << " | unit | requirement | holds | source |\n";
  os << "|---|---|---|---|---|---|---|\n";
  for (const auto& r : compare_with_thesis(mat)) {
    const std::string req = r.relation == "=" ? "within " + num(100 * r.tolerance) + " %"
                                              : "model " + r.relation + " thesis";
    os << "| " << r.quantity << " | " << num(r.thesis) << " | " << num(r.model) << " | " << r.unit
       << " | " << req << " | " << (r.holds ? "yes" : "**no**") << " | " << r.source << " |\n";
  }
  return os.str();
}

}  // namespace smactl::models
