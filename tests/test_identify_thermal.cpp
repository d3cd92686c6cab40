// Tests of identify/thermal.hpp: the transient-log readers (one test per kind of malformed log,
// docs/formats.md "Transient logs"), the lumped fit of 2.39 and the beam fit through the
// cross-section FEM (docs/identification.md), on synthetic transients from known parameters
// that are not the defaults.
//
// This file is also the generator of the shipped synthetic logs examples/logs/transient-*.csv and
// beam-transient-*.csv: with SMACTL_WRITE_SYNTHETIC_TRANSIENTS=1 in the environment the test
// IdentifyThermalSynthetic.ShippedLogsMatchGenerator writes them (scripts/make-synthetic-
// transients.sh does this); without it, it checks that the shipped files are what the generator
// makes (the whole wire logs, the first 20 s of the beam logs, to stay quick under ASan).
#include <smactl/identify/thermal.hpp>
#include <smactl/models/rig.hpp>
#include <smactl/trajectories/csv.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#ifndef SMACTL_SOURCE_DIR
#error "SMACTL_SOURCE_DIR (the repository root) must be defined by the build"
#endif

namespace {

namespace id = smactl::identify;
namespace md = smactl::models;

// ---------------------------------------------------------------------------------------------
// The synthetic truth (docs/identification.md). Not the defaults: the thesis rigs use other
// tau and c, and Table 5.9 has c_p 2500, kappa 0.15, H 22.

constexpr double kTrueTau = 5.2, kTrueC = 230, kTrueAmbient = 23.5;  // s, K/A^2, C
constexpr double kNoiseK = 0.1;
constexpr double kWireRate = 20, kWireDuration = 60, kWireHeatOn = 1, kWireHeatOff = 31;

/// Table 5.9 (the built-in beam rig) scaled: c_p +15 %, kappa -10 %, H +20 %, ambient 22.8 C.
md::BeamThermalProperties true_beam() {
  md::BeamThermalProperties p = md::resolve_rig("beam").beam->thermal;
  p.matrix_specific_heat_J_per_kgK *= 1.15;
  p.matrix_conductivity_W_per_mK *= 0.90;
  p.heat_transfer_W_per_m2K *= 1.20;
  p.ambient_C = 22.8;
  return p;
}
constexpr int kBeamGenRefinement = 2;
constexpr double kBeamGenStep = 0.01, kBeamRate = 5, kBeamDuration = 300, kBeamHeatOn = 2,
                 kBeamHeatOff = 152;

/// Standard normal draws from mt19937_64 (fully specified by the standard) with Box-Muller, so
/// the files are the same with any standard library.
class Noise {
 public:
  explicit Noise(std::uint64_t seed) : rng_(seed) {}
  double operator()() {
    const double u1 = (static_cast<double>(rng_() >> 11) + 0.5) * 0x1.0p-53;
    const double u2 = static_cast<double>(rng_() >> 11) * 0x1.0p-53;
    return std::sqrt(-2 * std::log(u1)) * std::cos(2 * std::numbers::pi * u2);
  }

