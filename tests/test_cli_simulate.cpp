// End-to-end tests of `smactl simulate --rig R --input currents.csv -o log.csv [--json]`
// (bin/cmd_simulate.cpp): runs the built binary (SMACTL_BIN) on the built-in rigs and on rig
// files, and checks the run log, the DA and sensor models seen through it, reproducibility and
// the error messages. Simulated times are kept to a few seconds (the suite also runs under
// sanitizers).
#include "cli_helpers.hpp"

#include <smactl/trajectories/csv.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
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

/// `text` with the single occurrence of `from` replaced by `to`.
std::string with(const std::string& text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << "'" << from << "' not in the text";
  if (at == std::string::npos) return text;
  EXPECT_EQ(text.find(from, at + 1), std::string::npos) << "'" << from << "' is not unique";
  return text.substr(0, at) + to + text.substr(at + from.size());
}

std::string example_rig_text(const std::string& name) {
  return read_text(fs::path(SMACTL_SOURCE_DIR) / "examples" / "rigs" / (name + ".yaml"));
}

/// A fresh directory per test (cli_helpers.hpp), and `smactl simulate`.
class CliSimulate : public CliTest {
 protected:
  /// Writes `input_csv` to in.csv and runs `smactl simulate --rig <rig> --input in.csv -o <log>`.
  Result simulate(const std::string& rig, const std::string& input_csv,
                  const std::string& log = "log.csv", const std::string& extra = "") {
    write_text(path("in.csv"), input_csv);
    return smactl("simulate --rig " + quote(rig) + " --input " + qpath("in.csv") + " -o " +
                  qpath(log) + (extra.empty() ? "" : " " + extra));
  }

  tr::CsvTable log(const std::string& name = "log.csv") const {
    return tr::read_csv_file(path(name).string());
  }
};

std::vector<double> column(const tr::CsvTable& t, const std::string& name) {
  const auto c = t.find(name);
  EXPECT_TRUE(c.has_value()) << "no column " << name;
  std::vector<double> v;
  if (!c) return v;
  for (const auto& r : t.rows) v.push_back(r[*c]);
  return v;
}

/// |v / step - round(v / step)| * step: how far v is from the grid of `step`.
double off_grid(double v, double step) {
  return std::abs(v - step * std::round(v / step));
}

constexpr double kSamplePeriod = 0.05;  // 20 Hz, every built-in rig

// ---------------------------------------------------------------------------------------------
// The mass rig (thesis §3.2, Table 3.3)

TEST_F(CliSimulate, MassRigHeatingLiftsTheMass) {
  // 1 s at rest, then 0.46 A: the wire heats toward 22 + 250 * 0.46^2 = 75 C (mismatch: 23 C
  // ambient, c * 0.95, tau * 1.1) and transforms to austenite, lifting the mass.
  const Result r = simulate("mass", "time_s,current_A\n0,0\n1,0.46\n9,0.46\n");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_CONTAINS(r.out, "rig 'mass'");
  EXPECT_CONTAINS(r.out, "181 samples");

  const tr::CsvTable t = log();
  EXPECT_EQ(t.columns,
            (std::vector<std::string>{"time_s", "meas_q_mm", "true_q_mm", "current_wire_A",
                                      "temperature_wire_C", "m_wire", "stress_wire_MPa"}));
  EXPECT_EQ(t.metadata.at("rig"), "mass");
  EXPECT_EQ(t.metadata.at("rig_type"), "mass");
  EXPECT_EQ(t.metadata.at("material"), "niti-default");
  EXPECT_EQ(t.metadata.at("sample_rate_Hz"), "20");
  EXPECT_CONTAINS(t.metadata.at("mismatch"), "seed 1");

  // rows at 20 Hz spanning the input, 0 .. 9 s
  const std::vector<double> time = column(t, "time_s");
  ASSERT_EQ(time.size(), 181u);
  for (std::size_t k = 0; k < time.size(); ++k) {
    EXPECT_NEAR(time[k], k * kSamplePeriod, 1e-9) << "row " << k;
  }
  EXPECT_NEAR(time.back(), 9.0, 1e-9);

  const std::vector<double> q = column(t, "true_q_mm"), meas = column(t, "meas_q_mm");
  const std::vector<double> m = column(t, "m_wire"), temp = column(t, "temperature_wire_C");
  const std::vector<double> current = column(t, "current_wire_A");
  // At rest the 1.63 kg mass hangs on a fully martensitic wire: the thesis (§3.2) reports about
  // 4.5 % strain, 7.9 mm; the default material and the truth plant's mismatch (+5 MPa
  // transformation stresses, 23 C) give 8.07 mm. 0.2 mm: that difference plus margin.
  EXPECT_NEAR(q.front(), 8.1, 0.2);
  EXPECT_EQ(m.front(), 1.0);
  EXPECT_NEAR(temp.front(), 23.0, 1e-9);  // ambient 22 C + mismatch 1 K
  EXPECT_EQ(current.front(), 0.0);
  EXPECT_NEAR(current.back(), 0.46, 1e-12);
  // at rest for the first second: the mass does not move (1 um: the settled equilibrium)
  for (std::size_t k = 0; k <= 20; ++k) EXPECT_NEAR(q[k], q.front(), 1e-3) << "row " << k;
  // heating lifts it by more than 5 mm and ends in austenite
  EXPECT_LT(q.back(), q.front() - 5.0);
  EXPECT_EQ(m.back(), 0.0);
  EXPECT_GT(temp.back(), 55.0);
  EXPECT_LT(temp.back(), 75.0);  // below the steady 22 + 250 * 0.46^2 C
  // the LVDT quantises to 6 um = 0.006 mm; noise sigma 2 um keeps it close to the truth
  for (std::size_t k = 0; k < meas.size(); ++k) {
    EXPECT_LT(off_grid(meas[k], 0.006), 1e-9) << "row " << k << ": " << meas[k];
    EXPECT_NEAR(meas[k], q[k], 0.003 + 5 * 0.002) << "row " << k;
  }
}

