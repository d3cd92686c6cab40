#include <smactl/common/input.hpp>
#include <smactl/runtime/schedule.hpp>

#include <cmath>
#include <cstdio>

namespace smactl::runtime {

namespace {

std::string num(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.10g", v);
  return b;
}

std::string at(const ScheduleData& s, std::size_t row) {
  if (row < s.line.size() && s.line[row] > 0) return s.source + ":" + std::to_string(s.line[row]);
  return s.source + ": row " + std::to_string(row + 1);
}

}  // namespace

std::vector<ClampedRange> validate_schedule(const RuntimeConfig& cfg, ScheduleData& s) {
  const std::string head = s.source + (s.header_line > 0 ? ":" + std::to_string(s.header_line) : "");
  if (s.format != "smactl-schedule/1") {
    throw ScheduleError(s.source + ": format '" + input::escape(s.format) + "', expected 'smactl-schedule/1'");
  }
  if (!s.rig.empty() && s.rig != cfg.rig_name) {
    throw ScheduleError(s.source + ": '# rig: " + input::escape(s.rig) + "': the schedule was made for rig '" + input::escape(s.rig) +
                        "', expected '" + cfg.rig_name + "'");
  }
  if (std::abs(s.sample_rate_Hz - cfg.sample_rate_Hz) > 1e-9 * cfg.sample_rate_Hz) {
    throw ScheduleError(s.source + ": sample_rate_Hz " + num(s.sample_rate_Hz) +
                        " differs from the rig's " + num(cfg.sample_rate_Hz) + " Hz");
  }
  if (s.rows() == 0) throw ScheduleError(s.source + ": the schedule has no rows");
  if (s.current_A.size() != cfg.channels.size()) {
    throw ScheduleError(head + ": " + std::to_string(s.current_A.size()) +
                        " current columns, expected one per channel of rig '" + cfg.rig_name +
                        "' (" + std::to_string(cfg.channels.size()) + ")");
  }
  if (s.ref_si.size() != cfg.outputs.size()) {
    throw ScheduleError(head + ": " + std::to_string(s.ref_si.size()) + " reference columns, expected " +
                        std::to_string(cfg.outputs.size()));
  }
  const double dt = cfg.sample_period_s();
  for (std::size_t r = 0; r < s.rows(); ++r) {
    const double t = s.time_s[r];
    if (!std::isfinite(t)) throw ScheduleError(at(s, r) + ": time_s " + num(t) + " is not finite");
    if (r > 0) {
      const double step = t - s.time_s[r - 1];
      if (!(step > 0)) {
        throw ScheduleError(at(s, r) + ": time_s " + num(t) + " is not after the previous row's " +
                            num(s.time_s[r - 1]) + " (times must increase)");
      }
      if (std::abs(step - dt) > 1e-6 * dt + 1e-9) {
        throw ScheduleError(at(s, r) + ": time_s " + num(t) + " is " + num(step) +
                            " s after the previous row, expected the sample period " + num(dt) + " s");
      }
    }
  }
  for (std::size_t o = 0; o < cfg.outputs.size(); ++o) {
    const bool needed = cfg.mode != ControllerMode::open_loop;
    const std::string col = "ref_" + cfg.outputs[o].name + "_" + cfg.outputs[o].file_unit;
    if (s.ref_si[o].empty()) {
      if (needed) throw ScheduleError(head + ": feedback (" + to_string(cfg.mode) + ") needs the column " + col);
      s.ref_si[o].assign(s.rows(), std::nan(""));
      continue;
    }
    if (s.ref_si[o].size() != s.rows()) throw ScheduleError(head + ": column " + col + " is shorter than time_s");
    for (std::size_t r = 0; r < s.rows(); ++r) {
      if (!std::isfinite(s.ref_si[o][r])) {
        throw ScheduleError(at(s, r) + ": " + col + " " + num(s.ref_si[o][r]) + " is not a finite number");
      }
    }
  }
  // what the PI follows: the plan (pred_* columns) or the reference (config.hpp, PiReference)
  bool have_plan = s.plan_si.size() == cfg.outputs.size();
  for (std::size_t o = 0; have_plan && o < s.plan_si.size(); ++o) {
    have_plan = s.plan_si[o].size() == s.rows();
    for (std::size_t r = 0; have_plan && r < s.rows(); ++r) have_plan = std::isfinite(s.plan_si[o][r]);
  }
  s.pi_follows_plan = false;
  if (cfg.mode == ControllerMode::open_loop_pi) {
    if (cfg.pi_reference == PiReference::planned && !have_plan) {
      std::string cols;
      for (const OutputConfig& o : cfg.outputs) cols += (cols.empty() ? "" : ", ") + ("pred_" + o.name + "_" + o.file_unit);
      throw ScheduleError(head + ": --pi-reference planned needs the schedule's predicted output (" + cols +
                          ", finite in every row); the schedule has none");
    }
    // automatic: the schedule's own advice (Ipopt writes one), else planned for Ipopt schedules
    const bool advised = s.pi_reference.empty() ? s.method == "ipopt" : s.pi_reference == "planned";
    s.pi_follows_plan = have_plan && (cfg.pi_reference == PiReference::planned ||
                                      (cfg.pi_reference == PiReference::automatic && advised));
  }
  std::vector<ClampedRange> clamped;
  for (std::size_t c = 0; c < cfg.channels.size(); ++c) {
    const ChannelConfig& ch = cfg.channels[c];
    const std::string col = "current_" + ch.name + "_A";
    std::vector<double>& cur = s.current_A[c];
    if (cur.size() != s.rows()) throw ScheduleError(head + ": column " + col + " is shorter than time_s");
    const double lo = ch.is_signed ? -ch.max_current_A : 0.0, hi = ch.max_current_A;
    bool open = false;
    for (std::size_t r = 0; r < s.rows(); ++r) {
      const double v = cur[r];
      if (!std::isfinite(v)) throw ScheduleError(at(s, r) + ": " + col + " " + num(v) + " is not a finite number");
      if (!ch.is_signed && v < 0) {
        throw ScheduleError(at(s, r) + ": " + col + " " + num(v) + " A is negative, but channel '" +
                            ch.name + "' drives a single wire (expected >= 0; only two-wire channels are "
                            "signed, eq. 3.15)");
      }
      const bool over = v > hi || v < lo;
      if (over && cfg.safety.schedule_current == SchedulePolicy::refuse) {
        throw ScheduleError(at(s, r) + ": " + col + " " + num(v) + " A exceeds the channel limit " +
                            (ch.is_signed ? "+-" : "") + num(hi) +
                            " A (limits.max_current_A; safety.schedule_current: refuse)");
      }
      if (over) {
        if (!open) clamped.push_back({static_cast<int>(c), r, r, v});
        ClampedRange& cr = clamped.back();
        cr.last_row = r;
        if (std::abs(v) > std::abs(cr.worst_A)) cr.worst_A = v;
        cur[r] = v > hi ? hi : lo;
      }
      open = over;
    }
  }
  return clamped;
}

}  // namespace smactl::runtime