 private:
  std::mt19937_64 rng_;
};

std::string fixed(double v, int digits) {
  std::ostringstream os;
  os << std::fixed << std::setprecision(digits) << v;
  return os.str();
}

/// A wire log: at rest, heated at `current_A` from 1 s to 31 s, cooling to 60 s, 20 Hz.
std::string wire_log_text(double current_A, std::uint64_t seed) {
  const md::LumpedThermal truth{kTrueTau, kTrueC, kTrueAmbient};
  Noise noise(seed);
  std::ostringstream os;
  os << "# what: synthetic wire transient, " << current_A << " A from " << kWireHeatOn << " s to "
     << kWireHeatOff << " s, then cooling\n"
     << "# generator: tests/test_identify_thermal.cpp via scripts/make-synthetic-transients.sh\n"
     << "# model: lumped 2.39, exact zero-order hold, current of a row held until the next\n"
     << "# true_tau_s: " << kTrueTau << "\n# true_c_K_per_A2: " << kTrueC
     << "\n# true_ambient_C: " << kTrueAmbient << "\n# noise_sigma_K: " << kNoiseK
     << "\n# seed: " << seed << "\n"
     << "time_s,current_A,temperature_C\n";
  double theta = kTrueAmbient;
  const int rows = static_cast<int>(kWireDuration * kWireRate + 0.5) + 1;
  for (int k = 0; k < rows; ++k) {
    const double t = k / kWireRate;
    const double i = t >= kWireHeatOn - 1e-9 && t < kWireHeatOff - 1e-9 ? current_A : 0.0;
    os << fixed(t, 2) << "," << i << "," << fixed(theta + kNoiseK * noise(), 4) << "\n";
    theta = truth.step(theta, i, 1 / kWireRate);
  }
  return os.str();
}

/// A beam log: top wires heated at `current_A` from 2 s to 152 s, cooling to 300 s, 5 Hz, from
/// the FEM at refinement 2 with 0.01 s steps; `max_rows` cuts it short (0: all).
std::string beam_log_text(double current_A, std::uint64_t seed, int max_rows = 0) {
  const md::Rig rig = md::resolve_rig("beam");
  const md::BeamThermalProperties truth = true_beam();
  md::CrossSectionThermal fem(rig.beam->section, truth, kBeamGenRefinement, kBeamGenStep);
  fem.reset(truth.ambient_C);
  Noise noise(seed);
  std::ostringstream os;
  os << "# what: synthetic beam transient, top wires at " << current_A << " A from " << kBeamHeatOn
     << " s to " << kBeamHeatOff << " s, then cooling\n"
     << "# generator: tests/test_identify_thermal.cpp via scripts/make-synthetic-transients.sh\n"
     << "# model: cross-section FEM (5.17-5.28) of the built-in beam rig, refinement "
     << kBeamGenRefinement << ", implicit Euler step " << kBeamGenStep << " s\n"
     << "# true_specific_heat_J_per_kgK: " << truth.matrix_specific_heat_J_per_kgK
     << "\n# true_conductivity_W_per_mK: " << truth.matrix_conductivity_W_per_mK
     << "\n# true_heat_transfer_W_per_m2K: " << truth.heat_transfer_W_per_m2K
     << "\n# true_ambient_C: " << truth.ambient_C << "\n# noise_sigma_K: " << kNoiseK
     << "\n# seed: " << seed << "\n"
     << "time_s,current_top_A,current_bottom_A,surface_top_C,surface_bottom_C\n";
  const int rows = static_cast<int>(kBeamDuration * kBeamRate + 0.5) + 1;
  const int sub = static_cast<int>(std::lround(1 / (kBeamRate * kBeamGenStep)));
  for (int k = 0; k < rows && (max_rows == 0 || k < max_rows); ++k) {
    const double t = k / kBeamRate;
    const double i = t >= kBeamHeatOn - 1e-9 && t < kBeamHeatOff - 1e-9 ? current_A : 0.0;
    const double top = fem.surface_temperature_C(md::BeamSide::top) + kNoiseK * noise();
    const double bottom = fem.surface_temperature_C(md::BeamSide::bottom) + kNoiseK * noise();
    os << fixed(t, 1) << "," << i << ",0," << fixed(top, 4) << "," << fixed(bottom, 4) << "\n";
    for (int s = 0; s < sub; ++s) fem.step(i, 0);
  }
  return os.str();
}

struct Shipped {
  const char* file;
  double current_A;
  std::uint64_t seed;
  bool beam;
};
const Shipped kShipped[] = {{"transient-0.3A.csv", 0.3, 3, false},
                            {"transient-0.5A.csv", 0.5, 5, false},
                            {"transient-0.7A.csv", 0.7, 7, false},
                            {"beam-transient-0.3A.csv", 0.3, 30, true},
                            {"beam-transient-0.61A.csv", 0.61, 61, true}};

std::string example(const std::string& name) {
  return std::string(SMACTL_SOURCE_DIR) + "/examples/logs/" + name;
}

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<id::TransientLog> shipped_wire_logs() {
  std::vector<id::TransientLog> logs;
  for (const auto& s : kShipped)
    if (!s.beam) logs.push_back(id::read_transient_log(example(s.file)));
  return logs;
}

const id::ThermalParameter& param(const id::ThermalFitReport& r, const std::string& name) {
  for (const auto& p : r.parameters)
    if (p.name == name) return p;
  throw std::runtime_error("no parameter " + name);
}

bool contains(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}

#define EXPECT_CONTAINS(haystack, needle) \
  EXPECT_NE(std::string(haystack).find(needle), std::string::npos) << "text:\n" << (haystack)

/// The error message of parse_transient_log on `text` ("" if it parsed).
std::string wire_error(const std::string& text) {
  try {
    id::parse_transient_log(text, "log.csv");
  } catch (const id::TransientLogError& e) {
    return e.what();
  }
  return "";
}

/// A small clean wire log (noise-free): heat 0.5 A for 10 s, cool 10 s, 10 Hz.
std::string clean_wire_text(const std::string& header = "time_s,current_A,temperature_C",
                            double time_scale = 1, double current_scale = 1,
                            double temperature_offset = 0) {
  const md::LumpedThermal truth{kTrueTau, kTrueC, kTrueAmbient};
  std::ostringstream os;
  os << header << "\n" << std::setprecision(12);
  double theta = kTrueAmbient;
  for (int k = 0; k <= 200; ++k) {
    const double i = k < 100 ? 0.5 : 0.0;
    os << k * 0.1 * time_scale << "," << i * current_scale << "," << theta + temperature_offset
       << "\n";
    theta = truth.step(theta, i, 0.1);
  }
  return os.str();
}

// ---------------------------------------------------------------------------------------------
// The shipped synthetic logs and their generator

TEST(IdentifyThermalSynthetic, ShippedLogsMatchGenerator) {
  const bool write = std::getenv("SMACTL_WRITE_SYNTHETIC_TRANSIENTS") != nullptr;
  constexpr int kBeamCheckRows = 101;  // 20 s at 5 Hz
  for (const auto& s : kShipped) {
    const std::string path = example(s.file);
    if (write) {
      std::ofstream out(path, std::ios::binary);
      out << (s.beam ? beam_log_text(s.current_A, s.seed) : wire_log_text(s.current_A, s.seed));
      ASSERT_TRUE(out.good()) << "cannot write " << path;
      std::cout << "wrote " << path << "\n";
    }
    const std::string expected_text = s.beam ? beam_log_text(s.current_A, s.seed, kBeamCheckRows)
                                             : wire_log_text(s.current_A, s.seed);
    const auto shipped = smactl::trajectories::parse_csv(read_text(path), path);
    const auto expected = smactl::trajectories::parse_csv(expected_text, "generator");
    ASSERT_EQ(shipped.columns, expected.columns) << path;
    EXPECT_EQ(shipped.metadata, expected.metadata) << path;
    if (s.beam) {
      ASSERT_EQ(shipped.rows.size(), static_cast<std::size_t>(kBeamDuration * kBeamRate + 1.5));
    } else {
      ASSERT_EQ(shipped.rows.size(), expected.rows.size()) << path;
    }
    // Printed to 0.1 mK: a different libm may move a last digit.
    for (std::size_t i = 0; i < expected.rows.size(); ++i)
      for (std::size_t j = 0; j < expected.columns.size(); ++j)
        ASSERT_NEAR(shipped.rows[i][j], expected.rows[i][j], 2e-4)
            << path << " row " << i << " column " << expected.columns[j];
  }
}

// ---------------------------------------------------------------------------------------------
// Lumped fit

// tau and c within 2 % and theta_inf within 0.2 K on the synthetic transients.
TEST(IdentifyThermalLumped, RecoversTruthFromShippedLogs) {
  const auto logs = shipped_wire_logs();
  ASSERT_EQ(logs.size(), 3u);
  for (const auto& l : logs) {
    EXPECT_EQ(l.metadata.at("true_tau_s"), "5.2");
    EXPECT_EQ(l.metadata.at("true_c_K_per_A2"), "230");
    EXPECT_EQ(l.metadata.at("true_ambient_C"), "23.5");
  }
  const id::ThermalFit fit = id::fit_lumped_thermal(logs);
  const id::ThermalFitReport& r = fit.report;
  EXPECT_TRUE(r.converged) << r.termination;
  EXPECT_NEAR(fit.model.tau_s, kTrueTau, 0.02 * kTrueTau);
  EXPECT_NEAR(fit.model.c_K_per_A2, kTrueC, 0.02 * kTrueC);
  EXPECT_NEAR(fit.model.ambient_C, kTrueAmbient, 0.2);
  // The noise is 0.1 K: the residual sigma and every log's RMS are that, within 10 %.
  EXPECT_NEAR(r.residual_sigma_K, kNoiseK, 0.01);
  ASSERT_EQ(r.logs.size(), 3u);
  for (const auto& l : r.logs) {
    EXPECT_NEAR(l.rms_K, kNoiseK, 0.01) << l.source;
    EXPECT_EQ(l.samples, 1201);
  }
  EXPECT_EQ(r.residuals, 3603);
  // The truth lies within 4 sigma of each estimate, and the sigmas are small but not zero.
  for (const auto& [name, truth] : std::vector<std::pair<std::string, double>>{
           {"tau_s", kTrueTau}, {"c_K_per_A2", kTrueC}, {"ambient_C", kTrueAmbient}}) {
    const auto& p = param(r, name);
    EXPECT_TRUE(p.identifiable) << name;
    EXPECT_GT(p.sigma, 0) << name;
    EXPECT_LT(p.sigma, 0.005 * std::abs(truth)) << name;
    EXPECT_LT(std::abs(p.value - truth), 4 * p.sigma) << name << " sigma " << p.sigma;
  }
  EXPECT_TRUE(r.unidentifiable.empty());
  ASSERT_EQ(r.correlation.size(), 6u);  // tau, c, theta_inf and one initial temperature per log
  EXPECT_DOUBLE_EQ(r.correlation[0][0], 1.0);
  EXPECT_NEAR(r.correlation[0][1], r.correlation[1][0], 1e-12);
}

// Noise-free data: the fit is exact (the recursion in the cost is the model's ZOH step).
TEST(IdentifyThermalLumped, ExactOnNoiseFreeData) {
  const id::TransientLog log = id::parse_transient_log(clean_wire_text(), "clean.csv");
  const id::ThermalFit fit = id::fit_lumped_thermal({log});
  EXPECT_NEAR(fit.model.tau_s, kTrueTau, 1e-6 * kTrueTau);
  EXPECT_NEAR(fit.model.c_K_per_A2, kTrueC, 1e-6 * kTrueC);
  EXPECT_NEAR(fit.model.ambient_C, kTrueAmbient, 1e-6);
  EXPECT_LT(fit.report.logs[0].rms_K, 1e-6);
  // A single heat-then-cool log at one current determines everything: the cooling tail gives
  // theta_inf, the heated plateau theta_inf + c I^2, the transients tau.
  EXPECT_TRUE(fit.report.unidentifiable.empty());
}

// The reported sigma is the scatter of the estimate over noise realisations (within 35 %:
// 40 realisations give the sample standard deviation to about +-11 % (1 sigma)).
TEST(IdentifyThermalLumped, SigmaMatchesScatterOverNoiseSeeds) {
  constexpr int kSeeds = 40;
  std::vector<double> tau, c;
  double sigma_tau = 0, sigma_c = 0;
  for (int s = 0; s < kSeeds; ++s) {
    const auto log = id::parse_transient_log(wire_log_text(0.5, 1000 + s), "seed");
    const auto fit = id::fit_lumped_thermal({log});
    tau.push_back(fit.model.tau_s);
    c.push_back(fit.model.c_K_per_A2);
    sigma_tau += param(fit.report, "tau_s").sigma / kSeeds;
    sigma_c += param(fit.report, "c_K_per_A2").sigma / kSeeds;
  }
  const auto sd = [](const std::vector<double>& v) {
    double m = 0, s = 0;
    for (double x : v) m += x / v.size();
    for (double x : v) s += (x - m) * (x - m) / (v.size() - 1);
    return std::sqrt(s);
  };
  EXPECT_NEAR(sd(tau) / sigma_tau, 1.0, 0.35) << sd(tau) << " vs " << sigma_tau;
  EXPECT_NEAR(sd(c) / sigma_c, 1.0, 0.35) << sd(c) << " vs " << sigma_c;
}

// What is really unidentifiable: a log that holds one current throughout (no cooling phase)
// determines only the steady state theta_inf + c I^2, not c and theta_inf apart. tau still is.
TEST(IdentifyThermalLumped, ConstantCurrentCannotSeparateCFromAmbient) {
  const md::LumpedThermal truth{kTrueTau, kTrueC, kTrueAmbient};
  std::ostringstream os;
  os << "time_s,current_A,temperature_C\n" << std::setprecision(12);
  double theta = kTrueAmbient;
  Noise noise(11);
  for (int k = 0; k <= 400; ++k) {
    os << k * 0.05 << ",0.5," << theta + kNoiseK * noise() << "\n";
    theta = truth.step(theta, 0.5, 0.05);
  }
  const auto fit = id::fit_lumped_thermal({id::parse_transient_log(os.str(), "heat-only.csv")});
  const id::ThermalFitReport& r = fit.report;
  EXPECT_TRUE(contains(r.unidentifiable, "c_K_per_A2"));
  EXPECT_TRUE(contains(r.unidentifiable, "ambient_C"));
  EXPECT_FALSE(contains(r.unidentifiable, "tau_s"));
  EXPECT_TRUE(std::isinf(param(r, "c_K_per_A2").sigma));
  EXPECT_TRUE(param(r, "tau_s").identifiable);
  EXPECT_NEAR(param(r, "tau_s").value, kTrueTau, 0.03 * kTrueTau);
  ASSERT_FALSE(r.unidentifiable_reasons.empty());
  EXPECT_CONTAINS(r.unidentifiable_reasons[0], "same current");
  // What it does determine, the steady state, is right.
  EXPECT_NEAR(fit.model.steady_state_C(0.5), truth.steady_state_C(0.5), 0.1);
}

// A log at one constant current that starts at its steady state never changes: tau has no
// effect and only theta_inf + c I^2 is seen.
TEST(IdentifyThermalLumped, SteadyStateAtConstantCurrentDeterminesNothingButTheLevel) {
  std::ostringstream os;
  os << "time_s,current_A,temperature_C\n";
  for (int k = 0; k <= 100; ++k) os << k * 0.1 << ",0.5,80\n";
  const auto fit = id::fit_lumped_thermal({id::parse_transient_log(os.str(), "flat.csv")});
  for (const char* name : {"tau_s", "c_K_per_A2", "ambient_C"})
    EXPECT_TRUE(contains(fit.report.unidentifiable, name)) << name;
  EXPECT_NEAR(fit.model.steady_state_C(0.5), 80, 1e-6);
}

// A cooling-only log (every current 0) says nothing about c.
TEST(IdentifyThermalLumped, CoolingOnlyCannotDetermineC) {
  const md::LumpedThermal truth{kTrueTau, kTrueC, kTrueAmbient};
  std::ostringstream os;
  os << "time_s,current_A,temperature_C\n" << std::setprecision(12);
  double theta = 80;
  for (int k = 0; k <= 300; ++k) {
    os << k * 0.1 << ",0," << theta << "\n";
    theta = truth.step(theta, 0.0, 0.1);
  }
  const auto fit = id::fit_lumped_thermal({id::parse_transient_log(os.str(), "cool.csv")});
  EXPECT_EQ(fit.report.unidentifiable, std::vector<std::string>{"c_K_per_A2"});
  ASSERT_EQ(fit.report.unidentifiable_reasons.size(), 1u);
  EXPECT_CONTAINS(fit.report.unidentifiable_reasons[0], "no log heats the wire");
  EXPECT_NEAR(fit.model.tau_s, kTrueTau, 1e-4);
  EXPECT_NEAR(fit.model.ambient_C, kTrueAmbient, 1e-4);
}

// With d, rho, c_p, r_el known: H and theta_inf, tau and c following from_physics.
TEST(IdentifyThermalLumped, FitsHeatTransferFromPhysics) {
  const id::WireGeometryMaterial w{0.15e-3, 6450, 837, 8.2e-7};
  constexpr double kH = 48;
  const md::LumpedThermal truth = md::LumpedThermal::from_physics(
      {w.density_kg_per_m3, w.specific_heat_J_per_kgK, w.resistivity_ohm_m, kH, w.diameter_m},
      21.0);
  std::vector<id::TransientLog> logs;
  for (double current : {0.15, 0.25}) {
    std::ostringstream os;
    os << "time_s,current_A,temperature_C\n" << std::setprecision(12);
    double theta = 21.0;
    Noise noise(static_cast<std::uint64_t>(current * 100));
    for (int k = 0; k <= 600; ++k) {
      const double i = k < 300 ? current : 0.0;
      os << k * 0.05 << "," << i << "," << theta + kNoiseK * noise() << "\n";
      theta = truth.step(theta, i, 0.05);
    }
    logs.push_back(id::parse_transient_log(os.str(), "h.csv"));
  }
  id::ThermalFitOptions o;
  o.physics = w;
  const auto fit = id::fit_lumped_thermal(logs, o);
  ASSERT_TRUE(fit.heat_transfer_W_per_m2K.has_value());
  EXPECT_NEAR(*fit.heat_transfer_W_per_m2K, kH, 0.01 * kH);
  EXPECT_NEAR(fit.model.tau_s, truth.tau_s, 0.01 * truth.tau_s);
  EXPECT_NEAR(fit.model.c_K_per_A2, truth.c_K_per_A2, 0.01 * truth.c_K_per_A2);
  const auto& h = param(fit.report, "heat_transfer_W_per_m2K");
  EXPECT_GT(h.sigma, 0);
  EXPECT_LT(std::abs(h.value - kH), 4 * h.sigma);
  const std::string yaml = id::to_thermal_yaml(fit);
  EXPECT_CONTAINS(yaml, "heat_transfer_W_per_m2K: ");
  EXPECT_CONTAINS(yaml, "sigma_heat_transfer_W_per_m2K: ");
}

TEST(IdentifyThermalLumped, YamlHasFormatValuesAndSigmas) {
  const auto fit = id::fit_lumped_thermal(shipped_wire_logs());
  const std::string y = id::to_thermal_yaml(fit);
  EXPECT_CONTAINS(y, "format: smactl-thermal/1\n");
  for (const char* k : {"tau_s: ", "c_K_per_A2: ", "ambient_C: ", "sigma_tau_s: ",
                        "sigma_c_K_per_A2: ", "sigma_ambient_C: ", "# fit: converged"})
    EXPECT_CONTAINS(y, k);
}

TEST(IdentifyThermalLumped, SimulateMatchesModelStep) {
  const md::LumpedThermal m{kTrueTau, kTrueC, kTrueAmbient};
  const auto th = id::simulate_lumped(m, {0, 0.5, 0.5, 2.0}, {0.4, 0.4, 0.0, 0.0}, 30);
  ASSERT_EQ(th.size(), 4u);
  EXPECT_DOUBLE_EQ(th[1], m.step(30.0, 0.4, 0.5));
  EXPECT_DOUBLE_EQ(th[2], th[1]);  // zero-length interval
  EXPECT_DOUBLE_EQ(th[3], m.step(th[2], 0.0, 1.5));
}

// ---------------------------------------------------------------------------------------------
// Malformed wire logs: one test per kind

TEST(IdentifyThermalLogs, CrlfBomBlankLinesAndMetadataHandled) {
  std::string text = "\xEF\xBB\xBF# rig: bench 3\r\n\r\n" + clean_wire_text();
  std::string crlf;
  for (char c : text) crlf += c == '\n' ? std::string("\r\n") : std::string(1, c);
  const auto log = id::parse_transient_log(crlf, "crlf.csv");
  EXPECT_EQ(log.time_s.size(), 201u);
  EXPECT_EQ(log.metadata.at("rig"), "bench 3");
  EXPECT_TRUE(contains(log.notes, "CRLF line endings"));
  const auto fit = id::fit_lumped_thermal({log});
  EXPECT_NEAR(fit.model.tau_s, kTrueTau, 1e-6 * kTrueTau);
}

TEST(IdentifyThermalLogs, ExtraColumnsIgnoredAndNoted) {
  std::string text = clean_wire_text("time_s,current_A,temperature_C");
  // Add a voltage column and a text column to every line.
  std::istringstream in(text);
  std::string line, out;
  bool header = true;
  while (std::getline(in, line)) {
    out += line + (header ? ",voltage_V,operator" : ",1.5,anna") + "\n";
    header = false;
  }
  const auto log = id::parse_transient_log(out, "extra.csv");
  ASSERT_EQ(log.notes.size(), 1u);
  EXPECT_CONTAINS(log.notes[0], "'voltage_V', 'operator' ignored");
  EXPECT_DOUBLE_EQ(log.temperature_C[0], kTrueAmbient);
}

TEST(IdentifyThermalLogs, OtherUnitSuffixesConverted) {
  const auto si = id::parse_transient_log(clean_wire_text(), "si.csv");
  const auto other = id::parse_transient_log(
      clean_wire_text("time_ms,current_mA,temperature_K", 1000, 1000, 273.15), "other.csv");
  ASSERT_EQ(si.time_s.size(), other.time_s.size());
  for (std::size_t i = 0; i < si.time_s.size(); ++i) {
    EXPECT_NEAR(other.time_s[i], si.time_s[i], 1e-12);
    EXPECT_NEAR(other.current_A[i], si.current_A[i], 1e-12);
    EXPECT_NEAR(other.temperature_C[i], si.temperature_C[i], 1e-8);
  }
  EXPECT_EQ(other.notes.size(), 3u);  // one per converted column
  const auto minutes =
      id::parse_transient_log("time_min,current_A,temperature_C\n0,0,20\n0.5,0,20\n", "min.csv");
  EXPECT_DOUBLE_EQ(minutes.time_s[1], 30.0);
}

TEST(IdentifyThermalLogs, UnknownUnitRefusedNamingColumn) {
  const std::string e = wire_error("time_s,current_A,temperature_F\n0,0,70\n1,0,70\n");
  EXPECT_CONTAINS(e, "log.csv:1:");
  EXPECT_CONTAINS(e, "'temperature_F': unknown unit 'F'");
  EXPECT_CONTAINS(e, "accepted: C, K");
}

TEST(IdentifyThermalLogs, MissingColumnRefusedListingColumns) {
  const std::string e = wire_error("time_s,current_A\n0,0\n1,0\n");
  EXPECT_CONTAINS(e, "log.csv:1: missing column 'temperature_C'");
  EXPECT_CONTAINS(e, "columns: time_s, current_A");
  // A beam log given to the wire reader says so.
  const std::string b = wire_error(
      "time_s,current_top_A,current_bottom_A,surface_top_C,surface_bottom_C\n0,0,0,20,20\n");
  EXPECT_CONTAINS(b, "identify beam-thermal");
}

TEST(IdentifyThermalLogs, TwoColumnsForOneQuantityRefused) {
  const std::string e = wire_error("time_s,time_ms,current_A,temperature_C\n0,0,0,20\n");
  EXPECT_CONTAINS(e, "'time_s' and 'time_ms' both give time");
}

TEST(IdentifyThermalLogs, DuplicateColumnRefused) {
  EXPECT_CONTAINS(wire_error("time_s,current_A,current_A,temperature_C\n"),
                  "log.csv:1:18: duplicate column 'current_A'");
}

TEST(IdentifyThermalLogs, TimeGoingBackwardsRefusedWithBothLines) {
  const std::string e =
      wire_error("time_s,current_A,temperature_C\n0,0,20\n0.1,0,20\n0.3,0,20\n0.2,0,20\n");
  EXPECT_CONTAINS(e, "log.csv:5: time 0.2 s goes backwards (line 4 has 0.3 s)");
  EXPECT_CONTAINS(e, "sort the log");
}

TEST(IdentifyThermalLogs, ExactRepeatedRowDropped) {
  const auto log = id::parse_transient_log(
      "time_s,current_A,temperature_C\n0,0,20\n0.1,0,20\n0.1,0,20\n0.2,0,20\n", "rep.csv");
  EXPECT_EQ(log.time_s.size(), 3u);
  EXPECT_EQ(log.line, (std::vector<int>{2, 3, 5}));
  ASSERT_EQ(log.notes.size(), 1u);
  EXPECT_CONTAINS(log.notes[0], "dropped 1 repeated row");
  EXPECT_CONTAINS(log.notes[0], "line 4");
}

// A repeated time stamp with a new current is a step at that instant: both rows kept, the
// interval between them has zero length (the recursion's decay is 1).
TEST(IdentifyThermalLogs, RepeatedTimeStampWithNewValuesKeptAsZeroInterval) {
  const auto log = id::parse_transient_log(
      "time_s,current_A,temperature_C\n0,0,20\n1,0,20\n1,0.5,20.01\n2,0.5,30\n", "step.csv");
  EXPECT_EQ(log.time_s.size(), 4u);
  ASSERT_EQ(log.notes.size(), 1u);
  EXPECT_CONTAINS(log.notes[0], "1 repeated time stamp with different values");
  const md::LumpedThermal m{kTrueTau, kTrueC, 20};
  const auto th = id::simulate_lumped(m, log.time_s, log.current_A, 20);
  EXPECT_DOUBLE_EQ(th[3], m.step(20.0, 0.5, 1.0));  // the 0.5 A row's current held 1 s
}

TEST(IdentifyThermalLogs, NanAndEmptyTemperatureNotFittedButCurrentKept) {
  std::string text = clean_wire_text();
  // Replace the temperatures of rows 50 and 51 (lines 52, 53) with NaN and an empty cell.
  std::istringstream in(text);
  std::string line, out;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (n == 52) line = line.substr(0, line.rfind(',') + 1) + "NaN";
    if (n == 53) line = line.substr(0, line.rfind(',') + 1);
    out += line + "\n";
  }
  const auto log = id::parse_transient_log(out, "nan.csv");
  EXPECT_EQ(log.time_s.size(), 201u);
  EXPECT_TRUE(std::isnan(log.temperature_C[50]));
  EXPECT_TRUE(std::isnan(log.temperature_C[51]));
  EXPECT_DOUBLE_EQ(log.current_A[50], 0.5);
  ASSERT_FALSE(log.notes.empty());
  EXPECT_CONTAINS(log.notes[0], "2 rows with a missing (NaN or empty) temperature");
  const auto fit = id::fit_lumped_thermal({log});
  EXPECT_EQ(fit.report.logs[0].samples, 199);
  EXPECT_NEAR(fit.model.tau_s, kTrueTau, 1e-6 * kTrueTau);
}

