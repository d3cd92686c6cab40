// The runtime loop (runtime/loop.hpp): per-tick compute time in simulated time (read, checks,
// PI, clamp, temperature estimate, write, log-ring push; a trivial plant behind the DAQ, so the
// number is the runtime's own cost), the same with the simulated mass rig behind it, and the
// lateness distribution at 1 kHz on the monotonic clock (clock_nanosleep TIMER_ABSTIME).
// Numbers and the machine in docs/runtime.md. This machine is not real-time.
#include <smactl/models/rig.hpp>
#include <smactl/models/virtual_rig.hpp>
#include <smactl/runtime/clock.hpp>
#include <smactl/runtime/loop.hpp>
#include <smactl/runtime/rig_config.hpp>
#include <smactl/runtime/sim_daq.hpp>

#include <benchmark/benchmark.h>

#include "../tests/first_order_daq.hpp"

#include <cmath>

namespace {

namespace rt = smactl::runtime;

class NullSink final : public rt::LogSink {
 public:
  void begin(const std::vector<std::string>&, const std::vector<std::pair<std::string, std::string>>&) override {}
  void row(std::span<const double>) override {}
  void event(const std::string&) override {}
  void end() override {}
};

rt::RuntimeConfig plant_config(double rate_Hz) {
  rt::RuntimeConfig c;
  c.rig_name = "plant";
  c.sample_rate_Hz = rate_Hz;
  c.outputs.push_back({});
  c.outputs[0].name = "q";
  c.outputs[0].file_unit = "mm";
  c.outputs[0].file_per_si = 1e3;
  c.channels.push_back({});
  c.channels[0].name = "wire";
  c.channels[0].output_sign = 1;
  c.channels[0].kp = 50;
  c.channels[0].ti_s = 0.2;
  c.channels[0].positive_wire = {4.0, 250.0};
  // nothing stops a benchmark run: every check still runs, its events are counted
  rt::SafetyConfig& f = c.safety;
  f.overrun = f.temperature = f.sensor_range = f.sensor_stuck = f.sensor_jump = f.tracking = f.daq_error = rt::Policy::warn;
  return c;
}

rt::ScheduleData plant_schedule(double rate_Hz, long n, const std::string& rig = "plant") {
  rt::ScheduleData s;
  s.source = "bench";
  s.format = "smactl-schedule/1";
  s.rig = rig;
  s.sample_rate_Hz = rate_Hz;
  s.ref_si.assign(1, {});
  s.current_A.assign(1, {});
  for (long k = 0; k < n; ++k) {
    s.time_s.push_back(static_cast<double>(k) / rate_Hz);
    s.ref_si[0].push_back(k % 2000 < 1000 ? 1e-3 : 8e-3);
    s.current_A[0].push_back(0.3);
  }
  return s;
}

void BM_TickCompute(benchmark::State& state) {
  const long n = 100000;
  const rt::RuntimeConfig c = plant_config(1000);
  const rt::ScheduleData s = plant_schedule(1000, n);
  rt::RunOptions opt;
  opt.ring_records = static_cast<std::size_t>(n) + 16;  // the producer never waits for the log thread
  std::size_t ticks = 0;
  for (auto _ : state) {
    smactl::test::FirstOrderDaq d(0.99);
    d.open();
    rt::SimulatedClock clock;
    NullSink sink;
    const rt::RunSummary sum = rt::run(c, s, d, clock, sink, opt);
    ticks += sum.ticks;
    if (!sum.completed) state.SkipWithError("the run stopped early");
  }
  // items/s = ticks/s (setup included: thread start, ring allocation); time per tick = 1 / that
  state.SetItemsProcessed(static_cast<std::int64_t>(ticks));
}
BENCHMARK(BM_TickCompute)->Unit(benchmark::kMillisecond);

void BM_TickWithSimulatedMassRig(benchmark::State& state) {
  const double rate = static_cast<double>(state.range(0));
  smactl::models::Rig rig = smactl::models::resolve_rig("mass");
  rig.sample_rate_Hz = rate;
  const long n = static_cast<long>(rate * 2);  // 2 s
  for (auto _ : state) {
    smactl::models::VirtualRig vr(rig);
    const rt::RuntimeConfig c = rt::runtime_config(vr);
    rt::SimDaq d(vr);
    d.open();
    rt::SimulatedClock clock;
    NullSink sink;
    rt::RuntimeConfig cw = c;
    cw.safety.temperature = cw.safety.sensor_stuck = rt::Policy::warn;
    const rt::RunSummary sum = rt::run(cw, plant_schedule(rate, n, "mass"), d, clock, sink);
    if (!sum.completed) state.SkipWithError("the run stopped early");
  }
  state.SetItemsProcessed(state.iterations() * n);
}
BENCHMARK(BM_TickWithSimulatedMassRig)->Arg(20)->Arg(1000)->Unit(benchmark::kMillisecond);

void BM_Lateness1kHz(benchmark::State& state) {
  const long n = 5000;  // 5 s at 1 kHz
  const rt::RuntimeConfig c = plant_config(1000);
  const rt::ScheduleData s = plant_schedule(1000, n);
  rt::RunSummary sum;
  for (auto _ : state) {
    smactl::test::FirstOrderDaq d(0.99);
    d.open();
    rt::MonotonicClock clock;
    NullSink sink;
    rt::RunOptions opt;
    opt.realtime = state.range(0) != 0;
    sum = rt::run(c, s, d, clock, sink, opt);
  }
  state.counters["late_p50_us"] = sum.late_p50_us;
  state.counters["late_p99_us"] = sum.late_p99_us;
  state.counters["late_max_us"] = sum.late_max_us;
  state.counters["overruns"] = sum.overruns;
  state.counters["ticks"] = static_cast<double>(sum.ticks);
  state.counters["realtime_granted"] = sum.realtime_granted;
}
BENCHMARK(BM_Lateness1kHz)->Arg(0)->Arg(1)->Iterations(1)->Unit(benchmark::kMillisecond);

}  // namespace
