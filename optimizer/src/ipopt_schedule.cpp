#include <smactl/models/plant.hpp>
#include <smactl/optimizer/ipopt_schedule.hpp>
#include <smactl/trajectories/csv.hpp>

#include <IpIpoptApplication.hpp>
#include <IpTNLP.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <limits>
#include <stdexcept>

namespace smactl::optimizer {

namespace md = smactl::models;
namespace tr = smactl::trajectories;
using Ipopt::Index;
using Ipopt::Number;

namespace {

constexpr double kInf = 1e19;  // Ipopt's infinity

/// Which coordinate of a wire is frozen at a sample: m on an elastic line, xi on a
/// transformation side (2.20-2.21), or nothing for a slack wire.
struct BranchSpec {
  enum Kind { elastic, transformation, slack } kind = elastic;
  double fixed = 0;
  bool operator==(const BranchSpec& o) const {
    return kind == o.kind && (kind == slack || std::abs(fixed - o.fixed) < 1e-6);
  }
};

/// Force of a wire on a fixed branch at strain e and temperature theta, with its partial
/// derivatives (the tangents 2.31/2.34 and the force tangent 2.38).
struct BranchForce {
  double f_N = 0, df_de_N = 0, df_dtheta_N_per_K = 0;
};

BranchForce force_on_branch(const md::Material& mat, const md::WireGeometry& g, const BranchSpec& b,
                            double e, double theta_C) {
  BranchForce out;
  if (b.kind == BranchSpec::slack) return out;
  const md::CoefficientsAt<double> at = md::coefficients_at(mat.coeffs, theta_C);
  md::WireState<double> s;
  s.theta_C = theta_C;
  md::Branch br = md::Branch::elastic;
  if (b.kind == BranchSpec::elastic) {
    s.m = b.fixed;
    s.xi = (e - at.e[0] - at.e[2] * s.m) / (at.e[1] + at.e[3] * s.m);  // 2.24 at fixed m
  } else {
    s.xi = b.fixed;
    s.m = (e - at.e[0] - at.e[1] * s.xi) / (at.e[2] + at.e[3] * s.xi);  // 2.24 at fixed xi
    br = md::Branch::am;  // either side: 2.34
  }
  const double p = md::strain_stress(at, s.m, s.xi).stress_Pa;
  if (p <= 0) return out;  // slack: a wire cannot push
  const md::Tangent<double> t = md::tangent(mat.coeffs, s, br);
  out.f_N = md::force_from_strain_stress(e, p, g);
  const md::ForceTangent<double> ft = md::force_tangent(t, e, out.f_N, g.a_ref_m2);
  out.df_de_N = ft.F_e_N;
  out.df_dtheta_N_per_K = ft.F_theta_N_per_K;
  return out;
}

/// One channel of a rig: a degree of freedom driven by one wire or a pair.
struct ChannelProblem {
  const md::Plant* plant = nullptr;
  int dof = 0;
  std::vector<md::FreeWireInfo> wires;  ///< the channel's wires (1 or 2)
  std::vector<double> sign;             ///< +1 for the positive wire, -1 for the negative one
  int N = 0;
  double dt = 0.05;
  std::vector<double> t, x_d, x_other;  ///< x_d in SI; x_other: the other dof (finger)
  double out_scale = 1;                 ///< SI -> file unit
  std::vector<std::vector<BranchSpec>> branch;  ///< [wire][k]
  std::vector<std::vector<bool>> allowed;       ///< [wire][k]: may be heated over [t_k, t_k+1)
  std::vector<double> x_guess;
  std::vector<double> theta0;
  double u_max = 1, theta_max = 100, rate_max = 50;
  double smooth = 1e-4;
  double proximal = 0;                      ///< rho of rho sum (u - u_ref)^2: a trust region
  std::vector<std::vector<double>> u_ref;   ///< [wire][k], the linearisation point

  std::array<double, 2> full_x(int k, double x) const {
    std::array<double, 2> X{0, 0};
    X[dof] = x;
    if (dof == 0 && !x_other.empty()) X[1] = x_other[k];
    if (dof == 1) X[0] = x_other[k];
    return X;
  }

