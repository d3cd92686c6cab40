// Simulated seconds per wall-clock second for each built-in rig (the virtual rig: plant at its
// internal step, DA, sensors). One iteration = one sample period of the rig with a slowly
// varying current on every channel; the counter `sim_s_per_s` is the real-time factor.
#include <smactl/models/virtual_rig.hpp>

#include <benchmark/benchmark.h>

#include <cmath>
#include <string>
#include <vector>

namespace {

using namespace smactl::models;

void BM_VirtualRig(benchmark::State& state, const std::string& name) {
  const Rig rig = resolve_rig(name);
  VirtualRig vr(rig);
  const std::size_t n_ch = vr.channels().size();
  std::vector<double> cmd(n_ch), y(vr.outputs().size());
  const double dt = vr.sample_period_s();
  long k = 0;
  for (auto _ : state) {
    // 0.1 Hz sine through both signs (single-wire channels take its magnitude)
    const double s = 0.55 * std::sin(2 * M_PI * 0.1 * k * dt);
    for (std::size_t c = 0; c < n_ch; ++c) cmd[c] = vr.channels()[c].is_signed ? s : std::abs(s);
    vr.apply(cmd, dt);
    vr.measure(y);
    benchmark::DoNotOptimize(y.data());
    ++k;
  }
  state.counters["sim_s_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * dt, benchmark::Counter::kIsRate);
}

BENCHMARK_CAPTURE(BM_VirtualRig, mass, std::string("mass"));
BENCHMARK_CAPTURE(BM_VirtualRig, bias_spring, std::string("bias-spring"));
BENCHMARK_CAPTURE(BM_VirtualRig, differential, std::string("differential"));
BENCHMARK_CAPTURE(BM_VirtualRig, finger, std::string("finger"));
BENCHMARK_CAPTURE(BM_VirtualRig, beam, std::string("beam"));
BENCHMARK_CAPTURE(BM_VirtualRig, frame, std::string("frame"));

}  // namespace
