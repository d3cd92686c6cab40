// End-to-end tests of `smactl run`, `smactl rig-sim` and the small `smactl-run` executable
// (bin/cmd_run.cpp, bin/cmd_rig_sim.cpp, runtime/): the identical-log property against
// `smactl simulate`, sim-remote across a real process boundary at 20 Hz and 1 kHz, SIGTERM,
// the comedi error path without a device, schedule refusal, fault injection from the command
// line, and the link of smactl-run (no Ipopt, Ceres or NLopt). Schedules last 2-3 s.
#include "cli_helpers.hpp"

#include <smactl/trajectories/csv.hpp>

#include <nlohmann/json.hpp>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <thread>

#ifndef SMACTL_RUN_BIN
#error "SMACTL_RUN_BIN (path of smactl-run) must be defined by the build"
#endif

namespace {

using smactl::cli_test::CliTest;
using smactl::cli_test::quote;
using smactl::cli_test::read_text;
using smactl::cli_test::write_text;
namespace fs = std::filesystem;
namespace tr = smactl::trajectories;

/// A hand-made schedule for the mass rig: ref at rest (8.09 mm), current 0 then a ramp.
std::string ramp_schedule(double rate_Hz, double duration_s, const std::string& rig = "mass",
                          double peak_A = 0.6) {
  std::string s = "# format: smactl-schedule/1\n# rig: " + rig + "\n# sample_rate_Hz: " + std::to_string(rate_Hz) +
                  "\ntime_s,ref_q_mm,current_wire_A\n";
  const long n = std::lround(duration_s * rate_Hz);
  for (long k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) / rate_Hz;
    const double i = t < 0.5 ? 0.0 : peak_A * (t - 0.5) / (duration_s - 0.5);
    char line[96];
    std::snprintf(line, sizeof line, "%.17g,8.09,%.17g\n", t, i);
    s += line;
  }
  return s;
}

/// Lines of a log without the metadata lines that name the backend and clock.
std::vector<std::string> data_lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("# daq:", 0) == 0 || line.rfind("# clock:", 0) == 0) continue;
    out.push_back(line);
  }
  return out;
}

/// Drops the column `name` of a CSV header + rows (lines without '#').
std::vector<std::string> without_column(const std::vector<std::string>& lines, const std::string& name) {
  std::vector<std::string> out;
  long drop = -1;
  for (const std::string& l : lines) {
    if (l.empty() || l[0] == '#') {
      out.push_back(l);
      continue;
    }
    std::vector<std::string> cells;
    std::stringstream ss(l);
    std::string c;
    while (std::getline(ss, c, ',')) cells.push_back(c);
    if (drop < 0) drop = std::find(cells.begin(), cells.end(), name) - cells.begin();
    std::string joined;
    for (long i = 0; i < static_cast<long>(cells.size()); ++i) {
      if (i != drop) joined += (joined.empty() ? "" : ",") + cells[static_cast<std::size_t>(i)];
    }
    out.push_back(joined);
  }
  return out;
}

std::size_t data_rows(const std::string& text) {
  std::size_t n = 0;
  bool header = false;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (!header) {
      header = true;
      continue;
    }
    ++n;
  }
  return n;
}

