// The bilinear SMA constitutive model of thesis chapter 2 (eqs. 2.19-2.38, 2.62-2.66, 5.31-5.32),
// written once as templates on the scalar type so that the simulator (double), Ceres (Jet) and
// Ipopt derivative code share it.
//
// State of a wire: martensite fraction m in [0, 1], loop coordinate xi, temperature theta (deg C).
// Strain e (Green-Lagrange) and stress p (2nd Piola-Kirchhoff, Pa) are bilinear in (m, xi):
//   e = e1 + e2 xi + e3 m + e4 xi m,   p = p1 + p2 xi + p3 m + p4 xi m           (2.24-2.25)
// with every coefficient affine in theta: e_k = e_ka theta + e_kb                  (2.26)
// The unit square in (m, xi) maps to the loop with vertices af (0,0), ms (0,1), mf (1,1),
// as (1,0). xi < 0 only with m = 0 (elastic austenite), xi > 1 only with m = 1 (elastic
// martensite). Only one of m, xi changes at a time (2.20-2.21).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>

namespace smactl::models {

/// The 16 coefficients of eq. 2.26: e_k(theta) = e_per_K[k]*theta + e[k],
/// p_k(theta) = p_Pa_per_K[k]*theta + p_Pa[k], theta in deg C, k = 0..3 for e1..e4 / p1..p4.
template <class T>
struct BilinearCoefficients {
  std::array<T, 4> e_per_K{};     ///< strain slopes e_ka, 1/K
  std::array<T, 4> e{};           ///< strain offsets e_kb, dimensionless
  std::array<T, 4> p_Pa_per_K{};  ///< stress slopes p_ka, Pa/K
  std::array<T, 4> p_Pa{};        ///< stress offsets p_kb, Pa

