// Single-producer single-consumer ring of fixed-width records, preallocated: the real-time loop
// pushes without allocating, locking or blocking; the log thread pops. One atomic index per
// side (acquire/release), one slot kept free to tell full from empty.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstring>
#include <span>
#include <vector>

namespace smactl::runtime {

template <class T>
class SpscRing {
 public:
  /// capacity records of `width` values each (allocates here, never afterwards).
  SpscRing(std::size_t capacity, std::size_t width)
      : width_(width), slots_(capacity + 1), data_((capacity + 1) * width) {}

  std::size_t width() const { return width_; }
  std::size_t capacity() const { return slots_ - 1; }

  /// Producer: copies one record in; false (nothing written) when full.
  bool try_push(std::span<const T> record) {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    const std::size_t next = head + 1 == slots_ ? 0 : head + 1;
    if (next == tail_.load(std::memory_order_acquire)) return false;
    std::memcpy(&data_[head * width_], record.data(), width_ * sizeof(T));
    head_.store(next, std::memory_order_release);
    return true;
  }
  /// Consumer: copies the oldest record out; false when empty.
  bool try_pop(std::span<T> record) {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    if (tail == head_.load(std::memory_order_acquire)) return false;
    std::memcpy(record.data(), &data_[tail * width_], width_ * sizeof(T));
    tail_.store(tail + 1 == slots_ ? 0 : tail + 1, std::memory_order_release);
    return true;
  }
  bool empty() const {
    return tail_.load(std::memory_order_acquire) == head_.load(std::memory_order_acquire);
  }

 private:
  std::size_t width_, slots_;
  std::vector<T> data_;
  alignas(64) std::atomic<std::size_t> head_{0};
  alignas(64) std::atomic<std::size_t> tail_{0};
};

}  // namespace smactl::runtime
