// Rig files (format smactl-rig/1, models/include/smactl/models/rig.hpp): the built-in rigs and
// the example files they are compiled from parse and agree; the thesis tables arrive in SI units
// in the Rig struct; every user mistake gives a RigError naming the source, the YAML position
// (line:column), the key and the bad value.
#include <smactl/models/material.hpp>
#include <smactl/models/plant.hpp>
#include <smactl/models/reachability.hpp>
#include <smactl/models/rig.hpp>

#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#ifndef SMACTL_SOURCE_DIR
#error "SMACTL_SOURCE_DIR (the repository root) must be defined by the build"
#endif

namespace {

namespace fs = std::filesystem;
namespace md = smactl::models;

const std::vector<std::string> kBuiltinNames = {"mass",   "bias-spring", "differential",
                                                "finger", "beam",        "frame"};

fs::path example_rig(const std::string& name) {
  return fs::path(SMACTL_SOURCE_DIR) / "examples" / "rigs" / (name + ".yaml");
}

void write_text(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
  ASSERT_TRUE(out.good()) << "cannot write " << p;
}

/// `text` with the single occurrence of `from` replaced by `to` (a test changes one thing).
std::string with(const std::string& text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << "'" << from << "' not in the base text";
  if (at == std::string::npos) return text;
  EXPECT_EQ(text.find(from, at + 1), std::string::npos) << "'" << from << "' is not unique";
  return text.substr(0, at) + to + text.substr(at + from.size());
}

/// "source:line:column" (1-based, as the parser reports YAML marks) of the first character of
/// `token` inside the first occurrence of `context` in `text` (token defaults to the context).
std::string pos(const std::string& source, const std::string& text, const std::string& context,
                const std::string& token = "") {
  const auto c = text.find(context);
  const auto in = c == std::string::npos ? c : context.find(token.empty() ? context : token);
  EXPECT_NE(c, std::string::npos) << "'" << context << "' not in the text";
  EXPECT_NE(in, std::string::npos) << "'" << token << "' not in '" << context << "'";
  if (c == std::string::npos || in == std::string::npos) return source + ":?:?";
  const std::size_t at = c + in;
  int line = 1;
  std::size_t line_start = 0;
  for (std::size_t i = 0; i < at; ++i) {
    if (text[i] == '\n') {
      ++line;
      line_start = i + 1;
    }
  }
  return source + ":" + std::to_string(line) + ":" + std::to_string(at - line_start + 1);
}

/// The RigError message of parsing `text`, or "" (with a test failure) if it parsed.
std::string rig_error(const std::string& text, const std::string& source = "broken.yaml") {
  try {
    md::parse_rig(text, source);
  } catch (const md::RigError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected a RigError, got another exception: " << e.what();
    return e.what();
  }
  ADD_FAILURE() << "expected a RigError, the rig parsed";
  return "";
}

#define EXPECT_CONTAINS(haystack, needle) \
  EXPECT_NE(std::string(haystack).find(needle), std::string::npos) << "text:\n" << (haystack)

/// SI values converted from the file's units (mm, g, GPa, ...): a product with a power of ten
/// is exact to a few ulp.
#define EXPECT_SI(actual, expected) EXPECT_NEAR((actual), (expected), 1e-12 * std::abs(expected))

// Valid base texts the error tests change one thing in. They follow examples/rigs/ but are
// written out here so that editing an example cannot silently change what a test checks.
const std::string kMass = R"(format: smactl-rig/1
name: mass-base
type: mass
material: niti-default
ambient_C: 22
sample_rate_Hz: 20
internal_step_s: 0.0002
wire:
  l_ref_mm: 178.5
  area_mm2: 0.06
  tau_s: 4.0
  c_K_per_A2: 250
mechanics:
  mass_kg: 1.63
  damping_N_s_per_m: 7
limits:
  max_current_A: 1.0
  max_temperature_C: 100
  max_heating_rate_K_per_s: 60
da:
  resolution_A: 0.0005
sensors:
  q: {resolution_mm: 0.006, noise_mm: 0.002}
pi:
  wire: {kp_A2_per_m: 800, ti_s: 1.0}
mismatch:
  seed: 1
  ambient_offset_K: 1.0
  tau_scale: 1.1
)";

const std::string kDifferential = R"(format: smactl-rig/1
name: differential-base
type: differential
material: niti-default
wire:
  l_ref_mm: 209
  area_mm2: 0.06
  tau_s: 4.0
  c_K_per_A2: 250
mechanics:
  mass_kg: 0.080
  damping_N_s_per_m: 10
prestrain:
  martensite_fraction: 0.5
limits:
  max_current_A: 1.0
  max_temperature_C: 100
  max_heating_rate_K_per_s: 60
sensors:
  q: {resolution_mm: 0.006, noise_mm: 0.002}
pi:
  pair: {kp_A2_per_m: 3000, ti_s: 3.8}
mismatch:
  seed: 3
  prestrain_sigma: 0.001
)";

const std::string kBeam = R"(format: smactl-rig/1
name: beam-base
type: beam
material: niti-default
ambient_C: 22
sample_rate_Hz: 20
prestrain:
  strain: 0.022
beam:
  width_mm: 8.5
  thickness_mm: 1.6
  length_mm: 166
  wire_width_mm: 0.6
  wire_thickness_mm: 0.1
  wire_offset_mm: 0.7
  wire_centre_x_mm: 2.125
  matrix_modulus_GPa: 1.5
  matrix: {density_kg_per_m3: 900, specific_heat_J_per_kgK: 2500, conductivity_W_per_mK: 0.15}
  wire: {density_kg_per_m3: 6700, specific_heat_J_per_kgK: 530, conductivity_W_per_mK: 56,
         resistivity_ohm_m: 1.5e-6}
  heat_transfer_W_per_m2K: 22
  mesh_refinement: 2
  thermal_step_s: 0.01
limits:
  max_current_A: 1.0
  max_temperature_C: 90
  max_heating_rate_K_per_s: 60
sensors:
  curvature: {noise_per_m: 1.7e-4}
pi:
  beam: {kp_A2_m: 20, ti_s: 140}
mismatch:
  seed: 5
  heat_transfer_scale: 1.1
)";

/// A fresh temporary directory per test, removed afterwards.
class RigFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("smactl_rig_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  fs::path dir_;
};

// ---------------------------------------------------------------------------------------------
// Built-in rigs and the example files

TEST(RigBuiltin, NamesAreTheSixThesisRigs) {
  EXPECT_EQ(md::builtin_rig_names(), kBuiltinNames);
}

TEST(RigBuiltin, EveryBuiltinParses) {
  for (const std::string& name : md::builtin_rig_names()) {
    SCOPED_TRACE(name);
    md::Rig rig;
    ASSERT_NO_THROW(rig = md::resolve_rig(name));
    EXPECT_EQ(rig.name, name);
    EXPECT_EQ(md::to_string(rig.type), name);  // each built-in is named after its type
    EXPECT_CONTAINS(rig.source, name);
    EXPECT_EQ(rig.material.name, "niti-default");
    EXPECT_EQ(static_cast<int>(rig.pi.size()), rig.channel_count());
    EXPECT_EQ(static_cast<int>(rig.sensors.size()), rig.output_count());
    EXPECT_FALSE(rig.assumptions.empty()) << "every example documents its assumptions";
  }
}

