// Fit times of `identify thermal` and `identify beam-thermal` on the shipped synthetic
// transients (examples/logs/, docs/identification.md). One iteration = one complete fit
// (initial guess, Ceres solve, covariance and identifiability analysis), logs already read.
//   BM_LumpedThermalFit: 3 wire logs x 1201 samples, tau, c, theta_inf (+ 3 initial temperatures),
//     automatic differentiation. Aim: under 0.1 s.
//   BM_BeamThermalFit/<refinement>: 2 beam logs x 1501 rows (2 surfaces each), c_p, kappa, H,
//     theta_inf (+ 2 initial temperatures), central differences through the FEM rebuilt per
//     parameter set, FEM step 0.2 s (the logs' step).
#include <smactl/identify/thermal.hpp>
#include <smactl/models/rig.hpp>

#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#ifndef SMACTL_SOURCE_DIR
#error "SMACTL_SOURCE_DIR (the repository root) must be defined by the build"
#endif

namespace {

namespace id = smactl::identify;

std::string example(const std::string& name) {
  return std::string(SMACTL_SOURCE_DIR) + "/examples/logs/" + name;
}

void BM_LumpedThermalFit(benchmark::State& state) {
  const std::vector<id::TransientLog> logs{id::read_transient_log(example("transient-0.3A.csv")),
                                           id::read_transient_log(example("transient-0.5A.csv")),
                                           id::read_transient_log(example("transient-0.7A.csv"))};
  for (auto _ : state) {
    const id::ThermalFit fit = id::fit_lumped_thermal(logs);
    benchmark::DoNotOptimize(fit.model.tau_s);
  }
}
BENCHMARK(BM_LumpedThermalFit)->Unit(benchmark::kMillisecond);

void BM_BeamThermalFit(benchmark::State& state) {
  const smactl::models::Rig rig = smactl::models::resolve_rig("beam");
  const std::vector<id::BeamTransientLog> logs{
      id::read_beam_transient_log(example("beam-transient-0.3A.csv")),
      id::read_beam_transient_log(example("beam-transient-0.61A.csv"))};
  id::BeamThermalFitOptions o;
  o.refinement = static_cast<int>(state.range(0));
  o.max_step_s = 0.2;
  for (auto _ : state) {
    const id::BeamThermalFit fit =
        id::fit_beam_thermal(logs, rig.beam->section, rig.beam->thermal, o);
    benchmark::DoNotOptimize(fit.properties.heat_transfer_W_per_m2K);
  }
}
BENCHMARK(BM_BeamThermalFit)->Arg(1)->Arg(2)->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace
