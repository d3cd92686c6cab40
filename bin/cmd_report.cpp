// `smactl report RUN.csv... -o DIR`: the tables and plots of `smactl demo` for any run logs a user
// brings (from `smactl simulate --schedule`, `smactl run`): RMS and maximum tracking error per
// output, maximum current, wire temperature and heating rate, limits when a rig is given, and per
// run the tracking, input/temperature and hysteresis plots (PNG and SVG).
#include "commands.hpp"
#include "report_rows.hpp"

#include <smactl/models/rig.hpp>
#include <smactl/trajectories/csv.hpp>
#include <smactl/trajectories/report.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <optional>

namespace smactl::cli {

namespace {

namespace fs = std::filesystem;
namespace tr = smactl::trajectories;

struct ReportOptions {
  std::vector<std::string> logs;
  std::string output_dir;
  std::string rig;
  double skip_s = -1;
  std::string title = "smactl run report";
  bool json = false;
  bool no_plots = false;
};

nlohmann::json number_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nullptr; }

}  // namespace

/// One table row per output of a run: shared by `report` and `demo`.
std::vector<std::vector<std::string>> summary_rows(const tr::RunSummary& s,
                                                   const std::vector<std::string>& leading) {
  std::vector<std::vector<std::string>> rows;
  for (std::size_t i = 0; i < s.outputs.size(); ++i) {
    std::vector<std::string> r = leading;
    r.push_back(s.outputs[i]);
    r.push_back(tr::fixed(s.rms[i], 4));
    r.push_back(tr::fixed(s.max_abs[i], 4));
    r.push_back(tr::fixed(s.max_current_A, 3));
    r.push_back(tr::fixed(s.max_temperature_C, 1));
    r.push_back(tr::fixed(s.max_heating_rate_K_per_s, 1));
    r.push_back(!s.limits_ok ? "(no rig)" : *s.limits_ok ? "yes" : "NO: " + s.limit_violations);
    rows.push_back(std::move(r));
  }
  return rows;
}

std::vector<std::string> summary_header(const std::vector<std::string>& leading) {
  std::vector<std::string> h = leading;
  for (const char* c : {"output", "RMS error", "max error", "max current (A)", "max wire (C)",
                        "max heating (K/s)", "limits respected"}) {
    h.push_back(c);
  }
  return h;
}

nlohmann::ordered_json summary_json(const tr::RunSummary& s) {
  nlohmann::ordered_json j;
  j["log"] = s.source;
  j["compared_with"] = s.compared_with;
  j["skip_s"] = s.skip_s;
  j["duration_s"] = s.duration_s;
  for (std::size_t i = 0; i < s.outputs.size(); ++i) {
    j["outputs"][s.outputs[i]] = {
        {"rms", s.rms[i]}, {"max_abs", s.max_abs[i]}, {"error", s.definitions[i]}};
  }
  j["max_current_A"] = s.max_current_A;
  j["max_temperature_C"] = number_or_null(s.max_temperature_C);
  j["max_heating_rate_K_per_s"] = number_or_null(s.max_heating_rate_K_per_s);
  j["limits_ok"] = s.limits_ok ? nlohmann::json(*s.limits_ok) : nullptr;
  if (!s.limit_violations.empty()) j["limit_violations"] = s.limit_violations;
  return j;
}

