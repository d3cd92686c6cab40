#include <smactl/models/plant.hpp>
#include <smactl/models/reachability.hpp>
#include <smactl/models/rig.hpp>

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "builtin_rigs_yaml.hpp"  // generated: kBuiltinRigs
#include "yaml_input.hpp"

namespace smactl::models {

const char* to_string(RigType t) {
  switch (t) {
    case RigType::mass: return "mass";
    case RigType::bias_spring: return "bias-spring";
    case RigType::differential: return "differential";
    case RigType::finger: return "finger";
    case RigType::beam: return "beam";
    case RigType::frame: return "frame";
  }
  return "?";
}

bool Mismatch::any() const {
  return ambient_offset_K != 0 || tau_scale != 1 || c_scale != 1 || heat_transfer_scale != 1 ||
         transformation_stress_offset_MPa != 0 || prestrain_offset != 0 || tau_rel_sigma != 0 ||
         c_rel_sigma != 0 || transformation_stress_sigma_MPa != 0 || prestrain_sigma != 0;
}

int Rig::channel_count() const { return static_cast<int>(channel_names().size()); }

int Rig::output_count() const {
  switch (type) {
    case RigType::finger: return 2;
    case RigType::frame: return 4;
    default: return 1;
  }
}

std::vector<std::string> Rig::channel_names() const {
  switch (type) {
    case RigType::mass:
    case RigType::bias_spring: return {"wire"};
    case RigType::differential:
      return amplifier == Amplifier::per_wire ? std::vector<std::string>{"wire1", "wire2"}
                                              : std::vector<std::string>{"pair"};
    case RigType::finger:
      return amplifier == Amplifier::per_wire
                 ? std::vector<std::string>{"joint1_pos", "joint1_neg", "joint2_pos", "joint2_neg"}
                 : std::vector<std::string>{"joint1", "joint2"};
    case RigType::beam: return {"beam"};
    case RigType::frame: return {"beam1", "beam2", "beam3", "beam4"};
  }
  return {};
}

namespace {

using yaml_input::fmt;
using yaml_input::where;

/// Reads one rig file; every accessor names the file, line and key in its errors.
class Reader {
 public:
  explicit Reader(std::string source) : source_(std::move(source)) {}

  double number(const YAML::Node& map, const std::string& key, const std::string& prefix) const {
    return yaml_input::read_scalar<RigError>(map, source_, key, prefix);
  }
  double number_or(const YAML::Node& map, const std::string& key, const std::string& prefix,
                   double fallback) const {
    return yaml_input::read_scalar<RigError>(map, source_, key, prefix, fallback);
  }
  /// A number that must satisfy lo < v (strict) or lo <= v, v <= hi.
  double positive(const YAML::Node& map, const std::string& key, const std::string& prefix) const {
    const double v = number(map, key, prefix);
    if (!(v > 0)) fail(map[key], prefix + key, v, "must be > 0");
    return v;
  }
  double positive_or(const YAML::Node& map, const std::string& key, const std::string& prefix,
                     double fallback) const {
    if (!map[key]) return fallback;
    return positive(map, key, prefix);
  }
  double non_negative_or(const YAML::Node& map, const std::string& key, const std::string& prefix,
                         double fallback) const {
    if (!map[key]) return fallback;
    const double v = number(map, key, prefix);
    if (v < 0) fail(map[key], prefix + key, v, "must be >= 0");
    return v;
  }
  /// root[key] as a mapping; `prefix` names the parent ("sensors.") in messages.
  YAML::Node section(const YAML::Node& root, const std::string& key, bool required,
                     const std::string& prefix = "") const {
    const YAML::Node n = root[key];
    if (!n) {
      if (required) throw RigError(where(source_, root) + ": missing section '" + prefix + key + "'");
      return n;
    }
    if (!n.IsMap()) {
      throw RigError(where(source_, n) + ": key '" + prefix + key + "': expected a mapping");
    }
    return n;
  }
  void known(const YAML::Node& map, const std::set<std::string>& keys,
             const std::string& prefix) const {
    yaml_input::reject_unknown_keys<RigError>(map, keys, source_, prefix);
  }
  [[noreturn]] void fail(const YAML::Node& node, const std::string& key, double v,
                         const std::string& rule) const {
    throw RigError(where(source_, node) + ": key '" + key + "': value " + fmt(v) + " " + rule);
  }
  std::array<double, 2> pair(const YAML::Node& map, const std::string& key,
                             const std::string& prefix) const {
    const YAML::Node n = map[key];
    if (!n) throw RigError(where(source_, map) + ": missing key '" + prefix + key + "'");
    if (!n.IsSequence() || n.size() != 2) {
      throw RigError(where(source_, n) + ": key '" + prefix + key + "': expected a list of 2 numbers");
    }
    return {yaml_input::read_number<RigError>(n[0], source_, prefix + key + "[0]"),
            yaml_input::read_number<RigError>(n[1], source_, prefix + key + "[1]")};
  }
  const std::string& source() const { return source_; }

