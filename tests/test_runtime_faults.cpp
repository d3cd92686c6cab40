// The runtime's promises under faults (docs/runtime.md, "What each exit guarantees"):
// - a reading of +-inf fails the sensor check even without a valid range;
// - the exit path's zero write is checked, retried and reported;
// - every stop signal ends at zero current through the loop, every crash signal through the
//   DAQ's signal-safe zero, with the log synced up to the last tick;
// - the log is flushed every RunOptions::log_flush_s, a write error stops the run, the final
//   zero current is its last row, and how far the file on disk lags the loop (measured);
// - `daq_error: hold` keeps the sustained-current and heating-rate limits and freezes the PI
//   on write errors too;
// - the fault matrix: every injected fault x every policy x a wire rig and a beam.
// Signals and disk-full runs go in a forked child (its own signal handlers, RLIMIT_FSIZE); what
// its DA saw comes back through shared memory. Simulated time throughout, but for the lag.
#include <smactl/models/rig.hpp>
#include <smactl/models/virtual_rig.hpp>
#include <smactl/runtime/clock.hpp>
#include <smactl/runtime/daq.hpp>
#include <smactl/runtime/fault_daq.hpp>
#include <smactl/runtime/log_sink.hpp>
#include <smactl/runtime/loop.hpp>
#include <smactl/runtime/rig_config.hpp>
#include <smactl/runtime/sim_daq.hpp>
#include <smactl/trajectories/schedule.hpp>

#include <gtest/gtest.h>

#include "first_order_daq.hpp"

#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace rt = smactl::runtime;
namespace md = smactl::models;
namespace fs = std::filesystem;

using FakeDaq = smactl::test::FirstOrderDaq;
constexpr double kInf = std::numeric_limits<double>::infinity();

// --- small plant, as tests/test_runtime.cpp (100 Hz, one wire, heating raises y) ---

rt::RuntimeConfig plant_config() {
  rt::RuntimeConfig c;
  c.rig_name = "fake";
  c.sample_rate_Hz = 100;
  rt::OutputConfig o;
  o.name = "q";
  o.file_unit = "mm";
  o.file_per_si = 1e3;
  c.outputs.push_back(o);  // no valid range: the default +-inf bounds
  rt::ChannelConfig ch;
  ch.name = "wire";
  ch.output_sign = 1;
  ch.max_current_A = 1.0;
  ch.kp = 50;
  ch.ti_s = 0.2;
  ch.positive_wire = {4.0, 250.0};
  c.channels.push_back(ch);
  c.safety.max_temperature_C = 300;
  return c;
}

rt::ScheduleData plant_schedule(std::size_t rows, double current_A, double ref_m, double rate_Hz = 100) {
  rt::ScheduleData s;
  s.source = "s.csv";
  s.format = "smactl-schedule/1";
  s.rig = "fake";
  s.sample_rate_Hz = rate_Hz;
  s.header_line = 4;
  s.ref_si.assign(1, {});
  s.current_A.assign(1, {});
  for (std::size_t r = 0; r < rows; ++r) {
    s.line.push_back(static_cast<int>(r) + 5);
    s.time_s.push_back(static_cast<double>(r) / rate_Hz);
    s.ref_si[0].push_back(ref_m);
    s.current_A[0].push_back(current_A);
  }
  return s;
}

std::size_t col(const std::vector<std::string>& columns, const std::string& name) {
  const auto it = std::find(columns.begin(), columns.end(), name);
  EXPECT_NE(it, columns.end()) << name;
  return static_cast<std::size_t>(it - columns.begin());
}

// --- what the DA saw, in memory a forked child shares with the test ---

constexpr int kMaxTicks = 4096;
struct DaRecord {
  int ticks = 0;                 ///< write calls
  double held[kMaxTicks][2];     ///< what the DA holds after each write call, per channel (<= 2)
  double last[2] = {-1, -1};     ///< what it holds now
  int zero_calls = 0, zero_ok = 0, safe_zeros = 0;
  // the child's summary
  int finished = 0, completed = 0, zero_confirmed = 0, zero_attempts = 0, signal = 0, log_failed = 0;
  std::size_t run_ticks = 0;
  char outcome[64] = {};
};

DaRecord* shared_record() {
  static DaRecord* r = [] {
    void* p = mmap(nullptr, sizeof(DaRecord), PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0);
    EXPECT_NE(p, MAP_FAILED);
    return static_cast<DaRecord*>(p);
  }();
  return r;
}

enum class Inject {
  none, read_error, write_error, nan, pos_inf, neg_inf, stuck, stall, zero_fails, peer_gone, signal, disk_full
};

