#include <smactl/models/beam_thermal.hpp>
#include <smactl/models/plant.hpp>
#include <smactl/models/virtual_rig.hpp>
#include <smactl/optimizer/ipopt_schedule.hpp>
#include <smactl/optimizer/kkt_ldl.hpp>
#include <smactl/runtime/closed_loop.hpp>
#include <smactl/trajectories/csv.hpp>
#include <smactl/trajectories/trajectory.hpp>

#include <Eigen/Dense>
#include <Eigen/SparseCholesky>
#include <IpIpoptApplication.hpp>
#include <IpJournalist.hpp>
#include <IpTNLP.hpp>
#include <dlfcn.h>

#include <algorithm>
#include <cassert>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <future>
#include <iostream>
#include <limits>
#include <memory>
#include <mutex>
#include <sstream>
#include <stdexcept>

namespace smactl::optimizer {

namespace md = smactl::models;
namespace tr = smactl::trajectories;
namespace rt = smactl::runtime;
using Ipopt::Index;
using Ipopt::Number;

namespace {

constexpr double kInf = 1e19;  // Ipopt's infinity
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();  // "no guess"

bool is_beam(const md::Rig& r) { return r.type == md::RigType::beam || r.type == md::RigType::frame; }

/// Which coordinate of a wire is frozen at a sample: m on an elastic line, xi on a
/// transformation side (2.20-2.21), or nothing for a slack wire.
struct BranchSpec {
  /// one_step: the return map of one sample from the previous sample's martensite fraction
  /// `fixed` (docs/design/branch-fixing.md, the one-step model), the ends of the loop smoothed over `smoothing`;
  /// slack: a free wire at zero stress, elastic at its m `fixed` once stretched again
  enum Kind { elastic, transformation, slack, one_step } kind = elastic;
  double fixed = 0;
  double smoothing = 0;
  bool operator==(const BranchSpec& o) const {
    return kind == o.kind && (kind == slack || std::abs(fixed - o.fixed) < 1e-6);
  }
};

/// Force of a wire on a fixed branch at strain e and temperature theta, with its partial
/// derivatives (the tangents 2.31/2.34 and the force tangent 2.38).
struct BranchForce {
  double f_N = 0, df_de_N = 0, df_dtheta_N_per_K = 0;
};

/// A value with its derivatives by strain and temperature (forward mode, two directions).
struct Dual2 {
  double v = 0, de = 0, dth = 0;
};
Dual2 operator+(Dual2 a, Dual2 b) { return {a.v + b.v, a.de + b.de, a.dth + b.dth}; }
Dual2 operator-(Dual2 a, Dual2 b) { return {a.v - b.v, a.de - b.de, a.dth - b.dth}; }
Dual2 operator*(Dual2 a, Dual2 b) { return {a.v * b.v, a.de * b.v + a.v * b.de, a.dth * b.v + a.v * b.dth}; }
Dual2 operator/(Dual2 a, Dual2 b) {
  const double q = a.v / b.v;
  return {q, (a.de - q * b.de) / b.v, (a.dth - q * b.dth) / b.v};
}
Dual2 constant(double c) { return {c, 0, 0}; }
/// The lower end of the loop coordinate (or of m) at 0: x itself for x >= 0, constant -delta/2
/// below -delta, C2 between (slope 3s^2 - 2s^3, s = 1 + x/delta). Exact inside the loop, so that
/// the accepted schedule's states there are reproduced (a state on a transformation line sits
/// delta/2 beyond it); C2 so that finite differences of the exact gradient (the Hessian) stay
/// accurate across the ends.
Dual2 soft_floor(Dual2 x, double delta) {
  if (x.v >= 0) return x;
  if (x.v <= -delta) return constant(-delta / 2);
  const double t = 1 + x.v / delta;
  const double g = t * t * (3 - 2 * t);
  return {-delta * (0.5 - t * t * t + 0.5 * t * t * t * t), g * x.de, g * x.dth};
}
Dual2 soft_ceiling(Dual2 x, double delta) { return constant(1) - soft_floor(constant(1) - x, delta); }

/// 2.24 solved for the loop coordinate at a fixed martensite fraction m, and for m at a fixed xi
/// (T = double, or Dual2 for the one-step model's derivatives).
template <class T>
T xi_at_fixed_m(const md::CoefficientsAt<T>& c, const T& e, const T& m) {
  return (e - c.e[0] - c.e[2] * m) / (c.e[1] + c.e[3] * m);
}
template <class T>
T m_at_fixed_xi(const md::CoefficientsAt<T>& c, const T& e, const T& xi) {
  return (e - c.e[0] - c.e[1] * xi) / (c.e[2] + c.e[3] * xi);
}

/// `at`: the material's coefficients at theta_C (2.26).
/// `free_wire`: a free wire goes slack instead of pushing; an embedded one carries compression.
BranchForce force_on_branch(const md::CoefficientsAt<double>& at, const md::WireGeometry& g, const BranchSpec& b,
                            double e, double theta_C, bool free_wire) {
  BranchForce out;
  double p = 0;  // stress, Pa
  md::Tangent<double> t{};
  if (b.kind == BranchSpec::one_step) {
    // the return map of one sample from the previous sample's martensite fraction m_p: elastic
    // (m = m_p, 2.31) while xi stays in the loop, on the AM line (xi = 1) or the MA line (xi = 0,
    // 2.34) beyond it, elastic again past m = 0 or 1. One formula, smooth but for the ends:
    // xi at m_p, clamped to the loop; m on that xi; xi again at that m. The tangents are the
    // stress's derivatives by strain and temperature through the whole map (forward mode).
    const double delta = b.smoothing, m_p = b.fixed;
    const Dual2 E{e, 1, 0};
    md::CoefficientsAt<Dual2> c;  // 2.26 with d/dtheta
    for (int i = 0; i < 4; ++i) {
      c.e[i] = {at.e[i], 0, at.de_dtheta[i]};
      c.p[i] = {at.p[i], 0, at.dp_dtheta[i]};
    }
    Dual2 xi = xi_at_fixed_m(c, E, constant(m_p));
    if (m_p > 0) xi = soft_floor(xi, delta);    // MA can transform
    if (m_p < 1) xi = soft_ceiling(xi, delta);  // AM can transform
    const Dual2 m = soft_ceiling(soft_floor(m_at_fixed_xi(c, E, xi), delta), delta);
    const Dual2 pd = md::strain_stress(c, m, xi_at_fixed_m(c, E, m)).stress_Pa;  // 2.25
    p = pd.v;
    t = {pd.de, pd.dth};
  } else {
    md::WireState<double> s;
    s.theta_C = theta_C;
    md::Branch br = md::Branch::elastic;
    if (b.kind == BranchSpec::elastic || b.kind == BranchSpec::slack) {
      // a slack free wire is elastic at its m once stretched, slack below (the cut-off below);
      // with no force at all, a joint whose wires were slack fell to its gravity equilibrium in
      // the NLP (the finger's joint 2: 2.35 rad against 0.785, Restoration_Failure)
      s.m = b.fixed;
      s.xi = xi_at_fixed_m(at, e, s.m);
    } else {
      s.xi = b.fixed;
      s.m = m_at_fixed_xi(at, e, s.xi);
      br = md::Branch::am;  // either side: 2.34
    }
    p = md::strain_stress(at, s.m, s.xi).stress_Pa;
    t = md::tangent(at, s, br);
  }
  if (free_wire && p <= 0) return out;  // slack: a wire cannot push
  out.f_N = md::force_from_strain_stress(e, p, g);
  const md::ForceTangent<double> ft = md::force_tangent(t, e, out.f_N, g.a_ref_m2);
  out.df_de_N = ft.F_e_N;
  out.df_dtheta_N_per_K = ft.F_theta_N_per_K;
  return out;
}

/// Newton on R(x) = 0 from x to machine precision, steps clamped to +-cap, while `usable(dR/dx)`
/// holds. The objective must be smooth to rounding, or Ipopt's line search stalls on the noise of a
/// loosely converged equilibrium. At the rounding floor the residual stops
/// falling: the loop ends there (without this exit two thirds of the solves ran all 60 iterations,
/// dithering by ulps). `floor` (SI) keeps the relative steps meaningful near x = 0.
/// `backtrack`: a step that raises |R| is halved until it does not (the one-step model's kinks
/// can send a full step past the slack end of a wire).
template <class Residual, class Usable>
double newton_to_rounding(const Residual& R, double x, double cap, double floor, const Usable& usable,
                          bool backtrack = false) {
  double d = 0;
  double r = R(x, &d, nullptr);
  for (int it = 0; it < 60 && r != 0; ++it) {
    if (!usable(d)) break;
    double step = std::clamp(-r / d, -cap, cap);
    double d_new = 0;
    double r_new = R(x + step, &d_new, nullptr);
    for (int half = 0; backtrack && half < 40 && !(std::abs(r_new) < std::abs(r)); ++half) {
      step *= 0.5;
      r_new = R(x + step, &d_new, nullptr);
    }
    if (backtrack && !(std::abs(r_new) < std::abs(r))) break;  // no step lowers |R|: stay
    if (std::abs(r_new) >= std::abs(r) && std::abs(step) < 1e-12 * std::max(std::abs(x), floor)) break;
    x += step;
    r = r_new;
    d = d_new;
    if (std::abs(step) < 1e-15 * std::max(std::abs(x), floor)) break;
  }
  return x;
}

/// The quasi-static output of one channel at sample k as a function of its wires' temperatures,
/// on the frozen branches.
class OutputModel {
 public:
  virtual ~OutputModel() = default;
  /// x (SI) and dx/dtheta_w for theta (one per wire of the channel). Newton starts at `guess`
  /// (SI), or at the accepted schedule's simulated output where it is NaN.
  virtual double equilibrium(int k, const double* theta, double* dx_dtheta, double guess) const = 0;
};

/// Wire rigs: the equilibrium of the wires' forces with the static load and the reference's
/// motion load (implicit function theorem on R(x, theta) = sum -G f + L(x) + path_load = 0).
class WireOutput final : public OutputModel {
 public:
  const md::Plant* plant = nullptr;
  int dof = 0;
  std::vector<md::FreeWireInfo> wires;
  std::vector<std::vector<BranchSpec>> branch;  ///< [wire][k]
  std::vector<double> t, x_other, x_guess;      ///< x_other: the other dof (finger)
  /// models::motion_load along the reference at each sample (this dof; empty: none): the damping
  /// and inertia of following it, a constant of the NLP (docs/ipopt.md, output model)
  std::vector<double> path_load;

  std::array<double, 2> full_x(int k, double x) const {
    std::array<double, 2> X{0, 0};
    X[dof] = x;
    if (dof == 0 && !x_other.empty()) X[1] = x_other[k];
    if (dof == 1) X[0] = x_other[k];
    return X;
  }

  double equilibrium(int k, const double* theta, double* dx_dtheta, double guess) const override {
    std::array<md::CoefficientsAt<double>, 2> at;  // theta is fixed through the Newton iteration
    for (std::size_t w = 0; w < wires.size(); ++w) at[w] = md::coefficients_at(wires[w].material->coeffs, theta[w]);
    const auto R = [&](double x, double* dR_dx, double* dR_dth) {
      double r = 0, d = 0;
      const std::array<double, 2> X = full_x(k, x);
      for (std::size_t w = 0; w < wires.size(); ++w) {
        const md::FreeWireInfo& wi = wires[w];
        const double G = wi.gain_m[dof];
        const double l = wi.length0_m + wi.gain_m[0] * X[0] + wi.gain_m[1] * X[1];
        const double e = md::strain_from_length(l, wi.geometry);
        const double de_dx = l / (wi.geometry.l_ref_m * wi.geometry.l_ref_m) * G;
        const BranchForce bf = force_on_branch(at[w], wi.geometry, branch[w][k], e, theta[w], true);
        r -= G * bf.f_N;
        d -= G * bf.df_de_N * de_dx;
        if (dR_dth) dR_dth[w] = -G * bf.df_dtheta_N_per_K;
      }
      const double h = 1e-7 * std::max(1e-3, std::abs(x));
      const double L0 = md::static_load(*plant, t[k], X)[dof];
      const double L1 = md::static_load(*plant, t[k], full_x(k, x + h))[dof];
      r += L0 + (path_load.empty() ? 0.0 : path_load[k]);
      d += (L1 - L0) / h;
      if (dR_dx) *dR_dx = d;
      return r;
    };
    const double cap = 0.02 * wires[0].geometry.l_ref_m / std::max(1e-3, std::abs(wires[0].gain_m[dof]));
    // a transformation plateau may soften (d >= 0): Newton still finds the nearby root, which is
    // what the frozen-branch model needs to stay smooth; only d = 0 (slack) stops it
    const bool one_step = std::any_of(branch.begin(), branch.end(),
                                      [&](const std::vector<BranchSpec>& b) { return b[k].kind == BranchSpec::one_step; });
    const double x = newton_to_rounding(R, std::isnan(guess) ? x_guess[k] : guess, cap, 1e-3,
                                        [](double d) { return d != 0 && std::isfinite(d); }, one_step);
    double d = 0;
    std::array<double, 2> dR_dth{0, 0};
    R(x, &d, dR_dth.data());
    for (std::size_t w = 0; w < wires.size(); ++w) dx_dtheta[w] = d != 0 ? -dR_dth[w] / d : 0.0;
    return x;
  }
};

/// Beam: the moment balance 5.33, D J Psi = 2 d (f_top - f_bottom), with the embedded wires'
/// strains from the curvature (§5.3) and their forces on frozen branches.
class BeamOutput final : public OutputModel {
 public:
  const md::Material* material = nullptr;
  md::WireGeometry geometry;  ///< l_ref 1 (strains only), the strip's area
  double prestrain = 0, offset_m = 0, bending_stiffness_N_m2 = 0;
  std::vector<std::vector<BranchSpec>> branch;  ///< [top, bottom][k]
  std::vector<double> x_guess;

  double equilibrium(int k, const double* theta, double* dpsi_dtheta, double guess) const override {
    const double s0 = std::sqrt(1.0 + 2.0 * prestrain);
    std::array<md::CoefficientsAt<double>, 2> at;
    for (int w = 0; w < 2; ++w) at[w] = md::coefficients_at(material->coeffs, theta[w]);
    const auto R = [&](double psi, double* dR_dpsi, double* dR_dth) {
      double r = bending_stiffness_N_m2 * psi, d = bending_stiffness_N_m2;
      for (int w = 0; w < 2; ++w) {
        const double off = w == 0 ? -offset_m : offset_m;  // top above the neutral axis
        const double e = md::embedded_wire_strain(prestrain, off, psi);
        const double de = s0 * s0 * (1.0 + off * psi) * off;  // d e / d psi (2.19)
        const BranchForce bf = force_on_branch(at[w], geometry, branch[w][k], e, theta[w], false);
        const double sg = w == 0 ? -2.0 * offset_m : 2.0 * offset_m;
        r += sg * bf.f_N;
        d += sg * bf.df_de_N * de;
        if (dR_dth) dR_dth[w] = sg * bf.df_dtheta_N_per_K;
      }
      if (dR_dpsi) *dR_dpsi = d;
      return r;
    };
    // steps of at most 5 1/m; a branch that is not restoring (d <= 0) is left to the outer
    // re-simulation
    const double psi = newton_to_rounding(R, std::isnan(guess) ? x_guess[k] : guess, 5.0, 1e-2,
                                          [](double d) { return d > 0; });
    double d = 0;
    std::array<double, 2> dR_dth{0, 0};
    R(psi, &d, dR_dth.data());
    for (int w = 0; w < 2; ++w) dpsi_dtheta[w] = d != 0 ? -dR_dth[w] / d : 0.0;
    return psi;
  }
};

/// A channel's wire temperatures as a linear system at the sample period:
/// z_{k+1} = alpha .* z_k + B u_k, theta_{w,k} = offset_{w,k} + sum_i C[i][w] z_{i,k}.
struct ThermalModel {
  std::vector<double> alpha;                ///< [state]
  std::vector<std::array<double, 2>> B, C;  ///< [state][wire]
  std::vector<double> z0;                   ///< [state]
  int states() const { return static_cast<int>(alpha.size()); }
  /// theta without offset under u ([wire][k], A^2), N samples.
  std::vector<std::vector<double>> simulate(const std::vector<std::vector<double>>& u, int N) const {
    const int W = static_cast<int>(u.size());
    std::vector<std::vector<double>> th(W, std::vector<double>(N, 0.0));
    std::vector<double> z = z0;
    for (int k = 0; k < N; ++k) {
      for (int w = 0; w < W; ++w) {
        for (int i = 0; i < states(); ++i) th[w][k] += C[i][w] * z[i];
      }
      for (int i = 0; i < states(); ++i) {
        double in = 0;
        for (int w = 0; w < W; ++w) in += B[i][w] * u[w][k];
        z[i] = alpha[i] * z[i] + in;
      }
    }
    return th;
  }
};

/// One channel of a rig: a degree of freedom (or a beam) driven by one wire or a pair.
struct ChannelProblem {
  const OutputModel* output = nullptr;
  int W = 1;  ///< wires of the channel (1 or 2)
  int N = 0;
  double dt = 0.05;
  std::vector<double> x_d;                      ///< SI
  double out_scale = 1;                         ///< SI -> file unit
  std::vector<std::vector<bool>> allowed;       ///< [wire][k]: may be heated over [t_k, t_k+1)
  ThermalModel thermal;
  std::vector<std::vector<double>> offset;      ///< [wire][k], deg C
  double u_max = 1, theta_max = 100, rate_max = 50;
  double sustained_u_max = kInf, sustained_a = 0;  ///< s_{k+1} = a s_k + (1 - a) sum_w u_w,k
  double smooth = 1e-4;
  bool exact_hessian = true;  ///< false: Gauss-Newton
  /// central differences of the exact dx/dtheta for d2x/dtheta2; the one-step model's ends curve
  /// over ~0.06 K (smoothing 3e-3 of the loop), so it takes a finer step than the frozen branches
  double hessian_step_K = 1e-3;
  double proximal = 0;                      ///< rho of rho sum (u - u_ref)^2: a trust region
  std::vector<std::vector<double>> u_ref;   ///< [wire][k], the linearisation point
  bool sustained() const { return sustained_u_max < kInf; }
};

/// Primal-dual point of a solve, kept to warm-start the next outer iteration.
struct WarmStart {
  std::vector<double> x, z_L, z_U, lambda;
};

/// The channel's NLP. Variables: u[w][0..N-2] (A^2), z[i][0..N-1], theta[w][0..N-1] (C; not for
/// free wires, whose states are their temperatures less the offsets), and with a sustained-current
/// limit s[0..N-1] (A^2). Constraints: the thermal recursion, the temperature outputs (not for free
/// wires), the heating rate, the sustained-current filter. All linear: the nonlinearity is in the
/// objective only, through x_k(theta_k).
class ChannelNlp : public Ipopt::TNLP {
 public:
  ChannelNlp(const ChannelProblem& p, const std::vector<std::vector<double>>& u0, const WarmStart* warm)
      : p_(p), u0_(u0), warm_(warm) {
    M_ = p.thermal.states();
    states_are_temperatures_ = M_ == p.W;
    for (int i = 0; i < M_ && states_are_temperatures_; ++i) {
      for (int w = 0; w < p.W; ++w) states_are_temperatures_ &= p.thermal.C[i][w] == (i == w ? 1.0 : 0.0);
    }
    x_.assign(p.N, 0.0);
    dx_.assign(p.W, std::vector<double>(p.N, 0.0));
  }
  std::vector<std::vector<double>> u_solution;
  /// the NLP's own output (SI) at its solution: the frozen-branch quasi-static model
  std::vector<double> model_output;
  WarmStart solution;
  IpoptNlpSolution returned;  ///< the point Ipopt returned, for IpoptResult::last_solve
  std::string status = "not solved";
  int iterations = 0;

  int u_index(int w, int k) const { return w * (p_.N - 1) + k; }
  int z_index(int i, int k) const { return p_.W * (p_.N - 1) + i * p_.N + k; }
  // free wires (one state per wire, C = 1): the states are the temperatures less their offsets,
  // so there are no separate theta variables or output rows (a third smaller KKT system)
  int theta_vars() const { return states_are_temperatures_ ? 0 : p_.W; }
  int th_index(int w, int k) const {
    return states_are_temperatures_ ? z_index(w, k) : p_.W * (p_.N - 1) + M_ * p_.N + w * p_.N + k;
  }
  /// theta_{w,k} (deg C) at the point x
  double theta(const Number* x, int w, int k) const {
    return x[th_index(w, k)] + (states_are_temperatures_ ? p_.offset[w][k] : 0.0);
  }
  int s_index(int k) const { return p_.W * (p_.N - 1) + (M_ + theta_vars()) * p_.N + k; }
  int n_vars() const { return p_.W * (p_.N - 1) + (M_ + theta_vars()) * p_.N + (p_.sustained() ? p_.N : 0); }
  // constraint rows
  int rec_row(int i, int k) const { return i * (p_.N - 1) + k; }
  int out_row(int w, int k) const { return M_ * (p_.N - 1) + w * p_.N + k; }
  int rate_row(int w, int k) const { return M_ * (p_.N - 1) + theta_vars() * p_.N + w * (p_.N - 1) + k; }
  int sus_row(int k) const { return M_ * (p_.N - 1) + theta_vars() * p_.N + p_.W * (p_.N - 1) + k; }
  int n_rows() const {
    return M_ * (p_.N - 1) + theta_vars() * p_.N + p_.W * (p_.N - 1) + (p_.sustained() ? p_.N - 1 : 0);
  }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac, Index& nnz_h, IndexStyleEnum& style) override {
    const int N = p_.N, W = p_.W;
    n = n_vars();
    m = n_rows();
    nnz_jac = M_ * (N - 1) * (2 + W) + theta_vars() * N * (1 + M_) + W * (N - 1) * 2 +
              (p_.sustained() ? (N - 1) * (2 + W) : 0);
    // Hessian: theta blocks (lower triangle of W x W per k >= 1) + u smoothness (diag + sub)
    nnz_h = (N - 1) * (W * (W + 1) / 2) + W * ((N - 1) + (N - 2));
    style = TNLP::C_STYLE;
    return true;
  }

  bool get_bounds_info(Index, Number* xl, Number* xu, Index, Number* gl, Number* gu) override {
    const int N = p_.N;
    for (int w = 0; w < p_.W; ++w) {
      for (int k = 0; k < N - 1; ++k) {
        xl[u_index(w, k)] = 0.0;
        xu[u_index(w, k)] = p_.allowed[w][k] ? p_.u_max : 0.0;
      }
    }
    for (int i = 0; i < M_; ++i) {
      for (int k = 0; k < N; ++k) {
        xl[z_index(i, k)] = k == 0 ? p_.thermal.z0[i] : -kInf;
        xu[z_index(i, k)] = k == 0 ? p_.thermal.z0[i] : kInf;
      }
      for (int k = 0; k < N - 1; ++k) gl[rec_row(i, k)] = gu[rec_row(i, k)] = 0.0;
    }
    for (int w = 0; w < p_.W; ++w) {
      // theta_0 is where the rig is; theta = z + offset where the states are the temperatures
      const std::vector<double>& off = p_.offset[w];
      const auto shift = [&](int k) { return states_are_temperatures_ ? off[k] : 0.0; };
      for (int k = 1; k < N; ++k) xu[th_index(w, k)] = p_.theta_max - shift(k);
      if (!states_are_temperatures_) {
        for (int k = 0; k < N; ++k) {
          xl[th_index(w, k)] = -kInf;
          if (k == 0) xu[th_index(w, k)] = kInf;
          gl[out_row(w, k)] = gu[out_row(w, k)] = off[k];
        }
      }
      for (int k = 0; k < N - 1; ++k) {
        gl[rate_row(w, k)] = -kInf;
        gu[rate_row(w, k)] = p_.rate_max * p_.dt - (shift(k + 1) - shift(k));
      }
    }
    if (p_.sustained()) {
      for (int k = 0; k < N; ++k) {
        xl[s_index(k)] = k == 0 ? 0.0 : -kInf;
        xu[s_index(k)] = k == 0 ? 0.0 : p_.sustained_u_max;
      }
      for (int k = 0; k < N - 1; ++k) gl[sus_row(k)] = gu[sus_row(k)] = 0.0;
    }
    return true;
  }

