// The real-time loop. Per tick, at absolute deadlines t0 + k/f_s:
//   read -> sensor checks -> schedule row k -> PI with anti-windup (3.6) -> sign routing (3.15)
//   -> hard clamp to the channel limit -> lumped temperature estimate (2.39) -> write -> log.
// Nothing in a tick allocates, locks or does I/O: rows and events go into a preallocated
// single-producer ring that a normal-priority thread drains into a LogSink and flushes every
// RunOptions::log_flush_s. Every way out of run() (end of schedule, a safety stop, a stop
// signal, a DAQ or log error, an exception) goes through one exit path: zero current written to
// every channel, checked and retried, its outcome logged (a zero_current event and a last row)
// and returned in the summary, then the log synced. Crash signals zero through the backend's
// signal-safe zero (install_stop_signals); what is and is not guaranteed: docs/runtime.md.
#pragma once

#include <smactl/runtime/clock.hpp>
#include <smactl/runtime/config.hpp>
#include <smactl/runtime/daq.hpp>
#include <smactl/runtime/schedule.hpp>

#include <csignal>
#include <cstdint>
#include <span>
#include <string>
#include <utility>
#include <vector>

namespace smactl::runtime {

enum class EventKind : std::uint8_t {
  current_limit,    ///< a command above the hard limit was clamped (always clamped)
  temperature,      ///< estimated wire temperature above safety.max_temperature_C
  sensor_range,     ///< reading outside the sensor's valid range
  sensor_stuck,     ///< reading unchanged while the current moved
  sensor_jump,      ///< reading changed by more than max_step in one tick
  tracking_error,   ///< |ref - meas| above the bound
  overrun,          ///< a tick started at least one period late (counted; acts past the count)
  daq_read_error,
  daq_write_error,
  signal,           ///< a stop signal: SIGINT, SIGTERM, SIGHUP, SIGQUIT, SIGPIPE
  log_overflow,     ///< the log ring was full in real time: rows lost (counted in the summary)
  schedule_clamped, ///< SchedulePolicy::clamp changed schedule rows (before the first tick)
  heating_rate,     ///< the command was limited to keep the estimated heating rate <= the limit
  sustained_current,  ///< the command was limited to keep the channel's sustained RMS <= the limit
  log_error,        ///< the log could not be written or flushed: the run stops
  zero_current,     ///< the exit path's zero write: its status and the attempts it took
};
const char* to_string(EventKind k);

struct Event {
  double time_s = 0;     ///< schedule time of the tick
  std::int64_t tick = 0;
  EventKind kind = EventKind::signal;
  int index = -1;        ///< output or channel (wire: 2*channel + (negative side))
  double value = 0, limit = 0;  ///< SI (A, C, m, rad, 1/m, us for overruns)
  Policy action = Policy::warn;
};
/// "time_s=1.25 tick=25 kind=temperature wire=pair_pos value_C=101.3 limit_C=100 action=stop"
std::string describe(const Event& e, const RuntimeConfig& cfg);

/// Receives the log: begin() before the loop, row()/event() on the log thread, end() after
/// the loop on every exit path. Never called from the loop thread during the loop.
class LogSink {
 public:
  virtual ~LogSink() = default;
  /// Before any row: column names and what the runtime adds to the metadata (realtime status).
  virtual void begin(const std::vector<std::string>& columns,
                     const std::vector<std::pair<std::string, std::string>>& metadata) = 0;
  virtual void row(std::span<const double> values) = 0;
  virtual void event(const std::string& text) = 0;  ///< one describe() line
  /// Hands what was written so far to the operating system (every RunOptions::log_flush_s, on
  /// the log thread); false when the log can no longer be written (the run then stops).
  virtual bool flush() { return true; }
  /// True when flush() reaches a file: in simulated time the loop then waits for each flush.
  virtual bool durable() const { return false; }
  virtual void end() = 0;  ///< flush and sync; called on every exit path
};

/// Tracking of the measured output against the reference, in file units.
struct TrackingSummary {
  std::string output;  ///< "q_mm"
  double rms = 0, max_abs = 0;
  std::size_t samples = 0;
};

struct RunSummary {
  bool completed = false;        ///< every schedule row was played
  std::string outcome;           ///< "completed" or "stopped: <event kind>"
  std::size_t ticks = 0, schedule_rows = 0;
  std::vector<TrackingSummary> tracking;
  std::size_t saturated_ticks = 0;  ///< ticks where a channel's command was clamped
  double saturated_s = 0;
  double late_p50_us = 0, late_p99_us = 0, late_max_us = 0;
  int overruns = 0;
  double max_estimated_temperature_C = 0;
  std::size_t events = 0, log_rows = 0, log_rows_lost = 0;
  std::vector<ClampedRange> clamped;
  bool realtime_requested = false, realtime_granted = false;
  std::vector<std::string> warnings;  ///< e.g. SCHED_FIFO not permitted: print them
  int signal = 0;                 ///< the stop signal that ended the run, 0 if none
  /// The exit path's zero write: confirmed by the DAQ (ok) within `zero_attempts` calls of
  /// stop(); when not, `zero_error` is the backend's last message.
  bool zero_confirmed = false;
  int zero_attempts = 0;
  std::string zero_error;
  bool log_failed = false;        ///< a write or flush of the log failed (the run was stopped)
  /// The log's last row is the exit path's zero current, after the last tick (analyses of the
  /// schedule's ticks leave it out).
  bool zero_row = false;
};

struct RunOptions {
  bool realtime = false;          ///< SCHED_FIFO (priority 80) and mlockall, warn if refused
  std::size_t ring_records = 8192;  ///< log ring capacity (rows + events)
  /// Set asynchronously (signal handler) to stop the run; nullptr: the process-wide flag that
  /// install_stop_signals() handlers set.
  const volatile std::sig_atomic_t* stop_flag = nullptr;
  /// Called on the loop thread right before the first tick and after the last (tests count
  /// allocations between them).
  void (*on_loop_enter)() = nullptr;
  void (*on_loop_exit)() = nullptr;
  /// Test hook, called on the loop thread after read(): may stall the tick.
  void (*after_read)(std::int64_t tick) = nullptr;
  /// The log is flushed (LogSink::flush) every this many seconds of schedule time and, should
  /// the loop stall, of wall time: what a crash or SIGKILL can lose (docs/runtime.md). In
  /// simulated time the loop waits for each flush, so that runs stay reproducible.
  double log_flush_s = 0.1;
  /// stop() calls on the exit path before the zero is reported as not confirmed.
  int zero_attempts = 3;
};

/// Stop signals SIGINT, SIGTERM, SIGHUP, SIGQUIT, SIGPIPE set the process-wide stop flag: the
/// loop ends at its next tick through the exit path. A second stop signal (SIGPIPE aside) while
/// the first is pending, and the crash signals SIGABRT, SIGSEGV, SIGBUS, SIGFPE, SIGILL, zero
/// the outputs at once through the running DAQ's signal_safe_zero(), ask the log thread to
/// drain and sync the log (waiting at most 0.3 s), and end the process with the signal's
/// default action. Only async-signal-safe calls happen in the handlers.
void install_stop_signals();
volatile std::sig_atomic_t* process_stop_flag();

/// Plays a validated schedule (validate_schedule first; run() calls it) through an opened DAQ.
/// The DAQ must be in the open state; run() configures, starts, stops it (zero current) but
/// does not close it. Throws ScheduleError before the first tick, std::runtime_error when the
/// DAQ cannot be configured or started (with its message).
RunSummary run(const RuntimeConfig& cfg, ScheduleData schedule, Daq& daq, Clock& clock,
               LogSink& sink, const RunOptions& options = {});

/// Column names of the log for a configuration and a DAQ's diagnostics, in order:
/// time_s, ref_*, meas_*, u_ol_*_A2, u_fb_*_A2, current_*_A, late_us, <diagnostics>,
/// est_temperature_<wire>_C.
std::vector<std::string> log_columns(const RuntimeConfig& cfg,
                                     const std::vector<std::string>& diagnostics);

}  // namespace smactl::runtime
