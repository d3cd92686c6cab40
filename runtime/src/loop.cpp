#include <smactl/runtime/loop.hpp>
#include <smactl/runtime/pi.hpp>
#include <smactl/runtime/ring.hpp>

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <limits>
#include <stdexcept>
#include <thread>

namespace smactl::runtime {

const char* to_string(EventKind k) {
  switch (k) {
    case EventKind::current_limit: return "current_limit";
    case EventKind::temperature: return "temperature";
    case EventKind::sensor_range: return "sensor_range";
    case EventKind::sensor_stuck: return "sensor_stuck";
    case EventKind::sensor_jump: return "sensor_jump";
    case EventKind::tracking_error: return "tracking_error";
    case EventKind::overrun: return "overrun";
    case EventKind::daq_read_error: return "daq_read_error";
    case EventKind::daq_write_error: return "daq_write_error";
    case EventKind::signal: return "signal";
    case EventKind::log_overflow: return "log_overflow";
    case EventKind::schedule_clamped: return "schedule_clamped";
    case EventKind::heating_rate: return "heating_rate";
    case EventKind::sustained_current: return "sustained_current";
    case EventKind::log_error: return "log_error";
    case EventKind::zero_current: return "zero_current";
  }
  return "?";
}

namespace {

constexpr int kEventKinds = 16;

std::string wire_name(const RuntimeConfig& cfg, int wire) {
  const ChannelConfig& ch = cfg.channels[static_cast<std::size_t>(wire / 2)];
  if (!ch.is_signed) return ch.name;
  return ch.name + (wire % 2 == 0 ? "_pos" : "_neg");
}

bool wire_estimated(const RuntimeConfig& cfg, int wire) {
  const ChannelConfig& ch = cfg.channels[static_cast<std::size_t>(wire / 2)];
  if (wire % 2 == 1 && !ch.is_signed) return false;
  const WireThermal& w = wire % 2 == 0 ? ch.positive_wire : ch.negative_wire;
  return w.tau_s > 0 && w.c_K_per_A2 > 0;
}

volatile std::sig_atomic_t g_stop = 0;

// What the signal handlers may touch: lock-free atomics only.
std::atomic<Daq*> g_armed{nullptr};       ///< the DAQ of the running loop, for signal_safe_zero()
std::atomic<int> g_flush_request{0};      ///< handler -> log thread: drain and sync the log now
std::atomic<int> g_flush_done{0};         ///< log thread -> handler: done
static_assert(std::atomic<Daq*>::is_always_lock_free && std::atomic<int>::is_always_lock_free);

constexpr int kStopSignals[] = {SIGINT, SIGTERM, SIGHUP, SIGQUIT, SIGPIPE};
constexpr int kCrashSignals[] = {SIGABRT, SIGSEGV, SIGBUS, SIGFPE, SIGILL};

void say(const char* text) {  // write(2) only: async-signal-safe
  std::size_t n = 0;
  while (text[n]) ++n;
  const ssize_t r = ::write(2, text, n);
  (void)r;
}

void say_signal(int sig) {
  char b[4] = {static_cast<char>('0' + sig / 10 % 10), static_cast<char>('0' + sig % 10), 0, 0};
  say(sig >= 10 ? b : b + 1);
}

/// The signal path of the exit path: zero through the backend's signal-safe call, then let the
/// log thread drain and sync what the loop logged (bounded wait), then the default action.
void end_by_signal(int sig) {
  Daq* d = g_armed.exchange(nullptr);
  const bool zeroed = d && d->signal_safe_zero();
  if (d) {
    g_flush_request.store(1);
    for (int i = 0; i < 300 && !g_flush_done.load(); ++i) {
      timespec ts{0, 1'000'000};
      nanosleep(&ts, nullptr);
    }
  }
  say("smactl: signal ");
  say_signal(sig);
  if (!d) {
    say(": no run active\n");
  } else if (zeroed) {
    say(": zero current sent by the DAQ's signal-safe path (not confirmed); log synced up to the last tick\n");
  } else {
    say(": this DAQ has no signal-safe zero: the outputs hold their last current until the rig's own "
        "watchdog zeroes them (docs/runtime.md)\n");
  }
  struct sigaction sa {};
  sa.sa_handler = SIG_DFL;
  sigemptyset(&sa.sa_mask);
  sigaction(sig, &sa, nullptr);
  raise(sig);  // pending until the handler returns (the signal is blocked in it), then default
}

extern "C" void on_stop_signal(int sig) {
  // a second stop signal while the loop has not yet ended (stuck in a call?): end now
  if (g_stop != 0 && sig != SIGPIPE) {
    end_by_signal(sig);
    return;
  }
  if (g_stop == 0) g_stop = sig;
}

extern "C" void on_crash_signal(int sig) { end_by_signal(sig); }

}  // namespace

void install_stop_signals() {
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART: blocking calls return EINTR
  for (int sig : kStopSignals) sigaction(sig, &sa, nullptr);
  // crash handlers on their own stack (a stack overflow is a SIGSEGV too), for this thread
  static char alt_stack[64 * 1024];
  stack_t st{};
  st.ss_sp = alt_stack;
  st.ss_size = sizeof alt_stack;
  sigaltstack(&st, nullptr);
  struct sigaction crash {};
  crash.sa_handler = on_crash_signal;
  sigemptyset(&crash.sa_mask);
  crash.sa_flags = SA_ONSTACK;
  for (int sig : kCrashSignals) sigaction(sig, &crash, nullptr);
}

volatile std::sig_atomic_t* process_stop_flag() { return &g_stop; }

std::string describe(const Event& e, const RuntimeConfig& cfg) {
  auto num = [](double v) {
    char b[40];
    std::snprintf(b, sizeof b, "%.9g", v);
    return std::string(b);
  };
  std::string s = "time_s=" + num(e.time_s) + " tick=" + std::to_string(e.tick) + " kind=" + to_string(e.kind);
  const auto out_unit = [&](int o, double v, const char* what) {
    const OutputConfig& oc = cfg.outputs[static_cast<std::size_t>(o)];
    return std::string(" ") + what + "_" + oc.file_unit + "=" + num(v * oc.file_per_si);
  };
  switch (e.kind) {
    case EventKind::current_limit:
    case EventKind::schedule_clamped:
      s += " channel=" + cfg.channels[static_cast<std::size_t>(e.index)].name + " value_A=" + num(e.value) +
           " limit_A=" + num(e.limit);
      break;
    case EventKind::temperature:
      s += " wire=" + wire_name(cfg, e.index) + " value_C=" + num(e.value) + " limit_C=" + num(e.limit);
      break;
    case EventKind::heating_rate:
      s += " wire=" + wire_name(cfg, e.index) + " value_K_per_s=" + num(e.value) + " limit_K_per_s=" + num(e.limit);
      break;
    case EventKind::sustained_current:
      s += " channel=" + cfg.channels[static_cast<std::size_t>(e.index)].name + " value_A=" + num(e.value) +
           " limit_A=" + num(e.limit);
      break;
    case EventKind::sensor_range:
    case EventKind::sensor_jump:
    case EventKind::tracking_error:
      s += " output=" + cfg.outputs[static_cast<std::size_t>(e.index)].name + out_unit(e.index, e.value, "value") +
           out_unit(e.index, e.limit, "limit");
      break;
    case EventKind::sensor_stuck:
      s += " output=" + cfg.outputs[static_cast<std::size_t>(e.index)].name + " ticks=" + num(e.value) +
           " current_change_A=" + num(e.limit);
      break;
    case EventKind::overrun:
      s += " late_us=" + num(e.value) + " count=" + num(e.limit);
      break;
    case EventKind::daq_read_error:
    case EventKind::daq_write_error:
      s += " status=" + std::string(to_string(static_cast<DaqStatus>(static_cast<int>(e.value))));
      break;
    case EventKind::signal:
      s += " signal=" + num(e.value);
      break;
    case EventKind::log_overflow:
      s += " rows_lost=" + num(e.value);
      break;
    case EventKind::log_error:
      break;
    case EventKind::zero_current:
      s += " status=" + std::string(to_string(static_cast<DaqStatus>(static_cast<int>(e.limit)))) +
           " attempts=" + num(e.value);
      break;
  }
  s += std::string(" action=") + to_string(e.action);
  return s;
}

std::vector<std::string> log_columns(const RuntimeConfig& cfg, const std::vector<std::string>& diagnostics) {
  std::vector<std::string> c = {"time_s"};
  for (const OutputConfig& o : cfg.outputs) c.push_back("ref_" + o.name + "_" + o.file_unit);
  for (const OutputConfig& o : cfg.outputs) c.push_back("meas_" + o.name + "_" + o.file_unit);
  for (const ChannelConfig& ch : cfg.channels) c.push_back("u_ol_" + ch.name + "_A2");
  for (const ChannelConfig& ch : cfg.channels) c.push_back("u_fb_" + ch.name + "_A2");
  for (const ChannelConfig& ch : cfg.channels) c.push_back("current_" + ch.name + "_A");
  c.push_back("late_us");
  c.insert(c.end(), diagnostics.begin(), diagnostics.end());
  for (int w = 0; w < 2 * static_cast<int>(cfg.channels.size()); ++w) {
    if (wire_estimated(cfg, w)) c.push_back("est_temperature_" + wire_name(cfg, w) + "_C");
  }
  return c;
}

namespace {

/// What the loop and the log thread share besides the ring.
struct LogLink {
  std::atomic<bool> failed{false};        ///< a write or a flush of the log failed
  std::atomic<std::int64_t> flushed{0};   ///< flush markers the log thread has flushed
};

constexpr double kRowRecord = 0, kEventRecord = 1, kFlushRecord = 2;  ///< record_[0]

/// All state of one run, allocated before the first tick.
class Runner {
 public:
  Runner(const RuntimeConfig& cfg, const ScheduleData& s, Daq& daq, Clock& clock, const RunOptions& o,
         LogLink& link, bool wait_for_flush)
      : cfg_(cfg), s_(s), daq_(daq), clock_(clock), opt_(o), link_(link), wait_for_flush_(wait_for_flush),
        n_out_(cfg.outputs.size()), n_ch_(cfg.channels.size()),
        diag_names_(daq.diagnostic_names()),
        columns_(log_columns(cfg, diag_names_)),
        width_(std::max<std::size_t>(columns_.size() + 1, 8)),
        ring_(std::max<std::size_t>(o.ring_records, 16), width_) {
    y_.assign(n_out_, 0);
    y_good_.assign(n_out_, 0);
    y_last_read_.assign(n_out_, std::nan(""));
    ref_.assign(n_out_, 0);
    diag_.assign(diag_names_.size(), 0);
    u_ol_.assign(n_ch_, 0);
    u_fb_.assign(n_ch_, 0);
    cmd_.assign(n_ch_, 0);
    cmd_prev_.assign(n_ch_, 0);
    written_.assign(n_ch_, 0);
    held_.assign(n_ch_, 0);
    record_.assign(width_, 0);
    theta_.assign(2 * n_ch_, cfg.ambient_C);
    sustained_A2_.assign(n_ch_, 0.0);
    sustained_decay_ = std::exp(-cfg.sample_period_s() / cfg.safety.sustained_window_s);
    est_.assign(2 * n_ch_, 0);
    for (std::size_t w = 0; w < 2 * n_ch_; ++w) est_[w] = wire_estimated(cfg, static_cast<int>(w));
    stuck_count_.assign(n_out_, 0);
    stuck_lo_.assign(n_out_, 0);
    stuck_hi_.assign(n_out_, 0);
    sq_.assign(n_out_, 0);
    mx_.assign(n_out_, 0);
    nt_.assign(n_out_, 0);
    stride_ = std::max<std::size_t>({n_out_, 2 * n_ch_, 1});
    active_.assign(kEventKinds * stride_, 0);
    late_us_.assign(s.rows(), 0.0f);
    const double dt = cfg.sample_period_s();
    period_ns_ = static_cast<std::int64_t>(std::llround(dt * 1e9));
    for (const ChannelConfig& c : cfg.channels) {
      PiConfig p;
      p.kp = c.kp;
      p.ti_s = c.ti_s;
      p.output_sign = c.output_sign;
      p.u_max_A2 = c.max_current_A * c.max_current_A;
      p.u_min_A2 = c.is_signed ? -p.u_max_A2 : 0.0;
      p.dt_s = dt;
      pi_.emplace_back(p);
    }
    for (std::size_t w = 0; w < 2 * n_ch_; ++w) {
      const ChannelConfig& c = cfg.channels[w / 2];
      const WireThermal& th = w % 2 == 0 ? c.positive_wire : c.negative_wire;
      decay_.push_back(th.tau_s > 0 ? std::exp(-dt / th.tau_s) : 0.0);  // exact ZOH of 2.39
    }
    stop_flag_ = o.stop_flag ? o.stop_flag : process_stop_flag();
    next_flush_s_ = (s.rows() ? s.time_s[0] : 0.0) + o.log_flush_s;
  }

