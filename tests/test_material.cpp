// Material files: validation rejects each kind of broken file with key, value and rule;
// transformation terms convert; the default material reproduces what docs/results/default-material.md
// claims about the thesis's wire.
#include <smactl/models/material.hpp>
#include <smactl/models/thesis_wire.hpp>

#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <sstream>

namespace smactl::models {
namespace {

const char* kGood = R"(format: smactl-material/1
name: test
temperature_range_C: [20, 100]
e_a_per_K: [0.0004, 0, -0.0001, 0]
e_b: [-0.0146, 0.0070, 0.0422, -0.0013]
p_a_MPa_per_K: [9.53, 0, -0.2, 0]
p_b_MPa: [-319.2, 138.0, 86.2, -2.65]
)";

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const auto pos = s.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  return s.replace(pos, from.size(), to);
}

// Parses and returns the error message ("" if it parsed).
std::string error_of(const std::string& text) {
  try {
    parse_material(text, "bad.yaml");
  } catch (const MaterialError& e) {
    return e.what();
  }
  return "";
}

TEST(MaterialFile, GoodFileParses) {
  const Material m = parse_material(kGood, "good.yaml");
  EXPECT_EQ(m.name, "test");
  EXPECT_DOUBLE_EQ(m.coeffs.p_Pa[0], -319.2e6);
  EXPECT_DOUBLE_EQ(m.coeffs.e_per_K[0], 0.0004);
  // to_yaml round-trips.
  const Material back = parse_material(to_yaml(m), "roundtrip.yaml");
  for (int k = 0; k < 4; ++k) {
    EXPECT_DOUBLE_EQ(back.coeffs.p_Pa[k], m.coeffs.p_Pa[k]);
    EXPECT_DOUBLE_EQ(back.coeffs.e[k], m.coeffs.e[k]);
  }
}

TEST(MaterialFile, RejectsEachKindOfBrokenFile) {
  struct Case {
    std::string text, must_contain1, must_contain2;
  };
  const std::string g = kGood;
  const std::vector<Case> cases = {
      {replace(g, "smactl-material/1", "smactl-material/9"), "key 'format'", "smactl-material/9"},
      {replace(g, "p_b_MPa: [-319.2, 138.0, 86.2, -2.65]", ""), "missing key 'p_b_MPa'", ""},
      {replace(g, "[-319.2, 138.0, 86.2, -2.65]", "[-319.2, 138.0, 86.2]"), "key 'p_b_MPa'", "got 3 entries"},
      {replace(g, "138.0, 86.2", "abc, 86.2"), "key 'p_b_MPa[1]'", "'abc' is not a number"},
      {replace(g, "138.0, 86.2", ".nan, 86.2"), "key 'p_b_MPa[1]'", "not a finite number"},
      {replace(g, "0.0070", ".inf"), "key 'e_b[1]'", "not a finite number"},
      {replace(g, "[20, 100]", "[100, 20]"), "temperature_range_C", "the first smaller"},
      {replace(g, "temperature_range_C: [20, 100]", "temperature_range_C: 20"), "temperature_range_C", "[min, max]"},
      // p2 < 0: p_ms below p_af.
      {replace(g, "138.0, 86.2", "-5.0, 86.2"), "p_ms", "rule p_ms > p_af"},
      // p3 < 0 everywhere: the AM side runs backwards (p_mf below p_ms), checked first.
      {replace(g, "86.2, -2.65]", "-86.2, -2.65]"), "at 20 C p_mf", "rule p_mf > p_ms"},
      // p3 < 0 but p3 + p4 > 0: only the MA side runs backwards (p_as below p_af).
      {replace(g, "86.2, -2.65]", "-6.2, 86.65]"), "p_as", "rule p_as > p_af"},
      // e2 < 0: e_ms below e_af.
      {replace(g, "0.0070", "-0.0070"), "e_ms", "rule e_ms > e_af"},
      // A steep AM side that crosses the martensite line at the top of the range.
      {replace(g, "[9.53, 0, -0.2, 0]", "[9.53, 0, -3.0, 0]"), "rule p_mf > p_ms", "at 100 C"},
      {g + "extra_key: 1\n", "unknown key 'extra_key'", "expected one of"},
      {g + "transformation: {}\n", "not both", ""},
      {"format: [", "not valid YAML", "bad.yaml:"},
      {"- 1\n- 2\n", "expected a YAML mapping", ""},
  };
  for (const auto& c : cases) {
    const std::string msg = error_of(c.text);
    ASSERT_FALSE(msg.empty()) << "accepted:\n" << c.text;
    SCOPED_TRACE(msg);
    EXPECT_NE(msg.find("bad.yaml"), std::string::npos) << msg;
    EXPECT_NE(msg.find(c.must_contain1), std::string::npos) << msg;
    EXPECT_NE(msg.find(c.must_contain2), std::string::npos) << msg;
  }
  // Line and column of a bad value.
  const std::string msg = error_of(replace(g, "138.0, 86.2", "abc, 86.2"));
  EXPECT_NE(msg.find("bad.yaml:7:"), std::string::npos) << msg;
}

