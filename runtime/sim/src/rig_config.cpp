#include <smactl/common/input.hpp>
#include <smactl/runtime/rig_config.hpp>
#include <smactl/trajectories/csv.hpp>
#include <smactl/trajectories/tracking.hpp>

#include <cmath>

namespace smactl::runtime {

namespace {

int aref_code(const std::string& a) {
  if (a == "common") return 1;
  if (a == "diff") return 2;
  if (a == "other") return 3;
  return 0;  // ground
}

DaqChannelMap daq_map(const models::DaqChannelSpec& s) {
  DaqChannelMap m;
  m.subdevice = s.subdevice;
  m.channel = s.channel;
  m.range = s.range;
  m.aref = aref_code(s.aref);
  m.offset = s.offset;
  m.per_volt = s.per_volt;
  return m;
}

}  // namespace

RuntimeConfig runtime_config(const models::Rig& rig, const models::Plant& plant) {
  RuntimeConfig c;
  c.rig_name = rig.name;
  c.sample_rate_Hz = rig.sample_rate_Hz;
  c.ambient_C = rig.ambient_C;
  const models::SafetySpec& sp = rig.safety;
  const std::string where = rig.source + ": safety";
  SafetyConfig& s = c.safety;
  s.schedule_current = sp.schedule_current == "clamp" ? SchedulePolicy::clamp : SchedulePolicy::refuse;
  s.temperature = parse_policy(sp.temperature, where + ".temperature");
  s.max_temperature_C = rig.limits.max_temperature_C;
  s.max_heating_rate_K_per_s = rig.limits.max_heating_rate_K_per_s;
  s.max_sustained_current_A = rig.limits.max_sustained_current_A;
  s.sustained_window_s = rig.limits.sustained_window_s;
  s.sensor_range = parse_policy(sp.sensor_range, where + ".sensor_range");
  s.sensor_jump = parse_policy(sp.sensor_jump, where + ".sensor_jump");
  s.sensor_stuck = parse_policy(sp.sensor_stuck, where + ".sensor_stuck");
  s.stuck_ticks = sp.stuck_ticks > 0 ? sp.stuck_ticks : std::max(40, static_cast<int>(std::lround(2 * rig.sample_rate_Hz)));
  s.stuck_min_change_A = sp.stuck_min_change_A;
  s.tracking = parse_policy(sp.tracking_error, where + ".tracking_error");
  s.overrun = parse_policy(sp.overruns, where + ".overruns");
  s.max_overruns = sp.max_overruns;
  s.daq_error = parse_policy(sp.daq_error, where + ".daq_error");
  if (rig.daq) {
    c.daq_device = rig.daq->device;
    c.calibration_file = rig.daq->calibration_file;
  }

  for (std::size_t o = 0; o < plant.outputs().size(); ++o) {
    const models::OutputInfo& oi = plant.outputs()[o];
    OutputConfig oc;
    oc.name = oi.name;
    oc.file_unit = oi.file_unit;
    oc.file_per_si = oi.file_per_si;
    if (o < sp.max_tracking_error.size() && sp.max_tracking_error[o]) {
      oc.max_tracking_error_si = *sp.max_tracking_error[o] / oi.file_per_si;
    }
    if (rig.daq) {
      for (const auto& [name, in] : rig.daq->inputs) {
        if (name != oi.name) continue;
        oc.daq = daq_map(in.channel);
        if (in.valid) {
          oc.min_si = (*in.valid)[0] / oi.file_per_si;
          oc.max_si = (*in.valid)[1] / oi.file_per_si;
        }
        if (in.max_step) oc.max_step_si = *in.max_step / oi.file_per_si;
      }
    }
    c.outputs.push_back(oc);
  }
  // lumped estimate (2.39): the rig's wire, or safety.estimate where the wires are embedded
  WireThermal th;
  if (rig.wire.tau_s > 0) th = {rig.wire.tau_s, rig.wire.c_K_per_A2};
  if (sp.estimate_tau_s > 0) th = {sp.estimate_tau_s, sp.estimate_c_K_per_A2};
  for (std::size_t ch = 0; ch < plant.channels().size(); ++ch) {
    const models::ChannelInfo& ci = plant.channels()[ch];
    ChannelConfig cc;
    cc.name = ci.name;
    cc.is_signed = ci.is_signed;
    cc.output = ci.output;
    cc.output_sign = ci.output_sign;
    cc.max_current_A = rig.limits.max_current_A;
    cc.da_resolution_A = rig.da_resolution_A;
    if (ch < rig.pi.size()) {
      cc.kp = rig.pi[ch].kp;
      cc.ti_s = rig.pi[ch].ti_s;
    }
    cc.positive_wire = th;
    if (ci.is_signed) cc.negative_wire = th;
    if (rig.daq) {
      for (const auto& [name, out] : rig.daq->outputs) {
        if (name == ci.name) cc.daq = daq_map(out);
      }
    }
    c.channels.push_back(cc);
  }
  // per-wire amplifiers: two unsigned channels on one output are a pair with one PI
  for (std::size_t a = 0; a < c.channels.size(); ++a) {
    for (std::size_t b = 0; b < c.channels.size(); ++b) {
      const ChannelConfig &x = c.channels[a], &y = c.channels[b];
      if (a != b && !x.is_signed && !y.is_signed && x.output == y.output && x.output_sign == -y.output_sign) {
        c.channels[a].partner = static_cast<int>(b);
      }
    }
  }
  return c;
}

RuntimeConfig runtime_config(const models::VirtualRig& rig) { return runtime_config(rig.rig(), rig.plant()); }

ScheduleData schedule_data(const trajectories::Schedule& s, const RuntimeConfig& cfg) {
  ScheduleData d;
  // A schedule built in memory (optimizer, tuning) has no format line: it is of the current
  // format by construction. A parsed file always has one (parse_schedule requires it).
  const bool in_memory = s.metadata.find("format") == s.metadata.end();
  d.source = s.source.empty() ? "(schedule in memory)" : s.source;
  d.header_line = s.header_line;
  const std::string head = d.source + (s.header_line ? ":" + std::to_string(s.header_line) : "");
  if (in_memory) d.format = "smactl-schedule/1";
  if (auto it = s.metadata.find("format"); it != s.metadata.end()) d.format = it->second;
  if (auto it = s.metadata.find("rig"); it != s.metadata.end()) d.rig = it->second;
  try {
    d.sample_rate_Hz = s.sample_rate_Hz();
  } catch (const std::exception& e) {
    throw ScheduleError(e.what());
  }
  d.time_s = s.time_s;
  d.line = s.line_numbers;
  const std::size_t n_ch = cfg.channels.size();
  std::string have;
  for (const std::string& c : s.channels) have += (have.empty() ? "" : ", ") + ("current_" + input::escape(c) + "_A");
  if (s.channels.size() != n_ch) {
    throw ScheduleError(head + ": the schedule has " + std::to_string(s.channels.size()) + " current columns (" +
                        have + "), expected " + std::to_string(n_ch) + " for rig '" + cfg.rig_name + "'");
  }
  for (std::size_t c = 0; c < n_ch; ++c) {
    std::size_t found = s.channels.size();
    for (std::size_t i = 0; i < s.channels.size(); ++i) {
      if (s.channels[i] == cfg.channels[c].name) found = i;  // by name, one channel too
    }
    if (found == s.channels.size()) {
      throw ScheduleError(head + ": no column current_" + cfg.channels[c].name + "_A for rig '" + cfg.rig_name +
                          "' (the schedule has " + have + ")");
    }
    d.current_A.push_back(s.current_A[found]);
  }
  for (const OutputConfig& o : cfg.outputs) {
    const std::string want = o.name + "_" + o.file_unit;
    std::vector<double> ref;
    for (std::size_t i = 0; i < s.ref_columns.size(); ++i) {
      if (s.ref_columns[i] != want) continue;
      ref = s.ref[i];
      for (double& v : ref) v /= o.file_per_si;
    }
    d.ref_si.push_back(std::move(ref));
    std::vector<double> plan;
    for (std::size_t i = 0; i < s.pred_columns.size() && i < s.pred.size(); ++i) {
      if (s.pred_columns[i] != want) continue;
      plan = s.pred[i];
      for (double& v : plan) v /= o.file_per_si;
    }
    d.plan_si.push_back(std::move(plan));
  }
  if (auto it = s.metadata.find("method"); it != s.metadata.end()) d.method = it->second;
  if (auto it = s.metadata.find("pi_reference"); it != s.metadata.end()) {
    if (it->second != "planned" && it->second != "desired") {
      throw ScheduleError(head + ": '# pi_reference: " + input::escape(it->second) + "' is not one of planned, desired");
    }
    d.pi_reference = it->second;
  }
  return d;
}

std::vector<std::pair<std::string, std::string>> run_log_metadata(
    const models::Rig& rig, const std::string& schedule_path,
    const trajectories::Schedule& schedule) {
  const double preparation_s = trajectories::preparation_of(schedule.metadata, schedule_path);
  const auto method = schedule.metadata.find("method");
  return {{"format", "smactl-runlog/1"},
          {"rig", rig.name},
          {"rig_type", models::to_string(rig.type)},
          {"material", rig.material.name},
          {"sample_rate_Hz", trajectories::format_number(rig.sample_rate_Hz)},
          {"mismatch",
           rig.mismatch.any() ? "yes (seed " + std::to_string(rig.mismatch.seed) + ")" : "none"},
          {"schedule", schedule_path},
          {"schedule_method", method == schedule.metadata.end() ? "(not stated)" : method->second},
          {"preparation_s", trajectories::format_number(preparation_s)}};
}

}  // namespace smactl::runtime
