#include "commands.hpp"

#include <smactl/models/plant.hpp>
#include <smactl/models/reachability.hpp>
#include <smactl/optimizer/inverse_model.hpp>
#include <smactl/optimizer/ipopt_schedule.hpp>
#include <smactl/trajectories/csv.hpp>
#include <smactl/trajectories/schedule.hpp>
#include <smactl/trajectories/trajectory.hpp>

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>
#include <utility>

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
  double smoothness = -1;
  int one_step_iterations = -1;
  double max_sustained_current_A = std::nan(""), sustained_window_s = std::nan("");
  double max_current_A = std::nan(""), max_temperature_C = std::nan(""), max_heating_rate_K_per_s = std::nan("");
  bool verbose = false;
  bool progress = false;
  bool fold_mismatch = false;
  bool closed_loop_warm_start = false;
};

op::DesiredMotion desired_motion_for(const md::Rig& rig, const tr::Trajectory& t) {
  try {
    return op::desired_motion_from_trajectory(rig, t);
  } catch (const std::invalid_argument& e) {
    throw UserError(e.what());
  }
}

std::string short_number(double v) {
  std::ostringstream os;
  os << std::setprecision(6) << v;
  return os.str();
}

/// One word for what the Ipopt schedule's search did, and what it means.
std::pair<std::string, std::string> ipopt_outcome(const op::IpoptResult& ip) {
  if (ip.ipopt_status.rfind("Not_Run", 0) == 0) {
    return {"skipped",
            "the thesis open loop already tracks within the sensor's resolution: no solve needed"};
  }
  if (!ip.feasible)
    return {"infeasible", "no schedule found keeps every limit; the best one is written"};
  if (ip.converged)
    return {"converged", "the hysteresis branches agreed and Ipopt's last solve succeeded"};
  return {"unconverged",
          "the outer iterations ended before the hysteresis branches agreed (or Ipopt's last "
          "solve did not succeed); the best schedule found is written"};
}

/// The reference's reach on the rig (models/reachability.hpp): per output the rest state, the far
/// end within the limits and the time spans no schedule can follow.
struct ReachReport {
  md::RigReach reach;
  std::vector<md::UnreachableSpan> spans;
};

ReachReport reach_report(const md::Rig& rig, const op::DesiredMotion& motion) {
  ReachReport r;
  r.reach = md::rig_reach(rig);
  r.spans = md::unreachable_spans_si(r.reach, motion.time_s, motion.outputs_si);
  return r;
}