  template <class U>
  BilinearCoefficients<U> cast() const {
    BilinearCoefficients<U> out;
    for (int k = 0; k < 4; ++k) {
      out.e_per_K[k] = U(e_per_K[k]);
      out.e[k] = U(e[k]);
      out.p_Pa_per_K[k] = U(p_Pa_per_K[k]);
      out.p_Pa[k] = U(p_Pa[k]);
    }
    return out;
  }
};

/// Coefficients evaluated at one temperature, with their temperature derivatives.
template <class T>
struct CoefficientsAt {
  std::array<T, 4> e{}, p{};                  // e1..e4 (-), p1..p4 (Pa)
  std::array<T, 4> de_dtheta{}, dp_dtheta{};  // 1/K, Pa/K
};

/// Martensite fraction, loop coordinate, temperature (deg C).
template <class T>
struct WireState {
  T m{};
  T xi{};
  T theta_C{};
};

/// Which part of the loop a state is on / a step ended on. Elastic covers both the inside of
/// the loop and the elastic austenite (xi < 0) and martensite (xi > 1) lines.
enum class Branch { elastic, am, ma };

inline const char* to_string(Branch b) {
  switch (b) {
    case Branch::elastic: return "elastic";
    case Branch::am: return "AM";
    case Branch::ma: return "MA";
  }
  return "?";
}

/// How a driver step ended.
enum class DriverStatus {
  ok,
  degenerate,      ///< temperature driver: the line does not move with theta (pi_theta = 0);
                   ///< the admissible temperature nearest the requested target was taken
  out_of_range,    ///< temperature driver: the only solution lies outside the material's range
  no_solution,     ///< temperature driver: no state reproduces the given strain and stress
};

inline const char* to_string(DriverStatus s) {
  switch (s) {
    case DriverStatus::ok: return "ok";
    case DriverStatus::degenerate: return "degenerate";
    case DriverStatus::out_of_range: return "out_of_range";
    case DriverStatus::no_solution: return "no_solution";
  }
  return "?";
}

template <class T>
struct DriverResult {
  WireState<T> state;
  T strain{};
  T stress_Pa{};
  Branch branch = Branch::elastic;  ///< branch of the final state: the tangent that applies there
  DriverStatus status = DriverStatus::ok;
};

template <class T>
struct StrainStress {
  T strain{};
  T stress_Pa{};
};

// ---------------------------------------------------------------------------------------------
// Coefficients and the bilinear map

/// eq. 2.26: all coefficients at theta.
template <class T, class C>
inline CoefficientsAt<T> coefficients_at(const BilinearCoefficients<C>& c, const T& theta_C) {
  // built in place: a default-constructed one is zeroed first, a measurable share of the plant's step
  const auto at_theta = [&theta_C](const std::array<C, 4>& slope, const std::array<C, 4>& offset) {
    return std::array<T, 4>{slope[0] * theta_C + offset[0], slope[1] * theta_C + offset[1],
                            slope[2] * theta_C + offset[2], slope[3] * theta_C + offset[3]};
  };
  const auto as_T = [](const std::array<C, 4>& a) { return std::array<T, 4>{T(a[0]), T(a[1]), T(a[2]), T(a[3])}; };
  return {at_theta(c.e_per_K, c.e), at_theta(c.p_Pa_per_K, c.p_Pa), as_T(c.e_per_K), as_T(c.p_Pa_per_K)};
}

/// eqs. 2.24-2.25: (m, xi) -> (e, p) at the temperature the coefficients were evaluated at.
template <class T>
inline StrainStress<T> strain_stress(const CoefficientsAt<T>& at, const T& m, const T& xi) {
  return {at.e[0] + at.e[1] * xi + at.e[2] * m + at.e[3] * xi * m,
          at.p[0] + at.p[1] * xi + at.p[2] * m + at.p[3] * xi * m};
}

template <class T, class C>
StrainStress<T> strain_stress(const BilinearCoefficients<C>& c, const WireState<T>& s) {
  return strain_stress(coefficients_at(c, s.theta_C), s.m, s.xi);
}

/// Loop vertices at one temperature (Fig. 2.5): af (m=0,xi=0), ms (0,1), mf (1,1), as (1,0).
template <class T>
struct Vertices {
  StrainStress<T> af, ms, mf, as;
};

template <class T>
Vertices<T> vertices(const CoefficientsAt<T>& at) {
  return {strain_stress(at, T(0.0), T(0.0)), strain_stress(at, T(0.0), T(1.0)),
          strain_stress(at, T(1.0), T(1.0)), strain_stress(at, T(1.0), T(0.0))};
}

namespace detail {

/// Real roots of a x^2 + b x + c = 0, numerically stable; linear when |a| is negligible against
/// b over the scale x_scale. Returns the number of roots (0, 1 or 2) in r.
template <class T>
int solve_quadratic(const T& a, const T& b, const T& c, double x_scale, std::array<T, 2>& r) {
  using std::abs;
  using std::sqrt;
  if (abs(a) * x_scale <= 1e-13 * abs(b)) {
    if (b == T(0.0)) return 0;
    r[0] = -c / b;
    return 1;
  }
  const T disc = b * b - T(4.0) * a * c;
  if (disc < T(0.0)) {
    // Tangent within rounding: accept the double root.
    if (-disc <= 1e-12 * (b * b + abs(T(4.0) * a * c))) {
      r[0] = -b / (T(2.0) * a);
      return 1;
    }
    return 0;
  }
  const T sq = sqrt(disc);
  const T q = b >= T(0.0) ? T(-0.5) * (b + sq) : T(-0.5) * (b - sq);
  if (q == T(0.0)) {
    r[0] = T(0.0);
    return 1;
  }
  r[0] = q / a;
  r[1] = c / q;
  return 2;
}

/// Which of the coefficient rows (strain or stress) drives a fixed-temperature solve.
template <class T>
struct Row {
  T y1, y2, y3, y4;
};

template <class T>
inline Row<T> strain_row(const CoefficientsAt<T>& at) {
  return {at.e[0], at.e[1], at.e[2], at.e[3]};
}
template <class T>
inline Row<T> stress_row(const CoefficientsAt<T>& at) {
  return {at.p[0], at.p[1], at.p[2], at.p[3]};
}

/// Return mapping at fixed temperature driven by one of e or p (2.20-2.21, §2.4.3): try m fixed;
/// if xi leaves [0, 1] move along the AM side (xi = 1) or the MA side (xi = 0); past a vertex,
/// continue on the elastic martensite (m = 1) or austenite (m = 0) line. Requires the row to
/// increase with xi at fixed m and with m along both sides (guaranteed by material validation).
template <class T>
inline void return_map_fixed_temperature(const Row<T>& r, const T& m0, const T& y, T& m, T& xi,
                                         Branch& branch) {
  m = m0;
  xi = (y - r.y1 - r.y3 * m0) / (r.y2 + r.y4 * m0);
  branch = Branch::elastic;
  if (xi > T(1.0) && m0 < T(1.0)) {  // AM side
    xi = T(1.0);
    m = (y - r.y1 - r.y2) / (r.y3 + r.y4);
    branch = Branch::am;
    if (m >= T(1.0)) {  // past mf: elastic martensite
      m = T(1.0);
      xi = (y - r.y1 - r.y3) / (r.y2 + r.y4);
      branch = Branch::elastic;
    }
  } else if (xi < T(0.0) && m0 > T(0.0)) {  // MA side
    xi = T(0.0);
    m = (y - r.y1) / r.y3;
    branch = Branch::ma;
    if (m <= T(0.0)) {  // past af: elastic austenite
      m = T(0.0);
      xi = (y - r.y1) / r.y2;
      branch = Branch::elastic;
    }
  }
}

}  // namespace detail

// ---------------------------------------------------------------------------------------------
// The three drivers

/// Strain + temperature -> stress (return mapping, 2.20-2.26). `previous` supplies m.
template <class T, class C>
inline DriverResult<T> stress_from_strain(const BilinearCoefficients<C>& c, const WireState<T>& previous,
                                          const T& strain, const T& theta_C) {
  const CoefficientsAt<T> at = coefficients_at(c, theta_C);
  DriverResult<T> out;
  out.state.theta_C = theta_C;
  detail::return_map_fixed_temperature(detail::strain_row(at), previous.m, strain, out.state.m,
                                       out.state.xi, out.branch);
  out.strain = strain;
  out.stress_Pa = strain_stress(at, out.state.m, out.state.xi).stress_Pa;
  return out;
}

/// Stress + temperature -> strain (return mapping, 2.20-2.26). `previous` supplies m.
template <class T, class C>
inline DriverResult<T> strain_from_stress(const BilinearCoefficients<C>& c, const WireState<T>& previous,
                                          const T& stress_Pa, const T& theta_C) {
  const CoefficientsAt<T> at = coefficients_at(c, theta_C);
  DriverResult<T> out;
  out.state.theta_C = theta_C;
  detail::return_map_fixed_temperature(detail::stress_row(at), previous.m, stress_Pa, out.state.m,
                                       out.state.xi, out.branch);
  out.strain = strain_stress(at, out.state.m, out.state.xi).strain;
  out.stress_Pa = stress_Pa;
  return out;
}

/// Options of the temperature driver.
struct TemperatureDriverOptions {
  double theta_min_C = 20.0;  ///< material's temperature range: roots inside it are preferred
  double theta_max_C = 100.0;
  /// Where several temperatures satisfy the step equally (two roots of the quadratic, or a
  /// degenerate line with pi_theta = 0), the one nearest this is taken; NaN means the previous
  /// temperature (what the open loop uses, docs/model.md).
  double target_C = std::numeric_limits<double>::quiet_NaN();
};

namespace detail {

/// Fixed one of (m, xi) at `fixed`; unknowns theta and the other coordinate `free`:
///   e = Ae(theta) + Be(theta)*free,  p = Ap(theta) + Bp(theta)*free, all affine in theta.
/// `fix_m` true: fixed m, free xi (elastic); false: fixed xi, free m (transformation).
template <class T>
struct AffineLine {
  T ea, eb, Ea, Eb;  // Ae = ea*theta + eb, Be = Ea*theta + Eb
  T pa, pb, Pa, Pb;
};

template <class T, class C>
AffineLine<T> line_at_fixed(const BilinearCoefficients<C>& c, const T& fixed, bool fix_m) {
  // e = e1 + e2 xi + e3 m + e4 xi m. Fixed m: A = e1 + e3 m, B = e2 + e4 m.
  // Fixed xi: A = e1 + e2 xi, B = e3 + e4 xi.
  const int i_a = fix_m ? 2 : 1;  // coefficient multiplying `fixed` alone
  const int i_b = fix_m ? 1 : 2;  // coefficient multiplying `free` alone
  AffineLine<T> l;
  l.ea = c.e_per_K[0] + c.e_per_K[i_a] * fixed;
  l.eb = c.e[0] + c.e[i_a] * fixed;
  l.Ea = c.e_per_K[i_b] + c.e_per_K[3] * fixed;
  l.Eb = c.e[i_b] + c.e[3] * fixed;
  l.pa = c.p_Pa_per_K[0] + c.p_Pa_per_K[i_a] * fixed;
  l.pb = c.p_Pa[0] + c.p_Pa[i_a] * fixed;
  l.Pa = c.p_Pa_per_K[i_b] + c.p_Pa_per_K[3] * fixed;
  l.Pb = c.p_Pa[i_b] + c.p_Pa[3] * fixed;
  return l;
}

/// Rounding allowance at the ends of the material's temperature range, K.
inline constexpr double kRangeSlack_K = 1e-9;

/// Typical modulus used to weigh the stress equation against the strain equation (Pa).
inline constexpr double kStressScale_Pa = 1e10;

/// The free coordinate at theta, least squares over both equations (exact at a true root).
template <class T>
T free_coordinate(const AffineLine<T>& l, const T& theta, const T& e, const T& p) {
  const T Be = l.Ea * theta + l.Eb;
  const T Bp = (l.Pa * theta + l.Pb) / kStressScale_Pa;
  const T re = e - (l.ea * theta + l.eb);
  const T rp = (p - (l.pa * theta + l.pb)) / kStressScale_Pa;
  return (re * Be + rp * Bp) / (Be * Be + Bp * Bp);
}

template <class T>
double value_of(const T& x);

inline double value_of(const double& x) { return x; }

template <class T>
double value_of(const T& x) {
  return value_of(x.a);  // ceres::Jet and nested jets
}

struct Candidate {
  bool found = false;
  bool degenerate = false;
  bool in_range = false;
};

/// Solve (p - Ap)Be - (e - Ae)Bp = 0 for theta. Of two roots, the one whose free coordinate lies
/// in [free_lo, free_hi], then the one inside the material's range, then the one nearest target_C. A degenerate line (no theta dependence) takes the theta nearest
/// target_C for which the free coordinate lies in [free_lo, free_hi]. The caller checks the free
/// coordinate of a non-degenerate root.
template <class T>
Candidate solve_line_temperature(const AffineLine<T>& l, const T& e, const T& p,
                                 double free_lo, double free_hi, double target_C,
                                 const TemperatureDriverOptions& opt, T& theta, T& free) {
  using std::abs;
  const T P0 = p - l.pb, E0 = e - l.eb;
  const T a = -l.pa * l.Ea + l.ea * l.Pa;
  const T b = P0 * l.Ea - l.pa * l.Eb - E0 * l.Pa + l.ea * l.Pb;
  const T cc = P0 * l.Eb - E0 * l.Pb;
  const double ts = std::max({std::abs(opt.theta_min_C), std::abs(opt.theta_max_C), 1.0});
  const double mag = value_of(abs(P0 * l.Eb) + abs(E0 * l.Pb) + abs(l.pa * l.Eb) * ts +
                              abs(l.ea * l.Pb) * ts + abs(P0 * l.Ea) * ts + abs(E0 * l.Pa) * ts +
                              abs(l.pa * l.Ea) * ts * ts + abs(l.ea * l.Pa) * ts * ts);
  Candidate cand;
  const auto admissible = [&](const T& f) {
    const double fv = value_of(f);
    const double tol = 1e-12;
    return fv >= free_lo - tol && fv <= free_hi + tol;
  };
  const double av = value_of(a), bv = value_of(b), cv = value_of(cc);
  if (mag == 0.0 || std::abs(av) * ts * ts + std::abs(bv) * ts <= 1e-11 * mag) {
    if (std::abs(cv) > 1e-11 * mag) return cand;  // no temperature puts the point on the line
    // Degenerate: the line does not move with theta. The free coordinate is a Moebius function
    // of theta; take the admissible theta nearest the target.
    cand.degenerate = true;
    theta = T(target_C);
    free = free_coordinate(l, theta, e, p);
    const double fv = value_of(free);
    if (!admissible(free)) {
      const double bound = fv < free_lo ? free_lo : free_hi;
      // e - Ae(theta) = bound * Be(theta): linear in theta (stress row if the strain row is flat).
      const T denom_e = l.ea + T(bound) * l.Ea;
      const T denom_p = (l.pa + T(bound) * l.Pa) / kStressScale_Pa;
      if (abs(denom_e) >= abs(denom_p)) {
        if (value_of(abs(denom_e)) == 0.0) return Candidate{};
        theta = (e - l.eb - T(bound) * l.Eb) / denom_e;
      } else {
        theta = (p - l.pb - T(bound) * l.Pb) / kStressScale_Pa / denom_p;
      }
      free = T(bound);
    }
    cand.found = true;
    cand.in_range = value_of(theta) >= opt.theta_min_C - kRangeSlack_K &&
                    value_of(theta) <= opt.theta_max_C + kRangeSlack_K;
    return cand;
  }
  std::array<T, 2> roots;
  const int n = solve_quadratic(a, b, cc, ts, roots);
  // A root whose free coordinate lies in [free_lo, free_hi] before one that leaves it, then one
  // inside the range, then the nearest the target: the admissible root is never passed over.
  int best = -1;
  bool best_adm = false, best_in = false;
  double best_dist = std::numeric_limits<double>::infinity();
  for (int i = 0; i < n; ++i) {
    const double tv = value_of(roots[i]);
    if (!std::isfinite(tv)) continue;
    const bool adm = admissible(free_coordinate(l, roots[i], e, p));
    const bool in = tv >= opt.theta_min_C - kRangeSlack_K && tv <= opt.theta_max_C + kRangeSlack_K;
    const double dist = std::abs(tv - target_C);
    const bool better = best < 0 || (adm != best_adm ? adm
                                     : in != best_in ? in
                                                     : dist < best_dist);
    if (better) {
      best = i;
      best_adm = adm;
      best_in = in;
      best_dist = dist;
    }
  }
  if (best < 0) return cand;
  theta = roots[best];
  free = free_coordinate(l, theta, e, p);
  cand.found = true;
  cand.in_range = best_in;
  return cand;
}

}  // namespace detail

/// Strain + stress -> temperature (the inverse the open loop needs). The same return mapping:
/// try m fixed (a quadratic in theta, closed form); if xi leaves its range, move along the AM
/// (xi = 1) or MA (xi = 0) side (again a quadratic), past a vertex onto the elastic martensite
/// or austenite line. Of two roots the admissible one, then the one inside the material's range
/// nearest the target
/// (default: the previous temperature) is taken; a degenerate line (pi_theta = 0) is reported
/// with status `degenerate` and resolved the same way. A solution outside the range is not
/// admissible: the next line of the chain is tried, and `out_of_range` is returned only when no
/// line has a solution inside the range.
template <class T, class C>
DriverResult<T> temperature_from_strain_stress(const BilinearCoefficients<C>& c,
                                               const WireState<T>& previous, const T& strain,
                                               const T& stress_Pa,
                                               const TemperatureDriverOptions& opt = {}) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  const double target =
      std::isnan(opt.target_C) ? detail::value_of(previous.theta_C) : opt.target_C;
  const double m0 = detail::value_of(previous.m);
  DriverResult<T> out;
  out.strain = strain;
  out.stress_Pa = stress_Pa;

