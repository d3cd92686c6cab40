// Plots with gnuplot (PNG and SVG via gnuplot). gnuplot is optional at run time: the
// caller says what was skipped when it is missing. The program is $SMACTL_GNUPLOT, else gnuplot.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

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

/// One series of plot_against_time: a 1-based column of the CSV file.
struct PlotSeries {
  std::size_t column = 0;
  std::string title;
  bool right_axis = false;  ///< drawn as steps on the right axis (a current held per sample)
  bool points = false;      ///< points (measurements) instead of lines
  std::string colour;       ///< '#rrggbb', empty: gnuplot's
};

/// Series of a CSV file (a header row, comma separated) against its first column, time in s:
/// the left-axis series (temperatures) and the right-axis ones as steps, whose axis runs from
/// -5 % to 115 % of `right_max` so that a current held at its largest or at zero is drawn inside
/// the frame, not on it. Writes `<base>.png` and `<base>.svg`; returns false when gnuplot failed
/// (the script is kept beside them).
bool plot_against_time(const std::string& csv_path, const std::string& base,
                       const std::string& title, const std::string& left_label,
                       const std::string& right_label, double right_max,
                       const std::vector<PlotSeries>& series);

}  // namespace smactl::trajectories