void run_schedule_cmd(const ScheduleOptions& o) {
  if (o.method != "inverse" && o.method != "ipopt") {
    throw UserError("--method " + o.method + ": expected inverse (the thesis open loop) or ipopt");
  }
  if (o.preparation_s < 0) throw UserError("--preparation-s must be >= 0, got " + tr::format_number(o.preparation_s));
  const bool limit_flags = !std::isnan(o.max_current_A) || !std::isnan(o.max_temperature_C) ||
                           !std::isnan(o.max_heating_rate_K_per_s) || !std::isnan(o.max_sustained_current_A) ||
                           !std::isnan(o.sustained_window_s);
  if (o.method != "ipopt" && (o.smoothness >= 0 || o.one_step_iterations >= 0 || o.closed_loop_warm_start)) {
    throw UserError("--smoothness, --one-step-iterations and --closed-loop-warm-start are options of --method ipopt, "
                    "not of the thesis open loop (--method inverse)");
  }
  if (limit_flags && o.method != "ipopt") {
    throw UserError("--max-current-A, --max-temperature-C, --max-heating-rate-K-per-s and the sustained-current "
                    "flags are limits of --method ipopt; the thesis open loop (--method inverse) keeps the rig "
                    "file's current and temperature limits only (docs/ipopt.md)");
  }
  const md::Rig rig = [&] {
    const md::Rig file_rig = md::resolve_rig(o.rig);
    if (!o.fold_mismatch) return file_rig;
    try {
      return md::with_mismatch_folded_in(file_rig);
    } catch (const md::RigError& e) {
      throw UserError(std::string("--fold-mismatch: ") + e.what());
    }
  }();
  const tr::Trajectory traj = tr::read_trajectory_file(o.trajectory);
  const op::DesiredMotion motion = desired_motion_for(rig, traj);
  op::InverseOptions io;
  io.temperature_rate = !o.quasi_static;
  io.interpolate = !o.no_interpolation;
  io.preparation_s = o.preparation_s;
  op::InverseResult r;
  op::IpoptResult ip;
  const bool ipopt = o.method == "ipopt";
  if (ipopt) {
    op::IpoptOptions opt;
    opt.preparation_s = o.preparation_s;
    opt.verbose = o.verbose;
    if (!o.verbose) {  // --verbose prints its own, longer lines
      // a line per outer iteration on stderr once the solve has taken kQuiet_s (quick solves stay
      // quiet), from the start with --progress
      constexpr double kQuiet_s = 2.0;
      const double quiet_s = o.progress ? 0.0 : kQuiet_s;
      const std::string unit = rms_unit(md::make_plant(rig, false)->outputs().front().file_unit);
      opt.progress = [quiet_s, unit](const op::IpoptProgress& p) {
        if (p.elapsed_s < quiet_s) return;
        std::ostringstream line;
        line << std::setprecision(4) << "ipopt: outer iteration " << p.outer_iteration << " of " << p.outer_budget
             << ": predicted RMS " << p.predicted_rms << " " << unit << ", " << (p.accepted ? "accepted" : "rejected")
             << " (best " << p.best_rms << ", thesis open loop " << p.thesis_rms << ")"
             << (p.violation > 0 ? ", breaks a limit" : "") << ", " << p.ipopt_status << ", " << std::fixed
             << std::setprecision(1) << p.elapsed_s << " s";
        std::cerr << line.str() << std::endl;
      };
    }
    if (o.smoothness >= 0) opt.smoothness_weight = o.smoothness;
    if (o.one_step_iterations >= 0) opt.one_step_outer_iterations = o.one_step_iterations;
    opt.closed_loop_warm_start = o.closed_loop_warm_start;
    if ((rig.type == md::RigType::beam || rig.type == md::RigType::frame) &&
        (o.one_step_iterations > 0 || o.closed_loop_warm_start)) {
      const std::string flags = o.closed_loop_warm_start && o.one_step_iterations > 0
                                    ? "--one-step-iterations and --closed-loop-warm-start"
                                    : (o.closed_loop_warm_start ? "--closed-loop-warm-start" : "--one-step-iterations");
      throw UserError(flags +
                      ": wire rigs only (mass, bias spring, differential, finger); rig '" + rig.name + "' is a " +
                      md::to_string(rig.type) + " with embedded wires");
    }
    // the flags may tighten the rig file's limits, not loosen them: the runtime keeps the file's
    const auto tighter = [&](const char* flag, double v, double file_limit, const char* unit) {
      if (!std::isnan(v) && v > file_limit) {
        throw UserError(std::string(flag) + " " + tr::format_number(v) + " " + unit + " is above the rig file's limit " +
                        tr::format_number(file_limit) + " " + unit + " (" + rig.source +
                        "): the flags can only tighten the limits; the runtime keeps the file's");
      }
      return v;
    };
    opt.max_current_A = tighter("--max-current-A", o.max_current_A, rig.limits.max_current_A, "A");
    opt.max_temperature_C = tighter("--max-temperature-C", o.max_temperature_C, rig.limits.max_temperature_C, "C");
    opt.max_heating_rate_K_per_s = tighter("--max-heating-rate-K-per-s", o.max_heating_rate_K_per_s,
                                           rig.limits.max_heating_rate_K_per_s, "K/s");
    if (!std::isnan(opt.max_temperature_C) && !(opt.max_temperature_C > rig.ambient_C)) {
      throw UserError("--max-temperature-C " + tr::format_number(opt.max_temperature_C) +
                      " C must be above the rig's ambient " + tr::format_number(rig.ambient_C) + " C (" + rig.source + ")");
    }
    opt.max_sustained_current_A = tighter("--max-sustained-current-A", o.max_sustained_current_A,
                                          rig.limits.max_sustained_current_A, "A");
    // where the file sets a sustained limit a longer window would let longer bursts through
    opt.sustained_window_s =
        std::isfinite(rig.limits.max_sustained_current_A)
            ? tighter("--sustained-window-s", o.sustained_window_s, rig.limits.sustained_window_s, "s")
            : o.sustained_window_s;
    try {
      ip = op::ipopt_schedule(rig, motion, opt);
    } catch (const std::invalid_argument& e) {
      throw UserError(e.what());
    }
    r.schedule = ip.schedule;
    r.preparation_s = ip.preparation_s;
  } else {
    r = op::inverse_schedule(rig, motion, io);
  }
  tr::Schedule s = r.schedule;
  s.metadata["trajectory"] = o.trajectory;
  const ReachReport reach = reach_report(rig, motion);
  for (const md::OutputReach& out : reach.reach.outputs) {
    if (!reach.reach.computed) break;
    std::string text;
    for (const md::UnreachableSpan& sp : reach.spans) {
      if (sp.column == out.column) text += (text.empty() ? "" : "; ") + sp.text();
    }
    s.metadata["unreachable_" + out.column] = text.empty() ? "none (trajectory time; within [" +
                                                                 tr::format_number(out.lo) + ", " +
                                                                 tr::format_number(out.hi) + "])"
                                                           : "trajectory time " + text;
  }
  if (o.fold_mismatch) s.metadata["model"] = "the rig's true plant: its mismatch folded in (--fold-mismatch, a study)";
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
  {
    nlohmann::ordered_json jr;
    jr["checked"] = reach.reach.computed;
    if (!reach.reach.note.empty()) jr["note"] = reach.reach.note;
    for (const md::OutputReach& out : reach.reach.outputs) {
      if (!reach.reach.computed) break;
      jr["outputs"][out.column] = {{"rest", out.rest}, {"range", {out.lo, out.hi}}};
      if (!out.hot_state.empty()) {
        jr["outputs"][out.column]["hot"] = out.hot;
        jr["outputs"][out.column]["hot_state"] = out.hot_state;
      }
    }
    jr["unreachable"] = nlohmann::ordered_json::array();
    for (const md::UnreachableSpan& sp : reach.spans) {
      static const char* kinds[] = {"past_rest", "past_hot", "outside_range",
                                    "faster_than_cooling"};
      jr["unreachable"].push_back({{"output", sp.column},
                                   {"kind", kinds[sp.kind]},
                                   {"from_s", sp.from_s},
                                   {"to_s", sp.to_s},
                                   {"worst", sp.worst},
                                   {"limit", sp.limit},
                                   {"text", sp.text()}});
    }
    j["reachability"] = jr;
  }
  if (ipopt) {
    j["ipopt"] = {
        {"outcome", ipopt_outcome(ip).first},
        {"status", ip.ipopt_status},
        {"feasible", ip.feasible},
        {"converged", ip.converged},
        {"outer_iterations", ip.outer_iterations},
        {"one_step_outer_iterations", ip.one_step_outer_iterations},
        {"iterations", ip.ipopt_iterations},
        {"linear_solver", ip.linear_solver},
        {"wall_s", ip.wall_s},
        {"predicted_rms", ip.predicted_rms},
        {"predicted_max_abs", ip.predicted_max_abs},
        {"inverse_model_rms", ip.inverse_rms},
        // the NLP's own (quasi-static, frozen-branch) prediction of its accepted solve
        {"nlp_model_rms", std::isfinite(ip.nlp_model_rms) ? nlohmann::ordered_json(ip.nlp_model_rms)
                                                          : nlohmann::ordered_json(nullptr)},
        {"nlp_model_max_abs", std::isfinite(ip.nlp_model_max_abs)
                                  ? nlohmann::ordered_json(ip.nlp_model_max_abs)
                                  : nlohmann::ordered_json(nullptr)},
        {"active",
         {{"current_max", ip.active_current_max},
          {"current_zero", ip.active_current_zero},
          {"temperature_max", ip.active_temperature},
          {"heating_rate", ip.active_rate}}},
        {"limits",
         {{"max_current_A", ip.limits.max_current_A},
          {"max_temperature_C", ip.limits.max_temperature_C},
          {"max_heating_rate_K_per_s", ip.limits.max_heating_rate_K_per_s},
          {"max_sustained_current_A",
           std::isfinite(ip.limits.max_sustained_current_A)
               ? nlohmann::ordered_json(ip.limits.max_sustained_current_A)
               : nlohmann::ordered_json(nullptr)},
          {"sustained_window_s", std::isfinite(ip.limits.max_sustained_current_A)
                                     ? nlohmann::ordered_json(ip.limits.sustained_window_s)
                                     : nlohmann::ordered_json(nullptr)}}},
        {"max_temperature_C", ip.max_temperature_C},
        {"max_heating_rate_K_per_s", ip.max_heating_rate_K_per_s},
        {"max_sustained_current_A", ip.max_sustained_current_A},
        {"sustained_samples", ip.active_sustained},
        {"pi_reference",
         {{"advised", ip.pi_reference},
          {"model_ol_pi_rms_planned", ip.closed_loop_rms_planned},
          {"model_ol_pi_rms_desired", ip.closed_loop_rms_desired}}},
        {"kept_warm_start", ip.kept_warm_start},
        {"started_from_closed_loop", ip.started_from_closed_loop},
        {"closed_loop_start_rms", ip.closed_loop_start_rms},
        {"model_ol_pi_rms_warm_start", ip.closed_loop_rms_warm_start}};
  }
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
            << s.rows() << " samples ("
            << (r.preparation_s > 0
                    ? short_number(r.preparation_s) + " s preparation: " +
                          short_number(o.preparation_s) + " s move from rest, " +
                          short_number(r.preparation_s - o.preparation_s) + " s hold"
                    : std::string("no preparation"))
            << ") -> " << o.output << "\n";
  for (const auto& [k, v] : j["model_tracking"].items()) {
    std::cout << "  model prediction vs reference " << k << ": RMS " << v["rms"].get<double>() << ", max "
              << v["max_abs"].get<double>() << "\n";
  }
  for (const auto& [k, v] : j["max_current_A"].items()) std::cout << "  max |current_" << k << "_A|: " << v.get<double>() << "\n";
  if (!reach.reach.computed) std::cout << "  reach: " << reach.reach.note << "\n";
  for (const md::OutputReach& out : reach.reach.outputs) {
    if (!reach.reach.computed) break;
    std::size_t n = 0;
    for (const md::UnreachableSpan& sp : reach.spans) n += sp.column == out.column;
    std::cout << "  reach of " << out.column << ": [" << out.lo << ", " << out.hi << "] (rest "
              << out.rest << ")"
              << (n ? ": the reference leaves it or outruns cooling in " + std::to_string(n) +
                          " span(s) (trajectory time):"
                    : ": the reference stays within it and is nowhere faster toward rest than free cooling")
              << "\n";
    for (const md::UnreachableSpan& sp : reach.spans) {
      if (sp.column == out.column) std::cout << "    UNREACHABLE " << sp.text() << "\n";
    }
  }
  if (reach.reach.computed && !reach.reach.note.empty())
    std::cout << "  reach: " << reach.reach.note << "\n";
  if (ipopt) {
    const auto [word, meaning] = ipopt_outcome(ip);
    std::cout << "  ipopt: " << word << ": " << meaning << " (last Ipopt status " << ip.ipopt_status
              << ")\n";
    std::cout << "  ipopt: " << ip.outer_iterations << " outer / " << ip.ipopt_iterations
              << " Ipopt iterations (" << ip.linear_solver << "), " << ip.wall_s
              << " s; predicted RMS " << ip.predicted_rms << " (thesis open loop " << ip.inverse_rms
              << "), max " << ip.predicted_max_abs << "\n";
    std::cout << "  PI reference advised: " << ip.pi_reference << " (ol+pi on the model rig: RMS "
              << ip.closed_loop_rms_planned << " following the plan, " << ip.closed_loop_rms_desired
              << " following the reference; the thesis open loop + PI " << ip.closed_loop_rms_warm_start << ")\n";
    if (ip.kept_warm_start) {
      std::cout << "  written: the thesis open loop (clipped to the limits), which tracks better in closed loop on "
                   "the model rig than Ipopt's schedule\n";
    }
    std::cout << "  active: I_max " << ip.active_current_max << ", zero current " << ip.active_current_zero
              << ", theta_max " << ip.active_temperature << ", heating rate " << ip.active_rate
              << " samples; max wire temperature " << ip.max_temperature_C << " C, max heating rate "
              << ip.max_heating_rate_K_per_s << " K/s, max sustained current " << ip.max_sustained_current_A
              << " A\n";
    return;
  }
  std::cout << "  temperature driver:";
  for (const auto& [k, v] : r.driver_statuses) std::cout << " " << k << " " << v;
  std::cout << "\n";
  if (r.clamped_samples) {
    std::cout << "  " << r.clamped_samples
              << " samples clamped to [0, I_max^2] (below 0: the open loop asks to cool faster than the wire cools "
                 "by itself, e.g. through its hysteresis after a reversal; the motion lags there)\n";
  }
  if (r.wrong_wire_retries) std::cout << "  wire 2 taken after wire 1 gave u_ol < 0 in " << r.wrong_wire_retries << " samples (§3.4.2)\n";
  if (r.zeroed_samples) std::cout << "  u_ol set to zero in " << r.zeroed_samples << " samples (neither wire, §3.4.2)\n";
}

}  // namespace