TEST(RigBuiltin, ChannelAndOutputCounts) {
  const std::vector<int> channels = {1, 1, 1, 2, 1, 4};
  for (std::size_t i = 0; i < kBuiltinNames.size(); ++i) {
    const md::Rig rig = md::resolve_rig(kBuiltinNames[i]);
    EXPECT_EQ(rig.channel_count(), channels[i]) << kBuiltinNames[i];
    EXPECT_EQ(rig.output_count(), channels[i]) << kBuiltinNames[i];
  }
}

/// The example file and the compiled-in copy agree in every number the plant uses (they come
/// from the same text, so exactly).
void expect_same_rig(const md::Rig& a, const md::Rig& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.type, b.type);
  EXPECT_EQ(a.material.name, b.material.name);
  for (int k = 0; k < 4; ++k) {
    EXPECT_EQ(a.material.coeffs.e[k], b.material.coeffs.e[k]);
    EXPECT_EQ(a.material.coeffs.p_Pa[k], b.material.coeffs.p_Pa[k]);
  }
  EXPECT_EQ(a.ambient_C, b.ambient_C);
  EXPECT_EQ(a.sample_rate_Hz, b.sample_rate_Hz);
  EXPECT_EQ(a.internal_step_s, b.internal_step_s);
  EXPECT_EQ(a.da_resolution_A, b.da_resolution_A);
  EXPECT_EQ(a.limits.max_current_A, b.limits.max_current_A);
  EXPECT_EQ(a.limits.max_temperature_C, b.limits.max_temperature_C);
  EXPECT_EQ(a.limits.max_heating_rate_K_per_s, b.limits.max_heating_rate_K_per_s);
  EXPECT_EQ(a.wire.l_ref_m, b.wire.l_ref_m);
  EXPECT_EQ(a.wire.area_m2, b.wire.area_m2);
  EXPECT_EQ(a.wire.tau_s, b.wire.tau_s);
  EXPECT_EQ(a.wire.c_K_per_A2, b.wire.c_K_per_A2);
  EXPECT_EQ(a.mass_kg, b.mass_kg);
  EXPECT_EQ(a.damping_N_s_per_m, b.damping_N_s_per_m);
  ASSERT_EQ(a.spring.has_value(), b.spring.has_value());
  if (a.spring) {
    EXPECT_EQ(a.spring->stiffness_N_per_m, b.spring->stiffness_N_per_m);
    EXPECT_EQ(a.spring->pretension_m, b.spring->pretension_m);
  }
  EXPECT_EQ(a.prestrain.martensite_fraction, b.prestrain.martensite_fraction);
  EXPECT_EQ(a.prestrain.strain, b.prestrain.strain);
  ASSERT_EQ(a.finger.has_value(), b.finger.has_value());
  if (a.finger) {
    const md::FingerGeometry &ga = a.finger->geometry, &gb = b.finger->geometry;
    EXPECT_EQ(ga.L0_m, gb.L0_m);
    EXPECT_EQ(ga.L1_m, gb.L1_m);
    EXPECT_EQ(ga.L2_m, gb.L2_m);
    EXPECT_EQ(ga.M1_kg, gb.M1_kg);
    EXPECT_EQ(ga.M2_kg, gb.M2_kg);
    EXPECT_EQ(ga.pulley_radius_m, gb.pulley_radius_m);
    EXPECT_EQ(ga.phi_m_rad, gb.phi_m_rad);
    EXPECT_EQ(a.finger->wire_length_m, b.finger->wire_length_m);
    EXPECT_EQ(a.finger->damping_ratio, b.finger->damping_ratio);
  }
  ASSERT_EQ(a.beam.has_value(), b.beam.has_value());
  if (a.beam) {
    EXPECT_EQ(a.beam->section.thickness_m, b.beam->section.thickness_m);
    EXPECT_EQ(a.beam->section.wire_offset_m, b.beam->section.wire_offset_m);
    EXPECT_EQ(a.beam->length_m, b.beam->length_m);
    EXPECT_EQ(a.beam->matrix_modulus_Pa, b.beam->matrix_modulus_Pa);
    EXPECT_EQ(a.beam->thermal.heat_transfer_W_per_m2K, b.beam->thermal.heat_transfer_W_per_m2K);
    EXPECT_EQ(a.beam->thermal_step_s, b.beam->thermal_step_s);
    EXPECT_EQ(a.beam->mesh_refinement, b.beam->mesh_refinement);
  }
  ASSERT_EQ(a.pi.size(), b.pi.size());
  for (std::size_t i = 0; i < a.pi.size(); ++i) {
    EXPECT_EQ(a.pi[i].kp, b.pi[i].kp);
    EXPECT_EQ(a.pi[i].ti_s, b.pi[i].ti_s);
  }
  ASSERT_EQ(a.sensors.size(), b.sensors.size());
  for (std::size_t i = 0; i < a.sensors.size(); ++i) {
    EXPECT_EQ(a.sensors[i].resolution, b.sensors[i].resolution);
    EXPECT_EQ(a.sensors[i].noise_sigma, b.sensors[i].noise_sigma);
  }
  EXPECT_EQ(a.mismatch.seed, b.mismatch.seed);
  EXPECT_EQ(a.mismatch.ambient_offset_K, b.mismatch.ambient_offset_K);
  EXPECT_EQ(a.mismatch.tau_scale, b.mismatch.tau_scale);
  EXPECT_EQ(a.mismatch.c_scale, b.mismatch.c_scale);
  EXPECT_EQ(a.mismatch.heat_transfer_scale, b.mismatch.heat_transfer_scale);
  EXPECT_EQ(a.mismatch.transformation_stress_offset_MPa,
            b.mismatch.transformation_stress_offset_MPa);
  EXPECT_EQ(a.mismatch.prestrain_sigma, b.mismatch.prestrain_sigma);
  EXPECT_EQ(a.mismatch.tau_rel_sigma, b.mismatch.tau_rel_sigma);
  EXPECT_EQ(a.mismatch.c_rel_sigma, b.mismatch.c_rel_sigma);
  EXPECT_EQ(a.assumptions, b.assumptions);
}

TEST(RigBuiltin, ExampleFilesParseAndEqualTheBuiltins) {
  for (const std::string& name : kBuiltinNames) {
    SCOPED_TRACE(name);
    const fs::path file = example_rig(name);
    md::Rig from_file;
    ASSERT_NO_THROW(from_file = md::load_rig_file(file.string()));
    EXPECT_EQ(from_file.source, file.string());
    expect_same_rig(from_file, md::resolve_rig(name));
    // resolve_rig also takes a path
    EXPECT_EQ(md::resolve_rig(file.string()).source, file.string());
  }
}

