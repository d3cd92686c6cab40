#include <smactl/common/input.hpp>
#include <smactl/trajectories/csv.hpp>

#include <charconv>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

namespace smactl::trajectories {

namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

struct Cell {
  std::string text;
  int column;  // 1-based character column of the cell's start
};

std::vector<Cell> split(const std::string& line) {
  std::vector<Cell> cells;
  std::size_t start = 0;
  while (true) {
    const auto comma = line.find(',', start);
    const std::string raw = line.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    const auto lead = raw.find_first_not_of(" \t");
    cells.push_back({trim(raw), static_cast<int>(start + (lead == std::string::npos ? 0 : lead)) + 1});
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return cells;
}

std::string at(const std::string& source, int line, int column) {
  return source + ":" + std::to_string(line) + ":" + std::to_string(column);
}

}  // namespace

std::optional<std::size_t> CsvTable::find(const std::string& name) const {
  for (std::size_t i = 0; i < columns.size(); ++i)
    if (columns[i] == name) return i;
  return std::nullopt;
}

std::size_t CsvTable::require(const std::string& name) const {
  if (auto i = find(name)) return *i;
  std::string have;
  for (const auto& c : columns) have += (have.empty() ? "" : ", ") + input::escape(c);
  throw CsvError(source + ":" + std::to_string(header_line) + ": missing column '" + name +
                 "' (columns: " + have + ")");
}

CsvTable parse_csv(const std::string& text, const std::string& source) {
  CsvTable t;
  t.source = source;
  // A UTF-8 byte order mark (spreadsheets' "CSV UTF-8" export) is not part of the first name.
  const bool bom = text.size() >= 3 && text.compare(0, 3, "\xEF\xBB\xBF") == 0;
  std::istringstream in(bom ? text.substr(3) : text);
  std::string line;
  int line_no = 0;
  bool have_header = false;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::string tl = trim(line);
    if (tl.empty()) continue;
    if (tl[0] == '#') {
      const std::string body = trim(tl.substr(1));
      const auto colon = body.find(':');
      if (colon != std::string::npos && colon > 0) {
        t.metadata[trim(body.substr(0, colon))] = trim(body.substr(colon + 1));
      }
      continue;
    }
    const std::vector<Cell> cells = split(line);
    if (!have_header) {
      std::set<std::string> seen;
      for (const auto& c : cells) {
        if (c.text.empty()) throw CsvError(at(source, line_no, c.column) + ": empty column name in header");
        if (!seen.insert(c.text).second) {
          throw CsvError(at(source, line_no, c.column) + ": duplicate column '" + input::escape(c.text) + "'");
        }
        t.columns.push_back(c.text);
      }
      t.header_line = line_no;
      have_header = true;
      continue;
    }
    if (cells.size() != t.columns.size()) {
      const std::string counts = std::to_string(cells.size()) + " cells, expected " +
                                 std::to_string(t.columns.size()) + " (one per header column)";
      if (cells.size() < t.columns.size()) {
        // Point just past the row's last character, at the first column left without a cell.
        const auto last = line.find_last_not_of(" \t");
        const int end_col = static_cast<int>(last == std::string::npos ? 0 : last + 1) + 1;
        throw CsvError(at(source, line_no, end_col) + ": " + counts + ": no cell for column '" +
                       input::escape(t.columns[cells.size()]) + "'");
      }
      throw CsvError(at(source, line_no, cells[t.columns.size()].column) + ": " + counts +
                     ": extra cell after the last column '" + input::escape(t.columns.back()) + "'");
    }
    std::vector<double> row(cells.size());
    for (std::size_t j = 0; j < cells.size(); ++j) {
      const Cell& c = cells[j];
      const std::string where = at(source, line_no, c.column) + " (column '" + input::escape(t.columns[j]) + "')";
      if (c.text.empty()) throw CsvError(where + ": empty cell");
      const input::Number v = input::parse_number(c.text);
      if (!v) throw CsvError(where + ": " + input::number_problem(c.text, v.error));
      row[j] = v.value;
    }
    t.rows.push_back(std::move(row));
    t.line_numbers.push_back(line_no);
  }
  if (!have_header) throw CsvError(source + ": no header row (an empty file?)");
  return t;
}

CsvTable read_csv_file(const std::string& path) {
  return parse_csv(input::read_file<CsvError>(path, input::kMaxCsvBytes, "CSV file"), path);
}

std::optional<double> metadata_number(const std::map<std::string, std::string>& metadata, const std::string& key,
                                      const std::string& source) {
  const auto it = metadata.find(key);
  if (it == metadata.end()) return std::nullopt;
  const input::Number v = input::parse_number(it->second);
  if (!v) {
    throw CsvError(source + ": '# " + key + ": " + input::escape(it->second) + "': " +
                   input::number_problem(it->second, v.error));
  }
  return v.value;
}

void write_csv(std::ostream& os, const std::vector<std::string>& columns,
               const std::vector<std::vector<std::string>>& rows,
               const std::map<std::string, std::string>& metadata) {
  for (const auto& [k, v] : metadata) os << "# " << k << ": " << v << "\n";
  for (std::size_t j = 0; j < columns.size(); ++j) os << (j ? "," : "") << columns[j];
  os << "\n";
  for (const auto& r : rows) {
    for (std::size_t j = 0; j < r.size(); ++j) os << (j ? "," : "") << r[j];
    os << "\n";
  }
}

void write_numeric_csv(std::ostream& os, const std::vector<std::string>& columns,
                       const std::vector<std::vector<double>>& rows,
                       const std::map<std::string, std::string>& metadata) {
  for (const auto& [k, v] : metadata) os << "# " << k << ": " << v << "\n";
  for (std::size_t j = 0; j < columns.size(); ++j) os << (j ? "," : "") << columns[j];
  os << "\n";
  for (const auto& r : rows) {
    for (std::size_t j = 0; j < r.size(); ++j) os << (j ? "," : "") << format_number(r[j]);
    os << "\n";
  }
}

std::string format_number(double v) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

}  // namespace smactl::trajectories