  bool get_starting_point(Index n, bool init_x, Number* x, bool init_z, Number* z_L, Number* z_U,
                          Index m, bool init_lambda, Number* lambda) override {
    if (warm_ && static_cast<Index>(warm_->x.size()) == n) {
      if (init_z) {
        std::copy(warm_->z_L.begin(), warm_->z_L.end(), z_L);
        std::copy(warm_->z_U.begin(), warm_->z_U.end(), z_U);
      }
      if (init_lambda && static_cast<Index>(warm_->lambda.size()) == m) {
        std::copy(warm_->lambda.begin(), warm_->lambda.end(), lambda);
      }
    } else if (init_z || init_lambda) {
      return false;
    }
    if (!init_x) return true;
    // primal: the accepted schedule and its exact thermal response (not the previous solve's x)
    const int N = p_.N;
    std::vector<std::vector<double>> u(p_.W, std::vector<double>(N, 0.0));
    for (int w = 0; w < p_.W; ++w) {
      for (int k = 0; k < N - 1; ++k) {
        u[w][k] = std::clamp(u0_[w][k], 0.0, p_.allowed[w][k] ? p_.u_max : 0.0);
        x[u_index(w, k)] = u[w][k];
      }
    }
    std::vector<double> z = p_.thermal.z0;
    double s = 0;
    for (int k = 0; k < N; ++k) {
      for (int w = 0; w < p_.W && !states_are_temperatures_; ++w) {
        double th = p_.offset[w][k];
        for (int i = 0; i < M_; ++i) th += p_.thermal.C[i][w] * z[i];
        x[th_index(w, k)] = th;
      }
      for (int i = 0; i < M_; ++i) {
        x[z_index(i, k)] = z[i];
        double in = 0;
        for (int w = 0; w < p_.W; ++w) in += p_.thermal.B[i][w] * u[w][k];
        z[i] = p_.thermal.alpha[i] * z[i] + in;
      }
      if (p_.sustained()) {
        x[s_index(k)] = s;
        double uk = 0;
        for (int w = 0; w < p_.W; ++w) uk += u[w][k];
        s = p_.sustained_a * s + (1 - p_.sustained_a) * uk;
      }
    }
    return true;
  }

  void evaluate(const Number* x) {
    stale_ = false;
    std::array<double, 2> th{0, 0}, d{0, 0};
    for (int k = 0; k < p_.N; ++k) {
      for (int w = 0; w < p_.W; ++w) th[w] = theta(x, w, k);
      x_[k] = p_.output->equilibrium(k, th.data(), d.data(), kNaN);
      for (int w = 0; w < p_.W; ++w) dx_[w][k] = d[w];
    }
  }

  bool eval_f(Index, const Number* x, bool new_x, Number& f) override {
    if (new_x || stale_) evaluate(x);
    f = 0;
    const double s2 = p_.out_scale * p_.out_scale;
    for (int k = 1; k < p_.N; ++k) f += s2 * (x_[k] - p_.x_d[k]) * (x_[k] - p_.x_d[k]);
    for (int w = 0; w < p_.W; ++w) {
      for (int k = 1; k < p_.N - 1; ++k) {
        const double du = x[u_index(w, k)] - x[u_index(w, k - 1)];
        f += p_.smooth * du * du;
      }
      for (int k = 0; k < p_.N - 1; ++k) {
        const double d = x[u_index(w, k)] - p_.u_ref[w][k];
        f += p_.proximal * d * d;
      }
    }
    return true;
  }

  bool eval_grad_f(Index n, const Number* x, bool new_x, Number* g) override {
    if (new_x || stale_) evaluate(x);
    std::fill(g, g + n, 0.0);
    const double s2 = p_.out_scale * p_.out_scale;
    for (int k = 1; k < p_.N; ++k) {
      for (int w = 0; w < p_.W; ++w) g[th_index(w, k)] = 2 * s2 * (x_[k] - p_.x_d[k]) * dx_[w][k];
    }
    for (int w = 0; w < p_.W; ++w) {
      for (int k = 1; k < p_.N - 1; ++k) {
        const double du = x[u_index(w, k)] - x[u_index(w, k - 1)];
        g[u_index(w, k)] += 2 * p_.smooth * du;
        g[u_index(w, k - 1)] -= 2 * p_.smooth * du;
      }
      for (int k = 0; k < p_.N - 1; ++k) g[u_index(w, k)] += 2 * p_.proximal * (x[u_index(w, k)] - p_.u_ref[w][k]);
    }
    return true;
  }

  // Ipopt passes new_x = true to whichever callback sees a point first, often eval_g: the
  // equilibria cached by evaluate() are then stale for eval_f at the same point.
  bool eval_g(Index, const Number* x, bool new_x, Index, Number* g) override {
    if (new_x) stale_ = true;
    const int N = p_.N;
    const ThermalModel& T = p_.thermal;
    for (int i = 0; i < M_; ++i) {
      for (int k = 0; k < N - 1; ++k) {
        double v = x[z_index(i, k + 1)] - T.alpha[i] * x[z_index(i, k)];
        for (int w = 0; w < p_.W; ++w) v -= T.B[i][w] * x[u_index(w, k)];
        g[rec_row(i, k)] = v;
      }
    }
    for (int w = 0; w < p_.W; ++w) {
      for (int k = 0; k < N && !states_are_temperatures_; ++k) {
        double v = x[th_index(w, k)];
        for (int i = 0; i < M_; ++i) v -= T.C[i][w] * x[z_index(i, k)];
        g[out_row(w, k)] = v;
      }
      for (int k = 0; k < N - 1; ++k) g[rate_row(w, k)] = x[th_index(w, k + 1)] - x[th_index(w, k)];
    }
    if (p_.sustained()) {
      for (int k = 0; k < N - 1; ++k) {
        double v = x[s_index(k + 1)] - p_.sustained_a * x[s_index(k)];
        for (int w = 0; w < p_.W; ++w) v -= (1 - p_.sustained_a) * x[u_index(w, k)];
        g[sus_row(k)] = v;
      }
    }
    return true;
  }

  bool eval_jac_g(Index, const Number*, bool new_x, Index, Index, Index* iRow, Index* jCol,
                  Number* values) override {
    if (new_x) stale_ = true;
    const int N = p_.N;
    const ThermalModel& T = p_.thermal;
    int z = 0;
    const auto put = [&](int r, int c, double v) {
      if (values) {
        values[z] = v;
      } else {
        iRow[z] = r;
        jCol[z] = c;
      }
      ++z;
    };
    for (int i = 0; i < M_; ++i) {
      for (int k = 0; k < N - 1; ++k) {
        put(rec_row(i, k), z_index(i, k + 1), 1.0);
        put(rec_row(i, k), z_index(i, k), -T.alpha[i]);
        for (int w = 0; w < p_.W; ++w) put(rec_row(i, k), u_index(w, k), -T.B[i][w]);
      }
    }
    for (int w = 0; w < p_.W; ++w) {
      for (int k = 0; k < N && !states_are_temperatures_; ++k) {
        put(out_row(w, k), th_index(w, k), 1.0);
        for (int i = 0; i < M_; ++i) put(out_row(w, k), z_index(i, k), -T.C[i][w]);
      }
      for (int k = 0; k < N - 1; ++k) {
        put(rate_row(w, k), th_index(w, k + 1), 1.0);
        put(rate_row(w, k), th_index(w, k), -1.0);
      }
    }
    if (p_.sustained()) {
      for (int k = 0; k < N - 1; ++k) {
        put(sus_row(k), s_index(k + 1), 1.0);
        put(sus_row(k), s_index(k), -p_.sustained_a);
        for (int w = 0; w < p_.W; ++w) put(sus_row(k), u_index(w, k), -(1 - p_.sustained_a));
      }
    }
    return true;
  }

  /// Gauss-Newton Hessian of the objective (the constraints are linear): 2 s^2 grad x grad x^T
  /// per sample, plus the exact Hessians of the quadratic terms.
  bool eval_h(Index, const Number* x, bool new_x, Number obj_factor, Index, const Number*, bool,
              Index, Index* iRow, Index* jCol, Number* values) override {
    if (values && (new_x || stale_)) evaluate(x);
    const int N = p_.N;
    const double s2 = p_.out_scale * p_.out_scale;
    int z = 0;
    for (int k = 1; k < N; ++k) {
      // the second-order term e_k d2x/dtheta2, by central differences of the exact dx/dtheta
      std::array<std::array<double, 2>, 2> d2{};
      if (values && p_.exact_hessian) {
        std::array<double, 2> th{0, 0}, dp{0, 0}, dm{0, 0};
        for (int w = 0; w < p_.W; ++w) th[w] = theta(x, w, k);
        for (int b = 0; b < p_.W; ++b) {
          const double h = p_.hessian_step_K;
          // Newton from the first-order prediction around the converged x_k: the same root, sooner
          th[b] += h;
          p_.output->equilibrium(k, th.data(), dp.data(), x_[k] + dx_[b][k] * h);
          th[b] -= 2 * h;
          p_.output->equilibrium(k, th.data(), dm.data(), x_[k] - dx_[b][k] * h);
          th[b] += h;
          for (int a = 0; a < p_.W; ++a) d2[a][b] = (dp[a] - dm[a]) / (2 * h);
        }
      }
      const double e = x_[k] - p_.x_d[k];
      for (int a = 0; a < p_.W; ++a) {
        for (int b = 0; b <= a; ++b) {
          if (values) {
            values[z] = obj_factor * 2 * s2 * (dx_[a][k] * dx_[b][k] + e * 0.5 * (d2[a][b] + d2[b][a]));
          } else {
            iRow[z] = th_index(a, k);
            jCol[z] = th_index(b, k);
          }
          ++z;
        }
      }
    }
    for (int w = 0; w < p_.W; ++w) {
      for (int k = 0; k < N - 1; ++k) {  // diagonal
        if (values) {
          const double deg = (k > 0 ? 1 : 0) + (k < N - 2 ? 1 : 0);
          values[z] = obj_factor * (2 * p_.smooth * deg + 2 * p_.proximal);
        } else {
          iRow[z] = jCol[z] = u_index(w, k);
        }
        ++z;
      }
      for (int k = 1; k < N - 1; ++k) {  // sub-diagonal
        if (values) {
          values[z] = -obj_factor * 2 * p_.smooth;
        } else {
          iRow[z] = u_index(w, k);
          jCol[z] = u_index(w, k - 1);
        }
        ++z;
      }
    }
    return true;
  }

  bool intermediate_callback(Ipopt::AlgorithmMode, Index iter, Number, Number, Number, Number,
                             Number, Number, Number, Number, Index, const Ipopt::IpoptData*,
                             Ipopt::IpoptCalculatedQuantities*) override {
    iterations = iter;
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn st, Index n, const Number* x, const Number* z_L,
                         const Number* z_U, Index m, const Number* g, const Number* lambda, Number,
                         const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    static const char* names[] = {"Success", "Maximum_Iterations_Exceeded", "Maximum_CpuTime_Exceeded",
                                  "Stop_At_Tiny_Step", "Stop_At_Acceptable_Point", "Local_Infeasibility",
                                  "User_Requested_Stop", "Feasible_Point_Found", "Diverging_Iterates",
                                  "Restoration_Failure", "Error_In_Step_Computation",
                                  "Invalid_Number_Detected", "Too_Few_Degrees_Of_Freedom",
                                  "Invalid_Option", "Out_Of_Memory", "Internal_Error"};
    status = st >= 0 && st <= Ipopt::INTERNAL_ERROR ? names[st] : "Unassigned";
    evaluate(x);
    model_output = x_;
    u_solution.assign(p_.W, std::vector<double>(p_.N, 0.0));
    for (int w = 0; w < p_.W; ++w) {
      for (int k = 0; k < p_.N - 1; ++k) u_solution[w][k] = std::max(0.0, x[u_index(w, k)]);
      // the last sample's current acts after the horizon; with a sustained limit it is zero so
      // that the filter stays within its bound there too
      u_solution[w][p_.N - 1] = p_.sustained() ? 0.0 : u_solution[w][p_.N - 2];
    }
    returned.dt_s = p_.dt;
    returned.u_A2.assign(p_.W, std::vector<double>(p_.N - 1, 0.0));
    returned.theta_C.assign(p_.W, std::vector<double>(p_.N, 0.0));
    returned.heating_rate_K_per_s.assign(p_.W, std::vector<double>(p_.N - 1, 0.0));
    for (int w = 0; w < p_.W; ++w) {
      for (int k = 0; k < p_.N - 1; ++k) returned.u_A2[w][k] = x[u_index(w, k)];
      for (int k = 0; k < p_.N; ++k) returned.theta_C[w][k] = theta(x, w, k);
      for (int k = 0; k < p_.N - 1; ++k) {
        returned.heating_rate_K_per_s[w][k] = (returned.theta_C[w][k + 1] - returned.theta_C[w][k]) / p_.dt;
      }
    }
    returned.sustained_A2.clear();
    if (p_.sustained()) {
      for (int k = 0; k < p_.N; ++k) returned.sustained_A2.push_back(x[s_index(k)]);
    }
    returned.constraint.assign(g, g + m);
    std::vector<Number> xl(n), xu(n);
    returned.constraint_lower.assign(m, 0.0);
    returned.constraint_upper.assign(m, 0.0);
    get_bounds_info(n, xl.data(), xu.data(), m, returned.constraint_lower.data(), returned.constraint_upper.data());
    if (st == Ipopt::SUCCESS || st == Ipopt::STOP_AT_ACCEPTABLE_POINT) {
      solution.x.assign(x, x + n);
      solution.z_L.assign(z_L, z_L + n);
      solution.z_U.assign(z_U, z_U + n);
      solution.lambda.assign(lambda, lambda + m);
    }
  }