namespace {

void run_report(const ReportOptions& o) {
  std::optional<tr::RunLimits> limits;
  if (!o.rig.empty()) {
    const models::Rig rig = models::resolve_rig(o.rig);
    limits = tr::RunLimits{rig.limits.max_current_A, rig.limits.max_temperature_C,
                           rig.limits.max_heating_rate_K_per_s};
  }
  tr::Report report(o.title);
  report.paragraph(std::string("Made by smactl report from ") + std::to_string(o.logs.size()) +
                   " run log(s)" +
                   (o.rig.empty() ? "" : " against the limits of rig '" + o.rig + "'") +
                   ". Errors are reference minus the plant's true output where the log has it "
                   "(simulated rig), else minus the measurement; statistics leave out the first "
                   "skip_s seconds (the log's preparation_s unless --skip-s), as smactl run and "
                   "smactl simulate state them.");
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> definitions;    // per row: what minus what, after what
  std::vector<std::string> labels, paths;  // per run: what it is ("thesis OL + PI"), its file
  std::vector<double> skips;
  std::vector<tr::CsvTable> logs;
  std::vector<std::size_t> row_run;  // per row: its run
  nlohmann::ordered_json j;
  j["output_dir"] = o.output_dir;
  j["runs"] = nlohmann::json::array();
  std::vector<std::pair<std::string, tr::RunPlots>> plots;
  for (const std::string& path : o.logs) {
    if (!fs::exists(path)) throw UserError(path + ": no such file");
    tr::CsvTable log;
    tr::RunSummary s;
    try {
      log = tr::read_csv_file(path);
      s = tr::summarize_run(log, o.skip_s, limits);
    } catch (const tr::CsvError& e) {
      throw UserError(e.what());
    }
    const std::string stem = fs::path(path).stem().string();
    labels.push_back(tr::run_label(log, stem));
    paths.push_back(fs::absolute(path).string());
    skips.push_back(s.skip_s);
    auto r = summary_rows(s, {stem, labels.back(), tr::fixed(s.skip_s, 1)});
    rows.insert(rows.end(), r.begin(), r.end());
    row_run.insert(row_run.end(), r.size(), labels.size() - 1);
    definitions.insert(definitions.end(), s.definitions.begin(), s.definitions.end());
    j["runs"].push_back(summary_json(s));

    if (!o.no_plots) {
      plots.emplace_back(stem, tr::write_run_plots(log, fs::absolute(path).string(), o.output_dir,
                                                   stem, labels.back() + " (" + stem + ")"));
    }
    logs.push_back(std::move(log));
  }
  // the same label twice (two runs of one controller): the files tell them apart
  const std::vector<std::string> first_labels = labels;
  for (std::size_t i = 0; i < labels.size(); ++i) {
    if (std::count(first_labels.begin(), first_labels.end(), first_labels[i]) > 1) {
      labels[i] += " (" + fs::path(o.logs[i]).stem().string() + ")";
    }
  }
  for (std::size_t i = 0; i < labels.size(); ++i) j["runs"][i]["label"] = labels[i];
  for (std::size_t i = 0; i < rows.size(); ++i) rows[i][1] = labels[row_run[i]];
  report.heading("Results");
  report.table(summary_header({"run", "what", "skip (s)"}), rows);
  if (!o.no_plots) {  // every run on one plot per output, with the preparation and the error
    const double skip = *std::max_element(skips.begin(), skips.end());
    const auto overlay =
        tr::write_overlay_plots(paths, logs, labels, skip, o.output_dir, "runs", o.title);
    if (!overlay.empty()) report.heading("Runs compared");
    for (const std::string& f : overlay) {
      report.figure(
          fs::path(f).filename().string(),
          "every run against the desired motion, the preparation shaded, and the error below");
      j["overlay_plots"].push_back(f);
    }
  }
  std::string note;
  for (const auto& [stem, p] : plots) {
    report.heading(stem);
    for (const auto& f : {p.tracking, p.inputs, p.hysteresis}) {
      if (!f.empty()) report.figure(fs::path(f).filename().string(), stem + ": " + fs::path(f).stem().string());
    }
    if (!p.note.empty()) note = p.note;
  }
  if (!note.empty()) report.paragraph("Note: " + note);
  report.write(o.output_dir);
  j["report"] = (fs::path(o.output_dir) / "report.md").string();
  if (!note.empty()) j["note"] = note;
  if (o.json) {
    std::cout << j.dump() << "\n";
    return;
  }
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const auto& r = rows[i];
    std::cout << r[0] << " (" << r[1] << "): " << r[3] << " RMS " << r[4] << ", max " << r[5]
              << " (" << definitions[i] << "); max current " << r[6] << " A, max wire " << r[7]
              << " C; limits: " << r[9] << "\n";
  }
  if (!note.empty()) std::cout << "note: " << note << "\n";
  std::cout << "wrote " << (fs::path(o.output_dir) / "report.md").string() << " and report.html\n";
}

}  // namespace

void add_report_commands(CLI::App& app) {
  auto o = std::make_shared<ReportOptions>();
  CLI::App* cmd = app.add_subcommand("report", "Tables and plots of run logs (RMS, max error, limits)");
  cmd->add_option("logs", o->logs, "run logs (CSV: time_s, ref_*, meas_*/true_*, current_*_A, ...)")
      ->required();
  cmd->add_option("-o,--output", o->output_dir, "report directory (report.md, report.html, plots)")
      ->required();
  cmd->add_option("--rig", o->rig, "check the runs against this rig's limits (file or built-in name)");
  cmd->add_option("--skip-s", o->skip_s,
                  "leave the first seconds out of the statistics (default: the log's preparation_s)");
  cmd->add_option("--title", o->title, "report title");
  cmd->add_flag("--no-plots", o->no_plots, "tables only");
  cmd->add_flag("--json", o->json, "print a JSON summary");
  cmd->callback([o] { run_report(*o); });
}

}  // namespace smactl::cli
