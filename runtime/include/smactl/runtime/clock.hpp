// Time for the loop: the monotonic clock with absolute-deadline sleeps (clock_nanosleep,
// TIMER_ABSTIME), or a simulated clock that jumps to each deadline (runs as fast as it computes,
// lateness 0, logs reproducible).
#pragma once

#include <cstdint>

namespace smactl::runtime {

class Clock {
 public:
  virtual ~Clock() = default;
  virtual std::int64_t now_ns() = 0;
  /// Returns at or after deadline_ns (never early).
  virtual void sleep_until_ns(std::int64_t deadline_ns) = 0;
  virtual bool simulated() const = 0;
};

class MonotonicClock final : public Clock {
 public:
  std::int64_t now_ns() override;
  void sleep_until_ns(std::int64_t deadline_ns) override;
  bool simulated() const override { return false; }
};

class SimulatedClock final : public Clock {
 public:
  std::int64_t now_ns() override { return now_; }
  void sleep_until_ns(std::int64_t deadline_ns) override {
    if (deadline_ns > now_) now_ = deadline_ns;
  }
  bool simulated() const override { return true; }
  /// Test hook: moves time on (a stalled tick in simulated time).
  void advance_ns(std::int64_t dt) { now_ += dt; }

 private:
  std::int64_t now_ = 0;
};

}  // namespace smactl::runtime