TEST(IdentifyThermalLogs, NanOrEmptyCurrentOrTimeRefused) {
  EXPECT_CONTAINS(wire_error("time_s,current_A,temperature_C\n0,0,20\n1,nan,20\n"),
                  "log.csv:3:3 (column 'current_A'): 'nan': a current is required in every row");
  EXPECT_CONTAINS(wire_error("time_s,current_A,temperature_C\n0,0,20\n,0,20\n"),
                  "log.csv:3:1 (column 'time_s'): empty cell");
}

TEST(IdentifyThermalLogs, InfiniteValueRefused) {
  EXPECT_CONTAINS(wire_error("time_s,current_A,temperature_C\n0,0,20\n1,0,inf\n"),
                  "log.csv:3:5 (column 'temperature_C'): 'inf' is not a finite number");
}

TEST(IdentifyThermalLogs, StrayTextLineRefusedWithLine) {
  const std::string e =
      wire_error("time_s,current_A,temperature_C\n0,0,20\nheater switched on\n1,0.5,21\n");
  EXPECT_CONTAINS(e, "log.csv:3: 1 cell, the header (line 1) has 3 (a stray text line?");
}

TEST(IdentifyThermalLogs, NonNumericCellRefusedWithColumn) {
  EXPECT_CONTAINS(wire_error("time_s,current_A,temperature_C\n0,0,20\n1,0.5 A,21\n"),
                  "log.csv:3:3 (column 'current_A'): '0.5 A' is not a number");
}

