// smactl: the command-line front end. Exit codes: 0 success, 1 a user error while running (bad
// file, bad value: the message names where), 2 a usage error (unknown verb, bad flag).
#include "commands.hpp"

#include <smactl/models/material.hpp>
#include <smactl/trajectories/csv.hpp>

#include <iostream>
#include <string>

namespace {

/// The verb path before the first option: finds a word where a subcommand is expected that
/// names none (CLI11 itself would only say "A subcommand is required"). Returns the app whose
/// subcommand is unknown and sets `word` to the full verb path, e.g. "model bogus".
CLI::App* unknown_verb(CLI::App& app, int argc, char** argv, std::string& word) {
  CLI::App* current = &app;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg.empty() || arg[0] == '-') return nullptr;  // options: CLI11 checks the rest
    if (current->get_subcommands({}).empty()) return nullptr;
    word += (word.empty() ? "" : " ") + arg;
    CLI::App* sub = nullptr;
    try {
      sub = current->get_subcommand(arg);
    } catch (const CLI::OptionNotFound&) {
      return current;
    }
    current = sub;
  }
  return nullptr;
}

/// The deepest subcommand the parse selected: its help is the usage that applies.
const CLI::App* selected(const CLI::App& app) {
  const CLI::App* current = &app;
  while (!current->get_subcommands().empty()) current = current->get_subcommands().front();
  return current;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"smactl: identify, schedule and run shape-memory-alloy wire actuators"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "smactl 0.1.0");
  smactl::cli::add_model_commands(app);
  smactl::cli::add_material_commands(app);
  smactl::cli::add_rig_commands(app);
  smactl::cli::add_simulate_commands(app);
  smactl::cli::add_schedule_commands(app);
  smactl::cli::add_tune_commands(app);
  smactl::cli::add_trajectory_commands(app);
  smactl::cli::add_identify_commands(app);
  smactl::cli::add_run_commands(app);
  smactl::cli::add_rig_sim_commands(app);
  smactl::cli::add_report_commands(app);
  smactl::cli::add_demo_commands(app);
  smactl::cli::add_camera_commands(app);
  std::string verb;
  if (const CLI::App* parent = unknown_verb(app, argc, argv, verb)) {
    std::cerr << "smactl: unknown command '" << verb << "'\n\n" << parent->help();
    return 2;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
    std::cerr << "smactl: " << e.what() << "\n\n" << selected(app)->help();
    return 2;
  } catch (const std::exception& e) {
    // Errors raised while a subcommand runs from its callback.
    std::cerr << "smactl: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
