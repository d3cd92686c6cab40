// smactl-run: the runtime alone for a bare rig PC (`run` and `rig-sim`), linking only the runtime
// targets, the models (rig files, the simulated backends), yaml-cpp and CLI11: no Ipopt, Ceres
// or NLopt (tests/test_cli_run.cpp checks its link). Exit codes as smactl's: 0 success, 1 a user
// error or a run stopped by a safety policy, 2 a usage error.
#include "commands.hpp"

#include <iostream>

int main(int argc, char** argv) {
  CLI::App app{"smactl-run: play schedules on SMA rigs (the runtime of smactl)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "smactl-run 0.1.0");
  smactl::cli::add_run_commands(app);
  smactl::cli::add_rig_sim_commands(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);
    std::cerr << "smactl-run: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "smactl-run: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
