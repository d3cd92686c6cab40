#include "commands.hpp"

#include <smactl/models/simulate.hpp>
#include <smactl/runtime/closed_loop.hpp>
#include <smactl/runtime/log_sink.hpp>
#include <smactl/runtime/rig_config.hpp>
#include <smactl/runtime/sim_daq.hpp>
#include <smactl/trajectories/schedule.hpp>
#include <smactl/trajectories/csv.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <fstream>
#include <iostream>

namespace smactl::cli {

namespace {

namespace tr = smactl::trajectories;
namespace md = smactl::models;

struct SimulateOptions {
  std::string rig = "mass";
  std::string input, schedule, output;
  std::string controller = "ol+pi";
  std::string pi_reference = "auto";
  bool json = false;
};

/// Reads `time_s` and one current_<channel>_A column per channel (a one-channel rig also takes
/// current_A); checks times and signs with file:line.
md::CurrentSeries read_currents(const tr::CsvTable& in, const md::VirtualRig& rig) {
  md::CurrentSeries s;
  const std::size_t tcol = in.require("time_s");
  std::vector<std::size_t> cols;
  for (const md::ChannelInfo& ch : rig.channels()) {
    const std::string name = "current_" + ch.name + "_A";
    if (auto c = in.find(name)) {
      cols.push_back(*c);
    } else if (rig.channels().size() == 1 && in.find("current_A")) {
      cols.push_back(*in.find("current_A"));
    } else {
      std::string want;
      for (const md::ChannelInfo& c : rig.channels()) want += (want.empty() ? "" : ", ") + ("current_" + c.name + "_A");
      if (rig.channels().size() == 1) want += " (or current_A)";
      std::string have;
      for (const auto& c : in.columns) have += (have.empty() ? "" : ", ") + c;
      throw UserError(in.source + ":" + std::to_string(in.header_line) + ": rig '" +
                      rig.rig().name + "' needs the column(s) " + want + "; the file has " + have);
    }
  }
  if (in.rows.empty()) throw UserError(in.source + ": no data rows");
  for (std::size_t r = 0; r < in.rows.size(); ++r) {
    const double t = in.rows[r][tcol];
    if (r > 0 && !(t > s.time_s.back())) {
      throw UserError(in.source + ":" + std::to_string(in.line_numbers[r]) + ": time_s " +
                      tr::format_number(t) + " is not after the previous row's " +
                      tr::format_number(s.time_s.back()) + " (times must increase)");
    }
    std::vector<double> row;
    for (std::size_t c = 0; c < cols.size(); ++c) {
      const double v = in.rows[r][cols[c]];
      if (!rig.channels()[c].is_signed && v < 0) {
        throw UserError(in.source + ":" + std::to_string(in.line_numbers[r]) + ": column '" +
                        in.columns[cols[c]] + "': current " + tr::format_number(v) +
                        " A is negative, but channel '" + rig.channels()[c].name +
                        "' drives a single wire (only two-wire channels are signed, eq. 3.15)");
      }
      row.push_back(v);
    }
    s.time_s.push_back(t);
    s.current_A.push_back(std::move(row));
  }
  return s;
}

void write_log(const std::string& path, const md::RunLog& log,
               const std::map<std::string, std::string>& meta) {
  std::vector<std::vector<std::string>> rows;
  rows.reserve(log.rows.size());
  for (const auto& r : log.rows) {
    std::vector<std::string> cells;
    cells.reserve(r.size());
    for (double v : r) cells.push_back(tr::format_number(v));
    rows.push_back(std::move(cells));
  }
  std::ofstream out(path);
  if (!out) throw UserError(path + ": cannot write output file");
  tr::write_csv(out, log.columns, rows, meta);
  out.close();
  if (!out) throw UserError(path + ": write failed");
}

void run_simulate(const SimulateOptions& o) {
  if (o.input.empty() == o.schedule.empty()) {
    throw CLI::ValidationError("give exactly one of --input (currents) and --schedule");
  }
  const md::Rig rig = md::resolve_rig(o.rig);
  md::VirtualRig vr(rig);
  md::RunLog log;
  std::map<std::string, std::string> meta = {
      {"rig", rig.name},
      {"rig_type", md::to_string(rig.type)},
      {"material", rig.material.name},
      {"sample_rate_Hz", tr::format_number(rig.sample_rate_Hz)},
      {"mismatch", rig.mismatch.any() ? "yes (seed " + std::to_string(rig.mismatch.seed) + ")" : "none"}};
  std::vector<std::string> tracked_outputs;  // --schedule: "name_unit" of each output with a reference
  double preparation_s = 0;
  std::string run_outcome;               // --schedule: the runtime loop's outcome and events
  std::vector<std::string> run_events;
  if (!o.input.empty()) {
    const tr::CsvTable in = tr::read_csv_file(o.input);
    const md::CurrentSeries currents = read_currents(in, vr);
    log = md::simulate_open_loop(vr, currents);
    meta["input"] = o.input;
    meta["preparation_s"] = "0";  // currents, no reference: nothing to prepare for
  } else {
    const runtime::ControllerMode mode = runtime::parse_controller_mode(o.controller);
    const tr::Schedule s = tr::read_schedule_file(o.schedule);
    if (auto it = s.metadata.find("rig"); it != s.metadata.end() && it->second != rig.name) {
      throw UserError(o.schedule + ": the schedule was made for rig '" + it->second + "', not '" + rig.name + "'");
    }
    try {
      preparation_s = tr::preparation_of(s.metadata, o.schedule);
    } catch (const std::invalid_argument& e) {
      throw UserError(e.what());
    }
    // the runtime's own loop on the sim backend in simulated time: exactly what
    // `smactl run --daq sim` executes, so the two logs are identical (tests/test_cli_run.cpp)
    runtime::RuntimeConfig cfg = runtime::runtime_config(vr);
    cfg.mode = mode;
    cfg.pi_reference = runtime::parse_pi_reference(o.pi_reference);
    runtime::RunSummary summary;
    runtime::MemoryLogSink mem;
    try {
      runtime::ScheduleData data = runtime::schedule_data(s, cfg);
      runtime::SimDaq daq(vr);
      daq.open();
      runtime::SimulatedClock clock;
      runtime::CsvLogSink csv(o.output, runtime::run_log_metadata(rig, o.schedule, s));
      runtime::TeeLogSink tee(csv, mem);
      summary = runtime::run(cfg, std::move(data), daq, clock, tee);
      daq.close();
      if (!csv.ok()) throw UserError(o.output + ": writing the run log failed");
    } catch (const std::invalid_argument& e) {
      throw UserError(e.what());
    } catch (const std::runtime_error& e) {
      throw UserError(e.what());
    }
    log.columns = std::move(mem.columns);
    log.rows = std::move(mem.rows);
    if (summary.zero_row && !log.rows.empty()) log.rows.pop_back();  // the tracking error of the ticks only
    log.saturated_samples = static_cast<int>(summary.saturated_ticks);
    for (const runtime::OutputConfig& out : cfg.outputs) tracked_outputs.push_back(out.name + "_" + out.file_unit);
    run_outcome = summary.outcome;
    run_events = mem.events;
    meta["schedule"] = o.schedule;
    meta["controller"] = runtime::to_string(mode);
  }
  if (o.schedule.empty()) write_log(o.output, log, meta);  // --schedule: written by the runtime's log sink
  if (log.rows.empty()) throw UserError(o.output + ": the run stopped before its first sample (" + run_outcome + ")");

  // summary: first/last/min/max of each true output, hottest wire
  nlohmann::ordered_json j;
  j["rig"] = rig.name;
  j["input"] = o.input.empty() ? o.schedule : o.input;
  j["output"] = o.output;
  j["samples"] = log.rows.size();
  j["saturated_samples"] = log.saturated_samples;
  const auto& first = log.rows.front();
  const auto& last = log.rows.back();
  for (const md::OutputInfo& out : vr.outputs()) {
    const std::string name = "true_" + out.name + "_" + out.file_unit;
    const std::size_t c = log.column(name);
    double lo = first[c], hi = first[c];
    for (const auto& r : log.rows) {
      lo = std::min(lo, r[c]);
      hi = std::max(hi, r[c]);
    }
    j["outputs"][out.name + "_" + out.file_unit] = {{"start", first[c]}, {"end", last[c]}, {"min", lo}, {"max", hi}};
  }
  for (const std::string& w : vr.plant().wire_names()) {
    const std::size_t ct = log.column("temperature_" + w + "_C"), cm = log.column("m_" + w);
    double tmax = first[ct];
    for (const auto& r : log.rows) tmax = std::max(tmax, r[ct]);
    j["wires"][w] = {{"max_temperature_C", tmax}, {"m_start", first[cm]}, {"m_end", last[cm]}};
  }
  if (!run_outcome.empty()) {
    j["outcome"] = run_outcome;
    j["events"] = run_events;
  }
  if (!tracked_outputs.empty()) {
    // the log's tracking error (trajectories/tracking.hpp), as `run` and `report` state it
    j["controller"] = o.controller;
    j["preparation_s"] = preparation_s;
    for (const std::string& out : tracked_outputs) {
      // an open loop's schedule may have no reference for an output: no tracking error to give
      const runtime::TrackingError e = runtime::tracking_error_after(log, out, preparation_s);
      if (e.samples > 0) {
        j["tracking"][out] = {{"rms", e.rms},
                              {"max_abs", e.max_abs},
                              {"samples", e.samples},
                              {"error", e.definition()}};
      }
    }
  }
  if (o.json) {
    std::cout << j.dump() << "\n";
    return;
  }
  std::cout << "simulate: rig '" << rig.name << "' (" << md::to_string(rig.type) << "), "
            << log.rows.size() << " samples at " << rig.sample_rate_Hz << " Hz -> " << o.output << "\n";
  for (const auto& [k, v] : j["outputs"].items()) {
    std::cout << "  " << k << ": start " << v["start"].get<double>() << ", end " << v["end"].get<double>()
              << ", range [" << v["min"].get<double>() << ", " << v["max"].get<double>() << "]\n";
  }
  if (j.contains("tracking")) {
    for (const auto& [k, v] : j["tracking"].items()) {
      std::cout << "  tracking error " << k << " (" << o.controller << "): RMS "
                << v["rms"].get<double>() << ", max " << v["max_abs"].get<double>() << " of "
                << v["error"].get<std::string>() << "\n";
    }
  }
  for (const auto& [k, v] : j["wires"].items()) {
    std::cout << "  wire " << k << ": max " << v["max_temperature_C"].get<double>() << " C, m "
              << v["m_start"].get<double>() << " -> " << v["m_end"].get<double>() << "\n";
  }
  for (const auto& [k, v] : j["wires"].items()) {
    const double tmax = v["max_temperature_C"].get<double>();
    if (tmax > rig.limits.max_temperature_C) {
      std::cout << "  warning: wire " << k << " reached " << tmax << " C, above limits.max_temperature_C "
                << rig.limits.max_temperature_C << " C";
      if (tmax > rig.material.theta_max_C) {
        std::cout << " and outside the material's validated range (up to " << rig.material.theta_max_C << " C)";
      }
      std::cout << "\n";
    }
  }
  for (const std::string& e : run_events) std::cout << "  safety event: " << e << "\n";
  if (!run_outcome.empty() && run_outcome != "completed") {
    std::cout << "  warning: the runtime " << run_outcome << " (zero current from then on; `smactl run` would stop there too)\n";
  }
  if (log.saturated_samples > 0) {
    std::cout << "  warning: the DA clamped the command to the channel's range in " << log.saturated_samples
              << " samples (up to limits.max_current_A " << rig.limits.max_current_A
              << " A; down to zero current on a one-wire channel, where the controller asked to cool faster "
                 "than the wire cools by itself)\n";
  }
}

}  // namespace

void add_simulate_commands(CLI::App& app) {
  auto opts = std::make_shared<SimulateOptions>();
  auto* sim = app.add_subcommand(
      "simulate", "Run currents through the virtual rig (plant with mismatch, sampled sensors, DA)");
  sim->add_option("--rig", opts->rig, "Rig file or built-in rig (mass, bias-spring, differential, finger, beam, frame)")
      ->capture_default_str();
  auto* in = sim->add_option("--input", opts->input, "CSV: time_s and current_<channel>_A per channel")
                 ->check(CLI::ExistingFile);
  auto* sc = sim->add_option("--schedule", opts->schedule, "Schedule CSV (smactl schedule) to run with the controller")
                 ->check(CLI::ExistingFile);
  in->excludes(sc);
  sim->add_option("--controller", opts->controller, "With --schedule: ol (open loop alone), pi (PI alone), ol+pi")
      ->check(CLI::IsMember({"ol", "pi", "ol+pi"}))
      ->capture_default_str();
  sim->add_option("--pi-reference", opts->pi_reference,
                  "With ol+pi: what the PI follows: desired (ref_*), planned (the schedule's pred_*), "
                  "auto (planned for Ipopt schedules)")
      ->check(CLI::IsMember({"auto", "desired", "planned"}))
      ->capture_default_str();
  sim->add_option("-o,--output", opts->output, "Run log CSV")->required();
  sim->add_flag("--json", opts->json, "Print a one-object JSON summary");
  sim->callback([opts] { run_simulate(*opts); });
}

}  // namespace smactl::cli