 private:
  std::string source_;
};

RigType parse_type(const YAML::Node& root, const Reader& rd) {
  const YAML::Node t = root["type"];
  if (!t || !t.IsScalar()) {
    throw RigError(where(rd.source(), root) +
                   ": missing key 'type' (mass, bias-spring, differential, finger, beam, frame)");
  }
  static const std::map<std::string, RigType> types = {
      {"mass", RigType::mass},     {"bias-spring", RigType::bias_spring},
      {"differential", RigType::differential}, {"finger", RigType::finger},
      {"beam", RigType::beam},     {"frame", RigType::frame}};
  const auto it = types.find(t.Scalar());
  if (it == types.end()) {
    throw RigError(where(rd.source(), t) + ": key 'type': unknown rig type '" + input::escape(t.Scalar()) +
                   "' (expected mass, bias-spring, differential, finger, beam or frame)");
  }
  return it->second;
}

void parse_wire(const YAML::Node& root, const Reader& rd, Rig& rig) {
  const YAML::Node w = rd.section(root, "wire", true);
  rd.known(w, {"l_ref_mm", "area_mm2", "tau_s", "c_K_per_A2"}, "wire.");
  // the finger's wire lengths follow from finger.wire_length_mm and the pre-strain
  if (rig.type != RigType::finger) rig.wire.l_ref_m = rd.positive(w, "l_ref_mm", "wire.") * 1e-3;
  else if (w["l_ref_mm"]) {
    throw RigError(where(rd.source(), w["l_ref_mm"]) +
                   ": key 'wire.l_ref_mm' does not apply to a finger (give finger.wire_length_mm)");
  }
  rig.wire.area_m2 = rd.positive(w, "area_mm2", "wire.") * 1e-6;
  rig.wire.tau_s = rd.positive(w, "tau_s", "wire.");
  rig.wire.c_K_per_A2 = rd.positive(w, "c_K_per_A2", "wire.");
}

void parse_prestrain(const YAML::Node& root, const Reader& rd, Rig& rig) {
  const YAML::Node p = rd.section(root, "prestrain", true);
  rd.known(p, {"martensite_fraction", "strain"}, "prestrain.");
  if (static_cast<bool>(p["martensite_fraction"]) == static_cast<bool>(p["strain"])) {
    throw RigError(where(rd.source(), p) +
                   ": section 'prestrain': give exactly one of martensite_fraction, strain");
  }
  if (p["martensite_fraction"]) {
    const double m = rd.number(p, "martensite_fraction", "prestrain.");
    if (m < 0 || m > 1) rd.fail(p["martensite_fraction"], "prestrain.martensite_fraction", m, "must be in [0, 1]");
    rig.prestrain.martensite_fraction = m;
  } else {
    const double e = rd.number(p, "strain", "prestrain.");
    if (e < -0.05 || e > 0.1) rd.fail(p["strain"], "prestrain.strain", e, "must be in [-0.05, 0.1] (a strain, not %)");
    rig.prestrain.strain = e;
  }
}

void parse_finger(const YAML::Node& root, const Reader& rd, Rig& rig) {
  const YAML::Node f = rd.section(root, "finger", true);
  const std::string pre = "finger.";
  rd.known(f, {"L0_mm", "L1_mm", "L2_mm", "Lc1_mm", "Lc2_mm", "M1_g", "M2_g", "J1_kg_m2",
               "J2_kg_m2", "L3_mm", "L4_mm", "M3_g", "M4_g", "J3_kg_m2", "J4_kg_m2",
               "pulley_radius_mm", "phi_m_deg", "wire_length_mm", "damping_ratio", "tip_load",
               "gravity_m_per_s2"},
           pre);
  FingerParameters fp;
  FingerGeometry& g = fp.geometry;
  g.L0_m = rd.positive(f, "L0_mm", pre) * 1e-3;
  g.L1_m = rd.positive(f, "L1_mm", pre) * 1e-3;
  g.L2_m = rd.positive(f, "L2_mm", pre) * 1e-3;
  g.Lc1_m = rd.number(f, "Lc1_mm", pre) * 1e-3;
  g.Lc2_m = rd.number(f, "Lc2_mm", pre) * 1e-3;
  g.M1_kg = rd.positive(f, "M1_g", pre) * 1e-3;
  g.M2_kg = rd.positive(f, "M2_g", pre) * 1e-3;
  g.J1_kg_m2 = rd.positive(f, "J1_kg_m2", pre);
  g.J2_kg_m2 = rd.positive(f, "J2_kg_m2", pre);
  g.L3_m = rd.number(f, "L3_mm", pre) * 1e-3;
  g.L4_m = rd.number(f, "L4_mm", pre) * 1e-3;
  g.M3_kg = rd.non_negative_or(f, "M3_g", pre, 0) * 1e-3;
  g.M4_kg = rd.non_negative_or(f, "M4_g", pre, 0) * 1e-3;
  g.J3_kg_m2 = rd.non_negative_or(f, "J3_kg_m2", pre, 0);
  g.J4_kg_m2 = rd.non_negative_or(f, "J4_kg_m2", pre, 0);
  g.pulley_radius_m = rd.positive(f, "pulley_radius_mm", pre) * 1e-3;
  const std::array<double, 2> phi_m = rd.pair(f, "phi_m_deg", pre);
  g.phi_m_rad = {phi_m[0] * M_PI / 180.0, phi_m[1] * M_PI / 180.0};
  g.gravity_m_per_s2 = rd.non_negative_or(f, "gravity_m_per_s2", pre, 9.81);
  fp.wire_length_m = rd.positive(f, "wire_length_mm", pre) * 1e-3;
  fp.damping_ratio = rd.pair(f, "damping_ratio", pre);
  for (int j = 0; j < 2; ++j) {
    if (fp.damping_ratio[j] < 0 || fp.damping_ratio[j] >= 1) {
      rd.fail(f["damping_ratio"], pre + "damping_ratio[" + std::to_string(j) + "]",
              fp.damping_ratio[j], "must be in [0, 1)");
    }
  }
  if (f["tip_load"]) {
    const YAML::Node t = rd.section(f, "tip_load", false, pre);
    const std::string tp = pre + "tip_load.";
    rd.known(t, {"stiffness_N_per_m", "rest_length_mm", "end_mean_mm", "end_amplitude_mm", "period_s"}, tp);
    TipSpringLoad tl;
    tl.stiffness_N_per_m = rd.positive(t, "stiffness_N_per_m", tp);
    tl.rest_length_m = rd.number(t, "rest_length_mm", tp) * 1e-3;
    tl.end_mean_m = rd.number(t, "end_mean_mm", tp) * 1e-3;
    tl.end_amplitude_m = rd.number(t, "end_amplitude_mm", tp) * 1e-3;
    tl.period_s = rd.positive(t, "period_s", tp);
    fp.tip_load = tl;
  }
  const double travel = g.pulley_radius_m * 1.0;  // wire length change per rad
  if (fp.wire_length_m <= 4 * travel) {
    rd.fail(f["wire_length_mm"], pre + "wire_length_mm", fp.wire_length_m * 1e3,
            "is too short for the pulley radius (needs > 4 R)");
  }
  rig.finger = fp;
}

void parse_beam(const YAML::Node& root, const Reader& rd, Rig& rig) {
  const YAML::Node b = rd.section(root, "beam", true);
  const std::string pre = "beam.";
  rd.known(b, {"width_mm", "thickness_mm", "length_mm", "wire_width_mm", "wire_thickness_mm",
               "wire_offset_mm", "wire_centre_x_mm", "matrix_modulus_GPa", "matrix", "wire",
               "heat_transfer_W_per_m2K", "mesh_refinement", "thermal_step_s"},
           pre);
  BeamParameters bp;
  BeamCrossSection& s = bp.section;
  s.width_m = rd.positive(b, "width_mm", pre) * 1e-3;
  s.thickness_m = rd.positive(b, "thickness_mm", pre) * 1e-3;
  bp.length_m = rd.positive(b, "length_mm", pre) * 1e-3;
  s.wire_width_m = rd.positive(b, "wire_width_mm", pre) * 1e-3;
  s.wire_thickness_m = rd.positive(b, "wire_thickness_mm", pre) * 1e-3;
  s.wire_offset_m = rd.positive(b, "wire_offset_mm", pre) * 1e-3;
  s.wire_centre_x_m = rd.positive(b, "wire_centre_x_mm", pre) * 1e-3;
  if (s.wire_offset_m + 0.5 * s.wire_thickness_m >= 0.5 * s.thickness_m) {
    rd.fail(b["wire_offset_mm"], pre + "wire_offset_mm", s.wire_offset_m * 1e3,
            "puts the wire outside the beam (offset + wire_thickness/2 must be < thickness/2)");
  }
  if (s.wire_centre_x_m + 0.5 * s.wire_width_m >= 0.5 * s.width_m ||
      s.wire_centre_x_m - 0.5 * s.wire_width_m <= 0) {
    rd.fail(b["wire_centre_x_mm"], pre + "wire_centre_x_mm", s.wire_centre_x_m * 1e3,
            "puts the wire outside its half of the section (needs wire_width/2 < x < width/2 - "
            "wire_width/2)");
  }
  bp.matrix_modulus_Pa = rd.positive(b, "matrix_modulus_GPa", pre) * 1e9;
  const YAML::Node m = rd.section(b, "matrix", true, pre);
  rd.known(m, {"density_kg_per_m3", "specific_heat_J_per_kgK", "conductivity_W_per_mK"}, pre + "matrix.");
  bp.thermal.matrix_density_kg_per_m3 = rd.positive(m, "density_kg_per_m3", pre + "matrix.");
  bp.thermal.matrix_specific_heat_J_per_kgK = rd.positive(m, "specific_heat_J_per_kgK", pre + "matrix.");
  bp.thermal.matrix_conductivity_W_per_mK = rd.positive(m, "conductivity_W_per_mK", pre + "matrix.");
  const YAML::Node w = rd.section(b, "wire", true, pre);
  rd.known(w, {"density_kg_per_m3", "specific_heat_J_per_kgK", "conductivity_W_per_mK",
               "resistivity_ohm_m"}, pre + "wire.");
  bp.thermal.wire_density_kg_per_m3 = rd.positive(w, "density_kg_per_m3", pre + "wire.");
  bp.thermal.wire_specific_heat_J_per_kgK = rd.positive(w, "specific_heat_J_per_kgK", pre + "wire.");
  bp.thermal.wire_conductivity_W_per_mK = rd.positive(w, "conductivity_W_per_mK", pre + "wire.");
  bp.thermal.wire_resistivity_ohm_m = rd.positive(w, "resistivity_ohm_m", pre + "wire.");
  bp.thermal.heat_transfer_W_per_m2K = rd.positive(b, "heat_transfer_W_per_m2K", pre);
  bp.thermal.ambient_C = rig.ambient_C;
  const double refinement = rd.number_or(b, "mesh_refinement", pre, 2);
  if (refinement < 1 || refinement > 8 || refinement != static_cast<int>(refinement)) {
    rd.fail(b["mesh_refinement"], pre + "mesh_refinement", refinement, "must be an integer 1..8");
  }
  bp.mesh_refinement = static_cast<int>(refinement);
  bp.thermal_step_s = rd.positive_or(b, "thermal_step_s", pre, 0.01);
  rig.beam = bp;
}

void parse_sensors(const YAML::Node& root, const Reader& rd, Rig& rig) {
  std::vector<std::string> names;
  std::string unit;
  double si_per_file = 1;
  switch (rig.type) {
    case RigType::mass:
    case RigType::bias_spring:
    case RigType::differential:
      names = {"q"};
      unit = "mm";
      si_per_file = 1e-3;
      break;
    case RigType::finger:
      names = {"phi1", "phi2"};
      unit = "rad";
      break;
    case RigType::beam:
      names = {"curvature"};
      unit = "per_m";
      break;
    case RigType::frame:
      names = {"curvature1", "curvature2", "curvature3", "curvature4"};
      unit = "per_m";
      break;
  }
  const YAML::Node s = rd.section(root, "sensors", true);
  rd.known(s, std::set<std::string>(names.begin(), names.end()), "sensors.");
  for (const std::string& n : names) {
    const YAML::Node e = rd.section(s, n, true, "sensors.");
    const std::string pre = "sensors." + n + ".";
    rd.known(e, {"resolution_" + unit, "noise_" + unit}, pre);
    SensorParameters sp;
    sp.resolution = rd.non_negative_or(e, "resolution_" + unit, pre, 0) * si_per_file;
    sp.noise_sigma = rd.non_negative_or(e, "noise_" + unit, pre, 0) * si_per_file;
    rig.sensors.push_back(sp);
  }
}

void parse_pi(const YAML::Node& root, const Reader& rd, Rig& rig) {
  std::vector<std::string> channels;
  std::string kp_key;
  double si_factor = 1;  // file gain -> A^2 per SI output unit
  switch (rig.type) {
    case RigType::mass:
    case RigType::bias_spring:
      kp_key = "kp_A2_per_m";
      break;
    case RigType::differential:
      kp_key = "kp_A2_per_m";
      break;
    case RigType::finger:
      kp_key = "kp_A2_per_rad";
      break;
    case RigType::beam:
      kp_key = "kp_A2_m";  // A^2 per (1/m) of curvature error
      break;
    case RigType::frame:
      kp_key = "kp_A2_m";
      break;
  }
  channels = rig.channel_names();
  const YAML::Node p = rd.section(root, "pi", true);
  rd.known(p, std::set<std::string>(channels.begin(), channels.end()), "pi.");
  // per-wire amplifiers: channels come in pairs (wire1, wire2; joint1_pos, joint1_neg ...), each
  // pair with one PI (docs/runtime.md), the first's; the second may be left out and, if given,
  // must be the same
  const bool one_pi_for_two = rig.amplifier == Amplifier::per_wire;
  for (std::size_t i = 0; i < channels.size(); ++i) {
    const std::string& c = channels[i];
    const bool second = one_pi_for_two && i % 2 == 1;
    if (second && !p[c]) {
      rig.pi.push_back(rig.pi.at(i - 1));
      continue;
    }
    const YAML::Node e = rd.section(p, c, true, "pi.");
    const std::string pre = "pi." + c + ".";
    rd.known(e, {kp_key, "ti_s"}, pre);
    PiGains g;
    g.kp = rd.non_negative_or(e, kp_key, pre, -1) * si_factor;
    if (g.kp < 0) throw RigError(where(rd.source(), e) + ": missing key '" + pre + kp_key + "'");
    g.ti_s = rd.positive(e, "ti_s", pre);
    if (second && (g.kp != rig.pi.at(i - 1).kp || g.ti_s != rig.pi.at(i - 1).ti_s)) {
      throw RigError(where(rd.source(), e) + ": key 'pi." + c + "': a pair with one amplifier per wire has one PI, "
                     "with pi." + channels[i - 1] + "'s gains; leave pi." + c + " out or give it the same kp and ti_s");
    }
    rig.pi.push_back(g);
  }
}

void parse_mismatch(const YAML::Node& root, const Reader& rd, Rig& rig) {
  const YAML::Node m = rd.section(root, "mismatch", false);
  if (!m) return;
  const std::string pre = "mismatch.";
  const bool beam = rig.type == RigType::beam || rig.type == RigType::frame;
  const bool prestrained = rig.type == RigType::differential || rig.type == RigType::finger || beam;
  std::set<std::string> keys = {"seed", "ambient_offset_K", "transformation_stress_offset_MPa",
                                "transformation_stress_sigma_MPa"};
  if (beam) {
    keys.insert("heat_transfer_scale");
  } else {
    for (const char* k : {"tau_scale", "c_scale", "tau_rel_sigma", "c_rel_sigma"}) keys.insert(k);
  }
  if (prestrained) {
    keys.insert("prestrain_offset");
    keys.insert("prestrain_sigma");
  }
  for (const auto& kv : m) {
    const std::string k = kv.first.as<std::string>();
    if (keys.count(k)) continue;
    std::string why;
    if (k == "heat_transfer_scale") why = "a free wire's heat transfer is in tau and c: use tau_scale, c_scale";
    if (k == "tau_scale" || k == "c_scale" || k == "tau_rel_sigma" || k == "c_rel_sigma")
      why = "the beam's thermal model is the FEM: use heat_transfer_scale";
    if (k == "prestrain_offset" || k == "prestrain_sigma")
      why = "this rig's wire is not pre-strained: its state comes from the load at rest";
    if (!why.empty()) {
      throw RigError(where(rd.source(), kv.first) + ": key '" + pre + k + "' does not apply to a " +
                     to_string(rig.type) + " rig (" + why + ")");
    }
  }
  rd.known(m, keys, pre);
  Mismatch& mm = rig.mismatch;
  const double seed = rd.number_or(m, "seed", pre, 1);
  if (seed < 0 || seed > 9007199254740992.0 || seed != std::floor(seed)) {
    rd.fail(m["seed"], pre + "seed", seed, "must be an integer in [0, 2^53]");
  }
  mm.seed = static_cast<std::uint64_t>(seed);
  mm.ambient_offset_K = rd.number_or(m, "ambient_offset_K", pre, 0);
  mm.tau_scale = rd.positive_or(m, "tau_scale", pre, 1);
  mm.c_scale = rd.positive_or(m, "c_scale", pre, 1);
  mm.heat_transfer_scale = rd.positive_or(m, "heat_transfer_scale", pre, 1);
  mm.transformation_stress_offset_MPa = rd.number_or(m, "transformation_stress_offset_MPa", pre, 0);
  mm.prestrain_offset = rd.number_or(m, "prestrain_offset", pre, 0);
  mm.tau_rel_sigma = rd.non_negative_or(m, "tau_rel_sigma", pre, 0);
  mm.c_rel_sigma = rd.non_negative_or(m, "c_rel_sigma", pre, 0);
  mm.transformation_stress_sigma_MPa = rd.non_negative_or(m, "transformation_stress_sigma_MPa", pre, 0);
  mm.prestrain_sigma = rd.non_negative_or(m, "prestrain_sigma", pre, 0);
  if (mm.tau_rel_sigma >= 0.3 || mm.c_rel_sigma >= 0.3) {
    throw RigError(where(rd.source(), m) + ": mismatch tau_rel_sigma / c_rel_sigma must be < 0.3 "
                   "(a relative spread; a larger one can draw non-physical negative values)");
  }
}

void parse_camera(const YAML::Node& root, const Reader& rd, Rig& rig) {
  const YAML::Node c = rd.section(root, "camera", true);
  const std::string pre = "camera.";
  rd.known(c, {"distance_S_mm", "lens_to_ccd_B_mm", "pixel_size_um", "image_width_px",
               "image_height_px", "principal_point_px", "frame_angle_deg", "marker_diameter_mm",
               "frame_offset_mm", "frame_height_mm", "threshold_grey", "search_window_px"},
           pre);
  CameraParameters cp;
  const auto whole = [&](const char* key, double fallback, double lo, double hi) {
    const double v = rd.number_or(c, key, pre, fallback);
    if (v != std::floor(v) || v < lo || v > hi) {
      rd.fail(c[key], pre + key, v, "must be an integer in [" + fmt(lo) + ", " + fmt(hi) + "]");
    }
    return static_cast<int>(v);
  };
  cp.distance_S_m = rd.positive(c, "distance_S_mm", pre) * 1e-3;
  cp.lens_to_ccd_B_m = rd.positive(c, "lens_to_ccd_B_mm", pre) * 1e-3;
  cp.pixel_size_m = rd.positive(c, "pixel_size_um", pre) * 1e-6;
  cp.image_width_px = whole("image_width_px", 512, 16, 8192);
  cp.image_height_px = whole("image_height_px", 512, 16, 8192);
  cp.principal_point_px = c["principal_point_px"]
                              ? rd.pair(c, "principal_point_px", pre)
                              : std::array<double, 2>{0.5 * cp.image_width_px, 0.5 * cp.image_height_px};
  const double angle = rd.number(c, "frame_angle_deg", pre);
  if (!(angle > 5 && angle < 85)) rd.fail(c["frame_angle_deg"], pre + "frame_angle_deg", angle, "must be in (5, 85) degrees");
  cp.frame_angle_rad = angle * M_PI / 180.0;
  cp.marker_diameter_m = rd.positive(c, "marker_diameter_mm", pre) * 1e-3;
  cp.frame_offset_m = rd.number_or(c, "frame_offset_mm", pre, 12) * 1e-3;
  cp.frame_height_m = rd.number_or(c, "frame_height_mm", pre, 0) * 1e-3;
  cp.threshold_grey = whole("threshold_grey", 127, 1, 255);
  cp.search_window_px = whole("search_window_px", 41, 5, 1024);
  if (cp.distance_S_m <= 10 * cp.lens_to_ccd_B_m) {
    rd.fail(c["distance_S_mm"], pre + "distance_S_mm", cp.distance_S_m * 1e3,
            "must be much larger than lens_to_ccd_B_mm (the camera looks at the frame from afar)");
  }
  rig.camera = cp;
}

// --- runtime sections (docs/runtime.md): daq: and safety: ---

/// Output names and their file unit, channel names, of a rig (as parse_sensors/parse_pi).
void runtime_names(const Rig& rig, std::vector<std::string>& outputs, std::string& unit,
                   std::vector<std::string>& channels) {
  switch (rig.type) {
    case RigType::mass:
    case RigType::bias_spring:
    case RigType::differential: outputs = {"q"}; unit = "mm"; break;
    case RigType::finger: outputs = {"phi1", "phi2"}; unit = "rad"; break;
    case RigType::beam: outputs = {"curvature"}; unit = "per_m"; break;
    case RigType::frame:
      outputs = {"curvature1", "curvature2", "curvature3", "curvature4"};
      unit = "per_m";
      break;
  }
  channels = rig.channel_names();
}

DaqChannelSpec parse_daq_channel(const YAML::Node& e, const Reader& rd, const std::string& pre,
                                 const std::string& unit) {
  DaqChannelSpec c;
  const auto whole = [&](const char* key, double fallback, double lo) {
    const double v = rd.number_or(e, key, pre, fallback);
    if (v != std::floor(v) || v < lo || v > 65535) rd.fail(e[key], pre + key, v, "must be a whole number >= " + fmt(lo));
    return static_cast<int>(v);
  };
  c.subdevice = e["subdevice"] ? whole("subdevice", 0, 0) : -1;
  c.channel = whole("channel", 0, 0);
  c.range = whole("range", 0, 0);
  if (const YAML::Node a = e["aref"]) {
    static const std::set<std::string> arefs = {"ground", "common", "diff", "other"};
    if (!a.IsScalar() || !arefs.count(a.Scalar())) {
      throw RigError(where(rd.source(), a) + ": key '" + pre + "aref': value '" +
                     (a.IsScalar() ? input::escape(a.Scalar()) : std::string("?")) + "' is not one of ground, common, diff, other");
    }
    c.aref = a.Scalar();
  }
  c.offset = rd.number_or(e, "offset_" + unit, pre, 0);
  c.per_volt = rd.number_or(e, unit + "_per_V", pre, 1);
  if (c.per_volt == 0) rd.fail(e[unit + "_per_V"], pre + unit + "_per_V", 0, "must not be 0");
  return c;
}

void parse_daq(const YAML::Node& root, const Reader& rd, Rig& rig) {
  const YAML::Node d = rd.section(root, "daq", false);
  if (!d) return;
  std::vector<std::string> outs, chans;
  std::string unit;
  runtime_names(rig, outs, unit, chans);
  rd.known(d, {"device", "calibration_file", "inputs", "outputs"}, "daq.");
  DaqSpec spec;
  if (d["device"]) spec.device = d["device"].Scalar();
  if (d["calibration_file"]) spec.calibration_file = d["calibration_file"].Scalar();
  if (const YAML::Node in = rd.section(d, "inputs", false, "daq.")) {
    rd.known(in, std::set<std::string>(outs.begin(), outs.end()), "daq.inputs.");
    for (const std::string& o : outs) {
      const YAML::Node e = rd.section(in, o, false, "daq.inputs.");
      if (!e) continue;
      const std::string pre = "daq.inputs." + o + ".";
      rd.known(e, {"subdevice", "channel", "range", "aref", "offset_" + unit, unit + "_per_V", "valid_" + unit,
                   "max_step_" + unit},
               pre);
      DaqInputSpec is;
      is.channel = parse_daq_channel(e, rd, pre, unit);
      if (e["valid_" + unit]) {
        is.valid = rd.pair(e, "valid_" + unit, pre);
        if (!((*is.valid)[0] < (*is.valid)[1])) {
          rd.fail(e["valid_" + unit], pre + "valid_" + unit, (*is.valid)[0], "must be below the upper end");
        }
      }
      if (e["max_step_" + unit]) is.max_step = rd.positive(e, "max_step_" + unit, pre);
      spec.inputs.emplace_back(o, is);
    }
  }
  if (const YAML::Node out = rd.section(d, "outputs", false, "daq.")) {
    rd.known(out, std::set<std::string>(chans.begin(), chans.end()), "daq.outputs.");
    for (const std::string& c : chans) {
      const YAML::Node e = rd.section(out, c, false, "daq.outputs.");
      if (!e) continue;
      const std::string pre = "daq.outputs." + c + ".";
      rd.known(e, {"subdevice", "channel", "range", "aref", "offset_A", "A_per_V"}, pre);
      spec.outputs.emplace_back(c, parse_daq_channel(e, rd, pre, "A"));
    }
  }
  rig.daq = spec;
}

void parse_safety(const YAML::Node& root, const Reader& rd, Rig& rig) {
  SafetySpec& sp = rig.safety;
  std::vector<std::string> outs, chans;
  std::string unit;
  runtime_names(rig, outs, unit, chans);
  sp.max_tracking_error.assign(outs.size(), std::nullopt);
  sp.stuck_ticks = std::max(40, static_cast<int>(std::lround(2 * rig.sample_rate_Hz)));
  const YAML::Node s = rd.section(root, "safety", false);
  if (!s) return;
  rd.known(s, {"schedule_current", "temperature", "sensor_range", "sensor_jump", "sensor_stuck", "tracking_error",
               "overruns", "daq_error", "estimate"},
           "safety.");
  const auto policy_text = [&](const YAML::Node& n, const std::string& key) {
    static const std::set<std::string> ok = {"warn", "hold", "stop"};
    if (!n.IsScalar() || !ok.count(n.Scalar())) {
      throw RigError(where(rd.source(), n) + ": key '" + key + "': value '" + (n.IsScalar() ? input::escape(n.Scalar()) : "?") +
                     "' is not a policy (expected warn, hold or stop)");
    }
    return n.Scalar();
  };
  // an entry is a policy, or a mapping with `policy:` and its numbers
  const auto entry = [&](const char* key, std::string& policy,
                         const std::set<std::string>& more) -> std::optional<YAML::Node> {
    const YAML::Node n = s[key];
    if (!n) return std::nullopt;
    const std::string k = std::string("safety.") + key;
    if (n.IsScalar()) {
      policy = policy_text(n, k);
      return std::nullopt;
    }
    if (!n.IsMap()) throw RigError(where(rd.source(), n) + ": key '" + k + "': expected a policy or a mapping");
    std::set<std::string> keys = more;
    keys.insert("policy");
    rd.known(n, keys, k + ".");
    if (n["policy"]) policy = policy_text(n["policy"], k + ".policy");
    return n;
  };
  if (const YAML::Node n = s["schedule_current"]) {
    if (!n.IsScalar() || (n.Scalar() != "refuse" && n.Scalar() != "clamp")) {
      throw RigError(where(rd.source(), n) + ": key 'safety.schedule_current': value '" +
                     (n.IsScalar() ? input::escape(n.Scalar()) : "?") + "' is not refuse or clamp");
    }
    sp.schedule_current = n.Scalar();
  }
  entry("temperature", sp.temperature, {});
  entry("sensor_range", sp.sensor_range, {});
  entry("sensor_jump", sp.sensor_jump, {});
  entry("daq_error", sp.daq_error, {});
  if (const auto m = entry("sensor_stuck", sp.sensor_stuck, {"ticks", "min_change_A"})) {
    const YAML::Node& n = *m;
    const double t = rd.number_or(n, "ticks", "safety.sensor_stuck.", sp.stuck_ticks);
    if (t < 2 || t != std::floor(t)) rd.fail(n["ticks"], "safety.sensor_stuck.ticks", t, "must be a whole number >= 2");
    sp.stuck_ticks = static_cast<int>(t);
    sp.stuck_min_change_A = rd.non_negative_or(n, "min_change_A", "safety.sensor_stuck.", sp.stuck_min_change_A);
  }
  if (const auto m = entry("tracking_error", sp.tracking_error, {"max_" + unit})) {
    const YAML::Node& n = *m;
    if (n["max_" + unit]) {
      const double v = rd.positive(n, "max_" + unit, "safety.tracking_error.");
      sp.max_tracking_error.assign(outs.size(), v);
    }
  }
  if (const auto m = entry("overruns", sp.overruns, {"max_count"})) {
    const YAML::Node& n = *m;
    const double c = rd.number_or(n, "max_count", "safety.overruns.", sp.max_overruns);
    if (c < 0 || c != std::floor(c)) rd.fail(n["max_count"], "safety.overruns.max_count", c, "must be a whole number >= 0");
    sp.max_overruns = static_cast<int>(c);
  }
  if (const YAML::Node e = rd.section(s, "estimate", false, "safety.")) {
    rd.known(e, {"tau_s", "c_K_per_A2"}, "safety.estimate.");
    sp.estimate_tau_s = rd.positive(e, "tau_s", "safety.estimate.");
    sp.estimate_c_K_per_A2 = rd.positive(e, "c_K_per_A2", "safety.estimate.");
  }
}

/// Refuses a rig whose load puts more than kMaxPlausibleWireStress_MPa in a wire at rest, naming
/// the key that sets the load and the numbers.
void check_rest_stress(const YAML::Node& root, const Rig& rig) {
  if (rig.type == RigType::beam || rig.type == RigType::frame) return;
  double worst = 0;
  std::string worst_wire;
  if (rig.type == RigType::mass) {  // 3.1 at rest: the wire carries the weight
    worst = rig.mass_kg * 9.81 / rig.wire.area_m2 * 1e-6;
    worst_wire = "wire";
  } else {
    for (const auto& [name, sigma] : rest_wire_stresses_MPa(rig)) {
      if (std::abs(sigma) > std::abs(worst)) {
        worst = sigma;
        worst_wire = name;
      }
    }
  }
  if (!(std::abs(worst) > kMaxPlausibleWireStress_MPa)) return;
  const double area_mm2 = rig.wire.area_m2 * 1e6;
  std::string key = "prestrain", load = "the pre-strain";
  if (rig.type == RigType::mass) {
    key = "mechanics.mass_kg";
    load = fmt(rig.mass_kg) + " kg x 9.81 m/s^2 = " + fmt(rig.mass_kg * 9.81) + " N";
  } else if (rig.type == RigType::bias_spring) {
    key = "spring.pretension_mm";
    load = "the mass and the spring's pretension";
  }
  // (a missing key's node is invalid: look it up without assigning to it)
  const YAML::Node at = rig.type == RigType::mass          ? root["mechanics"]["mass_kg"]
                        : rig.type == RigType::bias_spring ? root["spring"]["pretension_mm"]
                                                           : root["prestrain"];
  throw RigError(
      where(rig.source, at.IsDefined() ? at : root) + ": key '" + key + "': " + load + " puts " +
      fmt(worst) + " MPa in wire '" + worst_wire + "' (" + fmt(area_mm2) +
      " mm^2) at rest, above " + fmt(kMaxPlausibleWireStress_MPa) +
      " MPa, the most a NiTi wire develops even heated while clamped (thesis, Summary): the wire "
      "would break or stretch permanently");
}

}  // namespace

Rig parse_rig(const std::string& text, const std::string& source, const std::string& base_dir) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw RigError(source + ":" + std::to_string(e.mark.line + 1) + ":" +
                   std::to_string(e.mark.column + 1) + ": not valid YAML: " + input::escape(e.msg, 200));
  }
  if (!root.IsMap()) throw RigError(source + ": expected a YAML mapping (format: smactl-rig/1)");
  yaml_input::reject_duplicate_keys<RigError>(root, source);
  const Reader rd(source);
  const YAML::Node format = root["format"];
  if (!format || !format.IsScalar() || format.Scalar() != "smactl-rig/1") {
    throw RigError((format ? where(source, format) : source) +
                   ": key 'format': expected 'smactl-rig/1', got '" +
                   (format && format.IsScalar() ? input::escape(format.Scalar()) : std::string("(missing)")) + "'");
  }
  Rig rig;
  rig.source = source;
  rig.type = parse_type(root, rd);
  const bool beam = rig.type == RigType::beam || rig.type == RigType::frame;
  const bool one_dof = rig.type == RigType::mass || rig.type == RigType::bias_spring ||
                       rig.type == RigType::differential;
  std::set<std::string> keys = {"format", "name", "type", "description", "material", "ambient_C",
                                "sample_rate_Hz", "internal_step_s", "limits", "da", "sensors",
                                "pi", "mismatch", "assumptions", "daq", "safety"};
  if (!beam) keys.insert("wire");
  if (one_dof) keys.insert("mechanics");
  if (rig.type == RigType::bias_spring) keys.insert("spring");
  if (rig.type == RigType::differential || rig.type == RigType::finger || beam) keys.insert("prestrain");
  if (rig.type == RigType::differential || rig.type == RigType::finger) keys.insert("amplifier");
  if (rig.type == RigType::finger) keys.insert("finger");
  if (beam) keys.insert("beam");
  if (rig.type == RigType::frame) keys.insert("camera");  // runtime/camera, §5.5.1
  rd.known(root, keys, "");

  rig.name = root["name"] && root["name"].IsScalar() ? root["name"].Scalar() : to_string(rig.type);
  const YAML::Node mat = root["material"];
  if (!mat || !mat.IsScalar()) {
    throw RigError(where(source, root) + ": missing key 'material' ('niti-default' or a path)");
  }
  try {
    std::string ref = mat.Scalar();
    if (ref != kDefaultMaterialName && std::filesystem::path(ref).is_relative()) {
      ref = (std::filesystem::path(base_dir) / ref).string();
    }
    rig.material = resolve_material(ref);
  } catch (const MaterialError& e) {
    throw RigError(where(source, mat) + ": key 'material': " + e.what());
  }
  rig.ambient_C = rd.number_or(root, "ambient_C", "", 22.0);
  if (rig.ambient_C < rig.material.theta_min_C || rig.ambient_C > rig.material.theta_max_C) {
    rd.fail(root["ambient_C"], "ambient_C", rig.ambient_C,
            "lies outside the material's temperature range [" + fmt(rig.material.theta_min_C) +
                ", " + fmt(rig.material.theta_max_C) + "] C");
  }
  rig.sample_rate_Hz = rd.positive_or(root, "sample_rate_Hz", "", 20.0);
  rig.internal_step_s = rd.positive_or(root, "internal_step_s", "", std::min(1e-4, 0.5 / rig.sample_rate_Hz));
  if (rig.internal_step_s > 0.5 / rig.sample_rate_Hz) {
    rd.fail(root["internal_step_s"], "internal_step_s", rig.internal_step_s,
            "must be at most half the sample period " + fmt(1.0 / rig.sample_rate_Hz) + " s");
  }

  const YAML::Node lim = rd.section(root, "limits", true);
  rd.known(lim, {"max_current_A", "max_temperature_C", "max_heating_rate_K_per_s",
                 "max_sustained_current_A", "sustained_window_s"},
           "limits.");
  rig.limits.max_current_A = rd.positive(lim, "max_current_A", "limits.");
  rig.limits.max_temperature_C = rd.number(lim, "max_temperature_C", "limits.");
  if (rig.limits.max_temperature_C <= rig.ambient_C) {
    rd.fail(lim["max_temperature_C"], "limits.max_temperature_C", rig.limits.max_temperature_C,
            "must be above ambient_C");
  }
  rig.limits.max_heating_rate_K_per_s = rd.positive(lim, "max_heating_rate_K_per_s", "limits.");
  rig.limits.max_sustained_current_A = rd.positive_or(
      lim, "max_sustained_current_A", "limits.", std::numeric_limits<double>::infinity());
  rig.limits.sustained_window_s = rd.positive_or(lim, "sustained_window_s", "limits.", 10.0);
  const YAML::Node da = rd.section(root, "da", false);
  if (da) {
    rd.known(da, {"resolution_A"}, "da.");
    rig.da_resolution_A = rd.non_negative_or(da, "resolution_A", "da.", 5e-4);
  }

  if (!beam) parse_wire(root, rd, rig);
  if (one_dof) {
    const YAML::Node me = rd.section(root, "mechanics", true);
    rd.known(me, {"mass_kg", "damping_N_s_per_m"}, "mechanics.");
    rig.mass_kg = rd.positive(me, "mass_kg", "mechanics.");
    rig.damping_N_s_per_m = rd.non_negative_or(me, "damping_N_s_per_m", "mechanics.", 0);
  }
  if (rig.type == RigType::bias_spring) {
    const YAML::Node sp = rd.section(root, "spring", true);
    rd.known(sp, {"stiffness_N_per_m", "pretension_mm"}, "spring.");
    rig.spring = BiasSpring{rd.positive(sp, "stiffness_N_per_m", "spring."),
                            rd.number(sp, "pretension_mm", "spring.") * 1e-3};
  }
  if (keys.count("prestrain")) parse_prestrain(root, rd, rig);
  if (const YAML::Node a = root["amplifier"]) {  // before pi: and daq:, whose keys are the channels
    if (!a.IsScalar() || (a.Scalar() != "single" && a.Scalar() != "per-wire")) {
      throw RigError(where(source, a) + ": key 'amplifier': value '" + (a.IsScalar() ? input::escape(a.Scalar()) : "?") +
                     "' is not an amplifier set-up (expected single: one amplifier per pair whose sign picks "
                     "the wire, as in the thesis; or per-wire: one amplifier per wire)");
    }
    rig.amplifier = a.Scalar() == "per-wire" ? Amplifier::per_wire : Amplifier::single;
  }
  if (rig.type == RigType::finger) parse_finger(root, rd, rig);
  if (beam) {
    parse_beam(root, rd, rig);
    const double ratio = (1.0 / rig.sample_rate_Hz) / rig.beam->thermal_step_s;
    if (std::abs(ratio - std::round(ratio)) > 1e-6 || std::round(ratio) < 1) {
      const YAML::Node at = root["beam"]["thermal_step_s"] ? root["beam"]["thermal_step_s"] : root["beam"];
      throw RigError(where(source, at) + ": key 'beam.thermal_step_s': value " +
                     fmt(rig.beam->thermal_step_s) + " must divide the sample period " +
                     fmt(1.0 / rig.sample_rate_Hz) + " s into whole steps");
    }
  }
  parse_sensors(root, rd, rig);
  parse_pi(root, rd, rig);
  parse_mismatch(root, rd, rig);
  parse_daq(root, rd, rig);     // runtime: DAQ mapping (docs/runtime.md)
  parse_safety(root, rd, rig);  // runtime: safety policies
  if (rig.type == RigType::frame && root["camera"]) parse_camera(root, rd, rig);
  if (const YAML::Node a = root["assumptions"]) {
    if (!a.IsSequence()) throw RigError(where(source, a) + ": key 'assumptions': expected a list of texts");
    for (const auto& x : a) {
      if (!x.IsScalar()) {
        throw RigError(where(source, x) + ": key 'assumptions': each entry must be a text (quote "
                       "it if it contains ': ')");
      }
      rig.assumptions.push_back(x.Scalar());
    }
  }
  check_rest_stress(root, rig);
  return rig;
}

