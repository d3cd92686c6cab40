// Linearised rig models, margins, bandwidth and gain-margin tuning (optimizer/linear_models.hpp).
#include <smactl/optimizer/linear_models.hpp>

#include <smactl/models/finger.hpp>
#include <smactl/models/thesis_wire.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>

namespace smactl::optimizer {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kRadToDeg = 180.0 / std::numbers::pi;

using Poly = std::vector<double>;

void trim(Poly& p) {
  while (p.size() > 1 && p.back() == 0.0) p.pop_back();
  if (p.empty()) p.push_back(0.0);
}

bool is_zero(const Poly& p) {
  return p.size() == 1 && p[0] == 0.0;
}

Poly multiply(const Poly& a, const Poly& b) {
  Poly r(a.size() + b.size() - 1, 0.0);
  for (std::size_t i = 0; i < a.size(); ++i) {
    for (std::size_t j = 0; j < b.size(); ++j) r[i + j] += a[i] * b[j];
  }
  trim(r);
  return r;
}

Poly add(const Poly& a, const Poly& b) {
  Poly r(std::max(a.size(), b.size()), 0.0);
  for (std::size_t i = 0; i < a.size(); ++i) r[i] += a[i];
  for (std::size_t i = 0; i < b.size(); ++i) r[i] += b[i];
  trim(r);
  return r;
}

std::complex<double> horner(const Poly& p, std::complex<double> s) {
  std::complex<double> v = 0.0;
  for (std::size_t i = p.size(); i-- > 0;) v = v * s + p[i];
  return v;
}

/// Magnitude bounds [lo, hi] of the nonzero roots of p (Fujiwara's bound on p and on the
/// reversed polynomial). Returns false when p has no nonzero roots.
bool nonzero_root_bounds(const Poly& p, double& lo, double& hi) {
  std::size_t k = 0;
  while (k < p.size() && p[k] == 0.0) ++k;  // s^k factor: roots at 0
  if (k + 1 >= p.size()) return false;
  const std::size_t n = p.size() - 1 - k;  // degree of the rest
  const auto c = [&](std::size_t i) { return p[k + i]; };
  double up = 0, up_rev = 0;
  for (std::size_t i = 1; i <= n; ++i) {
    const double e = 1.0 / static_cast<double>(i);
    up = std::max(up, std::pow(std::abs(c(n - i) / c(n)), e));
    up_rev = std::max(up_rev, std::pow(std::abs(c(i) / c(0)), e));
  }
  hi = 2.0 * up;
  lo = 1.0 / (2.0 * up_rev);
  return true;
}

/// Bisection in log(omega) of a sign change of f between lo (sign of f(lo)) and hi.
template <class F>
double refine(const F& f, double lo, double hi, double relative_tolerance) {
  const bool f_lo_negative = f(lo) < 0.0;
  for (int it = 0; it < 200 && hi / lo - 1.0 > relative_tolerance; ++it) {
    const double mid = std::sqrt(lo * hi);
    if (mid <= lo || mid >= hi) break;
    if ((f(mid) < 0.0) == f_lo_negative) {
      lo = mid;
    } else {
      hi = mid;
    }
  }
  return std::sqrt(lo * hi);
}

std::vector<double> scan_grid(const std::vector<const TransferFunction*>& functions,
                              const FrequencyOptions& o) {
  const auto [lo, hi] = frequency_range(functions, o);
  return log_frequency_grid(lo, hi, o.points_per_decade);
}

void require_positive(double v, const char* what) {
  if (!(v > 0.0) || !std::isfinite(v)) {
    std::ostringstream os;
    os << what << " must be positive and finite, got " << v;
    throw std::invalid_argument(os.str());
  }
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// TransferFunction

TransferFunction::TransferFunction(std::vector<double> numerator_ascending,
                                   std::vector<double> denominator_ascending)
    : num_(std::move(numerator_ascending)), den_(std::move(denominator_ascending)) {
  trim(num_);
  trim(den_);
  for (double c : num_) {
    if (!std::isfinite(c)) throw std::invalid_argument("transfer function: non-finite numerator");
  }
  for (double c : den_) {
    if (!std::isfinite(c)) {
      throw std::invalid_argument("transfer function: non-finite denominator");
    }
  }
  if (is_zero(den_)) throw std::invalid_argument("transfer function: zero denominator");
}

std::complex<double> TransferFunction::operator()(std::complex<double> s) const {
  return horner(num_, s) / horner(den_, s);
}

std::complex<double> TransferFunction::at_frequency(double omega_rad_per_s) const {
  return (*this)(std::complex<double>(0.0, omega_rad_per_s));
}

TransferFunction TransferFunction::operator*(const TransferFunction& other) const {
  return TransferFunction(multiply(num_, other.num_), multiply(den_, other.den_));
}

TransferFunction TransferFunction::scaled(double factor) const {
  Poly n = num_;
  for (double& c : n) c *= factor;
  return TransferFunction(n, den_);
}

TransferFunction TransferFunction::closed_loop() const {
  return TransferFunction(num_, add(den_, num_));  // 3.9
}

double TransferFunction::steady_state_gain() const {
  std::size_t kn = 0, kd = 0;
  while (kn < num_.size() && num_[kn] == 0.0) ++kn;
  while (kd < den_.size() && den_[kd] == 0.0) ++kd;
  if (kn == num_.size()) return 0.0;
  if (kn > kd) return 0.0;
  if (kn == kd) return num_[kn] / den_[kd];
  return num_[kn] / den_[kd] > 0 ? kInf : -kInf;
}

// ---------------------------------------------------------------------------------------------
// Frequency analysis

std::vector<double> log_frequency_grid(double lo_rad_per_s, double hi_rad_per_s,
                                       double points_per_decade) {
  require_positive(lo_rad_per_s, "log grid: lower frequency");
  require_positive(hi_rad_per_s, "log grid: upper frequency");
  require_positive(points_per_decade, "log grid: points per decade");
  if (hi_rad_per_s < lo_rad_per_s) {
    throw std::invalid_argument("log grid: upper frequency below the lower one");
  }
  const double decades = std::log10(hi_rad_per_s / lo_rad_per_s);
  const int n = std::max(1, static_cast<int>(std::ceil(decades * points_per_decade)));
  std::vector<double> w(static_cast<std::size_t>(n) + 1);
  for (int i = 0; i <= n; ++i) {
    w[static_cast<std::size_t>(i)] = lo_rad_per_s * std::pow(10.0, decades * i / n);
  }
  w.back() = hi_rad_per_s;
  return w;
}

std::pair<double, double> frequency_range(const std::vector<const TransferFunction*>& functions,
                                          const FrequencyOptions& options) {
  double lo = kInf, hi = 0;
  for (const TransferFunction* f : functions) {
    for (const Poly* p : {&f->numerator(), &f->denominator()}) {
      double l = 0, h = 0;
      if (nonzero_root_bounds(*p, l, h)) {
        lo = std::min(lo, l);
        hi = std::max(hi, h);
      }
    }
  }
  if (!(hi > 0)) {  // constants and pure powers of s: any range shows them
    lo = 1.0;
    hi = 1.0;
  }
  lo /= 100.0;
  hi *= 100.0;
  if (options.omega_min_rad_per_s > 0) lo = options.omega_min_rad_per_s;
  if (options.omega_max_rad_per_s > 0) hi = options.omega_max_rad_per_s;
  if (!(hi > lo)) {
    std::ostringstream os;
    os << "frequency range: omega_max " << hi << " rad/s is not above omega_min " << lo << " rad/s";
    throw std::invalid_argument(os.str());
  }
  return {lo, hi};
}

double LoopMargins::gain_margin_dB() const {
  return 20.0 * std::log10(gain_margin);
}

LoopMargins loop_margins(const TransferFunction& open_loop, const FrequencyOptions& options) {
  const std::vector<double> w = scan_grid({&open_loop}, options);
  LoopMargins m{kInf, kNaN, kInf, kNaN};
  const auto im = [&](double om) { return open_loop.at_frequency(om).imag(); };
  const auto mag1 = [&](double om) { return std::abs(open_loop.at_frequency(om)) - 1.0; };
  for (std::size_t i = 0; i + 1 < w.size(); ++i) {
    // phase crossover: Im L changes sign (or vanishes) where Re L < 0
    const double a = im(w[i]), b = im(w[i + 1]);
    if (a == 0.0 || (a < 0.0) != (b < 0.0)) {
      const double om = a == 0.0 ? w[i] : refine(im, w[i], w[i + 1], options.relative_tolerance);
      const std::complex<double> L = open_loop.at_frequency(om);
      if (L.real() < 0.0) {
        const double gm = 1.0 / std::abs(L);
        if (gm < m.gain_margin) {
          m.gain_margin = gm;
          m.phase_crossover_rad_per_s = om;
        }
      }
    }
    // gain crossover: |L| passes 1
    const double c = mag1(w[i]), d = mag1(w[i + 1]);
    if (c == 0.0 || (c < 0.0) != (d < 0.0)) {
      const double om = c == 0.0 ? w[i] : refine(mag1, w[i], w[i + 1], options.relative_tolerance);
      double pm = 180.0 + std::arg(open_loop.at_frequency(om)) * kRadToDeg;
      if (pm > 180.0) pm -= 360.0;
      if (pm < m.phase_margin_deg) {
        m.phase_margin_deg = pm;
        m.gain_crossover_rad_per_s = om;
      }
    }
  }
  return m;
}

double closed_loop_bandwidth_rad_per_s(const TransferFunction& closed_loop,
                                       const FrequencyOptions& options) {
  const double g0 = std::abs(closed_loop.steady_state_gain());
  if (!(g0 > 0.0) || !std::isfinite(g0)) return kNaN;
  const double level = g0 / std::sqrt(2.0);
  const auto f = [&](double om) { return std::abs(closed_loop.at_frequency(om)) - level; };
  FrequencyOptions o = options;
  auto [lo, hi] = frequency_range({&closed_loop}, o);
  // the response must start above the level; extend the scan down if it does not
  for (int k = 0; k < 30 && f(lo) < 0.0; ++k) lo /= 10.0;
  if (f(lo) < 0.0) return kNaN;
  const std::vector<double> w = log_frequency_grid(lo, hi, o.points_per_decade);
  for (std::size_t i = 0; i + 1 < w.size(); ++i) {
    if (f(w[i + 1]) < 0.0) return refine(f, w[i], w[i + 1], o.relative_tolerance);
  }
  return kInf;
}

std::vector<BodePoint> bode(const TransferFunction& g, const std::vector<double>& omegas) {
  std::vector<BodePoint> out;
  out.reserve(omegas.size());
  double previous = 0;
  for (std::size_t i = 0; i < omegas.size(); ++i) {
    const std::complex<double> v = g.at_frequency(omegas[i]);
    double ph = std::arg(v) * kRadToDeg;
    if (i > 0) ph += 360.0 * std::round((previous - ph) / 360.0);
    previous = ph;
    out.push_back({omegas[i], 20.0 * std::log10(std::abs(v)), ph});
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// Plants and controller

TransferFunction LinearPlant::transfer_function() const {
  // (tau s + 1)(M s^2 + b s + k), ascending powers (3.7)
  return TransferFunction(
      {gain}, {stiffness, damping + tau_s * stiffness, inertia + tau_s * damping, tau_s * inertia});
}

double LinearPlant::resonance_rad_per_s() const {
  return std::sqrt(stiffness / inertia);
}

TransferFunction pi_controller(const models::PiGains& g) {
  require_positive(g.ti_s, "PI controller: ti_s");
  return TransferFunction({g.kp, g.kp * g.ti_s}, {0.0, g.ti_s});  // 3.8
}

// ---------------------------------------------------------------------------------------------
// Moduli and rig channels

LinearModuli thesis_table_3_2_moduli() {
  return {16.4e9, 2.9e9, 1.5e6, 6.5e6};
}

LinearModuli moduli_from_material(const models::Material& material, double theta_min_C,
                                  double theta_max_C) {
  const models::ModuliExtremes x = models::moduli_extremes(material, theta_min_C, theta_max_C);
  return {x.pi_e_elastic_max_Pa, x.pi_e_transformation_min_Pa, x.pi_theta_elastic_min_Pa_per_K,
          x.pi_theta_transformation_max_Pa_per_K};
}

WireModuli wire_moduli(double pi_e_Pa, double pi_theta_Pa_per_K, double area_m2, double l_ref_m,
                       const std::optional<WireOperatingPoint>& op) {
  require_positive(area_m2, "wire cross-section A_ref (m^2)");
  require_positive(l_ref_m, "wire reference length l_ref (m)");
  if (!op) return {pi_e_Pa * area_m2 / l_ref_m, pi_theta_Pa_per_K * area_m2};  // 2.38 at e = 0
  if (!(1.0 + 2.0 * op->strain > 0.0)) {
    throw std::invalid_argument("wire operating point: strain must exceed -0.5");
  }
  const models::ForceTangent<double> ft =
      models::force_tangent(models::Tangent<double>{pi_e_Pa, pi_theta_Pa_per_K}, op->strain,
                            op->force_N, area_m2);                   // 2.38
  const double de_dq = std::sqrt(1.0 + 2.0 * op->strain) / l_ref_m;  // from 3.4
  return {ft.F_e_N * de_dq, ft.F_theta_N_per_K};  // k_e = F_e de/dq, k_theta = F_theta (3.3)
}

namespace {

void check_moduli(const LinearModuli& m) {
  require_positive(m.pi_e_elastic_Pa, "pi_e elastic (Pa)");
  require_positive(m.pi_e_transformation_Pa, "pi_e transformation (Pa)");
  require_positive(m.pi_theta_elastic_Pa_per_K, "pi_theta elastic (Pa/K)");
  require_positive(m.pi_theta_transformation_Pa_per_K, "pi_theta transformation (Pa/K)");
}

}  // namespace

std::vector<LinearChannel> linearised_channels(const models::Rig& rig,
                                               const LinearModelOptions& o) {
  using models::RigType;
  if (rig.type == RigType::beam || rig.type == RigType::frame) {
    throw std::invalid_argument(
        "rig '" + rig.name + "' (" + models::to_string(rig.type) +
        "): no linearised model: the thesis derives no theoretical PI gains for the "
        "SMA-polypropylene beam (§5.6): its thermal behaviour (conduction through the matrix, "
        "5.17-5.28) is not first order, so eqs. 3.7-3.22 do not apply");
  }
  const LinearModuli mod =
      o.moduli ? *o.moduli : moduli_from_material(rig.material, o.theta_min_C, o.theta_max_C);
  check_moduli(mod);
  const models::WireParameters& w = rig.wire;
  require_positive(w.tau_s, "wire.tau_s");
  require_positive(w.c_K_per_A2, "wire.c_K_per_A2");

  LinearChannel ch;
  ch.spring_N_per_m = 0;
  const auto wires = [&](double l_ref_m, const std::optional<WireOperatingPoint>& op,
                         WireModuli& el, WireModuli& tr) {
    el = wire_moduli(mod.pi_e_elastic_Pa, mod.pi_theta_elastic_Pa_per_K, w.area_m2, l_ref_m, op);
    tr = wire_moduli(mod.pi_e_transformation_Pa, mod.pi_theta_transformation_Pa_per_K, w.area_m2,
                     l_ref_m, op);
  };

  if (rig.type == RigType::finger) {
    if (!rig.finger) throw std::invalid_argument("rig '" + rig.name + "': no finger section");
    const models::FingerParameters& fp = *rig.finger;
    const models::FingerGeometry& g = fp.geometry;
    require_positive(fp.wire_length_m, "finger.wire_length (m)");
    require_positive(g.pulley_radius_m, "finger.pulley_radius (m)");
    const auto l_ref = [&](const std::optional<WireOperatingPoint>& op) {
      return op ? fp.wire_length_m / std::sqrt(1.0 + 2.0 * op->strain) : fp.wire_length_m;
    };
    WireModuli a_el, a_tr, p_el, p_tr;
    wires(l_ref(o.active_operating_point), o.active_operating_point, a_el, a_tr);
    wires(l_ref(o.passive_operating_point), o.passive_operating_point, p_el, p_tr);
    const models::FingerDynamicsTerms<double> d = models::finger_dynamics_terms(
        g, g.phi_m_rad[0], g.phi_m_rad[1], 0.0, 0.0, 0.0, 0.0);  // App. A at phi_m
    const double R = g.pulley_radius_m;
    std::vector<LinearChannel> out;
    for (int j = 0; j < 2; ++j) {
      LinearChannel c;
      c.name = rig.channel_names().at(rig.amplifier == models::Amplifier::per_wire ? 2 * j : j);  // the pair's one PI
      c.output_unit = "rad";
      c.kp_key = "kp_A2_per_rad";
      c.equation = "4.11";
      c.active_elastic = a_el;
      c.active_transformation = a_tr;
      c.passive_elastic = p_el;
      c.passive_transformation = p_tr;
      const double Mii = j == 0 ? d.M11 : d.M22;
      const double K_el = (a_el.k_e_N_per_m + p_el.k_e_N_per_m) * R * R;
      const double K_tr = (a_tr.k_e_N_per_m + p_tr.k_e_N_per_m) * R * R;
      // viscous damping from the measured damping ratio (§4.2) at the elastic joint stiffness
      const double b = 2.0 * fp.damping_ratio[static_cast<std::size_t>(j)] * std::sqrt(K_el * Mii);
      const double inertia = o.thesis_tau_in_inertia ? Mii * w.tau_s : Mii;  // 4.11 as printed
      // G = c k_theta R / ((tau s + 1)(M_ii s^2 + b_i s + (k_e1 + k_e2) R^2))   (4.11)
      c.elastic = {w.c_K_per_A2 * a_el.k_theta_N_per_K * R, w.tau_s, inertia, b, K_el};
      c.transformation = {w.c_K_per_A2 * a_tr.k_theta_N_per_K * R, w.tau_s, inertia, b, K_tr};
      out.push_back(c);
    }
    return out;
  }

  require_positive(rig.mass_kg, "mechanics.mass_kg");
  if (!(rig.damping_N_s_per_m >= 0.0)) {
    throw std::invalid_argument("mechanics.damping_N_s_per_m must not be negative");
  }
  wires(w.l_ref_m, o.active_operating_point, ch.active_elastic, ch.active_transformation);
  ch.output_unit = "m";
  ch.kp_key = "kp_A2_per_m";
  double k_extra_el = 0, k_extra_tr = 0;
  switch (rig.type) {
    case RigType::mass:
      ch.name = "wire";
      ch.equation = "3.7";
      break;
    case RigType::bias_spring:
      if (!rig.spring) throw std::invalid_argument("rig '" + rig.name + "': no spring section");
      ch.name = "wire";
      ch.equation = "3.14";
      ch.spring_N_per_m = rig.spring->stiffness_N_per_m;
      k_extra_el = k_extra_tr = ch.spring_N_per_m;  // k_e + k_s
      break;
    case RigType::differential:
      ch.name = rig.channel_names().at(0);  // "pair", or "wire1": the per-wire pair's one PI
      ch.equation = "3.22";
      wires(w.l_ref_m, o.passive_operating_point, ch.passive_elastic, ch.passive_transformation);
      k_extra_el = ch.passive_elastic.k_e_N_per_m;  // k_e,a + k_e,p
      k_extra_tr = ch.passive_transformation.k_e_N_per_m;
      break;
    default:
      throw std::invalid_argument("rig '" + rig.name + "': unsupported rig type");
  }
  // G_s = c k_theta / ((tau s + 1)(M s^2 + b s + k))   (3.7, 3.14, 3.22)
  ch.elastic = {w.c_K_per_A2 * ch.active_elastic.k_theta_N_per_K, w.tau_s, rig.mass_kg,
                rig.damping_N_s_per_m, ch.active_elastic.k_e_N_per_m + k_extra_el};
  ch.transformation = {w.c_K_per_A2 * ch.active_transformation.k_theta_N_per_K, w.tau_s,
                       rig.mass_kg, rig.damping_N_s_per_m,
                       ch.active_transformation.k_e_N_per_m + k_extra_tr};
  return {ch};
}

// ---------------------------------------------------------------------------------------------
// Tuning

double kp_for_gain_margin(const LinearPlant& plant, double ti_s, double target_gain_margin,
                          const FrequencyOptions& options) {
  require_positive(target_gain_margin, "target gain margin");
  const TransferFunction L = pi_controller({1.0, ti_s}) * plant.transfer_function();
  const LoopMargins m = loop_margins(L, options);
  return m.gain_margin / target_gain_margin;  // L is proportional to K_p
}

LoopAnalysis analyse_loop(const LinearPlant& plant, const models::PiGains& gains,
                          const FrequencyOptions& options) {
  const TransferFunction L = pi_controller(gains) * plant.transfer_function();
  LoopAnalysis a;
  a.gains = gains;
  a.margins = loop_margins(L, options);
  a.bandwidth_rad_per_s = closed_loop_bandwidth_rad_per_s(L.closed_loop(), options);
  return a;
}

ChannelTuning tune_gain_margin(const LinearChannel& channel, double target_gain_margin,
                               const FrequencyOptions& options) {
  ChannelTuning t;
  t.channel = channel.name;
  t.output_unit = channel.output_unit;
  t.kp_key = channel.kp_key;
  t.equation = channel.equation;
  t.target_gain_margin = target_gain_margin;
  // §3.2.1: "the integral time constant is taken equal to the thermal time constant"
  const double ti = channel.transformation.tau_s;
  t.elastic.plant = channel.elastic;
  t.transformation.plant = channel.transformation;
  for (RegimeTuning* r : {&t.elastic, &t.transformation}) {
    r->kp_at_target = kp_for_gain_margin(r->plant, ti, target_gain_margin, options);
  }
  const double kp = std::min(t.elastic.kp_at_target, t.transformation.kp_at_target);
  if (!std::isfinite(kp)) {
    throw std::invalid_argument("channel '" + channel.name +
                                "': neither linearised loop has a phase crossover, so the gain "
                                "margin sets no limit on K_p");
  }
  t.chosen = {kp, ti};
  for (RegimeTuning* r : {&t.elastic, &t.transformation}) {
    if (std::isfinite(r->kp_at_target)) {
      r->own = analyse_loop(r->plant, {r->kp_at_target, ti}, options);
    } else {
      r->own.gains = {r->kp_at_target, ti};
      r->own.margins = {kInf, kNaN, kNaN, kNaN};
      r->own.bandwidth_rad_per_s = kNaN;
    }
    r->chosen = analyse_loop(r->plant, t.chosen, options);
  }
  return t;
}

}  // namespace smactl::optimizer
