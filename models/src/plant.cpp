#include <smactl/models/beam_thermal.hpp>
#include <smactl/models/plant.hpp>
#include <smactl/models/wire.hpp>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <random>

#include "plant_internal.hpp"
#include "yaml_input.hpp"

namespace smactl::models {

using yaml_input::fmt;

Material shifted_transformation_stresses(const Material& m, double offset_MPa, double at_C) {
  if (offset_MPa == 0) return m;
  VertexLines v = vertices_from_coefficients(m.coeffs);
  const double dp = offset_MPa * 1e6;
  const auto at = [at_C](const VertexLine& l) {
    return std::pair{l.e_per_K * at_C + l.e0, l.p_Pa_per_K * at_C + l.p0_Pa};
  };
  const auto [e_af, p_af] = at(v.af);
  const auto [e_ms, p_ms] = at(v.ms);
  const auto [e_mf, p_mf] = at(v.mf);
  const auto [e_as, p_as] = at(v.as);
  const double E_A = (p_ms - p_af) / (e_ms - e_af);  // m = 0 line
  const double E_M = (p_mf - p_as) / (e_mf - e_as);  // m = 1 line
  for (VertexLine* l : {&v.af, &v.ms}) {
    l->p0_Pa += dp;
    l->e0 += dp / E_A;
  }
  for (VertexLine* l : {&v.mf, &v.as}) {
    l->p0_Pa += dp;
    l->e0 += dp / E_M;
  }
  Material out = m;
  out.coeffs = coefficients_from_vertices(v);
  out.name = m.name + " (transformation stresses " + (offset_MPa > 0 ? "+" : "") +
             fmt(offset_MPa) + " MPa)";
  try {
    validate(out, "mismatch.transformation_stress_offset_MPa");
  } catch (const MaterialError& e) {
    throw RigError(std::string("the mismatch makes the material invalid: ") + e.what());
  }
  return out;
}

WireState<double> prestrained_state(const Material& m, const Prestrain& p, double ambient_C,
                                    double prestrain_offset, double* strain_out) {
  const BilinearCoefficients<double>& c = m.coeffs;
  double strain = 0;
  if (p.martensite_fraction) {
    // zero stress at fixed m: p1 + p2 xi + p3 m + p4 xi m = 0 (2.25)
    const CoefficientsAt<double> at = coefficients_at(c, ambient_C);
    const double mf = *p.martensite_fraction;
    const double xi = -(at.p[0] + at.p[2] * mf) / (at.p[1] + at.p[3] * mf);
    strain = strain_stress(at, mf, xi).strain;
  } else if (p.strain) {
    strain = *p.strain;
  } else {
    throw RigError("prestrain: give martensite_fraction or strain");
  }
  strain += prestrain_offset;
  const std::optional<WireState<double>> s = state_from_strain_stress(c, strain, 0.0, ambient_C);
  const bool ok = s && s->m >= 0 && s->m <= 1 &&
                  ((s->xi >= 0 && s->xi <= 1) || (s->m == 0 && s->xi <= 1) ||
                   (s->m == 1 && s->xi >= 0));
  if (!ok) {
    throw RigError("prestrain: strain " + fmt(strain) + " at zero stress and " + fmt(ambient_C) +
                   " C is not a state of material '" + m.name + "' (needs 0 <= m <= 1)");
  }
  if (strain_out) *strain_out = strain;
  WireState<double> out = *s;
  out.m = std::clamp(out.m, 0.0, 1.0);
  return out;
}

// ---------------------------------------------------------------------------------------------
// Free wires

FreeWire::Evaluation FreeWire::evaluate(double length_m, double theta_C) const {
  Evaluation ev;
  ev.strain = strain_from_length(length_m, geometry);
  DriverResult<double> r = stress_from_strain(material.coeffs, state, ev.strain, theta_C);
  if (r.stress_Pa < 0) {  // a wire cannot push: it goes slack at its zero-stress length
    r = strain_from_stress(material.coeffs, state, 0.0, theta_C);
    ev.slack = true;
    ev.state = r.state;
    ev.stress_Pa = 0;
    ev.force_N = 0;
    return ev;
  }
  ev.state = r.state;
  ev.stress_Pa = r.stress_Pa;
  ev.force_N = force_from_strain_stress(ev.strain, r.stress_Pa, geometry);
  return ev;
}

void FreeWire::commit(const Evaluation& ev) {
  state = ev.state;
  last = ev;
}

WireReport FreeWire::report() const {
  WireReport r;
  r.temperature_C = state.theta_C;
  r.m = state.m;
  r.xi = state.xi;
  r.strain = last.strain;
  r.stress_Pa = last.stress_Pa;
  r.force_N = last.force_N;
  r.slack = last.slack;
  return r;
}

// ---------------------------------------------------------------------------------------------
// Wire-driven mechanisms

WirePlant::WirePlant(int dof, double internal_step_s) : dof_(dof), internal_step_s_(internal_step_s) {
  assert(dof == 1 || dof == 2);
  wire_driven_ = true;
}

void WirePlant::wire_lengths(const std::array<double, 2>& x, std::vector<double>& l) const {
  l.resize(wires_.size());
  for (std::size_t w = 0; w < wires_.size(); ++w) {
    l[w] = length0_[w];
    for (int j = 0; j < dof_; ++j) l[w] += length_gain_[w][j] * x[j];
  }
}

std::array<double, 2> WirePlant::wire_generalized_force(const std::array<double, 2>& x,
                                                        bool commit) {
  std::array<double, 2> f{0, 0};
  for (std::size_t w = 0; w < wires_.size(); ++w) {
    double l = length0_[w];
    for (int j = 0; j < dof_; ++j) l += length_gain_[w][j] * x[j];
    const FreeWire::Evaluation ev = wires_[w].evaluate(l, wires_[w].state.theta_C);
    if (commit) wires_[w].commit(ev);
    // virtual work: a wire force f shortening the wire does -f dl = -f G dx
    for (int j = 0; j < dof_; ++j) f[j] -= length_gain_[w][j] * ev.force_N;
  }
  return f;
}

void WirePlant::solve_static(double load_scale) {
  // Gauss-Seidel over the degrees of freedom, bisection on each: the restoring force of the
  // wires grows monotonically with the coordinate that stretches them.
  for (int sweep = 0; sweep < (dof_ == 1 ? 1 : 60); ++sweep) {
    double moved = 0;
    for (int j = 0; j < dof_; ++j) {
      const auto residual = [&](double xj) {
        std::array<double, 2> x = x_;
        x[j] = xj;
        const std::array<double, 2> fw = wire_generalized_force(x, false);
        const std::array<double, 2> fo = static_load(time_s_, x, load_scale);
        return fw[j] + fo[j];
      };
      double lo = bracket_[j][0], hi = bracket_[j][1];
      double r_lo = residual(lo);
      for (int it = 0; it < 200 && hi - lo > 1e-15 * std::max(1.0, std::abs(hi)); ++it) {
        const double mid = 0.5 * (lo + hi);
        const double r_mid = residual(mid);
        if ((r_mid > 0) == (r_lo > 0)) {
          lo = mid;
          r_lo = r_mid;
        } else {
          hi = mid;
        }
      }
      const double xj = 0.5 * (lo + hi);
      moved = std::max(moved, std::abs(xj - x_[j]));
      x_[j] = xj;
    }
    if (moved < 1e-14) break;
  }
  wire_generalized_force(x_, true);
}

void WirePlant::settle_under_load(int steps) {
  v_ = {0, 0};
  for (int i = 1; i <= steps; ++i) solve_static(static_cast<double>(i) / steps);
}

void WirePlant::advance(std::span<const double> currents_A, double dt_s) {
  assert(currents_A.size() == channels_.size());
  if (dt_s <= 0) return;
  const int n = std::max(1, static_cast<int>(std::ceil(dt_s / internal_step_s_ - 1e-9)));
  const double h = dt_s / n;
  // wire currents from the channels: a signed channel routes its sign (3.15)
  for (double& i : wire_current_A_) i = 0;
  for (std::size_t c = 0; c < channels_.size(); ++c) {
    const double I = currents_A[c];
    const std::vector<int>& heated =
        I >= 0 ? channels_[c].positive_wires : channels_[c].negative_wires;
    for (int w : heated) wire_current_A_[w] = std::abs(I);
  }
  std::array<double, 4> wire_decay{};  // 2.39's exp(-h/tau), once per call
  assert(wires_.size() <= wire_decay.size());
  for (std::size_t w = 0; w < wires_.size(); ++w) wire_decay[w] = wires_[w].thermal.decay(h);
  for (int k = 0; k < n; ++k) {
    for (std::size_t w = 0; w < wires_.size(); ++w) {
      FreeWire& fw = wires_[w];
      fw.state.theta_C = fw.thermal.step_with_decay(fw.state.theta_C, wire_current_A_[w], wire_decay[w]);  // 2.39 ZOH
    }
    const std::array<double, 2> fw = wire_generalized_force(x_, true);
    const std::array<double, 2> fo = dynamic_load(time_s_, x_, v_);
    std::array<double, 2> F{fw[0] + fo[0], fw[1] + fo[1]};
    std::array<double, 2> a{0, 0};
    if (dof_ == 1) {
      a[0] = F[0] / inertia(x_)[0];
    } else {
      const std::array<double, 3> M = inertia(x_);  // M11, M12, M22
      const double det = M[0] * M[2] - M[1] * M[1];
      a[0] = (M[2] * F[0] - M[1] * F[1]) / det;
      a[1] = (M[0] * F[1] - M[1] * F[0]) / det;
    }
    // semi-implicit (symplectic) Euler: velocities first, then positions
    for (int j = 0; j < dof_; ++j) {
      v_[j] += h * a[j];
      x_[j] += h * v_[j];
    }
    time_s_ += h;
  }
}

void WirePlant::wire_reports(std::span<WireReport> out) const {
  assert(out.size() == wires_.size());
  for (std::size_t w = 0; w < wires_.size(); ++w) out[w] = wires_[w].report();
}

std::vector<FreeWireInfo> WirePlant::wire_info() const {
  std::vector<FreeWireInfo> out;
  for (std::size_t w = 0; w < wires_.size(); ++w) {
    FreeWireInfo i;
    i.geometry = wires_[w].geometry;
    i.thermal = wires_[w].thermal;
    i.length0_m = length0_[w];
    i.gain_m = length_gain_[w];
    i.state = wires_[w].state;
    i.material = &wires_[w].material;
    out.push_back(i);
  }
  return out;
}

double WirePlant::restoring_stiffness(int dof, double dq_sign, double step) const {
  WirePlant& self = const_cast<WirePlant&>(*this);  // evaluations only, nothing committed
  std::array<double, 2> x1 = x_;
  x1[dof] += dq_sign * step;
  const double f0 = self.wire_generalized_force(x_, false)[dof] + static_load(time_s_, x_, 1)[dof];
  const double f1 = self.wire_generalized_force(x1, false)[dof] + static_load(time_s_, x1, 1)[dof];
  return -(f1 - f0) / (dq_sign * step);
}

namespace {

// ------------------------------------------------------------------------------- 1-DOF rigs

/// Mass, bias spring and differential pair: q = elongation of wire 1 (§3.2).
class TranslationalPlant final : public WirePlant {
 public:
  TranslationalPlant(const Rig& rig, bool apply_mismatch) : WirePlant(1, rig.internal_step_s) {
    rig_ = rig;
    mismatch_ = apply_mismatch;
    outputs_ = {{"q", "mm", 1e3}};
    const bool two_wires = rig.type == RigType::differential;
    ChannelInfo ch;
    ch.name = rig.channel_names().at(0);
    ch.is_signed = two_wires && rig.amplifier == Amplifier::single;
    ch.positive_wires = {0};
    if (ch.is_signed) ch.negative_wires = {1};
    ch.output = 0;
    ch.output_sign = -1.0;  // heating wire 1 shortens it: q falls
    channels_ = {ch};
    if (two_wires && rig.amplifier == Amplifier::per_wire) {  // wire 2's own amplifier
      ChannelInfo ch2;
      ch2.name = rig.channel_names().at(1);
      ch2.positive_wires = {1};
      ch2.output = 0;
      ch2.output_sign = 1.0;  // heating wire 2 shortens it and lengthens wire 1: q rises
      channels_.push_back(ch2);
    }
    wire_names_ = two_wires ? std::vector<std::string>{"wire1", "wire2"}
                            : std::vector<std::string>{"wire"};
    reset();
  }

