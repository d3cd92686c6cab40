// Tests of identify/: the tolerant tensile-log reader (one test per kind of malformed log,
// docs/formats.md "Tensile and transient logs") and the Ceres fit of the 16 coefficients
// (identify/tensile.hpp) on synthetic logs from a known material that is not the default.
// Logs here are short (about 300 samples) so that the suite stays quick under ASan; the
// shipped 2000-sample logs are fitted by the CLI tests and the benchmark.
#include <smactl/identify/logs.hpp>
#include <smactl/identify/tensile.hpp>
#include <smactl/models/material.hpp>
#include <smactl/models/wire.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#ifndef SMACTL_SOURCE_DIR
#error "SMACTL_SOURCE_DIR (the repository root) must be defined by the build"
#endif

namespace {

namespace id = smactl::identify;
namespace md = smactl::models;

constexpr double kMPa = 1e6;

const md::Material& truth() {
  static const md::Material m = md::load_material_file(std::string(SMACTL_SOURCE_DIR) +
                                                       "/examples/materials/niti-synthetic.yaml");
  return m;
}

/// A tensile test at constant temperature: from the zero-stress strain of austenite up to
/// `peak`, then down until the stress returns to zero; `samples` rows in all (about), stress
/// from `mat` plus Gaussian noise of sigma_MPa (seeded).
id::TensileLog synthetic_log(const md::Material& mat, double theta_C, int samples, double sigma_MPa,
                             unsigned seed, double peak = 0.06) {
  const auto at = md::coefficients_at(mat.coeffs, theta_C);
  const double xi0 = -at.p[0] / at.p[1];  // m = 0 elastic line: p1 + p2 xi = 0
  const double e_start = at.e[0] + at.e[1] * xi0;
  const int half = samples / 2;
  const double de = (peak - e_start) / (half - 1);
  id::TensileLog log;
  log.source = "synthetic-" + std::to_string(static_cast<int>(theta_C)) + "C";
  md::WireState<double> s{0.0, 0.0, theta_C};
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma_MPa * kMPa);
  for (int i = 0; i < samples; ++i) {
    const double e = i < half ? e_start + de * i : peak - de * (i - half + 1);
    const auto step = md::stress_from_strain(mat.coeffs, s, e, theta_C);
    s = step.state;
    if (i >= half && step.stress_Pa <= 0) break;  // unloaded
    log.time_s.push_back(0.05 * i);
    log.strain.push_back(e);
    log.stress_Pa.push_back(step.stress_Pa + noise(rng));
    log.temperature_C.push_back(theta_C);
    log.line_numbers.push_back(i + 2);
  }
  return log;
}

std::vector<id::TensileLog> training_logs(const md::Material& mat, int samples = 300) {
  return {synthetic_log(mat, 22, samples, 2.0, 22), synthetic_log(mat, 45, samples, 2.0, 45),
          synthetic_log(mat, 75, samples, 2.0, 75)};
}

/// Vertex values at a temperature, in the order af, ms, mf, as: (strain, stress MPa).
std::vector<std::pair<double, double>> vertices_at(const md::Material& m, double theta_C) {
  const auto v = md::vertices(md::coefficients_at(m.coeffs, theta_C));
  std::vector<std::pair<double, double>> out;
  for (const auto& x : {v.af, v.ms, v.mf, v.as}) out.push_back({x.strain, x.stress_Pa / kMPa});
  return out;
}

