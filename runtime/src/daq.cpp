#include <smactl/runtime/daq.hpp>

#include <cstdarg>
#include <cstdio>

namespace smactl::runtime {

const char* to_string(DaqState s) {
  switch (s) {
    case DaqState::unopened: return "unopened";
    case DaqState::open: return "open";
    case DaqState::configured: return "configured";
    case DaqState::active: return "active";
    case DaqState::closed: return "closed";
  }
  return "?";
}

const char* to_string(DaqStatus s) {
  switch (s) {
    case DaqStatus::ok: return "ok";
    case DaqStatus::wrong_state: return "wrong state";
    case DaqStatus::no_device: return "no device";
    case DaqStatus::config_error: return "configuration error";
    case DaqStatus::read_error: return "read error";
    case DaqStatus::write_error: return "write error";
    case DaqStatus::timeout: return "timeout";
  }
  return "?";
}

DaqStatus Daq::fail(DaqStatus s, const char* format, ...) {
  va_list ap;
  va_start(ap, format);
  std::vsnprintf(error_, sizeof error_, format, ap);
  va_end(ap);
  return s;
}

DaqStatus Daq::open() {
  if (state_ != DaqState::unopened) {
    return fail(DaqStatus::wrong_state, "%s: open() in state %s, expected unopened", name(), to_string(state_));
  }
  const DaqStatus s = do_open();
  if (s == DaqStatus::ok) state_ = DaqState::open;
  return s;
}

DaqStatus Daq::configure(const RuntimeConfig& cfg) {
  if (state_ != DaqState::open && state_ != DaqState::configured) {
    return fail(DaqStatus::wrong_state, "%s: configure() in state %s, expected open", name(),
                to_string(state_));
  }
  const DaqStatus s = do_configure(cfg);
  if (s == DaqStatus::ok) {
    state_ = DaqState::configured;
    n_out_ = cfg.outputs.size();
    n_ch_ = cfg.channels.size();
  }
  return s;
}

DaqStatus Daq::start() {
  if (state_ != DaqState::configured) {
    return fail(DaqStatus::wrong_state, "%s: start() in state %s, expected configured", name(),
                to_string(state_));
  }
  const DaqStatus s = do_start();
  if (s == DaqStatus::ok) state_ = DaqState::active;
  return s;
}

DaqStatus Daq::read(std::span<double> y) {
  if (state_ != DaqState::active) return fail(DaqStatus::wrong_state, "%s: read() while not active", name());
  if (y.size() != n_out_) {
    return fail(DaqStatus::read_error, "%s: read() of %zu outputs, configured %zu", name(), y.size(), n_out_);
  }
  return do_read(y);
}

DaqStatus Daq::write(std::span<const double> current_A, std::span<double> written_A) {
  if (state_ != DaqState::active) return fail(DaqStatus::wrong_state, "%s: write() while not active", name());
  if (current_A.size() != n_ch_ || written_A.size() != n_ch_) {
    return fail(DaqStatus::write_error, "%s: write() of %zu channels, configured %zu", name(),
                current_A.size(), n_ch_);
  }
  return do_write(current_A, written_A);
}

DaqStatus Daq::stop() {
  if (state_ != DaqState::active) return fail(DaqStatus::wrong_state, "%s: stop() while not active", name());
  const DaqStatus s = do_zero();
  if (s == DaqStatus::ok) state_ = DaqState::configured;  // else still active: try again
  return s;
}

DaqStatus Daq::close() {
  if (state_ == DaqState::closed) return DaqStatus::ok;
  DaqStatus s = DaqStatus::ok;
  if (state_ == DaqState::active) s = do_zero();
  if (state_ != DaqState::unopened) do_close();
  state_ = DaqState::closed;
  return s;
}

}  // namespace smactl::runtime