TEST(IdentifyThermalLogs, GapNotedAndCurrentHeldOverIt) {
  const auto log = id::parse_transient_log(
      "time_s,current_A,temperature_C\n0,0,20\n0.1,0,20\n0.2,0,20\n5,0,20\n5.1,0,20\n", "gap.csv");
  ASSERT_EQ(log.notes.size(), 1u);
  EXPECT_CONTAINS(log.notes[0], "1 gap");
  EXPECT_CONTAINS(log.notes[0], "4.8 s between lines 4 and 5");
}

TEST(IdentifyThermalLogs, NoHeaderTooFewRowsOrNoTemperatureRefused) {
  EXPECT_CONTAINS(wire_error("# only metadata\n"), "log.csv: no header row");
  EXPECT_CONTAINS(wire_error("time_s,current_A,temperature_C\n0,0,20\n"),
                  "1 data row; a transient needs at least 2");
  EXPECT_CONTAINS(wire_error("time_s,current_A,temperature_C\n0,0,nan\n1,0,nan\n2,0,20\n"),
                  "fewer than 2 rows with a temperature");
  EXPECT_CONTAINS(wire_error("time_s,current_A,temperature_C\n1,0,20\n1,0.2,20\n"),
                  "every row has the same time stamp");
}

TEST(IdentifyThermalLogs, MissingFileRefused) {
  try {
    id::read_transient_log("/nonexistent/log.csv");
    FAIL() << "no error";
  } catch (const id::TransientLogError& e) {
    EXPECT_CONTAINS(e.what(), "/nonexistent/log.csv: cannot open");
  }
}