  void reset() override {
    const Rig& rig = rig_;
    std::mt19937_64 rng(rig.mismatch.seed);
    const double ambient = rig.ambient_C + (mismatch_ ? rig.mismatch.ambient_offset_K : 0.0);
    const bool two_wires = rig.type == RigType::differential;
    wires_.clear();
    length0_.clear();
    length_gain_.clear();
    std::vector<double> prestrain(two_wires ? 2 : 1, 0.0);
    for (std::size_t w = 0; w < wire_names_.size(); ++w) {
      PlantWireDraw d = draw_wire(rig, mismatch_, rng);
      FreeWire fw = make_free_wire(rig, rig.wire, d, ambient);
      if (two_wires) {
        double e0 = 0;
        fw.state = prestrained_state(fw.material, rig.prestrain, ambient, d.prestrain_offset, &e0);
        prestrain[w] = e0;
      } else {
        // unloaded austenite at ambient, before the load is hung on it
        fw.state.m = 0;
        fw.state = strain_from_stress(fw.material.coeffs, fw.state, 0.0, ambient).state;
      }
      fw.state.theta_C = ambient;
      wires_.push_back(fw);
    }
    wire_current_A_.assign(wires_.size(), 0.0);
    const double l1 = wires_[0].geometry.l_ref_m;
    length0_.push_back(l1);  // l_1 = l_ref + q
    length_gain_.push_back({1.0, 0.0});
    x_ = {0, 0};
    if (two_wires) {
      // installed taut at zero force, both pre-strained (§3.4); l_1 + l_2 stays constant
      const double q_install = length_from_strain(prestrain[0], wires_[0].geometry) - l1;
      const double l2_install = length_from_strain(prestrain[1], wires_[1].geometry);
      length0_.push_back(l2_install + q_install);  // l_2 = l2_install - (q - q_install)
      length_gain_.push_back({-1.0, 0.0});
      x_[0] = q_install;
    }
    const double span = 0.2 * l1;
    bracket_[0] = {-span, span};
    bracket_[1] = {0, 0};
    time_s_ = 0;
    settle_under_load(two_wires ? 50 : 200);
    time_s_ = 0;
  }

