// No heap allocation inside the real-time loop: global operator new/delete are replaced by
// counting versions that count only on a thread that has switched counting on; RunOptions'
// on_loop_enter / on_loop_exit hooks switch it on for the loop thread between the first and
// the last tick. The log thread (which formats text and allocates) is not counted: it is not
// the loop. Its own executable, so that the replaced operators (alloc_counter.hpp) touch
// nothing else.
#include <smactl/models/rig.hpp>
#include <smactl/models/virtual_rig.hpp>
#include <smactl/runtime/clock.hpp>
#include <smactl/runtime/daq.hpp>
#include <smactl/runtime/log_sink.hpp>
#include <smactl/runtime/loop.hpp>
#include <smactl/runtime/rig_config.hpp>
#include <smactl/runtime/sim_daq.hpp>

#include <gtest/gtest.h>

#include "alloc_counter.hpp"
#include "first_order_daq.hpp"

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>

using alloc_counter::g_allocations;
using alloc_counter::start_counting;
using alloc_counter::stop_counting;

namespace {

namespace rt = smactl::runtime;

TEST(RuntimeAlloc, CountingWorks) {
  start_counting();
  void* p = ::operator new(16);  // an explicit call: not elided like a new-expression may be
  stop_counting();
  ::operator delete(p);
  EXPECT_EQ(g_allocations.load(), 1);  // the counter sees an allocation on this thread
}

TEST(RuntimeAlloc, NoAllocationAcrossTwentyThousandTicks) {
  rt::RuntimeConfig c;
  c.rig_name = "plant";
  c.sample_rate_Hz = 1000;
  c.outputs.push_back({});
  c.outputs[0].name = "q";
  c.outputs[0].file_unit = "mm";
  c.outputs[0].file_per_si = 1e3;
  c.outputs[0].min_si = -1;
  c.outputs[0].max_si = 1;
  c.outputs[0].max_step_si = 0.5;
  c.outputs[0].max_tracking_error_si = 1e-6;  // fires: events go through the ring too
  c.channels.push_back({});
  c.channels[0].name = "wire";
  c.channels[0].output_sign = 1;
  c.channels[0].kp = 50;
  c.channels[0].ti_s = 0.2;
  c.channels[0].positive_wire = {4.0, 250.0};
  c.safety.tracking = rt::Policy::warn;
  rt::ScheduleData s;
  s.source = "mem";
  s.format = "smactl-schedule/1";
  s.sample_rate_Hz = 1000;
  s.ref_si.assign(1, {});
  s.current_A.assign(1, {});
  for (int k = 0; k < 20000; ++k) {
    s.time_s.push_back(k * 1e-3);
    s.ref_si[0].push_back(k % 2000 < 1000 ? 1e-3 : 2e-3);
    s.current_A[0].push_back(0.3);
  }
  smactl::test::FirstOrderDaq d(0.9);  // nothing in it allocates
  ASSERT_EQ(d.open(), rt::DaqStatus::ok);
  rt::SimulatedClock clock;
  rt::MemoryLogSink log;
  rt::RunOptions opt;
  opt.on_loop_enter = start_counting;
  opt.on_loop_exit = stop_counting;
  const rt::RunSummary sum = rt::run(c, s, d, clock, log, opt);
  EXPECT_TRUE(sum.completed);
  EXPECT_EQ(sum.ticks, 20000u);
  EXPECT_GT(sum.events, 0u);
  EXPECT_EQ(log.rows.size(), 20001u);  // and the zero current, pushed inside the counted span
  EXPECT_EQ(g_allocations.load(), 0);
}

/// Runs `seconds` of constant currents (one per channel) at the reference `ref_si` on the
/// simulated rig, counting allocations in the loop; the log comes back in `log`.
rt::RunSummary run_counting(const smactl::models::Rig& rig, double seconds, double ref_si,
                            const std::vector<double>& current_A, rt::MemoryLogSink& log) {
  smactl::models::VirtualRig vr(rig);
  const rt::RuntimeConfig c = rt::runtime_config(vr);
  EXPECT_EQ(c.channels.size(), current_A.size());
  rt::ScheduleData s;
  s.source = "mem";
  s.format = "smactl-schedule/1";
  s.rig = rig.name;
  s.sample_rate_Hz = rig.sample_rate_Hz;
  s.ref_si.assign(1, {});
  s.current_A.assign(current_A.size(), {});
  for (int k = 0; k * (1.0 / rig.sample_rate_Hz) < seconds - 1e-9; ++k) {
    s.time_s.push_back(k / rig.sample_rate_Hz);
    s.ref_si[0].push_back(ref_si);
    for (std::size_t ch = 0; ch < current_A.size(); ++ch) s.current_A[ch].push_back(current_A[ch]);
  }
  rt::SimDaq d(vr);
  EXPECT_EQ(d.open(), rt::DaqStatus::ok);
  rt::SimulatedClock clock;
  rt::RunOptions opt;
  opt.on_loop_enter = start_counting;
  opt.on_loop_exit = stop_counting;
  return rt::run(c, s, d, clock, log, opt);
}

TEST(RuntimeAlloc, NoAllocationInTheLoopOnTheSimulatedMassRig) {
  // the sim backend as well: the virtual rig's sensors, DA and plant step (2 s at 20 Hz)
  rt::MemoryLogSink log;
  const rt::RunSummary sum = run_counting(smactl::models::resolve_rig("mass"), 2.0, 8.0e-3, {0.4}, log);
  EXPECT_TRUE(sum.completed);
  EXPECT_EQ(g_allocations.load(), 0);
}

TEST(RuntimeAlloc, NoAllocationInThePerWirePairWithTheSustainedLimit) {
  // the per-wire pair's one PI and the sustained-current filter, on the simulated differential
  // with both wires scheduled at once (5 s at 20 Hz; a 0.3 A sustained limit that binds)
  smactl::models::Rig rig =
      smactl::models::load_rig_file(std::string(SMACTL_SOURCE_DIR) + "/examples/rigs/differential-per-wire.yaml");
  rig.limits.max_sustained_current_A = 0.3;
  rig.limits.sustained_window_s = 1.0;
  rt::MemoryLogSink log;
  const rt::RunSummary sum = run_counting(rig, 5.0, 3.5e-3, {0.5, 0.2}, log);
  EXPECT_TRUE(sum.completed);
  EXPECT_EQ(sum.ticks, 100u);
  bool sustained = false;  // the sustained limit acted
  for (const std::string& e : log.events) sustained |= e.find("kind=sustained_current") != std::string::npos;
  EXPECT_TRUE(sustained);
  EXPECT_EQ(g_allocations.load(), 0);
}

}  // namespace
