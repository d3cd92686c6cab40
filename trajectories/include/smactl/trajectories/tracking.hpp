// The tracking error of a run log: one definition for every command that states one
// (`smactl run`, `smactl simulate`, `smactl report`, the tuning and the schedules' closed-loop
// checks). For output X it is ref_X - true_X where the log has the plant's truth (a simulated
// rig), else ref_X - meas_X (a rig's sensors), over the rows at least the log's preparation
// after its first row; rows without a reference (NaN) and a run log's final zero-current row
// (late_us -1: written after the last tick, not a tick) are left out.
#pragma once

#include <cstddef>
#include <map>
#include <string>
#include <vector>

namespace smactl::trajectories {

struct TrackingError {
  double rms = 0, max_abs = 0;            ///< file units
  std::size_t samples = 0;                ///< 0: the output has no reference after the preparation
  std::string ref_column, actual_column;  ///< "ref_q_mm", "true_q_mm" or "meas_q_mm"
  double after_s = 0;                     ///< the preparation left out
  /// "ref_q_mm - true_q_mm after the first 12 s (the preparation)"
  std::string definition() const;
};

/// The tracking error of output `output` ("q_mm") of a log given as column names and rows.
/// Throws std::invalid_argument when the log has no time_s, no ref_<output>, or neither
/// true_<output> nor meas_<output>.
TrackingError tracking_error_after(const std::vector<std::string>& columns,
                                   const std::vector<std::vector<double>>& rows,
                                   const std::string& output, double preparation_s);

/// The preparation a log or schedule states in its metadata (`# preparation_s:`), 0 without it.
/// Throws std::invalid_argument naming `source` when the value is not a number >= 0.
double preparation_of(const std::map<std::string, std::string>& metadata,
                      const std::string& source);

}  // namespace smactl::trajectories