  void outputs_si(std::span<double> y) const override { y[0] = x_[0]; }

 private:
  std::array<double, 3> inertia(const std::array<double, 2>&) const override {
    return {rig_.mass_kg, 0, 0};
  }
  std::array<double, 2> static_load(double, const std::array<double, 2>& x,
                                    double scale) const override {
    double f = rig_.mass_kg * kGravity_m_per_s2;  // M g pulls q positive (3.1)
    if (rig_.spring) f += rig_.spring->stiffness_N_per_m * (rig_.spring->pretension_m - x[0]);
    return {scale * f, 0};
  }
  std::array<double, 2> dynamic_load(double t, const std::array<double, 2>& x,
                                     const std::array<double, 2>& v) const override {
    const std::array<double, 2> s = static_load(t, x, 1.0);
    return {s[0] - rig_.damping_N_s_per_m * v[0], 0};
  }
};

// ------------------------------------------------------------------------------- finger

class FingerPlant final : public WirePlant {
 public:
  FingerPlant(const Rig& rig, bool apply_mismatch) : WirePlant(2, rig.internal_step_s) {
    rig_ = rig;
    mismatch_ = apply_mismatch;
    outputs_ = {{"phi1", "rad", 1.0}, {"phi2", "rad", 1.0}};
    if (rig.amplifier == Amplifier::per_wire) {  // one amplifier per wire: two unsigned channels a joint
      channels_ = {{"joint1_pos", false, {0}, {}, 0, 1.0},
                   {"joint1_neg", false, {1}, {}, 0, -1.0},
                   {"joint2_pos", false, {2}, {}, 1, 1.0},
                   {"joint2_neg", false, {3}, {}, 1, -1.0}};
    } else {
      channels_ = {{"joint1", true, {0}, {1}, 0, 1.0}, {"joint2", true, {2}, {3}, 1, 1.0}};
    }
    wire_names_ = {"j1w1", "j1w2", "j2w1", "j2w2"};
    reset();
  }