/// Checks every recovered vertex at the log temperatures: within 3 % of the true value, or
/// within k sigma where k sigma is larger. Prints the numbers. The k = 2 criterion is
/// checked on the shipped 2000-sample logs in test_cli_identify.cpp; these 300-sample logs use
/// k = 3: with 48 checked numbers, a 2-sigma bound would expect about two chance excursions.
void expect_vertices_recovered(const id::TensileFitResult& fit, double k_sigma = 3.0) {
  std::printf("  %-6s %-3s %12s %12s %8s %10s | %10s %10s %8s %8s\n", "T_C", "v", "strain", "true",
              "err%", "sigma", "p_MPa", "true", "err%", "sigma");
  for (const auto& v : fit.vertices) {
    const auto tv = vertices_at(truth(), v.temperature_C);
    const int k = v.vertex == "af" ? 0 : v.vertex == "ms" ? 1 : v.vertex == "mf" ? 2 : 3;
    const double te = tv[k].first, tp = tv[k].second;
    std::printf("  %-6.1f %-3s %12.6f %12.6f %8.3f %10.2e | %10.3f %10.3f %8.3f %8.3f\n",
                v.temperature_C, v.vertex.c_str(), v.strain, te, 100 * (v.strain - te) / te,
                v.strain_sigma, v.stress_MPa, tp, 100 * (v.stress_MPa - tp) / tp,
                v.stress_sigma_MPa);
    EXPECT_LE(std::abs(v.strain - te), std::max(0.03 * std::abs(te), k_sigma * v.strain_sigma))
        << v.vertex << " strain at " << v.temperature_C << " C";
    EXPECT_LE(std::abs(v.stress_MPa - tp),
              std::max(0.03 * std::abs(tp), k_sigma * v.stress_sigma_MPa))
        << v.vertex << " stress at " << v.temperature_C << " C";
  }
}

// ---------------------------------------------------------------------------------------------
// Log reader: one test per kind of malformed (or merely messy) log.

std::string error_of(const std::string& text, const id::TensileLogOptions& o = {}) {
  try {
    id::parse_tensile_log(text, "log.csv", o);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no error)";
}

#define EXPECT_CONTAINS(haystack, needle) \
  EXPECT_NE(std::string(haystack).find(needle), std::string::npos) << "text:\n" << (haystack)

TEST(TensileLog, ConvertedLayoutReadsInSi) {
  const auto log = id::parse_tensile_log(
      "# initial_m: 0.25\nstrain,stress_MPa,temperature_C\n0.01,100,45\n0.02,200,45\n", "a.csv");
  ASSERT_EQ(log.size(), 2u);
  EXPECT_FALSE(log.raw);
  EXPECT_DOUBLE_EQ(log.stress_Pa[1], 200e6);
  EXPECT_DOUBLE_EQ(log.strain[0], 0.01);
  EXPECT_TRUE(log.time_s.empty());
  ASSERT_TRUE(log.initial_m.has_value());
  EXPECT_DOUBLE_EQ(*log.initial_m, 0.25);
}

TEST(TensileLog, UnsortedTimeIsRefusedWithFileAndLine) {
  const std::string e = error_of(
      "time_s,strain,stress_MPa,temperature_C\n0,0.01,100,45\n0.2,0.02,200,45\n0.1,0.03,250,45\n");
  EXPECT_CONTAINS(e, "log.csv:4:");
  EXPECT_CONTAINS(e, "not sorted by time");
}

TEST(TensileLog, RepeatedTimeWithDifferentValuesIsRefused) {
  const std::string e = error_of(
      "time_s,strain,stress_MPa,temperature_C\n0,0.01,100,45\n0.1,0.02,200,45\n0.1,0.02,201,45\n");
  EXPECT_CONTAINS(e, "log.csv:4:");
  EXPECT_CONTAINS(e, "repeats line 3 with different values");
  EXPECT_CONTAINS(e, "stress_MPa");
}

TEST(TensileLog, RepeatedIdenticalRowsAreDroppedAndCounted) {
  const auto log = id::parse_tensile_log(
      "time_s,strain,stress_MPa,temperature_C\n0,0.01,100,45\n0.1,0.02,200,45\n0.1,0.02,200,45\n"
      "0.1,0.02,200,45\n0.2,0.03,250,45\n",
      "log.csv");
  EXPECT_EQ(log.size(), 3u);
  EXPECT_EQ(log.dropped_duplicate_rows, 2u);
  ASSERT_FALSE(log.notes.empty());
  bool noted = false;
  for (const auto& n : log.notes) noted |= n.find("dropped 2 repeated") != std::string::npos;
  EXPECT_TRUE(noted);
}

TEST(TensileLog, NanRowIsRefusedWithFileAndLine) {
  const std::string e =
      error_of("strain,stress_MPa,temperature_C\n0.01,100,45\nnan,nan,nan\n0.03,250,45\n");
  EXPECT_CONTAINS(e, "log.csv:3:");
}

TEST(TensileLog, EmptyCellIsRefusedWithFileAndLine) {
  const std::string e = error_of("strain,stress_MPa,temperature_C\n0.01,100,45\n0.02,,45\n");
  EXPECT_CONTAINS(e, "log.csv:3:");
}

