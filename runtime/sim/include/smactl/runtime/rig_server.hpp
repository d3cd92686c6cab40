// `smactl rig-sim`: serves a virtual rig to the sim-remote backend (runtime/remote.hpp) over
// loopback UDP, in another process. It answers each call at once and advances its plant by one
// sample period per write, so the runtime's clock paces it. A watchdog sets the current to
// zero when no write came for watchdog_s while a session is active.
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
};

struct RigServerStats {
  long sessions = 0, reads = 0, writes = 0, watchdog_trips = 0;
};

/// Serves until SIGINT/SIGTERM (install_stop_signals), a bye with `once`, or idle_exit_s.
/// Throws std::runtime_error when the socket cannot be bound (names address and port).
RigServerStats serve_rig(const models::Rig& rig, const RigServerOptions& options,
                         const std::function<void(int port)>& on_bound, std::ostream& log);

}  // namespace smactl::runtime