// ---------------------------------------------------------------------------------------------
// Beam logs and the beam fit

/// A short beam log in memory: top wires at `current_A` for the first half, 2 Hz, from the FEM
/// at `refinement` with 0.5 s steps (the same discretisation the fit below uses).
id::BeamTransientLog short_beam_log(double current_A, double duration_s, std::uint64_t seed,
                                    double noise_K = kNoiseK, bool heat = true) {
  const md::Rig rig = md::resolve_rig("beam");
  const md::BeamThermalProperties truth = true_beam();
  md::CrossSectionThermal fem(rig.beam->section, truth, 1, 0.5);
  fem.reset(truth.ambient_C);
  Noise noise(seed);
  id::BeamTransientLog log;
  log.source = "short-" + std::to_string(current_A);
  for (int k = 0; k <= static_cast<int>(2 * duration_s); ++k) {
    const double i = heat && k < duration_s ? current_A : 0.0;
    log.time_s.push_back(0.5 * k);
    log.current_top_A.push_back(i);
    log.current_bottom_A.push_back(0);
    log.surface_top_C.push_back(fem.surface_temperature_C(md::BeamSide::top) + noise_K * noise());
    log.surface_bottom_C.push_back(fem.surface_temperature_C(md::BeamSide::bottom) +
                                   noise_K * noise());
    log.line.push_back(k + 2);
    fem.step(i, 0);
  }
  return log;
}