  const auto finish = [&](const detail::Candidate& cand, Branch br) {
    out.branch = br;
    out.status = cand.degenerate ? DriverStatus::degenerate
                 : cand.in_range ? DriverStatus::ok
                                 : DriverStatus::out_of_range;
    return out;
  };

  // A root outside the material's range is not admissible (§2.4.3): such a solution falls
  // through to the transformation sides and is returned only when no side has one in range.
  DriverResult<T> outside;
  bool have_outside = false;
  const auto admissible = [&]() {
    if (out.status != DriverStatus::out_of_range) return true;
    if (!have_outside) {
      outside = out;
      have_outside = true;
    }
    return false;
  };

  // Elastic trial at fixed m: xi may leave [0,1] only at the pure phases.
  const double xi_lo = m0 <= 0.0 ? -inf : 0.0;
  const double xi_hi = m0 >= 1.0 ? inf : 1.0;
  T theta, free;
  auto trial_line = detail::line_at_fixed(c, previous.m, true);
  detail::Candidate cand = detail::solve_line_temperature(trial_line, strain, stress_Pa, xi_lo,
                                                          xi_hi, target, opt, theta, free);
  bool go_am = false, go_ma = false;
  if (cand.found) {
    const double xv = detail::value_of(free);
    if (xv >= xi_lo - 1e-12 && xv <= xi_hi + 1e-12) {
      out.state = {previous.m, free, theta};
      finish(cand, Branch::elastic);
      if (admissible()) return out;
      go_am = m0 < 1.0;
      go_ma = m0 > 0.0;
    } else {
      go_am = xv > xi_hi;
      go_ma = xv < xi_lo;
    }
  } else {
    go_am = m0 < 1.0;
    go_ma = m0 > 0.0;
  }

