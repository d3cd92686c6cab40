// PI feedback of thesis eq. 3.6 with saturation and anti-windup, and the routing of the total
// input u = u_ol + u_fb (A^2, signed for two-wire channels) to a current (eq. 3.15). This is the
// code that runs in the real-time loop: no allocation, no locks, no I/O.
#pragma once

#include <cmath>

namespace smactl::runtime {

/// One channel's PI law. u is the squared current (A^2), signed for a two-wire channel
/// (positive heats wire 1 / the top wires).
struct PiConfig {
  double kp = 0;            ///< A^2 per output unit (SI)
  double ti_s = 1;          ///< integral time; Ki = kp / ti (3.6)
  double output_sign = -1;  ///< sign of d(output)/du: -1 when heating shortens q (mass rig)
  double u_min_A2 = 0;      ///< 0 for a single wire, -I_max^2 for a pair
  double u_max_A2 = 1;      ///< I_max^2
  double dt_s = 0.05;       ///< sample period
};

/// u_fb = s (Kp e + Kp/ti int e), e = reference - measured, s = output_sign: the sign makes the
/// feedback heat when heating moves the output towards the reference (3.6 has s = -1 for q).
/// Anti-windup (§3.2.1): the integral holds while the total input saturates and the error
/// would drive it further into the limit.
class PiController {
 public:
  PiController() = default;
  explicit PiController(const PiConfig& c) : c_(c) {}

  void reset() { integral_ = 0; }

  /// Total input for this sample: u_ol + u_fb, clamped to [u_min, u_max]. Updates the integral.
  double update(double reference, double measured, double u_ol_A2) {
    return update(reference, measured, u_ol_A2, c_.u_min_A2, c_.u_max_A2);
  }
  /// The same with this sample's own limits inside [u_min, u_max] (e.g. the heating-rate limit),
  /// so that the anti-windup knows every limit the command meets.
  double update(double reference, double measured, double u_ol_A2, double u_min_A2, double u_max_A2) {
    const double e = reference - measured;
    const double s = c_.output_sign;
    const double ki = c_.ti_s > 0 ? c_.kp / c_.ti_s : 0.0;
    const double candidate = integral_ + e * c_.dt_s;
    const double u_try = u_ol_A2 + s * (c_.kp * e + ki * candidate);
    const bool high = u_try > u_max_A2, low = u_try < u_min_A2;
    const bool winding = (high && s * e > 0) || (low && s * e < 0);
    if (!winding) integral_ = candidate;
    u_fb_ = s * (c_.kp * e + ki * integral_);
    const double u = u_ol_A2 + u_fb_;
    saturated_ = u > u_max_A2 || u < u_min_A2;
    return u > u_max_A2 ? u_max_A2 : (u < u_min_A2 ? u_min_A2 : u);
  }

  double feedback_A2() const { return u_fb_; }
  double integral() const { return integral_; }
  bool saturated() const { return saturated_; }
  const PiConfig& config() const { return c_; }

 private:
  PiConfig c_;
  double integral_ = 0, u_fb_ = 0;
  bool saturated_ = false;
};

/// I = sign(u) sqrt(|u|) (3.15).
inline double current_from_input(double u_A2) {
  return u_A2 >= 0 ? std::sqrt(u_A2) : -std::sqrt(-u_A2);
}

/// u = sign(I) I^2, the inverse of 3.15.
inline double input_from_current(double current_A) { return current_A * std::abs(current_A); }

}  // namespace smactl::runtime