  const std::vector<std::string>& columns() const { return columns_; }
  SpscRing<double>& ring() { return ring_; }
  std::size_t width() const { return width_; }

  /// The largest u = I^2 on wire w whose estimated temperature rises by at most
  /// max_heating_rate * dt this period (2.39 under ZOH); infinite without an estimate or limit.
  double rate_room_A2(std::size_t w) const {
    const double r = cfg_.safety.max_heating_rate_K_per_s;
    if (!est_[w] || !std::isfinite(r)) return std::numeric_limits<double>::infinity();
    const ChannelConfig& ch = cfg_.channels[w / 2];
    const WireThermal& th = w % 2 == 0 ? ch.positive_wire : ch.negative_wire;
    const double a = decay_[w], amb = cfg_.ambient_C, dt = cfg_.sample_period_s();
    return std::max(0.0, (theta_[w] + r * dt - amb - (theta_[w] - amb) * a) / (th.c_K_per_A2 * (1 - a)));
  }
  /// The largest u = I^2 of channel c this period that keeps its sustained RMS within the limit.
  double sustained_room_A2(std::size_t c) const {
    const double lim = cfg_.safety.max_sustained_current_A;
    if (!std::isfinite(lim)) return std::numeric_limits<double>::infinity();
    const double a = sustained_decay_;
    return std::max(0.0, (lim * lim - a * sustained_A2_[c]) / (1 - a));
  }
  /// The sustained RMS (A) channel c reaches this period with u = I^2.
  double sustained_A(std::size_t c, double u_A2) const {
    return std::sqrt(std::max(0.0, sustained_decay_ * sustained_A2_[c] + (1 - sustained_decay_) * u_A2));
  }
  /// The estimated heating rate (K/s) of wire w this period with u = I^2.
  double heating_rate_K_per_s(std::size_t w, double u_A2) const {
    const ChannelConfig& ch = cfg_.channels[w / 2];
    const WireThermal& th = w % 2 == 0 ? ch.positive_wire : ch.negative_wire;
    const double a = decay_[w], amb = cfg_.ambient_C;
    const double next = amb + (theta_[w] - amb) * a + th.c_K_per_A2 * u_A2 * (1 - a);
    return (next - theta_[w]) / cfg_.sample_period_s();
  }