  const auto try_side = [&](bool am) -> bool {
    // Along the side, m moves away from m0 in the side's direction (2.21).
    const double m_lo = am ? m0 : 0.0, m_hi = am ? 1.0 : m0;
    auto side = detail::line_at_fixed(c, T(am ? 1.0 : 0.0), false);
    T th, mm;
    detail::Candidate cs = detail::solve_line_temperature(side, strain, stress_Pa, m_lo, m_hi,
                                                          target, opt, th, mm);
    if (!cs.found) return false;
    const double mv = detail::value_of(mm);
    if (mv >= m_lo - 1e-12 && mv <= m_hi + 1e-12) {
      out.state = {mm, T(am ? 1.0 : 0.0), th};
      finish(cs, am ? Branch::am : Branch::ma);
      return true;
    }
    const bool beyond = am ? mv > m_hi : mv < m_lo;
    if (!beyond) return false;
    // Past the vertex: the elastic line of the pure phase.
    const T m_end = T(am ? 1.0 : 0.0);
    auto pure = detail::line_at_fixed(c, m_end, true);
    const double f_lo = am ? 1.0 : -inf, f_hi = am ? inf : 0.0;
    T th2, xi2;
    detail::Candidate cp =
        detail::solve_line_temperature(pure, strain, stress_Pa, f_lo, f_hi, target, opt, th2, xi2);
    if (!cp.found) return false;
    const double xv2 = detail::value_of(xi2);
    if (xv2 < f_lo - 1e-12 || xv2 > f_hi + 1e-12) return false;
    out.state = {m_end, xi2, th2};
    finish(cp, Branch::elastic);
    return true;
  };