std::vector<std::pair<std::string, double>> rest_wire_stresses_MPa(const Rig& rig) {
  std::vector<std::pair<std::string, double>> out;
  if (rig.type == RigType::beam || rig.type == RigType::frame) return out;
  const std::unique_ptr<Plant> plant = make_plant(rig, false);
  std::vector<WireReport> wr(plant->wire_names().size());
  plant->wire_reports(wr);
  // nominal: the wire's force over its cross-section area_mm2 (the mass rig's M g / A at rest)
  for (std::size_t w = 0; w < wr.size(); ++w)
    out.emplace_back(plant->wire_names()[w], wr[w].force_N / rig.wire.area_m2 * 1e-6);
  return out;
}

Rig load_rig_file(const std::string& path) {
  const std::string text = input::read_file<RigError>(path, input::kMaxYamlBytes, "rig file");
  const std::filesystem::path p(path);
  return parse_rig(text, path, p.has_parent_path() ? p.parent_path().string() : ".");
}

std::vector<std::string> builtin_rig_names() {
  std::vector<std::string> out;
  for (const auto& r : kBuiltinRigs) out.emplace_back(r.name);
  return out;
}

Rig resolve_rig(const std::string& name_or_path) {
  for (const auto& r : kBuiltinRigs) {
    if (name_or_path == r.name) return parse_rig(r.yaml, std::string("built-in rig '") + r.name + "'");
  }
  if (!std::filesystem::exists(name_or_path)) {
    std::string list;
    for (const auto& n : builtin_rig_names()) list += (list.empty() ? "" : ", ") + n;
    throw RigError(name_or_path + ": no such rig file, and not a built-in rig (" + list + ")");
  }
  return load_rig_file(name_or_path);
}

}  // namespace smactl::models
