#include <smactl/models/beam_thermal.hpp>
#include <smactl/models/plant.hpp>
#include <smactl/optimizer/inverse_model.hpp>
#include <smactl/trajectories/csv.hpp>
#include <smactl/trajectories/trajectory.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>

namespace smactl::optimizer {

namespace md = smactl::models;
namespace tr = smactl::trajectories;

namespace {

std::vector<double> plant_outputs(const md::Plant& p) {
  std::vector<double> y(p.outputs().size());
  p.outputs_si(y);
  return y;
}

/// The motion with a preparation segment in front when it does not start at rest: a cosine
/// blend from the rest outputs to the first desired values, then a hold (docs/schedules.md).
DesiredMotion with_preparation(const DesiredMotion& m, const std::vector<double>& rest,
                               const InverseOptions& o, double dt, double& prep_s) {
  prep_s = 0;
  bool needed = false;
  for (std::size_t i = 0; i < rest.size(); ++i) {
    double lo = m.outputs_si[i][0], hi = lo;
    for (double v : m.outputs_si[i]) {
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
    const double scale = std::max(hi - lo, std::abs(rest[i]) * 1e-3 + 1e-12);
    if (std::abs(m.outputs_si[i][0] - rest[i]) > 1e-3 * scale) needed = true;
  }
  if (!needed || o.preparation_s <= 0) return m;
  const int n_move = static_cast<int>(std::round(o.preparation_s / dt));
  const int n_hold = static_cast<int>(std::round(o.preparation_hold_s / dt));
  DesiredMotion out;
  out.outputs_si.assign(rest.size(), {});
  const double t0 = m.time_s.front();
  for (int k = 0; k < n_move + n_hold; ++k) {
    out.time_s.push_back(t0 + k * dt);
    const double s = k < n_move ? 0.5 * (1.0 - std::cos(M_PI * k / n_move)) : 1.0;
    for (std::size_t i = 0; i < rest.size(); ++i) {
      out.outputs_si[i].push_back(rest[i] + s * (m.outputs_si[i][0] - rest[i]));
    }
  }
  prep_s = (n_move + n_hold) * dt;
  for (std::size_t k = 0; k < m.time_s.size(); ++k) {
    out.time_s.push_back(t0 + prep_s + (m.time_s[k] - t0));
    for (std::size_t i = 0; i < rest.size(); ++i) out.outputs_si[i].push_back(m.outputs_si[i][k]);
  }
  return out;
}

/// One free wire of the inverse model: its place in the mechanism, its desired state and its
/// predicted temperature.
struct ModelWire {
  md::FreeWireInfo info;
  md::WireState<double> state;
  double theta_C = 0;
};

double wire_length(const ModelWire& w, const std::array<double, 2>& x) {
  return w.info.length0_m + w.info.gain_m[0] * x[0] + w.info.gain_m[1] * x[1];
}

struct PassiveEval {
  md::WireState<double> state;
  double force_N = 0;
};

/// A wire that is not heated: stress from strain at its (cooling) temperature, slack at zero
/// force when shortened below its zero-stress length.
PassiveEval passive(const ModelWire& w, const md::WireState<double>& from, double length_m,
                    double theta_C) {
  const md::BilinearCoefficients<double>& c = w.info.material->coeffs;
  const double e = md::strain_from_length(length_m, w.info.geometry);
  md::DriverResult<double> r = md::stress_from_strain(c, from, e, theta_C);
  PassiveEval out;
  if (r.stress_Pa < 0) {
    out.state = md::strain_from_stress(c, from, 0.0, theta_C).state;
    return out;
  }
  out.state = r.state;
  out.force_N = md::force_from_strain_stress(e, r.stress_Pa, w.info.geometry);
  return out;
}

struct ActiveTry {
  bool feasible = false;
  double u_A2 = 0;
  double theta_d_C = 0;
  md::WireState<double> state;
  md::DriverStatus status = md::DriverStatus::ok;
};

/// The active wire of a channel: the force the statics ask of it at k and k+1 (with the passive
/// wire's force), the desired temperature from strain and stress (the temperature driver, the
/// return mapping of §2.4.3), its rate (2.62/2.63, interpolated 2.65-2.66) and u_ol (2.64).
ActiveTry try_active(const ModelWire& a, const ModelWire* p, int dof, const std::array<double, 2>& x0,
                     const std::array<double, 2>& x1, const std::array<double, 2>& load0,
                     const std::array<double, 2>& load1, double dt, const InverseOptions& o,
                     const md::Material& mat) {
  ActiveTry t;
  double fp0 = 0, fp1 = 0, gp = 0;
  if (p) {
    const PassiveEval now = passive(*p, p->state, wire_length(*p, x0), p->theta_C);
    const double theta_next = p->info.thermal.step(p->theta_C, 0.0, dt);  // cooling (3.19)
    const PassiveEval next = passive(*p, now.state, wire_length(*p, x1), theta_next);
    fp0 = now.force_N;
    fp1 = next.force_N;
    gp = p->info.gain_m[dof];
  }
  const double ga = a.info.gain_m[dof];
  // statics of this degree of freedom: -ga f_a - gp f_p + load = 0
  const double fa0 = (load0[dof] - gp * fp0) / ga, fa1 = (load1[dof] - gp * fp1) / ga;
  if (fa0 < 0) return t;  // the wire would have to push
  const double l0 = wire_length(a, x0), l1 = wire_length(a, x1);
  const double e0 = md::strain_from_length(l0, a.info.geometry);
  const double e1 = md::strain_from_length(l1, a.info.geometry);
  const double p0 = md::stress_from_force(fa0, l0, a.info.geometry);
  const double p1 = md::stress_from_force(std::max(fa1, 0.0), l1, a.info.geometry);
  const md::DriverResult<double> r =
      md::temperature_from_strain_stress(mat.coeffs, a.state, e0, p0, mat.temperature_driver_options());
  t.status = r.status;
  if (r.status == md::DriverStatus::no_solution) return t;
  const double e_dot = (e1 - e0) / dt, p_dot = (p1 - p0) / dt;
  double theta_dot = 0;
  if (o.temperature_rate) {
    // §2.4.3: 2.62 with m fixed; 2.63 only where the state is on a side and that rate's xi_dot
    // carries it on transforming. The branch the driver arrived on is the past sample's motion:
    // at a reversal it would keep 2.63 for one sample too long.
    const double theta_dot_elastic =
        md::rates_for_strain_stress_rates(mat.coeffs, r.state, md::Branch::elastic, e_dot, p_dot)
            .theta_dot_K_per_s;
    const md::Branch rate_branch = md::branch_for_rates(mat.coeffs, r.state, e_dot, theta_dot_elastic);
    theta_dot = o.interpolate
                    ? md::interpolated_temperature_rate(mat.coeffs, r.state, rate_branch, e_dot, p_dot)
                    : md::rates_for_strain_stress_rates(mat.coeffs, r.state, rate_branch, e_dot, p_dot)
                          .theta_dot_K_per_s;
  }
  const md::LumpedThermal& th = a.info.thermal;
  if (o.temperature_rate) {
    // 2.64 discretised exactly under zero-order hold: the input that takes the model wire from
    // its predicted temperature now to theta_d + theta_dot_d dt at the next sample
    t.u_A2 = th.squared_current_for_step(a.theta_C, r.state.theta_C + theta_dot * dt, dt);
  } else {
    t.u_A2 = (r.state.theta_C - th.ambient_C) / th.c_K_per_A2;  // quasi-static 3.10
  }
  t.theta_d_C = r.state.theta_C;
  t.state = r.state;
  t.feasible = true;
  return t;
}

void count(std::map<std::string, int>& m, md::DriverStatus s) { ++m[md::to_string(s)]; }

/// Mass, bias spring, differential pair and finger: every channel drives a degree of freedom
/// through one wire or a pair (§3.2-§3.4, §4.5.1).
InverseResult inverse_wire_rig(const md::Rig& rig, const DesiredMotion& m, const InverseOptions& o,
                               std::vector<double>& current_out_flat) {
  (void)current_out_flat;
  InverseResult res;
  const auto plant = md::make_plant(rig, false);
  const std::vector<md::FreeWireInfo> info = md::free_wires(*plant);
  std::vector<ModelWire> wires;
  for (const md::FreeWireInfo& i : info) wires.push_back({i, i.state, i.state.theta_C});
  const std::vector<md::ChannelInfo>& channels = plant->channels();
  const double dt = 1.0 / rig.sample_rate_Hz;
  const double u_max = rig.limits.max_current_A * rig.limits.max_current_A;
  const std::size_t n = m.time_s.size();
  res.schedule.channels.clear();
  for (const md::ChannelInfo& c : channels) res.schedule.channels.push_back(c.name);
  res.schedule.current_A.assign(channels.size(), std::vector<double>(n, 0.0));
  res.desired_temperature_C.assign(wires.size(), std::vector<double>(n, 0.0));
  res.wire_names = plant->wire_names();
  const auto x_at = [&](std::size_t k) {
    std::array<double, 2> x{0, 0};
    for (std::size_t i = 0; i < m.outputs_si.size() && i < 2; ++i) x[i] = m.outputs_si[i][std::min(k, n - 1)];
    return x;
  };
  std::vector<double> wire_current(wires.size(), 0.0);
  for (std::size_t k = 0; k < n; ++k) {
    const std::array<double, 2> x0 = x_at(k), x1 = x_at(k + 1);
    const std::array<double, 2> load0 = md::static_load(*plant, m.time_s[k], x0);
    const std::array<double, 2> load1 = md::static_load(*plant, m.time_s[k] + dt, x1);
    std::fill(wire_current.begin(), wire_current.end(), 0.0);
    for (std::size_t c = 0; c < channels.size(); ++c) {
      const md::ChannelInfo& ch = channels[c];
      const int dof = ch.output;
      const int pos = ch.positive_wires.at(0);
      const int neg = ch.negative_wires.empty() ? -1 : ch.negative_wires.at(0);
      // §3.4.2: first assume wire 1 active; if its u_ol < 0, wire 2; if that fails too, zero
      ActiveTry chosen;
      int active = -1;
      double sign = 1;
      const ActiveTry t1 = try_active(wires[pos], neg >= 0 ? &wires[neg] : nullptr, dof, x0, x1,
                                      load0, load1, dt, o, *wires[pos].info.material);
      count(res.driver_statuses, t1.status);
      if (t1.feasible && (t1.u_A2 >= 0 || neg < 0)) {
        chosen = t1;
        active = pos;
      } else if (neg >= 0) {
        ++res.wrong_wire_retries;
        const ActiveTry t2 = try_active(wires[neg], &wires[pos], dof, x0, x1, load0, load1, dt, o,
                                        *wires[neg].info.material);
        count(res.driver_statuses, t2.status);
        if (t2.feasible && t2.u_A2 >= 0) {
          chosen = t2;
          active = neg;
          sign = -1;
        } else {
          ++res.zeroed_samples;
        }
      }
      double u = 0;
      if (active >= 0) {
        // limits: I_max, and the model wire must not pass limits.max_temperature_C next sample
        const ModelWire& aw = wires[active];
        const double u_hot = std::max(
            0.0, aw.info.thermal.squared_current_for_step(aw.theta_C, rig.limits.max_temperature_C, dt));
        const double hi = std::min(u_max, u_hot);
        u = chosen.u_A2;
        if (u < 0 || u > hi) ++res.clamped_samples;
        u = std::clamp(u, 0.0, hi);
      }
      const double I = sign * std::sqrt(u);
      res.schedule.current_A[c][k] = I;
      // advance the model: the active wire takes its desired state, the other one cools
      for (int w : {pos, neg}) {
        if (w < 0) continue;
        ModelWire& mw = wires[w];
        if (w == active) {
          mw.state = chosen.state;
          wire_current[w] = std::abs(I);
          res.desired_temperature_C[w][k] = chosen.theta_d_C;
        } else {
          mw.state = passive(mw, mw.state, wire_length(mw, x0), mw.theta_C).state;
          res.desired_temperature_C[w][k] = mw.theta_C;
        }
      }
    }
    // the model wires' temperatures at k+1: the ZOH response to what is applied (2.39)
    for (std::size_t w = 0; w < wires.size(); ++w) {
      wires[w].theta_C = wires[w].info.thermal.step(wires[w].theta_C, wire_current[w], dt);
    }
  }
  return res;
}

/// The beam and the frame (§5.4): per increment, the secant iteration 5.34 on u until the
/// moment balance 5.33 holds at the desired curvature, with wire temperatures from the FEM
/// (linear: the wires' next temperatures are affine in I_top^2 and I_bottom^2).
InverseResult inverse_beam_rig(const md::Rig& rig, const DesiredMotion& m) {
  InverseResult res;
  const md::BeamParameters& bp = *rig.beam;
  const auto plant = md::make_plant(rig, false);
  const int n_beams = static_cast<int>(plant->outputs().size());
  const double dt = 1.0 / rig.sample_rate_Hz;
  const int sub = static_cast<int>(std::round(dt / bp.thermal_step_s));
  const double u_max = rig.limits.max_current_A * rig.limits.max_current_A;
  const double d = bp.section.wire_offset_m;
  const double DJ = bp.matrix_modulus_Pa * bp.section.width_m * std::pow(bp.section.thickness_m, 3) / 12.0;
  const md::Material& mat = rig.material;
  const std::size_t n = m.time_s.size();
  for (const md::ChannelInfo& c : plant->channels()) res.schedule.channels.push_back(c.name);
  res.schedule.current_A.assign(n_beams, std::vector<double>(n, 0.0));
  res.desired_temperature_C.assign(2 * n_beams, std::vector<double>(n, 0.0));
  res.wire_names = plant->wire_names();
  md::BeamThermalProperties th = bp.thermal;
  th.ambient_C = rig.ambient_C;

  // the wires' temperature after one sample period from rest, per unit I^2 on each side
  md::CrossSectionThermal probe(bp.section, th, bp.mesh_refinement, bp.thermal_step_s);
  double gain[2][2];  // gain[heated side][wire side], K per A^2
  for (int side = 0; side < 2; ++side) {
    probe.reset(th.ambient_C);
    for (int s = 0; s < sub; ++s) probe.step(side == 0 ? 1.0 : 0.0, side == 1 ? 1.0 : 0.0);
    gain[side][0] = probe.wire_temperature_C(md::BeamSide::top) - th.ambient_C;
    gain[side][1] = probe.wire_temperature_C(md::BeamSide::bottom) - th.ambient_C;
  }
  // the currents are held over the sample period: the response to I^2 is linear over it too

  for (int b = 0; b < n_beams; ++b) {
    md::CrossSectionThermal fem(bp.section, th, bp.mesh_refinement, bp.thermal_step_s);
    fem.reset(th.ambient_C);
    double e0 = 0;
    const md::WireState<double> s0 = md::prestrained_state(mat, rig.prestrain, rig.ambient_C, 0.0, &e0);
    md::WireState<double> state[2] = {s0, s0};
    Eigen::VectorXd saved;
    double u_prev = 0;
    for (std::size_t k = 0; k < n; ++k) {
      const double psi = m.outputs_si[b][std::min(k + 1, n - 1)];  // reached at the end of the period
      // free response over the period (no current), then restore
      saved = fem.temperatures_C();
      for (int s = 0; s < sub; ++s) fem.step(0.0, 0.0);
      const double free_t = fem.wire_temperature_C(md::BeamSide::top);
      const double free_b = fem.wire_temperature_C(md::BeamSide::bottom);
      fem.set_temperatures_C(saved);
      const double et = md::embedded_wire_strain(e0, -d, psi), eb = md::embedded_wire_strain(e0, d, psi);
      const auto temps = [&](double u, double& tt, double& tb) {
        const double it2 = std::max(u, 0.0), ib2 = std::max(-u, 0.0);
        tt = free_t + gain[0][0] * it2 + gain[1][0] * ib2;
        tb = free_b + gain[0][1] * it2 + gain[1][1] * ib2;
      };
      md::DriverResult<double> rt, rb;
      const auto residual = [&](double u) {  // 5.33: 2 d (f_t - f_b) - D J Psi
        double tt, tb;
        temps(u, tt, tb);
        rt = md::stress_from_strain(mat.coeffs, state[0], et, tt);
        rb = md::stress_from_strain(mat.coeffs, state[1], eb, tb);
        const md::WireGeometry g{1.0, bp.section.wire_area_m2()};
        return 2.0 * d * (md::force_from_strain_stress(et, rt.stress_Pa, g) -
                          md::force_from_strain_stress(eb, rb.stress_Pa, g)) - DJ * psi;
      };
      // secant iteration 5.34 from the previous increment's input, safeguarded by a bracket
      // (the residual grows with u: heating the top raises f_t, heating the bottom raises f_b)
      // limits: I_max, and neither wire past limits.max_temperature_C at the end of the period
      const double t_max = rig.limits.max_temperature_C;
      // the most I^2 on one side that keeps a wire at or below t_max; a wire the side's current
      // does not warm bounds nothing (the coarsest mesh's FEM cools the far wire by 2e-3 K per A^2
      // over a period, an undershoot of its implicit Euler with a consistent capacity matrix)
      const auto room = [&](double free_C, double gain_K_per_A2) {
        return gain_K_per_A2 > 0 ? (t_max - free_C) / gain_K_per_A2 : std::numeric_limits<double>::infinity();
      };
      const double u_top = std::max(0.0, std::min(room(free_t, gain[0][0]), room(free_b, gain[0][1])));
      const double u_bot = std::max(0.0, std::min(room(free_t, gain[1][0]), room(free_b, gain[1][1])));
      double lo = -std::min(u_max, u_bot), hi = std::min(u_max, u_top);
      double r_lo = residual(lo), r_hi = residual(hi);
      double u = u_prev;
      if (r_lo > 0) {
        u = lo;
        ++res.clamped_samples;
      } else if (r_hi < 0) {
        u = hi;
        ++res.clamped_samples;
      } else {
        double ua = u_prev, ub = std::clamp(u_prev + 0.01 * u_max, lo, hi);
        double ra = residual(ua), rb_ = residual(ub);
        for (int it = 0; it < 60; ++it) {
          if (ra > 0) { hi = std::min(hi, ua); } else { lo = std::max(lo, ua); }
          if (std::abs(ra) < 1e-12 || hi - lo < 1e-14) break;
          double next = rb_ != ra ? ub - rb_ * (ub - ua) / (rb_ - ra) : 0.5 * (lo + hi);
          if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
          ub = ua;
          rb_ = ra;
          ua = next;
          ra = residual(ua);
        }
        u = ua;
      }
      residual(u);  // leaves rt, rb at the chosen input
      const double I = u >= 0 ? std::sqrt(u) : -std::sqrt(-u);
      res.schedule.current_A[b][k] = I;
      for (int s = 0; s < sub; ++s) fem.step(I > 0 ? I : 0.0, I < 0 ? -I : 0.0);
      state[0] = rt.state;
      state[1] = rb.state;
      res.desired_temperature_C[2 * b][k] = rt.state.theta_C;
      res.desired_temperature_C[2 * b + 1][k] = rb.state.theta_C;
      u_prev = u;
    }
  }
  return res;
}

}  // namespace

std::vector<double> rest_outputs_si(const md::Rig& rig) {
  md::Rig model = rig;
  return plant_outputs(*md::make_plant(model, false));
}

InverseResult inverse_schedule(const md::Rig& rig, const DesiredMotion& motion,
                               const InverseOptions& o) {
  const auto plant = md::make_plant(rig, false);
  const std::size_t n_out = plant->outputs().size();
  if (motion.outputs_si.size() != n_out) {
    throw std::invalid_argument("inverse model: rig '" + rig.name + "' has " + std::to_string(n_out) +
                                " outputs, the motion " + std::to_string(motion.outputs_si.size()));
  }
  if (motion.time_s.size() < 2) throw std::invalid_argument("inverse model: the motion needs at least 2 samples");
  const double dt = 1.0 / rig.sample_rate_Hz;
  for (std::size_t k = 1; k < motion.time_s.size(); ++k) {
    if (std::abs(motion.time_s[k] - motion.time_s[k - 1] - dt) > 1e-6 * dt) {
      throw std::invalid_argument("inverse model: the motion must be sampled at the rig's rate (" +
                                  tr::format_number(rig.sample_rate_Hz) + " Hz); sample " +
                                  std::to_string(k) + " is " +
                                  tr::format_number(motion.time_s[k] - motion.time_s[k - 1]) +
                                  " s after the previous one");
    }
  }
  double prep = 0;
  const DesiredMotion m = with_preparation(motion, plant_outputs(*plant), o, dt, prep);
  std::vector<double> unused;
  // per-wire amplifiers: the thesis's inverse model heats one wire at a time (3.15-3.22); its
  // signed current goes to wire 1's amplifier when positive, to wire 2's when negative
  const bool per_wire = rig.amplifier == md::Amplifier::per_wire;
  md::Rig one_amplifier = rig;
  one_amplifier.amplifier = md::Amplifier::single;
  InverseResult res = (rig.type == md::RigType::beam || rig.type == md::RigType::frame)
                          ? inverse_beam_rig(rig, m)
                          : inverse_wire_rig(one_amplifier, m, o, unused);
  res.preparation_s = prep;
  tr::Schedule& s = res.schedule;
  if (per_wire) {  // signed channel c -> unsigned channels 2c (its positive wire), 2c + 1
    const std::vector<std::vector<double>> signed_A = s.current_A;
    s.current_A.assign(2 * signed_A.size(), std::vector<double>(signed_A.at(0).size(), 0.0));
    for (std::size_t c = 0; c < signed_A.size(); ++c) {
      for (std::size_t k = 0; k < signed_A[c].size(); ++k) {
        s.current_A[2 * c + (signed_A[c][k] >= 0 ? 0 : 1)][k] = std::abs(signed_A[c][k]);
      }
    }
    s.channels.clear();
    for (const md::ChannelInfo& c : plant->channels()) s.channels.push_back(c.name);
  }
  s.time_s = m.time_s;
  for (std::size_t i = 0; i < n_out; ++i) {
    const md::OutputInfo& oi = plant->outputs()[i];
    s.ref_columns.push_back(oi.name + "_" + oi.file_unit);
    std::vector<double> v;
    for (double x : m.outputs_si[i]) v.push_back(x * oi.file_per_si);
    s.ref.push_back(v);
  }
  // the model's prediction: the schedule through the plant without mismatch (zero-order hold)
  for (std::size_t i = 0; i < n_out; ++i) {
    s.pred_columns.push_back(plant->outputs()[i].name + "_" + plant->outputs()[i].file_unit);
  }
  for (const std::string& w : plant->wire_names()) s.pred_columns.push_back("temperature_" + w + "_C");
  s.pred.assign(s.pred_columns.size(), {});
  std::vector<double> y(n_out), I(s.channels.size());
  std::vector<md::WireReport> wr(plant->wire_names().size());
  for (std::size_t k = 0; o.predict && k < s.time_s.size(); ++k) {
    plant->outputs_si(y);
    plant->wire_reports(wr);
    for (std::size_t i = 0; i < n_out; ++i) s.pred[i].push_back(y[i] * plant->outputs()[i].file_per_si);
    for (std::size_t w = 0; w < wr.size(); ++w) s.pred[n_out + w].push_back(wr[w].temperature_C);
    for (std::size_t c = 0; c < I.size(); ++c) I[c] = s.current_A[c][k];
    plant->advance(I, dt);
  }
  s.metadata["rig"] = rig.name;
  s.metadata["method"] = o.temperature_rate ? (o.interpolate ? "inverse" : "inverse (no 2.65 interpolation)")
                                            : "inverse (quasi-static, 3.10)";
  s.metadata["sample_rate_Hz"] = tr::format_number(rig.sample_rate_Hz);
  s.metadata["material"] = rig.material.name;
  s.metadata["preparation_s"] = tr::format_number(prep);
  return res;
}

DesiredMotion desired_motion_from_trajectory(const md::Rig& rig, const tr::Trajectory& t) {
  const auto plant = md::make_plant(rig, false);
  DesiredMotion m;
  m.time_s = t.time_s;
  const double dt = t.sample_period_s();
  if (std::abs(dt * rig.sample_rate_Hz - 1.0) > 1e-6) {
    throw std::invalid_argument(t.source + ": the trajectory is sampled every " +
                                tr::format_number(dt) + " s, rig '" + rig.name + "' runs at " +
                                tr::format_number(rig.sample_rate_Hz) +
                                " Hz (write it with `smactl trajectory --rig " + rig.name + "`)");
  }
  for (const md::OutputInfo& o : plant->outputs()) {
    if (auto c = t.find(o.name + "_" + o.file_unit)) {
      std::vector<double> v;
      v.reserve(t.rows());
      for (double x : t.values[*c]) v.push_back(x / o.file_per_si);
      m.outputs_si.push_back(std::move(v));
    }
  }
  if (m.outputs_si.size() == plant->outputs().size()) return m;
  // the finger's tip (x_mm, y_mm) through the inverse of 4.2
  if (rig.type == md::RigType::finger && t.find("x_mm") && t.find("y_mm")) {
    m.outputs_si.assign(2, {});
    const auto& x = t.column("x_mm");
    const auto& y = t.column("y_mm");
    for (std::size_t k = 0; k < t.rows(); ++k) {
      double p1 = 0, p2 = 0;
      if (!tr::finger_joint_angles(rig.finger->geometry, x[k] * 1e-3, y[k] * 1e-3,
                                   tr::ElbowBranch::positive, p1, p2)) {
        throw std::invalid_argument(t.source + ": at time_s " + tr::format_number(t.time_s[k]) +
                                    " the tip (" + tr::format_number(x[k]) + ", " +
                                    tr::format_number(y[k]) + ") mm is out of the finger's reach");
      }
      m.outputs_si[0].push_back(p1);
      m.outputs_si[1].push_back(p2);
    }
    return m;
  }
  std::string want, have;
  for (const md::OutputInfo& o : plant->outputs()) {
    want += (want.empty() ? "" : ", ") + o.name + "_" + o.file_unit;
  }
  for (const auto& c : t.columns) have += (have.empty() ? "" : ", ") + c;
  throw std::invalid_argument(
      t.source + ": rig '" + rig.name + "' needs the trajectory column(s) " + want +
      (rig.type == md::RigType::finger ? " (or x_mm, y_mm)" : "") + "; the file has " + have);
}

}  // namespace smactl::optimizer
