// End-to-end tests of the `smactl` command line (docs/formats.md): runs
// the built binary (SMACTL_BIN) with std::system, stdout and stderr redirected to files, and
// checks exit codes (0 ok, 1 user error, 2 usage error), messages and output files.
#include "cli_helpers.hpp"

#include <smactl/trajectories/csv.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#ifndef SMACTL_SOURCE_DIR
#error "SMACTL_SOURCE_DIR (the repository root) must be defined by the build"
#endif

namespace {

using smactl::cli_test::CliTest;
using smactl::cli_test::quote;
using smactl::cli_test::read_text;
using smactl::cli_test::Result;
using smactl::cli_test::write_text;
namespace fs = std::filesystem;
namespace tr = smactl::trajectories;

/// A fresh directory per test (cli_helpers.hpp), and `smactl model eval`.
class Cli : public CliTest {
 protected:
  /// `smactl model eval --input <in> -o <out> [extra]`.
  Result eval(const std::string& in, const std::string& out, const std::string& extra = "") {
    return smactl("model eval --input " + qpath(in) + " -o " + qpath(out) +
                  (extra.empty() ? "" : " " + extra));
  }
};

// The pseudoelastic cycle at 75 C: strain 0 -> 0.06 -> 0 in 61 rows (loading through the AM
// side past mf, unloading through the MA side past af for the default material).
constexpr int kRows = 61;
constexpr double kPeakStrain = 0.06;

std::vector<double> cycle_strains() {
  std::vector<double> e;
  const int half = (kRows - 1) / 2;
  for (int i = 0; i < kRows; ++i) {
    const int k = i <= half ? i : kRows - 1 - i;
    e.push_back(kPeakStrain * k / half);
  }
  return e;
}

std::string cycle_csv() {
  std::string s = "# what: loading-unloading cycle at 75 C\nstrain,temperature_C\n";
  for (double e : cycle_strains()) s += tr::format_number(e) + ",75\n";
  return s;
}

/// The eval output has text cells (branch, status); read those columns separately.
struct EvalOutput {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> cells;
  std::map<std::string, std::string> metadata;

  std::size_t index(const std::string& name) const {
    const auto it = std::find(header.begin(), header.end(), name);
    EXPECT_NE(it, header.end()) << "no column " << name;
    return static_cast<std::size_t>(it - header.begin());
  }
  std::vector<double> numbers(const std::string& name) const {
    const std::size_t j = index(name);
    std::vector<double> v;
    for (const auto& r : cells) v.push_back(j < r.size() ? std::stod(r[j]) : std::nan(""));
    return v;
  }
  std::vector<std::string> texts(const std::string& name) const {
    const std::size_t j = index(name);
    std::vector<std::string> v;
    for (const auto& r : cells) v.push_back(j < r.size() ? r[j] : "");
    return v;
  }
};

EvalOutput read_eval_output(const fs::path& p) {
  EvalOutput o;
  std::istringstream in(read_text(p));
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    if (line[0] == '#') {
      const auto colon = line.find(':');
      if (colon != std::string::npos && colon > 2)
        o.metadata[line.substr(2, colon - 2)] = line.substr(std::min(line.size(), colon + 2));
      continue;
    }
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) cells.push_back(c);
    if (o.header.empty()) {
      o.header = cells;
    } else {
      o.cells.push_back(cells);
    }
  }
  return o;
}

/// Writes a two-column CSV from an eval output's columns a and b.
std::string two_columns(const EvalOutput& o, const std::string& a, const std::string& b) {
  const std::size_t ja = o.index(a), jb = o.index(b);
  std::string s = a + "," + b + "\n";
  for (const auto& r : o.cells) s += r.at(ja) + "," + r.at(jb) + "\n";
  return s;
}

// ---------------------------------------------------------------------------------------------
// Usage errors: exit 2 and the usage text on stderr

TEST_F(Cli, NoArgumentsIsUsageError) {
  const Result r = smactl("");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_CONTAINS(r.err, "Usage:");
  EXPECT_CONTAINS(r.err, "model");
  EXPECT_CONTAINS(r.err, "material");
}

TEST_F(Cli, UnknownVerbIsUsageErrorNamingIt) {
  const Result r = smactl("bogus-verb");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_CONTAINS(r.err, "unknown command 'bogus-verb'");
  EXPECT_CONTAINS(r.err, "Usage:");
  EXPECT_TRUE(r.out.empty()) << r.out;
}