  if (go_am && try_side(true) && admissible()) return out;
  if (go_ma && try_side(false) && admissible()) return out;
  // The trial's nearest root pointed one way but that side has no solution: try the other.
  if (!go_am && m0 < 1.0 && try_side(true) && admissible()) return out;
  if (!go_ma && m0 > 0.0 && try_side(false) && admissible()) return out;
  if (have_outside) return outside;
  out.state = previous;
  out.status = DriverStatus::no_solution;
  return out;
}

/// (e, p, theta) -> (m, xi): inverse of the bilinear map (2.24-2.25) at one temperature, the
/// root with m in [0, 1] (a quadratic in m). Returns nothing when no such root exists. The state
/// is admissible only if also xi in [0, 1] or m is 0 (xi <= 1) or 1 (xi >= 0).
template <class T, class C>
std::optional<WireState<T>> state_from_strain_stress(const BilinearCoefficients<C>& c,
                                                     const T& strain, const T& stress_Pa,
                                                     const T& theta_C) {
  const CoefficientsAt<T> at = coefficients_at(c, theta_C);
  const T E = strain - at.e[0], P = stress_Pa - at.p[0];
  const T& e2 = at.e[1];
  const T& e3 = at.e[2];
  const T& e4 = at.e[3];
  const T& p2 = at.p[1];
  const T& p3 = at.p[2];
  const T& p4 = at.p[3];
  // (P - p3 m)(e2 + e4 m) = (p2 + p4 m)(E - e3 m)
  const T a = p4 * e3 - p3 * e4;
  const T b = P * e4 - p3 * e2 - p4 * E + p2 * e3;
  const T cc = P * e2 - p2 * E;
  std::array<T, 2> roots;
  const int n = detail::solve_quadratic(a, b, cc, 1.0, roots);
  const double tol = 1e-12;
  for (int i = 0; i < n; ++i) {
    const double mv = detail::value_of(roots[i]);
    if (mv >= -tol && mv <= 1.0 + tol) {
      const T m = roots[i];
      const T xi = detail::free_coordinate(detail::line_at_fixed(c, m, true), theta_C, strain,
                                           stress_Pa);
      return WireState<T>{m, xi, theta_C};
    }
  }
  return std::nullopt;
}