TEST(TensileLog, StrayTextLineIsRefusedWithFileAndLine) {
  const std::string e = error_of(
      "strain,stress_MPa,temperature_C\n0.01,100,45\nTest paused by operator\n0.03,250,45\n");
  EXPECT_CONTAINS(e, "log.csv:3:");
}

TEST(TensileLog, UnknownUnitIsRefusedNamingTheColumn) {
  const std::string e = error_of("strain,stress_psi,temperature_C\n0.01,100,45\n0.02,200,45\n");
  EXPECT_CONTAINS(e, "log.csv:1:");
  EXPECT_CONTAINS(e, "column 'stress_psi': unknown unit 'psi'");
  EXPECT_CONTAINS(e, "stress_MPa");
}

TEST(TensileLog, RawLogWithoutReferenceLengthIsRefused) {
  const std::string e =
      error_of("time_s,elongation_mm,force_N,temperature_C\n0,0,0,45\n1,1,10,45\n", {{}, 0.0314});
  EXPECT_CONTAINS(e, "log.csv:");
  EXPECT_CONTAINS(e, "--l-ref-mm");
  EXPECT_CONTAINS(e, "l_ref_mm");
  const std::string e2 = error_of(
      "# l_ref_mm: 100\ntime_s,elongation_mm,force_N,temperature_C\n0,0,0,45\n1,1,10,45\n");
  EXPECT_CONTAINS(e2, "--area-mm2");
}

TEST(TensileLog, RawLogIsConvertedByEquation2_19) {
  const auto log = id::parse_tensile_log(
      "# l_ref_mm: 100\n# area_mm2: 0.0314\ntime_s,elongation_mm,force_N,temperature_C\n"
      "0,0,0,45\n1,2,10,45\n",
      "raw.csv");
  ASSERT_TRUE(log.raw);
  const md::WireGeometry g{0.1, 0.0314e-6};
  // e = ((l/l_ref)^2 - 1)/2, p = f l_ref/(A l), l = 102 mm.
  EXPECT_NEAR(log.strain[1], 0.5 * (1.02 * 1.02 - 1.0), 1e-15);
  EXPECT_NEAR(log.stress_Pa[1], 10.0 * g.l_ref_m / (g.a_ref_m2 * 0.102), 1e-6);
  // An option overrides the metadata, with a note.
  const auto log2 = id::parse_tensile_log(
      "# l_ref_mm: 100\n# area_mm2: 0.0314\ntime_s,elongation_mm,force_N,temperature_C\n"
      "0,0,0,45\n1,2,10,45\n",
      "raw.csv", {200.0, std::nullopt});
  EXPECT_NEAR(log2.strain[1], 0.5 * (1.01 * 1.01 - 1.0), 1e-15);
}

TEST(TensileLog, OtherUnitSuffixesGiveTheSameFitInput) {
  const auto n = id::parse_tensile_log(
      "time_s,elongation_mm,force_N,temperature_C\n0,0,0,45\n1,2,10,45\n2,3,12.5,45\n", "n.csv",
      {100.0, 0.0314});
  const auto k = id::parse_tensile_log(
      "time_s,elongation_um,force_kN,temperature_K\n0,0,0,318.15\n1,2000,0.01,318.15\n"
      "2,3000,0.0125,318.15\n",
      "k.csv", {100.0, 0.0314});
  ASSERT_EQ(n.size(), k.size());
  for (std::size_t i = 0; i < n.size(); ++i) {
    EXPECT_NEAR(n.strain[i], k.strain[i], 1e-15);
    EXPECT_NEAR(n.stress_Pa[i], k.stress_Pa[i], 1e-6 * std::max(1.0, std::abs(n.stress_Pa[i])));
    EXPECT_NEAR(n.temperature_C[i], k.temperature_C[i], 1e-12);
  }
  const auto g =
      id::parse_tensile_log("strain,stress_GPa,temperature_C\n0.01,0.1,45\n0.02,0.2,45\n", "g.csv");
  EXPECT_DOUBLE_EQ(g.stress_Pa[1], 200e6);
}

TEST(TensileLog, ExtraColumnsAreIgnoredAndListed) {
  const auto log = id::parse_tensile_log(
      "time_s,strain,stress_MPa,temperature_C,humidity_pct,operator_id\r\n0,0.01,100,45,40,7\r\n"
      "0.1,0.02,200,45,40,7\r\n",
      "x.csv");
  EXPECT_EQ(log.ignored_columns, (std::vector<std::string>{"humidity_pct", "operator_id"}));
  EXPECT_EQ(log.size(), 2u);  // CRLF handled
}

