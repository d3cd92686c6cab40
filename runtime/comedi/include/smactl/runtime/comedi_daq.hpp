// The `comedi:/dev/comediN` backend: analog inputs and outputs through comedilib, by
// subdevice, channel, range and reference from the rig file's `daq:` section. Raw samples go
// through the device's calibration polynomial (a soft-calibration file, the device's default
// calibration for soft-calibrated boards, or the hardware-calibrated converter) to volts, then
// to physical units with the channel's offset and per-volt scale (file units: mm, rad, per_m, A).
// Without the device open() fails with no_device and a message naming it. Not exercised against
// real hardware here: the machines of this project have no DAQ card.
#pragma once

#include <smactl/runtime/daq.hpp>

#include <memory>
#include <string>

namespace smactl::runtime {

class ComediDaq final : public Daq {
 public:
  explicit ComediDaq(std::string device);
  ~ComediDaq() override;
  const char* name() const override { return "comedi"; }
  const std::string& device() const { return device_; }
  /// Zero on every output with a bare ioctl per channel on codes prepared at configure (the
  /// INSN_WRITE that comedi_data_write issues); false before configure or after close.
  bool signal_safe_zero() noexcept override;

 protected:
  DaqStatus do_open() override;
  DaqStatus do_configure(const RuntimeConfig& cfg) override;
  DaqStatus do_read(std::span<double> outputs_si) override;
  DaqStatus do_write(std::span<const double> current_A, std::span<double> written_A) override;
  DaqStatus do_zero() override;
  void do_close() override;

 private:
  struct Impl;
  std::string device_;
  std::unique_ptr<Impl> impl_;
};

/// "comedi:/dev/comedi0" -> "/dev/comedi0"; "comedi" -> the rig file's daq.device. Throws
/// std::invalid_argument when neither names a device.
std::string comedi_device(const std::string& spec, const std::string& rig_device);

}  // namespace smactl::runtime