/// Wraps the backend (unopened; driven by this decorator): injects faults by tick and records
/// what the DA holds: a write the backend took, not one that failed.
class FaultyDa final : public rt::ForwardingDaq {
 public:
  FaultyDa(rt::Daq& inner, DaRecord& rec, Inject what, std::int64_t from, std::int64_t count)
      : ForwardingDaq(inner), rec_(rec), what_(what), from_(from), to_(from + count) {}
  rt::SimulatedClock* clock = nullptr;
  int zero_failures = 0;  ///< zero_fails: the first this many zero writes fail (-1: all)

  bool signal_safe_zero() noexcept override {
    ++rec_.safe_zeros;
    rec_.last[0] = rec_.last[1] = 0;
    return true;
  }

 protected:
  rt::DaqStatus do_read(std::span<double> y) override {
    const std::int64_t n = reads_++;
    const bool on = n >= from_ && n < to_;
    if (what_ == Inject::stall && n == from_ && clock) clock->advance_ns(300'000'000);
    if (on && (what_ == Inject::read_error)) return fail(rt::DaqStatus::read_error, "injected read error");
    if (what_ == Inject::peer_gone && n >= from_) return fail(rt::DaqStatus::timeout, "injected: peer gone");
    const rt::DaqStatus s = ForwardingDaq::do_read(y);
    if (s != rt::DaqStatus::ok) return s;
    if (what_ == Inject::stuck && n >= from_) {
      if (n == from_) stuck_ = y[0];
      y[0] = stuck_;
    }
    if (on && what_ == Inject::nan) y[0] = std::nan("");
    if (on && what_ == Inject::pos_inf) y[0] = kInf;
    if (on && what_ == Inject::neg_inf) y[0] = -kInf;
    return s;
  }
  rt::DaqStatus do_write(std::span<const double> c, std::span<double> w) override {
    const std::int64_t n = writes_++;
    rt::DaqStatus s = rt::DaqStatus::ok;
    if (what_ == Inject::write_error && n >= from_ && n < to_) {
      s = fail(rt::DaqStatus::write_error, "injected write error");
    } else if (what_ == Inject::peer_gone && n >= from_) {
      s = fail(rt::DaqStatus::timeout, "injected: peer gone");
    } else {
      s = ForwardingDaq::do_write(c, w);
      if (s == rt::DaqStatus::ok) {
        for (std::size_t i = 0; i < c.size() && i < 2; ++i) rec_.last[i] = w[i];
      }
    }
    if (rec_.ticks < kMaxTicks) {
      for (int i = 0; i < 2; ++i) rec_.held[rec_.ticks][i] = rec_.last[i];
      ++rec_.ticks;
    }
    return s;
  }
  rt::DaqStatus do_zero() override {
    ++rec_.zero_calls;
    if (what_ == Inject::peer_gone) return fail(rt::DaqStatus::timeout, "injected: peer gone, no reply to zero");
    if (what_ == Inject::zero_fails && (zero_failures < 0 || rec_.zero_calls <= zero_failures)) {
      return fail(rt::DaqStatus::timeout, "injected: zero write %d not confirmed", rec_.zero_calls);
    }
    const rt::DaqStatus s = ForwardingDaq::do_zero();
    if (s == rt::DaqStatus::ok) {
      ++rec_.zero_ok;
      rec_.last[0] = rec_.last[1] = 0;
    }
    return s;
  }

 private:
  DaRecord& rec_;
  Inject what_;
  std::int64_t from_, to_, reads_ = 0, writes_ = 0;
  double stuck_ = 0;
};

/// A run log read back: data rows and event lines.
struct LogFile {
  std::vector<std::string> columns, events;
  std::vector<std::vector<double>> rows;
  bool last_line_complete = true;
  std::size_t min_row_bytes = 0;  ///< the shortest data line, newline included
};

LogFile read_log(const std::string& path) {
  LogFile f;
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  f.last_line_complete = text.empty() || text.back() == '\n';
  std::istringstream lines(text);
  std::string line;
  bool header = false;
  while (std::getline(lines, line)) {
    if (lines.eof() && !f.last_line_complete) break;  // a line cut by the disk: not a row
    if (line.rfind("# event: ", 0) == 0) {
      f.events.push_back(line.substr(9));
      continue;
    }
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> cells;
    std::string cell;
    std::istringstream cs(line);
    while (std::getline(cs, cell, ',')) cells.push_back(cell);
    if (!header) {
      f.columns = cells;
      header = true;
      continue;
    }
    f.min_row_bytes = f.rows.empty() ? line.size() + 1 : std::min(f.min_row_bytes, line.size() + 1);
    std::vector<double> row;
    for (const std::string& c : cells) row.push_back(std::strtod(c.c_str(), nullptr));
    f.rows.push_back(row);
  }
  return f;
}

