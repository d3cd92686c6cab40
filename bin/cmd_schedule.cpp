#include "commands.hpp"

#include <smactl/models/plant.hpp>
#include <smactl/optimizer/inverse_model.hpp>
#include <smactl/trajectories/csv.hpp>
#include <smactl/trajectories/schedule.hpp>
#include <smactl/trajectories/trajectory.hpp>

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <iostream>

namespace smactl::cli {

namespace {

namespace md = smactl::models;
namespace op = smactl::optimizer;
namespace tr = smactl::trajectories;

struct ScheduleOptions {
  std::string method = "inverse";
  std::string rig = "mass";
  std::string trajectory, output;
  bool quasi_static = false, no_interpolation = false, json = false;
  double preparation_s = 10.0;
};

op::DesiredMotion desired_motion_for(const md::Rig& rig, const tr::Trajectory& t) {
  const auto plant = md::make_plant(rig, false);
  op::DesiredMotion m;
  m.time_s = t.time_s;
  const double dt = t.sample_period_s();
  if (std::abs(dt * rig.sample_rate_Hz - 1.0) > 1e-6) {
    throw UserError(t.source + ": the trajectory is sampled every " + tr::format_number(dt) +
                    " s, rig '" + rig.name + "' runs at " + tr::format_number(rig.sample_rate_Hz) +
                    " Hz (write it with `smactl trajectory --rig " + rig.name + "`)");
  }
  for (const md::OutputInfo& o : plant->outputs()) {
    const std::string col = o.name + "_" + o.file_unit;
    if (auto c = t.find(col)) {
      std::vector<double> v;
      for (double x : t.values[*c]) v.push_back(x / o.file_per_si);
      m.outputs_si.push_back(v);
    }
  }
  if (m.outputs_si.size() == plant->outputs().size()) return m;
  // the finger's tip (x_mm, y_mm) through the inverse of 4.2
  if (rig.type == md::RigType::finger && t.find("x_mm") && t.find("y_mm")) {
    m.outputs_si.assign(2, {});
    const auto& x = t.column("x_mm");
    const auto& y = t.column("y_mm");
    for (std::size_t k = 0; k < t.rows(); ++k) {
      double p1 = 0, p2 = 0;
      if (!tr::finger_joint_angles(rig.finger->geometry, x[k] * 1e-3, y[k] * 1e-3,
                                   tr::ElbowBranch::positive, p1, p2)) {
        throw UserError(t.source + ": at time_s " + tr::format_number(t.time_s[k]) + " the tip (" +
                        tr::format_number(x[k]) + ", " + tr::format_number(y[k]) +
                        ") mm is out of the finger's reach");
      }
      m.outputs_si[0].push_back(p1);
      m.outputs_si[1].push_back(p2);
    }
    return m;
  }
  std::string want, have;
  for (const md::OutputInfo& o : plant->outputs()) want += (want.empty() ? "" : ", ") + o.name + "_" + o.file_unit;
  for (const auto& c : t.columns) have += (have.empty() ? "" : ", ") + c;
  throw UserError(t.source + ": rig '" + rig.name + "' needs the trajectory column(s) " + want +
                  (rig.type == md::RigType::finger ? " (or x_mm, y_mm)" : "") + "; the file has " + have);
}

void run_schedule_cmd(const ScheduleOptions& o) {
  if (o.method != "inverse") {
    throw UserError("--method " + o.method + ": only 'inverse' (the thesis open loop) exists so far");
  }
  if (o.preparation_s < 0) throw UserError("--preparation-s must be >= 0, got " + tr::format_number(o.preparation_s));
  const md::Rig rig = md::resolve_rig(o.rig);
  const tr::Trajectory traj = tr::read_trajectory_file(o.trajectory);
  const op::DesiredMotion motion = desired_motion_for(rig, traj);
  op::InverseOptions io;
  io.temperature_rate = !o.quasi_static;
  io.interpolate = !o.no_interpolation;
  io.preparation_s = o.preparation_s;
  const op::InverseResult r = op::inverse_schedule(rig, motion, io);
  tr::Schedule s = r.schedule;
  s.metadata["trajectory"] = o.trajectory;
  std::ofstream out(o.output);
  if (!out) throw UserError(o.output + ": cannot write schedule file");
  tr::write_schedule(out, s);
  out.close();
  if (!out) throw UserError(o.output + ": write failed");

  // model prediction vs reference after the preparation segment
  nlohmann::ordered_json j;
  j["rig"] = rig.name;
  j["method"] = s.metadata["method"];
  j["trajectory"] = o.trajectory;
  j["output"] = o.output;
  j["samples"] = s.rows();
  j["preparation_s"] = r.preparation_s;
  j["driver_statuses"] = r.driver_statuses;
  j["clamped_samples"] = r.clamped_samples;
  j["wrong_wire_retries"] = r.wrong_wire_retries;
  j["zeroed_samples"] = r.zeroed_samples;
  for (std::size_t i = 0; i < s.ref_columns.size(); ++i) {
    double sq = 0, mx = 0;
    int n = 0;
    for (std::size_t k = 0; k < s.rows(); ++k) {
      if (s.time_s[k] - s.time_s[0] < r.preparation_s - 1e-9) continue;
      const double e = s.ref[i][k] - s.pred[i][k];
      sq += e * e;
      mx = std::max(mx, std::abs(e));
      ++n;
    }
    j["model_tracking"][s.ref_columns[i]] = {{"rms", n ? std::sqrt(sq / n) : 0.0}, {"max_abs", mx}};
  }
  for (std::size_t c = 0; c < s.channels.size(); ++c) {
    double mx = 0;
    for (double v : s.current_A[c]) mx = std::max(mx, std::abs(v));
    j["max_current_A"][s.channels[c]] = mx;
  }
  if (o.json) {
    std::cout << j.dump() << "\n";
    return;
  }
  std::cout << "schedule: " << j["method"].get<std::string>() << " for rig '" << rig.name << "', "
            << s.rows() << " samples (" << r.preparation_s << " s preparation) -> " << o.output << "\n";
  for (const auto& [k, v] : j["model_tracking"].items()) {
    std::cout << "  model prediction vs reference " << k << ": RMS " << v["rms"].get<double>() << ", max "
              << v["max_abs"].get<double>() << "\n";
  }
  for (const auto& [k, v] : j["max_current_A"].items()) std::cout << "  max |current_" << k << "_A|: " << v.get<double>() << "\n";
  std::cout << "  temperature driver:";
  for (const auto& [k, v] : r.driver_statuses) std::cout << " " << k << " " << v;
  std::cout << "\n";
  if (r.clamped_samples) std::cout << "  " << r.clamped_samples << " samples clamped to [0, I_max^2]\n";
  if (r.wrong_wire_retries) std::cout << "  wire 2 taken after wire 1 gave u_ol < 0 in " << r.wrong_wire_retries << " samples (§3.4.2)\n";
  if (r.zeroed_samples) std::cout << "  u_ol set to zero in " << r.zeroed_samples << " samples (neither wire, §3.4.2)\n";
}

}  // namespace

void add_schedule_commands(CLI::App& app) {
  auto o = std::make_shared<ScheduleOptions>();
  auto* s = app.add_subcommand("schedule", "Compute an open-loop current schedule for a trajectory");
  s->add_option("--method", o->method, "inverse (the thesis open loop, eqs. 2.52-2.66)")->capture_default_str();
  s->add_option("--rig", o->rig, "Rig file or built-in rig")->capture_default_str();
  s->add_option("--trajectory", o->trajectory, "Trajectory CSV (time_s + output columns)")
      ->required()
      ->check(CLI::ExistingFile);
  s->add_option("-o,--output", o->output, "Schedule CSV")->required();
  s->add_flag("--quasi-static", o->quasi_static, "Leave out the temperature rate (eq. 3.10)");
  s->add_flag("--no-interpolation", o->no_interpolation,
              "Use the pure elastic rate inside the loop instead of the interpolation 2.65");
  s->add_option("--preparation-s", o->preparation_s,
                "Duration of the move from rest to the trajectory's start (0: none)")
      ->capture_default_str();
  s->add_flag("--json", o->json, "Print a one-object JSON summary");
  s->callback([o] { run_schedule_cmd(*o); });
}

}  // namespace smactl::cli