  void reset() override {
    const Rig& rig = rig_;
    const FingerParameters& fp = *rig.finger;
    std::mt19937_64 rng(rig.mismatch.seed);
    const double ambient = rig.ambient_C + (mismatch_ ? rig.mismatch.ambient_offset_K : 0.0);
    wires_.clear();
    length0_.clear();
    length_gain_.clear();
    const double R = fp.geometry.pulley_radius_m;
    for (int w = 0; w < 4; ++w) {
      const int joint = w / 2;
      PlantWireDraw d = draw_wire(rig, mismatch_, rng);
      WireParameters wp = rig.wire;
      FreeWire probe = make_free_wire(rig, wp, d, ambient);
      double e0 = 0;
      const WireState<double> s0 =
          prestrained_state(probe.material, rig.prestrain, ambient, d.prestrain_offset, &e0);
      // the pre-strained wire is installed at length l_m (4.1): l_ref = l_m / sqrt(1 + 2 e0)
      wp.l_ref_m = fp.wire_length_m / std::sqrt(1.0 + 2.0 * e0);
      FreeWire fw = make_free_wire(rig, wp, d, ambient);
      fw.state = s0;
      fw.state.theta_C = ambient;
      wires_.push_back(fw);
      // l1 = l_m - R (phi - phi_m), l2 = l_m + R (phi - phi_m) (4.1)
      const double sign = (w % 2 == 0) ? -1.0 : 1.0;
      length0_.push_back(fp.wire_length_m - sign * R * fp.geometry.phi_m_rad[joint]);
      std::array<double, 2> gain{0, 0};
      gain[joint] = sign * R;
      length_gain_.push_back(gain);
    }
    wire_current_A_.assign(4, 0.0);
    x_ = {fp.geometry.phi_m_rad[0], fp.geometry.phi_m_rad[1]};
    for (int j = 0; j < 2; ++j) bracket_[j] = {fp.geometry.phi_m_rad[j] - 1.0, fp.geometry.phi_m_rad[j] + 1.0};
    time_s_ = 0;
    damping_ = {0, 0};
    settle_under_load(20);
    // viscous damping from the measured damping ratios (§4.2) at the rest state:
    // b_i = 2 zeta_i sqrt(K_i M_ii), K_i the elastic joint stiffness
    const std::array<double, 3> M = inertia(x_);
    for (int j = 0; j < 2; ++j) {
      const double K = 0.5 * (restoring_stiffness(j, 1.0, 1e-5) + restoring_stiffness(j, -1.0, 1e-5));
      damping_[j] = 2.0 * fp.damping_ratio[j] * std::sqrt(std::max(K, 0.0) * M[j == 0 ? 0 : 2]);
    }
    time_s_ = 0;
  }