TEST(RigBuiltin, EveryExampleRigFileParses) {
  // the built-ins and the variants beside them (differential-per-wire, finger-per-wire)
  int files = 0;
  for (const auto& e : fs::directory_iterator(fs::path(SMACTL_SOURCE_DIR) / "examples" / "rigs")) {
    if (e.path().extension() != ".yaml") continue;
    SCOPED_TRACE(e.path().string());
    md::Rig r;
    ASSERT_NO_THROW(r = md::load_rig_file(e.path().string()));
    EXPECT_EQ(static_cast<int>(r.pi.size()), r.channel_count());
    EXPECT_EQ(r.name, e.path().stem().string());
    ++files;
  }
  EXPECT_GE(files, 8);
}

TEST(RigBuiltin, UnknownNameListsTheBuiltins) {
  try {
    md::resolve_rig("massive");
    FAIL() << "resolved a rig that does not exist";
  } catch (const md::RigError& e) {
    EXPECT_CONTAINS(e.what(), "massive");
    for (const std::string& n : kBuiltinNames) EXPECT_CONTAINS(e.what(), n);
  }
}

// ---------------------------------------------------------------------------------------------
// Thesis tables in SI units

TEST(RigValues, MassRigTable33) {
  const md::Rig r = md::resolve_rig("mass");
  EXPECT_EQ(r.type, md::RigType::mass);
  EXPECT_SI(r.wire.l_ref_m, 0.1785);   // 178.5 mm
  EXPECT_SI(r.wire.area_m2, 0.06e-6);  // 0.06 mm^2
  EXPECT_SI(r.mass_kg, 1.63);
  EXPECT_SI(r.damping_N_s_per_m, 7.0);
  EXPECT_SI(r.wire.tau_s, 4.0);
  EXPECT_SI(r.wire.c_K_per_A2, 250.0);
  EXPECT_SI(r.ambient_C, 22.0);
  EXPECT_SI(r.sample_rate_Hz, 20.0);
  EXPECT_SI(r.limits.max_current_A, 1.0);
  ASSERT_EQ(r.pi.size(), 1u);
  // gains: the thesis's gain-margin procedure on this rig's material (the file's comment; the
  // thesis's 72 / 800 are for its wire, LinearThesis.RigFilesCarryTheGainMarginGains...)
  EXPECT_SI(r.pi[0].kp, 36.17);  // A^2/m
  EXPECT_SI(r.pi[0].ti_s, 4.0);
  EXPECT_SI(r.da_resolution_A, 0.5e-3);  // §3.2.1: 0.5 mA
  ASSERT_EQ(r.sensors.size(), 1u);
  EXPECT_SI(r.sensors[0].resolution, 6e-6);  // LVDT 6 um, in m
  EXPECT_SI(r.sensors[0].noise_sigma, 2e-6);
  EXPECT_FALSE(r.spring.has_value());
  EXPECT_FALSE(r.finger.has_value());
  EXPECT_FALSE(r.beam.has_value());
  EXPECT_TRUE(r.mismatch.any());
  EXPECT_EQ(r.mismatch.seed, 1u);
}

TEST(RigValues, BiasSpringRigTable34) {
  const md::Rig r = md::resolve_rig("bias-spring");
  EXPECT_EQ(r.type, md::RigType::bias_spring);
  EXPECT_SI(r.wire.l_ref_m, 0.209);
  EXPECT_SI(r.wire.area_m2, 0.06e-6);
  EXPECT_SI(r.mass_kg, 0.080);
  EXPECT_SI(r.damping_N_s_per_m, 10.0);
  ASSERT_TRUE(r.spring.has_value());
  EXPECT_SI(r.spring->stiffness_N_per_m, 3650.0);
  EXPECT_SI(r.spring->pretension_m, 10.1e-3);
  ASSERT_EQ(r.pi.size(), 1u);
  EXPECT_SI(r.pi[0].kp, 6497.0);
  EXPECT_SI(r.pi[0].ti_s, 4.0);
}

TEST(RigValues, DifferentialRigTable35) {
  const md::Rig r = md::resolve_rig("differential");
  EXPECT_EQ(r.type, md::RigType::differential);
  ASSERT_TRUE(r.prestrain.martensite_fraction.has_value());
  EXPECT_EQ(*r.prestrain.martensite_fraction, 0.5);  // §3.4
  EXPECT_FALSE(r.prestrain.strain.has_value());
  ASSERT_EQ(r.pi.size(), 1u);
  EXPECT_SI(r.pi[0].kp, 1799.0);
  EXPECT_SI(r.pi[0].ti_s, 4.0);
}

