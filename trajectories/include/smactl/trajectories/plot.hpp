// Plots with gnuplot (PNG and SVG via gnuplot). gnuplot is optional at run time: the
// caller says what was skipped when it is missing. The program is $SMACTL_GNUPLOT, else gnuplot.
#pragma once

#include <string>

namespace smactl::trajectories {

/// $SMACTL_GNUPLOT if set and non-empty, else "gnuplot".
std::string gnuplot_program();
/// True when gnuplot_program() can be run (looked up with `command -v`).
bool have_gnuplot();
/// 'text' for sh, quotes escaped.
std::string sh_quote(const std::string& s);
/// 'text' for gnuplot ('' escapes a quote).
std::string gp_quote(const std::string& s);

/// Writes `script` to `script_path`, runs gnuplot on it (output discarded) and removes the script
/// when it succeeded; a failed script is kept for inspection. Returns true on success.
bool run_gnuplot(const std::string& script, const std::string& script_path);

/// The gnuplot lines that draw `plot_command` once as PNG and once as SVG (`<base>.png`,
/// `<base>.svg`), `width` x `height` pixels.
std::string png_and_svg(const std::string& base, const std::string& plot_command, int width = 900,
                        int height = 600);

}  // namespace smactl::trajectories