  void outputs_si(std::span<double> y) const override {
    y[0] = x_[0];
    y[1] = x_[1];
  }

  std::array<double, 2> damping() const { return damping_; }

 private:
  std::array<double, 3> inertia(const std::array<double, 2>& x) const override {
    const FingerDynamicsTerms<double> d =
        finger_dynamics_terms(rig_.finger->geometry, x[0], x[1], 0.0, 0.0, 0.0, 0.0);
    return {d.M11, d.M12, d.M22};
  }
  std::array<double, 2> external(double t, const std::array<double, 2>& x) const {
    const FingerParameters& fp = *rig_.finger;
    if (!fp.tip_load) return {0, 0};
    const Vec2<double> tip = finger_tip(fp.geometry, x[0], x[1]);
    const double Fy = fp.tip_load->force_y_N(t, tip.y);
    return tip_force_torques(fp.geometry, x[0], x[1], 0.0, Fy);  // 4.6
  }
  std::array<double, 2> static_load(double t, const std::array<double, 2>& x,
                                    double scale) const override {
    const FingerDynamicsTerms<double> d =
        finger_dynamics_terms(rig_.finger->geometry, x[0], x[1], 0.0, 0.0, 0.0, 0.0);
    const std::array<double, 2> w = external(t, x);
    return {scale * (w[0] - d.g1), scale * (w[1] - d.g2)};
  }
  std::array<double, 2> dynamic_load(double t, const std::array<double, 2>& x,
                                     const std::array<double, 2>& v) const override {
    const FingerDynamicsTerms<double> d = finger_dynamics_terms(
        rig_.finger->geometry, x[0], x[1], v[0], v[1], damping_[0], damping_[1]);
    const std::array<double, 2> w = external(t, x);
    return {w[0] - d.g1 - d.B1, w[1] - d.g2 - d.B2};  // 4.4
  }

