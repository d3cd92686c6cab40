// Speed of the three constitutive drivers (models/include/smactl/models/constitutive.hpp) for the
// default material, one step at a time with the state carried from step to step, as the
// simulator and `smactl model eval` use them. Target (docs/performance.md): >= 1e7 strain-driven
// updates per second on one core.
//
// The history: a 4096-point random walk of strain in [0, 0.06] and temperature in [20, 100] C,
// reflected at the bounds, which crosses the hysteresis loop many times (the counters report how
// many steps end on the AM and MA sides). The stress / strain-stress inputs of the other two
// drivers come from a forward run of the strain driver over the same walk, so every driver
// follows the same path through the loop.
#include <smactl/models/constitutive.hpp>
#include <smactl/models/material.hpp>

#include <benchmark/benchmark.h>

#include <random>
#include <vector>

namespace {

using smactl::models::Branch;
using smactl::models::DriverResult;
using smactl::models::DriverStatus;
using smactl::models::Material;
using smactl::models::WireState;

constexpr int kPoints = 4096;
constexpr double kStrainMin = 0.0, kStrainMax = 0.06;
constexpr double kThetaMin_C = 20.0, kThetaMax_C = 100.0;

struct History {
  std::vector<double> strain, theta_C, stress_Pa;
  int am_steps = 0, ma_steps = 0;
};

double reflect(double x, double lo, double hi) {
  while (x < lo || x > hi) x = x < lo ? 2 * lo - x : 2 * hi - x;
  return x;
}

const History& history() {
  static const History h = [] {
    History out;
    const Material& mat = smactl::models::default_material();
    std::mt19937_64 rng(4096);
    std::normal_distribution<double> de(0.0, 0.0025), dtheta(0.0, 2.0);
    double e = 0.0, th = 60.0;
    WireState<double> s{0.0, 0.0, th};
    for (int i = 0; i < kPoints; ++i) {
      e = reflect(e + de(rng), kStrainMin, kStrainMax);
      th = reflect(th + dtheta(rng), kThetaMin_C, kThetaMax_C);
      const DriverResult<double> r = smactl::models::stress_from_strain(mat.coeffs, s, e, th);
      s = r.state;
      out.strain.push_back(e);
      out.theta_C.push_back(th);
      out.stress_Pa.push_back(r.stress_Pa);
      out.am_steps += r.branch == Branch::am;
      out.ma_steps += r.branch == Branch::ma;
    }
    return out;
  }();
  return h;
}

void report(benchmark::State& state, int not_ok) {
  const History& h = history();
  state.SetItemsProcessed(state.iterations() * kPoints);
  state.counters["AM_steps"] = h.am_steps;
  state.counters["MA_steps"] = h.ma_steps;
  if (not_ok >= 0) state.counters["not_ok_steps"] = not_ok;
}

// Strain + temperature -> stress (the simulator's step).
void BM_StressFromStrain(benchmark::State& state) {
  const Material& mat = smactl::models::default_material();
  const History& h = history();
  for (auto _ : state) {
    WireState<double> s{0.0, 0.0, h.theta_C[0]};
    for (int i = 0; i < kPoints; ++i) {
      const DriverResult<double> r =
          smactl::models::stress_from_strain(mat.coeffs, s, h.strain[i], h.theta_C[i]);
      benchmark::DoNotOptimize(r.stress_Pa);
      s = r.state;
    }
    benchmark::DoNotOptimize(s);
  }
  report(state, -1);
}
BENCHMARK(BM_StressFromStrain);

// Stress + temperature -> strain.
void BM_StrainFromStress(benchmark::State& state) {
  const Material& mat = smactl::models::default_material();
  const History& h = history();
  for (auto _ : state) {
    WireState<double> s{0.0, 0.0, h.theta_C[0]};
    for (int i = 0; i < kPoints; ++i) {
      const DriverResult<double> r =
          smactl::models::strain_from_stress(mat.coeffs, s, h.stress_Pa[i], h.theta_C[i]);
      benchmark::DoNotOptimize(r.strain);
      s = r.state;
    }
    benchmark::DoNotOptimize(s);
  }
  report(state, -1);
}
BENCHMARK(BM_StrainFromStress);

// Strain + stress -> temperature (the inverse the open loop needs).
void BM_TemperatureFromStrainStress(benchmark::State& state) {
  const Material& mat = smactl::models::default_material();
  const smactl::models::TemperatureDriverOptions opt = mat.temperature_driver_options();
  const History& h = history();
  int not_ok = 0;
  for (auto _ : state) {
    WireState<double> s{0.0, 0.0, h.theta_C[0]};
    not_ok = 0;
    for (int i = 0; i < kPoints; ++i) {
      const DriverResult<double> r = smactl::models::temperature_from_strain_stress(
          mat.coeffs, s, h.strain[i], h.stress_Pa[i], opt);
      benchmark::DoNotOptimize(r.state.theta_C);
      not_ok += r.status != DriverStatus::ok;
      if (r.status != DriverStatus::no_solution) s = r.state;
    }
    benchmark::DoNotOptimize(s);
  }
  report(state, not_ok);
}
BENCHMARK(BM_TemperatureFromStrainStress);

}  // namespace