TEST(MaterialFile, RejectsANonConvexLoop) {
  // A material whose AM side is steeper than the austenite line at ms: transformation slope not
  // below the elastic slope there.
  VertexLines v;
  v.af = {0, 0.0, 0, 0e6};
  v.ms = {0, 0.004, 0, 100e6};   // austenite slope 25 GPa
  v.mf = {0, 0.006, 0, 200e6};   // AM side slope 50 GPa: steeper than austenite
  v.as = {0, 0.005, 0, 50e6};
  Material m;
  m.coeffs = coefficients_from_vertices(v);
  try {
    validate(m, "nonconvex");
    FAIL() << "accepted a non-convex loop";
  } catch (const MaterialError& e) {
    EXPECT_NE(std::string(e.what()).find("convex"), std::string::npos) << e.what();
  }
}

TEST(TransformationTerms, ConvertToVerticesOnTheClausiusClapeyronLines) {
  const char* text = R"(format: smactl-material/1
name: datasheet
temperature_range_C: [0, 120]
transformation:
  Ms_C: 15
  Mf_C: 5
  As_C: 25
  Af_C: 35
  slope_M_MPa_per_K: 7
  slope_A_MPa_per_K: 7
  E_A_GPa: 40
  E_M_GPa: 20
  transformation_strain: 0.04
)";
  const Material m = parse_material(text, "datasheet.yaml");
  const TransformationTemperatures tt = transformation_temperatures(m);
  EXPECT_NEAR(tt.Ms_C, 15, 1e-9);
  EXPECT_NEAR(tt.Mf_C, 5, 1e-9);
  EXPECT_NEAR(tt.As_C, 25, 1e-9);
  EXPECT_NEAR(tt.Af_C, 35, 1e-9);
  const auto at = coefficients_at(m.coeffs, 60.0);
  EXPECT_NEAR(at.p[1] / at.e[1], 40e9, 1e-3);                          // E_A
  EXPECT_NEAR((at.p[1] + at.p[3]) / (at.e[1] + at.e[3]), 20e9, 1e-3);  // E_M
  const auto v = vertices(at);
  EXPECT_NEAR(v.mf.strain - v.mf.stress_Pa / 20e9, 0.04, 1e-12);       // eps_L
  EXPECT_NEAR(v.ms.stress_Pa, 7e6 * (60 - 15), 1e-3);
  // Missing or non-positive terms are refused with the key.
  std::string bad = text;
  bad.replace(bad.find("E_A_GPa: 40"), 11, "E_A_GPa: -4");
  EXPECT_NE(error_of(bad).find("transformation.E_A_GPa"), std::string::npos) << error_of(bad);
  bad = text;
  bad.replace(bad.find("  Af_C: 35\n"), 11, "");
  EXPECT_NE(error_of(bad).find("missing key 'transformation.Af_C'"), std::string::npos) << error_of(bad);
}

TEST(DefaultMaterial, IsTheShippedFileAndValid) {
  const Material& m = default_material();
  EXPECT_EQ(m.name, "niti-default");
  const Material file = load_material_file(std::string(SMACTL_SOURCE_DIR) + "/examples/materials/niti-default.yaml");
  for (int k = 0; k < 4; ++k) EXPECT_DOUBLE_EQ(file.coeffs.p_Pa[k], m.coeffs.p_Pa[k]);
  EXPECT_EQ(resolve_material("niti-default").name, "niti-default");
}

// The thesis facts the default material is documented to reproduce (docs/results/default-material.md);
// each tolerance is the one in that table. The facts it misses are listed there with numbers.
TEST(DefaultMaterial, ReproducesTheThesisWireFactsItClaims) {
  const Material& m = default_material();
  const auto rows = compare_with_thesis(m);
  const auto row = [&](const std::string& q) {
    for (const auto& r : rows)
      if (r.quantity.find(q) != std::string::npos) return r;
    ADD_FAILURE() << "no row " << q;
    return ThesisComparison{};
  };
  // §3.2: fully martensitic under 1.63 kg at 22 C; 22 C between Ms and As.
  EXPECT_DOUBLE_EQ(row("martensite fraction m").model, 1.0);
  EXPECT_TRUE(row(": xi").holds) << row(": xi").model;
  EXPECT_LT(row("Ms (").model, 22.0);
  EXPECT_GT(row("As (").model, 22.0);
  // The mass hangs within 3 % of the thesis's 4.5 % strain (docs: 4.63 %, the fit's compromise).
  EXPECT_NEAR(row(": strain").model, 4.5, 0.03 * 4.5);
  // Table 3.2 elastic pi_theta, §3.3 spring and rig states.
  EXPECT_TRUE(row("pi_theta elastic").holds) << row("pi_theta elastic").model;
  EXPECT_TRUE(row("stiffness k_s").holds) << row("stiffness k_s").model;
  EXPECT_TRUE(row("pretension").holds) << row("pretension").model;
  EXPECT_TRUE(row("bias spring rig at 22 C").holds) << row("bias spring rig at 22 C").model;
  EXPECT_TRUE(row("heated to 75 C").holds) << row("heated to 75 C").model;
  // The elastic pi_theta never vanishes: the temperature driver is not degenerate anywhere.
  EXPECT_GT(moduli_extremes(m).pi_theta_elastic_min_Pa_per_K, 1e6);
}

TEST(DefaultMaterial, DocsTableIsCurrent) {
  std::ifstream in(std::string(SMACTL_SOURCE_DIR) + "/docs/results/default-material.md");
  ASSERT_TRUE(in) << "docs/results/default-material.md missing";
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string doc = ss.str();
  const std::string table = thesis_table_markdown(default_material());
  EXPECT_NE(doc.find(table), std::string::npos)
      << "docs/results/default-material.md is stale: run scripts/make-default-material-docs.sh\n" << table;
}

}  // namespace
}  // namespace smactl::models
