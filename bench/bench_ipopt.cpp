// Solve time of `smactl schedule --method ipopt` (docs/ipopt.md; numbers in docs/results/performance.md) against the
// horizon length for the mass rig, and for the frame at 10 s / 50 Hz. Counters: outer and Ipopt
// iterations, the predicted RMS of the exact model simulation (mm, 1/m), feasibility.
#include <smactl/models/plant.hpp>
#include <smactl/optimizer/inverse_model.hpp>
#include <smactl/optimizer/ipopt_schedule.hpp>

#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdlib>

namespace {

namespace md = smactl::models;
namespace op = smactl::optimizer;

md::Rig model(const char* name) {
  md::Rig r = md::resolve_rig(name);
  r.mismatch = md::Mismatch{};
  return r;
}

void report(benchmark::State& state, const op::IpoptResult& res) {
  state.counters["outer"] = res.outer_iterations;
  state.counters["ipopt_iter"] = res.ipopt_iterations;
  state.counters["pred_rms"] = res.predicted_rms;
  state.counters["thesis_rms"] = res.inverse_rms;
  state.counters["feasible"] = res.feasible ? 1 : 0;
}

// Mass rig: a 1.5 mm sinusoid of period 10 s starting at the rig's rest position (no preparation
// segment), repeated to fill the horizon of state.range(0) samples at 20 Hz.
void BM_IpoptMass(benchmark::State& state) {
  const md::Rig r = model("mass");
  const double rest = op::rest_outputs_si(r)[0];
  const double dt = 1.0 / r.sample_rate_Hz;
  op::DesiredMotion m;
  m.outputs_si.assign(1, {});
  for (int k = 0; k < state.range(0); ++k) {
    m.time_s.push_back(k * dt);
    m.outputs_si[0].push_back(rest - 1.5e-3 * (1 - std::cos(2 * M_PI * k * dt / 10.0)));
  }
  op::IpoptOptions o;
  o.preparation_s = 0;
  o.verbose = std::getenv("SMACTL_BENCH_VERBOSE") != nullptr;
  op::IpoptResult res;
  for (auto _ : state) {
    res = op::ipopt_schedule(r, m, o);
    benchmark::DoNotOptimize(res);
  }
  report(state, res);
}
BENCHMARK(BM_IpoptMass)->Arg(200)->Arg(800)->Arg(3200)->Arg(12800)->Unit(benchmark::kMillisecond)->Iterations(1);

// Frame at 50 Hz: the saddle of Table 5.10 (beams +, -, +, -), a 0.2 1/m sinusoid of period 10 s
// over four periods (2000 samples per beam, four beams). Arg 0: the rig file's limits, where the
// thesis open loop is already exact on the model and no NLP is solved; arg 1: a 0.3 A sustained-
// current limit the open loop breaks (it needs 0.34 A), so the four NLPs are solved.
void BM_IpoptFrame(benchmark::State& state) {
  md::Rig r = model("frame");
  r.sample_rate_Hz = 50;
  const double dt = 1.0 / r.sample_rate_Hz;
  op::DesiredMotion m;
  m.outputs_si.assign(4, {});
  const double sign[4] = {1, -1, 1, -1};
  for (int k = 0; k * dt < 40.0 - 1e-9; ++k) {
    m.time_s.push_back(k * dt);
    for (int b = 0; b < 4; ++b) m.outputs_si[b].push_back(sign[b] * 0.2 * std::sin(2 * M_PI * k * dt / 10.0));
  }
  op::IpoptOptions o;
  o.preparation_s = 0;
  o.verbose = std::getenv("SMACTL_BENCH_VERBOSE") != nullptr;
  if (state.range(0) == 1) o.max_sustained_current_A = 0.3;
  op::IpoptResult res;
  for (auto _ : state) {
    res = op::ipopt_schedule(r, m, o);
    benchmark::DoNotOptimize(res);
  }
  report(state, res);
}
BENCHMARK(BM_IpoptFrame)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace
