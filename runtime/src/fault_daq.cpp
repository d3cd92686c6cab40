#include <smactl/common/input.hpp>
#include <smactl/runtime/fault_daq.hpp>

#include <chrono>
#include <cstdlib>
#include <limits>
#include <stdexcept>
#include <thread>

namespace smactl::runtime {

Fault parse_fault(const std::string& text) {
  static const std::pair<const char*, FaultKind> kinds[] = {{"read-error", FaultKind::read_error},
                                                            {"write-error", FaultKind::write_error},
                                                            {"stuck", FaultKind::stuck},
                                                            {"jump", FaultKind::jump},
                                                            {"stall", FaultKind::stall}};
  const auto bad = [&](const std::string& why) {
    return std::invalid_argument("--fault '" + input::escape(text) + "': " + why +
                                 " (expected KIND@TICK[xCOUNT][:VALUE], KIND one of read-error, write-error, "
                                 "stuck, jump, stall)");
  };
  const auto at = text.find('@');
  if (at == std::string::npos) throw bad("no '@TICK'");
  Fault f;
  bool known = false;
  for (const auto& [name, kind] : kinds) {
    if (text.compare(0, at, name) == 0 && std::string(name).size() == at) {
      f.kind = kind;
      known = true;
    }
  }
  if (!known) throw bad("unknown kind '" + input::escape(text.substr(0, at)) + "'");
  // TICK and COUNT up to 2^40 (years of ticks at 1 kHz), so that TICK + COUNT cannot overflow
  constexpr std::int64_t kMaxTick = std::int64_t{1} << 40;
  const std::string rest = text.substr(at + 1);
  const auto colon = rest.find(':');
  const std::string ticks = rest.substr(0, colon);
  const auto x = ticks.find('x');
  if (!input::parse_integer(ticks.substr(0, x), f.tick, 0, kMaxTick)) {
    throw bad("TICK '" + input::escape(ticks.substr(0, x)) + "' must be a whole number in 0..2^40");
  }
  if (x != std::string::npos && !input::parse_integer(ticks.substr(x + 1), f.ticks, 1, kMaxTick)) {
    throw bad("COUNT '" + input::escape(ticks.substr(x + 1)) + "' must be a whole number in 1..2^40");
  }
  if (colon != std::string::npos) {
    const std::string v = rest.substr(colon + 1);
    const input::Number n = input::parse_number(v);
    if (!n) throw bad("VALUE " + input::number_problem(v, n.error));
    f.value = n.value;
  }
  if ((f.kind == FaultKind::jump || f.kind == FaultKind::stall) && f.value == 0) throw bad("needs :VALUE");
  // a stall sleeps in the loop's thread: a real stall of a tick or a few, not a hang
  if (f.kind == FaultKind::stall && !(f.value > 0 && f.value <= kMaxStall_s)) {
    throw bad("a stall of " + input::escape(rest.substr(colon + 1)) + " s: expected 0 < SECONDS <= " +
              std::to_string(static_cast<int>(kMaxStall_s)));
  }
  if (f.kind == FaultKind::stuck) f.ticks = std::numeric_limits<std::int64_t>::max() / 2;
  return f;
}

FaultInjectingDaq::FaultInjectingDaq(Daq& inner, std::vector<Fault> faults, void (*sleep)(double))
    : ForwardingDaq(inner), faults_(std::move(faults)), sleep_(sleep) {}

bool FaultInjectingDaq::active(FaultKind k, std::int64_t n, const Fault** which) const {
  for (const Fault& f : faults_) {
    if (f.kind == k && n >= f.tick && n < f.tick + f.ticks) {
      if (which) *which = &f;
      return true;
    }
  }
  return false;
}

DaqStatus FaultInjectingDaq::do_configure(const RuntimeConfig& cfg) {
  stuck_value_.assign(cfg.outputs.size(), 0);
  return ForwardingDaq::do_configure(cfg);
}

DaqStatus FaultInjectingDaq::do_read(std::span<double> y) {
  const std::int64_t n = reads_++;
  const Fault* f = nullptr;
  if (active(FaultKind::stall, n, &f)) {
    if (sleep_) sleep_(f->value);
    else std::this_thread::sleep_for(std::chrono::duration<double>(f->value));
  }
  if (active(FaultKind::read_error, n)) {
    return fail(DaqStatus::read_error, "injected read error at tick %lld", static_cast<long long>(n));
  }
  if (const DaqStatus s = ForwardingDaq::do_read(y); s != DaqStatus::ok) return s;
  if (active(FaultKind::stuck, n)) {
    if (!stuck_captured_) {
      std::copy(y.begin(), y.end(), stuck_value_.begin());
      stuck_captured_ = true;
    }
    std::copy(stuck_value_.begin(), stuck_value_.end(), y.begin());
  }
  if (active(FaultKind::jump, n, &f)) y[0] += f->value;
  return DaqStatus::ok;
}

DaqStatus FaultInjectingDaq::do_write(std::span<const double> current_A, std::span<double> written_A) {
  const std::int64_t n = writes_++;
  if (active(FaultKind::write_error, n)) {
    return fail(DaqStatus::write_error, "injected write error at tick %lld", static_cast<long long>(n));
  }
  return ForwardingDaq::do_write(current_A, written_A);
}

}  // namespace smactl::runtime