  std::array<double, 2> damping_{0, 0};
};

// ------------------------------------------------------------------------------- beam, frame

/// One SMA-PP beam: 2D thermal FEM of the cross-section (5.28) and the moment balance 5.33.
struct BeamUnit {
  std::unique_ptr<CrossSectionThermal> fem;
  std::array<EmbeddedWire, 2> wires;  // top, bottom
  double psi_per_m = 0;
};

class BeamPlant final : public Plant {
 public:
  BeamPlant(const Rig& rig, bool apply_mismatch) : rig_(rig), mismatch_(apply_mismatch) {
    const int n = rig.type == RigType::frame ? 4 : 1;
    for (int b = 0; b < n; ++b) {
      const std::string id = n == 1 ? "" : std::to_string(b + 1);
      channels_.push_back({n == 1 ? "beam" : "beam" + id, true, {2 * b}, {2 * b + 1}, b, 1.0});
      outputs_.push_back({"curvature" + id, "per_m", 1.0});
      const std::string pre = n == 1 ? "" : "b" + id + "_";
      wire_names_.push_back(pre + "top");
      wire_names_.push_back(pre + "bottom");
    }
    beams_.resize(n);
    const BeamParameters& bp = *rig.beam;
    BeamThermalProperties th = bp.thermal;
    th.ambient_C = rig.ambient_C + (mismatch_ ? rig.mismatch.ambient_offset_K : 0.0);
    th.heat_transfer_W_per_m2K *= mismatch_ ? rig.mismatch.heat_transfer_scale : 1.0;
    for (BeamUnit& u : beams_) {
      u.fem = std::make_unique<CrossSectionThermal>(bp.section, th, bp.mesh_refinement,
                                                    bp.thermal_step_s);
    }
    bending_stiffness_N_m2_ = bp.matrix_modulus_Pa * bp.section.width_m *
                              std::pow(bp.section.thickness_m, 3) / 12.0;  // D J
    reset();
  }

  void reset() override {
    std::mt19937_64 rng(rig_.mismatch.seed);
    const BeamParameters& bp = *rig_.beam;
    const double ambient = rig_.ambient_C + (mismatch_ ? rig_.mismatch.ambient_offset_K : 0.0);
    for (BeamUnit& u : beams_) {
      u.fem->reset(ambient);  // 5.24
      u.psi_per_m = 0;
      for (EmbeddedWire& w : u.wires) {
        const PlantWireDraw d = draw_wire(rig_, mismatch_, rng);
        w.material = d.material_for(rig_);
        w.geometry = {1.0, bp.section.wire_area_m2()};  // strains only; l_ref cancels
        w.state = prestrained_state(w.material, rig_.prestrain, ambient, d.prestrain_offset,
                                    &w.prestrain);
        w.state.theta_C = ambient;
        w.last = {};
        w.last.strain = w.prestrain;
        w.last.state = w.state;
      }
    }
    time_s_ = 0;
    pending_s_ = 0;
  }

  void advance(std::span<const double> currents_A, double dt_s) override {
    assert(currents_A.size() == beams_.size());
    const double h = rig_.beam->thermal_step_s;
    pending_s_ += dt_s;
    while (pending_s_ >= h * (1.0 - 1e-9)) {
      for (std::size_t b = 0; b < beams_.size(); ++b) {
        BeamUnit& u = beams_[b];
        const double I = currents_A[b];
        u.fem->step(I > 0 ? I : 0.0, I < 0 ? -I : 0.0);  // 5.28; the sign picks the side
        u.wires[0].state.theta_C = u.fem->wire_temperature_C(BeamSide::top);
        u.wires[1].state.theta_C = u.fem->wire_temperature_C(BeamSide::bottom);
        solve_curvature(u);
      }
      pending_s_ -= h;
      time_s_ += h;
    }
  }