  /// Pushes an event record (loop thread).
  void emit(EventKind kind, int index, double value, double limit, Policy action) {
    ++summary_.events;
    record_[0] = kEventRecord;
    record_[1] = tick_time_;
    record_[2] = static_cast<double>(tick_);
    record_[3] = static_cast<double>(static_cast<int>(kind));
    record_[4] = index;
    record_[5] = value;
    record_[6] = limit;
    record_[7] = static_cast<double>(static_cast<int>(action));
    push();
  }

  /// A heating_rate event while wire w asks for more (u = I^2) than its rate allows below I_max^2.
  void heating_rate_event(std::size_t w, double wanted_A2, double u_abs_A2) {
    const double bound = std::min(u_abs_A2, rate_room_A2(w));
    const bool limited = est_[w] && bound < u_abs_A2 && wanted_A2 > bound * (1 + 1e-9);
    condition(EventKind::heating_rate, static_cast<int>(w), limited, limited ? heating_rate_K_per_s(w, wanted_A2) : 0.0,
              cfg_.safety.max_heating_rate_K_per_s, Policy::warn);
  }
  /// A sustained_current event while channel c asks for more (u = I^2) than its sustained room.
  void sustained_event(std::size_t c, double wanted_A2) {
    const double lim = cfg_.safety.max_sustained_current_A;
    const bool limited = std::isfinite(lim) && wanted_A2 > sustained_room_A2(c) * (1 + 1e-9);
    condition(EventKind::sustained_current, static_cast<int>(c), limited, limited ? sustained_A(c, wanted_A2) : 0.0,
              lim, Policy::warn);
  }
  /// A condition that lasts: an event when it starts (not every tick). Returns its policy
  /// effect: sets hold_ / stopping_.
  void condition(EventKind kind, int index, bool on, double value, double limit, Policy p) {
    std::uint8_t& a = active_[static_cast<std::size_t>(kind) * stride_ + static_cast<std::size_t>(std::max(index, 0))];
    if (!on) {
      a = 0;
      return;
    }
    if (!a) emit(kind, index, value, limit, p);
    a = 1;
    if (p == Policy::hold) hold_ = true;
    if (p == Policy::stop) {
      stopping_ = true;
      stop_kind_ = kind;
    }
  }

  /// Asks the log thread to flush what it has; in simulated time waits until it has (so that a
  /// failing log stops the run at the same tick every time).
  void flush_marker() {
    record_[0] = kFlushRecord;
    if (!clock_.simulated()) {
      if (ring_.try_push(record_)) ++markers_;  // a full ring: the log thread flushes on its clock
      return;
    }
    push();
    ++markers_;
    if (!wait_for_flush_) return;
    while (link_.flushed.load(std::memory_order_acquire) < markers_ && !link_.failed.load(std::memory_order_acquire)) {
      std::this_thread::sleep_for(std::chrono::microseconds(20));
    }
  }

  void push() {
    if (clock_.simulated()) {
      while (!ring_.try_push(record_)) std::this_thread::sleep_for(std::chrono::microseconds(50));
      return;
    }
    if (!ring_.try_push(record_)) ++summary_.log_rows_lost;
  }

  void pre_run_events(const std::vector<ClampedRange>& clamped) {
    for (const ClampedRange& c : clamped) {
      tick_ = static_cast<std::int64_t>(c.first_row);
      tick_time_ = s_.time_s[c.first_row];
      const double lim = cfg_.channels[static_cast<std::size_t>(c.channel)].max_current_A;
      emit(EventKind::schedule_clamped, c.channel, c.worst_A, c.worst_A < 0 ? -lim : lim, Policy::warn);
    }
  }

