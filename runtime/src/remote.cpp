#include <smactl/common/input.hpp>
#include <smactl/runtime/remote.hpp>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <chrono>
#include <cstring>
#include <sstream>
#include <stdexcept>

namespace smactl::runtime {

void parse_remote_spec(const std::string& spec, std::string& host, int& port) {
  host = "127.0.0.1";
  port = 47110;
  if (spec == "sim-remote") return;
  const std::string pre = "sim-remote:";
  if (spec.rfind(pre, 0) != 0) {
    throw std::invalid_argument("--daq '" + spec + "': expected sim-remote, sim-remote:PORT or sim-remote:HOST:PORT");
  }
  std::string rest = spec.substr(pre.size());
  if (const auto colon = rest.rfind(':'); colon != std::string::npos) {
    host = rest.substr(0, colon);
    rest = rest.substr(colon + 1);
  }
  char* end = nullptr;
  const long p = std::strtol(rest.c_str(), &end, 10);
  if (rest.empty() || *end != '\0' || p < 1 || p > 65535) {
    throw std::invalid_argument("--daq '" + spec + "': port '" + rest + "' is not a number in 1..65535");
  }
  port = static_cast<int>(p);
}

RemoteDaq::RemoteDaq(std::string host, int port, double timeout_s)
    : host_(std::move(host)), port_(port), timeout_s_(timeout_s) {}

RemoteDaq::~RemoteDaq() {
  if (fd_ >= 0) ::close(fd_);
}

DaqStatus RemoteDaq::call(remote::Op op, std::size_t count) {
  out_.magic = remote::kMagic;
  out_.seq = ++seq_;
  out_.op = static_cast<std::uint16_t>(op);
  out_.status = 0;
  out_.count = static_cast<std::uint16_t>(count);
  out_.text_size = 0;
  if (::send(fd_, &out_, remote::wire_size(out_), 0) < 0) {
    return fail(DaqStatus::write_error, "sim-remote %s:%d: send failed: %s", host_.c_str(), port_, std::strerror(errno));
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s_);
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    pollfd p{fd_, POLLIN, 0};
    const int r = ::poll(&p, 1, static_cast<int>(std::max<long long>(left.count(), 0)) + 1);
    if (r == 0 || (r < 0 && errno != EINTR) || std::chrono::steady_clock::now() > deadline) {
      return fail(DaqStatus::timeout, "sim-remote %s:%d: no reply within %g s (is `smactl rig-sim` running?)",
                  host_.c_str(), port_, timeout_s_);
    }
    if (r < 0) continue;
    const ssize_t n = ::recv(fd_, &in_, sizeof in_, 0);
    if (n < 0) {
      if (errno == EINTR) continue;
      return fail(DaqStatus::no_device, "sim-remote %s:%d: %s (is `smactl rig-sim` running?)", host_.c_str(), port_,
                  std::strerror(errno));
    }
    if (static_cast<std::size_t>(n) < remote::kHeaderSize || in_.magic != remote::kMagic) continue;
    if (in_.seq != seq_) continue;  // a late reply to an earlier call
    if (const char* why = remote::check_received(in_, static_cast<std::size_t>(n))) {
      return fail(DaqStatus::read_error, "sim-remote %s:%d: malformed reply (%zd bytes, count %u, text_size %u): %s",
                  host_.c_str(), port_, n, in_.count, in_.text_size, why);
    }
    if (in_.op != out_.op || in_.status > static_cast<std::uint16_t>(DaqStatus::timeout)) {
      return fail(DaqStatus::read_error, "sim-remote %s:%d: malformed reply (op %u to op %u, status %u)",
                  host_.c_str(), port_, in_.op, out_.op, in_.status);
    }
    const auto status = static_cast<DaqStatus>(in_.status);
    if (status == DaqStatus::ok) return status;
    return fail(status, "sim-remote %s:%d: the server answered %s", host_.c_str(), port_, to_string(status));
  }
}

