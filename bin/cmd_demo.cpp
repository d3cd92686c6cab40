// `smactl demo -o DIR [--quick]`: the users' three jobs end to end (README, docs/demo.md).
//
// The story: the user's rigs are the thesis rigs (built in) and the sample logs of their wire are
// in examples/logs/rig-wire/ (made from the rigs' true wire, niti-default with tau 4.0 s,
// c 250 K/A^2, ambient 22 C, plus noise: scripts/make-synthetic-logs.sh with MATERIAL/OUT and
// scripts/make-rig-wire-transients.sh). The demo
//   1. identifies the material from the tensile logs and tau, c, ambient from the transients;
//   2. tunes PI gains (gain margin 2.5, §3.2.1) on the identified model, and computes schedules
//      for the thesis test trajectories with the inverse model and with Ipopt, on that model;
//   3. runs each on the simulated rig (the built-in rig: the TRUE wire, plus the rig file's
//      default mismatch), through the runtime's PI: PI alone, thesis open loop + PI, Ipopt + PI;
//   4. writes DIR/report.md and DIR/report.html with the results table and plots.
// So the schedules never see the truth: what identification misses shows up on the rig.
#include "commands.hpp"
#include "report_rows.hpp"

#include <smactl/identify/tensile.hpp>
#include <smactl/identify/thermal.hpp>
#include <smactl/models/material.hpp>
#include <smactl/models/rig.hpp>
#include <smactl/models/virtual_rig.hpp>
#include <smactl/optimizer/inverse_model.hpp>
#include <smactl/optimizer/ipopt_schedule.hpp>
#include <smactl/optimizer/linear_models.hpp>
#include <smactl/runtime/closed_loop.hpp>
#include <smactl/trajectories/csv.hpp>
#include <smactl/trajectories/plot.hpp>
#include <smactl/trajectories/report.hpp>
#include <smactl/trajectories/schedule.hpp>
#include <smactl/trajectories/trajectory.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

#ifndef SMACTL_EXAMPLES_DIR
#define SMACTL_EXAMPLES_DIR "examples"
#endif

