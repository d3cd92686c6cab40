#include <smactl/models/simulate.hpp>

#include <cassert>
#include <cmath>
#include <stdexcept>

namespace smactl::models {

std::size_t RunLog::column(const std::string& name) const {
  for (std::size_t i = 0; i < columns.size(); ++i) {
    if (columns[i] == name) return i;
  }
  throw std::out_of_range("run log has no column '" + name + "'");
}

std::vector<std::string> run_log_columns(const VirtualRig& rig) {
  std::vector<std::string> cols = {"time_s"};
  for (const OutputInfo& o : rig.outputs()) cols.push_back("meas_" + o.name + "_" + o.file_unit);
  for (const OutputInfo& o : rig.outputs()) cols.push_back("true_" + o.name + "_" + o.file_unit);
  for (const ChannelInfo& c : rig.channels()) cols.push_back("current_" + c.name + "_A");
  for (const std::string& w : rig.plant().wire_names()) {
    cols.push_back("temperature_" + w + "_C");
    cols.push_back("m_" + w);
    cols.push_back("stress_" + w + "_MPa");
  }
  return cols;
}

void append_log_row(const VirtualRig& rig, double time_s, std::span<const double> written_A,
                    RunLog& log) {
  const std::size_t n_out = rig.outputs().size();
  std::vector<double> meas(n_out), truth(n_out);
  std::vector<WireReport> wires(rig.plant().wire_names().size());
  rig.measure(meas);
  rig.plant().outputs_si(truth);
  rig.plant().wire_reports(wires);
  std::vector<double> row;
  row.reserve(log.columns.size());
  row.push_back(time_s);
  for (std::size_t i = 0; i < n_out; ++i) row.push_back(meas[i] * rig.outputs()[i].file_per_si);
  for (std::size_t i = 0; i < n_out; ++i) row.push_back(truth[i] * rig.outputs()[i].file_per_si);
  for (double c : written_A) row.push_back(c);
  for (const WireReport& w : wires) {
    row.push_back(w.temperature_C);
    row.push_back(w.m);
    row.push_back(w.stress_Pa * 1e-6);
  }
  assert(log.columns.empty() || row.size() == log.columns.size());
  log.rows.push_back(std::move(row));
}

RunLog simulate_open_loop(VirtualRig& rig, const CurrentSeries& input) {
  const std::size_t n_ch = rig.channels().size();
  if (input.time_s.empty()) throw std::invalid_argument("simulate: the input has no rows");
  assert(input.current_A.size() == input.time_s.size());
  RunLog log;
  log.columns = run_log_columns(rig);
  const double dt = rig.sample_period_s();
  const double t0 = input.time_s.front(), t1 = input.time_s.back();
  const long n = static_cast<long>(std::floor((t1 - t0) / dt + 1e-9));
  std::vector<double> command(n_ch), written(n_ch);
  std::size_t row = 0;
  for (long k = 0; k <= n; ++k) {
    const double t = t0 + k * dt;
    while (row + 1 < input.time_s.size() && input.time_s[row + 1] <= t + 1e-9 * dt) ++row;
    bool clamped = false;
    for (std::size_t c = 0; c < n_ch; ++c) {
      command[c] = input.current_A[row][c];
      clamped |= rig.da_output(static_cast<int>(c), command[c], written[c]);
    }
    append_log_row(rig, t, written, log);
    if (clamped) ++log.saturated_samples;
    if (k == n) break;
    rig.apply(command, dt, written);
  }
  return log;
}

}  // namespace smactl::models