  /// One tick; false when the run must end now (the caller writes zero current).
  bool tick(std::size_t k) {
    tick_ = static_cast<std::int64_t>(k);
    tick_time_ = s_.time_s[k];
    hold_ = false;
    const SafetyConfig& sf = cfg_.safety;
    clock_.sleep_until_ns(t0_ns_ + static_cast<std::int64_t>(k) * period_ns_);
    const std::int64_t late_ns = clock_.now_ns() - (t0_ns_ + static_cast<std::int64_t>(k) * period_ns_);
    late_us_[k] = static_cast<float>(late_ns * 1e-3);
    ++summary_.ticks;
    if (*stop_flag_) {
      summary_.signal = *stop_flag_;
      emit(EventKind::signal, -1, *stop_flag_, 0, Policy::stop);
      stop_kind_ = EventKind::signal;
      return false;
    }
    if (link_.failed.load(std::memory_order_acquire)) {
      summary_.log_failed = true;
      emit(EventKind::log_error, -1, 0, 0, Policy::stop);
      stop_kind_ = EventKind::log_error;
      return false;
    }
    // a write that failed last tick: the DA still holds held_; under hold the PI stays frozen
    if (write_failed_ && sf.daq_error == Policy::hold) hold_ = true;
    if (late_ns >= period_ns_) {
      ++summary_.overruns;
      const bool beyond = summary_.overruns > sf.max_overruns;
      if (summary_.overruns <= 20 || beyond) {
        const Policy p = beyond && sf.overrun == Policy::stop ? Policy::stop : Policy::warn;
        if (!beyond || !overrun_reported_) emit(EventKind::overrun, -1, late_ns * 1e-3, summary_.overruns, p);
        if (beyond) overrun_reported_ = true;
        if (p == Policy::stop) {
          stop_kind_ = EventKind::overrun;
          return false;
        }
      }
    }

    // read and check the sensors
    const DaqStatus rs = daq_.read(y_);
    if (opt_.after_read) opt_.after_read(tick_);
    condition(EventKind::daq_read_error, 0, rs != DaqStatus::ok, static_cast<int>(rs), 0, sf.daq_error);
    if (rs != DaqStatus::ok) std::copy(y_good_.begin(), y_good_.end(), y_.begin());  // log the last good
    if (rs == DaqStatus::ok) {
      if (!diag_.empty()) daq_.diagnostics(diag_);
      bool sensor_hold = false;
      for (std::size_t o = 0; o < n_out_; ++o) {
        const OutputConfig& oc = cfg_.outputs[o];
        const double v = y_[o];
        // +-inf is out of range even where the rig sets no range (the default bounds are +-inf)
        const bool out_of_range = !std::isfinite(v) || !(v >= oc.min_si && v <= oc.max_si);
        condition(EventKind::sensor_range, static_cast<int>(o), out_of_range, v,
                  v < oc.min_si || v == -std::numeric_limits<double>::infinity() ? oc.min_si : oc.max_si,
                  sf.sensor_range);
        const double prev = y_last_read_[o];
        const bool jump = !std::isnan(prev) && std::abs(v - prev) > oc.max_step_si;
        condition(EventKind::sensor_jump, static_cast<int>(o), jump, v - prev, oc.max_step_si, sf.sensor_jump);
        // stuck: bit-identical readings while the current driving this output moved
        double drive = 0;
        for (std::size_t c = 0; c < n_ch_; ++c) {
          if (cfg_.channels[c].output == static_cast<int>(o)) drive += std::abs(cmd_prev_[c]);
        }
        if (!std::isnan(prev) && v == prev) {
          ++stuck_count_[o];
          stuck_lo_[o] = std::min(stuck_lo_[o], drive);
          stuck_hi_[o] = std::max(stuck_hi_[o], drive);
        } else {
          stuck_count_[o] = 1;
          stuck_lo_[o] = stuck_hi_[o] = drive;
        }
        const double moved = stuck_hi_[o] - stuck_lo_[o];
        condition(EventKind::sensor_stuck, static_cast<int>(o),
                  stuck_count_[o] >= sf.stuck_ticks && moved >= sf.stuck_min_change_A, stuck_count_[o], moved,
                  sf.sensor_stuck);
        if (std::isfinite(v)) y_last_read_[o] = v;
        if (out_of_range || jump) sensor_hold = true;
      }
      if (!sensor_hold && !hold_) std::copy(y_.begin(), y_.end(), y_good_.begin());
    }
    if (stopping_) return false;

    // the schedule row and the reference checks
    for (std::size_t o = 0; o < n_out_; ++o) {
      ref_[o] = s_.ref_si[o][k];
      const double e = ref_[o] - y_good_[o];
      const double bound = cfg_.outputs[o].max_tracking_error_si;
      condition(EventKind::tracking_error, static_cast<int>(o), !std::isnan(ref_[o]) && std::abs(e) > bound, e,
                bound, sf.tracking);
    }
    if (stopping_) return false;

    // control: PI with anti-windup on u = I^2 (3.6), then I = sign(u) sqrt|u| (3.15)
    bool saturated = false;
    for (std::size_t c = 0; c < n_ch_; ++c) {
      const ChannelConfig& ch = cfg_.channels[c];
      u_ol_[c] = cfg_.mode == ControllerMode::pi ? 0.0 : input_from_current(s_.current_A[c][k]);
      // this sample's limits: I_max, and the heating rate through the estimate (2.39 under ZOH)
      const double u_abs = ch.max_current_A * ch.max_current_A;
      const double sus_room = sustained_room_A2(c);
      const double room_pos = std::min(rate_room_A2(2 * c), sus_room);
      const double room_neg = ch.is_signed ? std::min(rate_room_A2(2 * c + 1), sus_room) : 0.0;
      double hi = std::min(u_abs, da_level_below(room_pos, ch.da_resolution_A));
      double lo = ch.is_signed ? -std::min(u_abs, da_level_below(room_neg, ch.da_resolution_A)) : 0.0;
      const double u_held = input_from_current(held_[c]);
      if (write_failed_ && (u_held > room_pos * (1 + 1e-9) || -u_held > room_neg * (1 + 1e-9))) {
        // the DA did not take the last write and may not take this one: what it holds would
        // break the sustained or the heating-rate limit next period, which no policy allows
        const std::size_t w = u_held >= 0 ? 2 * c : 2 * c + 1;
        const bool sustained = std::abs(u_held) > sus_room * (1 + 1e-9);
        if (sustained) {
          emit(EventKind::sustained_current, static_cast<int>(c), sustained_A(c, std::abs(u_held)),
               cfg_.safety.max_sustained_current_A, Policy::stop);
        } else {
          emit(EventKind::heating_rate, static_cast<int>(w), heating_rate_K_per_s(w, std::abs(u_held)),
               cfg_.safety.max_heating_rate_K_per_s, Policy::stop);
        }
        stopping_ = true;
        stop_kind_ = sustained ? EventKind::sustained_current : EventKind::heating_rate;
      }
      if (hold_) {
        // what the DA holds, again, within this tick's limits; the PI stays frozen
        heating_rate_event(2 * c, u_held, u_abs);
        if (ch.is_signed) heating_rate_event(2 * c + 1, -u_held, u_abs);
        sustained_event(c, std::abs(u_held));
        cmd_[c] = current_from_input(std::clamp(u_held, lo, hi));
        continue;
      }
      double u = 0, wanted = 0;
      if (cfg_.mode == ControllerMode::open_loop) {
        wanted = u_ol_[c];
        u = std::clamp(u_ol_[c], lo, hi);
        saturated |= u != u_ol_[c];
        u_fb_[c] = 0;
      } else if (ch.partner >= 0) {
        // per-wire amplifiers of a pair: one PI on the signed input (wire 1 positive, as 3.15),
        // its feedback first takes current from the wire that works against it, then adds to the
        // other; with one wire heated by the schedule that is the signed pair's I = sign(u) sqrt|u|
        const std::size_t p = static_cast<std::size_t>(ch.partner);
        if (p < c) continue;  // done with its partner
        const ChannelConfig& other = cfg_.channels[p];
        u_ol_[p] = cfg_.mode == ControllerMode::pi ? 0.0 : input_from_current(s_.current_A[p][k]);
        const double hi2 = std::min(other.max_current_A * other.max_current_A,
                                    da_level_below(std::min(rate_room_A2(2 * p), sustained_room_A2(p)), other.da_resolution_A));
        // the schedule's inputs as they are (not yet clamped), as the signed pair's u_ol + u_fb
        const double u1_ol = u_ol_[c], u2_ol = u_ol_[p];
        const std::size_t out = static_cast<std::size_t>(ch.output);
        const double pi_ref = s_.pi_follows_plan ? s_.plan_si[out][k] : ref_[out];
        const double fb = pi_[c].update(pi_ref, y_good_[out], 0.0, -(hi2 - u2_ol + u1_ol), hi - u1_ol + u2_ol);
        double a1 = u1_ol, a2 = u2_ol;  // what each wire is asked for, before its limits
        if (fb >= 0) {
          const double d = std::min(fb, u2_ol);
          a2 -= d;
          a1 += fb - d;
        } else {
          const double d = std::min(-fb, u1_ol);
          a1 -= d;
          a2 += -fb - d;
        }
        const double u1 = std::clamp(a1, 0.0, hi), u2 = std::clamp(a2, 0.0, hi2);
        saturated |= pi_[c].saturated() || u1 != a1 || u2 != a2;
        u_fb_[c] = a1 - u1_ol;
        u_fb_[p] = a2 - u2_ol;
        heating_rate_event(2 * c, a1, u_abs);
        heating_rate_event(2 * p, a2, other.max_current_A * other.max_current_A);
        sustained_event(c, a1);
        sustained_event(p, a2);
        cmd_[c] = current_from_input(u1);
        cmd_[p] = current_from_input(u2);
        continue;
      } else {
        const std::size_t out = static_cast<std::size_t>(ch.output);
        const double pi_ref = s_.pi_follows_plan ? s_.plan_si[out][k] : ref_[out];
        u = pi_[c].update(pi_ref, y_good_[out], u_ol_[c], lo, hi);
        u_fb_[c] = pi_[c].feedback_A2();
        wanted = u_ol_[c] + u_fb_[c];
        saturated |= pi_[c].saturated();
      }
      heating_rate_event(2 * c, wanted, u_abs);
      if (ch.is_signed) heating_rate_event(2 * c + 1, -wanted, u_abs);
      sustained_event(c, std::abs(wanted));
      cmd_[c] = current_from_input(u);
    }
    if (stopping_) return false;
    // hard clamp: the last line, whatever came before
    for (std::size_t c = 0; c < n_ch_; ++c) {
      const ChannelConfig& ch = cfg_.channels[c];
      const double hi = ch.max_current_A, lo = ch.is_signed ? -hi : 0.0;
      const bool over = !(cmd_[c] >= lo && cmd_[c] <= hi);
      condition(EventKind::current_limit, static_cast<int>(c), over, cmd_[c], cmd_[c] < lo ? lo : hi, Policy::warn);
      if (over) cmd_[c] = std::isnan(cmd_[c]) ? 0.0 : std::clamp(cmd_[c], lo, hi);
    }
    // temperature check one period ahead with this command (2.39, exact under ZOH)
    for (std::size_t w = 0; w < 2 * n_ch_; ++w) {
      if (!est_[w]) continue;
      const std::size_t c = w / 2;
      const ChannelConfig& ch = cfg_.channels[c];
      const WireThermal& th = w % 2 == 0 ? ch.positive_wire : ch.negative_wire;
      const double sign = w % 2 == 0 ? 1.0 : -1.0;
      const double a = decay_[w], amb = cfg_.ambient_C;
      const double next = amb + (theta_[w] - amb) * a + th.c_K_per_A2 * wire_A2(sign, cmd_[c]) * (1 - a);
      const bool hot = next > sf.max_temperature_C;
      condition(EventKind::temperature, static_cast<int>(w), hot, next, sf.max_temperature_C, sf.temperature);
      if (hot && sf.temperature == Policy::hold) {
        // hold at the limit: the largest current that keeps the estimate there
        const double room = (sf.max_temperature_C - amb - (theta_[w] - amb) * a) / (th.c_K_per_A2 * (1 - a));
        cmd_[c] = sign * std::sqrt(std::max(room, 0.0));
      }
    }
    if (stopping_) return false;

    const DaqStatus ws = daq_.write(cmd_, written_);
    write_failed_ = ws != DaqStatus::ok;
    if (!write_failed_) std::copy(written_.begin(), written_.end(), held_.begin());
    // the estimate and the sustained filter (models::Limits; the NLP's s_k) advance with what
    // the DA holds this period: the written (quantised) current, or the old one if the write failed
    for (std::size_t w = 0; w < 2 * n_ch_; ++w) {
      if (!est_[w]) continue;
      const std::size_t c = w / 2;
      const ChannelConfig& ch = cfg_.channels[c];
      const WireThermal& th = w % 2 == 0 ? ch.positive_wire : ch.negative_wire;
      const double a = decay_[w], amb = cfg_.ambient_C;
      theta_[w] = amb + (theta_[w] - amb) * a + th.c_K_per_A2 * wire_A2(w % 2 == 0 ? 1.0 : -1.0, held_[c]) * (1 - a);
      summary_.max_estimated_temperature_C = std::max(summary_.max_estimated_temperature_C, theta_[w]);
    }
    for (std::size_t c = 0; c < n_ch_; ++c) {
      sustained_A2_[c] = sustained_decay_ * sustained_A2_[c] + (1 - sustained_decay_) * held_[c] * held_[c];
    }
    condition(EventKind::daq_write_error, 0, write_failed_, static_cast<int>(ws), 0, sf.daq_error);
    if (stopping_) return false;
    if (saturated) ++summary_.saturated_ticks;

    // log row: time, ref, meas (file units), u_ol, u_fb, current written, lateness, diagnostics,
    // estimated temperatures
    std::size_t i = 0;
    record_[i++] = kRowRecord;
    record_[i++] = s_.time_s[k];
    for (std::size_t o = 0; o < n_out_; ++o) record_[i++] = ref_[o] * cfg_.outputs[o].file_per_si;
    for (std::size_t o = 0; o < n_out_; ++o) record_[i++] = y_[o] * cfg_.outputs[o].file_per_si;
    for (std::size_t c = 0; c < n_ch_; ++c) record_[i++] = u_ol_[c];
    for (std::size_t c = 0; c < n_ch_; ++c) record_[i++] = u_fb_[c];
    for (std::size_t c = 0; c < n_ch_; ++c) record_[i++] = held_[c];
    record_[i++] = late_us_[k];
    for (double d : diag_) record_[i++] = d;
    for (std::size_t w = 0; w < 2 * n_ch_; ++w) {
      if (est_[w]) record_[i++] = theta_[w];
    }
    push();
    ++summary_.log_rows;
    if (s_.time_s[k] >= next_flush_s_ - 1e-9) {
      flush_marker();
      next_flush_s_ = s_.time_s[k] + opt_.log_flush_s;
    }

    for (std::size_t o = 0; o < n_out_; ++o) {
      if (std::isnan(ref_[o])) continue;
      const double e = (ref_[o] - y_[o]) * cfg_.outputs[o].file_per_si;
      sq_[o] += e * e;
      mx_[o] = std::max(mx_[o], std::abs(e));
      ++nt_[o];
    }
    std::copy(cmd_.begin(), cmd_.end(), cmd_prev_.begin());
    return true;
  }

