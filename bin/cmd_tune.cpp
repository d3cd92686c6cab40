// `smactl tune --method gain-margin --rig R [--moduli ...] [--gain-margin 2.5] [--bode out.csv]
// [--json]`: theoretical PI gains from the linearised rig models (thesis §3.2.1, §3.3.1, §3.4.2,
// §4.5.2; optimizer/linear_models.hpp, docs/tuning.md). Each method is one entry of
// tune_methods(); another (e.g. a simulation-based one) is added there.
// `smactl tune --method simulate --rig R [--trajectory T.csv ...] [--gain-margin 2.5]
// [--phase-margin-deg 45] [--evaluations 80] [--controller ol+pi|pi] [--json]`: the gains with the
// least simulated RMS tracking error on the virtual rig subject to the margins
// (optimizer/pi_tuning.hpp, docs/tuning.md "Tuning by simulation").
#include "commands.hpp"

#include <smactl/common/input.hpp>
#include <smactl/models/plant.hpp>
#include <smactl/optimizer/linear_models.hpp>
#include <smactl/optimizer/pi_tuning.hpp>
#include <smactl/trajectories/csv.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

namespace smactl::cli {

namespace {

namespace md = smactl::models;
namespace op = smactl::optimizer;
namespace rt = smactl::runtime;
namespace tr = smactl::trajectories;

struct TuneOptions {
  std::string method = "gain-margin";
  std::string rig;
  std::string moduli;  ///< "pe_el_GPa,pe_tr_GPa,pt_el_MPaK,pt_tr_MPaK"; empty: from the material
  double gain_margin = 2.5;
  std::string bode;
  bool thesis_tau_in_inertia = false;
  bool json = false;
  // --method simulate
  std::vector<std::string> trajectories;
  double phase_margin_deg = 45.0;
  int evaluations = 80;
  std::string controller = "ol+pi";
  // which method-specific flags were given (each method refuses the other's)
  std::vector<std::string> given;
  bool was_given(const std::string& flag) const {
    return std::find(given.begin(), given.end(), flag) != given.end();
  }
};

/// Refuses flags that the chosen --method does not use, rather than ignoring them.
void refuse_flags(const TuneOptions& o, const std::vector<std::string>& flags) {
  for (const std::string& f : flags) {
    if (o.was_given(f)) throw UserError(f + " does not apply to --method " + o.method);
  }
}

/// One line of the rig file's `pi:` section.
struct PiLine {
  std::string channel, kp_key;
  md::PiGains gains;
};

/// Four significant digits, for tables and the pi: block.
std::string num(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  if (std::isnan(v)) return "n/a";
  std::ostringstream os;
  os << std::setprecision(4) << v;
  return os.str();
}

/// --moduli: four positive numbers pi_e,el (GPa), pi_e,tr (GPa), pi_theta,el (MPa/K),
/// pi_theta,tr (MPa/K).
op::LinearModuli parse_moduli(const std::string& text) {
  static const char* const kNames[4] = {"pi_e,el (GPa)", "pi_e,tr (GPa)", "pi_theta,el (MPa/K)",
                                        "pi_theta,tr (MPa/K)"};
  const std::string expected =
      "expected four comma-separated positive numbers pi_e,el (GPa), pi_e,tr (GPa), "
      "pi_theta,el (MPa/K), pi_theta,tr (MPa/K), e.g. 16.4,2.9,1.5,6.5 (Table 3.2)";
  std::vector<std::string> parts;
  std::string cur;
  for (char c : text) {
    if (c == ',') {
      parts.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  parts.push_back(cur);
  if (parts.size() != 4) {
    throw UserError("--moduli '" + text + "': " + std::to_string(parts.size()) + " value(s); " +
                    expected);
  }
  double v[4];
  for (int i = 0; i < 4; ++i) {
    std::string s = parts[static_cast<std::size_t>(i)];
    s.erase(0, s.find_first_not_of(" \t"));
    s.erase(s.find_last_not_of(" \t") + 1);
    const smactl::input::Number num = smactl::input::parse_number(s);
    v[i] = num.value;
    if (num.error == smactl::input::NumberError::not_a_number || num.error == smactl::input::NumberError::empty) {
      throw UserError("--moduli '" + text + "': value " + std::to_string(i + 1) + " (" + kNames[i] +
                      ") '" + s + "' is not a number; " + expected);
    }
    if (!(v[i] > 0.0) || !std::isfinite(v[i])) {
      throw UserError("--moduli '" + text + "': value " + std::to_string(i + 1) + " (" + kNames[i] +
                      ") is " + s + "; it must be positive and finite");
    }
  }
  return {v[0] * 1e9, v[1] * 1e9, v[2] * 1e6, v[3] * 1e6};
}

std::string stiffness_unit(const op::ChannelTuning& t) {
  return t.output_unit == "rad" ? "N_m_per_rad" : "N_per_m";
}

std::string kp_unit(const op::ChannelTuning& t) {
  return "A2_per_" + t.output_unit;
}

nlohmann::ordered_json regime_json(const op::ChannelTuning& t, const op::RegimeTuning& r) {
  nlohmann::ordered_json j;
  j["stiffness_" + stiffness_unit(t)] = r.plant.stiffness;
  j["resonance_rad_per_s"] = r.plant.resonance_rad_per_s();
  j["static_gain_" + t.output_unit + "_per_A2"] = r.plant.static_gain();
  j["kp_" + kp_unit(t)] = r.kp_at_target;
  j["phase_margin_deg"] = r.own.margins.phase_margin_deg;
  j["phase_crossover_rad_per_s"] = r.own.margins.phase_crossover_rad_per_s;
  j["gain_crossover_rad_per_s"] = r.own.margins.gain_crossover_rad_per_s;
  j["bandwidth_at_own_kp_rad_per_s"] = r.own.bandwidth_rad_per_s;
  j["bandwidth_at_chosen_kp_rad_per_s"] = r.chosen.bandwidth_rad_per_s;
  j["gain_margin_at_chosen_kp"] = r.chosen.margins.gain_margin;
  j["phase_margin_at_chosen_kp_deg"] = r.chosen.margins.phase_margin_deg;
  return j;
}

/// Bode data of G_s, L and G_cl (at the chosen gain) of every channel and model on one grid.
void write_bode(const std::string& path, const md::Rig& rig,
                const std::vector<op::ChannelTuning>& tunings) {
  struct Fn {
    std::string prefix;
    op::TransferFunction g;
  };
  std::vector<Fn> fns;
  for (const op::ChannelTuning& t : tunings) {
    for (const auto& [tag, r] : {std::pair<std::string, const op::RegimeTuning*>{"el", &t.elastic},
                                 {"tr", &t.transformation}}) {
      const op::TransferFunction G = r->plant.transfer_function();
      const op::TransferFunction L = op::pi_controller(t.chosen) * G;
      fns.push_back({t.channel + "_" + tag + "_G", G});
      fns.push_back({t.channel + "_" + tag + "_L", L});
      fns.push_back({t.channel + "_" + tag + "_Gcl", L.closed_loop()});
    }
  }
  std::vector<const op::TransferFunction*> ptrs;
  for (const Fn& f : fns) ptrs.push_back(&f.g);
  const auto [lo, hi] = op::frequency_range(ptrs);
  const std::vector<double> w = op::log_frequency_grid(lo, hi, 50);
  std::vector<std::string> cols{"omega_rad_per_s"};
  std::vector<std::vector<op::BodePoint>> data;
  for (const Fn& f : fns) {
    cols.push_back(f.prefix + "_mag_dB");
    cols.push_back(f.prefix + "_phase_deg");
    data.push_back(op::bode(f.g, w));
  }
  std::vector<std::vector<std::string>> rows;
  rows.reserve(w.size());
  for (std::size_t i = 0; i < w.size(); ++i) {
    std::vector<std::string> row{tr::format_number(w[i])};
    for (const auto& d : data) {
      row.push_back(tr::format_number(d[i].magnitude_dB));
      row.push_back(tr::format_number(d[i].phase_deg));
    }
    rows.push_back(std::move(row));
  }
  std::map<std::string, std::string> meta{{"rig", rig.name},
                                          {"what",
                                           "Bode data of the linearised plants G (3.7-4.11), "
                                           "open loops L and closed loops Gcl (3.9) at the "
                                           "chosen PI gains; el = elastic, tr = "
                                           "transformation model"}};
  for (const op::ChannelTuning& t : tunings) {
    meta[t.channel + "_" + t.kp_key] = tr::format_number(t.chosen.kp);
    meta[t.channel + "_ti_s"] = tr::format_number(t.chosen.ti_s);
  }
  std::ofstream out(path);
  if (!out) throw UserError("--bode " + path + ": cannot write output file");
  tr::write_csv(out, cols, rows, meta);
  out.close();
  if (!out) throw UserError("--bode " + path + ": write failed");
}

/// The gains in the rig file's `pi:` format (the block to paste into a rig file).
void print_pi_block(const std::vector<PiLine>& lines) {
  std::cout << "\npi:\n";
  for (const PiLine& l : lines) {
    std::cout << "  " << l.channel << ": {" << l.kp_key << ": " << num(l.gains.kp)
              << ", ti_s: " << num(l.gains.ti_s) << "}\n";
  }
}

void run_gain_margin(const TuneOptions& o) {
  refuse_flags(o, {"--trajectory", "--phase-margin-deg", "--evaluations", "--controller"});
  if (!(o.gain_margin > 0.0) || !std::isfinite(o.gain_margin)) {
    throw UserError("--gain-margin " + num(o.gain_margin) +
                    ": must be a positive factor (not dB); the thesis aims at 2.5 (§3.2.1)");
  }
  const md::Rig rig = md::resolve_rig(o.rig);
  if (rig.type == md::RigType::beam || rig.type == md::RigType::frame) {
    throw UserError("--rig " + o.rig + ": rig '" + rig.name + "' is a " + md::to_string(rig.type) +
                    "; the gain-margin method needs a linearised model, and the thesis derives "
                    "no theoretical PI gains for the SMA-polypropylene beam (§5.6): its thermal "
                    "behaviour is not first order. Tune it on the simulated rig instead.");
  }
  if (o.thesis_tau_in_inertia && rig.type != md::RigType::finger) {
    throw UserError("--thesis-tau-in-inertia applies to the finger (eq. 4.11) only; rig '" +
                    rig.name + "' is a " + md::to_string(rig.type));
  }
  op::LinearModelOptions lo;
  lo.thesis_tau_in_inertia = o.thesis_tau_in_inertia;
  std::string moduli_source;
  if (!o.moduli.empty()) {
    lo.moduli = parse_moduli(o.moduli);
    moduli_source = "given (--moduli)";
  } else {
    lo.moduli = op::moduli_from_material(rig.material, lo.theta_min_C, lo.theta_max_C);
    moduli_source = "extremes of material '" + rig.material.name + "' over 0 <= m, xi <= 1, " +
                    num(lo.theta_min_C) + " .. " + num(lo.theta_max_C) + " C (Table 3.2 method)";
  }
  const std::vector<op::LinearChannel> channels = op::linearised_channels(rig, lo);
  std::vector<op::ChannelTuning> tunings;
  for (const op::LinearChannel& c : channels) {
    tunings.push_back(op::tune_gain_margin(c, o.gain_margin));
  }
  if (!o.bode.empty()) write_bode(o.bode, rig, tunings);

  const op::LinearModuli& m = *lo.moduli;
  if (o.json) {
    nlohmann::ordered_json j;
    j["rig"] = rig.name;
    j["rig_type"] = md::to_string(rig.type);
    j["method"] = o.method;
    j["target_gain_margin"] = o.gain_margin;
    j["moduli"] = {{"source", moduli_source},
                   {"pi_e_elastic_GPa", m.pi_e_elastic_Pa / 1e9},
                   {"pi_e_transformation_GPa", m.pi_e_transformation_Pa / 1e9},
                   {"pi_theta_elastic_MPa_per_K", m.pi_theta_elastic_Pa_per_K / 1e6},
                   {"pi_theta_transformation_MPa_per_K", m.pi_theta_transformation_Pa_per_K / 1e6}};
    if (rig.type == md::RigType::finger) j["thesis_tau_in_inertia"] = o.thesis_tau_in_inertia;
    for (const op::ChannelTuning& t : tunings) {
      nlohmann::ordered_json c;
      c["name"] = t.channel;
      c["equation"] = t.equation;
      c["output_unit"] = t.output_unit;
      c["kp_key"] = t.kp_key;
      c["kp"] = t.chosen.kp;
      c["ti_s"] = t.chosen.ti_s;
      c["elastic"] = regime_json(t, t.elastic);
      c["transformation"] = regime_json(t, t.transformation);
      j["channels"].push_back(c);
      j["pi"][t.channel] = {{t.kp_key, t.chosen.kp}, {"ti_s", t.chosen.ti_s}};
    }
    if (!o.bode.empty()) j["bode"] = o.bode;
    std::cout << j.dump() << "\n";
    return;
  }

  std::cout << "tune --method gain-margin: rig '" << rig.name << "' (" << md::to_string(rig.type)
            << "), target gain margin " << num(o.gain_margin) << ", tau_i = tau (§3.2.1)\n"
            << "moduli " << moduli_source << ":\n  pi_e " << num(m.pi_e_elastic_Pa / 1e9) << " / "
            << num(m.pi_e_transformation_Pa / 1e9) << " GPa, pi_theta "
            << num(m.pi_theta_elastic_Pa_per_K / 1e6) << " / "
            << num(m.pi_theta_transformation_Pa_per_K / 1e6)
            << " MPa/K (elastic / transformation)\n";
  if (rig.type == md::RigType::finger) {
    std::cout << "inertia term: "
              << (o.thesis_tau_in_inertia ? "M_ii tau s^2 (eq. 4.11 as printed)"
                                          : "M_ii s^2 (physical; eq. 4.11 prints M_ii tau s^2)")
              << "\n";
  }
  for (const op::ChannelTuning& t : tunings) {
    const std::string su = t.output_unit == "rad" ? "N m/rad" : "N/m";
    const std::string ku = "A^2/" + t.output_unit;
    std::cout << "\nchannel '" << t.channel << "' (output in " << t.output_unit << ", eq. "
              << t.equation << "), tau = " << num(t.transformation.plant.tau_s) << " s\n";
    std::cout << "  " << std::left << std::setw(16) << "model" << std::right << std::setw(12)
              << ("k " + su) << std::setw(18) << "resonance rad/s" << std::setw(16) << ("Kp " + ku)
              << std::setw(12) << "PM deg" << std::setw(22)
              << ("bw@Kp " + num(t.chosen.kp) + " rad/s") << std::setw(18) << "bw@own Kp rad/s"
              << "\n";
    for (const auto& [label, r] :
         {std::pair<std::string, const op::RegimeTuning*>{"elastic", &t.elastic},
          {"transformation", &t.transformation}}) {
      std::cout << "  " << std::left << std::setw(16) << label << std::right << std::setw(12)
                << num(r->plant.stiffness) << std::setw(18) << num(r->plant.resonance_rad_per_s())
                << std::setw(16) << num(r->kp_at_target) << std::setw(12)
                << num(r->own.margins.phase_margin_deg) << std::setw(22)
                << num(r->chosen.bandwidth_rad_per_s) << std::setw(18)
                << num(r->own.bandwidth_rad_per_s) << "\n";
    }
    const bool tr_chosen = t.transformation.kp_at_target <= t.elastic.kp_at_target;
    std::cout << "  chosen: Kp " << num(t.chosen.kp) << " " << ku << " ("
              << (tr_chosen ? "transformation" : "elastic") << " model: stable in both), ti "
              << num(t.chosen.ti_s) << " s; gain margins there: elastic "
              << num(t.elastic.chosen.margins.gain_margin) << ", transformation "
              << num(t.transformation.chosen.margins.gain_margin) << "\n";
  }
  std::vector<PiLine> lines;
  for (const op::ChannelTuning& t : tunings) lines.push_back({t.channel, t.kp_key, t.chosen});
  print_pi_block(lines);
  if (!o.bode.empty()) std::cout << "\nBode data -> " << o.bode << "\n";
}

std::string gains_text(const op::SimulationTuningResult& r, const std::vector<md::PiGains>& g,
                       const std::vector<std::string>& units) {
  std::string t;
  for (std::size_t c = 0; c < g.size(); ++c) {
    t += (c ? "; " : "") + r.channels[c] + " Kp " + num(g[c].kp) + " A^2/" + units[c] + ", ti " +
         num(g[c].ti_s) + " s";
  }
  return t;
}

nlohmann::ordered_json gains_json(const op::SimulationTuningResult& r,
                                  const std::vector<md::PiGains>& g) {
  nlohmann::ordered_json j;
  for (std::size_t c = 0; c < g.size(); ++c) {
    j[r.channels[c]] = {{r.kp_keys[c], g[c].kp}, {"ti_s", g[c].ti_s}};
  }
  return j;
}

nlohmann::ordered_json margins_json(const std::vector<op::ChannelMargins>& ms) {
  nlohmann::ordered_json j = nlohmann::ordered_json::object();
  const auto finite_or_null = [](double v) {
    return std::isfinite(v) ? nlohmann::ordered_json(v) : nlohmann::ordered_json(nullptr);
  };
  for (const op::ChannelMargins& m : ms) {
    for (const auto& [tag, a] :
         {std::pair<std::string, const op::LoopAnalysis*>{"transformation", &m.transformation},
          {"elastic", &m.elastic}}) {
      // JSON has no infinity: null means infinite (no crossover)
      j[m.channel][tag] = {{"gain_margin", finite_or_null(a->margins.gain_margin)},
                           {"phase_margin_deg", finite_or_null(a->margins.phase_margin_deg)},
                           {"bandwidth_rad_per_s", finite_or_null(a->bandwidth_rad_per_s)}};
    }
  }
  return j;
}

void run_simulate(const TuneOptions& o) {
  refuse_flags(o, {"--bode"});
  if (!(o.gain_margin > 0.0) || !std::isfinite(o.gain_margin)) {
    throw UserError("--gain-margin " + num(o.gain_margin) +
                    ": must be a positive factor (not dB); the thesis aims at 2.5 (§3.2.1)");
  }
  if (!std::isfinite(o.phase_margin_deg) || o.phase_margin_deg < 0 || o.phase_margin_deg >= 180) {
    throw UserError("--phase-margin-deg " + num(o.phase_margin_deg) +
                    ": must be in [0, 180) degrees");
  }
  if (o.evaluations < 1) {
    throw UserError("--evaluations " + std::to_string(o.evaluations) +
                    ": must be >= 1 (simulation runs of the test set, the start included)");
  }
  if (o.controller != "ol+pi" && o.controller != "pi") {
    throw UserError("--controller " + o.controller +
                    ": must be ol+pi (open loop + PI) or pi (PI alone); the PI gains are tuned");
  }
  const md::Rig rig = md::resolve_rig(o.rig);
  const bool linear = rig.type != md::RigType::beam && rig.type != md::RigType::frame;
  if (!linear && !o.moduli.empty()) {
    throw UserError("--moduli: rig '" + rig.name + "' is a " + md::to_string(rig.type) +
                    " and has no linearised model (§5.6); it is tuned without margin constraints");
  }
  if (o.thesis_tau_in_inertia && rig.type != md::RigType::finger) {
    throw UserError("--thesis-tau-in-inertia applies to the finger (eq. 4.11) only; rig '" +
                    rig.name + "' is a " + md::to_string(rig.type));
  }

  op::SimulationTuningOptions so;
  so.mode = rt::parse_controller_mode(o.controller);
  so.min_gain_margin = o.gain_margin;
  so.min_phase_margin_deg = o.phase_margin_deg;
  so.max_evaluations = o.evaluations;
  so.linear.thesis_tau_in_inertia = o.thesis_tau_in_inertia;
  if (!o.moduli.empty()) so.linear.moduli = parse_moduli(o.moduli);

  std::vector<op::NamedMotion> motions;
  if (o.trajectories.empty()) {
    motions = op::default_test_motions(rig);
  } else {
    for (const std::string& f : o.trajectories) {
      const tr::Trajectory t = tr::read_trajectory_file(f);
      try {
        motions.push_back({f, op::desired_motion_from_trajectory(rig, t)});
      } catch (const std::invalid_argument& e) {
        throw UserError(std::string("--trajectory ") + e.what());
      }
    }
  }
  so.schedules = op::test_schedules(rig, motions);

  const std::unique_ptr<md::Plant> plant = md::make_plant(rig, false);
  std::vector<std::string> units;  // of Kp: A^2 per the channel's output unit (SI)
  for (const md::ChannelInfo& c : plant->channels()) {
    const std::string u = plant->outputs().at(static_cast<std::size_t>(c.output)).file_unit;
    units.push_back(u == "mm" ? "m" : (u == "per_m" ? "(1/m)" : u));
  }
  const std::string unit = rms_unit(plant->outputs().front().file_unit);
  so.progress = [&](const op::SimulationTuningProgress& p) {
    std::string g;
    for (std::size_t c = 0; c < p.gains.size(); ++c) {
      g += " Kp " + num(p.gains[c].kp) + " ti " + num(p.gains[c].ti_s);
    }
    std::cerr << "tune simulate: evaluation " << p.evaluation << ":" << g << " -> RMS sum "
              << num(p.objective) << " " << unit << (p.feasible ? "" : " (margins violated)")
              << std::endl;
  };
  const op::SimulationTuningResult r = op::tune_by_simulation(rig, so);

  if (o.json) {
    nlohmann::ordered_json j;
    j["rig"] = rig.name;
    j["rig_type"] = md::to_string(rig.type);
    j["method"] = o.method;
    j["controller"] = o.controller;
    j["optimiser"] = r.optimiser;
    j["constrained"] = r.constrained;
    j["min_gain_margin"] = o.gain_margin;
    j["min_phase_margin_deg"] = o.phase_margin_deg;
    j["max_evaluations"] = o.evaluations;
    j["evaluations"] = r.evaluations;
    j["stop_reason"] = r.stop_reason;
    j["rms_unit"] = unit;
    j["rms_before"] = r.rms_before;
    j["rms_after"] = r.rms_after;
    j["start_feasible"] = r.start_feasible;
    for (std::size_t i = 0; i < so.schedules.size(); ++i) {
      j["schedules"].push_back(
          {{"trajectory", so.schedules[i].metadata.at("trajectory")},
           {"samples", so.schedules[i].rows()},
           {"preparation_s", tr::metadata_number(so.schedules[i].metadata, "preparation_s", so.schedules[i].source).value_or(0.0)},
           {"rms_before", r.schedule_rms_before.at(i)},
           {"rms_after", r.schedule_rms_after.at(i)}});
    }
    j["start_gains"] = gains_json(r, r.start_gains);
    j["pi"] = gains_json(r, r.gains);
    if (r.constrained) {
      j["start_margins"] = margins_json(r.start_margins);
      j["margins"] = margins_json(r.margins);
    }
    std::cout << j.dump() << "\n";
    return;
  }

  std::cout << "tune --method simulate: rig '" << rig.name << "' (" << md::to_string(rig.type)
            << "), controller " << o.controller << ", " << r.optimiser << ", ";
  if (r.constrained) {
    std::cout << "subject to gain margin >= " << num(o.gain_margin)
              << " and phase margin >= " << num(o.phase_margin_deg)
              << " deg on the transformation and elastic models\n";
  } else {
    std::cout << "no margin constraints (no linearised model for the " << md::to_string(rig.type)
              << ", §5.6)\n";
  }
  std::cout << "objective: sum of RMS(reference - true output) in " << unit
            << " after the preparation segment, virtual rig with mismatch and noise\n";
  std::cout << "test schedules:";
  for (std::size_t i = 0; i < so.schedules.size(); ++i) {
    const tr::Schedule& s = so.schedules[i];
    std::cout << (i ? "," : "") << " " << s.metadata.at("trajectory") << " ("
              << num(s.time_s.back() - s.time_s.front()) << " s, " << s.metadata.at("preparation_s")
              << " s preparation)";
  }
  std::cout << "\n";
  const auto per_schedule = [&](const std::vector<double>& v) {
    std::string t;
    for (std::size_t i = 0; i < v.size(); ++i) {
      t += (i ? ", " : "") + so.schedules[i].metadata.at("trajectory") + " " + num(v[i]);
    }
    return t;
  };
  std::cout << "  start  (" << (r.constrained ? "gain-margin gains" : "rig file gains")
            << "): " << gains_text(r, r.start_gains, units) << "; RMS " << num(r.rms_before) << " "
            << unit << " (" << per_schedule(r.schedule_rms_before) << ")"
            << (r.start_feasible ? "" : " [violates the margins]") << "\n";
  std::cout << "  result: " << gains_text(r, r.gains, units) << "; RMS " << num(r.rms_after) << " "
            << unit << " (" << per_schedule(r.schedule_rms_after) << ")\n";
  if (r.constrained) {
    std::cout << "margins at the result:\n";
    for (const op::ChannelMargins& m : r.margins) {
      std::cout << "  " << m.channel << ": transformation GM "
                << num(m.transformation.margins.gain_margin) << ", PM "
                << num(m.transformation.margins.phase_margin_deg) << " deg; elastic GM "
                << num(m.elastic.margins.gain_margin) << ", PM "
                << num(m.elastic.margins.phase_margin_deg) << " deg\n";
    }
  }
  std::cout << "evaluations: " << r.evaluations << " of " << o.evaluations << " (" << r.stop_reason
            << ")\n";
  std::vector<PiLine> lines;
  for (std::size_t c = 0; c < r.gains.size(); ++c) {
    lines.push_back({r.channels[c], r.kp_keys[c], r.gains[c]});
  }
  print_pi_block(lines);
}

using TuneMethod = void (*)(const TuneOptions&);

/// The tuning methods by --method name; add new ones here.
const std::map<std::string, TuneMethod>& tune_methods() {
  static const std::map<std::string, TuneMethod> methods{{"gain-margin", &run_gain_margin},
                                                         {"simulate", &run_simulate}};
  return methods;
}

}  // namespace

void add_tune_commands(CLI::App& app) {
  auto opts = std::make_shared<TuneOptions>();
  auto* tune = app.add_subcommand(
      "tune",
      "PI gains: theoretical from the linearised rig models (thesis §3.2.1, eq. 3.7-4.11) "
      "or by simulation subject to their margins");
  std::vector<std::string> names;
  for (const auto& kv : tune_methods()) names.push_back(kv.first);
  tune->add_option("--method", opts->method,
                   "gain-margin: K_p for the target gain margin with tau_i = tau on the elastic "
                   "and transformation models; the smaller is chosen. simulate: K_p, tau_i with "
                   "the least simulated RMS error on the virtual rig, subject to --gain-margin "
                   "and --phase-margin-deg (NLopt COBYLA)")
      ->check(CLI::IsMember(names))
      ->capture_default_str();
  tune->add_option("--rig", opts->rig,
                   "Rig file or built-in rig (mass, bias-spring, differential, finger; simulate: "
                   "also beam, frame)")
      ->required();
  tune->add_option("--moduli", opts->moduli,
                   "pi_e,el,pi_e,tr (GPa),pi_theta,el,pi_theta,tr (MPa/K), e.g. 16.4,2.9,1.5,6.5 "
                   "(Table 3.2); default: the extremes of the rig's material over 20-100 C");
  tune->add_option("--gain-margin", opts->gain_margin, "Target gain margin (factor)")
      ->capture_default_str();
  tune->add_option("--bode", opts->bode,
                   "Write Bode data (G, L, Gcl per channel and model) to CSV");
  tune->add_flag("--thesis-tau-in-inertia", opts->thesis_tau_in_inertia,
                 "Finger: use eq. 4.11 as printed (M_ii tau s^2) instead of M_ii s^2");
  tune->add_flag("--json", opts->json, "Print a one-object JSON summary");
  // --method simulate
  tune->add_option("--trajectory", opts->trajectories,
                   "simulate: test trajectory CSV (repeatable); default: a test set for the rig "
                   "type (docs/tuning.md)")
      ->check(CLI::ExistingFile);
  tune->add_option("--phase-margin-deg", opts->phase_margin_deg,
                   "simulate: minimum phase margin on both linearised models (deg)")
      ->capture_default_str();
  tune->add_option("--evaluations", opts->evaluations,
                   "simulate: simulation runs of the test set, the start included")
      ->capture_default_str();
  tune->add_option("--controller", opts->controller, "simulate: ol+pi or pi")
      ->capture_default_str();
  tune->callback([opts, tune] {
    opts->given.clear();
    for (const char* f :
         {"--bode", "--trajectory", "--phase-margin-deg", "--evaluations", "--controller"}) {
      if (tune->get_option(f)->count() > 0) opts->given.push_back(f);
    }
    tune_methods().at(opts->method)(*opts);
  });
}

}  // namespace smactl::cli
