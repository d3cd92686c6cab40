// Linearised rig models, frequency responses, stability margins, closed-loop bandwidth and the
// gain-margin PI tuning of the thesis (§3.2.1, §3.3.1, §3.4.2, §4.5.2; docs/tuning.md).
//
// Every rig the thesis tunes theoretically reduces, per channel, to one third-order plant
//   G_s(s) = g / ((tau s + 1)(M s^2 + b s + k))                          (3.7, 3.14, 3.22, 4.11)
// from the input u = I^2 (A^2) to the output (q in m, or a joint angle phi in rad), built twice:
// with the elastic and with the transformation moduli of the wire (Table 3.2). The controller is
// PI, G_c = K_p (tau_i s + 1) / (tau_i s) (3.8), the open loop L = G_c G_s and the closed loop
// G_cl = L / (1 + L) (3.9). The gain is chosen for a gain margin of 2.5 with tau_i = tau, on the
// transformation model (the smaller gain: §3.2.1).
//
// Sign convention: like the thesis, G_s is written with a positive gain (heating shortens the
// wire, and the sign of the feedback law 3.6 accounts for the direction); margins and bandwidths
// do not depend on it.
#pragma once

#include <smactl/models/material.hpp>
#include <smactl/models/rig.hpp>

#include <complex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace smactl::optimizer {

// ---------------------------------------------------------------------------------------------
// Rational transfer functions and frequency analysis

/// A rational transfer function num(s) / den(s) with real coefficients in ascending powers of s
/// (c[0] + c[1] s + c[2] s^2 + ...). Trailing zero coefficients are dropped; the denominator must
/// not be identically zero.
class TransferFunction {
 public:
  TransferFunction() : num_{0.0}, den_{1.0} {}
  TransferFunction(std::vector<double> numerator_ascending,
                   std::vector<double> denominator_ascending);

  const std::vector<double>& numerator() const { return num_; }
  const std::vector<double>& denominator() const { return den_; }

  /// The value at a complex s.
  std::complex<double> operator()(std::complex<double> s) const;
  /// The frequency response at s = j omega.
  std::complex<double> at_frequency(double omega_rad_per_s) const;

  /// Series connection (product of the two).
  TransferFunction operator*(const TransferFunction& other) const;
  /// The function times a constant.
  TransferFunction scaled(double factor) const;
  /// Unity negative feedback around this open loop: L / (1 + L) (3.9).
  TransferFunction closed_loop() const;
  /// Value at s = 0 (infinite where the denominator vanishes there and the numerator does not).
  double steady_state_gain() const;

 private:
  std::vector<double> num_, den_;
};

/// How frequency responses are scanned: a log grid of `points_per_decade` between omega_min and
/// omega_max (0 = automatic: two decades beyond the magnitude bounds of all nonzero poles and
/// zeros of the functions involved, closed loop included), each sign change refined by bisection
/// in log(omega) until the bracket is narrower than `relative_tolerance`. The grid must be fine
/// enough to separate two crossings: with 200 points per decade, resonances with damping ratios
/// down to about 0.005 are resolved.
struct FrequencyOptions {
  double points_per_decade = 200;
  double omega_min_rad_per_s = 0;
  double omega_max_rad_per_s = 0;
  double relative_tolerance = 1e-14;
};

/// Logarithmically spaced frequencies from lo to hi inclusive, `points_per_decade` per decade.
std::vector<double> log_frequency_grid(double lo_rad_per_s, double hi_rad_per_s,
                                       double points_per_decade);

/// The automatic scan range for the given functions (see FrequencyOptions).
std::pair<double, double> frequency_range(const std::vector<const TransferFunction*>& functions,
                                          const FrequencyOptions& options = {});

/// Gain and phase margins of an open loop L (§3.2.1). The gain margin is 1/|L| at a phase
/// crossover (Im L(j omega) = 0 with Re L < 0, i.e. phase -180 deg modulo 360); with several
/// crossovers the smallest is reported. The phase margin is 180 deg + arg L at a gain crossover
/// (|L| = 1), normalised to (-180, 180]; with several the smallest. Without a phase (gain)
/// crossover the gain (phase) margin is +infinity and its frequency NaN.
struct LoopMargins {
  double gain_margin = 0;                ///< factor, not dB
  double phase_crossover_rad_per_s = 0;  ///< where the gain margin is taken
  double phase_margin_deg = 0;
  double gain_crossover_rad_per_s = 0;  ///< where the phase margin is taken
  double gain_margin_dB() const;
};
LoopMargins loop_margins(const TransferFunction& open_loop, const FrequencyOptions& options = {});