// c_p, kappa, H within 5 % (here a coarse mesh and 2 x 120 s at 2 Hz for speed; the
// shipped logs, from a finer FEM, are fitted by the next test and by the CLI and bench).
TEST(IdentifyBeamThermal, RecoversTruthFromShortCoarseLogs) {
  const md::Rig rig = md::resolve_rig("beam");
  const std::vector<id::BeamTransientLog> logs{short_beam_log(0.3, 120, 1),
                                               short_beam_log(0.61, 120, 2)};
  id::BeamThermalFitOptions o;
  o.refinement = 1;
  o.max_step_s = 0.5;
  const auto fit = id::fit_beam_thermal(logs, rig.beam->section, rig.beam->thermal, o);
  const md::BeamThermalProperties truth = true_beam();
  const id::ThermalFitReport& r = fit.report;
  EXPECT_TRUE(r.converged) << r.termination;
  EXPECT_NEAR(fit.properties.matrix_specific_heat_J_per_kgK, truth.matrix_specific_heat_J_per_kgK,
              0.05 * truth.matrix_specific_heat_J_per_kgK);
  EXPECT_NEAR(fit.properties.matrix_conductivity_W_per_mK, truth.matrix_conductivity_W_per_mK,
              0.05 * truth.matrix_conductivity_W_per_mK);
  EXPECT_NEAR(fit.properties.heat_transfer_W_per_m2K, truth.heat_transfer_W_per_m2K,
              0.05 * truth.heat_transfer_W_per_m2K);
  EXPECT_NEAR(fit.properties.ambient_C, truth.ambient_C, 0.1);
  EXPECT_NEAR(r.residual_sigma_K, kNoiseK, 0.015);
  EXPECT_DOUBLE_EQ(fit.step_s, 0.5);
  for (const char* name : {"matrix.specific_heat_J_per_kgK", "matrix.conductivity_W_per_mK",
                           "heat_transfer_W_per_m2K", "ambient_C"}) {
    const auto& p = param(r, name);
    EXPECT_TRUE(p.identifiable) << name;
    EXPECT_GT(p.sigma, 0) << name;
  }
  // The densities and the wire data are the rig's.
  EXPECT_EQ(fit.properties.matrix_density_kg_per_m3, rig.beam->thermal.matrix_density_kg_per_m3);
  const std::string y = id::to_beam_thermal_yaml(fit, "beam");
  EXPECT_CONTAINS(y, "  matrix: {specific_heat_J_per_kgK: ");
  EXPECT_CONTAINS(y, "  heat_transfer_W_per_m2K: ");
}

