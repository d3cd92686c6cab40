#include <smactl/runtime/sim_daq.hpp>

namespace smactl::runtime {

DaqStatus SimDaq::do_configure(const RuntimeConfig& cfg) {
  if (cfg.outputs.size() != rig_.outputs().size() || cfg.channels.size() != rig_.channels().size()) {
    return fail(DaqStatus::config_error, "sim: rig '%s' has %zu outputs and %zu channels, configuration %zu and %zu",
                rig_.rig().name.c_str(), rig_.outputs().size(), rig_.channels().size(), cfg.outputs.size(),
                cfg.channels.size());
  }
  dt_s_ = cfg.sample_period_s();
  names_.clear();
  for (const models::OutputInfo& o : rig_.outputs()) names_.push_back("true_" + o.name + "_" + o.file_unit);
  for (const std::string& w : rig_.plant().wire_names()) {
    names_.push_back("temperature_" + w + "_C");
    names_.push_back("m_" + w);
    names_.push_back("stress_" + w + "_MPa");
  }
  truth_.assign(rig_.outputs().size(), 0);
  wires_.assign(rig_.plant().wire_names().size(), {});
  return DaqStatus::ok;
}

DaqStatus SimDaq::do_read(std::span<double> y) {
  rig_.measure(y);
  rig_.plant().outputs_si(truth_);
  rig_.plant().wire_reports(wires_);
  return DaqStatus::ok;
}

void SimDaq::diagnostics(std::span<double> out) const {
  std::size_t i = 0;
  for (std::size_t o = 0; o < truth_.size(); ++o) out[i++] = truth_[o] * rig_.outputs()[o].file_per_si;
  for (const models::WireReport& w : wires_) {
    out[i++] = w.temperature_C;
    out[i++] = w.m;
    out[i++] = w.stress_Pa * 1e-6;
  }
}

DaqStatus SimDaq::do_write(std::span<const double> current_A, std::span<double> written_A) {
  rig_.apply(current_A, dt_s_, written_A);
  return DaqStatus::ok;
}

// The plant only moves when a write holds a current for a period: zero is what it gets next.
DaqStatus SimDaq::do_zero() { return DaqStatus::ok; }

}  // namespace smactl::runtime