TEST_F(CliSimulate, CurrentColumnIsTheDaOutput) {
  // 0.12345 A is written in 0.5 mA steps; 1.7 A is clamped to I_max = 1 A.
  const Result r = simulate("mass", "time_s,current_wire_A\n0,0.12345\n1,1.7\n2,1.7\n");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const tr::CsvTable t = log();
  const std::vector<double> time = column(t, "time_s"), current = column(t, "current_wire_A");
  ASSERT_EQ(time.size(), 41u);
  for (std::size_t k = 0; k < time.size(); ++k) {
    EXPECT_LT(off_grid(current[k], 0.0005), 1e-12) << "row " << k << ": " << current[k];
    if (time[k] < 1.0 - 1e-9) {
      EXPECT_NEAR(current[k], 0.1235, 1e-12) << "row " << k;  // round(0.12345 / 0.0005) = 247
    } else {
      EXPECT_EQ(current[k], 1.0) << "row " << k;
    }
  }
  EXPECT_CONTAINS(r.out, "warning: the DA clamped");
  EXPECT_CONTAINS(r.out, "max_current_A 1 A");
}

TEST_F(CliSimulate, NoClampingWarningWithinLimits) {
  const Result r = simulate("mass", "time_s,current_A\n0,0.3\n1,0.3\n");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out.find("clamped"), std::string::npos) << r.out;
}

TEST_F(CliSimulate, RunsAreReproducibleAndTheSeedMatters) {
  const std::string input = "time_s,current_A\n0,0.2\n2,0.2\n";
  ASSERT_EQ(simulate("mass", input, "a.csv").exit_code, 0);
  ASSERT_EQ(simulate("mass", input, "b.csv").exit_code, 0);
  const std::string a = read_text(path("a.csv"));
  EXPECT_FALSE(a.empty());
  EXPECT_EQ(a, read_text(path("b.csv"))) << "the sensor noise is seeded: same input, same log";

  // the same rig from a file with another mismatch.seed: other noise
  write_text(path("mass-seed7.yaml"), with(example_rig_text("mass"), "seed: 1", "seed: 7"));
  const Result r = simulate(path("mass-seed7.yaml").string(), input, "c.csv");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const tr::CsvTable ta = log("a.csv"), tc = log("c.csv");
  EXPECT_EQ(tc.metadata.at("rig"), "mass");
  EXPECT_CONTAINS(tc.metadata.at("mismatch"), "seed 7");
  const std::vector<double> ma = column(ta, "meas_q_mm"), mc = column(tc, "meas_q_mm");
  ASSERT_EQ(ma.size(), mc.size());
  int differing = 0;
  for (std::size_t k = 0; k < ma.size(); ++k) differing += ma[k] != mc[k];
  // 41 samples of noise with sigma 1/3 of the quantum: many must differ (a few may coincide)
  EXPECT_GE(differing, 5);
  EXPECT_EQ(column(ta, "time_s"), column(tc, "time_s"));
}