// amplifier: per-wire (docs/formats.md): a differential pair with one amplifier per wire has two
// unsigned channels wire1, wire2, whose pi: and daq.outputs: keys they are
TEST(RigValues, PerWireAmplifiersGiveTwoChannels) {
  const md::Rig single = md::parse_rig(kDifferential, "differential-base.yaml");
  EXPECT_EQ(single.amplifier, md::Amplifier::single);
  EXPECT_EQ(single.channel_names(), (std::vector<std::string>{"pair"}));
  const std::string t = with(with(kDifferential, "type: differential\n", "type: differential\namplifier: per-wire\n"),
                             "  pair: {kp_A2_per_m: 3000, ti_s: 3.8}\n",
                             "  wire1: {kp_A2_per_m: 3000, ti_s: 3.8}\n");
  const md::Rig r = md::parse_rig(t, "per-wire.yaml");
  EXPECT_EQ(r.amplifier, md::Amplifier::per_wire);
  EXPECT_EQ(r.channel_names(), (std::vector<std::string>{"wire1", "wire2"}));
  EXPECT_EQ(r.channel_count(), 2);
  EXPECT_EQ(r.output_count(), 1);
  ASSERT_EQ(r.pi.size(), 2u);  // one PI for the pair: wire2's gains are wire1's
  EXPECT_EQ(r.pi[1].ti_s, 3.8);
  EXPECT_EQ(r.pi[1].kp, r.pi[0].kp);
  const std::string same = with(t, "  wire1: {kp_A2_per_m: 3000, ti_s: 3.8}\n",
                                "  wire1: {kp_A2_per_m: 3000, ti_s: 3.8}\n  wire2: {kp_A2_per_m: 3000, ti_s: 3.8}\n");
  EXPECT_NO_THROW(md::parse_rig(same, "per-wire.yaml"));
  const std::string other = with(t, "  wire1: {kp_A2_per_m: 3000, ti_s: 3.8}\n",
                                 "  wire1: {kp_A2_per_m: 3000, ti_s: 3.8}\n  wire2: {kp_A2_per_m: 2000, ti_s: 3.0}\n");
  const std::string e0 = rig_error(other);
  EXPECT_CONTAINS(e0, pos("broken.yaml", other, "{kp_A2_per_m: 2000"));
  EXPECT_CONTAINS(e0, "has one PI, with pi.wire1's gains");
  const auto plant = md::make_plant(r, false);
  ASSERT_EQ(plant->channels().size(), 2u);
  EXPECT_FALSE(plant->channels()[0].is_signed);
  EXPECT_EQ(plant->channels()[0].positive_wires, std::vector<int>{0});
  EXPECT_EQ(plant->channels()[1].positive_wires, std::vector<int>{1});
  EXPECT_EQ(plant->channels()[0].output_sign, -plant->channels()[1].output_sign);
  // the pair's gains under the single amplifier's key are refused with the keys it expects
  const std::string old_pi = with(kDifferential, "type: differential\n", "type: differential\namplifier: per-wire\n");
  const std::string e1 = rig_error(old_pi);
  EXPECT_CONTAINS(e1, "unknown key 'pi.pair'");
  EXPECT_CONTAINS(e1, "wire1");
  const std::string bad = with(kDifferential, "type: differential\n", "type: differential\namplifier: dual\n");
  const std::string e2 = rig_error(bad);
  EXPECT_CONTAINS(e2, pos("broken.yaml", bad, "dual"));
  EXPECT_CONTAINS(e2, "value 'dual' is not an amplifier set-up");
  // the finger's two joints: four channels in pairs, each pair with its joint's gains
  std::ifstream fin(example_rig("finger"));
  std::stringstream fs_text;
  fs_text << fin.rdbuf();
  const std::string f = with(with(with(fs_text.str(), "type: finger\n", "type: finger\namplifier: per-wire\n"),
                                  "  joint1: {", "  joint1_pos: {"),
                             "  joint2: {", "  joint2_pos: {");
  const md::Rig finger = md::parse_rig(f, "finger-per-wire.yaml");
  EXPECT_EQ(finger.channel_names(), (std::vector<std::string>{"joint1_pos", "joint1_neg", "joint2_pos", "joint2_neg"}));
  ASSERT_EQ(finger.pi.size(), 4u);
  EXPECT_EQ(finger.pi[1].kp, finger.pi[0].kp);
  EXPECT_EQ(finger.pi[3].kp, finger.pi[2].kp);
  EXPECT_NE(finger.pi[2].kp, finger.pi[0].kp);
  const auto fp = md::make_plant(finger, false);
  ASSERT_EQ(fp->channels().size(), 4u);
  EXPECT_EQ(fp->channels()[3].positive_wires, std::vector<int>{3});
  EXPECT_EQ(fp->channels()[3].output, 1);
  // a one-wire rig has no pair to drive
  const std::string on_mass = with(kMass, "ambient_C: 22\n", "ambient_C: 22\namplifier: per-wire\n");
  EXPECT_CONTAINS(rig_error(on_mass), "unknown key 'amplifier'");
}

TEST(RigValues, FingerGeometryTable47) {
  const md::Rig r = md::resolve_rig("finger");
  EXPECT_EQ(r.type, md::RigType::finger);
  ASSERT_TRUE(r.finger.has_value());
  const md::FingerGeometry& g = r.finger->geometry;
  EXPECT_SI(g.L0_m, 80.0e-3);
  EXPECT_SI(g.L1_m, 77.0e-3);
  EXPECT_SI(g.L2_m, 85.0e-3);
  EXPECT_SI(g.Lc1_m, 46.1e-3);
  EXPECT_SI(g.Lc2_m, 31.5e-3);
  EXPECT_SI(g.M1_kg, 31.5e-3);
  EXPECT_SI(g.M2_kg, 20.7e-3);
  EXPECT_SI(g.J1_kg_m2, 1.556e-5);
  EXPECT_SI(g.J2_kg_m2, 1.246e-5);
  EXPECT_SI(g.L3_m, 44.0e-3);
  EXPECT_SI(g.L4_m, 44.0e-3);
  EXPECT_SI(g.M3_kg, 95.2e-3);
  EXPECT_SI(g.M4_kg, 14.8e-3);
  EXPECT_SI(g.J3_kg_m2, 0.685e-5);
  EXPECT_SI(g.J4_kg_m2, 0.0185e-5);
  EXPECT_SI(g.pulley_radius_m, 3.0e-3);
  EXPECT_SI(g.phi_m_rad[0], M_PI / 4);  // 45 deg
  EXPECT_SI(g.phi_m_rad[1], M_PI / 4);
  EXPECT_SI(g.gravity_m_per_s2, 9.81);
  EXPECT_SI(r.finger->wire_length_m, 209e-3);
  EXPECT_SI(r.finger->damping_ratio[0], 0.08);  // §4.2
  EXPECT_SI(r.finger->damping_ratio[1], 0.09);
  EXPECT_FALSE(r.finger->tip_load.has_value());
  EXPECT_EQ(r.wire.l_ref_m, 0.0) << "the finger's wire lengths come from wire_length_mm";
  EXPECT_SI(r.wire.area_m2, 0.06e-6);
  ASSERT_EQ(r.sensors.size(), 2u);
  EXPECT_SI(r.sensors[0].resolution, 7.6e-4);  // §4.3 potentiometers, rad
  EXPECT_SI(r.sensors[1].resolution, 7.2e-4);
  ASSERT_EQ(r.pi.size(), 2u);
  EXPECT_SI(r.pi[0].kp, 0.1035);  // A^2/rad (Table 4.8's procedure on this rig)
  EXPECT_SI(r.pi[1].kp, 0.346);
}

TEST(RigValues, BeamTable59) {
  const md::Rig r = md::resolve_rig("beam");
  EXPECT_EQ(r.type, md::RigType::beam);
  ASSERT_TRUE(r.beam.has_value());
  const md::BeamParameters& b = *r.beam;
  EXPECT_SI(b.section.width_m, 8.5e-3);
  EXPECT_SI(b.section.thickness_m, 1.6e-3);
  EXPECT_SI(b.section.wire_width_m, 0.6e-3);
  EXPECT_SI(b.section.wire_thickness_m, 0.1e-3);
  EXPECT_SI(b.section.wire_offset_m, 0.7e-3);  // d
  EXPECT_SI(b.section.wire_centre_x_m, 2.125e-3);
  EXPECT_SI(b.section.wire_area_m2(), 0.06e-6);
  EXPECT_SI(b.length_m, 0.166);
  EXPECT_SI(b.matrix_modulus_Pa, 1.5e9);  // D = 1.5 GPa
  EXPECT_SI(b.thermal.matrix_density_kg_per_m3, 900.0);
  EXPECT_SI(b.thermal.matrix_specific_heat_J_per_kgK, 2500.0);
  EXPECT_SI(b.thermal.matrix_conductivity_W_per_mK, 0.15);
  EXPECT_SI(b.thermal.wire_density_kg_per_m3, 6700.0);
  EXPECT_SI(b.thermal.wire_specific_heat_J_per_kgK, 530.0);
  EXPECT_SI(b.thermal.wire_conductivity_W_per_mK, 56.0);
  EXPECT_SI(b.thermal.wire_resistivity_ohm_m, 1.5e-6);
  EXPECT_SI(b.thermal.heat_transfer_W_per_m2K, 22.0);  // §5.3.2
  EXPECT_SI(b.thermal.ambient_C, r.ambient_C);
  EXPECT_EQ(b.mesh_refinement, 2);
  EXPECT_SI(b.thermal_step_s, 0.01);
  ASSERT_TRUE(r.prestrain.strain.has_value());
  EXPECT_SI(*r.prestrain.strain, 0.022);  // §5.3: 2.2 %
  ASSERT_EQ(r.pi.size(), 1u);
  EXPECT_SI(r.pi[0].kp, 20.0);  // Table 5.11
  EXPECT_SI(r.pi[0].ti_s, 140.0);
  ASSERT_EQ(r.sensors.size(), 1u);
  EXPECT_SI(r.sensors[0].noise_sigma, 1.7e-4);  // §5.5.2 camera, 1/m
  EXPECT_EQ(r.sensors[0].resolution, 0.0);
}

