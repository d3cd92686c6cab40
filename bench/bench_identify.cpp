// Speed of `smactl identify tensile` (identify/tensile.hpp, docs/identification.md): the whole fit — every
// start, the covariance and the identifiability analysis — for the three shipped synthetic
// tensile logs of 2000 samples each (examples/logs/tensile-{22,45,75}C.csv). Aim
// (docs/results/performance.md): under 1 s with the default 8 starts. Also one Ceres solve alone
// (starts = 1) and one model evaluation of the three logs with Jacobian-free doubles.
#include <smactl/identify/logs.hpp>
#include <smactl/identify/tensile.hpp>

#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#ifndef SMACTL_SOURCE_DIR
#error "SMACTL_SOURCE_DIR (the repository root) must be defined by the build"
#endif

namespace {

namespace id = smactl::identify;

const std::vector<id::TensileLog>& logs() {
  static const std::vector<id::TensileLog> l = [] {
    std::vector<id::TensileLog> v;
    for (const int t : {22, 45, 75}) {
      v.push_back(id::read_tensile_log(std::string(SMACTL_SOURCE_DIR) + "/examples/logs/tensile-" +
                                       std::to_string(t) + "C.csv"));
    }
    return v;
  }();
  return l;
}

void BM_FitThreeLogs(benchmark::State& state) {
  id::TensileFitOptions o;
  o.starts = static_cast<int>(state.range(0));
  id::TensileFitResult fit;
  for (auto _ : state) {
    fit = id::fit_tensile(logs(), o);
    benchmark::ClobberMemory();
  }
  state.counters["rms_MPa"] = benchmark::Counter(fit.rms_MPa);
  state.counters["starts"] = benchmark::Counter(static_cast<double>(fit.starts.size()));
  state.counters["samples"] = 6000;
}
BENCHMARK(BM_FitThreeLogs)->Arg(8)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_PredictThreeLogs(benchmark::State& state) {
  const auto& m = smactl::models::default_material();
  for (auto _ : state) {
    for (const auto& l : logs()) benchmark::DoNotOptimize(id::predict_stress_Pa(m, l));
  }
  state.SetItemsProcessed(state.iterations() * 6000);
}
BENCHMARK(BM_PredictThreeLogs)->Unit(benchmark::kMicrosecond);

}  // namespace
