// A schedule run against the simulated rig with the runtime's PI law (thesis §3.2.1): open loop
// alone, PI alone, or open loop + PI. The log follows DESIGN.md's run-log columns.
#pragma once

#include <smactl/models/simulate.hpp>
#include <smactl/runtime/pi.hpp>
#include <smactl/trajectories/schedule.hpp>

namespace smactl::runtime {

enum class ControllerMode { open_loop, pi, open_loop_pi };
const char* to_string(ControllerMode m);
ControllerMode parse_controller_mode(const std::string& text);  ///< "ol", "pi", "ol+pi"

/// PI configuration of each channel of a rig (gains from the rig file's `pi:` section).
std::vector<PiConfig> pi_configs(const models::VirtualRig& rig);

/// Tracking-error statistics of a run, per output (file units).
struct TrackingStats {
  std::vector<std::string> outputs;
  std::vector<double> rms, max_abs;
};

struct ClosedLoopResult {
  models::RunLog log;   ///< time_s, ref_*, meas_*, true_*, u_ol_*_A2, u_fb_*_A2, current_*_A, wires
  TrackingStats stats;  ///< of the true outputs against the reference, over all samples
};

/// Checks that the schedule fits the rig (channels, sample rate, reference columns) and runs it.
/// `gains` overrides the rig's PI gains when non-empty. Throws std::invalid_argument naming the
/// schedule and what does not fit.
ClosedLoopResult run_schedule(models::VirtualRig& rig, const trajectories::Schedule& schedule,
                              ControllerMode mode, const std::vector<PiConfig>& gains = {});

}  // namespace smactl::runtime