// ---------------------------------------------------------------------------------------------
// Rates and tangents

/// Partial derivatives of e and p with respect to m, xi, theta (2.27-2.28).
template <class T>
struct Partials {
  T e_m, e_xi, e_theta;  // -, -, 1/K
  T p_m, p_xi, p_theta;  // Pa, Pa, Pa/K
};

/// The partials at s with the coefficients already evaluated at s.theta_C.
template <class T>
Partials<T> partials(const CoefficientsAt<T>& at, const WireState<T>& s) {
  Partials<T> d;
  d.e_m = at.e[2] + at.e[3] * s.xi;
  d.e_xi = at.e[1] + at.e[3] * s.m;
  d.e_theta = at.de_dtheta[0] + at.de_dtheta[1] * s.xi + at.de_dtheta[2] * s.m +
              at.de_dtheta[3] * s.xi * s.m;
  d.p_m = at.p[2] + at.p[3] * s.xi;
  d.p_xi = at.p[1] + at.p[3] * s.m;
  d.p_theta = at.dp_dtheta[0] + at.dp_dtheta[1] * s.xi + at.dp_dtheta[2] * s.m +
              at.dp_dtheta[3] * s.xi * s.m;
  return d;
}

template <class T, class C>
Partials<T> partials(const BilinearCoefficients<C>& c, const WireState<T>& s) {
  return partials(coefficients_at(c, s.theta_C), s);
}

