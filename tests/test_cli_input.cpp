// Hostile values on the command line of `smactl run` and `smactl rig-sim`: NaN and trailing text
// in number options, --fault specs that overflow or stall for ever, a run log that would
// overwrite its own schedule, devices and FIFOs as input files, a non-loopback --bind. Each is
// refused before anything touches a DAQ.
#include "cli_helpers.hpp"

#include <sys/stat.h>

namespace {

using smactl::cli_test::CliTest;
using smactl::cli_test::read_text;
using smactl::cli_test::write_text;
namespace fs = std::filesystem;

const char* kSchedule =
    "# format: smactl-schedule/1\n# rig: mass\n# sample_rate_Hz: "
    "20\ntime_s,ref_q_mm,current_wire_A\n"
    "0,8.09,0\n0.05,8.09,0.1\n0.1,8.09,0.1\n";

class CliInput : public CliTest {};

TEST_F(CliInput, NumberOptionsRefuseNanAndTrailingText) {
  write_text(path("s.csv"), kSchedule);
  for (const char* v : {"nan", "inf", "0.2abc", "-1", "1e-400"}) {
    const auto r = smactl("run --rig mass --schedule " + qpath("s.csv") +
                          " --daq sim-remote:1 --timeout-s " + v + " -o " + qpath("run.csv"));
    EXPECT_EQ(r.exit_code, 2) << v << ": " << r.err;
    EXPECT_CONTAINS(r.err, "--timeout-s");
    EXPECT_FALSE(fs::exists(path("run.csv"))) << v;
  }
  const auto w = smactl("rig-sim --rig mass --port 0 --watchdog-s nan");
  EXPECT_EQ(w.exit_code, 2) << w.err;
}

TEST_F(CliInput, FaultSpecsThatOverflowOrNeverEndAreRefused) {
  write_text(path("s.csv"), kSchedule);
  for (const char* f : {"read-error@99999999999999999999", "read-error@1x9223372036854775807",
                        "stall@1:nan", "stall@1:-1", "stall@1:1e300"}) {
    const auto r = smactl("run --rig mass --schedule " + qpath("s.csv") + " --fault " + f + " -o " +
                          qpath("run.csv"));
    EXPECT_EQ(r.exit_code, 1) << f << ": " << r.err;
    EXPECT_CONTAINS(r.err, "--fault");
    EXPECT_FALSE(fs::exists(path("run.csv"))) << f;
  }
}

TEST_F(CliInput, RunLogEqualToTheScheduleIsRefused) {
  write_text(path("s.csv"), kSchedule);
  const auto r = smactl("run --rig mass --schedule " + qpath("s.csv") + " -o " + qpath("s.csv"));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_CONTAINS(r.err, "--schedule");
  EXPECT_EQ(read_text(path("s.csv")), kSchedule);  // untouched
  fs::create_directories(path("d"));
  const auto r2 =
      smactl("run --rig mass --schedule " + qpath("s.csv") + " -o " + qpath("d/../s.csv"));
  EXPECT_EQ(r2.exit_code, 1) << r2.err;
  EXPECT_EQ(read_text(path("s.csv")), kSchedule);
}

TEST_F(CliInput, DevicesAndFifosAreRefusedAsInputFiles) {
  write_text(path("s.csv"), kSchedule);
  ASSERT_EQ(::mkfifo(path("fifo").c_str(), 0600), 0);
  for (const std::string& dev :
       {std::string("/dev/zero"), std::string("/dev/urandom"), path("fifo").string()}) {
    const auto rig =
        smactl("run --rig " + dev + " --schedule " + qpath("s.csv") + " -o " + qpath("run.csv"));
    EXPECT_EQ(rig.exit_code, 1) << dev << ": " << rig.err;
    EXPECT_CONTAINS(rig.err, "not a regular file");
    const auto sch = smactl("run --rig mass --schedule " + dev + " -o " + qpath("run.csv"));
    EXPECT_EQ(sch.exit_code, 1) << dev << ": " << sch.err;
    EXPECT_CONTAINS(sch.err, "not a regular file");
  }
  std::string rig = read_text(fs::path(SMACTL_SOURCE_DIR) / "examples/rigs/mass.yaml");
  rig.replace(rig.find("material: niti-default"), 22, "material: /dev/urandom");
  write_text(path("r.yaml"), rig);
  const auto m = smactl("run --rig " + qpath("r.yaml") + " --schedule " + qpath("s.csv") + " -o " +
                        qpath("run.csv"));
  EXPECT_EQ(m.exit_code, 1) << m.err;
  EXPECT_CONTAINS(m.err, "not a regular file");
  EXPECT_EQ(m.err.find("bad_alloc"), std::string::npos);
}

TEST_F(CliInput, RigSimRefusesANonLoopbackBind) {
  const auto r = smactl("rig-sim --rig mass --port 0 --bind 0.0.0.0 --idle-exit-s 0.1");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_CONTAINS(r.err, "not a loopback address");
}

}  // namespace
