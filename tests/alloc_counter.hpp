// Counting replacements of the global operator new/delete for the allocation tests: they count
// only on a thread that has switched counting on (start_counting / stop_counting, e.g. as
// RunOptions' on_loop_enter / on_loop_exit around the loop thread's ticks). Include this in
// exactly one translation unit of an executable of its own: the replaced operators then touch
// nothing else.
#pragma once

#include <atomic>
#include <cstdlib>
#include <new>

namespace alloc_counter {
inline thread_local bool t_counting = false;
inline std::atomic<long> g_allocations{0};

inline void start_counting() {
  g_allocations = 0;
  t_counting = true;
}
inline void stop_counting() { t_counting = false; }
}  // namespace alloc_counter

void* operator new(std::size_t n) {
  if (alloc_counter::t_counting) alloc_counter::g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  if (alloc_counter::t_counting) alloc_counter::g_allocations.fetch_add(1, std::memory_order_relaxed);
  return std::malloc(n ? n : 1);
}
void* operator new[](std::size_t n, const std::nothrow_t& t) noexcept { return operator new(n, t); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