  /// The largest u = I^2 at or below u_A2 whose current is a level of a DA with step q_A (0:
  /// exact): a command at a limit the DA then rounds to nearest cannot round above the limit.
  static double da_level_below(double u_A2, double q_A) {
    if (!(q_A > 0) || !std::isfinite(u_A2)) return u_A2;
    const double i = q_A * std::floor(std::sqrt(std::max(u_A2, 0.0)) / q_A);
    return i * i;
  }

  /// The squared current wire `sign` (+1 the first, -1 the second of a pair) carries for I.
  static double wire_A2(double sign, double current_A) {
    const double i = sign * current_A > 0 ? std::abs(current_A) : 0.0;
    return i * i;
  }

  /// The one exit path for the outputs (loop thread, after the last tick or a failure): zero on
  /// every channel through stop(), tried up to RunOptions::zero_attempts times, its outcome in
  /// the summary, a zero_current event unless the first call confirmed it, and a last log row
  /// at `time_s` with the current now on the DA: 0, or when the zero was not confirmed the last
  /// current the DA took; the other columns repeat the last tick's values (finite, so that
  /// readers that refuse NaN read it), with no input asked for (u_ol, u_fb 0) and late_us -1,
  /// which marks it as no tick (tracking errors leave it out, trajectories/tracking.hpp).
  void zero_outputs(double time_s, std::size_t tick) {
    if (daq_.state() != DaqState::active) {
      summary_.zero_confirmed = true;  // never started: nothing was written
      return;
    }
    DaqStatus st = DaqStatus::ok;
    int n = 0;
    do {
      st = daq_.stop();
      ++n;
    } while (st != DaqStatus::ok && n < std::max(1, opt_.zero_attempts) && daq_.state() == DaqState::active);
    summary_.zero_attempts = n;
    summary_.zero_confirmed = st == DaqStatus::ok;
    tick_time_ = time_s;
    tick_ = static_cast<std::int64_t>(tick);
    if (n > 1 || st != DaqStatus::ok) emit(EventKind::zero_current, -1, n, static_cast<int>(st), Policy::stop);
    std::size_t i = 0;
    record_[i++] = kRowRecord;
    record_[i++] = time_s;
    for (std::size_t o = 0; o < n_out_; ++o) record_[i++] = ref_[o] * cfg_.outputs[o].file_per_si;
    for (std::size_t o = 0; o < n_out_; ++o) record_[i++] = y_good_[o] * cfg_.outputs[o].file_per_si;
    for (std::size_t c = 0; c < 2 * n_ch_; ++c) record_[i++] = 0;  // no input asked for
    for (std::size_t c = 0; c < n_ch_; ++c) record_[i++] = summary_.zero_confirmed ? 0.0 : held_[c];
    record_[i++] = -1;  // late_us: not a tick
    for (double d : diag_) record_[i++] = d;
    for (std::size_t w = 0; w < 2 * n_ch_; ++w) {
      if (est_[w]) record_[i++] = theta_[w];
    }
    push();
    ++summary_.log_rows;
    summary_.zero_row = true;
  }