DaqStatus RemoteDaq::do_open() {
  fd_ = ::socket(AF_INET, SOCK_DGRAM, 0);
  if (fd_ < 0) return fail(DaqStatus::no_device, "sim-remote: socket: %s", std::strerror(errno));
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port_));
  if (::inet_pton(AF_INET, host_.c_str(), &a.sin_addr) != 1) {
    return fail(DaqStatus::no_device, "sim-remote: '%s' is not an IPv4 address", host_.c_str());
  }
  if (::connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) < 0) {
    return fail(DaqStatus::no_device, "sim-remote %s:%d: connect: %s", host_.c_str(), port_, std::strerror(errno));
  }
  const double t = timeout_s_;
  timeout_s_ = std::max(t, 1.0);  // the first contact may wait for the server to come up
  const DaqStatus s = call(remote::Op::hello, 0);
  timeout_s_ = t;
  if (s == DaqStatus::read_error) return DaqStatus::no_device;  // malformed: call() said why
  if (s == DaqStatus::timeout || s == DaqStatus::no_device) {
    return fail(DaqStatus::no_device, "sim-remote %s:%d: no rig-sim server answers (start `smactl rig-sim --rig R --port %d`)",
                host_.c_str(), port_, port_);
  }
  if (s != DaqStatus::ok) {
    return fail(s, "sim-remote %s:%d: the server refused hello: %s", host_.c_str(), port_,
                input::escape(std::string_view(in_.text, in_.text_size)).c_str());
  }
  // the counts are small whole numbers; anything else (NaN, 1e300, -1) is a broken server
  const auto whole = [](double v) { return v >= 0 && v <= static_cast<double>(remote::kMaxValues) && v == std::floor(v); };
  if (in_.count < 4 || !whole(in_.values[0]) || !whole(in_.values[1]) || !whole(in_.values[2]) ||
      !(in_.values[3] > 0) || !std::isfinite(in_.values[3])) {
    return fail(DaqStatus::no_device, "sim-remote %s:%d: malformed hello reply (count %u; outputs %g, channels %g, "
                "diagnostics %g, rate %g Hz)", host_.c_str(), port_, in_.count, in_.values[0], in_.values[1],
                in_.values[2], in_.values[3]);
  }
  server_out_ = static_cast<std::size_t>(in_.values[0]);
  server_ch_ = static_cast<std::size_t>(in_.values[1]);
  server_rate_ = in_.values[3];
  std::istringstream text(std::string(in_.text, in_.text_size));
  std::string line;
  while (std::getline(text, line)) {
    if (line.rfind("rig=", 0) == 0) server_rig_ = line.substr(4);
    if (line.rfind("diagnostics=", 0) == 0) {
      std::istringstream names(line.substr(12));
      std::string n;
      while (std::getline(names, n, ',')) diag_names_.push_back(n);
    }
  }
  n_diag_ = diag_names_.size();
  if (n_diag_ != static_cast<std::size_t>(in_.values[2]) || server_out_ + n_diag_ > remote::kMaxValues) {
    return fail(DaqStatus::no_device, "sim-remote %s:%d: malformed hello reply (%zu diagnostic names, %g announced)",
                host_.c_str(), port_, n_diag_, in_.values[2]);
  }
  diag_.assign(n_diag_, 0);
  return DaqStatus::ok;
}

DaqStatus RemoteDaq::do_configure(const RuntimeConfig& cfg) {
  if (server_rig_ != cfg.rig_name || server_out_ != cfg.outputs.size() || server_ch_ != cfg.channels.size()) {
    return fail(DaqStatus::config_error,
                "sim-remote: the rig-sim server runs rig '%s' (%zu outputs, %zu channels), expected '%s' (%zu, %zu)",
                input::escape(server_rig_).c_str(), server_out_, server_ch_, cfg.rig_name.c_str(), cfg.outputs.size(),
                cfg.channels.size());
  }
  if (std::abs(server_rate_ - cfg.sample_rate_Hz) > 1e-9 * cfg.sample_rate_Hz) {
    return fail(DaqStatus::config_error, "sim-remote: server sample rate %g Hz, expected %g Hz", server_rate_,
                cfg.sample_rate_Hz);
  }
  if (server_out_ + n_diag_ > remote::kMaxValues) {
    return fail(DaqStatus::config_error, "sim-remote: %zu values per read exceed the protocol's %zu",
                server_out_ + n_diag_, remote::kMaxValues);
  }
  n_out_ = cfg.outputs.size();
  n_ch_ = cfg.channels.size();
  return DaqStatus::ok;
}

DaqStatus RemoteDaq::do_start() { return call(remote::Op::start, 0); }

DaqStatus RemoteDaq::do_read(std::span<double> y) {
  const DaqStatus s = call(remote::Op::read, 0);
  if (s != DaqStatus::ok) return s == DaqStatus::timeout ? s : DaqStatus::read_error;
  if (in_.count != n_out_ + n_diag_) return fail(DaqStatus::read_error, "sim-remote: reply of %u values", in_.count);
  for (std::size_t i = 0; i < n_out_; ++i) y[i] = in_.values[i];
  for (std::size_t i = 0; i < n_diag_; ++i) diag_[i] = in_.values[n_out_ + i];
  return DaqStatus::ok;
}

void RemoteDaq::diagnostics(std::span<double> out) const {
  for (std::size_t i = 0; i < out.size() && i < diag_.size(); ++i) out[i] = diag_[i];
}

DaqStatus RemoteDaq::do_write(std::span<const double> current_A, std::span<double> written_A) {
  for (std::size_t c = 0; c < n_ch_; ++c) out_.values[c] = current_A[c];
  const DaqStatus s = call(remote::Op::write, n_ch_);
  if (s != DaqStatus::ok) return s == DaqStatus::timeout ? s : DaqStatus::write_error;
  if (in_.count != n_ch_) return fail(DaqStatus::write_error, "sim-remote: write reply of %u values, expected %zu", in_.count, n_ch_);
  for (std::size_t c = 0; c < n_ch_; ++c) written_A[c] = in_.values[c];
  return DaqStatus::ok;
}

DaqStatus RemoteDaq::do_zero() { return call(remote::Op::zero, 0); }

void RemoteDaq::do_close() {
  if (fd_ < 0) return;
  out_.seq = ++seq_;
  out_.op = static_cast<std::uint16_t>(remote::Op::bye);
  out_.count = 0;
  out_.text_size = 0;
  ::send(fd_, &out_, remote::kHeaderSize, 0);  // best effort: the server also times out
  ::close(fd_);
  fd_ = -1;
}

}  // namespace smactl::runtime