TEST(TensileLog, GapsAreAcceptedAndReported) {
  std::string text = "time_s,strain,stress_MPa,temperature_C\n";
  for (int i = 0; i < 20; ++i) {
    const double t = i < 10 ? 0.1 * i : 0.1 * i + 5.0;
    text += std::to_string(t) + "," + std::to_string(0.001 * i) + "," + std::to_string(10 * i) +
            ",45\n";
  }
  const auto log = id::parse_tensile_log(text, "gap.csv");
  EXPECT_EQ(log.size(), 20u);
  ASSERT_EQ(log.gaps.size(), 1u);
  EXPECT_EQ(log.gaps[0].line, 12);
}

TEST(TensileLog, TwoColumnsForOneQuantityAreRefused) {
  const std::string e =
      error_of("strain,stress_MPa,stress_GPa,temperature_C\n0.01,100,0.1,45\n0.02,200,0.2,45\n");
  EXPECT_CONTAINS(e, "both give stress");
}

TEST(TensileLog, MissingColumnsAreRefusedListingWhatExists) {
  const std::string e = error_of("strain,temperature_C\n0.01,45\n0.02,45\n");
  EXPECT_CONTAINS(e, "log.csv:1:");
  EXPECT_CONTAINS(e, "columns: strain, temperature_C");
}

// ---------------------------------------------------------------------------------------------
// The fit.

TEST(IdentifyTensile, ModelOnTheTruthGivesTheNoise) {
  const auto logs = training_logs(truth());
  for (const auto& l : logs) {
    EXPECT_GT(l.size(), 200u);  // the 22 C log stops unloading at zero stress (residual strain)
    EXPECT_NEAR(id::rms_stress_error_MPa(truth(), l), 2.0, 0.3) << l.source;
  }
}

TEST(IdentifyTensile, RecoversTheSyntheticMaterialAndPredictsAHeldOutCurve) {
  const auto logs = training_logs(truth());
  const id::TensileFitResult fit = id::fit_tensile(logs);
  ASSERT_GE(fit.best_start, 0);
  EXPECT_EQ(fit.rank, 16);
  EXPECT_TRUE(fit.unidentifiable.empty());
  EXPECT_TRUE(fit.covariance_ok);
  for (const auto& l : fit.logs) {
    std::printf("  %s: RMS %.3f MPa\n", l.source.c_str(), l.rms_MPa);
    EXPECT_LT(l.rms_MPa, 2.5);  // the noise is 2 MPa
  }
  std::printf("  residual sigma %.3f MPa, best start %d (%s)\n",
              std::sqrt(fit.residual_variance_MPa2), fit.best_start,
              fit.starts[static_cast<std::size_t>(fit.best_start)].description.c_str());
  const auto held_out = synthetic_log(truth(), 60, 300, 2.0, 60);
  const double rms = id::rms_stress_error_MPa(fit.material, held_out);
  std::printf("  held-out 60 C: RMS %.3f MPa\n", rms);
  EXPECT_LT(rms, 3.0);
  expect_vertices_recovered(fit);
  for (const auto& p : fit.parameters) EXPECT_TRUE(std::isfinite(p.sigma)) << p.name;
}