TEST(RigValues, FrameIsFourBeamsOf105mm) {
  const md::Rig r = md::resolve_rig("frame");
  EXPECT_EQ(r.type, md::RigType::frame);
  ASSERT_TRUE(r.beam.has_value());
  EXPECT_SI(r.beam->length_m, 0.105);
  EXPECT_SI(r.beam->section.thickness_m, 1.6e-3);
  EXPECT_EQ(r.pi.size(), 4u);
  EXPECT_EQ(r.sensors.size(), 4u);
}

TEST(RigValues, BaseTextsParse) {
  // The error tests below rely on these being valid.
  EXPECT_NO_THROW(md::parse_rig(kMass, "mass-base.yaml"));
  EXPECT_NO_THROW(md::parse_rig(kDifferential, "differential-base.yaml"));
  EXPECT_NO_THROW(md::parse_rig(kBeam, "beam-base.yaml"));
  // defaults where the base leaves keys out
  const md::Rig d = md::parse_rig(kDifferential, "differential-base.yaml");
  EXPECT_EQ(d.ambient_C, 22.0);
  EXPECT_EQ(d.sample_rate_Hz, 20.0);
  EXPECT_EQ(d.da_resolution_A, 5e-4);
  EXPECT_EQ(d.source, "differential-base.yaml");
}

// ---------------------------------------------------------------------------------------------
// Errors: each names the source, the YAML position, the key and the bad value

TEST(RigErrors, WrongFormat) {
  const std::string t = with(kMass, "format: smactl-rig/1", "format: smactl-rig/2");
  const std::string e = rig_error(t);
  EXPECT_CONTAINS(e, pos("broken.yaml", t, "smactl-rig/2"));
  EXPECT_CONTAINS(e, "'format'");
  EXPECT_CONTAINS(e, "'smactl-rig/2'");
  EXPECT_CONTAINS(e, "smactl-rig/1");  // what was expected
}

TEST(RigErrors, MaterialFormatIsNotARigFormat) {
  const std::string t = with(kMass, "format: smactl-rig/1", "format: smactl-material/1");
  const std::string e = rig_error(t);
  EXPECT_CONTAINS(e, pos("broken.yaml", t, "smactl-material/1"));
  EXPECT_CONTAINS(e, "'smactl-material/1'");
}

TEST(RigErrors, MissingFormat) {
  const std::string e = rig_error(with(kMass, "format: smactl-rig/1\n", ""));
  EXPECT_CONTAINS(e, "broken.yaml");
  EXPECT_CONTAINS(e, "'format'");
  EXPECT_CONTAINS(e, "(missing)");
  EXPECT_CONTAINS(e, "smactl-rig/1");
}

TEST(RigErrors, NotAMapping) {
  const std::string e = rig_error("- just\n- a list\n");
  EXPECT_CONTAINS(e, "broken.yaml");
  EXPECT_CONTAINS(e, "mapping");
}

TEST(RigErrors, InvalidYamlNamesLineAndColumn) {
  const std::string t = with(kMass, "  tau_s: 4.0\n", "  tau_s: [4.0\n");
  const std::string e = rig_error(t);
  EXPECT_CONTAINS(e, "broken.yaml:");
  EXPECT_CONTAINS(e, "not valid YAML");
}

TEST(RigErrors, UnknownType) {
  const std::string t = with(kMass, "type: mass", "type: pulley");
  const std::string e = rig_error(t);
  EXPECT_CONTAINS(e, pos("broken.yaml", t, "pulley"));
  EXPECT_CONTAINS(e, "'type'");
  EXPECT_CONTAINS(e, "'pulley'");
  for (const std::string& n : kBuiltinNames) EXPECT_CONTAINS(e, n);  // the known types
}

TEST(RigErrors, MissingType) {
  const std::string e = rig_error(with(kMass, "type: mass\n", ""));
  EXPECT_CONTAINS(e, "broken.yaml:");
  EXPECT_CONTAINS(e, "missing key 'type'");
}

TEST(RigErrors, UnknownTopLevelKey) {
  const std::string t = with(kMass, "ambient_C: 22\n", "ambient_C: 22\ncolour: red\n");
  const std::string e = rig_error(t);
  EXPECT_CONTAINS(e, pos("broken.yaml", t, "colour"));
  EXPECT_CONTAINS(e, "unknown key 'colour'");
  EXPECT_CONTAINS(e, "ambient_C");  // the list of known keys
}

TEST(RigErrors, SectionOfAnotherRigTypeIsUnknown) {
  // a spring section on a mass rig
  const std::string t = with(kMass, "limits:\n",
                             "spring:\n  stiffness_N_per_m: 3650\n  pretension_mm: 10\nlimits:\n");
  const std::string e = rig_error(t);
  EXPECT_CONTAINS(e, pos("broken.yaml", t, "spring:"));
  EXPECT_CONTAINS(e, "unknown key 'spring'");
}

TEST(RigErrors, UnknownKeyInSection) {
  const std::string t = with(kMass, "l_ref_mm: 178.5", "l_ref_m: 0.1785");
  const std::string e = rig_error(t);
  EXPECT_CONTAINS(e, pos("broken.yaml", t, "l_ref_m:"));
  EXPECT_CONTAINS(e, "unknown key 'wire.l_ref_m'");
  EXPECT_CONTAINS(e, "l_ref_mm");  // the key it should have been
}

TEST(RigErrors, UnknownKeyInFlowMapping) {
  const std::string t = with(kMass, "noise_mm: 0.002", "noise_um: 2");
  const std::string e = rig_error(t);
  EXPECT_CONTAINS(e, pos("broken.yaml", t, "noise_um"));
  EXPECT_CONTAINS(e, "sensors.q.noise_um");
}

