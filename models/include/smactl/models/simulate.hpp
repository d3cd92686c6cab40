// Open-loop runs of the virtual rig: given currents over time (zero-order hold between rows),
// sample the rig at its sample rate and log what a controller would see and what the plant did.
#pragma once

#include <smactl/models/virtual_rig.hpp>

#include <string>
#include <vector>

namespace smactl::models {

/// Currents per channel at given times, held until the next row.
struct CurrentSeries {
  std::vector<double> time_s;                  ///< strictly increasing
  std::vector<std::vector<double>> current_A;  ///< [row][channel]
};

/// A run log (docs/formats.md, run log): time_s, meas_<output>_<unit>, the plant's true outputs
/// true_<output>_<unit>, current_<channel>_A as written by the DA, and per wire
/// temperature_<wire>_C, m_<wire>, stress_<wire>_MPa.
struct RunLog {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
  int saturated_samples = 0;  ///< samples where the DA clamped a command
  std::size_t column(const std::string& name) const;  ///< throws std::out_of_range
};

/// Column names for a rig's log, in order.
std::vector<std::string> run_log_columns(const VirtualRig& rig);

/// Appends one row for the rig's state now with the currents `written_A` about to be held.
void append_log_row(const VirtualRig& rig, double time_s, std::span<const double> written_A,
                    RunLog& log);

/// Runs the rig from its current state over [time_s.front(), time_s.back()] at its sample rate.
RunLog simulate_open_loop(VirtualRig& rig, const CurrentSeries& input);

}  // namespace smactl::models