 private:
  ChannelProblem p_;
  std::vector<std::vector<double>> u0_;
  const WarmStart* warm_ = nullptr;
  int M_ = 1;
  bool states_are_temperatures_ = false;
  bool stale_ = true;
  std::vector<double> x_;
  std::vector<std::vector<double>> dx_;
};

/// The model plant run with a schedule's currents: outputs (file units), wire reports per sample.
struct ModelRun {
  std::vector<std::vector<double>> y;                   ///< [output][k], file units
  std::vector<std::vector<md::WireReport>> wires;       ///< [k][wire]
  std::vector<std::vector<double>> temperature;         ///< [wire][k]
};

/// Whether Ipopt's Pardiso loader will find kkt_ldl.cpp's library: at every solve it dlopen()s
/// the bare name libpardiso.so (LSL_loadPardisoLib(NULL)), which resolves to this library,
/// already loaded as the optimizer's dependency, by its soname. False, with the reason in `why`,
/// where that name does not resolve to it (a build without the soname, or another library's
/// `pardiso` first in the lookup); the caller then keeps MUMPS. (A foreign libpardiso.so found
/// first on LD_LIBRARY_PATH would be loaded as the dependency itself, and the process would stop
/// at the first call of smactl_kkt_ldl_marker: docs/design/kkt-ldl.md.)
bool kkt_ldl_is_what_ipopt_loads(std::string& why) {
  static std::once_flag once;
  static bool ours = false;
  static std::string reason;
  std::call_once(once, [] {
    void* handle = dlopen("libpardiso.so", RTLD_NOW | RTLD_NOLOAD);
    ours = handle != nullptr && smactl_kkt_ldl_marker() == 1 &&
           dlsym(handle, "pardiso") == reinterpret_cast<void*>(&pardiso);
    if (handle != nullptr) dlclose(handle);  // RTLD_NOLOAD took a reference
    if (!ours) reason = handle ? "libpardiso.so is another library than smactl's" : "libpardiso.so is not loaded";
  });
  why = reason;
  return ours;
}

/// Ipopt statuses that a failing linear solver ends in (where every factorisation fails, Ipopt
/// tries its restoration phase and ends in its failure). They count as the LDL^T's failure only
/// where it also reported errors during that solve (smactl_kkt_ldl_failures; singular pivots,
/// which Ipopt perturbs away, count too, so a NaN of the model's after one is also solved again,
/// which costs only time).
bool linear_algebra_failure(const std::string& status) {
  return status == "Restoration_Failure" || status == "Error_In_Step_Computation" ||
         status == "Invalid_Number_Detected";
}

ModelRun run_model(const md::Rig& rig, const std::vector<std::vector<double>>& current) {
  const auto plant = md::make_plant(rig, false);
  const std::size_t n_out = plant->outputs().size(), n_w = plant->wire_names().size();
  const std::size_t N = current[0].size();
  ModelRun r;
  r.y.assign(n_out, std::vector<double>(N));
  r.temperature.assign(n_w, std::vector<double>(N));
  std::vector<double> y(n_out), I(current.size());
  std::vector<md::WireReport> wr(n_w);
  const double dt = 1.0 / rig.sample_rate_Hz;
  for (std::size_t k = 0; k < N; ++k) {
    plant->outputs_si(y);
    plant->wire_reports(wr);
    for (std::size_t o = 0; o < n_out; ++o) r.y[o][k] = y[o] * plant->outputs()[o].file_per_si;
    for (std::size_t w = 0; w < n_w; ++w) r.temperature[w][k] = wr[w].temperature_C;
    r.wires.push_back(wr);
    for (std::size_t c = 0; c < I.size(); ++c) I[c] = current[c][k];
    plant->advance(I, dt);
  }
  return r;
}

/// Each sample's branch in a model run: frozen (elastic at its m, on a transformation line at
/// its xi, or slack), or with `one_step_smoothing` > 0 the one-step model from the previous
/// sample's m.
std::vector<BranchSpec> classify(const ModelRun& run, int wire, double one_step_smoothing) {
  std::vector<BranchSpec> b(run.wires.size());
  for (std::size_t k = 0; k < run.wires.size(); ++k) {
    const md::WireReport& w = run.wires[k][wire];
    BranchSpec s;
    if (w.slack) {
      s.kind = BranchSpec::slack;
      s.fixed = w.m;  // where it re-engages: force_on_branch
    } else if (one_step_smoothing > 0) {
      s.kind = BranchSpec::one_step;
      s.fixed = run.wires[k > 0 ? k - 1 : 0][wire].m;
      s.smoothing = one_step_smoothing;
    } else if (k > 0 && std::abs(w.m - run.wires[k - 1][wire].m) > 1e-9 &&
               (w.xi < 1e-9 || w.xi > 1 - 1e-9)) {
      s.kind = BranchSpec::transformation;
      s.fixed = w.xi < 0.5 ? 0.0 : 1.0;
    } else {
      s.kind = BranchSpec::elastic;
      s.fixed = w.m;
    }
    b[k] = s;
  }
  // A wire at rest just inside the loop (a hold after a transformation), that goes on with the
  // same transformation: its samples are put on that line, so that the NLP can start the
  // transformation earlier by heating (or cooling) a little more; frozen elastic, it could not
  // move the output there at all. The model is off by the gap at the accepted schedule, judged by
  // the exact simulation. (Mass, a followable ramp from a hold inside the loop by xi = 4e-6:
  // the NLP's own error 26.5 -> 0.041 nm at most, the exact simulation's 22.5 -> 6.0 nm.)
  constexpr double kLineGap = 1e-5;
  for (std::size_t k = 0; k < b.size() && one_step_smoothing <= 0; ++k) {
    const md::WireReport& w = run.wires[k][wire];
    if (b[k].kind != BranchSpec::elastic || !(w.m > 1e-9 && w.m < 1 - 1e-9)) continue;  // pure phases: no line
    const double line = w.xi < 0.5 ? 0.0 : 1.0;
    if (std::abs(w.xi - line) > kLineGap) continue;
    std::size_t j = k + 1;
    while (j < b.size() && b[j].kind == BranchSpec::elastic && std::abs(run.wires[j][wire].xi - line) <= kLineGap) ++j;
    if (j < b.size() && b[j].kind == BranchSpec::transformation && b[j].fixed == line) {
      for (std::size_t i = k; i < j; ++i) b[i] = b[j];
    }
    k = j - 1;  // j starts a run of its own (the loop's ++k)
  }
  return b;
}

struct LimitSet {
  double current_A = 1, theta_max = 100, rate_max = 50, sustained_A = kInf, window_s = 10;
};

/// How far a model run exceeds the limits (0: feasible): temperature (K), heating rate (K/s),
/// current and sustained current (A, times 100 so that 10 mA weighs like 1 K) beyond theirs.
double violation(const ModelRun& run, const std::vector<std::vector<double>>& current, double dt,
                 const LimitSet& L) {
  double v = 0;
  for (const auto& T : run.temperature) {
    for (std::size_t k = 0; k < T.size(); ++k) {
      v = std::max(v, T[k] - L.theta_max - 1e-6);
      if (k > 0) v = std::max(v, (T[k] - T[k - 1]) / dt - L.rate_max * (1 + 1e-6));
    }
  }
  for (const auto& c : current) {
    for (double I : c) v = std::max(v, 100 * (std::abs(I) - L.current_A * (1 + 1e-9)));
    if (L.sustained_A < kInf) {
      v = std::max(v, 100 * (sustained_current_A(c, dt, L.window_s) - L.sustained_A * (1 + 1e-6)));
    }
  }
  return std::max(v, 0.0);
}

/// RMS and max of ref - y_scale * y over one output's samples after the preparation segment,
/// added to rms and maxed into mx (the scoring of every prediction here, score() and the NLP's own).
void add_tracking_error(const tr::Schedule& s, std::size_t output, const std::vector<double>& y, double y_scale,
                        double prep_s, double& rms, double& mx) {
  double sq = 0;
  int n = 0;
  for (std::size_t k = 0; k < s.rows(); ++k) {
    if (s.time_s[k] - s.time_s[0] < prep_s - 1e-9) continue;
    const double e = s.ref[output][k] - y_scale * y[k];
    sq += e * e;
    mx = std::max(mx, std::abs(e));
    ++n;
  }
  rms += n ? std::sqrt(sq / n) : 0.0;
}

/// RMS and max of ref - prediction after the preparation segment, summed over outputs.
void score(const tr::Schedule& s, const ModelRun& run, double prep_s, double& rms, double& mx) {
  rms = 0;
  mx = 0;
  for (std::size_t o = 0; o < s.ref.size(); ++o) add_tracking_error(s, o, run.y[o], 1.0, prep_s, rms, mx);
}

thread_local double* g_gradient_check = nullptr;  // set by ipopt_gradient_check
/// set by ipopt_derivative_check: Ipopt's own checker (1: first, 2: second order) on every NLP
struct IpoptDerivativeCheck {
  int order = 1;
  std::ostringstream log;  ///< what the checker printed
};
thread_local IpoptDerivativeCheck* g_ipopt_check = nullptr;

}  // namespace

double sustained_current_A(const std::vector<double>& current_A, double dt_s, double window_s) {
  const double a = std::exp(-dt_s / window_s);
  double s = 0, mx = 0;
  for (double I : current_A) {  // s_{k+1} = a s_k + (1 - a) I_k^2 (models::Limits)
    s = a * s + (1 - a) * I * I;
    mx = std::max(mx, s);
  }
  return std::sqrt(mx);
}

BeamThermalModes beam_thermal_modes(const md::Rig& rig, double dt) {
  if (!rig.beam) throw std::invalid_argument("beam_thermal_modes: rig '" + rig.name + "' has no beam");
  const md::BeamParameters& bp = *rig.beam;
  md::BeamThermalProperties th = bp.thermal;
  th.ambient_C = rig.ambient_C;
  const md::CrossSectionThermal fem(bp.section, th, bp.mesh_refinement, bp.thermal_step_s);
  const double h = bp.thermal_step_s;
  const int sub = static_cast<int>(std::lround(dt / h));
  if (sub < 1 || std::abs(sub * h - dt) > 1e-9 * dt) {
    throw std::invalid_argument("rig '" + rig.name + "': the sample period " + tr::format_number(dt) +
                                " s is not a multiple of beam.thermal_step_s " + tr::format_number(h) + " s");
  }
  const Eigen::SparseMatrix<double>& Cm = fem.capacity_matrix();
  const Eigen::SparseMatrix<double>& Lm = fem.conductance_matrix();
  const Eigen::VectorXd* in[2] = {&fem.source_per_A2(md::BeamSide::top), &fem.source_per_A2(md::BeamSide::bottom)};
  const Eigen::VectorXd* out[2] = {&fem.wire_average_weights(md::BeamSide::top),
                                   &fem.wire_average_weights(md::BeamSide::bottom)};
  // Krylov space: (Lambda + s C)^-1 applied to the sources and to C times the output weights, at
  // shifts s from DC to a tenth of the FEM step's rate (time constants ~1000 s .. 10 h).
  std::vector<Eigen::VectorXd> basis;
  const Eigen::VectorXd Cw[2] = {Cm * *out[0], Cm * *out[1]};
  for (double s : {0.0, 3e-3, 3e-2, 0.3, 3.0, 0.1 / h}) {
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(Lm + s * Cm);
    if (solver.info() != Eigen::Success) throw std::runtime_error("beam_thermal_modes: factorisation failed");
    for (int side = 0; side < 2; ++side) {
      basis.push_back(solver.solve(*in[side]));
      basis.push_back(solver.solve(Cw[side]));
    }
  }
  // C-orthonormalise (modified Gram-Schmidt, twice), dropping dependent directions
  std::vector<Eigen::VectorXd> V;
  for (Eigen::VectorXd v : basis) {
    const double n0 = std::sqrt(v.dot(Cm * v));
    for (int pass = 0; pass < 2; ++pass) {
      for (const Eigen::VectorXd& q : V) v -= q.dot(Cm * v) * q;
    }
    const double n1 = std::sqrt(std::max(0.0, v.dot(Cm * v)));
    if (n1 > 1e-8 * n0) V.push_back(v / n1);
  }
  const int M = static_cast<int>(V.size());
  Eigen::MatrixXd Vm(fem.node_count(), M);
  for (int i = 0; i < M; ++i) Vm.col(i) = V[i];
  const Eigen::MatrixXd Lr = Vm.transpose() * (Lm * Vm);  // V^T C V = I
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (Lr + Lr.transpose()));
  const Eigen::MatrixXd modes = Vm * es.eigenvectors();
  BeamThermalModes bm;
  bm.ambient_C = rig.ambient_C;
  for (int i = 0; i < M; ++i) {
    const double lambda = es.eigenvalues()[i];  // 1/s
    const double r = 1.0 / (1.0 + h * lambda);  // one implicit-Euler step (5.28) of the mode
    const double alpha = std::pow(r, sub);
    const double gain = h * r * (sub == 1 ? 1.0 : (1.0 - alpha) / (1.0 - r));  // sum_j r^j over a sample
    bm.alpha.push_back(alpha);
    bm.input.push_back({gain * modes.col(i).dot(*in[0]), gain * modes.col(i).dot(*in[1])});
    bm.output.push_back({modes.col(i).dot(*out[0]), modes.col(i).dot(*out[1])});
  }
  return bm;
}

