// The `sim` DAQ backend: the virtual rig (models/virtual_rig.hpp) behind the DAQ interface,
// in-process. read() samples its sensors; write() passes the DA and holds the currents for one
// sample period (the plant advances then), so the plant runs in lock-step with the loop, in
// simulated time or paced by a real clock. Diagnostics: the plant's true outputs and per wire
// temperature, martensite fraction and stress (the columns `smactl simulate` has always logged).
#pragma once

#include <smactl/models/virtual_rig.hpp>
#include <smactl/runtime/daq.hpp>

namespace smactl::runtime {

class SimDaq final : public Daq {
 public:
  /// Drives `rig` from its current state (it is not reset); the rig must outlive this object.
  explicit SimDaq(models::VirtualRig& rig) : rig_(rig) {}
  const char* name() const override { return "sim"; }
  const std::vector<std::string>& diagnostic_names() const override { return names_; }
  void diagnostics(std::span<double> out) const override;
  /// The plant lives in this process: the signal that ends the process ends its current too.
  bool signal_safe_zero() noexcept override { return true; }

 protected:
  DaqStatus do_open() override { return DaqStatus::ok; }
  DaqStatus do_configure(const RuntimeConfig& cfg) override;
  DaqStatus do_read(std::span<double> outputs_si) override;
  DaqStatus do_write(std::span<const double> current_A, std::span<double> written_A) override;
  DaqStatus do_zero() override;
  void do_close() override {}

 private:
  models::VirtualRig& rig_;
  double dt_s_ = 0;
  std::vector<std::string> names_;
  std::vector<double> truth_;
  std::vector<models::WireReport> wires_;
};

}  // namespace smactl::runtime
