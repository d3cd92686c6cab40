// The sim-remote backend: the runtime's DAQ calls sent over loopback UDP to `smactl rig-sim`,
// which owns the simulated rig in another process. Lock-step: each write() makes the server hold
// the currents for one sample period (it advances its plant), so the remote plant runs at the
// runtime's clock. One datagram each way per call; a reply that does not come within the
// timeout is a DAQ timeout (the loop's daq_error policy applies).
#pragma once

#include <smactl/runtime/daq.hpp>

#include <sys/socket.h>

#include <cstddef>
#include <cstdint>
#include <string>

namespace smactl::runtime {

namespace remote {

inline constexpr std::uint32_t kMagic = 0x534d4131;  // "SMA1"
inline constexpr std::size_t kMaxValues = 128;
inline constexpr std::size_t kMaxText = 4096;

enum class Op : std::uint16_t { hello = 1, start = 2, read = 3, write = 4, zero = 5, bye = 6 };

/// One datagram. Per-tick messages send only the header and `count` values.
struct Message {
  std::uint32_t magic = kMagic;
  std::uint32_t seq = 0;
  std::uint16_t op = 0;
  std::uint16_t status = 0;  ///< DaqStatus of the server's call
  std::uint16_t count = 0;   ///< values used
  std::uint16_t text_size = 0;
  double values[kMaxValues] = {};
  char text[kMaxText] = {};  ///< hello: "rig=<name>\ndiagnostics=<a,b,c>\n"
};
inline constexpr std::size_t kHeaderSize = offsetof(Message, values);
/// Bytes of a datagram carrying m: the header and `count` values, or with text every value slot
/// and text_size characters. Only for a message whose count and text_size are within their
/// maximums (check_received checks a received one).
inline std::size_t wire_size(const Message& m) {
  return m.text_size ? sizeof(Message) - kMaxText + m.text_size : kHeaderSize + m.count * sizeof(double);
}

/// Why a datagram of n bytes received into m cannot be used (nullptr: it can): too short for
/// its header, the wrong magic, count or text_size above their maximums, or fewer bytes than
/// its count and text_size say (the rest of m would be stale values of an earlier message).
/// Both sides check every message with it before reading anything past the header.
inline const char* check_received(const Message& m, std::size_t n) {
  if (n < kHeaderSize) return "shorter than the header";
  if (m.magic != kMagic) return "wrong magic";
  if (m.count > kMaxValues) return "count above the protocol's maximum";
  if (m.text_size > kMaxText) return "text_size above the protocol's maximum";
  if (n < wire_size(m)) return "shorter than its count or text_size says";
  return nullptr;
}

}  // namespace remote

class RemoteDaq final : public Daq {
 public:
  /// host: an IPv4 address (loopback normally), port the server's. timeout_s per reply.
  RemoteDaq(std::string host, int port, double timeout_s = 0.2);
  ~RemoteDaq() override;
  const char* name() const override { return "sim-remote"; }
  const std::vector<std::string>& diagnostic_names() const override { return diag_names_; }
  void diagnostics(std::span<double> out) const override;
  const std::string& server_rig() const { return server_rig_; }
  /// The zero op as one header-only datagram, without waiting for the reply (send(2) only).
  bool signal_safe_zero() noexcept override {
    struct {
      std::uint32_t magic, seq;
      std::uint16_t op, status, count, text_size;
    } h{remote::kMagic, seq_ + 1, static_cast<std::uint16_t>(remote::Op::zero), 0, 0, 0};
    static_assert(sizeof h == remote::kHeaderSize, "the header of remote::Message");
    return fd_ >= 0 && ::send(fd_, &h, sizeof h, MSG_DONTWAIT | MSG_NOSIGNAL) == static_cast<long>(sizeof h);
  }

 protected:
  DaqStatus do_open() override;
  DaqStatus do_configure(const RuntimeConfig& cfg) override;
  DaqStatus do_start() override;
  DaqStatus do_read(std::span<double> outputs_si) override;
  DaqStatus do_write(std::span<const double> current_A, std::span<double> written_A) override;
  DaqStatus do_zero() override;
  void do_close() override;

 private:
  DaqStatus call(remote::Op op, std::size_t count);  ///< sends out_, waits for in_ (same seq)
  std::string host_;
  int port_;
  double timeout_s_;
  int fd_ = -1;
  std::uint32_t seq_ = 0;
  remote::Message out_, in_;
  std::size_t n_out_ = 0, n_ch_ = 0, n_diag_ = 0;
  std::vector<std::string> diag_names_;
  std::vector<double> diag_;
  std::string server_rig_;
  std::size_t server_out_ = 0, server_ch_ = 0;
  double server_rate_ = 0;
};

/// Parses "sim-remote", "sim-remote:PORT" or "sim-remote:HOST:PORT" (default 127.0.0.1:47110).
void parse_remote_spec(const std::string& spec, std::string& host, int& port);

}  // namespace smactl::runtime