TEST_F(CliSimulate, JsonSummary) {
  const Result r = simulate("mass", "time_s,current_A\n0,0\n1,0.46\n3,0.46\n", "log.csv", "--json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_FALSE(r.out.empty());
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;  // one object, one line
  nlohmann::json j;
  ASSERT_NO_THROW(j = nlohmann::json::parse(r.out)) << r.out;
  ASSERT_TRUE(j.is_object());
  EXPECT_EQ(j.at("rig").get<std::string>(), "mass");
  EXPECT_EQ(j.at("samples").get<int>(), 61);
  EXPECT_EQ(j.at("saturated_samples").get<int>(), 0);
  const auto& q = j.at("outputs").at("q_mm");
  EXPECT_NEAR(q.at("start").get<double>(), 8.1, 0.2);
  EXPECT_LE(q.at("min").get<double>(), q.at("end").get<double>());
  EXPECT_GE(q.at("max").get<double>(), q.at("start").get<double>());
  const auto& w = j.at("wires").at("wire");
  EXPECT_EQ(w.at("m_start").get<double>(), 1.0);
  EXPECT_GT(w.at("max_temperature_C").get<double>(), 23.0);
  EXPECT_TRUE(fs::exists(path("log.csv")));
  // the summary agrees with the log
  const std::vector<double> tq = column(log(), "true_q_mm");
  ASSERT_EQ(tq.size(), 61u);
  EXPECT_NEAR(q.at("start").get<double>(), tq.front(), 1e-12);
  EXPECT_NEAR(q.at("end").get<double>(), tq.back(), 1e-12);
}

// ---------------------------------------------------------------------------------------------
// Errors: exit 1 with file:line and the problem; missing flags exit 2

TEST_F(CliSimulate, NegativeCurrentOnSingleWireRig) {
  const Result r = simulate("mass", "time_s,current_A\n0,0\n0.5,-0.25\n1,0\n");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_CONTAINS(r.err, "in.csv:3:");
  EXPECT_CONTAINS(r.err, "current_A");
  EXPECT_CONTAINS(r.err, "-0.25");
  EXPECT_CONTAINS(r.err, "negative");
  EXPECT_EQ(r.err.find("Usage:"), std::string::npos) << "a user error, not a usage error";
  EXPECT_FALSE(fs::exists(path("log.csv")));
}

TEST_F(CliSimulate, NonIncreasingTime) {
  const Result r = simulate("mass", "time_s,current_A\n0,0\n0.5,0.1\n0.5,0.2\n1,0\n");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_CONTAINS(r.err, "in.csv:4:");
  EXPECT_CONTAINS(r.err, "time_s 0.5");
  EXPECT_CONTAINS(r.err, "times must increase");
}

TEST_F(CliSimulate, FingerNeedsBothJointColumns) {
  const Result r = simulate("finger", "time_s,current_joint1_A\n0,0\n1,0.2\n");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_CONTAINS(r.err, "in.csv:1:");
  EXPECT_CONTAINS(r.err, "'finger'");
  EXPECT_CONTAINS(r.err, "current_joint1_A, current_joint2_A");
  EXPECT_CONTAINS(r.err, "the file has time_s, current_joint1_A");
}

TEST_F(CliSimulate, FingerDoesNotTakeCurrentA) {
  // current_A is only an alias on one-channel rigs
  const Result r = simulate("finger", "time_s,current_A\n0,0\n1,0.2\n");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_CONTAINS(r.err, "current_joint2_A");
}

TEST_F(CliSimulate, FrameNeedsFourBeamColumns) {
  const Result r = simulate(
      "frame", "time_s,current_beam1_A,current_beam2_A,current_beam3_A\n0,0,0,0\n1,0,0,0\n");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_CONTAINS(r.err, "in.csv:1:");
  EXPECT_CONTAINS(r.err, "current_beam4_A");
}

TEST_F(CliSimulate, MissingTimeColumn) {
  const Result r = simulate("mass", "t,current_A\n0,0\n1,0\n");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_CONTAINS(r.err, "in.csv");
  EXPECT_CONTAINS(r.err, "time_s");
}

TEST_F(CliSimulate, UnknownBuiltinRigListsTheBuiltins) {
  const Result r = simulate("massive", "time_s,current_A\n0,0\n1,0\n");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_CONTAINS(r.err, "massive");
  for (const char* n : {"mass", "bias-spring", "differential", "finger", "beam", "frame"}) {
    EXPECT_CONTAINS(r.err, n);
  }
  EXPECT_FALSE(fs::exists(path("log.csv")));
}

TEST_F(CliSimulate, BrokenRigFileNamesFileLineAndKey) {
  // tau_s on line 15 of examples/rigs/mass.yaml, value at column 10
  const std::string text = with(example_rig_text("mass"), "tau_s: 4.0 ", "tau_s: -4.0");
  write_text(path("broken.yaml"), text);
  const std::size_t at = text.find("tau_s: -4.0");
  const int line = 1 + static_cast<int>(std::count(text.begin(), text.begin() + at, '\n'));
  const Result r = simulate(path("broken.yaml").string(), "time_s,current_A\n0,0\n1,0\n");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_CONTAINS(r.err, path("broken.yaml").string() + ":" + std::to_string(line) + ":10");
  EXPECT_CONTAINS(r.err, "'wire.tau_s'");
  EXPECT_CONTAINS(r.err, "-4");
  EXPECT_CONTAINS(r.err, "must be > 0");
}

TEST_F(CliSimulate, MissingFlagsAreUsageErrors) {
  write_text(path("in.csv"), "time_s,current_A\n0,0\n1,0\n");
  Result r = smactl("simulate --rig mass -o " + qpath("log.csv"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_CONTAINS(r.err, "--input");
  EXPECT_CONTAINS(r.err, "Usage:");
  r = smactl("simulate --rig mass --input " + qpath("in.csv"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_CONTAINS(r.err, "--output");
  EXPECT_FALSE(fs::exists(path("log.csv")));
  r = smactl("simulate --rig mass --input " + qpath("no-such.csv") + " -o " + qpath("log.csv"));
  EXPECT_EQ(r.exit_code, 2) << r.err;  // CLI11 checks the input exists
  EXPECT_CONTAINS(r.err, "no-such.csv");
}

// ---------------------------------------------------------------------------------------------
// The channels of the other rigs

TEST_F(CliSimulate, DifferentialTakesSignedPairCurrent) {
  // positive heats wire 1 (above the block), negative wire 2 (eq. 3.15)
  const Result r = simulate("differential", "time_s,current_pair_A\n0,0.5\n1,-0.5\n2,-0.5\n");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const tr::CsvTable t = log();
  EXPECT_EQ(t.columns,
            (std::vector<std::string>{"time_s", "meas_q_mm", "true_q_mm", "current_pair_A",
                                      "temperature_wire1_C", "m_wire1", "stress_wire1_MPa",
                                      "temperature_wire2_C", "m_wire2", "stress_wire2_MPa"}));
  const std::vector<double> time = column(t, "time_s"), current = column(t, "current_pair_A");
  const std::vector<double> t1 = column(t, "temperature_wire1_C"),
                            t2 = column(t, "temperature_wire2_C");
  ASSERT_EQ(time.size(), 41u);
  EXPECT_NEAR(current.front(), 0.5, 1e-12);
  EXPECT_NEAR(current.back(), -0.5, 1e-12);
  // after the positive second wire 1 is the hot one, at the end wire 2 has been heated
  EXPECT_GT(t1[20], t2[20] + 5.0);
  EXPECT_GT(t2.back(), t2[20] + 5.0);
}

TEST_F(CliSimulate, DifferentialTakesCurrentA) {
  const Result r = simulate("differential", "time_s,current_A\n0,-0.3\n1,-0.3\n");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::vector<double> current = column(log(), "current_pair_A");
  ASSERT_EQ(current.size(), 21u);
  for (double c : current) EXPECT_NEAR(c, -0.3, 1e-12);
}

struct RigRun {
  const char* rig;
  const char* header;      // the input's columns
  const char* row;         // currents held for the whole run
  const char* log_column;  // one column the log must have
};

TEST_F(CliSimulate, ShortRunOfEveryBuiltinRig) {
  const RigRun runs[] = {
      {"mass", "current_A", "0.3", "true_q_mm"},
      {"bias-spring", "current_wire_A", "0.3", "true_q_mm"},
      {"differential", "current_pair_A", "-0.3", "true_q_mm"},
      {"finger", "current_joint1_A,current_joint2_A", "0.3,-0.3", "true_phi2_rad"},
      {"beam", "current_beam_A", "0.3", "true_curvature_per_m"},
      {"frame", "current_beam1_A,current_beam2_A,current_beam3_A,current_beam4_A", "0.3,-0.3,0.2,0",
       "true_curvature4_per_m"},
  };
  for (const RigRun& run : runs) {
    SCOPED_TRACE(run.rig);
    const std::string input =
        std::string("time_s,") + run.header + "\n0," + run.row + "\n1.5," + run.row + "\n";
    const std::string log_name = std::string(run.rig) + ".csv";
    const Result r = simulate(run.rig, input, log_name, "--json");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    nlohmann::json j;
    ASSERT_NO_THROW(j = nlohmann::json::parse(r.out)) << r.out;
    EXPECT_EQ(j.at("rig").get<std::string>(), run.rig);
    EXPECT_EQ(j.at("samples").get<int>(), 31);
    const tr::CsvTable t = log(log_name);
    EXPECT_EQ(t.metadata.at("rig"), run.rig);
    EXPECT_EQ(t.rows.size(), 31u);
    const std::vector<double> v = column(t, run.log_column);
    ASSERT_EQ(v.size(), 31u);
    for (double x : v) EXPECT_TRUE(std::isfinite(x));
    // every wire is still within the material's range after 1.5 s at <= 0.3 A
    for (const std::string& c : t.columns) {
      if (c.rfind("temperature_", 0) != 0) continue;
      for (double temp : column(t, c)) {
        EXPECT_GE(temp, 20.0) << c;
        EXPECT_LE(temp, 100.0) << c;
      }
    }
  }
}

}  // namespace