class CliRun : public CliTest {
 protected:
  smactl::cli_test::Result run_bin(const std::string& args) const {
    const fs::path out = path("stdout.txt"), err = path("stderr.txt");
    const std::string cmd = quote(SMACTL_RUN_BIN) + " " + args + " > " + quote(out.string()) + " 2> " +
                            quote(err.string()) + " < /dev/null";
    const int status = std::system(cmd.c_str());
    smactl::cli_test::Result r;
    r.exit_code = status != -1 && WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = read_text(out);
    r.err = read_text(err);
    return r;
  }
  /// Starts `smactl-run rig-sim` in the background; returns its pid and the port it bound.
  pid_t start_rig_sim(const std::string& rig, int& port) {
    const std::string port_file = path("port").string();
    const pid_t pid = fork();
    if (pid == 0) {
      const std::string log = path("rig-sim.log").string();
      freopen(log.c_str(), "w", stderr);
      freopen("/dev/null", "w", stdout);
      execl(SMACTL_RUN_BIN, SMACTL_RUN_BIN, "rig-sim", "--rig", rig.c_str(), "--port", "0", "--port-file",
            port_file.c_str(), "--once", "--idle-exit-s", "30", static_cast<char*>(nullptr));
      _exit(127);
    }
    for (int i = 0; i < 200 && !fs::exists(port_file); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(25));
    port = std::atoi(read_text(port_file).c_str());
    return pid;
  }
  /// Starts `smactl-run ARGS...` in the background, its stderr in err.txt, its stdout in out.txt.
  pid_t spawn_run(std::vector<std::string> args) {
    const std::string err = path("err.txt").string(), out = path("out.txt").string();
    args.insert(args.begin(), SMACTL_RUN_BIN);
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    const pid_t pid = fork();
    if (pid == 0) {
      freopen(err.c_str(), "w", stderr);
      freopen(out.c_str(), "w", stdout);
      execv(SMACTL_RUN_BIN, argv.data());
      _exit(127);
    }
    return pid;
  }
  static int wait_exit(pid_t pid) {
    int status = 0;
    waitpid(pid, &status, 0);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  std::string rig_1kHz() {
    std::string text = read_text(fs::path(SMACTL_SOURCE_DIR) / "examples/rigs/mass.yaml");
    const std::string from = "sample_rate_Hz: 20 ";
    text.replace(text.find(from), from.size(), "sample_rate_Hz: 1000 ");
    text.replace(text.find("name: mass"), 10, "name: mass-1kHz");
    // this VM is not real-time: count late ticks, do not stop for them
    text += "safety:\n  overruns: {policy: warn}\n";
    write_text(path("mass-1kHz.yaml"), text);
    return path("mass-1kHz.yaml").string();
  }
};

TEST_F(CliRun, RunOnSimInSimulatedTimeGivesTheSameLogAsSimulate) {
  const auto t = smactl("trajectory --rig mass --shape sinusoid --amplitude 1 --offset 7 --period 4 --duration 4 -o " +
                        qpath("t.csv"));
  ASSERT_EQ(t.exit_code, 0) << t.err;
  const auto s = smactl("schedule --rig mass --trajectory " + qpath("t.csv") + " -o " + qpath("s.csv"));
  ASSERT_EQ(s.exit_code, 0) << s.err;
  // relative schedule path: both commands log it, so both run in the test directory
  const std::string cd = "cd " + quote(dir_.string()) + " && ";
  ASSERT_EQ(std::system((cd + quote(SMACTL_BIN) + " simulate --rig mass --schedule s.csv -o a.csv > /dev/null").c_str()), 0);
  ASSERT_EQ(std::system((cd + quote(SMACTL_BIN) + " run --rig mass --schedule s.csv --daq sim -o b.csv > /dev/null").c_str()), 0);
  ASSERT_EQ(std::system((cd + quote(SMACTL_RUN_BIN) + " run --rig mass --schedule s.csv -o c.csv > /dev/null").c_str()), 0);
  const std::string a = read_text(path("a.csv")), b = read_text(path("b.csv")), c = read_text(path("c.csv"));
  EXPECT_EQ(a, b) << "smactl simulate and smactl run --daq sim differ";
  EXPECT_EQ(a, c) << "smactl simulate and smactl-run run differ";
  const std::string sched = read_text(path("s.csv"));
  EXPECT_EQ(data_rows(a), data_rows(sched) + 1);  // and the zero current after the last row
  EXPECT_GT(data_rows(a), 80u);  // preparation + 4 s at 20 Hz
  EXPECT_CONTAINS(a, "# daq: sim\n# clock: simulated\n");
}

TEST_F(CliRun, RunSimulateAndReportStateOneTrackingErrorOfTheSameLog) {
  // a schedule whose first second is a preparation: the reference there is far from the rig, so
  // leaving it in or out, or comparing with meas_ instead of true_, moves the RMS
  std::string text =
      "# format: smactl-schedule/1\n# rig: mass\n# sample_rate_Hz: 20\n# preparation_s: 1\n"
      "time_s,ref_q_mm,current_wire_A\n";
  for (int k = 0; k < 60; ++k) {
    const double t = k / 20.0;
    char line[96];
    std::snprintf(line, sizeof line, "%.17g,%.17g,%.17g\n", t, t < 1 ? 6.0 : 8.0 - 0.1 * (t - 1),
                  t < 1 ? 0.0 : 0.3);
    text += line;
  }
  write_text(path("s.csv"), text);
  const auto run = smactl("run --rig mass --schedule " + qpath("s.csv") + " --daq sim -o " +
                          qpath("run.csv") + " --json");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const auto sim = smactl("simulate --rig mass --schedule " + qpath("s.csv") + " -o " +
                          qpath("sim.csv") + " --json");
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  const auto rep =
      smactl("report " + qpath("run.csv") + " -o " + qpath("rep") + " --no-plots --json");
  ASSERT_EQ(rep.exit_code, 0) << rep.err;
  EXPECT_CONTAINS(read_text(path("run.csv")), "\n# preparation_s: 1\n");
  EXPECT_CONTAINS(read_text(path("sim.csv")), "\n# preparation_s: 1\n");

  // the definition, computed here from the log: ref - true after the first second
  const tr::CsvTable log = tr::read_csv_file(path("run.csv").string());
  const std::size_t t = log.require("time_s"), r = log.require("ref_q_mm"),
                    y = log.require("true_q_mm"), late = log.require("late_us");
  double sq = 0, mx = 0;
  int n = 0;
  for (const auto& row : log.rows) {
    if (row[t] < 1 - 1e-9) continue;
    if (row[late] < 0) continue;  // the final zero-current row, no tick
    sq += (row[r] - row[y]) * (row[r] - row[y]);
    mx = std::max(mx, std::abs(row[r] - row[y]));
    ++n;
  }
  ASSERT_EQ(n, 40);
  const double rms = std::sqrt(sq / n);
  const auto jr = nlohmann::json::parse(run.out)["tracking"]["q_mm"];
  const auto js = nlohmann::json::parse(sim.out)["tracking"]["q_mm"];
  const auto jp = nlohmann::json::parse(rep.out)["runs"][0]["outputs"]["q_mm"];
  EXPECT_NEAR(jr["rms"].get<double>(), rms, 1e-12 * rms) << run.out;
  EXPECT_NEAR(js["rms"].get<double>(), rms, 1e-12 * rms) << sim.out;
  EXPECT_NEAR(jp["rms"].get<double>(), rms, 1e-12 * rms) << rep.out;
  EXPECT_NEAR(jr["max_abs"].get<double>(), mx, 1e-12);
  EXPECT_NEAR(jp["max_abs"].get<double>(), mx, 1e-12);
  // each output names it
  for (const auto& j : {jr, js, jp}) {
    ASSERT_TRUE(j.contains("error")) << j.dump();
    EXPECT_EQ(j["error"].get<std::string>(),
              "ref_q_mm - true_q_mm after the first 1 s (the preparation)");
  }
  const auto text_run =
      smactl("run --rig mass --schedule " + qpath("s.csv") + " --daq sim -o " + qpath("run2.csv"));
  EXPECT_CONTAINS(text_run.out, "ref_q_mm - true_q_mm after the first 1 s");
}

TEST_F(CliRun, SimRemoteAt20HzCompletesAndMatchesTheInProcessPlant) {
  write_text(path("s.csv"), ramp_schedule(20, 2.0));
  int port = 0;
  const pid_t sim = start_rig_sim("mass", port);
  ASSERT_GT(port, 0) << read_text(path("rig-sim.log"));
  const auto t0 = std::chrono::steady_clock::now();
  const auto r = run_bin("run --rig mass --schedule " + qpath("s.csv") + " --daq sim-remote:127.0.0.1:" +
                         std::to_string(port) + " -o " + qpath("remote.csv") + " --json");
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(wait_exit(sim), 0) << read_text(path("rig-sim.log"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_TRUE(j["completed"].get<bool>());
  EXPECT_EQ(j["ticks"], 40);
  EXPECT_EQ(j["log_rows"], 41);  // 40 ticks and the zero
  EXPECT_GE(j["lateness_us"]["max"].get<double>(), j["lateness_us"]["p99"].get<double>());
  EXPECT_GE(wall_s, 2.0 - 0.05);  // paced by the clock: 40 periods of 50 ms (the last held one)
  std::cout << "sim-remote 20 Hz: lateness p50 " << j["lateness_us"]["p50"] << " us, p99 " << j["lateness_us"]["p99"]
            << " us, max " << j["lateness_us"]["max"] << " us, overruns " << j["overruns"] << "\n";
  // lock-step: the remote plant sees exactly what the in-process one does
  const auto l = run_bin("run --rig mass --schedule " + qpath("s.csv") + " -o " + qpath("local.csv"));
  ASSERT_EQ(l.exit_code, 0) << l.err;
  EXPECT_EQ(without_column(data_lines(read_text(path("remote.csv"))), "late_us"),
            without_column(data_lines(read_text(path("local.csv"))), "late_us"));
}

TEST_F(CliRun, SimRemoteAt1kHzCompletesWithTheSummary) {
  const std::string rig = rig_1kHz();
  write_text(path("s.csv"), ramp_schedule(1000, 2.0, "mass-1kHz"));
  int port = 0;
  const pid_t sim = start_rig_sim(rig, port);
  ASSERT_GT(port, 0) << read_text(path("rig-sim.log"));
  const auto r = run_bin("run --rig " + quote(rig) + " --schedule " + qpath("s.csv") + " --daq sim-remote:" +
                         std::to_string(port) + " --timeout-s 0.5 -o " + qpath("remote.csv") + " --json");
  EXPECT_EQ(wait_exit(sim), 0) << read_text(path("rig-sim.log"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_TRUE(j["completed"].get<bool>()) << r.out;
  EXPECT_EQ(j["ticks"], 2000);
  EXPECT_EQ(j["log_rows"].get<long>() + j["log_rows_lost"].get<long>(), 2001);  // and the zero
  for (const char* k : {"p50", "p99", "max"}) EXPECT_TRUE(j["lateness_us"].contains(k));
  EXPECT_TRUE(j["tracking"].contains("q_mm"));
  std::cout << "sim-remote 1 kHz: lateness p50 " << j["lateness_us"]["p50"] << " us, p99 " << j["lateness_us"]["p99"]
            << " us, max " << j["lateness_us"]["max"] << " us, overruns " << j["overruns"] << " (not a real-time machine)\n";
}

TEST_F(CliRun, SigtermEndsWithZeroCurrentAndAnIntactLog) {
  write_text(path("s.csv"), ramp_schedule(20, 20.0));
  const std::string out = path("run.csv").string();
  const pid_t pid = spawn_run({"run", "--rig", "mass", "--schedule", path("s.csv").string(), "--pace", "realtime", "-o", out});
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  kill(pid, SIGTERM);
  EXPECT_EQ(wait_exit(pid), 1);
  const std::string log = read_text(out);
  EXPECT_CONTAINS(log, "kind=signal signal=15 action=stop");
  const std::size_t rows = data_rows(log);
  EXPECT_GE(rows, 5u);    // about 20 rows in 1 s at 20 Hz
  EXPECT_LT(rows, 400u);  // stopped long before the end
  EXPECT_EQ(log.back(), '\n');  // flushed: the last line is complete
  EXPECT_CONTAINS(read_text(path("err.txt")), "zero current written to every channel (confirmed by the DAQ)");
}

/// The last data line of a run log, split at commas.
std::vector<std::string> last_row(const std::string& log) {
  std::vector<std::string> lines;
  std::istringstream in(log);
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line[0] != '#') lines.push_back(line);
  }
  std::vector<std::string> cells;
  if (lines.empty()) return cells;
  std::stringstream ss(lines.back());
  std::string c;
  while (std::getline(ss, c, ',')) cells.push_back(c);
  return cells;
}

TEST_F(CliRun, SighupEndsWithZeroCurrentLoggedAsTheLastRow) {
  // an ssh session that drops: SIGHUP, as SIGTERM
  write_text(path("s.csv"), ramp_schedule(20, 20.0));
  const std::string out = path("run.csv").string();
  const pid_t pid = spawn_run({"run", "--rig", "mass", "--schedule", path("s.csv").string(), "--pace", "realtime", "-o", out});
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  kill(pid, SIGHUP);
  EXPECT_EQ(wait_exit(pid), 1) << "exit status 1 after the exit path, not killed by the signal";
  const std::string log = read_text(out);
  EXPECT_CONTAINS(log, "kind=signal signal=1 action=stop");
  const std::vector<std::string> header = [&] {
    std::istringstream in(log);
    std::string line;
    while (std::getline(in, line) && (line.empty() || line[0] == '#')) {}
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) cells.push_back(c);
    return cells;
  }();
  const auto ci = std::find(header.begin(), header.end(), "current_wire_A") - header.begin();
  const std::vector<std::string> last = last_row(log);
  ASSERT_EQ(last.size(), header.size());
  EXPECT_EQ(last[static_cast<std::size_t>(ci)], "0") << "the zero current is the last row";
  EXPECT_CONTAINS(read_text(path("err.txt")), "zero current written to every channel (confirmed by the DAQ)");
}

TEST_F(CliRun, FrozenRigSimIsReportedAsZeroNotConfirmed) {
  // rig-sim frozen mid-run (SIGSTOP): the reads time out, the run stops, and the zero gets no
  // reply: the run must say so, not that zero current was written
  write_text(path("s.csv"), ramp_schedule(20, 20.0));
  int port = 0;
  const pid_t sim = start_rig_sim("mass", port);
  ASSERT_GT(port, 0) << read_text(path("rig-sim.log"));
  const std::string out = path("run.csv").string();
  const pid_t pid = spawn_run({"run", "--rig", "mass", "--schedule", path("s.csv").string(), "--daq",
                               "sim-remote:" + std::to_string(port), "--timeout-s", "0.1", "-o", out, "--json"});
  std::this_thread::sleep_for(std::chrono::milliseconds(800));
  kill(sim, SIGSTOP);
  const int code = wait_exit(pid);
  kill(sim, SIGCONT);
  kill(sim, SIGTERM);
  wait_exit(sim);
  EXPECT_EQ(code, 1);
  const std::string err = read_text(path("err.txt"));
  EXPECT_CONTAINS(err, "zero current NOT confirmed");
  EXPECT_CONTAINS(err, "switch the amplifier off");
  EXPECT_EQ(err.find("zero current written"), std::string::npos) << err;
  const auto j = nlohmann::json::parse(read_text(path("out.txt")));
  EXPECT_FALSE(j["zero_current"]["confirmed"].get<bool>());
  EXPECT_EQ(j["zero_current"]["attempts"], 4);  // three on the exit path, one more in close()
  const std::string log = read_text(out);
  EXPECT_CONTAINS(log, "kind=zero_current status=timeout attempts=3 action=stop");
}

TEST_F(CliRun, AbortZeroesRigSimAtOnceNotByItsWatchdog) {
  // SIGABRT (an assert, std::terminate): the crash path sends the zero datagram at once; before,
  // the current stayed on until rig-sim's watchdog zeroed it 0.5 s later
  write_text(path("s.csv"), ramp_schedule(20, 20.0, "mass", 0.9));
  int port = 0;
  const pid_t sim = start_rig_sim("mass", port);
  ASSERT_GT(port, 0) << read_text(path("rig-sim.log"));
  const pid_t pid = spawn_run({"run", "--rig", "mass", "--schedule", path("s.csv").string(), "--daq",
                               "sim-remote:" + std::to_string(port), "-o", path("run.csv").string()});
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  kill(pid, SIGABRT);
  int status = 0;
  waitpid(pid, &status, 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));  // twice rig-sim's watchdog
  kill(sim, SIGTERM);
  wait_exit(sim);
  EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGABRT) << "wait status " << status;
  EXPECT_CONTAINS(read_text(path("err.txt")), "signal 6: zero current sent by the DAQ's signal-safe path");
  const std::string sim_log = read_text(path("rig-sim.log"));
  EXPECT_EQ(sim_log.find("current set to zero"), std::string::npos) << "the watchdog had to zero it:\n" << sim_log;
  const std::string log = read_text(path("run.csv"));
  EXPECT_GE(data_rows(log), 20u) << "synced up to the last tick";
  EXPECT_EQ(log.back(), '\n');
}