TEST(RigErrors, MissingKeyInSection) {
  const std::string t = with(kMass, "  c_K_per_A2: 250\n", "");
  const std::string e = rig_error(t);
  EXPECT_CONTAINS(e, pos("broken.yaml", t, "l_ref_mm"));  // the wire mapping starts there
  EXPECT_CONTAINS(e, "missing key 'wire.c_K_per_A2'");
}

TEST(RigErrors, NonNumericValue) {
  const std::string t = with(kMass, "mass_kg: 1.63", "mass_kg: heavy");
  const std::string e = rig_error(t);
  EXPECT_CONTAINS(e, pos("broken.yaml", t, "heavy"));
  EXPECT_CONTAINS(e, "'mechanics.mass_kg'");
  EXPECT_CONTAINS(e, "'heavy'");
  EXPECT_CONTAINS(e, "not a number");
}

TEST(RigErrors, ListWhereANumberBelongs) {
  const std::string t = with(kMass, "area_mm2: 0.06", "area_mm2: [0.06]");
  const std::string e = rig_error(t);
  EXPECT_CONTAINS(e, pos("broken.yaml", t, "[0.06]"));
  EXPECT_CONTAINS(e, "'wire.area_mm2'");
  EXPECT_CONTAINS(e, "expected a number");
}

TEST(RigErrors, NegativeTau) {
  const std::string t = with(kMass, "tau_s: 4.0", "tau_s: -4.5");
  const std::string e = rig_error(t);
  EXPECT_CONTAINS(e, pos("broken.yaml", t, "tau_s: -4.5", "-4.5"));
  EXPECT_CONTAINS(e, "'wire.tau_s'");
  EXPECT_CONTAINS(e, "-4.5");
  EXPECT_CONTAINS(e, "must be > 0");
}

TEST(RigErrors, PrestrainWithBothFractionAndStrain) {
  const std::string t = with(kDifferential, "  martensite_fraction: 0.5\n",
                             "  martensite_fraction: 0.5\n  strain: 0.022\n");
  const std::string e = rig_error(t);
  // the prestrain mapping (its first key)
  EXPECT_CONTAINS(e, pos("broken.yaml", t, "martensite_fraction"));
  EXPECT_CONTAINS(e, "prestrain");
  EXPECT_CONTAINS(e, "exactly one of martensite_fraction, strain");
}

TEST(RigErrors, PrestrainWithNeither) {
  const std::string t =
      with(kDifferential, "prestrain:\n  martensite_fraction: 0.5\n", "prestrain: {}\n");
  const std::string e = rig_error(t);
  EXPECT_CONTAINS(e, pos("broken.yaml", t, ": {}", "{}"));
  EXPECT_CONTAINS(e, "prestrain");
  EXPECT_CONTAINS(e, "exactly one of martensite_fraction, strain");
}

TEST(RigErrors, PrestrainMissingOnDifferential) {
  const std::string t = with(kDifferential, "prestrain:\n  martensite_fraction: 0.5\n", "");
  const std::string e = rig_error(t);
  EXPECT_CONTAINS(e, "broken.yaml:1:1");  // the document
  EXPECT_CONTAINS(e, "missing section 'prestrain'");
}

TEST(RigErrors, PrestrainFractionOutOfRange) {
  const std::string t = with(kDifferential, "martensite_fraction: 0.5", "martensite_fraction: 1.5");
  const std::string e = rig_error(t);
  EXPECT_CONTAINS(e, pos("broken.yaml", t, "martensite_fraction: 1.5", "1.5"));
  EXPECT_CONTAINS(e, "'prestrain.martensite_fraction'");
  EXPECT_CONTAINS(e, "1.5");
  EXPECT_CONTAINS(e, "[0, 1]");
}

TEST(RigErrors, PrestrainStrainInPercent) {
  const std::string t = with(kBeam, "strain: 0.022", "strain: 2.2");
  const std::string e = rig_error(t);
  EXPECT_CONTAINS(e, pos("broken.yaml", t, "strain: 2.2", "2.2"));
  EXPECT_CONTAINS(e, "'prestrain.strain'");
  EXPECT_CONTAINS(e, "not %");
}

TEST(RigErrors, PrestrainOnMassRigIsUnknown) {
  const std::string t = with(kMass, "limits:\n", "prestrain:\n  strain: 0.01\nlimits:\n");
  const std::string e = rig_error(t);
  EXPECT_CONTAINS(e, pos("broken.yaml", t, "prestrain:"));
  EXPECT_CONTAINS(e, "unknown key 'prestrain'");
}

TEST(RigErrors, HeatTransferScaleOnMassRig) {
  const std::string t = with(kMass, "  tau_scale: 1.1\n", "  heat_transfer_scale: 1.1\n");
  const std::string e = rig_error(t);
  EXPECT_CONTAINS(e, pos("broken.yaml", t, "heat_transfer_scale"));
  EXPECT_CONTAINS(e, "'mismatch.heat_transfer_scale' does not apply to a mass rig");
  EXPECT_CONTAINS(e, "use tau_scale, c_scale");  // the explanation
}

TEST(RigErrors, TauScaleOnBeam) {
  const std::string t = with(kBeam, "  heat_transfer_scale: 1.1\n", "  tau_scale: 1.1\n");
  const std::string e = rig_error(t);
  EXPECT_CONTAINS(e, pos("broken.yaml", t, "tau_scale"));
  EXPECT_CONTAINS(e, "'mismatch.tau_scale' does not apply to a beam rig");
  EXPECT_CONTAINS(e, "FEM: use heat_transfer_scale");
}

TEST(RigErrors, PrestrainOffsetOnMassRig) {
  const std::string t = with(kMass, "  tau_scale: 1.1\n", "  prestrain_offset: 0.001\n");
  const std::string e = rig_error(t);
  EXPECT_CONTAINS(e, pos("broken.yaml", t, "prestrain_offset"));
  EXPECT_CONTAINS(e, "'mismatch.prestrain_offset' does not apply to a mass rig");
  EXPECT_CONTAINS(e, "not pre-strained");
}

TEST(RigErrors, UnknownMismatchKey) {
  const std::string t = with(kMass, "  tau_scale: 1.1\n", "  friction_scale: 2\n");
  const std::string e = rig_error(t);
  EXPECT_CONTAINS(e, pos("broken.yaml", t, "friction_scale"));
  EXPECT_CONTAINS(e, "unknown key 'mismatch.friction_scale'");
}

TEST(RigErrors, NegativeSeed) {
  const std::string t = with(kMass, "seed: 1", "seed: -3");
  const std::string e = rig_error(t);
  EXPECT_CONTAINS(e, pos("broken.yaml", t, "seed: -3", "-3"));
  EXPECT_CONTAINS(e, "'mismatch.seed'");
  EXPECT_CONTAINS(e, "integer in [0, 2^53]");
}

TEST(RigErrors, BeamThermalStepDoesNotDivideSamplePeriod) {
  const std::string t = with(kBeam, "thermal_step_s: 0.01", "thermal_step_s: 0.03");
  const std::string e = rig_error(t);
  EXPECT_CONTAINS(e, "broken.yaml:");
  EXPECT_CONTAINS(e, "'beam.thermal_step_s'");
  EXPECT_CONTAINS(e, "0.03");
  EXPECT_CONTAINS(e, "0.05");  // the sample period at 20 Hz
  EXPECT_CONTAINS(e, "whole steps");
}

