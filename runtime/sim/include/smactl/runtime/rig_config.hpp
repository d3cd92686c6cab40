// From the rig file and the schedule file to the runtime's plain inputs: RuntimeConfig (limits,
// PI gains, sample rate, lumped thermal parameters, sensor ranges, safety policies, DAQ mapping)
// and ScheduleData (rows in the rig's channel and output order, SI references, file lines).
#pragma once

#include <smactl/models/virtual_rig.hpp>
#include <smactl/runtime/config.hpp>
#include <smactl/runtime/schedule.hpp>
#include <smactl/trajectories/schedule.hpp>

#include <string>
#include <utility>
#include <vector>

namespace smactl::runtime {

/// The rig's runtime configuration; channel routing and output units come from its plant.
/// Throws std::invalid_argument naming the rig file and key for a policy it cannot use.
RuntimeConfig runtime_config(const models::Rig& rig, const models::Plant& plant);
RuntimeConfig runtime_config(const models::VirtualRig& rig);

/// The schedule's columns in the configuration's order: current_<channel>_A per channel (a
/// one-channel rig takes any single current column), ref_<output>_<unit> converted to SI
/// (absent: empty, validate_schedule decides). Throws ScheduleError naming the file and line.
ScheduleData schedule_data(const trajectories::Schedule& s, const RuntimeConfig& cfg);

/// The metadata lines `smactl run` and `smactl simulate --schedule` both write (identical by
/// construction for the same rig and schedule), with the schedule's `preparation_s` (0 when it
/// states none): the leading seconds the tracking error leaves out (trajectories/tracking.hpp).
/// Throws std::invalid_argument naming the schedule when its preparation_s is not a number.
std::vector<std::pair<std::string, std::string>> run_log_metadata(
    const models::Rig& rig, const std::string& schedule_path,
    const trajectories::Schedule& schedule);

}  // namespace smactl::runtime