TEST_F(CliRun, UnwritableLogIsRefusedBeforeTheFirstTick) {
  write_text(path("s.csv"), ramp_schedule(20, 2.0));
  const auto r = run_bin("run --rig mass --schedule " + qpath("s.csv") + " -o /dev/full");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_CONTAINS(r.err, "/dev/full: writing the run log failed");
  EXPECT_EQ(r.out, "") << "nothing was played";
}

TEST_F(CliRun, ComediWithoutADeviceFailsClearly) {
  write_text(path("s.csv"), ramp_schedule(20, 1.0));
  const auto r = run_bin("run --rig mass --schedule " + qpath("s.csv") + " --daq comedi:/dev/comedi0 -o " + qpath("r.csv"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_CONTAINS(r.err, "comedi: cannot open /dev/comedi0");
  EXPECT_FALSE(fs::exists(path("r.csv")));  // nothing ran, no log
  // `--daq comedi` takes the rig file's daq.device (/dev/comedi0 in examples/rigs/mass.yaml) ...
  const auto d = run_bin("run --rig mass --schedule " + qpath("s.csv") + " --daq comedi -o " + qpath("r.csv"));
  EXPECT_EQ(d.exit_code, 1);
  EXPECT_CONTAINS(d.err, "comedi: cannot open /dev/comedi0");
  // ... and says what it needs when the rig file has none
  std::string text = read_text(fs::path(SMACTL_SOURCE_DIR) / "examples/rigs/mass.yaml");
  text.erase(text.find("\ndaq:\n"), text.find("\nassumptions:") - text.find("\ndaq:\n"));
  write_text(path("nodaq.yaml"), text);
  const auto n = run_bin("run --rig " + qpath("nodaq.yaml") + " --schedule " + qpath("s.csv") + " --daq comedi -o " +
                         qpath("r.csv"));
  EXPECT_EQ(n.exit_code, 1);
  EXPECT_CONTAINS(n.err, "expected comedi:/dev/comediN (or `comedi` with daq.device in the rig file)");
  const auto m = smactl("run --rig mass --schedule " + qpath("s.csv") + " --daq comedi:/dev/comedi7 -o " + qpath("r.csv"));
  EXPECT_EQ(m.exit_code, 1);
  EXPECT_CONTAINS(m.err, "cannot open /dev/comedi7");
}

TEST_F(CliRun, SchedulesAreRefusedWithLineAndReason) {
  write_text(path("other.csv"), ramp_schedule(20, 1.0, "finger"));
  const auto a = run_bin("run --rig mass --schedule " + qpath("other.csv") + " -o " + qpath("r.csv"));
  EXPECT_EQ(a.exit_code, 1);
  EXPECT_CONTAINS(a.err, "the schedule was made for rig 'finger', expected 'mass'");
  // 1.5 A on row 3 (line 7): refused by default, clamped (and logged) with --schedule-current clamp
  std::string hot = ramp_schedule(20, 1.0);
  const std::string row = "\n0.10000000000000001,8.09,0\n";
  ASSERT_NE(hot.find(row), std::string::npos);
  hot.replace(hot.find(row), row.size(), "\n0.10000000000000001,8.09,1.5\n");
  write_text(path("hot.csv"), hot);
  const auto b = run_bin("run --rig mass --schedule " + qpath("hot.csv") + " -o " + qpath("r.csv"));
  EXPECT_EQ(b.exit_code, 1);
  EXPECT_CONTAINS(b.err, "hot.csv:7: current_wire_A 1.5 A exceeds the channel limit 1 A");
  EXPECT_FALSE(fs::exists(path("r.csv")));
  const auto c = run_bin("run --rig mass --schedule " + qpath("hot.csv") + " --controller ol --schedule-current clamp -o " +
                         qpath("r.csv") + " --json");
  ASSERT_EQ(c.exit_code, 0) << c.err;
  const std::string log = read_text(path("r.csv"));
  EXPECT_CONTAINS(log, "# event: time_s=0.1 tick=2 kind=schedule_clamped channel=wire value_A=1.5 limit_A=1 action=warn");
  EXPECT_CONTAINS(log, "\n0.1,8.09,");  // row 2 is there ...
  EXPECT_EQ(log.find(",1.5,"), std::string::npos);  // ... and 1.5 A was never written
}

TEST_F(CliRun, FaultFromTheCommandLineStopsTheRun) {
  write_text(path("s.csv"), ramp_schedule(20, 2.0));
  const auto r = run_bin("run --rig mass --schedule " + qpath("s.csv") + " --fault read-error@10 -o " + qpath("r.csv") + " --json");
  EXPECT_EQ(r.exit_code, 1);
  const auto j = nlohmann::json::parse(r.out.substr(0, r.out.find('\n')));
  EXPECT_EQ(j["outcome"], "stopped: daq_read_error");
  EXPECT_EQ(j["log_rows"], 11);  // ticks 0..9 and the zero at 0.5 s
  EXPECT_CONTAINS(read_text(path("r.csv")), "# event: time_s=0.5 tick=10 kind=daq_read_error status=read error action=stop");
  const auto bad = run_bin("run --rig mass --schedule " + qpath("s.csv") + " --fault melt@3 -o " + qpath("r.csv"));
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_CONTAINS(bad.err, "--fault 'melt@3': unknown kind 'melt'");
}

TEST_F(CliRun, RealtimeFlagRunsOrWarns) {
  write_text(path("s.csv"), ramp_schedule(20, 1.0));
  const auto r = run_bin("run --rig mass --schedule " + qpath("s.csv") + " --pace realtime --realtime -o " +
                         qpath("r.csv") + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_TRUE(j["realtime"]["requested"].get<bool>());
  if (!j["realtime"]["granted"].get<bool>()) {
    EXPECT_CONTAINS(r.err, "--realtime:");
  }
  EXPECT_EQ(j["ticks"], 20);
}

TEST_F(CliRun, SmactlRunLinksNoIpoptCeresOrNlopt) {
  const std::string cmd = "ldd " + quote(SMACTL_RUN_BIN) + " > " + qpath("ldd.txt");
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  std::string libs = read_text(path("ldd.txt"));
  std::transform(libs.begin(), libs.end(), libs.begin(), [](unsigned char ch) { return std::tolower(ch); });
  EXPECT_CONTAINS(libs, "libyaml-cpp");  // ldd did list the libraries
  for (const char* heavy : {"ipopt", "ceres", "nlopt", "mumps", "glog"}) {
    EXPECT_EQ(libs.find(heavy), std::string::npos) << heavy << " in\n" << libs;
  }
}

}  // namespace

// `run --camera` (docs/camera.md): the frame rig's curvatures from replayed camera
// frames. Six frames rendered by `smactl camera render`; the run's meas_curvatureN_per_m must be
// what `smactl camera measure` reports for the same frames (same detector and reconstruction:
// equal up to the 17 significant digits both logs print, 1e-12 1/m).
TEST_F(CliRun, CameraReplayGivesTheFrameCurvatures) {
  write_text(path("shapes.csv"),
             "time_s,curvature1_per_m,curvature2_per_m,curvature3_per_m,curvature4_per_m\n"
             "0,0,0,0,0\n0.05,0.05,0.02,0.05,0.02\n0.1,0.1,0.05,0.1,0.05\n0.15,0.15,0.1,0.15,0.1\n"
             "0.2,0.2,-0.1,0.2,-0.1\n0.25,0.1,0,0.1,0\n");
  ASSERT_EQ(smactl("camera render --curvatures " + qpath("shapes.csv") + " -o " + qpath("frames")).exit_code, 0);
  const auto m = smactl("camera measure --images " + qpath("frames") + " -o " + qpath("meas.csv"));
  ASSERT_EQ(m.exit_code, 0) << m.err;
  std::string sched = "# format: smactl-schedule/1\n# rig: frame\n# sample_rate_Hz: 20\n"
                      "time_s,current_beam1_A,current_beam2_A,current_beam3_A,current_beam4_A\n";
  for (int k = 0; k < 6; ++k) sched += std::to_string(0.05 * k) + (k == 2 || k == 3 ? ",0.1,0,0,0\n" : ",0,0,0,0\n");
  write_text(path("frame.csv"), sched);
  const std::string args = "run --rig frame --schedule " + qpath("frame.csv") + " --daq sim --controller ol ";
  const tr::CsvTable meas = tr::read_csv_file(path("meas.csv").string());
  for (const bool small : {false, true}) {
    const std::string log = small ? "run-small.csv" : "run.csv";
    const auto cmd = args + "--camera dir:" + qpath("frames") + " -o " + qpath(log) + " --json";
    const auto r = small ? run_bin(cmd) : smactl(cmd);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["ticks"], 6);
    EXPECT_EQ(j["camera"], "dir:" + path("frames").string());
    // the run log has nan references (--controller ol): read_csv refuses those, so split by hand
    std::vector<std::vector<std::string>> run;
    std::istringstream in(read_text(path(log)));
    for (std::string line; std::getline(in, line);) {
      if (line.empty() || line[0] == '#') continue;
      std::vector<std::string> cells;
      std::stringstream ss(line);
      for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
      run.push_back(cells);
    }
    ASSERT_EQ(run.size(), meas.rows.size() + 2);  // the header, the ticks, the zero current
    ASSERT_EQ(meas.rows.size(), 6u);
    const auto col = [&](const std::string& name) {
      const auto at = std::find(run[0].begin(), run[0].end(), name);
      EXPECT_NE(at, run[0].end()) << name;
      return static_cast<std::size_t>(at - run[0].begin());
    };
    double max_abs = 0;
    for (std::size_t k = 0; k < meas.rows.size(); ++k) {
      for (int b = 1; b <= 4; ++b) {
        const double want = meas.rows[k][meas.require("curvature" + std::to_string(b) + "_per_m")];
        max_abs = std::max(max_abs, std::abs(want));
        EXPECT_NEAR(std::stod(run[k + 1][col("meas_curvature" + std::to_string(b) + "_per_m")]), want, 1e-12)
            << log << " tick " << k << " beam " << b;
      }
    }
    EXPECT_GT(max_abs, 0.15) << "the frames must show the rendered shapes (up to 0.2 1/m)";
  }
  // a bad value, a rig the camera cannot measure, a camera that is not there: each named
  const auto bad = smactl(args + "--camera bogus -o " + qpath("x.csv"));
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_CONTAINS(bad.err, "--camera 'bogus': expected dir:PATH, v4l2:/dev/videoN or synthetic");
  write_text(path("mass.csv"), ramp_schedule(20, 1.0));
  const auto mass = run_bin("run --rig mass --schedule " + qpath("mass.csv") + " --camera dir:" + qpath("frames") +
                            " -o " + qpath("x.csv"));
  EXPECT_EQ(mass.exit_code, 1);
  EXPECT_CONTAINS(mass.err, "rig 'mass'");
  EXPECT_CONTAINS(mass.err, "the camera measures the four curvatures of a frame rig");
  if (!fs::exists("/dev/video9")) {
    const auto dev = smactl(args + "--camera v4l2:/dev/video9 -o " + qpath("x.csv"));
    EXPECT_EQ(dev.exit_code, 1);
    EXPECT_CONTAINS(dev.err, "--camera 'v4l2:/dev/video9'");
    EXPECT_CONTAINS(dev.err, "/dev/video9");
  }
  EXPECT_FALSE(fs::exists(path("x.csv"))) << "refused before a log is opened";
}