void add_schedule_commands(CLI::App& app) {
  auto o = std::make_shared<ScheduleOptions>();
  auto* s = app.add_subcommand("schedule", "Compute an open-loop current schedule for a trajectory");
  s->add_option("--method", o->method,
                "inverse (the thesis open loop, eqs. 2.52-2.66) or ipopt (optimised over the whole trajectory)")
      ->check(CLI::IsMember({"inverse", "ipopt"}))
      ->capture_default_str();
  s->add_option("--smoothness", o->smoothness, "ipopt: weight of (u_k - u_{k-1})^2, output unit^2 per A^4 (default 1e-4)");
  s->add_option("--one-step-iterations", o->one_step_iterations,
                "ipopt: outer iterations with the one-step hysteresis model where the frozen branches are stuck "
                "(default 0: none; docs/ipopt.md, the one-step model)")
      ->check(CLI::Range(0, 1000));
  s->add_flag("--closed-loop-warm-start", o->closed_loop_warm_start,
              "ipopt, wire rigs: start from the currents the runtime applies playing the thesis open loop with the PI "
              "on the model rig, where they track better (docs/ipopt.md)");
  s->add_flag("--verbose", o->verbose, "ipopt: progress per outer iteration on stderr, with Ipopt's details");
  s->add_flag("--progress", o->progress,
              "ipopt: a line per outer iteration on stderr from the start (without it, from 2 s on)");
  s->add_flag("--fold-mismatch", o->fold_mismatch,
              "Study: make the schedule for the rig's true plant (its mismatch folded into the model), to "
              "see how much of a run's error is model error; mismatches without random parts only");
  s->add_option("--max-sustained-current-A", o->max_sustained_current_A,
                "ipopt: limit on the channel's sustained RMS current (default: the rig's "
                "limits.max_sustained_current_A, none if absent)")
      ->check(finite_number(false));
  s->add_option("--max-current-A", o->max_current_A,
                "ipopt: current limit of every channel, at most the rig's limits.max_current_A (default: that)")
      ->check(finite_number(false));
  s->add_option("--max-temperature-C", o->max_temperature_C,
                "ipopt: wire temperature limit, at most the rig's limits.max_temperature_C (default: that)");
  s->add_option("--max-heating-rate-K-per-s", o->max_heating_rate_K_per_s,
                "ipopt: heating-rate limit, at most the rig's limits.max_heating_rate_K_per_s (default: that)")
      ->check(finite_number(false));
  s->add_option("--sustained-window-s", o->sustained_window_s,
                "ipopt: time constant of that exponentially weighted RMS (default: the rig's, 10 s)")
      ->check(finite_number(false));
  s->add_option("--rig", o->rig, "Rig file or built-in rig")->capture_default_str();
  s->add_option("--trajectory", o->trajectory, "Trajectory CSV (time_s + output columns)")
      ->required()
      ->check(CLI::ExistingFile);
  s->add_option("-o,--output", o->output, "Schedule CSV")->required();
  s->add_flag("--quasi-static", o->quasi_static, "Leave out the temperature rate (eq. 3.10)");
  s->add_flag("--no-interpolation", o->no_interpolation,
              "Use the pure elastic rate inside the loop instead of the interpolation 2.65");
  const double hold_s = op::InverseOptions{}.preparation_hold_s;
  s->add_option(
       "--preparation-s", o->preparation_s,
       "Duration of the move from rest to the trajectory's start; a " + tr::format_number(hold_s) +
           " s hold at the start value follows it, so the schedule's preparation_s is this + " +
           tr::format_number(hold_s) +
           " s (0: no preparation; none either when the trajectory starts at rest)")
      ->capture_default_str();
  s->add_flag("--json", o->json, "Print a one-object JSON summary");
  s->callback([o] { run_schedule_cmd(*o); });
}

}  // namespace smactl::cli