  void outputs_si(std::span<double> y) const override {
    for (std::size_t b = 0; b < beams_.size(); ++b) y[b] = beams_[b].psi_per_m;
  }

  void wire_reports(std::span<WireReport> out) const override {
    for (std::size_t b = 0; b < beams_.size(); ++b) {
      for (int s = 0; s < 2; ++s) out[2 * b + s] = beams_[b].wires[s].report();
    }
  }

  const BeamUnit& unit(int b) const { return beams_[b]; }

 private:
  /// Moment balance 5.33, D J Psi = 2 d (f_t - f_b): the residual grows monotonically with
  /// Psi (the top wire shortens, the bottom one stretches), so a bracketed Newton step
  /// (bisection when Newton leaves the bracket) converges at the kinks of the hysteresis too.
  void solve_curvature(BeamUnit& u) {
    const double d = rig_.beam->section.wire_offset_m;
    const auto residual = [&](double psi, EmbeddedWire::Evaluation* et,
                              EmbeddedWire::Evaluation* eb) {
      *et = u.wires[0].evaluate(psi, -d);
      *eb = u.wires[1].evaluate(psi, d);
      return bending_stiffness_N_m2_ * psi - 2.0 * d * (et->force_N - eb->force_N);
    };
    EmbeddedWire::Evaluation et, eb;
    double lo = -50.0, hi = 50.0;  // 1/m; |d Psi| < 3.5 % strain
    double psi = u.psi_per_m;
    double r = residual(psi, &et, &eb);
    for (int it = 0; it < 100; ++it) {
      if (std::abs(r) < 1e-13) break;
      if (r > 0) hi = psi; else lo = psi;
      // dr/dPsi = D J + 2 d^2 (k_t + k_b), k = dF/de de/dPsi-scale: numerical secant on the side
      const double dpsi = 1e-7;
      EmbeddedWire::Evaluation et2, eb2;
      const double r2 = residual(psi + dpsi, &et2, &eb2);
      const double slope = (r2 - r) / dpsi;
      double next = slope > 0 ? psi - r / slope : 0.5 * (lo + hi);
      if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
      if (std::abs(next - psi) < 1e-15) break;
      psi = next;
      r = residual(psi, &et, &eb);
      if (hi - lo < 1e-14) break;
    }
    u.psi_per_m = psi;
    u.wires[0].commit(et);
    u.wires[1].commit(eb);
  }

