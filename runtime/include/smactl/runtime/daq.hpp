// The DAQ interface (lifecycle after ros2_control's hardware components):
//
//   unopened --open()--> open --configure(cfg)--> configured --start()--> active
//   active --stop()--> configured (zero current written)      any --close()--> closed
//
// Every call returns a DaqStatus; a call in the wrong state returns wrong_state and changes
// nothing. read() and write() are legal only while active and are called from the real-time
// loop: backends must not allocate, lock or print in them. Values cross the interface in SI
// (outputs: m, rad, 1/m; currents: A, signed for a two-wire channel). A backend explains its
// last non-ok status in error_message() (called outside the loop).
#pragma once

#include <smactl/runtime/config.hpp>

#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace smactl::runtime {

enum class DaqState : std::uint8_t { unopened, open, configured, active, closed };
enum class DaqStatus : std::uint8_t {
  ok,
  wrong_state,   ///< the call is not allowed in the current state
  no_device,     ///< open(): the device or the rig-sim server is not there
  config_error,  ///< configure(): the mapping does not fit the device
  read_error,
  write_error,
  timeout,       ///< a remote backend did not answer in time
};
const char* to_string(DaqState s);
const char* to_string(DaqStatus s);

class Daq {
 public:
  virtual ~Daq() = default;
  Daq() = default;
  Daq(const Daq&) = delete;
  Daq& operator=(const Daq&) = delete;

  DaqState state() const { return state_; }
  virtual const char* name() const = 0;
  /// Why the last call did not return ok (empty if it did not say).
  const char* error_message() const { return error_; }

  DaqStatus open();
  DaqStatus configure(const RuntimeConfig& cfg);
  DaqStatus start();
  /// Sensor values now, one per configured output (SI).
  DaqStatus read(std::span<double> outputs_si);
  /// Sends the currents (A) and holds them until the next write; `written_A` receives what the
  /// converter actually produces (quantised), one per channel.
  DaqStatus write(std::span<const double> current_A, std::span<double> written_A);
  /// Writes zero current to every channel and leaves the active state; when the zero write does
  /// not return ok the DAQ stays active, so that stop() can be tried again (and close() tries).
  DaqStatus stop();
  /// Zero on every channel from a signal handler or another thread, while the loop may be in a
  /// call: only async-signal-safe system calls on state prepared before (a pre-armed datagram,
  /// an ioctl). True if the backend sent it; the default cannot and returns false (then only the
  /// rig's own watchdog zeroes the outputs: docs/runtime.md).
  virtual bool signal_safe_zero() noexcept { return false; }
  /// Writes zero current if still active, releases the device.
  DaqStatus close();

  /// Extra log columns a backend can offer (the simulated rig: true outputs, wire states).
  /// Names are fixed after configure(); diagnostics() fills one value per name, sampled at the
  /// last read().
  virtual const std::vector<std::string>& diagnostic_names() const { return no_names_; }
  virtual void diagnostics(std::span<double> /*out*/) const {}

 protected:
  virtual DaqStatus do_open() = 0;
  virtual DaqStatus do_configure(const RuntimeConfig& cfg) = 0;
  virtual DaqStatus do_start() { return DaqStatus::ok; }
  virtual DaqStatus do_read(std::span<double> outputs_si) = 0;
  virtual DaqStatus do_write(std::span<const double> current_A, std::span<double> written_A) = 0;
  virtual DaqStatus do_zero() = 0;  ///< zero current on every channel
  virtual void do_close() = 0;
  /// For backends: records why a call failed (printf format into a fixed buffer: no
  /// allocation, usable inside read/write) and returns s.
  [[gnu::format(printf, 3, 4)]] DaqStatus fail(DaqStatus s, const char* format, ...);

 private:
  DaqState state_ = DaqState::unopened;
  std::size_t n_out_ = 0, n_ch_ = 0;
  char error_[256] = {};
  std::vector<std::string> no_names_;
};

/// A DAQ decorator: drives the lifecycle of an unopened `inner` backend and forwards every call
/// and its error message to it. Decorators (fault injection, the frame's camera) override the
/// calls they change and call the forwarding ones for the rest.
class ForwardingDaq : public Daq {
 public:
  explicit ForwardingDaq(Daq& inner) : inner_(inner) {}
  const char* name() const override { return inner_.name(); }
  const std::vector<std::string>& diagnostic_names() const override { return inner_.diagnostic_names(); }
  void diagnostics(std::span<double> out) const override { inner_.diagnostics(out); }
  bool signal_safe_zero() noexcept override { return inner_.signal_safe_zero(); }

 protected:
  DaqStatus do_open() override { return forward(inner_.open()); }
  DaqStatus do_configure(const RuntimeConfig& cfg) override { return forward(inner_.configure(cfg)); }
  DaqStatus do_start() override { return forward(inner_.start()); }
  DaqStatus do_read(std::span<double> outputs_si) override { return forward(inner_.read(outputs_si)); }
  DaqStatus do_write(std::span<const double> current_A, std::span<double> written_A) override {
    return forward(inner_.write(current_A, written_A));
  }
  DaqStatus do_zero() override { return forward(inner_.stop()); }
  void do_close() override { inner_.close(); }
  /// s, with the inner backend's message recorded when it is not ok (no allocation).
  DaqStatus forward(DaqStatus s) { return s == DaqStatus::ok ? s : fail(s, "%s", inner_.error_message()); }

  Daq& inner_;
};

}  // namespace smactl::runtime