  RunSummary& summary() { return summary_; }
  void set_start(std::int64_t t0) { t0_ns_ = t0; }
  std::int64_t deadline(std::size_t k) const { return t0_ns_ + static_cast<std::int64_t>(k) * period_ns_; }
  EventKind stop_kind() const { return stop_kind_; }

  void finish_stats() {
    RunSummary& r = summary_;
    r.schedule_rows = s_.rows();
    for (std::size_t o = 0; o < n_out_; ++o) {
      const OutputConfig& oc = cfg_.outputs[o];
      r.tracking.push_back({oc.name + "_" + oc.file_unit, nt_[o] ? std::sqrt(sq_[o] / nt_[o]) : 0.0, mx_[o], nt_[o]});
    }
    r.saturated_s = r.saturated_ticks * cfg_.sample_period_s();
    std::vector<float> late(late_us_.begin(), late_us_.begin() + static_cast<std::ptrdiff_t>(r.ticks));
    if (!late.empty()) {
      std::sort(late.begin(), late.end());
      const auto q = [&](double p) {
        const std::size_t i = static_cast<std::size_t>(std::ceil(p * late.size())) - 1;
        return static_cast<double>(late[std::min(i, late.size() - 1)]);
      };
      r.late_p50_us = q(0.5);
      r.late_p99_us = q(0.99);
      r.late_max_us = late.back();
    }
  }

