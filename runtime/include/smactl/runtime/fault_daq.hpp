// Fault injection around any DAQ (after ros2_control's fake hardware): a read or write error,
// a stuck or jumping sensor, a stalled tick, at a chosen tick. Used by the tests and by
// `smactl run --fault` on the simulated backends.
#pragma once

#include <smactl/runtime/daq.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace smactl::runtime {

enum class FaultKind : std::uint8_t { read_error, write_error, stuck, jump, stall };

struct Fault {
  FaultKind kind = FaultKind::read_error;
  std::int64_t tick = 0;   ///< first tick it acts on (0-based read/write call count)
  std::int64_t ticks = 1;  ///< how many ticks (read/write errors, stall once); stuck: until the end
  double value = 0;        ///< jump: added to output 0 (SI); stall: seconds slept in read()
};
/// The longest stall --fault accepts, s.
inline constexpr double kMaxStall_s = 60;

/// "read-error@50", "write-error@50", "stuck@30", "jump@40:0.005", "stall@20:0.3"
/// ("KIND@TICK[xCOUNT][:VALUE]"). Throws std::invalid_argument naming the text; refuses (std::invalid_argument, text escaped) TICK or COUNT
/// that is not a whole number up to 2^40, a VALUE that is not a finite number, and a stall
/// outside (0, kMaxStall_s].
Fault parse_fault(const std::string& text);

class FaultInjectingDaq final : public ForwardingDaq {
 public:
  /// `inner` must be unopened; this object drives its lifecycle. `sleep` is called for stalls
  /// (real sleep by default; tests pass a simulated-clock advance).
  FaultInjectingDaq(Daq& inner, std::vector<Fault> faults, void (*sleep)(double s) = nullptr);
  std::int64_t reads() const { return reads_; }

 protected:
  DaqStatus do_configure(const RuntimeConfig& cfg) override;
  DaqStatus do_read(std::span<double> outputs_si) override;
  DaqStatus do_write(std::span<const double> current_A, std::span<double> written_A) override;

 private:
  bool active(FaultKind k, std::int64_t n, const Fault** which = nullptr) const;
  std::vector<Fault> faults_;
  void (*sleep_)(double);
  std::int64_t reads_ = 0, writes_ = 0;
  std::vector<double> stuck_value_;
  bool stuck_captured_ = false;
};

}  // namespace smactl::runtime
