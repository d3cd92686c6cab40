// A DAQ test double with a first-order plant behind it, for the runtime's tests and benchmarks:
// y_{k+1} = a y_k + (1 - a) gain_per_A2 I_k |I_k| (zero-order hold, one output, one channel).
// It records what it was sent; nothing in it allocates, so it serves the allocation tests too.
#pragma once

#include <smactl/runtime/config.hpp>
#include <smactl/runtime/daq.hpp>

#include <algorithm>
#include <cmath>
#include <span>

namespace smactl::test {

class FirstOrderDaq final : public runtime::Daq {
 public:
  /// `a` is the pole per sample (0 < a < 1), `gain_per_A2` the output per A² at steady state.
  explicit FirstOrderDaq(double pole = 0.8, double gain_A2 = 0.01)
      : a(pole), gain_per_A2(gain_A2) {}

  double a, gain_per_A2, y = 0;
  double max_abs_written = 0, last_written = -1;
  int zero_calls = 0, writes = 0;
  const char* name() const override { return "first-order"; }

 protected:
  runtime::DaqStatus do_open() override { return runtime::DaqStatus::ok; }
  runtime::DaqStatus do_configure(const runtime::RuntimeConfig&) override {
    return runtime::DaqStatus::ok;
  }
  runtime::DaqStatus do_read(std::span<double> out) override {
    out[0] = y;
    return runtime::DaqStatus::ok;
  }
  runtime::DaqStatus do_write(std::span<const double> c, std::span<double> w) override {
    w[0] = c[0];
    max_abs_written = std::max(max_abs_written, std::abs(c[0]));
    last_written = c[0];
    ++writes;
    y = a * y + (1 - a) * gain_per_A2 * c[0] * std::abs(c[0]);
    return runtime::DaqStatus::ok;
  }
  runtime::DaqStatus do_zero() override {
    ++zero_calls;
    last_written = 0;
    return runtime::DaqStatus::ok;
  }
  void do_close() override {}
};

inline constexpr double kFirstOrderKp = 50, kFirstOrderTi_s = 0.2;  // A^2/m, s

/// The runtime configuration the first-order plant is tested with: one output q (mm), one wire
/// channel (PI kp 50 A^2/m, Ti 0.2 s, Table 3.3's wire), 100 Hz, a 100 C temperature limit.
inline runtime::RuntimeConfig first_order_config() {
  runtime::RuntimeConfig c;
  c.rig_name = "fake";
  c.sample_rate_Hz = 100;
  c.ambient_C = 22;
  runtime::OutputConfig o;
  o.name = "q";
  o.file_unit = "mm";
  o.file_per_si = 1e3;
  c.outputs.push_back(o);
  runtime::ChannelConfig ch;
  ch.name = "wire";
  ch.output = 0;
  ch.output_sign = 1;  // heating raises y here
  ch.max_current_A = 1.0;
  ch.kp = kFirstOrderKp;
  ch.ti_s = kFirstOrderTi_s;
  ch.positive_wire = {4.0, 250.0};  // Table 3.3's wire
  c.channels.push_back(ch);
  c.safety.max_temperature_C = 100;
  return c;
}

}  // namespace smactl::test
