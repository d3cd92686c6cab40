// Tolerant readers of the logs a lab rig and a tensile tester write (docs/formats.md,
// "Tensile and transient logs"). Real logs are messy; every
// irregularity is either handled and recorded in the result's `notes`, or refused with
// FILE:LINE and the reason — never silently misread:
//   - CRLF, blank lines, '# key: value' metadata, spaces: handled by trajectories::parse_csv;
//   - a stray text line, an empty cell, `nan`/`inf`: refused by parse_csv (FILE:LINE:COLUMN);
//   - unit suffixes: converted to SI (time s, length m, force N, stress Pa, temperature deg C);
//     an unknown suffix on a known quantity is refused naming the column;
//   - extra columns: ignored, listed in `ignored_columns`;
//   - time stamps going backwards: refused (FILE:LINE); a repeated time stamp whose row repeats
//     the previous one exactly: dropped and counted; a repeated time with different values:
//     refused (FILE:LINE of both rows);
//   - gaps: accepted; a step larger than 10x the median step is listed in `gaps`.
#pragma once

#include <smactl/trajectories/csv.hpp>

#include <cstddef>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace smactl::identify {

/// A user-facing error in a log: what() is "FILE:LINE: reason" (or "FILE: reason").
class LogError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Quantities the readers understand, each with the unit suffixes accepted for it. The column
/// name is `<quantity>_<unit>` (`force_kN`), or the bare quantity for dimensionless ones
/// (`strain`). Values are converted to the SI unit given here.
enum class Quantity {
  time,         ///< s      (suffixes s, ms, min)
  elongation,   ///< m      (mm, um, m)
  force,        ///< N      (N, kN, mN)
  strain,       ///< -      (bare `strain`; `strain_percent`)
  stress,       ///< Pa     (MPa, GPa, kPa, Pa)
  temperature,  ///< deg C  (C, K)
  current,      ///< A      (A, mA)
};

const char* to_string(Quantity q);

/// Which column of the CSV gave a quantity and how it was converted: si = value*scale + offset.
struct ColumnConversion {
  Quantity quantity;
  std::string column;  ///< as in the header, e.g. "force_kN"
  std::string unit;    ///< the suffix, e.g. "kN" ("" for a bare dimensionless column)
  double scale = 1.0;
  double offset = 0.0;
};

/// A step between consecutive time stamps larger than 10x the median step.
struct LogGap {
  int line = 0;  ///< file line of the row after the gap
  double from_s = 0, to_s = 0;
};

/// A log converted to SI: one vector per quantity found, rows in file order after the checks.
struct ConvertedLog {
  std::string source;
  std::map<Quantity, std::vector<double>> values;  ///< SI, see Quantity
  std::map<Quantity, ColumnConversion> conversions;
  std::vector<int> line_numbers;  ///< 1-based file line of each kept row
  std::map<std::string, std::string> metadata;
  std::vector<std::string> ignored_columns;
  std::size_t dropped_duplicate_rows = 0;
  std::vector<LogGap> gaps;
  double median_step_s = 0;        ///< 0 without a time column
  std::vector<std::string> notes;  ///< what was done, one sentence each

  bool has(Quantity q) const { return values.count(q) != 0; }
  const std::vector<double>& operator[](Quantity q) const { return values.at(q); }
  std::size_t size() const { return line_numbers.size(); }
};

/// Converts a parsed CSV table: recognises the columns of the `wanted` quantities by name and
/// unit suffix (refusing unknown suffixes and two columns for one quantity), ignores the rest,
/// and when a time column is present checks and cleans the time stamps (see the file comment).
ConvertedLog convert_log(const trajectories::CsvTable& table, const std::vector<Quantity>& wanted);

/// A numeric metadata value ('# key: value'), or nullopt when absent; throws LogError naming
/// the file and key when present but not a finite number.
std::optional<double> metadata_number(const ConvertedLog& log, const std::string& key);

// ---------------------------------------------------------------------------------------------
// Tensile logs

/// Wire geometry for raw (force/elongation) tensile logs; the log's metadata `# l_ref_mm:` and
/// `# area_mm2:` are used where these are not given (a given option wins, with a note).
struct TensileLogOptions {
  std::optional<double> l_ref_mm;
  std::optional<double> area_mm2;
};

/// A tensile log as the fit uses it: strain (Green-Lagrange) and stress (2nd Piola-Kirchhoff,
/// Pa) by eq. 2.19, temperature in deg C, one entry per kept row.
struct TensileLog {
  std::string source;
  bool raw = false;            ///< true: converted from force/elongation with l_ref and A_ref
  std::vector<double> time_s;  ///< empty when the log has no time column (file order is used)
  std::vector<double> strain;
  std::vector<double> stress_Pa;
  std::vector<double> temperature_C;
  std::vector<int> line_numbers;
  std::optional<double> initial_m;  ///< from '# initial_m:'
  std::vector<std::string> ignored_columns;
  std::size_t dropped_duplicate_rows = 0;
  std::vector<LogGap> gaps;
  std::vector<std::string> notes;  ///< everything that was done to the file

  std::size_t size() const { return strain.size(); }
};

/// Converts a parsed table. Layouts: `[time_s,] strain, stress_MPa, temperature_C` (converted)
/// or `time_s, elongation_mm, force_N, temperature_C` (raw; needs l_ref and A_ref:
/// e = ((l/l_ref)^2 - 1)/2 with l = l_ref + elongation, p = f l_ref / (A_ref l), eq. 2.19).
TensileLog tensile_log_from_table(const trajectories::CsvTable& table,
                                  const TensileLogOptions& options = {});
/// Parses CSV text (source names it in errors) / reads a file.
TensileLog parse_tensile_log(const std::string& text, const std::string& source,
                             const TensileLogOptions& options = {});
TensileLog read_tensile_log(const std::string& path, const TensileLogOptions& options = {});

}  // namespace smactl::identify