// The sample-period check points at the thermal_step_s value the user wrote (once a bug: it
// pointed at the `beam:` mapping).
TEST(RigErrors, BeamThermalStepErrorPointsAtTheValue) {
  const std::string t = with(kBeam, "thermal_step_s: 0.01", "thermal_step_s: 0.03");
  EXPECT_CONTAINS(rig_error(t), pos("broken.yaml", t, "thermal_step_s: 0.03", "0.03"));
}

TEST(RigErrors, BeamThermalStepLongerThanSamplePeriod) {
  const std::string t = with(kBeam, "thermal_step_s: 0.01", "thermal_step_s: 0.1");
  const std::string e = rig_error(t);
  EXPECT_CONTAINS(e, "'beam.thermal_step_s'");
  EXPECT_CONTAINS(e, "0.1");
}

TEST(RigErrors, BeamWireOffsetOutsideSection) {
  // offset + wire_thickness/2 = 0.8 + 0.05 >= thickness/2 = 0.8
  const std::string t = with(kBeam, "wire_offset_mm: 0.7", "wire_offset_mm: 0.8");
  const std::string e = rig_error(t);
  EXPECT_CONTAINS(e, pos("broken.yaml", t, "wire_offset_mm: 0.8", "0.8"));
  EXPECT_CONTAINS(e, "'beam.wire_offset_mm'");
  EXPECT_CONTAINS(e, "value 0.8");
  EXPECT_CONTAINS(e, "outside the beam");
}

TEST(RigErrors, BeamWireCentreOutsideHalfSection) {
  const std::string t = with(kBeam, "wire_centre_x_mm: 2.125", "wire_centre_x_mm: 4.0");
  const std::string e = rig_error(t);
  EXPECT_CONTAINS(e, pos("broken.yaml", t, "wire_centre_x_mm: 4.0", "4.0"));
  EXPECT_CONTAINS(e, "'beam.wire_centre_x_mm'");
  EXPECT_CONTAINS(e, "value 4");
}

TEST(RigErrors, BeamMeshRefinementNotAnInteger) {
  const std::string t = with(kBeam, "mesh_refinement: 2", "mesh_refinement: 2.5");
  const std::string e = rig_error(t);
  EXPECT_CONTAINS(e, pos("broken.yaml", t, "mesh_refinement: 2.5", "2.5"));
  EXPECT_CONTAINS(e, "'beam.mesh_refinement'");
  EXPECT_CONTAINS(e, "integer 1..8");
}

TEST(RigErrors, MissingSensorsEntry) {
  const std::string t =
      with(kMass, "sensors:\n  q: {resolution_mm: 0.006, noise_mm: 0.002}\n", "sensors: {}\n");
  const std::string e = rig_error(t);
  EXPECT_CONTAINS(e, pos("broken.yaml", t, ": {}", "{}"));
  EXPECT_CONTAINS(e, "missing section 'sensors.q'");
}

// A missing entry of a section is named with its parent (sensors.q), like every other key.
TEST(RigErrors, MissingSensorsEntryNamesTheFullKey) {
  const std::string t =
      with(kMass, "sensors:\n  q: {resolution_mm: 0.006, noise_mm: 0.002}\n", "sensors: {}\n");
  EXPECT_CONTAINS(rig_error(t), "sensors.q");
}

TEST(RigErrors, MissingSensorsSection) {
  const std::string t = with(kMass, "sensors:\n  q: {resolution_mm: 0.006, noise_mm: 0.002}\n", "");
  const std::string e = rig_error(t);
  EXPECT_CONTAINS(e, "broken.yaml:1:1");
  EXPECT_CONTAINS(e, "missing section 'sensors'");
}

TEST(RigErrors, SensorOfAnotherRigType) {
  const std::string t = with(kMass, "  q: {", "  phi1: {");
  const std::string e = rig_error(t);
  EXPECT_CONTAINS(e, pos("broken.yaml", t, "phi1"));
  EXPECT_CONTAINS(e, "unknown key 'sensors.phi1'");
}

TEST(RigErrors, NegativeSensorNoise) {
  const std::string t = with(kMass, "noise_mm: 0.002", "noise_mm: -0.002");
  const std::string e = rig_error(t);
  EXPECT_CONTAINS(e, pos("broken.yaml", t, "-0.002"));
  EXPECT_CONTAINS(e, "'sensors.q.noise_mm'");
  EXPECT_CONTAINS(e, "must be >= 0");
}

TEST(RigErrors, MissingPiGain) {
  const std::string t = with(kMass, "kp_A2_per_m: 800, ", "");
  const std::string e = rig_error(t);
  EXPECT_CONTAINS(e, pos("broken.yaml", t, "wire: {ti_s", "{"));
  EXPECT_CONTAINS(e, "missing key 'pi.wire.kp_A2_per_m'");
}

TEST(RigErrors, AmbientOutsideMaterialRange) {
  const std::string t = with(kMass, "ambient_C: 22", "ambient_C: 15");
  const std::string e = rig_error(t);
  EXPECT_CONTAINS(e, pos("broken.yaml", t, "ambient_C: 15", "15"));
  EXPECT_CONTAINS(e, "'ambient_C'");
  EXPECT_CONTAINS(e, "value 15");
  EXPECT_CONTAINS(e, "[20, 100]");  // niti-default's range
}

TEST(RigErrors, MaxTemperatureBelowAmbient) {
  const std::string t = with(kMass, "max_temperature_C: 100", "max_temperature_C: 21");
  const std::string e = rig_error(t);
  EXPECT_CONTAINS(e, pos("broken.yaml", t, "max_temperature_C: 21", "21"));
  EXPECT_CONTAINS(e, "'limits.max_temperature_C'");
  EXPECT_CONTAINS(e, "above ambient_C");
}

TEST(RigErrors, InternalStepLongerThanHalfTheSamplePeriod) {
  // 20 Hz: the step may be at most 0.025 s
  const std::string t = with(kMass, "internal_step_s: 0.0002", "internal_step_s: 0.03");
  const std::string e = rig_error(t);
  EXPECT_CONTAINS(e, pos("broken.yaml", t, "internal_step_s: 0.03", "0.03"));
  EXPECT_CONTAINS(e, "'internal_step_s'");
  EXPECT_CONTAINS(e, "value 0.03");
  EXPECT_CONTAINS(e, "half the sample period 0.05 s");
  // exactly half is accepted
  EXPECT_NO_THROW(
      md::parse_rig(with(kMass, "internal_step_s: 0.0002", "internal_step_s: 0.025"), "ok.yaml"));
}