// The shipped logs (FEM at refinement 2, 0.01 s steps), thinned to 1 Hz so that the fit on the
// coarse mesh with 0.5 s steps stays quick: the discretisation of the fit costs at most a few
// per cent (docs/identification.md), within 5 %.
TEST(IdentifyBeamThermal, RecoversTruthFromShippedLogsThinned) {
  const md::Rig rig = md::resolve_rig("beam");
  std::vector<id::BeamTransientLog> logs;
  for (const auto& s : kShipped) {
    if (!s.beam) continue;
    id::BeamTransientLog full = id::read_beam_transient_log(example(s.file));
    EXPECT_EQ(full.time_s.size(), 1501u);
    EXPECT_EQ(full.metadata.at("true_heat_transfer_W_per_m2K"), "26.4");
    id::BeamTransientLog thin;
    thin.source = full.source;
    for (std::size_t i = 0; i < full.time_s.size(); i += 5) {
      thin.time_s.push_back(full.time_s[i]);
      thin.current_top_A.push_back(full.current_top_A[i]);
      thin.current_bottom_A.push_back(full.current_bottom_A[i]);
      thin.surface_top_C.push_back(full.surface_top_C[i]);
      thin.surface_bottom_C.push_back(full.surface_bottom_C[i]);
      thin.line.push_back(full.line[i]);
    }
    logs.push_back(thin);
  }
  ASSERT_EQ(logs.size(), 2u);
  id::BeamThermalFitOptions o;
  o.refinement = 1;
  o.max_step_s = 0.5;
  const auto fit = id::fit_beam_thermal(logs, rig.beam->section, rig.beam->thermal, o);
  const md::BeamThermalProperties truth = true_beam();
  EXPECT_TRUE(fit.report.converged) << fit.report.termination;
  EXPECT_NEAR(fit.properties.matrix_specific_heat_J_per_kgK, truth.matrix_specific_heat_J_per_kgK,
              0.05 * truth.matrix_specific_heat_J_per_kgK);
  EXPECT_NEAR(fit.properties.matrix_conductivity_W_per_mK, truth.matrix_conductivity_W_per_mK,
              0.05 * truth.matrix_conductivity_W_per_mK);
  EXPECT_NEAR(fit.properties.heat_transfer_W_per_m2K, truth.heat_transfer_W_per_m2K,
              0.05 * truth.heat_transfer_W_per_m2K);
  EXPECT_NEAR(fit.properties.ambient_C, truth.ambient_C, 0.1);
}

