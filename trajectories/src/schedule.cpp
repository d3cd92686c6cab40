#include <smactl/common/input.hpp>
#include <smactl/trajectories/csv.hpp>
#include <smactl/trajectories/schedule.hpp>

#include <cmath>
#include <fstream>
#include <sstream>

namespace smactl::trajectories {

double Schedule::sample_rate_Hz() const {
  const std::optional<double> r = metadata_number(metadata, "sample_rate_Hz", source);
  if (!r) throw CsvError(source + ": schedule has no '# sample_rate_Hz:' line");
  return *r;
}

Schedule parse_schedule(const std::string& text, const std::string& source) {
  const CsvTable t = parse_csv(text, source);
  Schedule s;
  s.source = source;
  s.metadata = t.metadata;
  s.header_line = t.header_line;
  const auto fmt = t.metadata.find("format");
  if (fmt == t.metadata.end() || fmt->second != kScheduleFormat) {
    throw CsvError(source + ": expected a '# format: " + kScheduleFormat + "' line, got " +
                   (fmt == t.metadata.end() ? std::string("none") : "'" + input::escape(fmt->second) + "'"));
  }
  const double rate = s.sample_rate_Hz();
  if (!(rate > 0)) throw CsvError(source + ": sample_rate_Hz must be > 0");
  const std::size_t tcol = t.require("time_s");
  std::vector<std::size_t> ref_c, cur_c, pred_c;
  for (std::size_t c = 0; c < t.columns.size(); ++c) {
    const std::string& n = t.columns[c];
    if (c == tcol) continue;
    if (n.rfind("ref_", 0) == 0) {
      s.ref_columns.push_back(n.substr(4));
      ref_c.push_back(c);
    } else if (n.rfind("current_", 0) == 0 && n.size() > 10 && n.substr(n.size() - 2) == "_A") {
      s.channels.push_back(n.substr(8, n.size() - 10));
      cur_c.push_back(c);
    } else if (n.rfind("pred_", 0) == 0) {
      s.pred_columns.push_back(n.substr(5));
      pred_c.push_back(c);
    } else {
      throw CsvError(source + ":" + std::to_string(t.header_line) + ": column '" + input::escape(n) +
                     "' is not part of a schedule (time_s, ref_*, current_<channel>_A, pred_*)");
    }
  }
  if (cur_c.empty()) {
    throw CsvError(source + ":" + std::to_string(t.header_line) +
                   ": a schedule needs at least one current_<channel>_A column");
  }
  if (t.rows.empty()) throw CsvError(source + ": schedule has no rows");
  s.ref.assign(ref_c.size(), {});
  s.current_A.assign(cur_c.size(), {});
  s.pred.assign(pred_c.size(), {});
  const double dt = 1.0 / rate;
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    const double time = t.rows[r][tcol];
    if (r > 0) {
      const double step = time - s.time_s.back();
      if (std::abs(step - dt) > 1e-6 * dt + 1e-9) {
        throw CsvError(source + ":" + std::to_string(t.line_numbers[r]) + ": time_s " +
                       format_number(time) + " is " + format_number(step) +
                       " s after the previous row; the schedule's sample period is " +
                       format_number(dt) + " s");
      }
    }
    s.time_s.push_back(time);
    s.line_numbers.push_back(t.line_numbers[r]);
    for (std::size_t i = 0; i < ref_c.size(); ++i) s.ref[i].push_back(t.rows[r][ref_c[i]]);
    for (std::size_t i = 0; i < cur_c.size(); ++i) s.current_A[i].push_back(t.rows[r][cur_c[i]]);
    for (std::size_t i = 0; i < pred_c.size(); ++i) s.pred[i].push_back(t.rows[r][pred_c[i]]);
  }
  return s;
}

Schedule read_schedule_file(const std::string& path) {
  return parse_schedule(input::read_file<CsvError>(path, input::kMaxCsvBytes, "schedule file"), path);
}

void write_schedule(std::ostream& os, const Schedule& s) {
  std::vector<std::string> cols = {"time_s"};
  for (const auto& c : s.ref_columns) cols.push_back("ref_" + c);
  for (const auto& c : s.channels) cols.push_back("current_" + c + "_A");
  for (const auto& c : s.pred_columns) cols.push_back("pred_" + c);
  std::vector<std::vector<std::string>> rows;
  rows.reserve(s.time_s.size());
  for (std::size_t r = 0; r < s.time_s.size(); ++r) {
    std::vector<std::string> row = {format_number(s.time_s[r])};
    for (const auto& v : s.ref) row.push_back(format_number(v[r]));
    for (const auto& v : s.current_A) row.push_back(format_number(v[r]));
    for (const auto& v : s.pred) row.push_back(format_number(v[r]));
    rows.push_back(std::move(row));
  }
  std::map<std::string, std::string> meta = s.metadata;
  meta["format"] = kScheduleFormat;
  write_csv(os, cols, rows, meta);
}

}  // namespace smactl::trajectories