/// Closed-loop bandwidth (§3.2.1): the lowest frequency where |G_cl(j omega)| has dropped 3 dB
/// (a factor 1/sqrt(2)) below its steady-state value |G_cl(0)| (1 for a PI loop). +infinity when
/// it never drops that far inside the scanned range; NaN when G_cl(0) is zero or infinite.
double closed_loop_bandwidth_rad_per_s(const TransferFunction& closed_loop,
                                       const FrequencyOptions& options = {});

/// One point of a Bode plot. The phase is unwrapped along the given frequencies (continuous,
/// starting in (-180, 180]).
struct BodePoint {
  double omega_rad_per_s = 0;
  double magnitude_dB = 0;
  double phase_deg = 0;
};
std::vector<BodePoint> bode(const TransferFunction& g, const std::vector<double>& omegas_rad_per_s);

// ---------------------------------------------------------------------------------------------
// Linearised plants and the PI controller

/// G_s(s) = gain / ((tau s + 1)(inertia s^2 + damping s + stiffness)) (3.7, 3.14, 3.22, 4.11).
/// Translational (q in m): gain = c k_theta in N/A^2, inertia M in kg, damping b in N s/m,
/// stiffness k in N/m. Rotational joint (phi in rad): gain = c k_theta R in N m/A^2, inertia
/// M_ii in kg m^2, damping b_i in N m s/rad, stiffness (k_e1 + k_e2) R^2 in N m/rad.
struct LinearPlant {
  double gain = 0;
  double tau_s = 0;  ///< thermal time constant (2.39)
  double inertia = 0;
  double damping = 0;
  double stiffness = 0;

  TransferFunction transfer_function() const;
  /// sqrt(stiffness / inertia), rad/s: the undamped resonance of the mechanical part.
  double resonance_rad_per_s() const;
  /// Steady-state output per input, m/A^2 or rad/A^2.
  double static_gain() const { return gain / stiffness; }
};

/// G_c(s) = K_p (tau_i s + 1) / (tau_i s) (3.8); kp in A^2 per output unit (A^2/m, A^2/rad).
TransferFunction pi_controller(const models::PiGains& gains);

// ---------------------------------------------------------------------------------------------
// From a rig to its linearised channels

/// The four constant moduli of the two linearised wire models (Table 3.2).
struct LinearModuli {
  double pi_e_elastic_Pa = 0;
  double pi_e_transformation_Pa = 0;
  double pi_theta_elastic_Pa_per_K = 0;
  double pi_theta_transformation_Pa_per_K = 0;
};

/// Table 3.2 as printed: 16.4 GPa, 2.9 GPa, 1.5 MPa/K, 6.5 MPa/K.
LinearModuli thesis_table_3_2_moduli();

/// The thesis's method (§3.2.1): the maximum elastic pi_e, minimum elastic pi_theta, minimum
/// transformation pi_e and maximum transformation pi_theta over 0 <= m, xi <= 1 and
/// theta_min_C <= theta <= theta_max_C (models::moduli_extremes).
LinearModuli moduli_from_material(const models::Material& material, double theta_min_C = 20.0,
                                  double theta_max_C = 100.0);

/// Where a wire is linearised for the exact tangent of 2.38: its Green-Lagrange strain and its
/// tensile force there.
struct WireOperatingPoint {
  double strain = 0;
  double force_N = 0;
};

/// The wire moduli of 3.3: k_e = F_e de/dq (N/m) and k_theta = F_theta (N/K), from pi_e (Pa),
/// pi_theta (Pa/K), the cross-section A_ref (m^2) and the reference length l_ref (m). Without an
/// operating point the small-strain approximation k_e = pi_e A / l_ref, k_theta = pi_theta A
/// (2.38 at e = 0 and f = 0); with one the exact 2.38 with stretch lambda = sqrt(1 + 2 e):
/// F_e = f / lambda^2 + pi_e lambda A, de/dq = lambda / l_ref, F_theta = pi_theta lambda A.
struct WireModuli {
  double k_e_N_per_m = 0;
  double k_theta_N_per_K = 0;
};
WireModuli wire_moduli(double pi_e_Pa, double pi_theta_Pa_per_K, double area_m2, double l_ref_m,
                       const std::optional<WireOperatingPoint>& operating_point = std::nullopt);