TEST_F(Cli, UnknownFlagIsUsageError) {
  const Result bare = smactl("model eval --no-such-flag");
  EXPECT_EQ(bare.exit_code, 2) << bare.err;
  EXPECT_CONTAINS(bare.err, "Usage:");
  EXPECT_CONTAINS(bare.err, "--input");  // the usage of `model eval`, not only the verbs

  write_text(path("H.csv"), cycle_csv());
  const Result r = eval("H.csv", "OUT.csv", "--no-such-flag");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_CONTAINS(r.err, "--no-such-flag");
  EXPECT_CONTAINS(r.err, "Usage:");
  EXPECT_FALSE(fs::exists(path("OUT.csv")));
}

TEST_F(Cli, HelpAndVersionExitZero) {
  Result r = smactl("--help");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_CONTAINS(r.out, "model");
  r = smactl("--version");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_CONTAINS(r.out, "smactl");
}

// ---------------------------------------------------------------------------------------------
// model eval

TEST_F(Cli, ModelEvalPseudoelasticCycle) {
  write_text(path("H.csv"), cycle_csv());
  const Result r = eval("H.csv", "OUT.csv");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;

  const EvalOutput o = read_eval_output(path("OUT.csv"));
  EXPECT_EQ(o.header, (std::vector<std::string>{"strain", "temperature_C", "stress_MPa", "m", "xi",
                                                "branch", "status"}));
  ASSERT_EQ(o.cells.size(), static_cast<std::size_t>(kRows));
  for (const auto& row : o.cells) EXPECT_EQ(row.size(), o.header.size());
  EXPECT_EQ(o.metadata.count("material"), 1u);

  const std::vector<double> strain = o.numbers("strain"), m = o.numbers("m");
  const std::vector<double> expected = cycle_strains();
  for (int i = 0; i < kRows; ++i) {
    EXPECT_EQ(strain[i], expected[i]) << "row " << i;  // inputs echoed exactly
    EXPECT_GE(m[i], 0.0) << "row " << i;
    EXPECT_LE(m[i], 1.0) << "row " << i;
  }
  std::map<std::string, int> count;
  for (const auto& b : o.texts("branch")) {
    EXPECT_TRUE(b == "elastic" || b == "AM" || b == "MA") << "branch '" << b << "'";
    ++count[b];
  }
  EXPECT_GE(count["AM"], 1);
  EXPECT_GE(count["MA"], 1);
  EXPECT_GE(count["elastic"], 1);
  for (const auto& s : o.texts("status")) EXPECT_EQ(s, "ok");
  // Loading ends in martensite past mf (m = 1), unloading back in austenite (m = 0).
  EXPECT_EQ(m[(kRows - 1) / 2], 1.0);
  EXPECT_EQ(m.back(), 0.0);
}

TEST_F(Cli, ModelEvalRoundTripsThroughTheOtherDrivers) {
  write_text(path("H.csv"), cycle_csv());
  ASSERT_EQ(eval("H.csv", "OUT.csv").exit_code, 0);
  const EvalOutput fwd = read_eval_output(path("OUT.csv"));
  ASSERT_EQ(fwd.cells.size(), static_cast<std::size_t>(kRows));
  const std::vector<double> strain = fwd.numbers("strain"), m = fwd.numbers("m");

  // stress_MPa, temperature_C -> strain: the original strain (1e-9: rounding of the return
  // mapping in the other direction, well below the 1e-6 a strain gauge resolves).
  write_text(path("P.csv"), two_columns(fwd, "stress_MPa", "temperature_C"));
  Result r = eval("P.csv", "OUT_P.csv");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const EvalOutput p = read_eval_output(path("OUT_P.csv"));
  EXPECT_EQ(p.header, (std::vector<std::string>{"stress_MPa", "temperature_C", "strain", "m", "xi",
                                                "branch", "status"}));
  ASSERT_EQ(p.cells.size(), static_cast<std::size_t>(kRows));
  const std::vector<double> strain_back = p.numbers("strain"), m_p = p.numbers("m");
  for (int i = 0; i < kRows; ++i) {
    EXPECT_NEAR(strain_back[i], strain[i], 1e-9) << "row " << i;
    EXPECT_NEAR(m_p[i], m[i], 1e-9) << "row " << i;
  }

  // strain, stress_MPa -> temperature_C: the 75 C the history was made at (1e-9 likewise).
  write_text(path("T.csv"), two_columns(fwd, "strain", "stress_MPa"));
  r = eval("T.csv", "OUT_T.csv");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const EvalOutput t = read_eval_output(path("OUT_T.csv"));
  EXPECT_EQ(t.header, (std::vector<std::string>{"strain", "stress_MPa", "temperature_C", "m", "xi",
                                                "branch", "status"}));
  ASSERT_EQ(t.cells.size(), static_cast<std::size_t>(kRows));
  const std::vector<double> theta = t.numbers("temperature_C"), m_t = t.numbers("m");
  const std::vector<std::string> status = t.texts("status");
  for (int i = 0; i < kRows; ++i) {
    EXPECT_NEAR(theta[i], 75.0, 1e-9) << "row " << i;
    EXPECT_NEAR(m_t[i], m[i], 1e-9) << "row " << i;
    EXPECT_EQ(status[i], "ok") << "row " << i;
  }
}