/// p_dot = pi_e e_dot + pi_theta theta_dot (2.35).
template <class T>
struct Tangent {
  T pi_e_Pa;           ///< stress per strain at fixed temperature, Pa
  T pi_theta_Pa_per_K; ///< stress per temperature at fixed strain, Pa/K
};

/// pi_e, pi_theta on a branch: elastic (m fixed) 2.31, transformation (xi fixed) 2.34.
template <class T>
Tangent<T> tangent(const CoefficientsAt<T>& at, const WireState<T>& s, Branch b) {
  const Partials<T> d = partials(at, s);
  if (b == Branch::elastic) {
    return {d.p_xi / d.e_xi, d.p_theta - d.e_theta / d.e_xi * d.p_xi};  // 2.31
  }
  return {d.p_m / d.e_m, d.p_theta - d.e_theta / d.e_m * d.p_m};  // 2.34
}

template <class T, class C>
Tangent<T> tangent(const BilinearCoefficients<C>& c, const WireState<T>& s, Branch b) {
  return tangent(coefficients_at(c, s.theta_C), s, b);
}

/// FEM momentary modulus C = dp/de: 5.31 (elastic) and 5.32 (AM/MA transformation), Pa.
template <class T, class C>
T fem_modulus(const BilinearCoefficients<C>& c, const WireState<T>& s, Branch b) {
  const CoefficientsAt<T> at = coefficients_at(c, s.theta_C);
  if (b == Branch::elastic) return (at.p[1] + at.p[3] * s.m) / (at.e[1] + at.e[3] * s.m);  // 5.31
  return (at.p[2] + at.p[3] * s.xi) / (at.e[2] + at.e[3] * s.xi);                           // 5.32
}

/// Force rate f_dot = F_e e_dot + F_theta theta_dot (2.37-2.38); f in N, A_ref in m^2.
template <class T>
struct ForceTangent {
  T F_e_N;          ///< N per unit strain
  T F_theta_N_per_K;
};