struct LinearModelOptions {
  /// The moduli; default: moduli_from_material(rig.material, theta_min_C, theta_max_C).
  std::optional<LinearModuli> moduli;
  double theta_min_C = 20.0;  ///< domain of the Table 3.2 method (§3.2.1)
  double theta_max_C = 100.0;
  /// Exact 2.38 tangents at these operating points instead of the small-strain moduli: the
  /// active wire (mass, bias spring, differential wire 1, finger wire 1 of each joint) and the
  /// passive wire (differential wire 2, finger wire 2). For the finger, l_ref = l_m / lambda.
  std::optional<WireOperatingPoint> active_operating_point;
  std::optional<WireOperatingPoint> passive_operating_point;
  /// Eq. 4.11 as printed: the finger's inertia term is M_ii tau s^2 (physically M_ii s^2; see
  /// docs/tuning.md for which reproduces Table 4.8). Damping stays the physical b_i.
  bool thesis_tau_in_inertia = false;
};

/// One controlled channel of a rig with its two linearised plants.
struct LinearChannel {
  std::string name;         ///< the rig file's pi: channel (wire, pair, joint1, joint2)
  std::string output_unit;  ///< "m" or "rad"
  std::string kp_key;       ///< the rig file's key: kp_A2_per_m or kp_A2_per_rad
  std::string equation;     ///< "3.7", "3.14", "3.22", "4.11"
  LinearPlant elastic, transformation;
  WireModuli active_elastic, active_transformation;    ///< the heated wire's k_e, k_theta
  WireModuli passive_elastic, passive_transformation;  ///< differential / finger: wire 2
  double spring_N_per_m = 0;                           ///< bias spring k_s (3.14)
};

/// The linearised channels of a rig: mass (3.7, k = k_e), bias spring (3.14, k = k_e + k_s),
/// differential (3.22, k = k_e,a + k_e,p, gain with the active wire's k_theta), finger (4.11 per
/// joint at phi = phi_m: M_ii from App. A, b_i = 2 zeta_i sqrt(K_el,i M_ii) from the measured
/// damping ratios at the elastic joint stiffness of these moduli). Throws std::invalid_argument
/// for the beam and the frame: the thesis derives no theoretical gains for them (§5.6, their
/// thermal behaviour is not first order).
std::vector<LinearChannel> linearised_channels(const models::Rig& rig,
                                               const LinearModelOptions& options = {});

// ---------------------------------------------------------------------------------------------
// Gain-margin tuning (§3.2.1)

/// The gain K_p of G_c with the given tau_i for which L = G_c G_s has the gain margin `target`;
/// since L is proportional to K_p this is GM(K_p = 1) / target. +infinity when the loop has no
/// phase crossover (any gain keeps the margin).
double kp_for_gain_margin(const LinearPlant& plant, double ti_s, double target_gain_margin,
                          const FrequencyOptions& options = {});

/// One linearised model of a channel analysed with PI gains.
struct LoopAnalysis {
  models::PiGains gains;
  LoopMargins margins;
  double bandwidth_rad_per_s = 0;
};
LoopAnalysis analyse_loop(const LinearPlant& plant, const models::PiGains& gains,
                          const FrequencyOptions& options = {});

/// A linearised model (elastic or transformation) of one channel in the tuning.
struct RegimeTuning {
  LinearPlant plant;
  double kp_at_target = 0;  ///< this model's own gain for the target margin
  LoopAnalysis own;         ///< the loop at kp_at_target
  LoopAnalysis chosen;      ///< the loop at the channel's chosen gain
};

struct ChannelTuning {
  std::string channel, output_unit, kp_key, equation;
  double target_gain_margin = 0;
  RegimeTuning elastic, transformation;
  models::PiGains chosen;  ///< the smaller of the two gains (stable in both), ti_s = tau
};

/// §3.2.1: K_p for the target gain margin with tau_i = tau on both linearised models; the channel
/// takes the smaller (transformation, in every thesis rig), and both loops are analysed at it.
ChannelTuning tune_gain_margin(const LinearChannel& channel, double target_gain_margin = 2.5,
                               const FrequencyOptions& options = {});

}  // namespace smactl::optimizer
