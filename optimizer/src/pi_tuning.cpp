#include <smactl/optimizer/pi_tuning.hpp>
#include <smactl/trajectories/tracking.hpp>

#include <smactl/models/plant.hpp>
#include <smactl/models/virtual_rig.hpp>

#include <nlopt.hpp>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>

namespace smactl::optimizer {

namespace {

namespace md = smactl::models;
namespace rt = smactl::runtime;
namespace tr = smactl::trajectories;

double preparation_of(const tr::Schedule& s) {
  return tr::preparation_of(s.metadata, s.source);
}

/// Constraint value <= 0 when the margin holds: log(min) - log(gm), scaled phase shortfall.
double gain_margin_violation(double gm, double min_gm) {
  if (std::isnan(gm) || gm <= 0) return 10.0;
  if (std::isinf(gm)) return -10.0;
  return std::log(min_gm) - std::log(gm);
}
double phase_margin_violation(double pm_deg, double min_pm_deg) {
  if (std::isnan(pm_deg)) return 10.0;
  if (std::isinf(pm_deg)) return pm_deg > 0 ? -10.0 : 10.0;
  return (min_pm_deg - pm_deg) * M_PI / 180.0;
}

const char* nlopt_result_name(nlopt::result r) {
  switch (r) {
    case nlopt::SUCCESS:
      return "success";
    case nlopt::STOPVAL_REACHED:
      return "stopval reached";
    case nlopt::FTOL_REACHED:
      return "ftol reached";
    case nlopt::XTOL_REACHED:
      return "xtol reached (converged)";
    case nlopt::MAXEVAL_REACHED:
      return "evaluation budget used";
    case nlopt::MAXTIME_REACHED:
      return "time limit";
    default:
      return "stopped";
  }
}

}  // namespace

std::vector<double> simulated_tracking_rms(const md::Rig& rig,
                                           const std::vector<tr::Schedule>& schedules,
                                           rt::ControllerMode mode,
                                           const std::vector<md::PiGains>& gains) {
  std::vector<double> out;
  out.reserve(schedules.size());
  for (const tr::Schedule& s : schedules) {
    md::VirtualRig vr(rig);  // fresh: the same seeded mismatch and noise every time
    std::vector<rt::PiConfig> cfg = rt::pi_configs(vr);
    if (gains.size() != cfg.size()) {
      throw std::invalid_argument("simulated_tracking_rms: " + std::to_string(gains.size()) +
                                  " gains for rig '" + rig.name + "' with " +
                                  std::to_string(cfg.size()) + " channels");
    }
    for (std::size_t c = 0; c < cfg.size(); ++c) {
      cfg[c].kp = gains[c].kp;
      cfg[c].ti_s = gains[c].ti_s;
    }
    const rt::ClosedLoopResult r = rt::run_schedule(vr, s, mode, cfg);
    out.push_back(rt::tracking_rms_after(r.log, vr.outputs(), preparation_of(s)));
  }
  return out;
}

SimulationTuningResult tune_by_simulation(const md::Rig& rig, const SimulationTuningOptions& o) {
  if (o.schedules.empty()) throw std::invalid_argument("tune by simulation: no test schedules");
  if (!(o.min_gain_margin > 0) || !std::isfinite(o.min_gain_margin)) {
    throw std::invalid_argument("tune by simulation: min_gain_margin must be a positive factor");
  }
  if (!(o.min_phase_margin_deg > -180 && o.min_phase_margin_deg < 180)) {
    throw std::invalid_argument("tune by simulation: min_phase_margin_deg must be in (-180, 180)");
  }
  if (o.max_evaluations < 1) {
    throw std::invalid_argument("tune by simulation: max_evaluations must be >= 1");
  }

  if (rig.amplifier == md::Amplifier::per_wire) {
    // its two channels share one PI (the runtime's pair, docs/runtime.md) and the gains of the
    // single amplifier; the simulation study tunes per channel
    throw std::invalid_argument("tune by simulation: rig '" + rig.name +
                                "' has one amplifier per wire, whose pair shares one PI with the single amplifier's "
                                "gains: tune the rig with 'amplifier: single' and copy its pi.pair to pi.wire1");
  }
  SimulationTuningResult res;
  res.optimiser = "NLopt LN_COBYLA";
  const std::unique_ptr<md::Plant> plant = md::make_plant(rig, false);
  const std::size_t n_ch = plant->channels().size();
  for (const md::ChannelInfo& c : plant->channels()) res.channels.push_back(c.name);

  // start point, bounds and the linearised models of the constraints
  res.constrained = rig.type != md::RigType::beam && rig.type != md::RigType::frame;
  std::vector<LinearChannel> linear;
  std::vector<double> lower, upper, x0;
  if (res.constrained) {
    linear = linearised_channels(rig, o.linear);
    if (linear.size() != n_ch) {
      throw std::logic_error("tune by simulation: linearised channels do not match the rig's");
    }
    for (std::size_t c = 0; c < n_ch; ++c) {
      if (linear[c].name != res.channels[c]) {
        throw std::logic_error("tune by simulation: channel '" + linear[c].name + "' is not '" +
                               res.channels[c] + "'");
      }
      const ChannelTuning t = tune_gain_margin(linear[c], o.min_gain_margin);
      if (!std::isfinite(t.chosen.kp) || !(t.chosen.kp > 0)) {
        throw std::invalid_argument("tune by simulation: channel '" + linear[c].name +
                                    "' has no finite gain-margin gain to start from");
      }
      res.start_gains.push_back(t.chosen);
      res.kp_keys.push_back(linear[c].kp_key);
    }
  } else {
    res.start_gains = rig.pi;
    res.kp_keys.assign(n_ch, "kp_A2_m");
  }
  for (std::size_t c = 0; c < n_ch; ++c) {
    const md::PiGains& g = res.start_gains[c];
    x0.push_back(std::log(g.kp));
    x0.push_back(std::log(g.ti_s));
    lower.push_back(std::log(g.kp / 30.0));
    upper.push_back(std::log(g.kp * 30.0));
    if (res.constrained) {
      lower.push_back(std::log(0.25));
      upper.push_back(std::log(40.0));
    } else {
      lower.push_back(std::log(g.ti_s / 30.0));
      upper.push_back(std::log(g.ti_s * 30.0));
    }
  }
  const std::size_t n = x0.size();
  for (std::size_t i = 0; i < n; ++i) x0[i] = std::clamp(x0[i], lower[i], upper[i]);

  const auto gains_of = [&](const std::vector<double>& x) {
    std::vector<md::PiGains> g(n_ch);
    for (std::size_t c = 0; c < n_ch; ++c) {
      g[c].kp = std::exp(std::clamp(x[2 * c], lower[2 * c], upper[2 * c]));
      g[c].ti_s = std::exp(std::clamp(x[2 * c + 1], lower[2 * c + 1], upper[2 * c + 1]));
    }
    return g;
  };
  const auto margins_of = [&](const std::vector<md::PiGains>& g) {
    std::vector<ChannelMargins> m;
    for (std::size_t c = 0; c < linear.size(); ++c) {
      m.push_back({linear[c].name, analyse_loop(linear[c].elastic, g[c]),
                   analyse_loop(linear[c].transformation, g[c])});
    }
    return m;
  };

  // Every point is evaluated once (COBYLA asks for the objective and then each constraint at
  // the same x): margins and simulation cached by x.
  struct Eval {
    std::vector<double> constraints;  ///< <= 0 when satisfied
    bool feasible = true;
    double max_violation = 0;
    bool simulated = false;
    std::vector<double> schedule_rms;
    double objective = 0;
  };
  std::map<std::vector<double>, Eval> cache;
  const auto constraints_at = [&](const std::vector<double>& x) -> Eval& {
    auto it = cache.find(x);
    if (it != cache.end()) return it->second;
    Eval e;
    const std::vector<md::PiGains> g = gains_of(x);
    for (const ChannelMargins& m : margins_of(g)) {
      for (const LoopAnalysis* a : {&m.transformation, &m.elastic}) {
        e.constraints.push_back(gain_margin_violation(a->margins.gain_margin, o.min_gain_margin));
        e.constraints.push_back(
            phase_margin_violation(a->margins.phase_margin_deg, o.min_phase_margin_deg));
        // the tolerance of the start's gain-margin bisection (relative 1e-14), with room
        const bool ok = a->margins.gain_margin >= o.min_gain_margin * (1.0 - 1e-9) &&
                        a->margins.phase_margin_deg >= o.min_phase_margin_deg - 1e-9;
        e.feasible = e.feasible && ok;
      }
    }
    for (double v : e.constraints) e.max_violation = std::max(e.max_violation, v);
    return cache.emplace(x, std::move(e)).first->second;
  };

  std::vector<double> best_x = x0, least_bad_x = x0;
  bool have_feasible = false;
  double best_f = std::numeric_limits<double>::infinity();
  double least_violation = std::numeric_limits<double>::infinity();
  const auto evaluate = [&](const std::vector<double>& x) -> Eval& {
    Eval& e = constraints_at(x);
    if (e.simulated) return e;
    const std::vector<md::PiGains> g = gains_of(x);
    e.schedule_rms = simulated_tracking_rms(rig, o.schedules, o.mode, g);
    e.objective = 0;
    for (double v : e.schedule_rms) e.objective += v;
    if (!std::isfinite(e.objective)) e.objective = 1e30;
    e.simulated = true;
    ++res.evaluations;
    if (e.feasible && e.objective < best_f) {
      best_f = e.objective;
      best_x = x;
      have_feasible = true;
    }
    if (!have_feasible && e.max_violation < least_violation) {
      least_violation = e.max_violation;
      least_bad_x = x;
    }
    if (o.progress) o.progress({res.evaluations, g, e.objective, e.feasible});
    return e;
  };

  // the start
  const Eval& start = evaluate(x0);
  res.start_feasible = start.feasible;
  res.rms_before = start.objective;
  res.schedule_rms_before = start.schedule_rms;
  if (res.constrained) res.start_margins = margins_of(res.start_gains);

  if (o.max_evaluations > 1) {
    using Fn = std::function<double(const std::vector<double>&)>;
    const auto call = [](unsigned m, const double* x, double*, void* data) -> double {
      return (*static_cast<Fn*>(data))(std::vector<double>(x, x + m));
    };
    Fn objective = [&](const std::vector<double>& x) { return evaluate(x).objective; };
    std::vector<Fn> constraints;
    nlopt::opt opt(nlopt::LN_COBYLA, static_cast<unsigned>(n));
    opt.set_min_objective(call, &objective);
    if (res.constrained) {
      const std::size_t n_con = cache.at(x0).constraints.size();
      for (std::size_t i = 0; i < n_con; ++i) {
        constraints.push_back(
            [&, i](const std::vector<double>& x) { return constraints_at(x).constraints[i]; });
      }
      for (Fn& c : constraints) opt.add_inequality_constraint(call, &c, 0.0);
    }
    opt.set_lower_bounds(lower);
    opt.set_upper_bounds(upper);
    // the start is evaluated already (cached): COBYLA's first call costs no simulation
    opt.set_maxeval(o.max_evaluations);
    opt.set_xtol_abs(1e-3);  // log units: 0.1 % in a gain
    opt.set_initial_step(std::vector<double>(n, 0.5));
    std::vector<double> x = x0;
    double f = 0;
    try {
      res.stop_reason = nlopt_result_name(opt.optimize(x, f));
    } catch (const std::exception& e) {
      res.stop_reason = std::string("NLopt stopped: ") + e.what();
    }
  } else {
    res.stop_reason = "evaluation budget used (start only)";
  }

  const std::vector<double>& xr = have_feasible ? best_x : least_bad_x;
  const Eval& r = cache.at(xr);
  res.gains = gains_of(xr);
  res.rms_after = r.objective;
  res.schedule_rms_after = r.schedule_rms;
  if (res.constrained) res.margins = margins_of(res.gains);
  return res;
}

// ---------------------------------------------------------------------------------------------
// Test motions


std::vector<NamedMotion> default_test_motions(const md::Rig& rig) {
  const auto plant = md::make_plant(rig, false);
  const double rate = rig.sample_rate_Hz;
  std::vector<NamedMotion> out;
  const auto add = [&](const std::string& name, const tr::Trajectory& t) {
    out.push_back({name, desired_motion_from_trajectory(rig, t)});
  };
  switch (rig.type) {
    case md::RigType::mass:
    case md::RigType::bias_spring:
    case md::RigType::differential: {
      const md::OutputInfo& q = plant->outputs().at(0);
      const double rest_file = rest_outputs_si(rig).at(0) * q.file_per_si;
      tr::WaveParameters p;
      p.amplitude = 1.5;  // mm
      p.period_s = 10.0;
      // mass and bias spring rest fully martensitic: the motion lies above (shorter wire)
      p.offset = rig.type == md::RigType::differential ? rest_file : rest_file - 2.0;
      const double duration_s = 3 * p.period_s;
      const std::string col = q.name + "_" + q.file_unit;
      add("sinusoid", tr::sample(tr::sinusoid(p), duration_s, rate, col));
      add("sawtooth", tr::sample(tr::sawtooth(p), duration_s, rate, col));
      break;
    }
    case md::RigType::finger: {
      tr::TipCircle c;
      c.period_s = 60.0;
      add("circle", tr::finger_circle(c, c.period_s, rate, rig.finger->geometry));
      break;
    }
    case md::RigType::beam: {
      const md::OutputInfo& k = plant->outputs().at(0);
      tr::WaveParameters p;
      p.amplitude = 0.2;  // 1/m
      p.period_s = 10.0;
      add("sinusoid",
          tr::sample(tr::sinusoid(p), 3 * p.period_s, rate, k.name + "_" + k.file_unit));
      break;
    }
    case md::RigType::frame: {
      tr::WaveParameters p;
      p.amplitude = 0.2;
      p.period_s = 10.0;
      add("sphere",
          tr::frame_trajectory(tr::FrameShape::sphere, tr::sinusoid(p), 2 * p.period_s, rate));
      break;
    }
  }
  return out;
}

std::vector<tr::Schedule> test_schedules(const md::Rig& rig,
                                         const std::vector<NamedMotion>& motions) {
  std::vector<tr::Schedule> out;
  for (const NamedMotion& m : motions) {
    InverseResult r = inverse_schedule(rig, m.motion);
    r.schedule.metadata["trajectory"] = m.name;
    r.schedule.metadata["preparation_s"] = tr::format_number(r.preparation_s);
    if (r.schedule.source.empty()) r.schedule.source = m.name;
    out.push_back(std::move(r.schedule));
  }
  return out;
}

}  // namespace smactl::optimizer