namespace {
/// One outer iteration of ipopt_schedule with a check hook (g_gradient_check, g_ipopt_check) set,
/// cleared again however it ends.
template <class Check>
void run_with_check(Check*& hook, Check* check, const md::Rig& rig, const DesiredMotion& motion,
                    const IpoptOptions& o) {
  struct Clear {
    Check*& hook;
    ~Clear() { hook = nullptr; }
  } clear{hook};
  hook = check;
  IpoptOptions one = o;  // one outer iteration, of the frozen branches or the one-step model
  one.max_outer_iterations = 1;
  one.one_step_outer_iterations = o.one_step_from_start ? 1 : 0;
  ipopt_schedule(rig, motion, one);
}
}  // namespace

double ipopt_gradient_check(const md::Rig& rig, const DesiredMotion& motion, const IpoptOptions& o) {
  double worst = -1;
  run_with_check(g_gradient_check, &worst, rig, motion, o);
  return worst;
}

IpoptCheckerResult ipopt_derivative_check(const md::Rig& rig, const DesiredMotion& motion, int order,
                                          const IpoptOptions& o) {
  if (order != 1 && order != 2) throw std::invalid_argument("ipopt_derivative_check: order 1 or 2, not " + std::to_string(order));
  IpoptDerivativeCheck check;
  check.order = order;
  run_with_check(g_ipopt_check, &check, rig, motion, o);
  IpoptCheckerResult r;
  r.log = check.log.str();
  // TNLPAdapter::CheckDerivatives ends with one of these two lines for every NLP it checks
  const std::string none = "No errors detected by derivative checker.", some = "Derivative checker detected ";
  for (std::size_t at = 0; (at = r.log.find(none, at)) != std::string::npos; at += none.size()) ++r.nlps_checked;
  for (std::size_t at = 0; (at = r.log.find(some, at)) != std::string::npos; at += some.size()) {
    ++r.nlps_checked;
    r.errors += std::atoi(r.log.c_str() + at + some.size());
  }
  return r;
}