  /// Quasi-static equilibrium at sample k for wire temperatures theta (one per wire): x and
  /// dx/dtheta_w (implicit function theorem on R(x, theta) = sum -G f + L = 0).
  double equilibrium(int k, const double* theta, double* dx_dtheta) const {
    const auto R = [&](double x, double* dR_dx, double* dR_dth) {
      double r = 0, d = 0;
      const std::array<double, 2> X = full_x(k, x);
      for (std::size_t w = 0; w < wires.size(); ++w) {
        const md::FreeWireInfo& wi = wires[w];
        const double G = wi.gain_m[dof];
        const double l = wi.length0_m + wi.gain_m[0] * X[0] + wi.gain_m[1] * X[1];
        const double e = md::strain_from_length(l, wi.geometry);
        const double de_dx = l / (wi.geometry.l_ref_m * wi.geometry.l_ref_m) * G;
        const BranchForce bf = force_on_branch(*wi.material, wi.geometry, branch[w][k], e, theta[w]);
        r -= G * bf.f_N;
        d -= G * bf.df_de_N * de_dx;
        if (dR_dth) dR_dth[w] = -G * bf.df_dtheta_N_per_K;
      }
      const double h = 1e-7 * std::max(1e-3, std::abs(x));
      const double L0 = md::static_load(*plant, t[k], X)[dof];
      const double L1 = md::static_load(*plant, t[k], full_x(k, x + h))[dof];
      r += L0;
      d += (L1 - L0) / h;
      if (dR_dx) *dR_dx = d;
      return r;
    };
    double x = x_guess[k];
    double d = 0;
    double r = R(x, &d, nullptr);
    for (int it = 0; it < 40 && std::abs(r) > 1e-10; ++it) {
      if (!(d < 0)) break;  // not restoring: leave it to the outer re-simulation
      double step = -r / d;
      const double cap = 0.02 * wires[0].geometry.l_ref_m / std::max(1e-3, std::abs(wires[0].gain_m[dof]));
      step = std::clamp(step, -cap, cap);
      x += step;
      r = R(x, &d, nullptr);
    }
    std::array<double, 2> dR_dth{0, 0};
    R(x, &d, dR_dth.data());
    for (std::size_t w = 0; w < wires.size(); ++w) dx_dtheta[w] = d != 0 ? -dR_dth[w] / d : 0.0;
    return x;
  }
};

/// The channel's NLP. Variables per wire: u_0..u_{N-2} (A^2), then theta_0..theta_{N-1} (C).
class ChannelNlp : public Ipopt::TNLP {
 public:
  explicit ChannelNlp(const ChannelProblem& p, const std::vector<std::vector<double>>& u0)
      : p_(p), u0_(u0) {
    W_ = static_cast<int>(p.wires.size());
    per_ = 2 * p.N - 1;
    x_.assign(p.N, 0.0);
    dx_.assign(W_, std::vector<double>(p.N, 0.0));
  }
  std::vector<std::vector<double>> u_solution;
  std::string status = "not solved";
  int iterations = 0;

  int u_index(int w, int k) const { return w * per_ + k; }
  int th_index(int w, int k) const { return w * per_ + (p_.N - 1) + k; }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac, Index& nnz_h, IndexStyleEnum& style) override {
    const int N = p_.N;
    n = W_ * per_;
    m = W_ * 2 * (N - 1);
    nnz_jac = W_ * (3 * (N - 1) + 2 * (N - 1));
    // Hessian: theta blocks (lower triangle of W x W per k >= 1) + u smoothness (diag + sub)
    nnz_h = (N - 1) * (W_ * (W_ + 1) / 2) + W_ * ((N - 1) + (N - 2));
    style = TNLP::C_STYLE;
    return true;
  }

