// Subcommand registration for the smactl CLI. Each cmd_*.cpp adds its verbs to the app and
// runs them through the libraries; this layer only parses, calls and prints.
#pragma once

#include <smactl/common/input.hpp>

#include <CLI/CLI.hpp>

#include <string>

namespace smactl::cli {

void add_model_commands(CLI::App& app);
void add_material_commands(CLI::App& app);
/// `rig check` (bin/cmd_rig.cpp)
void add_rig_commands(CLI::App& app);
void add_simulate_commands(CLI::App& app);
void add_schedule_commands(CLI::App& app);
void add_tune_commands(CLI::App& app);
void add_trajectory_commands(CLI::App& app);
/// `identify` (bin/cmd_identify.cpp): adds `tensile` and calls add_identify_thermal_subcommands.
void add_identify_commands(CLI::App& app);
/// `identify thermal|beam-thermal` (bin/cmd_identify_thermal.cpp), added to `identify`.
void add_identify_thermal_subcommands(CLI::App* identify);
/// `run` (bin/cmd_run.cpp) and `rig-sim` (bin/cmd_rig_sim.cpp): the runtime; also in smactl-run.
void add_run_commands(CLI::App& app);
void add_rig_sim_commands(CLI::App& app);
/// `report` (bin/cmd_report.cpp): tables and plots of run logs.
void add_report_commands(CLI::App& app);
/// `demo` (bin/cmd_demo.cpp): identify, tune, schedule, run and report on the built-in rigs.
void add_demo_commands(CLI::App& app);
/// `camera render|measure|calibrate` (bin/cmd_camera.cpp): the frame's camera (docs/camera.md).
void add_camera_commands(CLI::App& app);

/// The unit of an RMS of a schedule file's output column (file unit "per_m" is 1/m).
inline std::string rms_unit(const std::string& file_unit) { return file_unit == "per_m" ? "1/m" : file_unit; }

/// A number option checked by the strict parser (smactl/common/input.hpp): finite, no trailing
/// text, > 0 (or >= 0 with allow_zero). CLI11's PositiveNumber lets "nan" through (NaN <= 0 is false).
inline CLI::Validator finite_number(bool allow_zero) {
  return CLI::Validator(
      [allow_zero](std::string& s) -> std::string {
        const smactl::input::Number v = smactl::input::parse_number(s);
        if (!v) return smactl::input::number_problem(s, v.error);
        if (allow_zero ? v.value < 0 : !(v.value > 0)) return "'" + s + (allow_zero ? "' must be >= 0" : "' must be > 0");
        return {};
      },
      allow_zero ? "FINITE >= 0" : "FINITE > 0");
}

/// A user-caused failure: printed as "smactl: error: ..." with exit code 1.
struct UserError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace smactl::cli