// Without heating the section never leaves its initial temperature: c_p, kappa and H have no
// effect, only theta_inf is seen.
TEST(IdentifyBeamThermal, NoHeatingIsUnidentifiable) {
  const md::Rig rig = md::resolve_rig("beam");
  const auto log = short_beam_log(0.0, 20, 3, 0.0, false);
  id::BeamThermalFitOptions o;
  o.max_step_s = 0.5;
  const auto fit = id::fit_beam_thermal({log}, rig.beam->section, rig.beam->thermal, o);
  for (const char* name : {"matrix.specific_heat_J_per_kgK", "matrix.conductivity_W_per_mK",
                           "heat_transfer_W_per_m2K"}) {
    EXPECT_TRUE(contains(fit.report.unidentifiable, name)) << name;
  }
  EXPECT_FALSE(contains(fit.report.unidentifiable, "ambient_C"));
  ASSERT_FALSE(fit.report.unidentifiable_reasons.empty());
  EXPECT_CONTAINS(fit.report.unidentifiable_reasons[0], "no log heats the wires");
}

TEST(IdentifyBeamThermal, LogReaderConvertsUnitsAndRefusesWrongColumns) {
  const auto log = id::parse_beam_transient_log(
      "time_ms,current_top_mA,current_bottom_A,surface_top_K,surface_bottom_C,camera\n"
      "0,0,0,295.15,22,1\n500,300,0,295.25,22.05,2\n1000,300,0,nan,22.1,3\n",
      "beam.csv");
  EXPECT_DOUBLE_EQ(log.time_s[1], 0.5);
  EXPECT_DOUBLE_EQ(log.current_top_A[1], 0.3);
  EXPECT_NEAR(log.surface_top_C[1], 22.1, 1e-9);
  EXPECT_TRUE(std::isnan(log.surface_top_C[2]));
  std::string notes;
  for (const auto& n : log.notes) notes += n + "\n";
  EXPECT_CONTAINS(notes, "'camera' ignored");
  EXPECT_CONTAINS(notes, "1 row with a missing");
  try {
    id::parse_beam_transient_log("time_s,current_A,temperature_C\n0,0,20\n1,0,20\n", "w.csv");
    FAIL() << "no error";
  } catch (const id::TransientLogError& e) {
    EXPECT_CONTAINS(e.what(), "w.csv:1: missing column 'current_top_A'");
    EXPECT_CONTAINS(e.what(), "identify thermal");
  }
}

// A log whose interval is not a whole number of FEM steps is refused with its line.
TEST(IdentifyBeamThermal, IrregularIntervalRefusedWithLine) {
  const md::Rig rig = md::resolve_rig("beam");
  auto log = short_beam_log(0.3, 10, 4);
  log.time_s[7] += 0.2;  // 3.7 s between 3.0 and 4.0: off the 0.5 s grid
  for (std::size_t i = 8; i < log.time_s.size(); ++i) log.time_s[i] += 0.2;
  id::BeamThermalFitOptions o;
  o.max_step_s = 0.5;
  try {
    id::fit_beam_thermal({log}, rig.beam->section, rig.beam->thermal, o);
    FAIL() << "no error";
  } catch (const id::TransientLogError& e) {
    EXPECT_CONTAINS(e.what(), ":9: interval 0.7 s is not a whole number of FEM steps of 0.5 s");
  }
}

TEST(IdentifyBeamThermal, FemStepDividesTheLogStep) {
  id::BeamTransientLog log;
  log.source = "s";
  log.time_s = {0, 0.2, 0.4, 0.6};
  EXPECT_NEAR(id::beam_fem_step(log, 0.05), 0.05, 1e-12);
  EXPECT_NEAR(id::beam_fem_step(log, 0.25), 0.2, 1e-12);
  EXPECT_NEAR(id::beam_fem_step(log, 0.15), 0.1, 1e-12);
}

}  // namespace