  bool get_bounds_info(Index, Number* xl, Number* xu, Index, Number* gl, Number* gu) override {
    const int N = p_.N;
    for (int w = 0; w < W_; ++w) {
      for (int k = 0; k < N - 1; ++k) {
        xl[u_index(w, k)] = 0.0;
        xu[u_index(w, k)] = p_.allowed[w][k] ? p_.u_max : 0.0;
      }
      for (int k = 0; k < N; ++k) {
        xl[th_index(w, k)] = k == 0 ? p_.theta0[w] : -kInf;
        xu[th_index(w, k)] = k == 0 ? p_.theta0[w] : p_.theta_max;
      }
      const md::LumpedThermal& th = p_.wires[w].thermal;
      const double a = std::exp(-p_.dt / th.tau_s);
      for (int k = 0; k < N - 1; ++k) {
        const int r = w * 2 * (N - 1) + k;
        gl[r] = gu[r] = (1 - a) * th.ambient_C;  // theta_{k+1} - a theta_k - (1-a) c u_k (2.39)
        const int s = w * 2 * (N - 1) + (N - 1) + k;
        gl[s] = -kInf;
        gu[s] = p_.rate_max * p_.dt;  // heating rate
      }
    }
    return true;
  }

  bool get_starting_point(Index, bool, Number* x, bool, Number*, Number*, Index, bool, Number*) override {
    const int N = p_.N;
    for (int w = 0; w < W_; ++w) {
      const md::LumpedThermal& th = p_.wires[w].thermal;
      double theta = p_.theta0[w];
      for (int k = 0; k < N; ++k) {
        x[th_index(w, k)] = theta;
        if (k < N - 1) {
          const double u = std::clamp(u0_[w][k], 0.0, p_.allowed[w][k] ? p_.u_max : 0.0);
          x[u_index(w, k)] = u;
          theta = th.step(theta, std::sqrt(u), p_.dt);
        }
      }
    }
    return true;
  }

  void evaluate(const Number* x) {
    std::array<double, 2> th{0, 0}, d{0, 0};
    for (int k = 0; k < p_.N; ++k) {
      for (int w = 0; w < W_; ++w) th[w] = x[th_index(w, k)];
      x_[k] = p_.equilibrium(k, th.data(), d.data());
      for (int w = 0; w < W_; ++w) dx_[w][k] = d[w];
    }
  }