 private:
  const RuntimeConfig& cfg_;
  const ScheduleData& s_;
  Daq& daq_;
  Clock& clock_;
  RunOptions opt_;
  LogLink& link_;
  bool wait_for_flush_;
  std::size_t n_out_, n_ch_;
  std::vector<std::string> diag_names_, columns_;
  std::size_t width_;
  SpscRing<double> ring_;
  std::vector<double> y_, y_good_, y_last_read_, ref_, diag_, u_ol_, u_fb_, cmd_, cmd_prev_, written_, record_;
  std::vector<double> held_;  ///< [channel] what the DA holds: the last write that returned ok
  std::vector<double> theta_, decay_, stuck_lo_, stuck_hi_, sq_, mx_;
  std::vector<double> sustained_A2_;  ///< [channel] the sustained filter's state, A^2
  double sustained_decay_ = 0;        ///< exp(-dt / sustained_window_s)
  std::vector<std::uint8_t> est_, active_;
  std::vector<int> stuck_count_;
  std::vector<std::size_t> nt_;
  std::vector<float> late_us_;
  std::vector<PiController> pi_;
  std::size_t stride_ = 1;
  std::int64_t period_ns_ = 0, t0_ns_ = 0, tick_ = 0;
  double tick_time_ = 0;
  bool hold_ = false, stopping_ = false, overrun_reported_ = false;
  bool write_failed_ = false;  ///< the last write did not return ok
  std::int64_t markers_ = 0;   ///< flush markers pushed
  double next_flush_s_ = 0;    ///< schedule time of the next flush marker
  EventKind stop_kind_ = EventKind::signal;
  const volatile std::sig_atomic_t* stop_flag_ = nullptr;
  RunSummary summary_;
};

/// Drains the ring into the sink on a normal-priority thread and flushes it at each flush
/// marker and every flush period of wall time (a stalled loop); on a crash signal's request it
/// drains, syncs and closes the log at once.
class LogThread {
 public:
  /// `simulated`: the loop waits for flushes, so the thread polls 10 times as often when idle.
  LogThread(SpscRing<double>& ring, LogSink& sink, const RuntimeConfig& cfg, std::size_t columns, LogLink& link,
            double flush_s, bool simulated)
      : ring_(ring), sink_(sink), cfg_(cfg), columns_(columns), link_(link), rec_(ring.width()),
        idle_(simulated ? std::chrono::microseconds(50) : std::chrono::microseconds(500)),
        flush_period_(std::chrono::duration_cast<std::chrono::steady_clock::duration>(
            std::chrono::duration<double>(flush_s))) {}
  void start() {
    g_flush_request.store(0);
    g_flush_done.store(0);
    thread_ = std::thread([this] {
      // signals sent to the process go to the loop thread, whose handler needs this thread free
      // to drain the log (abort() unblocks SIGABRT for itself)
      sigset_t mask;
      sigemptyset(&mask);
      for (int sig : kStopSignals) sigaddset(&mask, sig);
      sigaddset(&mask, SIGABRT);
      pthread_sigmask(SIG_BLOCK, &mask, nullptr);
      try {
        last_flush_ = std::chrono::steady_clock::now();
        for (;;) {
          const bool finishing = done_.load(std::memory_order_acquire);
          if (g_flush_request.load() && !g_flush_done.load()) {
            while (ring_.try_pop(rec_)) dispatch();
            sink_.end();
            g_flush_done.store(1);
          }
          bool any = false;
          while (ring_.try_pop(rec_)) {
            any = true;
            dispatch();
          }
          if (unflushed_ && std::chrono::steady_clock::now() - last_flush_ >= flush_period_) flush();
          if (finishing && !any && ring_.empty()) break;
          if (!any) std::this_thread::sleep_for(idle_);
        }
      } catch (...) {
        error_ = std::current_exception();
        link_.failed.store(true, std::memory_order_release);
        // keep draining so the producer never blocks on a dead consumer
        while (!done_.load(std::memory_order_acquire) || !ring_.empty()) {
          if (!ring_.try_pop(rec_)) std::this_thread::sleep_for(std::chrono::microseconds(500));
        }
      }
    });
  }
  void stop() {
    if (!thread_.joinable()) return;
    done_.store(true, std::memory_order_release);
    thread_.join();
  }
  std::exception_ptr error() const { return error_; }
  ~LogThread() { stop(); }

