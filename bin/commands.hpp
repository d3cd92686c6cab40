// Subcommand registration for the smactl CLI. Each cmd_*.cpp adds its verbs to the app and
// runs them through the libraries; this layer only parses, calls and prints.
#pragma once

#include <CLI/CLI.hpp>

namespace smactl::cli {

void add_model_commands(CLI::App& app);
void add_material_commands(CLI::App& app);
void add_simulate_commands(CLI::App& app);
void add_schedule_commands(CLI::App& app);
void add_tune_commands(CLI::App& app);
void add_trajectory_commands(CLI::App& app);
/// `identify` (bin/cmd_identify.cpp): adds `tensile` and calls add_identify_thermal_subcommands.
void add_identify_commands(CLI::App& app);
/// `identify thermal|beam-thermal` (bin/cmd_identify_thermal.cpp), added to `identify`.
void add_identify_thermal_subcommands(CLI::App* identify);

/// A user-caused failure: printed as "smactl: error: ..." with exit code 1.
struct UserError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace smactl::cli