  bool eval_f(Index, const Number* x, bool new_x, Number& f) override {
    if (new_x) evaluate(x);
    f = 0;
    const double s2 = p_.out_scale * p_.out_scale;
    for (int k = 1; k < p_.N; ++k) f += s2 * (x_[k] - p_.x_d[k]) * (x_[k] - p_.x_d[k]);
    for (int w = 0; w < W_; ++w) {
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
    if (new_x) evaluate(x);
    std::fill(g, g + n, 0.0);
    const double s2 = p_.out_scale * p_.out_scale;
    for (int k = 1; k < p_.N; ++k) {
      for (int w = 0; w < W_; ++w) g[th_index(w, k)] = 2 * s2 * (x_[k] - p_.x_d[k]) * dx_[w][k];
    }
    for (int w = 0; w < W_; ++w) {
      for (int k = 1; k < p_.N - 1; ++k) {
        const double du = x[u_index(w, k)] - x[u_index(w, k - 1)];
        g[u_index(w, k)] += 2 * p_.smooth * du;
        g[u_index(w, k - 1)] -= 2 * p_.smooth * du;
      }
      for (int k = 0; k < p_.N - 1; ++k) g[u_index(w, k)] += 2 * p_.proximal * (x[u_index(w, k)] - p_.u_ref[w][k]);
    }
    return true;
  }

  bool eval_g(Index, const Number* x, bool, Index, Number* g) override {
    const int N = p_.N;
    for (int w = 0; w < W_; ++w) {
      const md::LumpedThermal& th = p_.wires[w].thermal;
      const double a = std::exp(-p_.dt / th.tau_s);
      for (int k = 0; k < N - 1; ++k) {
        g[w * 2 * (N - 1) + k] = x[th_index(w, k + 1)] - a * x[th_index(w, k)] -
                                 (1 - a) * th.c_K_per_A2 * x[u_index(w, k)];
        g[w * 2 * (N - 1) + (N - 1) + k] = x[th_index(w, k + 1)] - x[th_index(w, k)];
      }
    }
    return true;
  }

  bool eval_jac_g(Index, const Number*, bool, Index, Index, Index* iRow, Index* jCol,
                  Number* values) override {
    const int N = p_.N;
    int z = 0;
    for (int w = 0; w < W_; ++w) {
      const md::LumpedThermal& th = p_.wires[w].thermal;
      const double a = std::exp(-p_.dt / th.tau_s);
      for (int k = 0; k < N - 1; ++k) {
        const int r = w * 2 * (N - 1) + k;
        if (values) {
          values[z] = 1.0;
          values[z + 1] = -a;
          values[z + 2] = -(1 - a) * th.c_K_per_A2;
        } else {
          iRow[z] = iRow[z + 1] = iRow[z + 2] = r;
          jCol[z] = th_index(w, k + 1);
          jCol[z + 1] = th_index(w, k);
          jCol[z + 2] = u_index(w, k);
        }
        z += 3;
      }
      for (int k = 0; k < N - 1; ++k) {
        const int r = w * 2 * (N - 1) + (N - 1) + k;
        if (values) {
          values[z] = 1.0;
          values[z + 1] = -1.0;
        } else {
          iRow[z] = iRow[z + 1] = r;
          jCol[z] = th_index(w, k + 1);
          jCol[z + 1] = th_index(w, k);
        }
        z += 2;
      }
    }
    return true;
  }

  /// Gauss-Newton Hessian of the objective (the constraints are linear): 2 s^2 grad x grad x^T
  /// per sample, plus the smoothness term's exact Hessian.
  bool eval_h(Index, const Number* x, bool new_x, Number obj_factor, Index, const Number*, bool,
              Index, Index* iRow, Index* jCol, Number* values) override {
    if (values && new_x) evaluate(x);
    const int N = p_.N;
    const double s2 = p_.out_scale * p_.out_scale;
    int z = 0;
    for (int k = 1; k < N; ++k) {
      for (int a = 0; a < W_; ++a) {
        for (int b = 0; b <= a; ++b) {
          if (values) {
            values[z] = obj_factor * 2 * s2 * dx_[a][k] * dx_[b][k];
          } else {
            iRow[z] = th_index(a, k);
            jCol[z] = th_index(b, k);
          }
          ++z;
        }
      }
    }
    for (int w = 0; w < W_; ++w) {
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

  void finalize_solution(Ipopt::SolverReturn st, Index, const Number* x, const Number*,
                         const Number*, Index, const Number*, const Number*, Number,
                         const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    static const char* names[] = {"Success", "Maximum_Iterations_Exceeded", "Maximum_CpuTime_Exceeded",
                                  "Stop_At_Tiny_Step", "Stop_At_Acceptable_Point", "Local_Infeasibility",
                                  "User_Requested_Stop", "Feasible_Point_Found", "Diverging_Iterates",
                                  "Restoration_Failure", "Error_In_Step_Computation",
                                  "Invalid_Number_Detected", "Too_Few_Degrees_Of_Freedom",
                                  "Invalid_Option", "Out_Of_Memory", "Internal_Error"};
    status = st >= 0 && st <= Ipopt::INTERNAL_ERROR ? names[st] : "Unassigned";
    u_solution.assign(W_, std::vector<double>(p_.N, 0.0));
    for (int w = 0; w < W_; ++w) {
      for (int k = 0; k < p_.N - 1; ++k) u_solution[w][k] = std::max(0.0, x[u_index(w, k)]);
      u_solution[w][p_.N - 1] = u_solution[w][p_.N - 2];
    }
  }

 private:
  ChannelProblem p_;
  std::vector<std::vector<double>> u0_;
  int W_ = 1, per_ = 1;
  std::vector<double> x_;
  std::vector<std::vector<double>> dx_;
};

/// The model plant run with a schedule's currents: outputs (file units), wire reports per sample.
struct ModelRun {
  std::vector<std::vector<double>> y;                   ///< [output][k], file units
  std::vector<std::vector<md::WireReport>> wires;       ///< [k][wire]
  std::vector<std::vector<double>> temperature;         ///< [wire][k]
};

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

std::vector<BranchSpec> classify(const ModelRun& run, int wire) {
  std::vector<BranchSpec> b(run.wires.size());
  for (std::size_t k = 0; k < run.wires.size(); ++k) {
    const md::WireReport& w = run.wires[k][wire];
    BranchSpec s;
    if (w.slack) {
      s.kind = BranchSpec::slack;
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
  return b;
}

/// How far a model run exceeds the limits (0: feasible): temperature (K) and heating rate
/// (K/s) beyond theirs.
double violation(const ModelRun& run, double dt, double theta_max, double rate_max) {
  double v = 0;
  for (const auto& T : run.temperature) {
    for (std::size_t k = 0; k < T.size(); ++k) {
      v = std::max(v, T[k] - theta_max - 1e-6);
      if (k > 0) v = std::max(v, (T[k] - T[k - 1]) / dt - rate_max * (1 + 1e-6));
    }
  }
  return std::max(v, 0.0);
}

/// RMS and max of ref - prediction after the preparation segment, summed over outputs.
void score(const tr::Schedule& s, const ModelRun& run, double prep_s, double& rms, double& mx) {
  rms = 0;
  mx = 0;
  for (std::size_t o = 0; o < s.ref.size(); ++o) {
    double sq = 0;
    int n = 0;
    for (std::size_t k = 0; k < s.rows(); ++k) {
      if (s.time_s[k] - s.time_s[0] < prep_s - 1e-9) continue;
      const double e = s.ref[o][k] - run.y[o][k];
      sq += e * e;
      mx = std::max(mx, std::abs(e));
      ++n;
    }
    rms += n ? std::sqrt(sq / n) : 0.0;
  }
}

}  // namespace

namespace {
thread_local double* g_gradient_check = nullptr;  // set by ipopt_gradient_check
}

double ipopt_gradient_check(const md::Rig& rig, const DesiredMotion& motion, const IpoptOptions& o) {
  double worst = -1;
  g_gradient_check = &worst;
  IpoptOptions one = o;
  one.max_outer_iterations = 1;
  try {
    ipopt_schedule(rig, motion, one);
  } catch (...) {
    g_gradient_check = nullptr;
    throw;
  }
  g_gradient_check = nullptr;
  return worst;
}

IpoptResult ipopt_schedule(const md::Rig& rig, const DesiredMotion& motion, const IpoptOptions& o) {
  if (rig.type == md::RigType::beam || rig.type == md::RigType::frame) {
    throw std::invalid_argument("ipopt schedule: the beam and the frame are not supported yet (use "
                                "--method inverse)");
  }
  const auto t0 = std::chrono::steady_clock::now();
  IpoptResult res;
  InverseOptions io;
  io.preparation_s = o.preparation_s;
  const InverseResult warm = inverse_schedule(rig, motion, io);
  res.preparation_s = warm.preparation_s;
  tr::Schedule sched = warm.schedule;
  const int N = static_cast<int>(sched.rows());
  const double dt = 1.0 / rig.sample_rate_Hz;
  const auto plant = md::make_plant(rig, false);
  const std::vector<md::FreeWireInfo> info = md::free_wires(*plant);
  const double theta_max = std::isnan(o.max_temperature_C) ? rig.limits.max_temperature_C : o.max_temperature_C;
  const double rate_max =
      std::isnan(o.max_heating_rate_K_per_s) ? rig.limits.max_heating_rate_K_per_s : o.max_heating_rate_K_per_s;

  std::vector<std::vector<double>> current = sched.current_A;
  ModelRun run = run_model(rig, current);
  score(sched, run, res.preparation_s, res.inverse_rms, res.predicted_max_abs);
  double best_rms = res.inverse_rms, best_max = res.predicted_max_abs;
  double best_violation = violation(run, dt, theta_max, rate_max);
  std::vector<std::vector<double>> best_current = current;
  ModelRun best_run = run;
  std::vector<std::vector<BranchSpec>> last_branches;

  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetIntegerValue("print_level", 0);
  if (std::getenv("SMACTL_IPOPT_DERIVATIVE_TEST")) {
    app->Options()->SetStringValue("derivative_test", "first-order");
    app->Options()->SetIntegerValue("print_level", 4);
    app->Options()->SetNumericValue("derivative_test_perturbation", 1e-7);
  }
  app->Options()->SetStringValue("sb", "yes");
  app->Options()->SetIntegerValue("max_iter", o.max_ipopt_iterations);
  app->Options()->SetNumericValue("tol", o.tolerance);
  app->Options()->SetStringValue("mu_strategy", "adaptive");
  if (app->Initialize() != Ipopt::Solve_Succeeded) throw std::runtime_error("ipopt: initialisation failed");

  const std::vector<md::ChannelInfo>& channels = plant->channels();
  // Outer loop: linearise the hysteresis at the accepted schedule (its branch sequence), solve
  // with a proximal term rho |u - u_accepted|^2 as a trust region, judge the result by the exact
  // simulation, accept it if it is better (and widen the region) or reject it (and narrow it).
  double rho = 1.0;
  int rejected_in_a_row = 0;
  for (int outer = 0; outer < o.max_outer_iterations; ++outer) {
    res.outer_iterations = outer + 1;
    current = best_current;
    run = best_run;
    std::vector<std::vector<BranchSpec>> branches(info.size());
    for (std::size_t w = 0; w < info.size(); ++w) branches[w] = classify(run, static_cast<int>(w));
    last_branches = branches;
    std::vector<std::vector<double>> next = current;
    bool solved_all = true;
    for (std::size_t c = 0; c < channels.size(); ++c) {
      const md::ChannelInfo& ch = channels[c];
      ChannelProblem p;
      p.plant = plant.get();
      p.dof = ch.output;
      p.N = N;
      p.dt = dt;
      p.t = sched.time_s;
      p.out_scale = plant->outputs()[ch.output].file_per_si;
      p.u_max = rig.limits.max_current_A * rig.limits.max_current_A;
      p.theta_max = theta_max;
      p.rate_max = rate_max;
      p.smooth = o.smoothness_weight;
      p.proximal = rho * p.out_scale * p.out_scale * 1e-6;  // (file unit)^2 per A^4, scaled
      for (int k = 0; k < N; ++k) {
        p.x_d.push_back(sched.ref[ch.output][k] / p.out_scale);
        p.x_guess.push_back(run.y[ch.output][k] / p.out_scale);
      }
      if (channels.size() == 2) {
        const int other = 1 - ch.output;
        for (int k = 0; k < N; ++k) p.x_other.push_back(sched.ref[other][k] / plant->outputs()[other].file_per_si);
      }
      std::vector<int> ws = ch.positive_wires;
      ws.insert(ws.end(), ch.negative_wires.begin(), ch.negative_wires.end());
      std::vector<std::vector<double>> u0;
      double last_sign = 1;
      std::vector<double> sign_at(N, 1.0);
      for (int k = 0; k < N; ++k) {
        if (current[c][k] > 0) last_sign = 1;
        if (current[c][k] < 0) last_sign = -1;
        sign_at[k] = last_sign;
      }
      for (std::size_t i = 0; i < ws.size(); ++i) {
        const int w = ws[i];
        const double sg = i == 0 ? 1.0 : -1.0;
        p.wires.push_back(info[w]);
        p.sign.push_back(sg);
        p.branch.push_back(branches[w]);
        p.theta0.push_back(run.temperature[w][0]);
        std::vector<bool> al(N);
        std::vector<double> u(N);
        for (int k = 0; k < N; ++k) {
          al[k] = ws.size() == 1 || sign_at[k] == sg;  // one wire of a pair at a time (3.15)
          u[k] = (current[c][k] * sg > 0) ? current[c][k] * current[c][k] : 0.0;
        }
        p.allowed.push_back(al);
        u0.push_back(u);
      }
      p.u_ref = u0;
      Ipopt::SmartPtr<ChannelNlp> nlp = new ChannelNlp(p, u0);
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
        nlp->eval_f(n, x.data(), true, scale);
        return res;
      }
      app->OptimizeTNLP(nlp);
      res.ipopt_status = nlp->status;
      res.ipopt_iterations += nlp->iterations;
      if (nlp->u_solution.empty()) {
        solved_all = false;
        continue;
      }
      for (int k = 0; k < N; ++k) {
        double I = 0;
        for (std::size_t i = 0; i < ws.size(); ++i) {
          if (nlp->u_solution[i][k] > 0 && p.allowed[i][k]) I = p.sign[i] * std::sqrt(nlp->u_solution[i][k]);
        }
        next[c][k] = std::clamp(I, -rig.limits.max_current_A, rig.limits.max_current_A);
      }
    }
    if (!solved_all) break;
    current = next;
    run = run_model(rig, current);
    double rms = 0, mx = 0;
    score(sched, run, res.preparation_s, rms, mx);
    if (o.verbose) {
      std::cerr << "ipopt outer " << outer + 1 << ": " << res.ipopt_status << ", rho " << rho
                << ", predicted RMS " << rms << " (best " << best_rms << ", thesis open loop "
                << res.inverse_rms << ")\n";
    }
    // feasible first, then the tracking error
    const double viol = violation(run, dt, theta_max, rate_max);
    const bool better = viol < best_violation - 1e-9 ||
                        (viol <= best_violation + 1e-9 && rms < best_rms * (1 - 1e-4));
    if (better) {
      const bool branches_agree = [&] {
        for (std::size_t w = 0; w < info.size(); ++w) {
          if (!(classify(run, static_cast<int>(w)) == last_branches[w])) return false;
        }
        return true;
      }();
      best_rms = rms;
      best_max = mx;
      best_violation = viol;
      best_current = current;
      best_run = run;
      rho *= 0.3;
      rejected_in_a_row = 0;
      if (branches_agree) {
        res.converged = true;  // the solve's branch sequence is the exact simulation's
        break;
      }
    } else {
      rho *= 10;
      if (++rejected_in_a_row >= 3) {
        res.converged = true;  // no better schedule near the accepted one
        break;
      }
    }
  }
  res.predicted_rms = best_rms;
  res.predicted_max_abs = best_max;
  res.feasible = best_violation == 0;
  if (!res.feasible) res.converged = false;
  sched.current_A = best_current;
  // predictions of the exact model simulation
  const std::size_t n_out = plant->outputs().size();
  for (std::size_t o2 = 0; o2 < n_out; ++o2) sched.pred[o2] = best_run.y[o2];
  for (std::size_t w = 0; w < info.size(); ++w) sched.pred[n_out + w] = best_run.temperature[w];
  sched.metadata["method"] = "ipopt";
  sched.metadata["ipopt_status"] = res.ipopt_status;
  sched.metadata["feasible"] = res.feasible ? "yes" : "NO: the best schedule found breaks a limit";
  // limits and active constraints of the result
  const double u_max = rig.limits.max_current_A * rig.limits.max_current_A;
  for (const auto& ch : best_current) {
    for (double I : ch) {
      if (I * I >= u_max * (1 - 1e-6)) ++res.active_current_max;
      if (I == 0) ++res.active_current_zero;
    }
  }
  for (const auto& T : best_run.temperature) {
    for (std::size_t k = 0; k < T.size(); ++k) {
      res.max_temperature_C = std::max(res.max_temperature_C, T[k]);
      if (T[k] >= theta_max - 1e-3) ++res.active_temperature;
      if (k > 0) {
        const double rate = (T[k] - T[k - 1]) / dt;
        res.max_heating_rate_K_per_s = std::max(res.max_heating_rate_K_per_s, rate);
        if (rate >= rate_max * (1 - 1e-3)) ++res.active_rate;
      }
    }
  }
  res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  res.schedule = sched;
  return res;
}

}  // namespace smactl::optimizer
