// `smactl rig-sim --rig R [--port P]`: serves the simulated rig to `smactl run --daq sim-remote`
// over loopback UDP in its own process (runtime/sim/rig_server.hpp, docs/runtime.md).
#include "commands.hpp"

#include <smactl/runtime/loop.hpp>
#include <smactl/runtime/rig_server.hpp>

#include <filesystem>
#include <fstream>
#include <iostream>

namespace smactl::cli {

namespace {

struct RigSimOptions {
  std::string rig, port_file;
  smactl::runtime::RigServerOptions server;
};

void run_rig_sim(const RigSimOptions& o) {
  const smactl::models::Rig rig = [&] {
    try {
      return smactl::models::resolve_rig(o.rig);
    } catch (const smactl::models::RigError& e) {
      throw UserError(e.what());
    }
  }();
  smactl::runtime::install_stop_signals();
  const auto bound = [&](int port) {
    std::cout << "rig-sim: rig '" << rig.name << "' on " << o.server.bind_address << ":" << port << std::endl;
    if (!o.port_file.empty()) {
      const std::string tmp = o.port_file + ".tmp";
      {
        std::ofstream f(tmp);
        f << port << "\n";
        if (!f) throw UserError(o.port_file + ": cannot write the port file");
      }
      std::filesystem::rename(tmp, o.port_file);  // appears complete or not at all
    }
  };
  try {
    smactl::runtime::serve_rig(rig, o.server, bound, std::cerr);
  } catch (const std::runtime_error& e) {
    throw UserError(e.what());
  }
}

}  // namespace

void add_rig_sim_commands(CLI::App& app) {
  auto o = std::make_shared<RigSimOptions>();
  auto* r = app.add_subcommand("rig-sim", "Serve the simulated rig to `run --daq sim-remote` (loopback UDP)");
  r->add_option("--rig", o->rig, "Rig file or built-in rig")->required();
  r->add_option("--port", o->server.port, "UDP port (0: any free one, printed and written to --port-file)")
      ->check(CLI::Range(0, 65535))
      ->capture_default_str();
  r->add_option("--bind", o->server.bind_address, "Address to listen on (loopback: 127.x.x.x)")->capture_default_str();
  r->add_flag("--allow-non-loopback", o->server.allow_non_loopback,
              "Allow a --bind address outside 127.0.0.0/8 (the protocol has no authentication: anyone who reaches "
              "the port drives the rig's current)");
  r->add_option("--session-timeout-s", o->server.session_timeout_s,
                "A session whose client is silent this long may be replaced by another client's hello")
      ->check(finite_number(false))
      ->capture_default_str();
  r->add_option("--port-file", o->port_file, "Write the bound port to this file");
  r->add_flag("--once", o->server.once, "Exit when the first session ends");
  r->add_option("--watchdog-s", o->server.watchdog_s, "Zero the current after this long without a write")
      ->check(finite_number(true))
      ->capture_default_str();
  r->add_option("--idle-exit-s", o->server.idle_exit_s, "Exit after this long without any message (0: never)")
      ->check(finite_number(true))
      ->capture_default_str();
  r->callback([o] { run_rig_sim(*o); });
}

}  // namespace smactl::cli
