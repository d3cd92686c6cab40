#include <smactl/runtime/closed_loop.hpp>

#include <cmath>
#include <stdexcept>

namespace smactl::runtime {

const char* to_string(ControllerMode m) {
  switch (m) {
    case ControllerMode::open_loop: return "ol";
    case ControllerMode::pi: return "pi";
    case ControllerMode::open_loop_pi: return "ol+pi";
  }
  return "?";
}

ControllerMode parse_controller_mode(const std::string& t) {
  if (t == "ol") return ControllerMode::open_loop;
  if (t == "pi") return ControllerMode::pi;
  if (t == "ol+pi") return ControllerMode::open_loop_pi;
  throw std::invalid_argument("--controller: '" + t + "' is not one of ol, pi, ol+pi");
}

std::vector<PiConfig> pi_configs(const models::VirtualRig& rig) {
  std::vector<PiConfig> out;
  const models::Rig& r = rig.rig();
  for (std::size_t c = 0; c < rig.channels().size(); ++c) {
    const models::ChannelInfo& ch = rig.channels()[c];
    PiConfig p;
    p.kp = r.pi[c].kp;
    p.ti_s = r.pi[c].ti_s;
    p.output_sign = ch.output_sign;
    p.u_max_A2 = r.limits.max_current_A * r.limits.max_current_A;
    p.u_min_A2 = ch.is_signed ? -p.u_max_A2 : 0.0;
    p.dt_s = rig.sample_period_s();
    out.push_back(p);
  }
  return out;
}

ClosedLoopResult run_schedule(models::VirtualRig& rig, const trajectories::Schedule& s,
                              ControllerMode mode, const std::vector<PiConfig>& gains) {
  const std::size_t n_ch = rig.channels().size(), n_out = rig.outputs().size();
  // the schedule's channels, in the rig's order
  std::vector<std::size_t> sched_ch(n_ch);
  for (std::size_t c = 0; c < n_ch; ++c) {
    const std::string& name = rig.channels()[c].name;
    std::size_t found = s.channels.size();
    for (std::size_t i = 0; i < s.channels.size(); ++i) {
      if (s.channels[i] == name || (n_ch == 1 && s.channels.size() == 1)) found = i;
    }
    if (found == s.channels.size()) {
      throw std::invalid_argument(s.source + ": schedule has no current_" + name + "_A column for rig '" +
                                  rig.rig().name + "'");
    }
    sched_ch[c] = found;
  }
  if (s.channels.size() != n_ch) {
    throw std::invalid_argument(s.source + ": schedule has " + std::to_string(s.channels.size()) +
                                " current columns, rig '" + rig.rig().name + "' has " +
                                std::to_string(n_ch) + " channels");
  }
  if (std::abs(s.sample_rate_Hz() - rig.rig().sample_rate_Hz) > 1e-9 * rig.rig().sample_rate_Hz) {
    throw std::invalid_argument(s.source + ": schedule sample rate " + std::to_string(s.sample_rate_Hz()) +
                                " Hz differs from the rig's " + std::to_string(rig.rig().sample_rate_Hz) + " Hz");
  }
  std::vector<std::size_t> ref_col(n_out);
  for (std::size_t o = 0; o < n_out; ++o) {
    const std::string want = rig.outputs()[o].name + "_" + rig.outputs()[o].file_unit;
    std::size_t found = s.ref_columns.size();
    for (std::size_t i = 0; i < s.ref_columns.size(); ++i) {
      if (s.ref_columns[i] == want) found = i;
    }
    if (found == s.ref_columns.size() && mode != ControllerMode::open_loop) {
      throw std::invalid_argument(s.source + ": feedback needs the reference column ref_" + want);
    }
    ref_col[o] = found;
  }

  std::vector<PiController> pi;
  for (const PiConfig& c : gains.empty() ? pi_configs(rig) : gains) pi.emplace_back(c);
  for (PiController& p : pi) p.reset();

  ClosedLoopResult res;
  models::RunLog& log = res.log;
  const std::vector<std::string> base = models::run_log_columns(rig);
  log.columns = {"time_s"};
  for (const models::OutputInfo& o : rig.outputs()) log.columns.push_back("ref_" + o.name + "_" + o.file_unit);
  log.columns.insert(log.columns.end(), base.begin() + 1, base.end());
  for (const models::ChannelInfo& c : rig.channels()) log.columns.push_back("u_ol_" + c.name + "_A2");
  for (const models::ChannelInfo& c : rig.channels()) log.columns.push_back("u_fb_" + c.name + "_A2");

  std::vector<double> y(n_out), command(n_ch), written(n_ch), ref(n_out), u_ol(n_ch), u_fb(n_ch);
  const double dt = rig.sample_period_s();
  double u_max = rig.rig().limits.max_current_A * rig.rig().limits.max_current_A;
  std::vector<double> sq(n_out, 0.0), mx(n_out, 0.0);
  std::vector<double> truth(n_out);
  for (std::size_t k = 0; k < s.rows(); ++k) {
    rig.measure(y);
    for (std::size_t o = 0; o < n_out; ++o) {
      ref[o] = ref_col[o] < s.ref_columns.size() ? s.ref[ref_col[o]][k] / rig.outputs()[o].file_per_si
                                                 : std::nan("");
    }
    for (std::size_t c = 0; c < n_ch; ++c) {
      const models::ChannelInfo& ch = rig.channels()[c];
      u_ol[c] = mode == ControllerMode::pi ? 0.0 : input_from_current(s.current_A[sched_ch[c]][k]);
      double u = 0;
      if (mode == ControllerMode::open_loop) {
        const double lo = ch.is_signed ? -u_max : 0.0;
        u = std::min(std::max(u_ol[c], lo), u_max);
        u_fb[c] = 0;
      } else {
        u = pi[c].update(ref[ch.output], y[ch.output], u_ol[c]);
        u_fb[c] = pi[c].feedback_A2();
      }
      command[c] = current_from_input(u);  // 3.15
      rig.da_output(static_cast<int>(c), command[c], written[c]);
    }
    // row: time, ref, then the run-log layout, then u_ol, u_fb
    models::RunLog row_log;
    models::append_log_row(rig, s.time_s[k], written, row_log);
    std::vector<double> row = {s.time_s[k]};
    for (std::size_t o = 0; o < n_out; ++o) {
      row.push_back(ref_col[o] < s.ref_columns.size() ? s.ref[ref_col[o]][k] : std::nan(""));
    }
    row.insert(row.end(), row_log.rows[0].begin() + 1, row_log.rows[0].end());
    row.insert(row.end(), u_ol.begin(), u_ol.end());
    row.insert(row.end(), u_fb.begin(), u_fb.end());
    log.rows.push_back(std::move(row));
    rig.plant().outputs_si(truth);
    for (std::size_t o = 0; o < n_out; ++o) {
      if (std::isnan(ref[o])) continue;
      const double e = (ref[o] - truth[o]) * rig.outputs()[o].file_per_si;
      sq[o] += e * e;
      mx[o] = std::max(mx[o], std::abs(e));
    }
    if (k + 1 < s.rows() && rig.apply(command, dt, written) > 0) ++log.saturated_samples;
  }
  for (std::size_t o = 0; o < n_out; ++o) {
    res.stats.outputs.push_back(rig.outputs()[o].name + "_" + rig.outputs()[o].file_unit);
    res.stats.rms.push_back(std::sqrt(sq[o] / s.rows()));
    res.stats.max_abs.push_back(mx[o]);
  }
  return res;
}

}  // namespace smactl::runtime
