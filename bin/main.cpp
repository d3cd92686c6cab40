// smactl: the command-line front end. Exit codes: 0 success, 1 a user error while running (bad
// file, bad value: the message names where), 2 a usage error (unknown verb, bad flag).
#include "commands.hpp"

#include <smactl/models/material.hpp>
#include <smactl/trajectories/csv.hpp>

#include <iostream>

int main(int argc, char** argv) {
  CLI::App app{"smactl: identify, schedule and run shape-memory-alloy wire actuators"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "smactl 0.1.0");
  smactl::cli::add_model_commands(app);
  smactl::cli::add_material_commands(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
    std::cerr << "smactl: " << e.what() << "\n\n" << app.help() ;
    return 2;
  } catch (const std::exception& e) {
    // Errors raised while a subcommand runs from its callback.
    std::cerr << "smactl: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