  Rig rig_;
  bool mismatch_ = false;
  std::vector<BeamUnit> beams_;
  double bending_stiffness_N_m2_ = 0;
  double pending_s_ = 0;
};

}  // namespace

// ---------------------------------------------------------------------------------------------

EmbeddedWire::Evaluation EmbeddedWire::evaluate(double psi_per_m, double offset_m) const {
  // the wire follows the matrix fibre at its offset: stretch sqrt(1 + 2 e0) (1 - offset Psi)
  // with offset -d for the top wire (upward curvature shortens the top fibre) and +d below
  Evaluation ev;
  ev.strain = embedded_wire_strain(prestrain, offset_m, psi_per_m);
  const DriverResult<double> r = stress_from_strain(material.coeffs, state, ev.strain, state.theta_C);
  ev.state = r.state;
  ev.stress_Pa = r.stress_Pa;
  ev.force_N = force_from_strain_stress(ev.strain, r.stress_Pa, geometry);  // 2.36
  return ev;
}

double embedded_wire_strain(double prestrain, double offset_m, double psi_per_m) {
  const double stretch = std::sqrt(1.0 + 2.0 * prestrain) * (1.0 + offset_m * psi_per_m);
  return 0.5 * (stretch * stretch - 1.0);  // 2.19
}

PlantWireDraw draw_wire(const Rig& rig, bool apply, std::mt19937_64& rng) {
  PlantWireDraw d;
  if (!apply) return d;
  const Mismatch& mm = rig.mismatch;
  std::normal_distribution<double> n01(0.0, 1.0);
  // always draw four numbers so the sequence per wire does not depend on which sigmas are set
  const double z_tau = n01(rng), z_c = n01(rng), z_p = n01(rng), z_e = n01(rng);
  d.tau_scale = mm.tau_scale * (1.0 + mm.tau_rel_sigma * z_tau);
  d.c_scale = mm.c_scale * (1.0 + mm.c_rel_sigma * z_c);
  d.stress_offset_MPa = mm.transformation_stress_offset_MPa + mm.transformation_stress_sigma_MPa * z_p;
  d.prestrain_offset = mm.prestrain_offset + mm.prestrain_sigma * z_e;
  return d;
}

Rig with_mismatch_folded_in(const Rig& rig) {
  const Mismatch& mm = rig.mismatch;
  if (mm.tau_rel_sigma != 0 || mm.c_rel_sigma != 0 || mm.transformation_stress_sigma_MPa != 0 ||
      mm.prestrain_sigma != 0 || mm.prestrain_offset != 0) {
    throw RigError(rig.source + ": mismatch: only a mismatch without random parts (*_sigma) and without "
                   "prestrain_offset can be folded into the model; rig '" + rig.name + "' has them");
  }
  Rig out = rig;
  // as draw_wire / make_free_wire / the plants' reset() apply it
  out.material = shifted_transformation_stresses(rig.material, mm.transformation_stress_offset_MPa, rig.ambient_C);
  out.wire.tau_s *= mm.tau_scale;
  out.wire.c_K_per_A2 *= mm.c_scale;
  out.ambient_C += mm.ambient_offset_K;
  if (out.beam) out.beam->thermal.heat_transfer_W_per_m2K *= mm.heat_transfer_scale;
  out.mismatch = Mismatch{};
  out.mismatch.seed = mm.seed;
  return out;
}

Material PlantWireDraw::material_for(const Rig& rig) const {
  return shifted_transformation_stresses(rig.material, stress_offset_MPa, rig.ambient_C);
}

FreeWire make_free_wire(const Rig& rig, const WireParameters& wp, const PlantWireDraw& d,
                        double ambient_C) {
  FreeWire fw;
  fw.material = d.material_for(rig);
  fw.geometry = {wp.l_ref_m, wp.area_m2};
  fw.thermal.tau_s = wp.tau_s * d.tau_scale;
  fw.thermal.c_K_per_A2 = wp.c_K_per_A2 * d.c_scale;
  fw.thermal.ambient_C = ambient_C;
  return fw;
}

std::unique_ptr<Plant> make_plant(const Rig& rig, bool apply_mismatch) {
  switch (rig.type) {
    case RigType::mass:
    case RigType::bias_spring:
    case RigType::differential:
      return std::make_unique<TranslationalPlant>(rig, apply_mismatch);
    case RigType::finger:
      return std::make_unique<FingerPlant>(rig, apply_mismatch);
    case RigType::beam:
    case RigType::frame:
      return std::make_unique<BeamPlant>(rig, apply_mismatch);
  }
  throw RigError("unknown rig type");
}

namespace {
// a flag, not dynamic_cast: static_load is called in the Ipopt NLP's innermost loop
const WirePlant& wire_plant(const Plant& plant, const char* what) {
  if (!plant.is_wire_driven()) throw std::invalid_argument(std::string(what) + ": only for wire-driven rigs (not the beam)");
  return static_cast<const WirePlant&>(plant);
}
}  // namespace

double restoring_stiffness(const Plant& plant, int dof, double dq_sign, double step) {
  return wire_plant(plant, "restoring_stiffness").restoring_stiffness(dof, dq_sign, step);
}

double generalized_inertia(const Plant& plant, int dof) {
  const std::array<double, 3> M = wire_plant(plant, "generalized_inertia").inertia_now();
  return dof == 0 ? M[0] : M[2];
}

std::vector<FreeWireInfo> free_wires(const Plant& plant) {
  return wire_plant(plant, "free_wires").wire_info();
}

std::array<double, 2> static_load(const Plant& plant, double t_s, const std::array<double, 2>& x) {
  return wire_plant(plant, "static_load").static_load_at(t_s, x);
}

std::array<double, 2> motion_load(const Plant& plant, double t_s, const std::array<double, 2>& x,
                                  const std::array<double, 2>& v, const std::array<double, 2>& a) {
  return wire_plant(plant, "motion_load").motion_load_at(t_s, x, v, a);
}

std::array<double, 2> positions(const Plant& plant) {
  return wire_plant(plant, "positions").position();
}

}  // namespace smactl::models
