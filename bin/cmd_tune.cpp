// `smactl tune --method gain-margin --rig R [--moduli ...] [--gain-margin 2.5] [--bode out.csv]
// [--json]`: theoretical PI gains from the linearised rig models (thesis §3.2.1, §3.3.1, §3.4.2,
// §4.5.2; optimizer/linear_models.hpp, docs/tuning.md). Each method is one entry of
// tune_methods(); another (e.g. a simulation-based one) is added there.
#include "commands.hpp"

#include <smactl/optimizer/linear_models.hpp>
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
namespace tr = smactl::trajectories;

struct TuneOptions {
  std::string method = "gain-margin";
  std::string rig;
  std::string moduli;  ///< "pe_el_GPa,pe_tr_GPa,pt_el_MPaK,pt_tr_MPaK"; empty: from the material
  double gain_margin = 2.5;
  std::string bode;
  bool thesis_tau_in_inertia = false;
  bool json = false;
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
    std::size_t used = 0;
    bool ok = !s.empty();
    if (ok) {
      try {
        v[i] = std::stod(s, &used);
      } catch (const std::exception&) {
        ok = false;
      }
    }
    if (!ok || used != s.size()) {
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

void run_gain_margin(const TuneOptions& o) {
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
  std::cout << "\npi:\n";
  for (const op::ChannelTuning& t : tunings) {
    std::cout << "  " << t.channel << ": {" << t.kp_key << ": " << num(t.chosen.kp)
              << ", ti_s: " << num(t.chosen.ti_s) << "}\n";
  }
  if (!o.bode.empty()) std::cout << "\nBode data -> " << o.bode << "\n";
}

using TuneMethod = void (*)(const TuneOptions&);

/// The tuning methods by --method name; add new ones here.
const std::map<std::string, TuneMethod>& tune_methods() {
  static const std::map<std::string, TuneMethod> methods{{"gain-margin", &run_gain_margin}};
  return methods;
}

}  // namespace

void add_tune_commands(CLI::App& app) {
  auto opts = std::make_shared<TuneOptions>();
  auto* tune = app.add_subcommand(
      "tune", "Theoretical PI gains from the linearised rig models (thesis §3.2.1, eq. 3.7-4.11)");
  std::vector<std::string> names;
  for (const auto& kv : tune_methods()) names.push_back(kv.first);
  tune->add_option("--method", opts->method,
                   "gain-margin: K_p for the target gain margin with tau_i = tau on the elastic "
                   "and transformation models; the smaller is chosen")
      ->check(CLI::IsMember(names))
      ->capture_default_str();
  tune->add_option("--rig", opts->rig,
                   "Rig file or built-in rig (mass, bias-spring, differential, finger)")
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
  tune->callback([opts] { tune_methods().at(opts->method)(*opts); });
}

}  // namespace smactl::cli
