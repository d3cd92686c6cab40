// Reports of run logs (docs/formats.md, run log): tracking statistics, limit checks, plots, and
// a small document rendered as Markdown and HTML. Used by `smactl report` and `smactl demo`.
#pragma once

#include <smactl/trajectories/csv.hpp>

#include <optional>
#include <string>
#include <vector>

namespace smactl::trajectories {

/// The rig's hard limits, to check a run against.
struct RunLimits {
  double max_current_A = 0;
  double max_temperature_C = 0;
  double max_heating_rate_K_per_s = 0;
};

/// What a run log says about tracking and limits.
struct RunSummary {
  std::string source;                ///< the log file
  std::vector<std::string> outputs;  ///< reference columns without "ref_", e.g. q_mm
  std::string compared_with;         ///< "true" (simulated plant's truth) or "meas" (sensors)
  std::vector<double> rms,
      max_abs;  ///< per output, file units, after skip_s (trajectories/tracking.hpp)
  std::vector<std::string>
      definitions;  ///< per output: "ref_q_mm - true_q_mm after the first 12 s ..."
  double skip_s = 0;                 ///< leading time left out of the statistics
  double duration_s = 0;
  double max_current_A = 0;          ///< max |current_*_A| over the whole run
  double max_temperature_C = 0;      ///< NaN when the log has no wire temperatures
  double max_heating_rate_K_per_s = 0;  ///< max over wires of dθ/dt between samples; NaN if none
  std::optional<bool> limits_ok;     ///< when limits were given
  std::string limit_violations;      ///< which limits failed, with values
};

/// Summarises a run log. Each `ref_X` column is compared with `true_X` when the log has it
/// (simulated rig), else with `meas_X`. `skip_s` < 0 means: the log's `# preparation_s:` (or
/// `# skip_s:`) metadata, else 0. Throws CsvError naming the file when there is no `time_s`, no
/// `ref_*` column with a partner, or no row after the skipped time.
RunSummary summarize_run(const CsvTable& log, double skip_s = -1,
                         const std::optional<RunLimits>& limits = std::nullopt);

/// Plot files of one run, empty when gnuplot is missing (then `note` says so).
struct RunPlots {
  std::string tracking, inputs, hysteresis;  ///< PNG paths (an SVG beside each)
  std::string note;
};

/// Writes `<dir>/<stem>-tracking`, `-inputs` (currents and wire temperatures over time) and
/// `-hysteresis` (output against each wire's temperature) as PNG and SVG, reading `log_path`
/// (the CSV `log` came from) directly.
RunPlots write_run_plots(const CsvTable& log, const std::string& log_path, const std::string& dir,
                         const std::string& stem, const std::string& title);

/// Several runs of the same trajectory with different controllers: desired against realised of
/// the first output, one line per run. `labels` one per run. Returns the PNG path or "".
std::string write_comparison_plot(const std::vector<std::string>& log_paths,
                                  const std::vector<CsvTable>& logs,
                                  const std::vector<std::string>& labels, const std::string& dir,
                                  const std::string& stem, const std::string& title);

/// What a run log is, for a plot's key and the report's tables: "thesis OL + PI", "Ipopt OL",
/// "PI alone" from its `# schedule_method:` and `# controller:` metadata (smactl run, simulate);
/// `fallback` (e.g. the file's stem) when it states neither.
std::string run_label(const CsvTable& log, const std::string& fallback);

/// A plot series' name for a log column: "temperature of wire top" for temperature_top_C,
/// "current of channel pair" for current_pair_A, the column itself otherwise.
std::string series_label(const std::string& column);

/// Every run on one plot per output (at most four outputs): the desired motion (the first run's
/// reference) and each run's realised output (true_X where its log has it, else meas_X) labelled
/// `labels`, the preparation (the first `skip_s` seconds) shaded, and below an error panel with
/// ref - realised of each run. `<dir>/<stem>-<output>` PNG and SVG; returns the PNG paths, none
/// without gnuplot or outputs.
std::vector<std::string> write_overlay_plots(const std::vector<std::string>& log_paths,
                                             const std::vector<CsvTable>& logs,
                                             const std::vector<std::string>& labels, double skip_s,
                                             const std::string& dir, const std::string& stem,
                                             const std::string& title);

/// A report: headings, paragraphs, tables and figures, rendered as Markdown and HTML.
class Report {
 public:
  explicit Report(std::string title) : title_(std::move(title)) {}
  void heading(const std::string& text);
  void paragraph(const std::string& text);
  void table(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows);
  /// An image, path relative to the report's directory.
  void figure(const std::string& path, const std::string& caption);
  std::string markdown() const;
  std::string html() const;
  /// Writes `<dir>/report.md` and `<dir>/report.html`; throws std::runtime_error naming the file.
  void write(const std::string& dir) const;

 private:
  struct Block {
    enum Kind { heading, paragraph, table, figure } kind;
    std::string text, caption;
    std::vector<std::string> header;
    std::vector<std::vector<std::string>> rows;
  };
  std::string title_;
  std::vector<Block> blocks_;
};

/// Fixed-point text with `digits` decimals; "nan" for a NaN.
std::string fixed(double v, int digits);

}  // namespace smactl::trajectories
