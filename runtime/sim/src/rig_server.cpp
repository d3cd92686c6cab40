#include <smactl/runtime/loop.hpp>
#include <smactl/runtime/remote.hpp>
#include <smactl/runtime/rig_config.hpp>
#include <smactl/runtime/rig_server.hpp>
#include <smactl/runtime/sim_daq.hpp>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <memory>
#include <stdexcept>

namespace smactl::runtime {

namespace {

struct Socket {
  int fd = -1;
  ~Socket() {
    if (fd >= 0) ::close(fd);
  }
};

}  // namespace

RigServerStats serve_rig(const models::Rig& rig, const RigServerOptions& o,
                         const std::function<void(int port)>& on_bound, std::ostream& log) {
  Socket sock;
  sock.fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  if (sock.fd < 0) throw std::runtime_error(std::string("rig-sim: socket: ") + std::strerror(errno));
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(o.port));
  if (::inet_pton(AF_INET, o.bind_address.c_str(), &a.sin_addr) != 1) {
    throw std::runtime_error("rig-sim: --bind '" + o.bind_address + "' is not an IPv4 address");
  }
  if ((ntohl(a.sin_addr.s_addr) >> 24) != 127) {
    const std::string why = "rig-sim: --bind " + o.bind_address +
                            " is not a loopback address: anyone who reaches the port can drive the rig's current "
                            "(the protocol has no authentication)";
    if (!o.allow_non_loopback) throw std::runtime_error(why + "; pass --allow-non-loopback to bind it anyway");
    log << why << "; bound anyway (--allow-non-loopback)\n";
  }
  if (::bind(sock.fd, reinterpret_cast<sockaddr*>(&a), sizeof a) < 0) {
    throw std::runtime_error("rig-sim: cannot bind " + o.bind_address + ":" + std::to_string(o.port) + ": " +
                             std::strerror(errno));
  }
  socklen_t len = sizeof a;
  ::getsockname(sock.fd, reinterpret_cast<sockaddr*>(&a), &len);
  const int port = ntohs(a.sin_port);
  if (on_bound) on_bound(port);

