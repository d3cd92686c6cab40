// A schedule as the runtime plays it: already parsed (trajectories/schedule.hpp is the one
// parser of the smactl-schedule/1 format; runtime/sim converts), rows at the rig's sample rate.
// validate_schedule() checks it against a configuration before the first tick.
#pragma once

#include <smactl/runtime/config.hpp>

#include <stdexcept>
#include <string>
#include <vector>

namespace smactl::runtime {

/// A schedule refused before the first tick; what() is "FILE:LINE: reason".
class ScheduleError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

struct ScheduleData {
  std::string source;              ///< file, for messages
  std::string format;              ///< "smactl-schedule/1"
  std::string rig;                 ///< '# rig:' (empty: not stated)
  double sample_rate_Hz = 0;       ///< '# sample_rate_Hz:'
  int header_line = 0;
  std::vector<int> line;           ///< file line of each row (1-based; 0 = not from a file)
  std::vector<double> time_s;
  std::vector<std::vector<double>> ref_si;     ///< [output][row], config output order; NaN: none
  std::vector<std::vector<double>> current_A;  ///< [channel][row], config channel order
  std::string method;                          ///< '# method:' (inverse, ipopt, ...; empty: not stated)
  std::string pi_reference;                    ///< '# pi_reference:' the schedule's advice (planned, desired)
  std::vector<std::vector<double>> plan_si;    ///< [output][row]: the schedule's predicted output; empty: none
  bool pi_follows_plan = false;                ///< set by validate_schedule from cfg.pi_reference

  std::size_t rows() const { return time_s.size(); }
};

/// A row range whose currents were clamped (SchedulePolicy::clamp).
struct ClampedRange {
  int channel = 0;
  std::size_t first_row = 0, last_row = 0;
  double worst_A = 0;  ///< the largest excess current in the range (signed)
};

/// Checks format version, rig match, sample rate, monotonic time at the sample period, finite
/// values, shapes, signs and currents within the channel limits, and decides what the PI follows
/// (pi_follows_plan; cfg.pi_reference planned needs the plan's columns). With SchedulePolicy::clamp
/// over-limit currents are clamped in place and reported; otherwise refused. Throws
/// ScheduleError "FILE:LINE: reason, expected ...".
std::vector<ClampedRange> validate_schedule(const RuntimeConfig& cfg, ScheduleData& s);

}  // namespace smactl::runtime