TEST(IdentifyTensile, AStartMaterial20PercentOffStillFindsIt) {
  // Every vertex strain x1.2 and stress x0.8 (at every temperature): 20 % off in both.
  md::VertexLines v = md::vertices_from_coefficients(truth().coeffs);
  for (md::VertexLine* l : {&v.af, &v.ms, &v.mf, &v.as}) {
    l->e_per_K *= 1.2;
    l->e0 *= 1.2;
    l->p_Pa_per_K *= 0.8;
    l->p0_Pa *= 0.8;
  }
  md::Material off = truth();
  off.name = "20-percent-off";
  off.coeffs = md::coefficients_from_vertices(v);
  ASSERT_NO_THROW(md::validate(off, "off"));
  const auto logs = training_logs(truth());
  const auto held_out = synthetic_log(truth(), 60, 300, 2.0, 60);
  std::printf("  start material: held-out RMS %.2f MPa\n", id::rms_stress_error_MPa(off, held_out));
  id::TensileFitOptions o;
  o.start = off;
  const id::TensileFitResult fit = id::fit_tensile(logs, o);
  const double rms = id::rms_stress_error_MPa(fit.material, held_out);
  std::printf("  fitted: held-out RMS %.3f MPa (best start %s)\n", rms,
              fit.starts[static_cast<std::size_t>(fit.best_start)].description.c_str());
  EXPECT_LT(rms, 3.0);
  // The same minimum as from the default start: equal cost and coefficients.
  const id::TensileFitResult ref = id::fit_tensile(logs);
  EXPECT_NEAR(fit.rms_MPa, ref.rms_MPa, 1e-6 * ref.rms_MPa);
  for (std::size_t k = 0; k < fit.vertices.size(); ++k) {
    EXPECT_NEAR(fit.vertices[k].stress_MPa, ref.vertices[k].stress_MPa, 1e-3);
    EXPECT_NEAR(fit.vertices[k].strain, ref.vertices[k].strain, 1e-7);
  }
  // Without the perturbed starts (starts = 1), the local solve from this start alone:
  o.starts = 1;
  const id::TensileFitResult single = id::fit_tensile(logs, o);
  std::printf("  single start from it: RMS %.3f MPa (%s)\n", single.rms_MPa,
              single.termination.c_str());
}

TEST(IdentifyTensile, LogsAtOneTemperatureReportTheSlopesUnidentifiable) {
  const std::vector<id::TensileLog> logs = {synthetic_log(truth(), 45, 300, 2.0, 1),
                                            synthetic_log(truth(), 45, 300, 2.0, 2)};
  id::TensileFitOptions o;
  o.starts = 3;
  const id::TensileFitResult fit = id::fit_tensile(logs, o);
  EXPECT_EQ(fit.rank, 8);
  for (const char* name :
       {"e_a_per_K[0]", "e_a_per_K[1]", "e_a_per_K[2]", "e_a_per_K[3]", "p_a_MPa_per_K[0]",
        "p_a_MPa_per_K[1]", "p_a_MPa_per_K[2]", "p_a_MPa_per_K[3]"}) {
    EXPECT_NE(std::find(fit.unidentifiable.begin(), fit.unidentifiable.end(), name),
              fit.unidentifiable.end())
        << name;
  }
  ASSERT_FALSE(fit.identifiability_notes.empty());
  EXPECT_CONTAINS(fit.identifiability_notes.front(), "every log is at 45 C");
  EXPECT_CONTAINS(fit.identifiability_notes.front(), "two or more temperatures");
  // The values at 45 C are still determined, and the fit is as good as the noise.
  for (const auto& p : fit.parameters) {
    if (p.name.rfind("e_at_ref", 0) == 0 || p.name.rfind("p_at_ref", 0) == 0) {
      EXPECT_TRUE(p.identifiable) << p.name;
    }
  }
  for (const auto& l : fit.logs) EXPECT_LT(l.rms_MPa, 2.5);
}

TEST(IdentifyTensile, RobustLossShrugsOffOutliers) {
  auto logs = training_logs(truth());
  for (auto& l : logs) {
    for (std::size_t i = 7; i < l.size(); i += 29) l.stress_Pa[i] += 150e6;  // spikes
  }
  id::TensileFitOptions o;
  o.loss = id::LossKind::cauchy;
  o.loss_scale_MPa = 4.0;
  o.starts = 3;
  const auto fit = id::fit_tensile(logs, o);
  const auto held_out = synthetic_log(truth(), 60, 300, 2.0, 60);
  const double rms = id::rms_stress_error_MPa(fit.material, held_out);
  std::printf("  cauchy with spikes: held-out RMS %.3f MPa\n", rms);
  EXPECT_LT(rms, 3.0);
}

TEST(IdentifyTensile, BadOptionsAreRefused) {
  const auto logs = training_logs(truth(), 100);
  id::TensileFitOptions o;
  o.starts = 0;
  EXPECT_THROW(id::fit_tensile(logs, o), id::FitError);
  o.starts = 1;
  o.initial_m = 1.5;
  EXPECT_THROW(id::fit_tensile(logs, o), id::FitError);
  EXPECT_THROW(id::fit_tensile({}, {}), id::FitError);
}

}  // namespace