  models::VirtualRig vr(rig);
  const RuntimeConfig cfg = runtime_config(vr);
  std::unique_ptr<SimDaq> sim;
  RigServerStats st;
  auto msg = std::make_unique<remote::Message>();
  auto reply = std::make_unique<remote::Message>();
  std::vector<double> y(cfg.outputs.size()), written(cfg.channels.size());
  std::vector<double> current(cfg.channels.size()), diag;
  using clock = std::chrono::steady_clock;
  auto last_msg = clock::now(), last_write = clock::now(), owner_seen = clock::now();
  bool have_owner = false;
  sockaddr_in owner{};
  const auto same_peer = [](const sockaddr_in& x, const sockaddr_in& y) {
    return x.sin_addr.s_addr == y.sin_addr.s_addr && x.sin_port == y.sin_port;
  };
  const auto peer = [](const sockaddr_in& x) {
    char b[INET_ADDRSTRLEN] = "?";
    ::inet_ntop(AF_INET, &x.sin_addr, b, sizeof b);
    return std::string(b) + ":" + std::to_string(ntohs(x.sin_port));
  };
  const auto end_session = [&](const char* why) {
    if (sim) sim->close();  // zero current if still active
    sim.reset();
    have_owner = false;
    log << "rig-sim: session ended, " << why << " (" << st.reads << " reads, " << st.writes << " writes)\n";
  };
  const volatile std::sig_atomic_t* stop = process_stop_flag();
  for (;;) {
    if (*stop) {
      log << "rig-sim: signal " << *stop << ", exiting\n";
      break;
    }
    pollfd p{sock.fd, POLLIN, 0};
    const int r = ::poll(&p, 1, 20);
    const auto now = clock::now();
    if (sim && sim->state() == DaqState::active && o.watchdog_s > 0 &&
        std::chrono::duration<double>(now - last_write).count() > o.watchdog_s) {
      sim->stop();  // zero current: no command came in time
      ++st.watchdog_trips;
      log << "rig-sim: no write for " << o.watchdog_s << " s: current set to zero\n";
    }
    if (o.idle_exit_s > 0 && std::chrono::duration<double>(now - last_msg).count() > o.idle_exit_s) {
      log << "rig-sim: idle for " << o.idle_exit_s << " s, exiting\n";
      break;
    }
    if (r <= 0) continue;
    sockaddr_in from{};
    socklen_t flen = sizeof from;
    const ssize_t n = ::recvfrom(sock.fd, msg.get(), sizeof(remote::Message), 0, reinterpret_cast<sockaddr*>(&from), &flen);
    if (n < static_cast<ssize_t>(remote::kHeaderSize) || msg->magic != remote::kMagic) continue;
    reply->magic = remote::kMagic;
    reply->seq = msg->seq;
    reply->op = msg->op;
    reply->count = 0;
    reply->text_size = 0;
    const auto refuse = [&](DaqStatus status, const std::string& why) {
      const std::size_t len = std::min(why.size(), remote::kMaxText);
      why.copy(reply->text, len);
      reply->text_size = static_cast<std::uint16_t>(len);
      reply->status = static_cast<std::uint16_t>(status);
      ::sendto(sock.fd, reply.get(), remote::wire_size(*reply), 0, reinterpret_cast<sockaddr*>(&from), flen);
    };
    const auto op = static_cast<remote::Op>(msg->op);
    const DaqStatus op_error = op == remote::Op::read    ? DaqStatus::read_error
                               : op == remote::Op::write ? DaqStatus::write_error
                                                         : DaqStatus::wrong_state;
    if (const char* why = remote::check_received(*msg, static_cast<std::size_t>(n))) {
      ++st.malformed;  // nothing of it is used: values past what arrived are an earlier message's
      if (op != remote::Op::bye) refuse(op_error, std::string("rig-sim: malformed message: ") + why);
      continue;
    }
    if (have_owner && !same_peer(from, owner) &&
        std::chrono::duration<double>(now - owner_seen).count() > o.session_timeout_s) {
      end_session("its client was silent too long");
    }
    if (have_owner && !same_peer(from, owner)) {
      ++st.refused;  // the running session is not this client's: it neither stops nor joins it
      if (op != remote::Op::bye) {
        refuse(DaqStatus::wrong_state, "rig-sim: busy: a session of " + peer(owner) +
                                           " is running (it ends with its bye, or after " +
                                           std::to_string(o.session_timeout_s) + " s without a message)");
      }
      continue;
    }
    last_msg = now;
    if (have_owner) owner_seen = now;
    DaqStatus s = DaqStatus::ok;
    bool session_ended = false;
    switch (op) {
      case remote::Op::hello: {
        if (sim) sim->close();  // the owner's new hello restarts its session
        sim = std::make_unique<SimDaq>(vr);
        vr.reset();
        s = sim->open();
        if (s == DaqStatus::ok) s = sim->configure(cfg);
        diag.assign(sim->diagnostic_names().size(), 0);
        if (y.size() + diag.size() > remote::kMaxValues || current.size() > remote::kMaxValues) {
          sim.reset();  // a read reply would not fit one datagram
          refuse(DaqStatus::config_error, "rig-sim: rig '" + rig.name + "' has " + std::to_string(y.size()) +
                                              " outputs and " + std::to_string(diag.size()) +
                                              " diagnostics, more than the protocol's " +
                                              std::to_string(remote::kMaxValues) + " values");
          continue;
        }
        have_owner = true;
        owner = from;
        owner_seen = now;
        std::string text = "rig=" + rig.name + "\ndiagnostics=";
        for (std::size_t i = 0; i < sim->diagnostic_names().size(); ++i) text += (i ? "," : "") + sim->diagnostic_names()[i];
        text += "\n";
        text.resize(std::min(text.size(), remote::kMaxText));
        std::memcpy(reply->text, text.data(), text.size());
        reply->text_size = static_cast<std::uint16_t>(text.size());
        reply->values[0] = static_cast<double>(cfg.outputs.size());
        reply->values[1] = static_cast<double>(cfg.channels.size());
        reply->values[2] = static_cast<double>(diag.size());
        reply->values[3] = cfg.sample_rate_Hz;
        reply->count = 4;
        ++st.sessions;
        log << "rig-sim: session " << st.sessions << " (rig '" << rig.name << "') of " << peer(from) << "\n";
        break;
      }
      case remote::Op::start:
        if (!sim) {
          s = DaqStatus::wrong_state;
          break;
        }
        if (sim->state() == DaqState::active) sim->stop();
        vr.reset();  // every run starts from the rig at rest
        s = sim->start();
        last_write = now;
        break;
      case remote::Op::read:
        if (!sim) {
          s = DaqStatus::wrong_state;
          break;
        }
        s = sim->read(y);
        if (s != DaqStatus::ok) break;
        sim->diagnostics(diag);
        for (std::size_t i = 0; i < y.size(); ++i) reply->values[i] = y[i];
        for (std::size_t i = 0; i < diag.size(); ++i) reply->values[y.size() + i] = diag[i];
        reply->count = static_cast<std::uint16_t>(y.size() + diag.size());
        ++st.reads;
        break;
      case remote::Op::write:
        if (!sim || msg->count != current.size()) {
          s = DaqStatus::write_error;
          break;
        }
        for (std::size_t c = 0; c < current.size(); ++c) current[c] = msg->values[c];
        s = sim->write(current, written);  // advances the plant by one sample period
        for (std::size_t c = 0; c < written.size(); ++c) reply->values[c] = written[c];
        reply->count = static_cast<std::uint16_t>(written.size());
        last_write = now;
        ++st.writes;
        break;
      case remote::Op::zero:
        if (sim && sim->state() == DaqState::active) s = sim->stop();
        break;
      case remote::Op::bye:
        if (!have_owner) break;
        end_session("bye");
        session_ended = true;
        break;
      default:
        s = DaqStatus::wrong_state;
    }
    reply->status = static_cast<std::uint16_t>(s);
    if (op != remote::Op::bye) {
      ::sendto(sock.fd, reply.get(), remote::wire_size(*reply), 0, reinterpret_cast<sockaddr*>(&from), flen);
    }
    if (session_ended && o.once) break;
  }
  return st;
}

}  // namespace smactl::runtime