 private:
  void flush() {
    if (!sink_.flush()) link_.failed.store(true, std::memory_order_release);
    last_flush_ = std::chrono::steady_clock::now();
    unflushed_ = false;
  }
  void dispatch() {
    if (g_flush_done.load()) return;  // closed on a crash signal's request: the process ends
    if (rec_[0] == kFlushRecord) {
      flush();
      link_.flushed.fetch_add(1, std::memory_order_release);
      return;
    }
    unflushed_ = true;
    if (rec_[0] == kRowRecord) {
      sink_.row(std::span<const double>(rec_).subspan(1, columns_));
      return;
    }
    Event e;
    e.time_s = rec_[1];
    e.tick = static_cast<std::int64_t>(rec_[2]);
    e.kind = static_cast<EventKind>(static_cast<int>(rec_[3]));
    e.index = static_cast<int>(rec_[4]);
    e.value = rec_[5];
    e.limit = rec_[6];
    e.action = static_cast<Policy>(static_cast<int>(rec_[7]));
    sink_.event(describe(e, cfg_));
  }
  SpscRing<double>& ring_;
  LogSink& sink_;
  const RuntimeConfig& cfg_;
  std::size_t columns_;
  LogLink& link_;
  std::vector<double> rec_;
  std::chrono::microseconds idle_;
  std::chrono::steady_clock::duration flush_period_;
  std::chrono::steady_clock::time_point last_flush_;
  bool unflushed_ = false;
  std::thread thread_;
  std::atomic<bool> done_{false};
  std::exception_ptr error_;
};

}  // namespace

RunSummary run(const RuntimeConfig& cfg, ScheduleData schedule, Daq& daq, Clock& clock, LogSink& sink,
               const RunOptions& options) {
  cfg.check();
  std::vector<ClampedRange> clamped = validate_schedule(cfg, schedule);
  if (daq.configure(cfg) != DaqStatus::ok) {
    throw std::runtime_error(std::string(daq.name()) + ": cannot configure: " + daq.error_message());
  }
  if (!(options.log_flush_s > 0)) throw std::invalid_argument("RunOptions::log_flush_s must be > 0");
  LogLink link;
  Runner runner(cfg, schedule, daq, clock, options, link, sink.durable());
  RunSummary& sum = runner.summary();
  sum.clamped = clamped;

  std::vector<std::pair<std::string, std::string>> meta = {
      {"daq", daq.name()},
      {"clock", clock.simulated() ? "simulated" : "monotonic"},
      {"controller", to_string(cfg.mode)}};
  if (cfg.mode == ControllerMode::open_loop_pi) {
    meta.emplace_back("pi_reference", schedule.pi_follows_plan ? "planned (the schedule's pred_* columns)"
                                                               : "desired (the schedule's ref_* columns)");
  }

  // real-time setup: the log thread is started first so that it keeps normal priority
  LogThread logger(runner.ring(), sink, cfg, runner.columns().size(), link, options.log_flush_s,
                   clock.simulated());
  bool fifo = false, locked = false;
  if (options.realtime) {
    sum.realtime_requested = true;
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
      locked = true;
    } else {
      sum.warnings.push_back(std::string("--realtime: mlockall failed (") + std::strerror(errno) +
                             "): memory is not locked");
    }
  }
  meta.emplace_back("realtime", !options.realtime ? "off" : "requested");
  sink.begin(runner.columns(), meta);
  if (!sink.flush()) {
    if (locked) munlockall();
    throw std::runtime_error("the run log cannot be written (its header did not flush: disk full?)");
  }
  logger.start();
  if (options.realtime) {
    sched_param sp{};
    sp.sched_priority = 80;
    const int r = pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
    if (r == 0) {
      fifo = true;
    } else {
      sum.warnings.push_back(std::string("--realtime: SCHED_FIFO priority 80 not permitted (") + std::strerror(r) +
                             "): running at normal priority, deadlines are not guaranteed");
    }
    sum.realtime_granted = fifo && locked;
  }

  std::exception_ptr failure;
  bool stopped_early = false;
  bool armed = false;  // this DAQ is the one the crash handlers zero
  std::size_t k = 0;
  try {
    if (daq.start() != DaqStatus::ok) {
      throw std::runtime_error(std::string(daq.name()) + ": cannot start: " + daq.error_message());
    }
    if (!options.stop_flag) {
      Daq* none = nullptr;
      armed = g_armed.compare_exchange_strong(none, &daq);
    }
    runner.pre_run_events(clamped);
    runner.set_start(clock.now_ns());
    if (options.on_loop_enter) options.on_loop_enter();
    for (; k < schedule.rows(); ++k) {
      if (!runner.tick(k)) {
        stopped_early = true;
        break;
      }
    }
    // the last row's current is held for its period, then zero
    if (!stopped_early) clock.sleep_until_ns(runner.deadline(schedule.rows()));
  } catch (...) {
    failure = std::current_exception();
    stopped_early = true;
  }
  // the one exit path: zero current on every channel, checked, retried, logged; then the log
  try {
    const double dt = cfg.sample_period_s();
    const double end_s = schedule.rows() == 0 ? 0.0
                         : k < schedule.rows() ? schedule.time_s[k]
                                               : schedule.time_s.back() + dt;
    runner.zero_outputs(end_s, k);
  } catch (...) {
    if (!failure) failure = std::current_exception();
  }
  if (armed) {
    Daq* self = &daq;
    g_armed.compare_exchange_strong(self, nullptr);
  }
  if (options.on_loop_exit) options.on_loop_exit();
  if (!sum.zero_confirmed) sum.zero_error = daq.error_message();
  if (fifo) {
    sched_param sp{};
    pthread_setschedparam(pthread_self(), SCHED_OTHER, &sp);
  }
  if (locked) munlockall();
  if (sum.log_rows_lost > 0) {
    // reported after the loop: the ring has room again once the log thread drains it
    Event e;
    e.kind = EventKind::log_overflow;
    e.value = static_cast<double>(sum.log_rows_lost);
    e.time_s = sum.ticks ? schedule.time_s[sum.ticks - 1] : 0.0;
    e.tick = static_cast<std::int64_t>(sum.ticks);
    logger.stop();
    sink.event(describe(e, cfg));
  }
  logger.stop();
  sink.end();
  sum.log_failed = sum.log_failed || link.failed.load();
  if (failure) std::rethrow_exception(failure);
  if (logger.error()) std::rethrow_exception(logger.error());
  runner.finish_stats();
  sum.completed = !stopped_early;
  sum.outcome = stopped_early ? std::string("stopped: ") + to_string(runner.stop_kind()) : "completed";
  return sum;
}

}  // namespace smactl::runtime
