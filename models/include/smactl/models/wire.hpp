// Wire kinematics (eq. 2.19, 2.36) and the lumped thermal model of a free wire (eq. 2.39).
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>

namespace smactl::models {

/// Undeformed geometry of a wire: l_ref is the length of the unloaded austenitic wire at room
/// temperature (§3.2), A_ref its cross-section.
struct WireGeometry {
  double l_ref_m = 0;
  double a_ref_m2 = 0;
};

/// Green-Lagrange strain from length (2.19).
template <class T>
T strain_from_length(const T& length_m, const WireGeometry& g) {
  const T r = length_m / g.l_ref_m;
  return T(0.5) * (r * r - T(1.0));
}

/// Length from Green-Lagrange strain (inverse of 2.19).
template <class T>
T length_from_strain(const T& strain, const WireGeometry& g) {
  using std::sqrt;
  return g.l_ref_m * sqrt(T(1.0) + T(2.0) * strain);
}

/// 2nd Piola-Kirchhoff stress from force and current length (2.19), Pa.
template <class T>
T stress_from_force(const T& force_N, const T& length_m, const WireGeometry& g) {
  return force_N * g.l_ref_m / (g.a_ref_m2 * length_m);
}

/// Force from strain and stress (2.36), N.
template <class T>
T force_from_strain_stress(const T& strain, const T& stress_Pa, const WireGeometry& g) {
  using std::sqrt;
  return sqrt(T(1.0) + T(2.0) * strain) * stress_Pa * g.a_ref_m2;
}

/// Physical data of a free wire in air, from which tau and c of 2.39 follow.
struct WireThermalPhysics {
  double density_kg_per_m3 = 0;             ///< rho
  double specific_heat_J_per_kgK = 0;       ///< c_p
  double resistivity_ohm_m = 0;             ///< r_el (specific electric resistance)
  double heat_transfer_W_per_m2K = 0;       ///< H
  double diameter_m = 0;                    ///< round wire: A = pi d^2/4, d_s = pi d
};

/// tau theta_dot + (theta - theta_inf) = c I^2 (2.39).
struct LumpedThermal {
  double tau_s = 0;          ///< thermal time constant
  double c_K_per_A2 = 0;     ///< steady-state temperature rise per squared current
  double ambient_C = 22.0;   ///< theta_inf

  /// tau = rho c_p A / (H d_s) as in 2.39. The thesis prints c = r_el l / (H A^2 d_s), which is
  /// not dimensionally a temperature per A^2 (it is K/(m A^2)); the heat balance per unit length,
  /// I^2 r_el / A = H d_s (theta - theta_inf), gives c = r_el / (H A d_s), used here.
  static LumpedThermal from_physics(const WireThermalPhysics& w, double ambient_C);

  /// Steady-state temperature for a constant current.
  double steady_state_C(double current_A) const { return ambient_C + c_K_per_A2 * current_A * current_A; }

  /// Exact zero-order-hold step of 2.39 over dt with constant current:
  /// theta(t+dt) = theta_ss + (theta - theta_ss) exp(-dt/tau), theta_ss = theta_inf + c I^2.
  template <class T>
  T step(const T& theta_C, const T& current_A, double dt_s) const {
    return step_with_decay(theta_C, current_A, decay(dt_s));
  }
  /// exp(-dt/tau) of one step over dt: a caller stepping many times by the same dt computes it once.
  double decay(double dt_s) const { return std::exp(-dt_s / tau_s); }
  /// step() with its decay(dt) given.
  template <class T>
  T step_with_decay(const T& theta_C, const T& current_A, double decay) const {
    const T theta_ss = T(ambient_C) + c_K_per_A2 * current_A * current_A;
    return theta_ss + (theta_C - theta_ss) * decay;
  }

  /// Squared current that brings theta to theta_next in one ZOH step (inverse of step), A^2;
  /// may be negative when the target needs faster cooling than I = 0 gives.
  template <class T>
  T squared_current_for_step(const T& theta_C, const T& theta_next_C, double dt_s) const {
    const double decay = std::exp(-dt_s / tau_s);
    return ((theta_next_C - theta_C * decay) / (1.0 - decay) - T(ambient_C)) / c_K_per_A2;
  }
};

}  // namespace smactl::models