TEST(RigErrors, UnknownBuiltinMaterial) {
  const std::string t = with(kMass, "material: niti-default", "material: niti-special");
  const std::string e = rig_error(t);
  EXPECT_CONTAINS(e, pos("broken.yaml", t, "niti-special"));
  EXPECT_CONTAINS(e, "'material'");
  EXPECT_CONTAINS(e, "niti-special");
}

TEST(RigErrors, AssumptionsNotAList) {
  const std::string t = with(kMass, "mismatch:\n", "assumptions: none\nmismatch:\n");
  const std::string e = rig_error(t);
  EXPECT_CONTAINS(e, pos("broken.yaml", t, "assumptions: none", "none"));
  EXPECT_CONTAINS(e, "'assumptions'");
  EXPECT_CONTAINS(e, "list of texts");
}

// An assumption that YAML reads as a mapping (an unquoted ": ") is refused with file:line.
TEST(RigErrors, AssumptionThatIsAMappingNamesFileAndKey) {
  const std::string t =
      with(kMass, "mismatch:\n", "assumptions:\n  - tau: as Table 3.3\nmismatch:\n");
  const std::string e = rig_error(t);
  EXPECT_CONTAINS(e, pos("broken.yaml", t, "tau: as"));
  EXPECT_CONTAINS(e, "assumptions");
}

TEST_F(RigFiles, MissingMaterialFileNamesTheResolvedPath) {
  const std::string t = with(kMass, "material: niti-default", "material: nope.yaml");
  const fs::path rig_file = dir_ / "rig.yaml";
  write_text(rig_file, t);
  try {
    md::load_rig_file(rig_file.string());
    FAIL() << "loaded a rig whose material file does not exist";
  } catch (const md::RigError& e) {
    EXPECT_CONTAINS(e.what(), pos(rig_file.string(), t, "nope.yaml"));
    EXPECT_CONTAINS(e.what(), "'material'");
    EXPECT_CONTAINS(e.what(), (dir_ / "nope.yaml").string());  // next to the rig file
    EXPECT_CONTAINS(e.what(), "cannot open");
  }
}

TEST_F(RigFiles, RelativeMaterialPathNextToTheRigFile) {
  fs::create_directories(dir_ / "wires");
  fs::copy_file(fs::path(SMACTL_SOURCE_DIR) / "examples/materials/niti-default.yaml",
                dir_ / "wires" / "my-niti.yaml");
  const fs::path rig_file = dir_ / "rig.yaml";
  write_text(rig_file, with(kMass, "material: niti-default", "material: wires/my-niti.yaml"));
  md::Rig r;
  ASSERT_NO_THROW(r = md::load_rig_file(rig_file.string()));
  const md::Material& def = md::default_material();
  EXPECT_EQ(r.material.name, def.name);  // the name inside the copied file
  EXPECT_EQ(r.material.theta_min_C, def.theta_min_C);
  EXPECT_EQ(r.material.theta_max_C, def.theta_max_C);
  for (int k = 0; k < 4; ++k) {
    EXPECT_EQ(r.material.coeffs.e_per_K[k], def.coeffs.e_per_K[k]);
    EXPECT_EQ(r.material.coeffs.e[k], def.coeffs.e[k]);
    EXPECT_EQ(r.material.coeffs.p_Pa_per_K[k], def.coeffs.p_Pa_per_K[k]);
    EXPECT_EQ(r.material.coeffs.p_Pa[k], def.coeffs.p_Pa[k]);
  }
  // resolve_rig takes the same path
  EXPECT_NO_THROW(md::resolve_rig(rig_file.string()));
}

TEST_F(RigFiles, BrokenMaterialFileIsReportedThroughTheRig) {
  write_text(dir_ / "bad.yaml", "format: smactl-material/1\nname: bad\n");
  const fs::path rig_file = dir_ / "rig.yaml";
  const std::string t = with(kMass, "material: niti-default", "material: bad.yaml");
  write_text(rig_file, t);
  try {
    md::load_rig_file(rig_file.string());
    FAIL() << "loaded a rig with a broken material";
  } catch (const md::RigError& e) {
    EXPECT_CONTAINS(e.what(), pos(rig_file.string(), t, "bad.yaml"));
    EXPECT_CONTAINS(e.what(), (dir_ / "bad.yaml").string());
  }
}

TEST_F(RigFiles, MissingRigFile) {
  const std::string p = (dir_ / "none.yaml").string();
  try {
    md::load_rig_file(p);
    FAIL() << "loaded a rig file that does not exist";
  } catch (const md::RigError& e) {
    EXPECT_CONTAINS(e.what(), p);
    EXPECT_CONTAINS(e.what(), "cannot open");
  }
}

}  // namespace

// Physical plausibility: a load the wire cannot carry at rest is refused with the numbers.
TEST(RigPlausibility, TwelveKilogramsOnTheMassWireAreRefusedWithTheStress) {
  const std::string t = with(kMass, "mass_kg: 1.63", "mass_kg: 12");
  const std::string e = rig_error(t);
  EXPECT_CONTAINS(e, pos("broken.yaml", t, "mass_kg: 12", "12"));
  EXPECT_CONTAINS(e, "'mechanics.mass_kg'");
  EXPECT_CONTAINS(e, "12 kg x 9.81 m/s^2 = 117.72 N");
  EXPECT_CONTAINS(e, "puts 1962 MPa in wire 'wire' (0.06 mm^2) at rest, above 800 MPa");
}

TEST(RigPlausibility, ASpringPretensionTheWireCannotCarryIsRefused) {
  // the bias-spring rig's spring (3650 N/m) pretensioned by 40 mm: about 146 N on 0.06 mm^2
  std::ifstream in(example_rig("bias-spring"));
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  const auto at = text.find("pretension_mm: ");
  ASSERT_NE(at, std::string::npos);
  const auto end = text.find_first_of(" \n", at + 15);
  const std::string t = text.substr(0, at) + "pretension_mm: 40" + text.substr(end);
  const std::string e = rig_error(t);
  EXPECT_CONTAINS(e, "'spring.pretension_mm'");
  EXPECT_CONTAINS(e, "above 800 MPa");
}

TEST(RigPlausibility, TheThesisRigsCarryPlausibleStressesAtRest) {
  // the mass rig: 1.63 kg x 9.81 m/s^2 on 0.06 mm^2 = 266.5 MPa (3.1 at rest)
  const auto mass = md::rest_wire_stresses_MPa(md::resolve_rig("mass"));
  ASSERT_EQ(mass.size(), 1u);
  EXPECT_NEAR(mass[0].second, 1.63 * 9.81 / 0.06, 0.5);
  for (const char* name : {"bias-spring", "differential", "finger"}) {
    for (const auto& [wire, sigma] : md::rest_wire_stresses_MPa(md::resolve_rig(name))) {
      EXPECT_LT(std::abs(sigma), md::kMaxPlausibleWireStress_MPa) << name << " wire " << wire;
    }
  }
  EXPECT_TRUE(md::rest_wire_stresses_MPa(md::resolve_rig("beam")).empty());
}