TEST_F(Cli, ModelEvalJsonSummary) {
  write_text(path("H.csv"), cycle_csv());
  const Result r = eval("H.csv", "OUT.csv", "--json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // Exactly one JSON object, on one line.
  ASSERT_FALSE(r.out.empty());
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
  nlohmann::json j;
  ASSERT_NO_THROW(j = nlohmann::json::parse(r.out)) << r.out;
  ASSERT_TRUE(j.is_object());
  EXPECT_EQ(j.at("rows").get<int>(), kRows);
  EXPECT_EQ(j.at("computed").get<std::string>(), "stress_MPa");
  EXPECT_GE(j.at("branches").at("AM").get<int>(), 1);
  EXPECT_GE(j.at("branches").at("MA").get<int>(), 1);
  EXPECT_TRUE(fs::exists(path("OUT.csv")));
}

TEST_F(Cli, ModelEvalBadCellNamesFileLineAndColumn) {
  write_text(path("H.csv"), "strain,temperature_C\n0,75\n0.001,75\n0.002,warm\n0.003,75\n");
  const Result r = eval("H.csv", "OUT.csv");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_CONTAINS(r.err, "H.csv:4:");
  EXPECT_CONTAINS(r.err, "temperature_C");
  EXPECT_CONTAINS(r.err, "'warm'");
  EXPECT_EQ(r.err.find("Usage:"), std::string::npos) << "a user error, not a usage error";
}

TEST_F(Cli, ModelEvalMissingColumnsNamed) {
  write_text(path("H.csv"), "time_s,force_N\n0,1\n0.1,2\n");
  const Result r = eval("H.csv", "OUT.csv");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_CONTAINS(r.err, "H.csv:1");
  for (const char* name : {"strain", "stress_MPa", "temperature_C"}) EXPECT_CONTAINS(r.err, name);
  // ...and what the file has instead.
  EXPECT_CONTAINS(r.err, "time_s");
  EXPECT_CONTAINS(r.err, "force_N");
}

// ---------------------------------------------------------------------------------------------
// material check

TEST_F(Cli, MaterialCheckShippedDefault) {
  const std::string file = std::string(SMACTL_SOURCE_DIR) + "/examples/materials/niti-default.yaml";
  const Result r = smactl("material check " + quote(file));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_CONTAINS(r.out, "valid");
}

TEST_F(Cli, MaterialCheckNanNamesKey) {
  const std::string shipped =
      read_text(std::string(SMACTL_SOURCE_DIR) + "/examples/materials/niti-default.yaml");
  std::istringstream in(shipped);
  std::string line, broken;
  bool replaced = false;
  while (std::getline(in, line)) {
    if (line.rfind("p_b_MPa:", 0) == 0) {
      // p_b_MPa: [a, b, c, d] -> p_b_MPa: [a, nan, c, d]
      const auto c1 = line.find(','), c2 = line.find(',', c1 + 1);
      ASSERT_NE(c2, std::string::npos) << line;
      line = line.substr(0, c1 + 1) + " nan" + line.substr(c2);
      replaced = true;
    }
    broken += line + "\n";
  }
  ASSERT_TRUE(replaced) << "no p_b_MPa line in the shipped material";
  write_text(path("broken.yaml"), broken);
  const Result r = smactl("material check " + quote(path("broken.yaml").string()));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_CONTAINS(r.err, "broken.yaml");
  EXPECT_CONTAINS(r.err, "p_b_MPa[1]");
  EXPECT_CONTAINS(r.err, "nan");
}

}  // namespace
