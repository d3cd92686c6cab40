// A schedule run against the simulated rig with the runtime's own loop (runtime/loop.hpp) on the
// `sim` backend in simulated time: open loop alone, PI alone, or open loop + PI (thesis §3.2.1).
// This is the tick code `smactl run` executes on hardware; tuning and `smactl simulate` use it
// too. The log has the run-log columns of runtime::log_columns() plus the plant's truth.
#pragma once

#include <smactl/models/simulate.hpp>
#include <smactl/runtime/config.hpp>
#include <smactl/runtime/loop.hpp>
#include <smactl/runtime/pi.hpp>
#include <smactl/trajectories/schedule.hpp>
#include <smactl/trajectories/tracking.hpp>

#include <cstddef>
#include <string>

namespace smactl::runtime {

/// PI configuration of each channel of a rig (gains from the rig file's `pi:` section).
std::vector<PiConfig> pi_configs(const models::VirtualRig& rig);

struct ClosedLoopResult {
  models::RunLog log;  ///< log_columns(): time_s, ref_*, meas_*, u_ol/u_fb, current_*_A, true_*, wires
  RunSummary summary;
};

/// Checks that the schedule fits the rig and runs it from the rig's current state, as a study:
/// every safety policy is `warn` (events are counted, nothing stops) and over-limit schedule
/// currents are clamped. `gains` overrides the rig's PI gains when non-empty. Throws
/// std::invalid_argument (ScheduleError) naming the schedule and what does not fit.
ClosedLoopResult run_schedule(models::VirtualRig& rig, const trajectories::Schedule& schedule,
                              ControllerMode mode, const std::vector<PiConfig>& gains = {},
                              PiReference pi_reference = PiReference::automatic);

/// The tracking error of one output of a run log (trajectories/tracking.hpp: ref - true where the
/// log has the plant's truth, else ref - meas, after its first `preparation_s` seconds; rows
/// without a reference left out). `output_column` is "q_mm".
using TrackingError = trajectories::TrackingError;
TrackingError tracking_error_after(const models::RunLog& log, const std::string& output_column,
                                   double preparation_s);

/// The RMS of ref - true of a run log after its first `preparation_s` seconds, per output in file
/// units, summed over `outputs`; rows without a reference (NaN) are left out of the sum and the count.
double tracking_rms_after(const models::RunLog& log, const std::vector<models::OutputInfo>& outputs,
                          double preparation_s);

}  // namespace smactl::runtime
