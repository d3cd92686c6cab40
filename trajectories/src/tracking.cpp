#include <smactl/trajectories/csv.hpp>
#include <smactl/trajectories/tracking.hpp>

#include <algorithm>
#include <cmath>
#include <optional>
#include <stdexcept>

namespace smactl::trajectories {

std::string TrackingError::definition() const {
  return ref_column + " - " + actual_column + " after the first " + format_number(after_s) +
         " s (the preparation)";
}

TrackingError tracking_error_after(const std::vector<std::string>& columns,
                                   const std::vector<std::vector<double>>& rows,
                                   const std::string& output, double preparation_s) {
  const auto find = [&](const std::string& name) -> std::ptrdiff_t {
    const auto it = std::find(columns.begin(), columns.end(), name);
    return it == columns.end() ? -1 : it - columns.begin();
  };
  TrackingError out;
  out.after_s = preparation_s;
  out.ref_column = "ref_" + output;
  const std::ptrdiff_t t = find("time_s"), r = find(out.ref_column);
  std::ptrdiff_t y = find("true_" + output);
  out.actual_column = "true_" + output;
  if (y < 0) {
    y = find("meas_" + output);
    out.actual_column = "meas_" + output;
  }
  if (t < 0 || r < 0 || y < 0) {
    throw std::invalid_argument("tracking error of " + output + ": the log needs time_s, ref_" +
                                output + " and true_" + output + " or meas_" + output);
  }
  if (rows.empty()) return out;
  const std::ptrdiff_t late = find("late_us");  // < 0 on a run log's final zero-current row
  const double t0 = rows.front()[static_cast<std::size_t>(t)];
  double sq = 0;
  for (const std::vector<double>& row : rows) {
    if (row[static_cast<std::size_t>(t)] - t0 < preparation_s - 1e-9) continue;
    if (late >= 0 && row[static_cast<std::size_t>(late)] < 0) continue;  // not a tick
    const double ref = row[static_cast<std::size_t>(r)];
    if (std::isnan(ref)) continue;
    const double e = ref - row[static_cast<std::size_t>(y)];
    sq += e * e;
    out.max_abs = std::max(out.max_abs, std::abs(e));
    ++out.samples;
  }
  if (out.samples > 0) out.rms = std::sqrt(sq / static_cast<double>(out.samples));
  return out;
}

double preparation_of(const std::map<std::string, std::string>& metadata,
                      const std::string& source) {
  std::optional<double> v;
  try {
    v = metadata_number(metadata, "preparation_s", source);  // the strict parser
  } catch (const CsvError& e) {
    throw std::invalid_argument(e.what());
  }
  if (!v) return 0;
  if (!(*v >= 0)) {
    throw std::invalid_argument(source + ": metadata 'preparation_s': '" + metadata.at("preparation_s") +
                                "' is not a number of seconds >= 0");
  }
  return *v;
}

}  // namespace smactl::trajectories
