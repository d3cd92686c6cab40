// The two-link SMA-driven robotic finger of thesis chapter 4: kinematics (4.1-4.3), the wire
// lengths of the two differential joints (4.1, 4.7) and the rigid-body dynamics of Appendix A
// (M(phi) phi_dd + B(phi, phi_d) + g(phi) = f + w, 4.4-4.6). Written once, templated on the
// scalar, for the simulated plant, the trajectory generators and the optimiser.
//
// Angles in rad; phi = 0 points the links straight up (gravity torque ~ sin phi, App. A).
#pragma once

#include <array>
#include <cmath>

namespace smactl::models {

/// Table 4.7: lengths in m, masses in kg, inertias in kg m^2 (about the centres of gravity).
/// Links 1, 2 and counterbalance masses 3 (on link 1, at L3 behind joint 1) and 4 (on link 2,
/// at L4 behind joint 2).
struct FingerGeometry {
  double L0_m = 80.0e-3, L1_m = 77.0e-3, L2_m = 85.0e-3;
  double Lc1_m = 46.1e-3, Lc2_m = 31.5e-3;
  double M1_kg = 31.5e-3, M2_kg = 20.7e-3;
  double J1_kg_m2 = 1.556e-5, J2_kg_m2 = 1.246e-5;
  double L3_m = 44.0e-3, L4_m = 44.0e-3;
  double M3_kg = 95.2e-3, M4_kg = 14.8e-3;
  double J3_kg_m2 = 0.685e-5, J4_kg_m2 = 0.0185e-5;
  double pulley_radius_m = 3.0e-3;                 ///< R
  std::array<double, 2> phi_m_rad{0.7853981633974483, 0.7853981633974483};  ///< phi_mi, 45 deg
  double gravity_m_per_s2 = 9.81;
};

template <class T>
struct Vec2 {
  T x{}, y{};
};

/// Tip position r = [L1 s1 + L2 s12, L0 + L1 c1 + L2 c12] (4.2), m.
template <class T>
Vec2<T> finger_tip(const FingerGeometry& g, const T& phi1, const T& phi2) {
  using std::cos;
  using std::sin;
  return {g.L1_m * sin(phi1) + g.L2_m * sin(phi1 + phi2),
          g.L0_m + g.L1_m * cos(phi1) + g.L2_m * cos(phi1 + phi2)};
}

/// Jacobian dr/dphi (4.3), row-major [[dx/dphi1, dx/dphi2], [dy/dphi1, dy/dphi2]], m/rad.
template <class T>
std::array<T, 4> finger_jacobian(const FingerGeometry& g, const T& phi1, const T& phi2) {
  using std::cos;
  using std::sin;
  const T c1 = cos(phi1), s1 = sin(phi1), c12 = cos(phi1 + phi2), s12 = sin(phi1 + phi2);
  return {g.L1_m * c1 + g.L2_m * c12, g.L2_m * c12, -g.L1_m * s1 - g.L2_m * s12, -g.L2_m * s12};
}

/// Inverse of 4.2: joint angles for a tip position, elbow branch phi2 >= 0 (the thesis's
/// workspace, phi_m = 45 deg). Returns false when the point is out of reach.
bool finger_inverse_kinematics(const FingerGeometry& g, double x_m, double y_m, double& phi1,
                               double& phi2);

/// Wire lengths of joint i (4.1): l1 = l_m - R (phi - phi_m), l2 = l_m + R (phi - phi_m).
/// Wire 1 rotates the joint positively when it contracts.
template <class T>
std::array<T, 2> joint_wire_lengths(const FingerGeometry& g, double l_m, int joint, const T& phi) {
  const T d = g.pulley_radius_m * (phi - g.phi_m_rad[joint]);
  return {l_m - d, l_m + d};
}

/// Rigid-body terms of Appendix A at (phi, phi_dot): inertia M (symmetric 2x2), velocity terms
/// B (with viscous damping b1, b2 in N m s/rad) and gravity torques g.
template <class T>
struct FingerDynamicsTerms {
  T M11, M12, M22;  // kg m^2
  T B1, B2;         // N m
  T g1, g2;         // N m
};

template <class T>
FingerDynamicsTerms<T> finger_dynamics_terms(const FingerGeometry& p, const T& phi1,
                                             const T& phi2, const T& phi1_dot,
                                             const T& phi2_dot, double b1, double b2) {
  using std::cos;
  using std::sin;
  const T c2 = cos(phi2), s2 = sin(phi2), s1 = sin(phi1), s12 = sin(phi1 + phi2);
  const double L1 = p.L1_m, Lc1 = p.Lc1_m, Lc2 = p.Lc2_m, L3 = p.L3_m, L4 = p.L4_m;
  const double M1 = p.M1_kg, M2 = p.M2_kg, M3 = p.M3_kg, M4 = p.M4_kg;
  const double Jsum = p.J1_kg_m2 + p.J2_kg_m2 + p.J3_kg_m2 + p.J4_kg_m2;
  FingerDynamicsTerms<T> d;
  // App. A
  d.M11 = Jsum + M1 * Lc1 * Lc1 + M2 * (L1 * L1 + Lc2 * Lc2 + 2.0 * L1 * Lc2 * c2) + M3 * L3 * L3 +
          M4 * (L1 * L1 + L4 * L4 - 2.0 * L1 * L4 * c2);
  d.M12 = p.J2_kg_m2 + p.J4_kg_m2 + M2 * (Lc2 * Lc2 + L1 * Lc2 * c2) + M4 * (L4 * L4 - L1 * L4 * c2);
  d.M22 = T(p.J2_kg_m2 + p.J4_kg_m2 + M2 * Lc2 * Lc2 + M4 * L4 * L4);
  const T h = (M2 * L1 * Lc2 - M4 * L1 * L4) * s2;
  d.B1 = b1 * phi1_dot - 2.0 * h * phi1_dot * phi2_dot - h * phi2_dot * phi2_dot;  // 4.5
  d.B2 = h * phi1_dot * phi1_dot + b2 * phi2_dot;
  const double gr = p.gravity_m_per_s2;
  d.g2 = -gr * s12 * (M2 * Lc2 - M4 * L4);
  d.g1 = -gr * s1 * (M1 * Lc1 + M2 * L1 - M3 * L3 + M4 * L1) + d.g2;
  return d;
}

/// Joint torques of a tip force F (4.6): w = J^T F, N m.
template <class T>
std::array<T, 2> tip_force_torques(const FingerGeometry& g, const T& phi1, const T& phi2,
                                   const T& Fx_N, const T& Fy_N) {
  const std::array<T, 4> J = finger_jacobian(g, phi1, phi2);
  return {J[0] * Fx_N + J[2] * Fy_N, J[1] * Fx_N + J[3] * Fy_N};
}

/// The spring tip load of §4.7.3: the spring end moves as r_s(t) = r_s0 + a sin(2 pi t / T)
/// (4.14) and pulls the tip with F = [0, k_s (r_s + l_s,ref - r_y)] (4.15).
struct TipSpringLoad {
  double stiffness_N_per_m = 4.0;    ///< k_s
  double rest_length_m = 50e-3;      ///< l_s,ref
  double end_mean_m = 120e-3;        ///< 120 mm in 4.14
  double end_amplitude_m = 4e-3;     ///< 4 mm in 4.14
  double period_s = 10.0;            ///< T
  double force_y_N(double t_s, double tip_y_m) const {
    const double rs = end_mean_m + end_amplitude_m * std::sin(2.0 * M_PI * t_s / period_s);
    return stiffness_N_per_m * (rs + rest_length_m - tip_y_m);
  }
};

}  // namespace smactl::models
