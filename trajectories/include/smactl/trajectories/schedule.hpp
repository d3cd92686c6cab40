// Schedule files (docs/schedules.md): the open-loop input per channel at the rig's sample rate, with the
// reference and the model's prediction. CSV with metadata:
//   # format: smactl-schedule/1
//   # rig: <name>            # method: inverse | ipopt      # sample_rate_Hz: 20
//   time_s, ref_<output>_<unit>..., current_<channel>_A..., pred_<...>...
// Currents are signed for two-wire channels (the sign picks the wire, eq. 3.15).
#pragma once

#include <map>
#include <ostream>
#include <string>
#include <vector>

namespace smactl::trajectories {

struct Schedule {
  std::map<std::string, std::string> metadata;   ///< format, rig, method, sample_rate_Hz, ...
  std::vector<double> time_s;
  std::vector<std::string> ref_columns;           ///< without "ref_": e.g. "q_mm"
  std::vector<std::vector<double>> ref;           ///< [column][row], file units
  std::vector<std::string> channels;              ///< e.g. "wire" for current_wire_A
  std::vector<std::vector<double>> current_A;     ///< [channel][row]
  std::vector<std::string> pred_columns;          ///< without "pred_": e.g. "q_mm", "temperature_wire_C"
  std::vector<std::vector<double>> pred;          ///< [column][row]
  std::string source;                             ///< file, for messages
  std::vector<int> line_numbers;                  ///< 1-based file line of each row (runtime checks)
  int header_line = 0;

  double sample_rate_Hz() const;  ///< from the metadata; throws if absent
  std::size_t rows() const { return time_s.size(); }
};

inline constexpr const char* kScheduleFormat = "smactl-schedule/1";

/// Parses and checks a schedule: format tag, strictly increasing uniform time at the stated
/// sample rate, at least one current column, finite values. Errors name file:line and reason.
Schedule parse_schedule(const std::string& text, const std::string& source);
Schedule read_schedule_file(const std::string& path);
void write_schedule(std::ostream& os, const Schedule& s);

}  // namespace smactl::trajectories