/// Runs `body` in a forked child (fresh signal handlers and stop flag); returns its wait status.
template <class F>
int in_child(F body) {
  std::fflush(nullptr);
  const pid_t pid = fork();
  if (pid == 0) {
    rlimit no_core{0, 0};
    setrlimit(RLIMIT_CORE, &no_core);
    body();
    _exit(0);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return status;
}

void record_summary(DaRecord& r, const rt::RunSummary& s) {
  r.finished = 1;
  r.completed = s.completed;
  r.zero_confirmed = s.zero_confirmed;
  r.zero_attempts = s.zero_attempts;
  r.signal = s.signal;
  r.log_failed = s.log_failed;
  r.run_ticks = s.ticks;
  std::snprintf(r.outcome, sizeof r.outcome, "%s", s.outcome.c_str());
}

/// A fresh directory for the logs; in memory where there is /dev/shm (fsync there costs nothing,
/// on this machine's disk it costs tens of ms a run).
fs::path temp_dir() {
  const fs::path base = fs::is_directory("/dev/shm") ? fs::path("/dev/shm") : fs::temp_directory_path();
  const fs::path d = base /
                     ("smactl-faults-" + std::to_string(getpid()) + "-" +
                      ::testing::UnitTest::GetInstance()->current_test_info()->name());
  fs::create_directories(d);
  return d;
}

// --- 1. +-inf readings without a valid range ---

TEST(RuntimeFaults, InfiniteReadingsFailTheRangeCheckWithoutARange) {
  for (const Inject inj : {Inject::pos_inf, Inject::neg_inf}) {
    DaRecord rec;
    FakeDaq plant;
    FaultyDa daq(plant, rec, inj, 30, 5);
    ASSERT_EQ(daq.open(), rt::DaqStatus::ok);
    rt::SimulatedClock clock;
    rt::MemoryLogSink log;
    const rt::RunSummary s = rt::run(plant_config(), plant_schedule(100, 0.0, 2e-3), daq, clock, log);
    EXPECT_EQ(s.outcome, "stopped: sensor_range");
    ASSERT_FALSE(log.events.empty());
    EXPECT_NE(log.events[0].find("tick=30 kind=sensor_range output=q value_mm=" +
                                 std::string(inj == Inject::pos_inf ? "inf" : "-inf")),
              std::string::npos)
        << log.events[0];
    EXPECT_EQ(rec.last[0], 0.0);
  }
}

// --- 2. the zero write is checked, retried and reported ---

TEST(RuntimeFaults, ZeroWriteIsRetriedAndItsOutcomeReported) {
  const auto run_with = [](int failures, rt::RunSummary& s, rt::MemoryLogSink& log, DaRecord& rec) {
    FakeDaq plant;
    FaultyDa daq(plant, rec, Inject::zero_fails, 0, 0);
    daq.zero_failures = failures;
    EXPECT_EQ(daq.open(), rt::DaqStatus::ok);
    rt::SimulatedClock clock;
    s = rt::run(plant_config(), plant_schedule(50, 0.3, 1e-3), daq, clock, log);
  };
  {  // two lost zeros, the third confirmed
    DaRecord rec;
    rt::RunSummary s;
    rt::MemoryLogSink log;
    run_with(2, s, log, rec);
    EXPECT_TRUE(s.completed);
    EXPECT_TRUE(s.zero_confirmed);
    EXPECT_EQ(s.zero_attempts, 3);
    EXPECT_EQ(rec.zero_calls, 3);
    ASSERT_EQ(log.events.size(), 1u);
    EXPECT_EQ(log.events[0], "time_s=0.5 tick=50 kind=zero_current status=ok attempts=3 action=stop");
    ASSERT_EQ(log.rows.size(), 51u);  // 50 ticks and the zero
    EXPECT_EQ(log.rows.back()[col(log.columns, "current_wire_A")], 0.0);
  }
  {  // never confirmed: said so, in the summary, the event and the last row
    DaRecord rec;
    rt::RunSummary s;
    rt::MemoryLogSink log;
    run_with(-1, s, log, rec);
    EXPECT_FALSE(s.zero_confirmed);
    EXPECT_EQ(s.zero_attempts, 3);
    EXPECT_NE(s.zero_error.find("zero write 3 not confirmed"), std::string::npos) << s.zero_error;
    ASSERT_EQ(log.events.size(), 1u);
    EXPECT_EQ(log.events[0], "time_s=0.5 tick=50 kind=zero_current status=timeout attempts=3 action=stop");
    // the last current the DA took, which it may still hold
    EXPECT_EQ(log.rows.back()[col(log.columns, "current_wire_A")], rec.last[0]);
    EXPECT_GT(rec.last[0], 0.0);
  }
}

// --- 3. signals: stop signals through the loop, crash signals through the signal-safe zero ---

/// In a child: the plant run with the process-wide handlers, `sig` raised after tick 10's read,
/// the log in `log_path`. Returns the child's wait status; rec says what the DA saw.
int run_raising(int sig, const std::string& log_path, DaRecord& rec) {
  static int g_sig = 0;
  g_sig = sig;
  rec = DaRecord{};
  return in_child([&] {
    rt::install_stop_signals();
    FakeDaq plant;
    FaultyDa daq(plant, rec, Inject::none, 0, 0);
    daq.open();
    rt::SimulatedClock clock;
    rt::CsvLogSink sink(log_path, {{"format", "smactl-runlog/1"}});
    rt::RunOptions opt;
    opt.after_read = [](std::int64_t tick) {
      if (tick == 10) std::raise(g_sig);
    };
    record_summary(rec, rt::run(plant_config(), plant_schedule(100, 0.3, 1e-3), daq, clock, sink, opt));
  });
}

TEST(RuntimeFaults, EveryStopSignalEndsThroughTheExitPathWithZeroLogged) {
  const fs::path dir = temp_dir();
  DaRecord& rec = *shared_record();
  for (const int sig : {SIGINT, SIGTERM, SIGHUP, SIGQUIT, SIGPIPE}) {
    const std::string log = (dir / ("run-" + std::to_string(sig) + ".csv")).string();
    const int status = run_raising(sig, log, rec);
    ASSERT_TRUE(WIFEXITED(status)) << "signal " << sig << " killed the run: wait status " << status;
    EXPECT_EQ(rec.finished, 1) << sig;
    EXPECT_STREQ(rec.outcome, "stopped: signal") << sig;
    EXPECT_EQ(rec.signal, sig);
    EXPECT_EQ(rec.zero_confirmed, 1) << sig;
    EXPECT_EQ(rec.last[0], 0.0) << sig;
    const LogFile f = read_log(log);
    ASSERT_EQ(f.rows.size(), 12u) << sig;  // ticks 0..10, then the zero at tick 11
    EXPECT_EQ(f.rows.back()[0], 0.11);
    EXPECT_EQ(f.rows.back()[col(f.columns, "current_wire_A")], 0.0);
    ASSERT_FALSE(f.events.empty());
    EXPECT_EQ(f.events.back(), "time_s=0.11 tick=11 kind=signal signal=" + std::to_string(sig) + " action=stop");
  }
  fs::remove_all(dir);
}

TEST(RuntimeFaults, EveryCrashSignalZeroesThroughTheSignalSafePathAndSyncsTheLog) {
  const fs::path dir = temp_dir();
  DaRecord& rec = *shared_record();
  for (const int sig : {SIGABRT, SIGSEGV, SIGBUS, SIGFPE, SIGILL}) {
    const std::string log = (dir / ("run-" + std::to_string(sig) + ".csv")).string();
    const int status = run_raising(sig, log, rec);
    ASSERT_TRUE(WIFSIGNALED(status)) << sig << ": wait status " << status;
    EXPECT_EQ(WTERMSIG(status), sig) << "the signal's default action ends the process";
    EXPECT_EQ(rec.finished, 0);
    EXPECT_EQ(rec.safe_zeros, 1) << sig;
    EXPECT_EQ(rec.last[0], 0.0) << sig;
    const LogFile f = read_log(log);
    EXPECT_TRUE(f.last_line_complete) << sig;
    ASSERT_EQ(f.rows.size(), 10u) << sig << ": the log up to the tick before the crash";
    for (std::size_t k = 0; k < f.rows.size(); ++k) EXPECT_NEAR(f.rows[k][0], 0.01 * static_cast<double>(k), 1e-12);
  }
  fs::remove_all(dir);
}

// --- 4. the log: flushed while the run goes, a write error stops it, measured lag ---

TEST(RuntimeFaults, LogWriteErrorStopsTheRunAtZeroCurrentWithinAFlushPeriod) {
  // the file may grow to 8 KiB (RLIMIT_FSIZE): a disk that fills during the run
  const fs::path dir = temp_dir();
  const std::string log = (dir / "run.csv").string();
  DaRecord& rec = *shared_record();
  rec = DaRecord{};
  const int status = in_child([&] {
    std::signal(SIGXFSZ, SIG_IGN);
    rlimit fsize{8192, 8192};
    setrlimit(RLIMIT_FSIZE, &fsize);
    FakeDaq plant;
    FaultyDa daq(plant, rec, Inject::none, 0, 0);
    daq.open();
    rt::SimulatedClock clock;
    rt::CsvLogSink sink(log, {{"format", "smactl-runlog/1"}});
    record_summary(rec, rt::run(plant_config(), plant_schedule(2000, 0.3, 1e-3), daq, clock, sink));
  });
  ASSERT_TRUE(WIFEXITED(status)) << status;
  EXPECT_STREQ(rec.outcome, "stopped: log_error");
  EXPECT_EQ(rec.log_failed, 1);
  EXPECT_EQ(rec.zero_confirmed, 1);
  EXPECT_EQ(rec.last[0], 0.0);
  const LogFile f = read_log(log);
  ASSERT_GT(f.rows.size(), 20u);
  for (std::size_t k = 0; k < f.rows.size(); ++k) EXPECT_NEAR(f.rows[k][0], 0.01 * static_cast<double>(k), 1e-12);
  // stopped within a flush period (10 ticks) after the rows that did not reach the file, the
  // rows of the one stdio buffer (4 KiB) whose write failed among them
  const std::size_t buffer_rows = (4096 + f.min_row_bytes - 1) / f.min_row_bytes;
  const std::size_t ticks_after = rec.run_ticks - f.rows.size();
  std::printf("[ faults ] 8 KiB disk: %zu complete rows on disk, run stopped after %zu ticks (%zu rows a buffer)\n",
              f.rows.size(), rec.run_ticks, buffer_rows);
  EXPECT_LE(ticks_after, 10 + buffer_rows + 1);
  EXPECT_LT(rec.run_ticks, 2000u);
  fs::remove_all(dir);
}

TEST(RuntimeFaults, FileOnDiskLagsTheLoopByAtMostTheFlushPeriod) {
  // real time, 100 Hz for 2 s: every 5th tick, count the rows that are in the file (what a
  // SIGKILL or a power cut of the process would leave: the page cache survives the process)
  const fs::path dir = temp_dir();
  static std::string g_log;
  static std::size_t g_worst = 0, g_samples = 0;
  g_log = (dir / "run.csv").string();
  g_worst = g_samples = 0;
  FakeDaq plant;
  ASSERT_EQ(plant.open(), rt::DaqStatus::ok);
  rt::MonotonicClock clock;
  rt::CsvLogSink sink(g_log, {{"format", "smactl-runlog/1"}});
  rt::RunOptions opt;
  opt.after_read = [](std::int64_t tick) {
    if (tick % 5 != 0) return;
    std::ifstream in(g_log);
    std::string line;
    std::size_t rows = 0;
    bool header = false;
    while (std::getline(in, line)) {
      if (in.eof()) break;  // an incomplete last line
      if (line.empty() || line[0] == '#') continue;
      if (!header) {
        header = true;
        continue;
      }
      ++rows;
    }
    // ticks 0..tick-1 were logged by the loop
    g_worst = std::max(g_worst, static_cast<std::size_t>(tick) - std::min<std::size_t>(rows, tick));
    ++g_samples;
  };
  rt::RuntimeConfig c = plant_config();
  c.safety.overrun = rt::Policy::warn;  // this machine is not real-time
  const rt::RunSummary s = rt::run(c, plant_schedule(200, 0.3, 1e-3), plant, clock, sink, opt);
  EXPECT_EQ(s.ticks, 200u);
  const double worst_s = static_cast<double>(g_worst) / 100.0;
  std::printf("[ faults ] log on disk behind the loop: at most %zu rows (%.2f s) over %zu samples, flush period %.2f s\n",
              g_worst, worst_s, g_samples, opt.log_flush_s);
  // the flush period, plus the wake-up of a normal-priority thread, which this machine does not
  // bound: 50 ms allowed for it
  EXPECT_LE(worst_s, opt.log_flush_s + 0.05 + 1e-9);
  fs::remove_all(dir);
}

// --- 5. daq_error: hold keeps every limit and freezes the PI ---

TEST(RuntimeFaults, HoldOnReadErrorsKeepsTheSustainedLimit) {
  // 0.6 A asked for, a 0.4 A / 2 s sustained limit, read errors for 200 ticks from tick 20
  rt::RuntimeConfig c = plant_config();
  c.mode = rt::ControllerMode::open_loop;
  c.safety.daq_error = rt::Policy::hold;
  c.safety.max_sustained_current_A = 0.4;
  c.safety.sustained_window_s = 2.0;
  DaRecord rec;
  FakeDaq plant;
  FaultyDa daq(plant, rec, Inject::read_error, 20, 200);
  ASSERT_EQ(daq.open(), rt::DaqStatus::ok);
  rt::SimulatedClock clock;
  rt::MemoryLogSink log;
  const rt::RunSummary s = rt::run(c, plant_schedule(400, 0.6, 0), daq, clock, log);
  EXPECT_TRUE(s.completed);
  const double a = std::exp(-0.01 / 2.0);
  double f = 0, worst = 0;
  for (int k = 0; k < rec.ticks; ++k) {
    f = a * f + (1 - a) * rec.held[k][0] * rec.held[k][0];
    worst = std::max(worst, f);
  }
  std::printf("[ faults ] hold on read errors: sustained RMS at most %.9f A (limit 0.4 A)\n", std::sqrt(worst));
  EXPECT_LE(worst, 0.16 * (1 + 1e-9));
}

TEST(RuntimeFaults, HoldOnWriteErrorsFreezesThePiAndEstimatesWithWhatTheDaHolds) {
  rt::RuntimeConfig c = plant_config();
  c.safety.daq_error = rt::Policy::hold;
  DaRecord rec;
  FakeDaq plant;
  FaultyDa daq(plant, rec, Inject::write_error, 30, 40);
  ASSERT_EQ(daq.open(), rt::DaqStatus::ok);
  rt::SimulatedClock clock;
  rt::MemoryLogSink log;
  const rt::RunSummary s = rt::run(c, plant_schedule(150, 0.0, 2e-3), daq, clock, log);
  EXPECT_TRUE(s.completed);
  const std::size_t cf = col(log.columns, "u_fb_wire_A2"), ci = col(log.columns, "current_wire_A"),
                    ce = col(log.columns, "est_temperature_wire_C");
  ASSERT_GE(log.rows.size(), 150u);
  // writes 30..69 fail: from tick 31 (the first after a failed write) to tick 70 the PI is frozen
  for (std::size_t k = 31; k <= 70; ++k) EXPECT_EQ(log.rows[k][cf], log.rows[30][cf]) << "tick " << k;
  // the logged current is what the DA holds, and the estimate follows it (2.39 under ZOH)
  const double a = std::exp(-0.01 / 4.0);
  double theta = 22;
  for (std::size_t k = 0; k < 150; ++k) {
    EXPECT_EQ(log.rows[k][ci], rec.held[k][0]) << "tick " << k;
    theta = 22 + (theta - 22) * a + 250 * rec.held[k][0] * rec.held[k][0] * (1 - a);
    EXPECT_NEAR(log.rows[k][ce], theta, 1e-9) << "tick " << k;
  }
}

// --- 6. the fault matrix ---

struct MatrixFault {
  const char* name;
  Inject inject;
  int sig = 0;
};

const std::vector<MatrixFault>& matrix_faults() {
  static const std::vector<MatrixFault> f = {
      {"read-error", Inject::read_error}, {"write-error", Inject::write_error}, {"nan", Inject::nan},
      {"+inf", Inject::pos_inf},          {"-inf", Inject::neg_inf},          {"stuck", Inject::stuck},
      {"stall", Inject::stall},           {"peer-gone", Inject::peer_gone},   {"disk-full", Inject::disk_full},
      {"SIGINT", Inject::signal, SIGINT}, {"SIGTERM", Inject::signal, SIGTERM}, {"SIGHUP", Inject::signal, SIGHUP},
      {"SIGQUIT", Inject::signal, SIGQUIT}, {"SIGPIPE", Inject::signal, SIGPIPE},
      {"SIGABRT", Inject::signal, SIGABRT}, {"SIGSEGV", Inject::signal, SIGSEGV}, {"SIGBUS", Inject::signal, SIGBUS},
      {"SIGFPE", Inject::signal, SIGFPE},   {"SIGILL", Inject::signal, SIGILL},
  };
  return f;
}

bool is_crash(int sig) { return sig == SIGABRT || sig == SIGSEGV || sig == SIGBUS || sig == SIGFPE || sig == SIGILL; }

constexpr std::int64_t kFaultTick = 10;
constexpr int kMatrixRows = 40;  // 2 s at 20 Hz
constexpr double kMatrixFlushS = 0.25;  // 5 ticks: fewer waits for the log thread in simulated time

/// The rig's configuration with every policy set to `p`, limits that bind (a sustained
/// 0.45 A over 1 s, 40 K/s where a wire is estimated) and no valid range on the outputs.
rt::RuntimeConfig matrix_config(const md::VirtualRig& vr, rt::Policy p) {
  rt::RuntimeConfig c = rt::runtime_config(vr);
  for (rt::OutputConfig& o : c.outputs) {
    o.min_si = -kInf;
    o.max_si = kInf;
  }
  c.safety.daq_error = c.safety.sensor_range = c.safety.sensor_stuck = c.safety.sensor_jump = c.safety.overrun = p;
  c.safety.stuck_ticks = 6;
  c.safety.stuck_min_change_A = 0.05;
  c.safety.max_overruns = 2;
  c.safety.max_sustained_current_A = 0.45;
  c.safety.sustained_window_s = 1.0;
  c.safety.max_heating_rate_K_per_s = 40;
  return c;
}

/// 2 s: the reference at `ref` (file units), the current ramping 0 -> 0.9 A.
smactl::trajectories::Schedule matrix_schedule(const rt::RuntimeConfig& c, double ref) {
  smactl::trajectories::Schedule s;
  s.source = "matrix.csv";
  s.metadata = {{"format", "smactl-schedule/1"}, {"rig", c.rig_name}, {"sample_rate_Hz", "20"}};
  s.ref_columns = {c.outputs[0].name + "_" + c.outputs[0].file_unit};
  s.channels = {c.channels[0].name};
  s.ref.assign(1, {});
  s.current_A.assign(1, {});
  for (int k = 0; k < kMatrixRows; ++k) {
    s.time_s.push_back(k * 0.05);
    s.line_numbers.push_back(k + 5);
    s.ref[0].push_back(ref);
    s.current_A[0].push_back(0.9 * k / (kMatrixRows - 1));
  }
  return s;
}

TEST(RuntimeFaults, MatrixEveryFaultEveryPolicyWireAndBeam) {
  const fs::path dir = temp_dir();
  DaRecord& rec = *shared_record();
  struct RigCase {
    const char* name;
    md::Rig rig;
    double ref;
  };
  std::vector<RigCase> rigs;
  rigs.push_back({"mass", md::resolve_rig("mass"), 8.09});
  rigs.push_back({"beam", md::load_rig_file(std::string(SMACTL_SOURCE_DIR) + "/examples/rigs/beam.yaml"), 2.0});
  // a coarser thermal FEM than the example's (the runtime's promises do not depend on it): fast
  rigs.back().rig.beam->mesh_refinement = 1;
  rigs.back().rig.beam->thermal_step_s = 0.05;
  int cells = 0;
  for (const RigCase& rc : rigs) {
    ASSERT_EQ(rc.rig.sample_rate_Hz, 20) << rc.name;
    const md::VirtualRig vr0(rc.rig);
    for (const rt::Policy p : {rt::Policy::warn, rt::Policy::hold, rt::Policy::stop}) {
      const rt::RuntimeConfig cfg = matrix_config(vr0, p);
      ASSERT_EQ(cfg.channels.size(), 1u) << rc.name;
      for (const MatrixFault& mf : matrix_faults()) {
        const std::string cell = std::string(rc.name) + " " + rt::to_string(p) + " " + mf.name;
        const std::string log = (dir / "run.csv").string();
        fs::remove(log);
        static int g_sig = 0;
        g_sig = mf.sig;
        rec = DaRecord{};
        const int status = in_child([&] {
          rt::install_stop_signals();
          if (mf.inject == Inject::disk_full) {
            std::signal(SIGXFSZ, SIG_IGN);
            rlimit fsize{3072, 3072};  // the log stops fitting after a few rows
            setrlimit(RLIMIT_FSIZE, &fsize);
          }
          md::VirtualRig vr(rc.rig);
          rt::SimDaq sim(vr);
          FaultyDa daq(sim, rec, mf.inject, kFaultTick, 6);
          rt::SimulatedClock clock;
          daq.clock = &clock;
          daq.open();
          rt::CsvLogSink sink(log, {{"format", "smactl-runlog/1"}});
          rt::RunOptions opt;
          opt.log_flush_s = kMatrixFlushS;
          if (mf.sig) {
            opt.after_read = [](std::int64_t tick) {
              if (tick == kFaultTick) std::raise(g_sig);
            };
          }
          record_summary(rec, rt::run(cfg, rt::schedule_data(matrix_schedule(cfg, rc.ref), cfg), daq, clock, sink, opt));
        });
        ++cells;
        if (std::getenv("SMACTL_FAULTS_TIMING")) {
          static auto t0 = std::chrono::steady_clock::now();
          std::printf("%s %.3f\n", cell.c_str(), std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
        }
        const bool crash = is_crash(mf.sig);
        if (crash) {
          ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == mf.sig) << cell << ": wait status " << status;
        } else {
          ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << cell << ": wait status " << status;
          ASSERT_EQ(rec.finished, 1) << cell;
        }
        // the current never above the limit; the sustained and heating-rate limits held, all
        // on what the DA held each period
        const rt::ChannelConfig& ch = cfg.channels[0];
        const double a_s = std::exp(-0.05 / cfg.safety.sustained_window_s);
        const bool est = ch.positive_wire.tau_s > 0 && ch.positive_wire.c_K_per_A2 > 0;
        const double a_t = est ? std::exp(-0.05 / ch.positive_wire.tau_s) : 0;
        double f = 0, theta = cfg.ambient_C, worst_rate = 0, worst_f = 0;
        for (int k = 0; k < rec.ticks; ++k) {
          const double i = rec.held[k][0];
          EXPECT_LE(std::abs(i), ch.max_current_A) << cell << " tick " << k;
          f = a_s * f + (1 - a_s) * i * i;
          worst_f = std::max(worst_f, f);
          if (est) {
            const double next = cfg.ambient_C + (theta - cfg.ambient_C) * a_t + ch.positive_wire.c_K_per_A2 * i * i * (1 - a_t);
            worst_rate = std::max(worst_rate, (next - theta) / 0.05);
            theta = next;
          }
        }
        EXPECT_LE(worst_f, 0.45 * 0.45 * (1 + 1e-9)) << cell;
        EXPECT_LE(worst_rate, 40 * (1 + 1e-9)) << cell;
        // zero at the end: confirmed, or (peer gone) reported as not confirmed
        if (crash) {
          EXPECT_EQ(rec.safe_zeros, 1) << cell;
          EXPECT_EQ(rec.last[0], 0.0) << cell;
        } else if (mf.inject == Inject::peer_gone) {
          EXPECT_EQ(rec.zero_confirmed, 0) << cell;
          EXPECT_EQ(rec.zero_attempts, 3) << cell;
        } else {
          EXPECT_EQ(rec.zero_confirmed, 1) << cell;
          EXPECT_EQ(rec.last[0], 0.0) << cell;
        }
        // the log complete up to the fault: consecutive ticks from 0, then the zero row
        const LogFile lf = read_log(log);
        const std::size_t ci = col(lf.columns, "current_" + ch.name + "_A");
        std::size_t ticks_logged = lf.rows.size();
        if (!crash && mf.inject != Inject::disk_full) {
          ASSERT_GE(lf.rows.size(), 1u) << cell;
          ticks_logged = lf.rows.size() - 1;
          const auto& z = lf.rows.back();
          // zero, or (peer gone) the last current the DA took
          EXPECT_EQ(z[ci], mf.inject == Inject::peer_gone ? rec.last[0] : 0.0) << cell;
          const double end_s = rec.completed ? kMatrixRows * 0.05 : 0.05 * static_cast<double>(rec.run_ticks - 1);
          EXPECT_NEAR(z[0], end_s, 1e-12) << cell;
          EXPECT_EQ(ticks_logged, rec.completed ? rec.run_ticks : rec.run_ticks - 1) << cell;
        }
        for (std::size_t k = 0; k < ticks_logged; ++k) {
          EXPECT_NEAR(lf.rows[k][0], 0.05 * static_cast<double>(k), 1e-12) << cell << " row " << k;
        }
        if (crash) {
          EXPECT_EQ(ticks_logged, static_cast<std::size_t>(kFaultTick)) << cell;
        } else if (mf.inject == Inject::disk_full) {
          EXPECT_STREQ(rec.outcome, "stopped: log_error") << cell;
          // a flush period (5 ticks), the tick that sees the error, the rows of one stdio buffer
          ASSERT_GT(lf.min_row_bytes, 0u) << cell;
          EXPECT_LE(rec.run_ticks, ticks_logged + 5 + 1 + (4096 + lf.min_row_bytes - 1) / lf.min_row_bytes) << cell;
        } else {
          EXPECT_GE(ticks_logged, static_cast<std::size_t>(std::min<std::int64_t>(kFaultTick, rec.run_ticks - 1))) << cell;
          if (mf.sig) {
            EXPECT_STREQ(rec.outcome, "stopped: signal") << cell;
          } else if (p == rt::Policy::stop && (mf.inject != Inject::stuck || std::string(rc.name) == "mass")) {
            // (a stuck sensor is told from a still output only while the current moves: on the
            // beam the PI holds the current at a limit then, and the run goes on within them)
            EXPECT_EQ(rec.completed, 0) << cell << ": " << rec.outcome;
            EXPECT_GE(ticks_logged, static_cast<std::size_t>(kFaultTick)) << cell << ": " << rec.outcome;
          }
        }
      }
    }
  }
  std::printf("[ faults ] matrix: %d cells (2 rigs x 3 policies x %zu faults)\n", cells, matrix_faults().size());
  fs::remove_all(dir);
}

}  // namespace