IpoptResult ipopt_schedule(const md::Rig& rig_file, const DesiredMotion& motion, const IpoptOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  // the options' current limit stands for the rig file's everywhere below (warm start, NLP, runs)
  md::Rig rig = rig_file;
  if (!std::isnan(o.max_current_A)) {
    if (!(o.max_current_A > 0) || !std::isfinite(o.max_current_A)) {
      throw std::invalid_argument("ipopt schedule: the current limit " + tr::format_number(o.max_current_A) +
                                  " A must be positive and finite");
    }
    rig.limits.max_current_A = o.max_current_A;
  }
  if (o.one_step_outer_iterations < 0 || ((o.one_step_outer_iterations > 0 || o.one_step_from_start) &&
                                           !(o.one_step_smoothing > 0 && o.one_step_smoothing <= 0.1))) {
    throw std::invalid_argument("ipopt schedule: one-step model: " + std::to_string(o.one_step_outer_iterations) +
                                " outer iterations (>= 0) and smoothing " + tr::format_number(o.one_step_smoothing) +
                                " (in (0, 0.1] of the loop)");
  }
  IpoptResult res;
  InverseOptions io;
  io.preparation_s = o.preparation_s;
  io.predict = false;  // run_model below, which also keeps the wires' states
  const InverseResult warm = inverse_schedule(rig, motion, io);
  res.preparation_s = warm.preparation_s;
  tr::Schedule sched = warm.schedule;
  const int N = static_cast<int>(sched.rows());
  const double dt = 1.0 / rig.sample_rate_Hz;
  const bool beam = is_beam(rig);
  const auto plant = md::make_plant(rig, false);
  const std::vector<md::FreeWireInfo> info = beam ? std::vector<md::FreeWireInfo>{} : md::free_wires(*plant);
  const std::size_t n_wires = plant->wire_names().size();
  LimitSet lim;
  lim.current_A = rig.limits.max_current_A;
  lim.theta_max = std::isnan(o.max_temperature_C) ? rig.limits.max_temperature_C : o.max_temperature_C;
  lim.rate_max = std::isnan(o.max_heating_rate_K_per_s) ? rig.limits.max_heating_rate_K_per_s : o.max_heating_rate_K_per_s;
  lim.sustained_A = std::isnan(o.max_sustained_current_A) ? rig.limits.max_sustained_current_A : o.max_sustained_current_A;
  lim.window_s = std::isnan(o.sustained_window_s) ? rig.limits.sustained_window_s : o.sustained_window_s;
  if (!(lim.sustained_A > 0) || !(lim.window_s > 0)) {
    throw std::invalid_argument("ipopt schedule: the sustained-current limit " + tr::format_number(lim.sustained_A) +
                                " A and its window " + tr::format_number(lim.window_s) +
                                " s must be positive");
  }
  if (!std::isfinite(lim.sustained_A)) lim.sustained_A = kInf;

  // the beam's wire temperatures: modes of the FEM (the same for every beam of a frame)
  BeamThermalModes modes;
  double beam_prestrain = 0;
  if (beam) {
    modes = beam_thermal_modes(rig, dt);
    md::prestrained_state(rig.material, rig.prestrain, rig.ambient_C, 0.0, &beam_prestrain);
  }

  std::vector<std::vector<double>> current = sched.current_A;
  ModelRun run = run_model(rig, current);
  for (std::size_t o2 = 0; o2 < run.y.size(); ++o2) sched.pred[o2] = run.y[o2];  // the inverse model's pred_
  for (std::size_t w = 0; w < n_wires; ++w) sched.pred[run.y.size() + w] = run.temperature[w];
  score(sched, run, res.preparation_s, res.inverse_rms, res.predicted_max_abs);
  // The thesis open loop knows I_max and theta_max but not the heating rate; a warm start that
  // breaks a limit makes the first solve's only aim feasibility, whatever it costs in tracking.
  // Free wires: clip each sample's current to the rate and temperature limits through the exact
  // ZOH recursion 2.39 (the wire temperatures do not depend on the mechanics), then start there.
  const auto clip_to_rate_and_temperature = [&](std::vector<std::vector<double>>& cur, const ModelRun& r) {
    const std::vector<md::ChannelInfo>& chs = plant->channels();
    std::vector<double> theta(n_wires);
    for (std::size_t w = 0; w < n_wires; ++w) theta[w] = r.temperature[w][0];
    for (int k = 0; k < N; ++k) {
      for (std::size_t c = 0; c < chs.size(); ++c) {
        double& I = cur[c][k];
        const std::vector<int>& heated = I >= 0 ? chs[c].positive_wires : chs[c].negative_wires;
        for (int w : heated) {
          const md::LumpedThermal& th = info[w].thermal;
          const double target = std::min(lim.theta_max - 1e-6, theta[w] + lim.rate_max * (1 - 1e-7) * dt);
          const double u_room = std::max(0.0, th.squared_current_for_step(theta[w], target, dt));
          if (I * I > u_room) I = std::copysign(std::sqrt(u_room), I);
        }
      }
      for (std::size_t w = 0; w < n_wires; ++w) {  // the next temperature with the clipped currents
        double u = 0;
        for (std::size_t c = 0; c < chs.size(); ++c) {
          const double I = cur[c][k];
          const std::vector<int>& heated = I >= 0 ? chs[c].positive_wires : chs[c].negative_wires;
          if (std::find(heated.begin(), heated.end(), static_cast<int>(w)) != heated.end()) u += I * I;
        }
        const md::LumpedThermal& th = info[w].thermal;
        const double a = std::exp(-dt / th.tau_s);
        theta[w] = th.ambient_C + (theta[w] - th.ambient_C) * a + th.c_K_per_A2 * u * (1 - a);
      }
    }
  };
  if (!beam && violation(run, current, dt, lim) > 0) {
    clip_to_rate_and_temperature(current, run);
    run = run_model(rig, current);
  }
  // Every rig: scale a channel whose sustained current breaks its limit down as a whole, so that
  // its filter peaks at the limit. Lower currents only cool, so the rate and temperature limits
  // still hold. The open loop's timing stays: clipping sample by sample as the runtime does
  // spreads the heat evenly and never reaches the transformation (beam under 0.3 A: 0.246 1/m
  // RMS, no better than no current, against 0.181 scaled). Without either the first solve had to
  // leave the open loop far behind to become feasible (frame saddle under 0.3 A: 1.85 1/m RMS).
  if (lim.sustained_A < kInf) {
    const double cap_A = lim.sustained_A * std::sqrt(1 - 1e-5);  // the NLP's margin on I_sus^2
    bool scaled = false;
    for (std::vector<double>& ch : current) {
      const double peak_A = sustained_current_A(ch, dt, lim.window_s);
      if (peak_A > cap_A) {
        for (double& I : ch) I *= cap_A / peak_A;  // the filter is linear in I^2
        scaled = true;
      }
    }
    if (scaled) run = run_model(rig, current);
  }
  double best_rms = res.inverse_rms, best_max = res.predicted_max_abs;
  score(sched, run, res.preparation_s, best_rms, best_max);
  double best_violation = violation(run, current, dt, lim);
  std::vector<std::vector<double>> best_current = current;
  ModelRun best_run = run;
  // the warm start (clipped to the limits), a candidate to the end (below)
  const std::vector<std::vector<double>> warm_current = current;
  const ModelRun warm_run = run;
  const double warm_rms = best_rms, warm_max = best_max, warm_violation = best_violation;
  // The rig the closed loops run on: the rig file's virtual rig without its mismatch (unknown
  // here), and the runtime as it will run, clamping at the file's current limit.
  md::Rig model_rig = rig;
  model_rig.mismatch = md::Mismatch{};
  model_rig.limits.max_current_A = rig_file.limits.max_current_A;
  md::VirtualRig model_vr(model_rig);  // reset before every run
  // RMS of ref - true in a closed loop's log after the preparation, summed over outputs like score()
  const auto closed_loop_log_rms = [&plant, preparation_s = res.preparation_s](const md::RunLog& log) {
    return rt::tracking_rms_after(log, plant->outputs(), preparation_s);
  };
  // a schedule with its plan (pred_* columns), for the closed loops on the model rig
  const auto with_plan = [&](const std::vector<std::vector<double>>& cur, const ModelRun& r) {
    tr::Schedule s = sched;
    s.current_A = cur;
    for (std::size_t o2 = 0; o2 < plant->outputs().size(); ++o2) s.pred[o2] = r.y[o2];
    s.metadata["method"] = "ipopt";
    return s;
  };
  const auto closed_loop_rms = [&](md::VirtualRig& vr, const tr::Schedule& s, rt::PiReference ref) {
    vr.reset();
    return closed_loop_log_rms(rt::run_schedule(vr, s, rt::ControllerMode::open_loop_pi, {}, ref).log);
  };
  // The warm start's closed loop with the PI on the reference (a candidate at the end): from the
  // closed-loop warm start below where that runs (the plan does not enter a run on the
  // reference), else on a second thread while Ipopt solves.
  double warm_closed_loop_rms = kNaN;
  std::future<double> warm_closed_loop;
  // sensor resolution (or noise) of the outputs in file units, summed like the RMS (score())
  double resolution_file = 0;
  for (std::size_t i = 0; i < plant->outputs().size() && i < rig.sensors.size(); ++i) {
    resolution_file += std::max(rig.sensors[i].resolution, rig.sensors[i].noise_sigma) *
                       plant->outputs()[i].file_per_si;
  }
  // Ipopt's schedule in closed loop on the model rig, the PI on its plan and on the reference.
  // A plan within the sensor's resolution of the reference everywhere after the preparation is
  // the reference to the rig: one run (the frame's cost seconds).
  struct PlanClosedLoops {
    double desired = kNaN, planned = kNaN;
  };
  const auto plan_is_reference = [&](const ModelRun& r) {
    double plan_gap = 0;
    for (std::size_t o2 = 0; o2 < plant->outputs().size(); ++o2) {
      for (std::size_t k = 0; k < sched.rows(); ++k) {
        if (sched.time_s[k] - sched.time_s[0] < res.preparation_s - 1e-9) continue;
        plan_gap = std::max(plan_gap, std::abs(sched.ref[o2][k] - r.y[o2][k]));
      }
    }
    return plan_gap < resolution_file;
  };
  // (The two runs are independent: the one on the plan on a thread of its own, each on its own rig.)
  const auto plan_closed_loops = [&closed_loop_rms, &model_rig](const tr::Schedule& plan, bool plan_is_ref) {
    std::future<double> planned;
    if (!plan_is_ref) {
      planned = std::async(std::launch::async, [&] {
        md::VirtualRig vr(model_rig);
        return closed_loop_rms(vr, plan, rt::PiReference::planned);
      });
    }
    md::VirtualRig vr(model_rig);
    PlanClosedLoops c;
    c.desired = closed_loop_rms(vr, plan, rt::PiReference::desired);
    c.planned = plan_is_ref ? c.desired : planned.get();
    return c;
  };
  // Launched on a second thread at the start of an outer iteration whose rejection ends the loop
  // (the budget spent, or the last rejection allowed), for the accepted schedule of then: where
  // the iteration is rejected (the mass bench's last) they are the ones needed, for free.
  std::future<PlanClosedLoops> early_closed_loops;
  int accepted_count = 0, early_closed_loops_for = -1;  // acceptances so far; the launch's
  const auto drop_early_closed_loops = [&] {  // launched for a schedule since replaced
    if (!early_closed_loops.valid()) return;
    try {
      early_closed_loops.get();
    } catch (...) {
      // the runs for the schedule accepted since meet the same failure, and say so
    }
  };
  // One pass of iterative learning: the currents the runtime applies with the PI on the reference
  // (the thesis's way) replayed as an open loop reproduce that closed loop's output on the model,
  // which on block waves is far closer to the reference than the open loop's (mass block 15 s:
  // 1.26 against 2.02 mm). Started from where the wires already follow the steps, the frozen
  // branches see the transitions they could not reach from the open loop.
  if (o.closed_loop_warm_start && !beam && best_violation == 0) {
    tr::Schedule s = sched;
    s.current_A = current;
    model_vr.reset();
    const rt::ClosedLoopResult r =
        rt::run_schedule(model_vr, s, rt::ControllerMode::open_loop_pi, {}, rt::PiReference::desired);
    warm_closed_loop_rms = closed_loop_log_rms(r.log);
    std::vector<std::vector<double>> replay = current;
    const std::vector<md::ChannelInfo>& chs = plant->channels();
    bool whole = r.log.rows.size() == static_cast<std::size_t>(N);
    for (std::size_t c = 0; c < chs.size() && whole; ++c) {
      const std::size_t col = r.log.column("current_" + chs[c].name + "_A");
      // the runtime clamps at the rig file's limit; the schedule keeps a tighter one of the options
      for (int k = 0; k < N; ++k) {
        replay[c][k] = std::clamp(r.log.rows[k][col], -rig.limits.max_current_A, rig.limits.max_current_A);
      }
    }
    if (whole) {
      ModelRun replay_run = run_model(rig, replay);
      double replay_violation = violation(replay_run, replay, dt, lim);
      if (replay_violation > 0) {  // the runtime limits its estimate less tightly
        clip_to_rate_and_temperature(replay, replay_run);
        replay_run = run_model(rig, replay);
        replay_violation = violation(replay_run, replay, dt, lim);
      }
      double replay_rms = 0, replay_max = 0;
      score(sched, replay_run, res.preparation_s, replay_rms, replay_max);
      res.closed_loop_start_rms = replay_rms;
      if (o.verbose) {
        std::fprintf(stderr, "ipopt: closed-loop start: predicted RMS %g (thesis open loop %g), violation %g\n",
                     replay_rms, best_rms, replay_violation);
      }
      if (replay_violation == 0 && replay_rms < best_rms) {
        current = replay;
        run = replay_run;
        best_current = replay;
        best_run = replay_run;
        best_rms = replay_rms;
        best_max = replay_max;
        res.started_from_closed_loop = true;
      }
    }
  }
  std::vector<std::vector<BranchSpec>> last_branches;

  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetIntegerValue("print_level", 0);
  if (const char* dt_env = std::getenv("SMACTL_IPOPT_DERIVATIVE_TEST")) {  // 1: first, 2: second order
    app->Options()->SetStringValue("derivative_test", std::string(dt_env) == "2" ? "second-order" : "first-order");
    app->Options()->SetIntegerValue("print_level", 4);
    app->Options()->SetNumericValue("derivative_test_perturbation", 1e-7);
  }
  if (const char* pl = std::getenv("SMACTL_IPOPT_PRINT_LEVEL")) {  // Ipopt's own log on stdout
    app->Options()->SetIntegerValue("print_level", std::atoi(pl));
  }
  if (std::getenv("SMACTL_IPOPT_LBFGS")) app->Options()->SetStringValue("hessian_approximation", "limited-memory");
  // The linear solver: on the free wires' banded KKT systems kkt_ldl.cpp's LDL^T (through Ipopt's
  // Pardiso interface), about twice as fast as MUMPS with the same iterates (docs/design/kkt-ldl.md).
  // The beam's modal NLPs keep MUMPS: their mode states have no diagonal (no bound, no Hessian),
  // which the LDL^T's order cannot tell from multipliers, so it meets zero pivots and 10 times the
  // fill (IpoptSchedule.BeamKeepsEveryLimitIncludingTheSustainedCurrent: 13 perturbed retries,
  // 1.8 s CPU against MUMPS's 1.0 s, the same schedule). SMACTL_IPOPT_LINEAR_SOLVER (ldl, mumps)
  // overrides the choice, for comparisons.
  res.linear_solver = beam ? "mumps" : "ldl";
  if (const char* ls = std::getenv("SMACTL_IPOPT_LINEAR_SOLVER")) {
    if (std::string(ls) != "ldl" && std::string(ls) != "mumps") {
      throw std::invalid_argument("SMACTL_IPOPT_LINEAR_SOLVER: '" + std::string(ls) + "' is neither ldl nor mumps");
    }
    res.linear_solver = ls;
  }
  if (res.linear_solver == "ldl") {
    std::string why;
    if (!kkt_ldl_is_what_ipopt_loads(why)) {
      if (o.verbose) std::cerr << "ipopt: MUMPS instead of the LDL solver: " << why << "\n";
      res.linear_solver = "mumps (the LDL solver did not load: " + why + ")";
    }
  }
  bool solved_an_nlp = false;  // else linear_solver is "none"
  const auto use_linear_solver = [&] {
    app->Options()->SetStringValue("linear_solver", res.linear_solver == "ldl" ? "pardiso" : "mumps");
  };
  use_linear_solver();
  app->Options()->SetStringValue("sb", "yes");
  app->Options()->SetIntegerValue("max_iter", o.max_ipopt_iterations);
  app->Options()->SetNumericValue("tol", o.tolerance);
  app->Options()->SetNumericValue("acceptable_tol", 1e3 * o.tolerance);
  app->Options()->SetNumericValue("acceptable_obj_change_tol", o.acceptable_objective_change);
  app->Options()->SetIntegerValue("acceptable_iter", 3);
  app->Options()->SetStringValue("mu_strategy", "adaptive");
  // the limits are judged exactly afterwards (violation()): keep the linear constraints tight
  app->Options()->SetNumericValue("constr_viol_tol", 1e-9);
  app->Options()->SetNumericValue("acceptable_constr_viol_tol", 1e-9);
  // AMD: MUMPS's automatic choice (AMF here) gives the beam's modal NLP fronts 2.4x as costly
  // (beam under an active sustained limit, 24 modes: 12.2 s CPU, AMD 5.0 s, METIS 5.9 s, same
  // schedule); the free-wire NLPs do not mind (mass 800 samples within the noise)
  app->Options()->SetIntegerValue("mumps_pivot_order", 0);
  // Free wires: their solves are exact to rounding (MUMPS's, and the LDL^T's: the same iterates),
  // so refine only when the residual asks for it (Ipopt's default is one refinement step, a second
  // solve, per system: about 7 % of the mass bench with MUMPS). The beam's modal NLPs keep the default: without it the infeasible
  // request of IpoptSchedule.BeamReportsAnInfeasibleRequest ran into the iteration limit instead of
  // being found locally infeasible.
  if (!beam) app->Options()->SetIntegerValue("min_refinement_steps", 0);
  app->Options()->SetStringValue("jac_c_constant", "yes");
  app->Options()->SetStringValue("jac_d_constant", "yes");
  if (app->Initialize() != Ipopt::Solve_Succeeded) throw std::runtime_error("ipopt: initialisation failed");

  const std::vector<md::ChannelInfo>& channels = plant->channels();
  // One NLP per output, over the wires of every channel that acts on it: a signed pair's sign
  // picks its wire (3.15); per-wire amplifiers (Amplifier::per_wire) are two unsigned channels
  // on one output, and both wires may be heated at every sample.
  struct WireSlot {
    int channel = 0;
    double sign = 1;  ///< the channel current's sign that heats the wire
    int wire = 0;
  };
  struct OutputGroup {
    int output = 0;
    std::vector<WireSlot> slots;
  };
  std::vector<OutputGroup> groups;
  for (std::size_t c = 0; c < channels.size(); ++c) {
    const md::ChannelInfo& ch = channels[c];
    auto g = std::find_if(groups.begin(), groups.end(), [&](const OutputGroup& x) { return x.output == ch.output; });
    if (g == groups.end()) g = groups.insert(groups.end(), OutputGroup{ch.output, {}});
    for (int w : ch.positive_wires) g->slots.push_back({static_cast<int>(c), 1.0, w});
    for (int w : ch.negative_wires) g->slots.push_back({static_cast<int>(c), -1.0, w});
    assert(g->slots.size() <= 2);  // ChannelNlp: at most a pair
  }
  std::vector<WarmStart> warm_start(groups.size());
  // Outer loop: linearise the hysteresis at the accepted schedule (its branch sequence), solve
  // with a proximal term rho |u - u_accepted|^2 as a trust region, judge the result by the exact
  // simulation, accept it if it is better (and widen the region) or reject it (and narrow it).
  // A trust region: x0.5 on acceptance, x3 on rejection (x9 where the grown region did not move
  // the solve), five rejections in a row end it; a polish (below) leaves rho as it is. (The
  // frozen-branch model is good only near the accepted schedule: x0.1 / x10 steps overshot it
  // and the loop stopped early, e.g. the mass sawtooth at 10 s stopped at 0.261 mm, now 0.137.)
  // (rho0 = 1, or x0.7 on acceptance, were tried: no better on the mass, bias-spring and
  // differential rows of docs/ipopt.md, some rows worse)
  constexpr double kRho0 = 0.1, kShrink = 0.5, kGrow = 3;
  constexpr int kMaxRejections = 5;
  double rho = kRho0;
  int rejected_in_a_row = 0;
  double last_rejected_model_rms = kNaN;  // the NLP's own prediction at the last rejection in a row
  // Free wires: the proximal term biases every solve by as much as micrometres (at rho = 0.1 it
  // weighs 0.05 A^2 of current change like 50 um of error). Once an accepted solve's own
  // prediction tracks within a sixth of the sensor resolution, where that bias is all that is
  // left, the next solve drops it (a polish), judged by the exact simulation like any other
  // (mass, 200 s sinusoid across the loop, 12 outer iterations: 0.130 um RMS, 2.32 max before;
  // polished 0.043, 0.61). A rejected polish does not count as a rejection of the region.
  bool polish = false;
  // nothing to gain on the model: the feasible warm start already tracks within a sixth of the
  // sensor resolution (the beam's and the frame's inverse solve 5.33 exactly per increment)
  const bool nothing_to_gain = !o.solve_within_sensor_resolution && !g_gradient_check && !g_ipopt_check &&
                               best_violation == 0 && best_rms < resolution_file / 6.0;
  // (Waited for at the end even where no longer needed, every solve rejected: it ran beside them.)
  if (!nothing_to_gain && o.may_keep_warm_start && std::isnan(warm_closed_loop_rms) && !g_gradient_check &&
      !g_ipopt_check) {
    warm_closed_loop = std::async(std::launch::async, [&closed_loop_rms, &model_rig, s = with_plan(warm_current, warm_run)] {
      md::VirtualRig vr(model_rig);
      return closed_loop_rms(vr, s, rt::PiReference::desired);
    });
  }
  if (nothing_to_gain) {
    res.ipopt_status = "Not_Run_Warm_Start_Within_Sensor_Resolution";
    res.converged = true;
  }
  // Where the frozen branches are stuck (rejections, or the outer budget spent), the one-step
  // model: each sample's return map from the previous sample's state, so that the NLP sees a
  // wire leave a transformation line when it is cooled and enter one when it is heated (block
  // waves: docs/ipopt.md). Wire rigs; the beam's FEM outer iterations cost too much for it.
  bool one_step = o.one_step_from_start && !beam;
  int outer_budget = one_step ? o.one_step_outer_iterations : o.max_outer_iterations;
  const auto one_step_can_start = [&] { return !(one_step || beam || o.one_step_outer_iterations <= 0); };
  const auto start_one_step = [&] {
    if (!one_step_can_start()) return false;
    one_step = true;
    rho = kRho0;
    polish = false;
    rejected_in_a_row = 0;
    last_rejected_model_rms = kNaN;
    outer_budget = res.outer_iterations + o.one_step_outer_iterations;
    if (o.verbose) std::cerr << "ipopt: the frozen branches are stuck; the one-step model from here\n";
    return true;
  };
  const auto branch_smoothing = [&] { return one_step ? o.one_step_smoothing : 0.0; };  // classify()
  // Free wires: what following the reference costs in damping and inertia at each sample
  // (models::motion_load; velocity and acceleration of the reference by trajectories::
  // central_differences and second_differences), a load the quasi-static output balances.
  // (The acceleration as the central difference of the velocity, a five-point stencil, spread
  // the corners of sawtooth and block waves over more samples: the per-wire differential's
  // sawtooth at 5 s 0.122 -> 0.452 mm in the tracking table.)
  // Without it the NLP's output lags the exact simulation's by c v / k on a transformation line
  // (mass: 0.231 um RMS on a followable 1.5 mm ramp of 60 s, proportional to the damping and the
  // speed). At a block wave's step it is an impulse of the motion asked for (about 1 N on the
  // mass, 6 % of its weight, for a sample or two), not of the motion made.
  std::vector<std::vector<double>> reference_motion_load;  // [output][k], N or N m
  if (!beam && !o.without_motion_load && N >= 3) {
    const std::size_t n_out = std::min<std::size_t>(plant->outputs().size(), 2);
    std::vector<std::vector<double>> x(n_out), v(n_out), a(n_out);
    for (std::size_t o2 = 0; o2 < n_out; ++o2) {
      for (int k = 0; k < N; ++k) x[o2].push_back(sched.ref[o2][k] / plant->outputs()[o2].file_per_si);
      v[o2] = tr::central_differences(sched.time_s, x[o2]);
      a[o2] = tr::second_differences(sched.time_s, x[o2]);
    }
    reference_motion_load.assign(n_out, std::vector<double>(N, 0.0));
    for (int k = 0; k < N; ++k) {
      std::array<double, 2> xk{0, 0}, vk{0, 0}, ak{0, 0};
      for (std::size_t o2 = 0; o2 < n_out; ++o2) xk[o2] = x[o2][k], vk[o2] = v[o2][k], ak[o2] = a[o2][k];
      const std::array<double, 2> load = md::motion_load(*plant, sched.time_s[k], xk, vk, ak);
      for (std::size_t o2 = 0; o2 < n_out; ++o2) reference_motion_load[o2][k] = load[o2];
    }
  }
  for (int outer = 0; !nothing_to_gain; ++outer) {
    if (outer >= outer_budget && (o.max_outer_iterations <= 0 || !start_one_step())) break;
    if (one_step) ++res.one_step_outer_iterations;
    res.outer_iterations = outer + 1;
    current = best_current;
    run = best_run;
    {
      const bool last_if_rejected =
          (outer + 1 >= outer_budget && (o.max_outer_iterations <= 0 || !one_step_can_start())) ||
          (!polish && rejected_in_a_row + 1 >= kMaxRejections && !one_step_can_start());
      if (last_if_rejected && early_closed_loops_for != accepted_count) drop_early_closed_loops();
      if (last_if_rejected && !early_closed_loops.valid() && !g_gradient_check && !g_ipopt_check) {
        early_closed_loops = std::async(std::launch::async, plan_closed_loops, with_plan(best_current, best_run),
                                        plan_is_reference(best_run));
        early_closed_loops_for = accepted_count;
      }
    }
    std::vector<std::vector<BranchSpec>> branches(n_wires);
    for (std::size_t w = 0; w < n_wires; ++w) branches[w] = classify(run, static_cast<int>(w), branch_smoothing());
    last_branches = branches;
    std::vector<std::vector<double>> next = current;
    double next_model_rms = 0, next_model_max = 0;  // the NLPs' own predictions, like score()
    bool solved_all = true;
    std::vector<IpoptNlpSolution> this_solve;
    for (std::size_t gi = 0; gi < groups.size(); ++gi) {
      const OutputGroup& group = groups[gi];
      const int out = group.output;
      ChannelProblem p;
      p.N = N;
      p.dt = dt;
      p.out_scale = plant->outputs()[out].file_per_si;
      p.u_max = rig.limits.max_current_A * rig.limits.max_current_A;
      // margins for Ipopt's tolerances and, on the beam, for the modal model's error between
      // outer iterations (~1e-5 K per sample; the exact FEM judges the result)
      p.theta_max = lim.theta_max - (beam ? 1e-3 : 1e-6);
      p.rate_max = lim.rate_max * (1 - (beam ? 1e-4 : 1e-7));
      if (lim.sustained_A < kInf) {
        p.sustained_u_max = lim.sustained_A * lim.sustained_A * (1 - 1e-5);  // margin for Ipopt's tolerances
        p.sustained_a = std::exp(-dt / lim.window_s);
      }
      p.smooth = o.smoothness_weight;
      p.exact_hessian = !std::getenv("SMACTL_IPOPT_GAUSS_NEWTON");
      if (one_step) p.hessian_step_K = 1e-4;
      for (int k = 0; k < N; ++k) p.x_d.push_back(sched.ref[out][k] / p.out_scale);
      std::vector<int> ws;
      for (const WireSlot& sl : group.slots) ws.push_back(sl.wire);
      p.W = static_cast<int>(ws.size());
      std::unique_ptr<OutputModel> output;
      if (beam) {
        // (file unit)^2 per A^4: the curvature's range, so that rho = 1 weighs like the wire rigs'
        double lo = kInf, hi = -kInf;
        for (double v : sched.ref[out]) lo = std::min(lo, v), hi = std::max(hi, v);
        p.proximal = rho * std::max(1e-4, (hi - lo) * (hi - lo)) / 9.0;
        auto bo = std::make_unique<BeamOutput>();
        bo->material = &rig.material;
        bo->geometry = {1.0, rig.beam->section.wire_area_m2()};
        bo->prestrain = beam_prestrain;
        bo->offset_m = rig.beam->section.wire_offset_m;
        bo->bending_stiffness_N_m2 = rig.beam->matrix_modulus_Pa * rig.beam->section.width_m *
                                     std::pow(rig.beam->section.thickness_m, 3) / 12.0;  // D J
        for (int k = 0; k < N; ++k) bo->x_guess.push_back(run.y[out][k] / p.out_scale);
        for (int w : ws) bo->branch.push_back(branches[w]);
        for (std::size_t i = 0; i < modes.alpha.size(); ++i) {
          p.thermal.alpha.push_back(modes.alpha[i]);
          p.thermal.B.push_back(modes.input[i]);  // positive wire = top side
          p.thermal.C.push_back(modes.output[i]);
          p.thermal.z0.push_back(0.0);  // the beam at rest at ambient (5.24)
        }
        output = std::move(bo);
      } else {
        p.proximal = (polish ? 0.0 : rho) * p.out_scale * p.out_scale * 1e-6;  // (file unit)^2 per A^4, scaled
        auto wo = std::make_unique<WireOutput>();
        wo->plant = plant.get();
        wo->dof = out;
        wo->t = sched.time_s;
        for (int k = 0; k < N; ++k) wo->x_guess.push_back(run.y[out][k] / p.out_scale);
        if (plant->outputs().size() == 2) {
          const int other = 1 - out;
          for (int k = 0; k < N; ++k) wo->x_other.push_back(sched.ref[other][k] / plant->outputs()[other].file_per_si);
        }
        if (!reference_motion_load.empty()) wo->path_load = reference_motion_load[out];
        for (int i = 0; i < p.W; ++i) {
          const md::LumpedThermal& th = info[ws[i]].thermal;
          const double a = std::exp(-dt / th.tau_s);  // 2.39 under zero-order hold
          wo->wires.push_back(info[ws[i]]);
          wo->branch.push_back(branches[ws[i]]);
          p.thermal.alpha.push_back(a);
          std::array<double, 2> b{0, 0}, cc{0, 0};
          b[i] = (1 - a) * th.c_K_per_A2;
          cc[i] = 1.0;
          p.thermal.B.push_back(b);
          p.thermal.C.push_back(cc);
          p.thermal.z0.push_back(run.temperature[ws[i]][0] - th.ambient_C);
        }
        output = std::move(wo);
      }
      p.output = output.get();
      std::vector<std::vector<double>> u0;
      for (int i = 0; i < p.W; ++i) {
        const int c = group.slots[i].channel;
        const double sg = group.slots[i].sign;
        // a signed pair heats one wire at a time (3.15): the wire its last nonzero sign picked
        double last_sign = 1;
        std::vector<bool> al(N);
        std::vector<double> u(N);
        for (int k = 0; k < N; ++k) {
          if (current[c][k] > 0) last_sign = 1;
          if (current[c][k] < 0) last_sign = -1;
          al[k] = !channels[c].is_signed || last_sign == sg;
          u[k] = (current[c][k] * sg > 0) ? current[c][k] * current[c][k] : 0.0;
        }
        p.allowed.push_back(al);
        u0.push_back(u);
      }
      // temperatures: the linear model, corrected to the exact plant's at the accepted schedule
      // (zero for the free wires, whose recursion is exact; the modal truncation for the beam)
      const std::vector<std::vector<double>> model_th = p.thermal.simulate(u0, N);
      p.offset.assign(p.W, std::vector<double>(N, 0.0));
      for (int i = 0; i < p.W; ++i) {
        for (int k = 0; k < N; ++k) p.offset[i][k] = run.temperature[ws[i]][k] - model_th[i][k];
      }
      p.u_ref = u0;
      Ipopt::SmartPtr<ChannelNlp> nlp = new ChannelNlp(p, u0, &warm_start[gi]);
      if (g_gradient_check) {  // analytic gradient against central differences at the start
        Index n = 0, m = 0, nj = 0, nh = 0;
        Ipopt::TNLP::IndexStyleEnum st;
        nlp->get_nlp_info(n, m, nj, nh, st);
        std::vector<double> x(n), g(n);
        nlp->get_starting_point(n, true, x.data(), false, nullptr, nullptr, m, false, nullptr);
        // move the temperatures off the exact recursion a little so every term is exercised
        for (Index i = 0; i < n; ++i) x[i] += 1e-3 * std::sin(0.37 * i);
        nlp->eval_grad_f(n, x.data(), true, g.data());
        double scale = 0;
        for (double v : g) scale = std::max(scale, std::abs(v));
        for (Index i = 0; i < n; i += std::max<Index>(1, n / 200)) {
          const double h = 1e-6 * std::max(1.0, std::abs(x[i]));
          double fp = 0, fm = 0;
          x[i] += h;
          nlp->eval_f(n, x.data(), true, fp);
          x[i] -= 2 * h;
          nlp->eval_f(n, x.data(), true, fm);
          x[i] += h;
          const double fd = (fp - fm) / (2 * h);
          *g_gradient_check = std::max(*g_gradient_check, std::abs(fd - g[i]) / std::max(scale, 1e-12));
        }
        return res;
      }
      const bool have_warm = !warm_start[gi].x.empty();
      app->Options()->SetStringValue("warm_start_init_point", have_warm ? "yes" : "no");
      if (have_warm) {
        app->Options()->SetNumericValue("warm_start_bound_push", 1e-6);
        app->Options()->SetNumericValue("warm_start_mult_bound_push", 1e-6);
        app->Options()->SetNumericValue("mu_init", 1e-4);
      } else {
        app->Options()->SetNumericValue("mu_init", 0.1);
      }
      if (g_ipopt_check) {  // Ipopt's checker at the starting point, no iterations
        app->Options()->SetStringValue("derivative_test", g_ipopt_check->order == 2 ? "second-order" : "first-order");
        app->Options()->SetNumericValue("derivative_test_perturbation", 1e-7);
        app->Options()->SetIntegerValue("max_iter", 0);
        Ipopt::SmartPtr<Ipopt::StreamJournal> journal = new Ipopt::StreamJournal("smactl_derivative_check", Ipopt::J_WARNING);
        journal->SetOutputStream(&g_ipopt_check->log);
        app->Jnlst()->DeleteAllJournals();
        app->Jnlst()->AddJournal(Ipopt::GetRawPtr(journal));
      }
      const int ldl_failures_before = smactl_kkt_ldl_failures();
      app->OptimizeTNLP(nlp);
      solved_an_nlp = true;
      if (!g_ipopt_check && res.linear_solver == "ldl" && linear_algebra_failure(nlp->status) &&
          smactl_kkt_ldl_failures() > ldl_failures_before) {
        // the LDL^T does not pivot: where it fails, MUMPS solves this NLP again and the rest
        if (o.verbose) std::cerr << "ipopt: " << nlp->status << " with the LDL solver; MUMPS from here\n";
        res.linear_solver = "ldl, then mumps (" + nlp->status + ")";
        use_linear_solver();
        res.ipopt_iterations += nlp->iterations;
        nlp = new ChannelNlp(p, u0, &warm_start[gi]);
        app->OptimizeTNLP(nlp);
      }
      res.ipopt_status = nlp->status;
      res.ipopt_iterations += nlp->iterations;
      if (!nlp->solution.x.empty()) warm_start[gi] = nlp->solution;
      this_solve.push_back(nlp->returned);
      this_solve.back().output = out;
      if (nlp->u_solution.empty()) {
        solved_all = false;
        continue;
      }
      add_tracking_error(sched, out, nlp->model_output, p.out_scale, res.preparation_s, next_model_rms, next_model_max);
      for (int i = 0; i < p.W; ++i) std::fill(next[group.slots[i].channel].begin(), next[group.slots[i].channel].end(), 0.0);
      for (int k = 0; k < N; ++k) {
        for (int i = 0; i < p.W; ++i) {
          const WireSlot& sl = group.slots[i];
          if (nlp->u_solution[i][k] > 0 && p.allowed[i][k]) {
            next[sl.channel][k] = std::clamp(sl.sign * std::sqrt(nlp->u_solution[i][k]), -rig.limits.max_current_A,
                                             rig.limits.max_current_A);
          }
        }
      }
    }
    res.last_solve = std::move(this_solve);
    res.last_solve_accepted = false;
    if (!solved_all) break;
    current = next;
    run = run_model(rig, current);
    double rms = 0, mx = 0;
    score(sched, run, res.preparation_s, rms, mx);
    // feasible first, then the tracking error
    const double viol = violation(run, current, dt, lim);
    if (o.verbose) {
      std::cerr << "ipopt outer " << outer + 1 << ": " << res.ipopt_status << ", rho " << (polish ? 0.0 : rho)
                << ", predicted RMS " << rms << " (best " << best_rms << ", thesis open loop "
                << res.inverse_rms << "), the NLP's own " << next_model_rms << ", violation " << viol << ", "
                << res.ipopt_iterations << " Ipopt iterations so far, "
                << std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() << " s\n";
    }
    const bool better = viol < best_violation - 1e-9 ||
                        (viol <= best_violation + 1e-9 && rms < best_rms * (1 - 1e-4));
    if (o.progress) {
      IpoptProgress pr;
      pr.outer_iteration = outer + 1;
      pr.outer_budget = outer_budget;
      pr.accepted = better;
      pr.predicted_rms = rms;
      pr.best_rms = better ? rms : best_rms;
      pr.thesis_rms = res.inverse_rms;
      pr.violation = viol;
      pr.ipopt_status = res.ipopt_status;
      pr.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      o.progress(pr);
    }
    // an accepted schedule that improves the RMS by less than a sixth of the sensor resolution
    // ends the loop: further outer iterations cannot be told apart on the rig
    // (only between feasible schedules, a first feasible one may well track worse; and only from
    // a wide region, where a small gain is the optimum's and not the region's)
    const bool negligible = !o.solve_within_sensor_resolution && best_violation == 0 && viol == 0 && best_rms - rms < resolution_file / 6.0 &&
                            rho <= kRho0 * (1 + 1e-9);
    if (better) {
      const bool branches_agree = [&] {
        for (std::size_t w = 0; w < n_wires; ++w) {
          if (!(classify(run, static_cast<int>(w), branch_smoothing()) == last_branches[w])) return false;
        }
        return true;
      }();
      best_rms = rms;
      best_max = mx;
      best_violation = viol;
      best_current = current;
      best_run = run;
      ++accepted_count;
      last_rejected_model_rms = kNaN;
      res.nlp_model_rms = next_model_rms;
      res.nlp_model_max_abs = next_model_max;
      res.last_solve_accepted = true;
      const bool was_polish = polish;
      polish = !beam && !one_step && next_model_rms < resolution_file / 6.0;
      if (!was_polish) rho *= kShrink;
      rejected_in_a_row = 0;
      if ((branches_agree && (was_polish || !polish)) || negligible) {
        res.converged = true;  // the solve's branch sequence is the exact simulation's
        break;
      }
    } else if (polish) {
      polish = false;  // back to the proximal term at the rho it had
    } else {
      // a rejected solve the grown region did not move (the NLP's own prediction unchanged): the
      // proximal term does not bind yet, grow it further at once
      const bool did_not_move = rejected_in_a_row > 0 && std::abs(next_model_rms - last_rejected_model_rms) <=
                                                          1e-3 * std::abs(last_rejected_model_rms);
      rho *= did_not_move ? kGrow * kGrow : kGrow;
      last_rejected_model_rms = next_model_rms;
      if (++rejected_in_a_row >= kMaxRejections) {
        if (start_one_step()) continue;
        res.converged = true;  // no better schedule near the accepted one
        break;
      }
    }
  }
  // What is written is chosen for how it is used, ol+pi, by running the closed loops on the model
  // rig (the rig without mismatch: the rig's own mismatch is unknown here):
  //  - the PI reference (runtime::PiReference) for Ipopt's schedule: the plan, so that the PI
  //    corrects only the rig's departure from it, or the reference, where the plan is poor (the
  //    frozen branches can leave Ipopt near a poor warm start: block waves);
  //  - Ipopt's schedule, or the warm start (the thesis open loop, with the PI on the reference as
  //    in §3.2.1) where that tracks better in closed loop: an open-loop gain below the sensor's
  //    resolution can cost more in closed loop than it wins (the differential's sharp currents).
  {
    PlanClosedLoops cl;
    if (early_closed_loops.valid() && early_closed_loops_for == accepted_count) {
      cl = early_closed_loops.get();  // launched for the schedule accepted last
    } else {
      drop_early_closed_loops();
      cl = plan_closed_loops(with_plan(best_current, best_run), plan_is_reference(best_run));
    }
    res.closed_loop_rms_desired = cl.desired;
    res.closed_loop_rms_planned = cl.planned;
    res.pi_reference = res.closed_loop_rms_planned < res.closed_loop_rms_desired ? "planned" : "desired";
    const double ipopt_closed = std::min(res.closed_loop_rms_planned, res.closed_loop_rms_desired);
    const bool same_as_warm = best_current == warm_current;
    if (warm_closed_loop.valid()) warm_closed_loop_rms = warm_closed_loop.get();
    res.closed_loop_rms_warm_start =
        same_as_warm                          ? res.closed_loop_rms_desired
        : !std::isnan(warm_closed_loop_rms) ? warm_closed_loop_rms
                                              : closed_loop_rms(model_vr, with_plan(warm_current, warm_run), rt::PiReference::desired);
    if (o.may_keep_warm_start && !same_as_warm && warm_violation <= best_violation &&
        res.closed_loop_rms_warm_start < ipopt_closed) {
      res.kept_warm_start = true;
      res.pi_reference = "desired";
      best_current = warm_current;
      best_run = warm_run;
      best_rms = warm_rms;
      best_max = warm_max;
      best_violation = warm_violation;
      res.nlp_model_rms = res.nlp_model_max_abs = kNaN;  // the written schedule is no solve's
    }
    sched.metadata["pi_reference"] = res.pi_reference;
    sched.metadata["schedule"] =
        res.kept_warm_start ? "the thesis open loop (clipped to the limits): Ipopt's tracked worse in closed loop on the model rig"
                            : "Ipopt's";
  }
  res.predicted_rms = best_rms;

  res.predicted_max_abs = best_max;
  res.feasible = best_violation == 0;
  if (!res.feasible) res.converged = false;
  sched.current_A = best_current;
  // predictions of the exact model simulation
  const std::size_t n_out = plant->outputs().size();
  for (std::size_t o2 = 0; o2 < n_out; ++o2) sched.pred[o2] = best_run.y[o2];
  for (std::size_t w = 0; w < n_wires && n_out + w < sched.pred.size(); ++w) {
    sched.pred[n_out + w] = best_run.temperature[w];
  }
  sched.metadata["method"] = "ipopt";
  sched.metadata["ipopt_status"] = res.ipopt_status;
  sched.metadata["feasible"] = res.feasible ? "yes" : "NO: the best schedule found breaks a limit";
  // the limits the schedule keeps (the rig file's, or tighter ones from the options)
  res.limits = rig.limits;
  res.limits.max_temperature_C = lim.theta_max;
  res.limits.max_heating_rate_K_per_s = lim.rate_max;
  res.limits.max_sustained_current_A = lim.sustained_A < kInf ? lim.sustained_A : std::numeric_limits<double>::infinity();
  res.limits.sustained_window_s = lim.sustained_A < kInf ? lim.window_s : std::numeric_limits<double>::quiet_NaN();
  sched.metadata["max_current_A"] = tr::format_number(rig.limits.max_current_A);
  sched.metadata["max_temperature_C"] = tr::format_number(lim.theta_max);
  sched.metadata["max_heating_rate_K_per_s"] = tr::format_number(lim.rate_max);
  if (lim.sustained_A < kInf) {
    sched.metadata["max_sustained_current_A"] = tr::format_number(lim.sustained_A);
    sched.metadata["sustained_window_s"] = tr::format_number(lim.window_s);
  }
  // limits and active constraints of the result
  const double u_max = rig.limits.max_current_A * rig.limits.max_current_A;
  for (const auto& ch : best_current) {
    for (double I : ch) {
      if (I * I >= u_max * (1 - 1e-6)) ++res.active_current_max;
      if (I == 0) ++res.active_current_zero;
    }
    res.max_sustained_current_A = std::max(res.max_sustained_current_A, sustained_current_A(ch, dt, lim.window_s));
    if (lim.sustained_A < kInf) {
      const double a = std::exp(-dt / lim.window_s);
      double s = 0;
      for (double I : ch) {
        s = a * s + (1 - a) * I * I;
        if (std::sqrt(s) >= lim.sustained_A * (1 - 1e-3)) ++res.active_sustained;
      }
    }
  }
  for (const auto& T : best_run.temperature) {
    for (std::size_t k = 0; k < T.size(); ++k) {
      res.max_temperature_C = std::max(res.max_temperature_C, T[k]);
      if (T[k] >= lim.theta_max - 1e-3) ++res.active_temperature;
      if (k > 0) {
        const double rate = (T[k] - T[k - 1]) / dt;
        res.max_heating_rate_K_per_s = std::max(res.max_heating_rate_K_per_s, rate);
        if (rate >= lim.rate_max * (1 - 1e-3)) ++res.active_rate;
      }
    }
  }
  if (!solved_an_nlp) res.linear_solver = "none";  // the warm start was written as it is
  res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  res.schedule = sched;
  return res;
}

}  // namespace smactl::optimizer
