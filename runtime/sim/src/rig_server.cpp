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
  auto last_msg = clock::now(), last_write = clock::now();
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
    last_msg = now;
    reply->magic = remote::kMagic;
    reply->seq = msg->seq;
    reply->op = msg->op;
    reply->count = 0;
    reply->text_size = 0;
    DaqStatus s = DaqStatus::ok;
    bool end_session = false;
    switch (static_cast<remote::Op>(msg->op)) {
      case remote::Op::hello: {
        sim = std::make_unique<SimDaq>(vr);
        vr.reset();
        s = sim->open();
        if (s == DaqStatus::ok) s = sim->configure(cfg);
        diag.assign(sim->diagnostic_names().size(), 0);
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
        log << "rig-sim: session " << st.sessions << " (rig '" << rig.name << "')\n";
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
        if (sim) sim->close();
        sim.reset();
        end_session = true;
        log << "rig-sim: session ended (" << st.reads << " reads, " << st.writes << " writes)\n";
        break;
      default:
        s = DaqStatus::wrong_state;
    }
    reply->status = static_cast<std::uint16_t>(s);
    if (static_cast<remote::Op>(msg->op) != remote::Op::bye) {
      ::sendto(sock.fd, reply.get(), remote::wire_size(*reply), 0, reinterpret_cast<sockaddr*>(&from), flen);
    }
    if (end_session && o.once) break;
  }
  return st;
}

}  // namespace smactl::runtime