namespace smactl::cli {

namespace {

namespace fs = std::filesystem;
namespace id = smactl::identify;
namespace md = smactl::models;
namespace op = smactl::optimizer;
namespace rt = smactl::runtime;
namespace tr = smactl::trajectories;

struct DemoOptions {
  std::string output_dir;
  std::string examples_dir = SMACTL_EXAMPLES_DIR;
  bool quick = false;
  bool json = false;
};

/// Progress lines: elapsed time, step, what. On stderr with --json (stdout is the JSON).
class Progress {
 public:
  explicit Progress(bool to_stderr) : os_(to_stderr ? std::cerr : std::cout) {}
  void operator()(int step, const std::string& what) {
    os_ << "[" << std::setw(6) << std::fixed << std::setprecision(1) << elapsed_s() << " s] step "
        << step << "/4 " << what << std::endl;
  }
  double elapsed_s() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  std::ostream& os_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

std::vector<std::string> files_matching(const fs::path& dir, const std::string& prefix) {
  std::vector<std::string> out;
  if (!fs::is_directory(dir)) throw UserError(dir.string() + ": sample log directory not found (--examples)");
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (name.rfind(prefix, 0) == 0 && e.path().extension() == ".csv") out.push_back(e.path().string());
  }
  std::sort(out.begin(), out.end());
  if (out.empty()) throw UserError(dir.string() + ": no " + prefix + "*.csv sample logs");
  return out;
}

double metadata_number(const std::string& path, const std::string& key) {
  const tr::CsvTable t = tr::read_csv_file(path);
  const std::optional<double> v = tr::metadata_number(t.metadata, key, path);
  if (!v) throw UserError(path + ": metadata '# " + key + ":' missing");
  return *v;
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw UserError(path.string() + ": cannot write");
  out << text;
  if (!out) throw UserError(path.string() + ": write failed");
}

void write_log(const fs::path& path, const md::RunLog& log,
               const std::map<std::string, std::string>& meta) {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw UserError(path.string() + ": cannot write");
  tr::write_numeric_csv(out, log.columns, log.rows, meta);
  if (!out) throw UserError(path.string() + ": write failed");
}

void write_schedule_file(const fs::path& path, const tr::Schedule& s) {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw UserError(path.string() + ": cannot write");
  tr::write_schedule(out, s);
  if (!out) throw UserError(path.string() + ": write failed");
}

/// The wire a rig is built with: material and lumped thermal parameters.
struct Wire {
  md::Material material;
  double tau_s = 0, c_K_per_A2 = 0, ambient_C = 0;
};

md::Rig with_wire(md::Rig rig, const Wire& w) {
  rig.material = w.material;
  rig.wire.tau_s = w.tau_s;
  rig.wire.c_K_per_A2 = w.c_K_per_A2;
  rig.ambient_C = w.ambient_C;
  return rig;
}

struct TrajectoryCase {
  std::string shape;
  double period_s = 10;
  int periods = 4;
};

double offset_mm(const std::string& rig) { return rig == "differential" ? 3.8 : 6.0; }

/// Thermal fit plot: measured and fitted temperature and the current of every log.
std::string thermal_plot(const id::ThermalFit& fit, const std::vector<id::TransientLog>& logs,
                         const fs::path& dir) {
  if (!tr::have_gnuplot()) return "";
  std::ostringstream plot;
  plot << "set datafile separator ','\nset datafile columnheaders\nset grid\nset key below\n"
       << "set title 'identify thermal: measured and fitted wire temperature (lumped 2.39)'\n"
       << "set xlabel 'time (s)'\nset ylabel 'temperature (C)'\n";
  std::string cmd = "plot ";
  for (std::size_t i = 0; i < logs.size() && i < fit.report.logs.size(); ++i) {
    const id::TransientFit& f = fit.report.logs[i];
    const fs::path csv = dir / ("thermal-fit-" + fs::path(logs[i].source).stem().string() + ".csv");
    std::vector<std::vector<double>> rows;
    for (std::size_t k = 0; k < f.time_s.size(); ++k) {
      rows.push_back({f.time_s[k], f.measured[0][k], f.fitted[0][k]});
    }
    std::ofstream out(csv, std::ios::binary);
    tr::write_numeric_csv(out, {"time_s", "measured_C", "fitted_C"}, rows, {{"log", logs[i].source}});
    out.close();
    const std::string name = fs::path(logs[i].source).stem().string();
    cmd += (i ? ", " : "") + tr::gp_quote(csv.string()) + " using 1:2 with points pt 7 ps 0.2 title " +
           tr::gp_quote(name + " measured") + ", '' using 1:3 with lines lw 2 title " +
           tr::gp_quote(name + " fitted");
  }
  const std::string base = (dir / "thermal-fit").string();
  return tr::run_gnuplot(plot.str() + tr::png_and_svg(base, cmd, 1000, 600), base + ".gp")
             ? base + ".png"
             : "";
}

std::string rel(const std::string& path, const fs::path& dir) {
  return path.empty() ? "" : fs::relative(path, dir).string();
}

void run_demo(const DemoOptions& o) {
  Progress progress(o.json);
  const fs::path out_dir = o.output_dir;
  const fs::path id_dir = out_dir / "identify", sched_dir = out_dir / "schedules",
                 run_dir = out_dir / "runs", plot_dir = out_dir / "plots";
  for (const fs::path& d : {out_dir, id_dir, sched_dir, run_dir, plot_dir}) {
    std::error_code ec;
    fs::create_directories(d, ec);
    if (!fs::is_directory(d)) throw UserError(d.string() + ": cannot create directory");
  }
  const fs::path logs_dir = fs::path(o.examples_dir) / "logs" / "rig-wire";
  tr::Report report(std::string("smactl demo") + (o.quick ? " (quick)" : ""));
  nlohmann::ordered_json j;
  j["output_dir"] = o.output_dir;
  j["quick"] = o.quick;

  // ---- 1. identify
  progress(1, "identify: tensile logs (Ceres, multi-start)");
  const std::vector<std::string> tensile_paths = files_matching(logs_dir, "tensile-");
  std::vector<id::TensileLog> tensile_logs;
  for (const auto& p : tensile_paths) tensile_logs.push_back(id::read_tensile_log(p));
  id::TensileFitOptions tfo;
  tfo.name = "identified";
  const id::TensileFitResult tfit = id::fit_tensile(tensile_logs, tfo);
  write_text(id_dir / "material.yaml",
             id::material_file_header(tfit, "smactl demo") + md::to_yaml(tfit.material));
  const id::PlotOutput tplots = id::write_fit_plots(tfit, tensile_logs, plot_dir.string(), "tensile-fit");
  // the logs' metadata names the material they were made from: "niti-default (examples/...)"
  std::string truth_name = tr::read_csv_file(tensile_paths.front()).metadata["material"];
  truth_name = truth_name.substr(0, truth_name.find(' '));
  const md::Material truth_material = md::load_material_file(
      (fs::path(o.examples_dir) / "materials" / (truth_name + ".yaml")).string());
  double worst_vs_truth_MPa = 0;
  for (const auto& log : tensile_logs) {
    const auto a = id::predict_stress_Pa(tfit.material, log), b = id::predict_stress_Pa(truth_material, log);
    for (std::size_t k = 0; k < a.size(); ++k) worst_vs_truth_MPa = std::max(worst_vs_truth_MPa, std::abs(a[k] - b[k]) * 1e-6);
  }
  progress(1, "identify: tensile fit RMS " + tr::fixed(tfit.rms_MPa, 2) + " MPa over " +
                  std::to_string(tfit.residuals) + " samples; heating transients (lumped 2.39)");
  const std::vector<std::string> transient_paths = files_matching(logs_dir, "transient-");
  std::vector<id::TransientLog> transients;
  for (const auto& p : transient_paths) transients.push_back(id::read_transient_log(p));
  const id::ThermalFit thfit = id::fit_lumped_thermal(transients);
  write_text(id_dir / "thermal.yaml", id::to_thermal_yaml(thfit));
  const std::string thermal_png = thermal_plot(thfit, transients, plot_dir);
  Wire truth{truth_material, metadata_number(transient_paths.front(), "true_tau_s"),
             metadata_number(transient_paths.front(), "true_c_K_per_A2"),
             metadata_number(transient_paths.front(), "true_ambient_C")};
  Wire model{tfit.material, thfit.model.tau_s, thfit.model.c_K_per_A2, thfit.model.ambient_C};
  auto sigma_of = [&](const std::string& name) {
    for (const auto& p : thfit.report.parameters) if (p.name == name) return p.sigma;
    return std::nan("");
  };
  progress(1, "identify: tau " + tr::fixed(model.tau_s, 3) + " s, c " + tr::fixed(model.c_K_per_A2, 2) +
                  " K/A^2, ambient " + tr::fixed(model.ambient_C, 2) + " C");

  report.heading("1. Identification from the sample logs");
  report.paragraph("The sample logs in examples/logs/rig-wire/ were made from the built-in rigs' "
                   "true wire: material " + truth_name + " (examples/materials/), tau " +
                   tr::fixed(truth.tau_s, 2) + " s, c " + tr::fixed(truth.c_K_per_A2, 1) +
                   " K/A^2, ambient " + tr::fixed(truth.ambient_C, 1) +
                   " C, with measurement noise (2 MPa, 0.1 K). The identified values below are "
                   "the MODEL every schedule is computed with; the simulated rigs run the TRUE "
                   "wire with the rig file's mismatch on top.");
  report.table({"quantity", "identified", "sigma", "true", "unit"},
               {{"tensile fit RMS (" + std::to_string(tensile_logs.size()) + " logs)", tr::fixed(tfit.rms_MPa, 3), "", "", "MPa"},
                {"identified vs true material, worst stress over the logs", tr::fixed(worst_vs_truth_MPa, 2), "", "0", "MPa"},
                {"tau", tr::fixed(model.tau_s, 4), tr::fixed(sigma_of("tau_s"), 4), tr::fixed(truth.tau_s, 4), "s"},
                {"c", tr::fixed(model.c_K_per_A2, 3), tr::fixed(sigma_of("c_K_per_A2"), 3), tr::fixed(truth.c_K_per_A2, 3), "K/A^2"},
                {"ambient", tr::fixed(model.ambient_C, 3), tr::fixed(sigma_of("ambient_C"), 3), tr::fixed(truth.ambient_C, 3), "C"},
                {"thermal fit residual sigma", tr::fixed(thfit.report.residual_sigma_K, 4), "", "", "K"}});
  for (const auto& f : tplots.files) {
    if (fs::path(f).extension() == ".png") report.figure(rel(f, out_dir), "tensile fit: " + fs::path(f).stem().string());
  }
  if (!thermal_png.empty()) report.figure(rel(thermal_png, out_dir), "thermal fit: measured and fitted temperatures");
  j["identify"] = {{"tensile_rms_MPa", tfit.rms_MPa},
                   {"material_worst_vs_truth_MPa", worst_vs_truth_MPa},
                   {"tau_s", model.tau_s}, {"c_K_per_A2", model.c_K_per_A2}, {"ambient_C", model.ambient_C},
                   {"true", {{"tau_s", truth.tau_s}, {"c_K_per_A2", truth.c_K_per_A2}, {"ambient_C", truth.ambient_C}}}};

  // ---- 2..3 per rig: tune, schedule, run
  const std::vector<std::string> rigs = o.quick ? std::vector<std::string>{"mass"}
                                                : std::vector<std::string>{"mass", "bias-spring", "differential"};
  const std::vector<TrajectoryCase> cases =
      o.quick ? std::vector<TrajectoryCase>{{"sinusoid", 10, 3}, {"sawtooth", 10, 3}}
              : std::vector<TrajectoryCase>{{"sinusoid", 10, 4}, {"sawtooth", 10, 4}, {"block", 10, 4}};
  std::vector<std::vector<std::string>> gain_rows, result_rows;
  j["runs"] = nlohmann::json::array();
  struct Figure { std::string path, caption; };
  std::vector<Figure> figures;
  for (const std::string& rig_name : rigs) {
    const md::Rig builtin = md::resolve_rig(rig_name);
    md::Rig model_rig = with_wire(builtin, model), truth_rig = builtin;
    progress(2, rig_name + ": PI gains by gain margin 2.5 on the identified model");
    try {
      const auto channels = op::linearised_channels(model_rig);
      for (std::size_t c = 0; c < channels.size(); ++c) {
        const op::ChannelTuning t = op::tune_gain_margin(channels[c], 2.5);
        model_rig.pi[c] = t.chosen;
        truth_rig.pi[c] = t.chosen;
        gain_rows.push_back({rig_name, channels[c].name,
                             tr::fixed(t.chosen.kp, 2) + " A^2/" + channels[c].output_unit,
                             tr::fixed(t.chosen.ti_s, 3),
                             tr::fixed(t.transformation.chosen.bandwidth_rad_per_s, 3),
                             tr::fixed(t.elastic.chosen.bandwidth_rad_per_s, 4), "gain margin 2.5"});
      }
    } catch (const std::invalid_argument& e) {
      // The Table 3.2 method takes the extreme moduli over 20-100 C and all (m, xi); a wire whose
      // elastic stress falls with temperature somewhere there has no elastic model (3.7).
      progress(2, rig_name + ": gain-margin tuning not possible for this wire (" + e.what() +
                      "): the rig file's gains are kept");
      for (std::size_t c = 0; c < builtin.pi.size(); ++c) {
        gain_rows.push_back({rig_name, "channel " + std::to_string(c + 1),
                             tr::fixed(builtin.pi[c].kp, 2), tr::fixed(builtin.pi[c].ti_s, 3), "", "",
                             std::string("rig file (tuning failed: ") + e.what() + ")"});
      }
    }
    const md::Limits& lim = truth_rig.limits;
    const tr::RunLimits limits{lim.max_current_A, lim.max_temperature_C, lim.max_heating_rate_K_per_s};
    for (const TrajectoryCase& tc : cases) {
      const std::string label = rig_name + " " + tc.shape + " T=" + tr::fixed(tc.period_s, 0) + " s";
      const std::string stem = rig_name + "-" + tc.shape + "-" + tr::fixed(tc.period_s, 0);
      tr::WaveParameters wp;
      wp.amplitude = 1.5;
      wp.offset = offset_mm(rig_name);
      wp.period_s = tc.period_s;
      const tr::Waveform w = tc.shape == "sinusoid" ? tr::sinusoid(wp)
                             : tc.shape == "sawtooth" ? tr::sawtooth(wp)
                                                      : tr::block(wp);
      const tr::Trajectory traj = tr::sample(w, tc.periods * tc.period_s, model_rig.sample_rate_Hz, "q_mm");
      const op::DesiredMotion motion = op::desired_motion_from_trajectory(model_rig, traj);
      progress(3, label + ": thesis open loop (inverse model)");
      const op::InverseResult inv = op::inverse_schedule(model_rig, motion);
      write_schedule_file(sched_dir / (stem + "-inverse.csv"), inv.schedule);
      progress(3, label + ": Ipopt schedule");
      const op::IpoptResult ip = op::ipopt_schedule(model_rig, motion);
      write_schedule_file(sched_dir / (stem + "-ipopt.csv"), ip.schedule);
      // the runtime plays the files, as `smactl run` would
      const tr::Schedule inverse_file = tr::read_schedule_file((sched_dir / (stem + "-inverse.csv")).string());
      const tr::Schedule ipopt_file = tr::read_schedule_file((sched_dir / (stem + "-ipopt.csv")).string());
      progress(3, label + ": Ipopt " + ip.ipopt_status + " in " + tr::fixed(ip.wall_s, 1) +
                      " s, predicted RMS " + tr::fixed(ip.predicted_rms, 3) + " mm (thesis open loop " +
                      tr::fixed(ip.inverse_rms, 3) + ")" + (ip.feasible ? "" : ", NOT feasible"));
      // statistics after the preparation segment and the first period (the start transient)
      const double skip_s = inv.preparation_s + tc.period_s;
      struct Run { std::string controller; const tr::Schedule* schedule; rt::ControllerMode mode; };
      const std::vector<Run> runs = {{"PI alone", &inverse_file, rt::ControllerMode::pi},
                                     {"thesis OL + PI", &inverse_file, rt::ControllerMode::open_loop_pi},
                                     {"Ipopt + PI", &ipopt_file, rt::ControllerMode::open_loop_pi}};
      std::vector<std::string> paths, labels;
      std::vector<tr::CsvTable> tables;
      std::vector<Figure> run_figures;
      for (const Run& r : runs) {
        progress(4, label + ": run on the simulated rig (true wire + mismatch), " + r.controller);
        md::VirtualRig vr(truth_rig);
        const rt::ClosedLoopResult res = rt::run_schedule(vr, *r.schedule, r.mode);
        const std::string ctrl = r.mode == rt::ControllerMode::pi ? "pi"
                                 : r.schedule == &ipopt_file       ? "ipopt-pi"
                                                                     : "inverse-pi";
        const fs::path log_path = run_dir / (stem + "-" + ctrl + ".csv");
        write_log(log_path, res.log, {{"rig", rig_name}, {"controller", r.controller},
                                      {"trajectory", label}, {"skip_s", tr::format_number(skip_s)}});
        tr::CsvTable table = tr::read_csv_file(log_path.string());
        const tr::RunSummary s = tr::summarize_run(table, skip_s, limits);
        auto rows = summary_rows(s, {rig_name, tc.shape + " " + tr::fixed(tc.period_s, 0) + " s", r.controller});
        result_rows.insert(result_rows.end(), rows.begin(), rows.end());
        nlohmann::ordered_json js = summary_json(s);
        js["rig"] = rig_name;
        js["shape"] = tc.shape;
        js["period_s"] = tc.period_s;
        js["smooth"] = tc.shape != "block";
        js["controller"] = r.controller;
        if (r.schedule == &ipopt_file) {
          js["ipopt"] = {{"status", ip.ipopt_status}, {"feasible", ip.feasible}, {"wall_s", ip.wall_s},
                         {"predicted_rms", ip.predicted_rms}};
        }
        j["runs"].push_back(js);
        paths.push_back(fs::absolute(log_path).string());
        labels.push_back(r.controller + " (RMS " + tr::fixed(s.rms.front(), 3) + ")");
        tables.push_back(std::move(table));
        if (r.schedule == &ipopt_file) {
          const tr::RunPlots p = tr::write_run_plots(tables.back(), paths.back(), plot_dir.string(),
                                                     stem + "-ipopt-pi", label + ", Ipopt + PI");
          for (const auto& f : {p.tracking, p.inputs, p.hysteresis}) {
            if (!f.empty()) run_figures.push_back({rel(f, out_dir), label + ", Ipopt + PI: " + fs::path(f).stem().string()});
          }
        }
      }
      const std::string cmp = tr::write_comparison_plot(paths, tables, labels, plot_dir.string(),
                                                         stem + "-compare", label + ": desired and realised q");
      if (!cmp.empty()) figures.push_back({rel(cmp, out_dir), label + ": the three controllers"});
      figures.insert(figures.end(), run_figures.begin(), run_figures.end());
    }
  }

  report.heading("2. PI gains (gain margin 2.5, tau_i = tau, on the identified model)");
  report.table({"rig", "channel", "K_p", "tau_i (s)", "bandwidth transformation (rad/s)", "bandwidth elastic (rad/s)", "source"},
               gain_rows);
  report.heading("3. Results on the simulated rigs");
  report.paragraph("Each schedule is computed on the identified model and run on the simulated rig "
                   "with the true wire and the rig file's default mismatch (ambient, heat transfer, "
                   "transformation stresses), sensor noise and quantisation, through the runtime's "
                   "PI. Errors are reference minus the plant's true output, in mm, after the "
                   "preparation segment and the first period. Limits: current, wire temperature and "
                   "heating rate of the rig file, checked at every sample.");
  report.table(summary_header({"rig", "trajectory", "controller"}), result_rows);
  report.heading("4. Plots");
  for (const Figure& f : figures) report.figure(f.path, f.caption);
  if (!tr::have_gnuplot()) report.paragraph("gnuplot was not found: no plots (the CSV data are in runs/).");
  report.write(out_dir.string());
  j["report"] = (out_dir / "report.md").string();
  j["elapsed_s"] = progress.elapsed_s();
  if (o.json) {
    std::cout << j.dump() << "\n";
    return;
  }
  std::cout << "\n";
  for (const auto& r : result_rows) {
    std::cout << "  " << std::left << std::setw(13) << r[0] << std::setw(14) << r[1] << std::setw(16)
              << r[2] << std::right << " RMS " << r[4] << " mm, max " << r[5] << " mm, limits "
              << r[9] << "\n";
  }
  std::cout << "report: " << (out_dir / "report.md").string() << " and report.html ("
            << tr::fixed(progress.elapsed_s(), 1) << " s)\n";
}

}  // namespace

void add_demo_commands(CLI::App& app) {
  auto o = std::make_shared<DemoOptions>();
  CLI::App* cmd = app.add_subcommand(
      "demo", "Identify, tune, schedule (inverse model, Ipopt), run and report on the built-in rigs");
  cmd->add_option("-o,--output", o->output_dir, "output directory (report.md, report.html, plots, logs)")
      ->required();
  cmd->add_flag("--quick", o->quick, "a subset (mass rig, sinusoid and sawtooth) in under a minute");
  cmd->add_option("--examples", o->examples_dir, "directory with logs/ and materials/ (default: the source tree's examples/)");
  cmd->add_flag("--json", o->json, "print a JSON summary (progress goes to stderr)");
  cmd->callback([o] { run_demo(*o); });
}

}  // namespace smactl::cli
