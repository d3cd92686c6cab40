// `smactl rig-sim`: serves a virtual rig to the sim-remote backend (runtime/remote.hpp) over
// loopback UDP, in another process. It answers each call at once and advances its plant by one
// sample period per write, so the runtime's clock paces it. A watchdog sets the current to
// zero when no write came for watchdog_s while a session is active.
//
// One session at a time: the client whose hello opened it (address and port) owns it until its
// bye or until session_timeout_s pass without a message from it. Any other client's messages,
// hello included, get a refusal (status wrong_state, the reason in the text) and change nothing.
// Every datagram is checked against its own count and text_size before anything in it is used
// (remote::check_received); replies never exceed remote::kMaxValues values. Binding to an
// address outside 127.0.0.0/8 is refused unless allow_non_loopback is set (then warned): the
// protocol has no authentication, and whoever reaches the port drives the rig's current.
#pragma once

#include <smactl/models/rig.hpp>

#include <functional>
#include <ostream>
#include <string>

namespace smactl::runtime {

struct RigServerOptions {
  std::string bind_address = "127.0.0.1";
  int port = 47110;           ///< 0: the system picks one (on_bound is told)
  bool once = false;          ///< exit after the first session ends (bye)
  double watchdog_s = 0.5;
  double idle_exit_s = 0;     ///< > 0: exit after this long without any message
  double session_timeout_s = 2.0;  ///< the owner silent this long: another client's hello may start a session
  bool allow_non_loopback = false; ///< bind_address outside 127.0.0.0/8 allowed (with a warning)
};

struct RigServerStats {
  long sessions = 0, reads = 0, writes = 0, watchdog_trips = 0;
  long refused = 0;    ///< messages from a client that does not own the running session
  long malformed = 0;  ///< datagrams refused by remote::check_received
};

/// Serves until SIGINT/SIGTERM (install_stop_signals), a bye with `once`, or idle_exit_s.
/// Throws std::runtime_error when the socket cannot be bound (names address and port), or the
/// address is not loopback without allow_non_loopback.
RigServerStats serve_rig(const models::Rig& rig, const RigServerOptions& options,
                         const std::function<void(int port)>& on_bound, std::ostream& log);

}  // namespace smactl::runtime