template <class T>
ForceTangent<T> force_tangent(const Tangent<T>& t, const T& strain, const T& force_N,
                              double a_ref_m2) {
  using std::sqrt;
  const T stretch = sqrt(T(1.0) + T(2.0) * strain);
  return {force_N / (T(1.0) + T(2.0) * strain) + t.pi_e_Pa * stretch * a_ref_m2,  // 2.38
          t.pi_theta_Pa_per_K * stretch * a_ref_m2};
}

/// Branch that a strain/temperature rate leads to from state s (2.21, 2.30): elastic unless on
/// the AM side moving out (xi = 1, xi_dot > 0, m < 1) or on the MA side moving in (xi = 0,
/// xi_dot < 0, m > 0).
template <class T, class C>
Branch branch_for_rates(const BilinearCoefficients<C>& c, const WireState<T>& s, const T& e_dot,
                        const T& theta_dot) {
  const Partials<T> d = partials(c, s);
  const T xi_dot = (e_dot - d.e_theta * theta_dot) / d.e_xi;  // 2.30
  const double tol = 1e-12;
  const double xv = detail::value_of(s.xi), mv = detail::value_of(s.m);
  if (xv >= 1.0 - tol && xi_dot > T(0.0) && mv < 1.0) return Branch::am;
  if (xv <= tol && xi_dot < T(0.0) && mv > 0.0) return Branch::ma;
  return Branch::elastic;
}

/// Rates of the state for given strain and stress rates (2.62 elastic, 2.63 transformation).
template <class T>
struct StateRates {
  T theta_dot_K_per_s;
  T coordinate_dot;  ///< xi_dot (elastic) or m_dot (transformation), 1/s
};

template <class T, class C>
StateRates<T> rates_for_strain_stress_rates(const BilinearCoefficients<C>& c,
                                            const WireState<T>& s, Branch b, const T& e_dot,
                                            const T& p_dot) {
  const Partials<T> d = partials(c, s);
  const T& e_q = b == Branch::elastic ? d.e_xi : d.e_m;  // q = xi (2.62) or m (2.63)
  const T& p_q = b == Branch::elastic ? d.p_xi : d.p_m;
  return {(p_q * e_dot - e_q * p_dot) / (p_q * d.e_theta - e_q * d.p_theta),
          (d.p_theta * e_dot - d.e_theta * p_dot) / (d.p_theta * e_q - d.e_theta * p_q)};
}

/// Desired temperature rate with the interpolation 2.65-2.66: inside the loop the elastic rate
/// (2.62) is blended towards the transformation rate (2.63) of the side the motion heads for,
/// a = xi when xi_dot < 0 and 1 - xi when xi_dot > 0. Where the side ahead cannot transform
/// (m = 0 heading for xi = 0, m = 1 heading for xi = 1) or the state is outside the loop, a = 1:
/// the pure elastic rate. On a transformation branch the rate is 2.63.
template <class T, class C>
T interpolated_temperature_rate(const BilinearCoefficients<C>& c, const WireState<T>& s,
                                Branch b, const T& e_dot, const T& p_dot) {
  if (b != Branch::elastic) return rates_for_strain_stress_rates(c, s, b, e_dot, p_dot).theta_dot_K_per_s;
  const StateRates<T> el = rates_for_strain_stress_rates(c, s, Branch::elastic, e_dot, p_dot);
  const double xv = detail::value_of(s.xi), mv = detail::value_of(s.m);
  const double xi_dot = detail::value_of(el.coordinate_dot);
  if (xv < 0.0 || xv > 1.0 || xi_dot == 0.0) return el.theta_dot_K_per_s;
  const bool heads_ma = xi_dot < 0.0;
  if ((heads_ma && mv <= 0.0) || (!heads_ma && mv >= 1.0)) return el.theta_dot_K_per_s;
  const T a = heads_ma ? s.xi : T(1.0) - s.xi;  // 2.66
  const T tr = rates_for_strain_stress_rates(c, s, heads_ma ? Branch::ma : Branch::am, e_dot, p_dot)
                   .theta_dot_K_per_s;
  return a * el.theta_dot_K_per_s + (T(1.0) - a) * tr;  // 2.65
}

}  // namespace smactl::models
