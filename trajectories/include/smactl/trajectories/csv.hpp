// CSV files (docs/formats.md): one header row whose column names carry their unit (time_s, force_N),
// '# key: value' metadata lines, numbers in every data cell. Errors name file, line, column.
#pragma once

#include <map>
#include <optional>
#include <ostream>
#include <stdexcept>
#include <string>
#include <vector>

namespace smactl::trajectories {

/// A user-facing error in a CSV file: what() is "FILE:LINE:COLUMN: message".
class CsvError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct CsvTable {
  std::string source;                        ///< file name, for messages
  std::vector<std::string> columns;          ///< header names, trimmed
  std::vector<std::vector<double>> rows;     ///< rows[i][j]: row i, column j
  std::vector<int> line_numbers;             ///< 1-based file line of each row
  std::map<std::string, std::string> metadata;
  int header_line = 0;

  /// Index of a column, or nullopt.
  std::optional<std::size_t> find(const std::string& name) const;
  /// Index of a column that must exist; throws CsvError naming the file and what exists.
  std::size_t require(const std::string& name) const;
};

/// Parses CSV text. Handles CRLF and surrounding spaces; skips blank lines; '#' lines before or
/// among the rows are metadata ('# key: value') or comments. Refuses, with file:line:column:
/// a missing header, a row with too few or too many cells, an empty or non-numeric cell, NaN or
/// infinite values, and duplicate column names.
CsvTable parse_csv(const std::string& text, const std::string& source);
/// Reads a regular file of at most input::kMaxCsvBytes (docs/formats.md); refuses devices and FIFOs.
CsvTable read_csv_file(const std::string& path);

/// metadata[key] as a number (the strict parser, smactl/common/input.hpp: no trailing text, no
/// NaN or infinity, under- and overflow named); nullopt when the key is absent. Throws CsvError
/// "SOURCE: '# KEY: VALUE': reason".
std::optional<double> metadata_number(const std::map<std::string, std::string>& metadata, const std::string& key,
                                      const std::string& source);

/// Writes a table of text cells (numbers formatted by the caller) with metadata lines first.
void write_csv(std::ostream& os, const std::vector<std::string>& columns,
               const std::vector<std::vector<std::string>>& rows,
               const std::map<std::string, std::string>& metadata = {});

/// Writes a numeric table (each cell with format_number) with metadata lines first.
void write_numeric_csv(std::ostream& os, const std::vector<std::string>& columns,
                       const std::vector<std::vector<double>>& rows,
                       const std::map<std::string, std::string>& metadata = {});

/// Shortest round-trip text of a double (17 significant digits where needed).
std::string format_number(double v);

}  // namespace smactl::trajectories
