#include <smactl/runtime/clock.hpp>
#include <smactl/runtime/closed_loop.hpp>
#include <smactl/runtime/log_sink.hpp>
#include <smactl/runtime/rig_config.hpp>
#include <smactl/runtime/sim_daq.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace smactl::runtime {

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

ClosedLoopResult run_schedule(models::VirtualRig& rig, const trajectories::Schedule& s, ControllerMode mode,
                              const std::vector<PiConfig>& gains, PiReference pi_reference) {
  RuntimeConfig cfg = runtime_config(rig);
  cfg.mode = mode;
  cfg.pi_reference = pi_reference;
  SafetyConfig& sf = cfg.safety;
  sf.schedule_current = SchedulePolicy::clamp;
  sf.temperature = sf.sensor_range = sf.sensor_stuck = sf.sensor_jump = sf.tracking = sf.overrun = sf.daq_error =
      Policy::warn;
  if (!gains.empty()) {
    if (gains.size() != cfg.channels.size()) {
      throw std::invalid_argument("run_schedule: " + std::to_string(gains.size()) + " PI configurations for " +
                                  std::to_string(cfg.channels.size()) + " channels");
    }
    for (std::size_t c = 0; c < gains.size(); ++c) {
      cfg.channels[c].kp = gains[c].kp;
      cfg.channels[c].ti_s = gains[c].ti_s;
    }
  }
  ScheduleData d = schedule_data(s, cfg);
  SimDaq daq(rig);
  daq.open();
  SimulatedClock clock;
  MemoryLogSink sink;
  ClosedLoopResult res;
  res.summary = run(cfg, std::move(d), daq, clock, sink);
  daq.close();
  res.log.columns = sink.columns;
  res.log.rows = std::move(sink.rows);
  if (res.summary.zero_row && !res.log.rows.empty()) res.log.rows.pop_back();  // the ticks only
  res.log.saturated_samples = static_cast<int>(res.summary.saturated_ticks);
  return res;
}

TrackingError tracking_error_after(const models::RunLog& log, const std::string& output_column,
                                   double preparation_s) {
  return trajectories::tracking_error_after(log.columns, log.rows, output_column, preparation_s);
}

double tracking_rms_after(const models::RunLog& log, const std::vector<models::OutputInfo>& outputs,
                          double preparation_s) {
  double total = 0;
  for (const models::OutputInfo& o : outputs) {
    total += tracking_error_after(log, o.name + "_" + o.file_unit, preparation_s).rms;
  }
  return total;
}

}  // namespace smactl::runtime
