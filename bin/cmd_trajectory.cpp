// `smactl trajectory`: writes a desired-motion file (docs/trajectories.md) from the
// thesis's generators: periodic waves (§3.2.2, §4.7.1, §5.6), a hold, the finger-tip circle
// (4.12), the loaded finger (4.14-4.15) and the frame shape sets of Table 5.10.
#include "commands.hpp"

#include <smactl/models/plant.hpp>
#include <smactl/models/reachability.hpp>
#include <smactl/models/rig.hpp>
#include <smactl/optimizer/inverse_model.hpp>
#include <smactl/trajectories/csv.hpp>
#include <smactl/trajectories/trajectory.hpp>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>
#include <vector>

namespace smactl::cli {

namespace {

namespace tr = smactl::trajectories;
namespace md = smactl::models;

constexpr double kQuarterPi = 0.7853981633974483;  // 45 deg: phi_m of Table 4.7

struct TrajectoryOptions {
  std::string shape, waveform = "sinusoid", output_column, rig, output, elbow = "positive";
  double amplitude = 0, offset = 0, period_s = 0, duration_s = 0, rate_Hz = 0, phase_rad = 0;
  double rise_fraction = 0.5, centre_x_mm = 135, centre_y_mm = 145;
  double spring_stiffness_N_per_m = 4, spring_rest_length_mm = 50;
  std::vector<std::string> waves, pieces;  // --shape sum: --wave; --shape sequence: --piece
  bool json = false;
  // the options, to know which were given
  CLI::Option *o_shape = nullptr, *o_waveform = nullptr, *o_column = nullptr, *o_amp = nullptr,
              *o_offset = nullptr, *o_period = nullptr, *o_duration = nullptr, *o_rate = nullptr,
              *o_phase = nullptr, *o_rise = nullptr, *o_cx = nullptr, *o_cy = nullptr,
              *o_elbow = nullptr, *o_ks = nullptr, *o_ls = nullptr;
};

bool given(const CLI::Option* o) {
  return o && o->count() > 0;
}

std::string num(double v) {
  return tr::format_number(v);
}

bool is_wave(const std::string& shape) {
  return shape == "sinusoid" || shape == "sawtooth" || shape == "block" || shape == "sum" ||
         shape == "sequence";
}
bool is_frame(const std::string& shape) {
  return shape.rfind("frame-", 0) == 0;
}

/// The rig family a column or rig belongs to, for matching shapes, columns and rigs.
enum class Family { none, translational, finger, beam, frame };

Family family_of(md::RigType t) {
  switch (t) {
    case md::RigType::mass:
    case md::RigType::bias_spring:
    case md::RigType::differential:
      return Family::translational;
    case md::RigType::finger:
      return Family::finger;
    case md::RigType::beam:
      return Family::beam;
    case md::RigType::frame:
      return Family::frame;
  }
  return Family::translational;
}

/// The rig at rest (§3.2, §3.4.1, §4.6, §5.2), outputs in file units in the plant's order.
std::vector<double> rest_outputs(const md::Rig& rig) {
  const std::unique_ptr<md::Plant> plant = md::make_plant(rig, false);
  std::vector<double> y(plant->outputs().size());
  plant->outputs_si(y);
  for (std::size_t i = 0; i < y.size(); ++i) y[i] *= plant->outputs()[i].file_per_si;
  return y;
}

/// Refuses a flag that the shape does not use, rather than ignoring it.
void refuse(const CLI::Option* o, const std::string& flag, const std::string& shape,
            const std::string& hint = "") {
  if (given(o)) {
    throw UserError(flag + " does not apply to --shape " + shape +
                    (hint.empty() ? "" : ": " + hint));
  }
}

void require_positive(const std::string& flag, double v, const std::string& what) {
  if (!(std::isfinite(v) && v > 0)) {
    throw UserError(flag + " " + num(v) + ": " + what + " must be a positive number");
  }
}

void require_finite(const std::string& flag, double v) {
  if (!std::isfinite(v)) throw UserError(flag + " " + num(v) + ": must be a finite number");
}

/// Per-column defaults of the periodic waves: amplitude and period from the thesis's
/// experiments.
struct WaveDefaults {
  double amplitude, period_s;
  const char* source;
};

WaveDefaults wave_defaults(const std::string& column) {
  if (column == "q_mm") return {1.5, 10.0, "§3.2.2: amplitude 1.5 mm, periods 5, 10, 15 s"};
  if (column == "phi1_rad" || column == "phi2_rad") {
    return {0.2, 20.0, "§4.7.1: periods 10, 20, 30, 100 s; amplitude 0.2 rad chosen"};
  }
  return {0.2, 10.0, "§5.6: amplitude 0.2 1/m, periods 5 and 10 s"};
}

struct Generated {
  tr::Trajectory trajectory;
  std::map<std::string, std::string> metadata;
};

Generated generate(const TrajectoryOptions& o, const std::optional<md::Rig>& rig) {
  const Family rig_family = rig ? family_of(rig->type) : Family::none;
  std::string shape = o.shape;
  if (!given(o.o_shape)) {
    shape = rig_family == Family::finger  ? "circle"
            : rig_family == Family::frame ? "frame-sphere"
                                          : "sinusoid";
  }
  const std::string rig_desc =
      rig ? "rig '" + rig->name + "' (" + md::to_string(rig->type) + ")" : std::string();
  // Which rig family the shape needs.
  Family shape_family = Family::none;
  if (shape == "circle" || shape == "tip-load") shape_family = Family::finger;
  if (is_frame(shape)) shape_family = Family::frame;
  if (rig_family != Family::none && shape_family != Family::none && rig_family != shape_family) {
    throw UserError("--shape " + shape + " needs a " +
                    (shape_family == Family::finger ? "finger" : "frame") + " rig; " + rig_desc +
                    " is not one");
  }
  if (rig_family == Family::frame && shape_family == Family::none) {
    throw UserError("--shape " + shape + ": " + rig_desc +
                    " takes --shape frame-sphere, frame-cylinder or frame-saddle (Table 5.10)");
  }
  const double rate_Hz = given(o.o_rate) ? o.rate_Hz : rig ? rig->sample_rate_Hz : 20.0;
  require_positive("--rate-Hz", rate_Hz, "the sample rate (Hz)");
  if (given(o.o_phase)) require_finite("--phase-rad", o.phase_rad);
  if (given(o.o_amp)) require_finite("--amplitude", o.amplitude);
  if (given(o.o_offset)) require_finite("--offset", o.offset);
  if (given(o.o_period)) require_positive("--period", o.period_s, "the period (s)");
  if (given(o.o_duration)) require_positive("--duration", o.duration_s, "the duration (s)");
  if (!is_frame(shape))
    refuse(o.o_waveform, "--waveform", shape, "it picks Psi_d of a frame shape");
  if (!(shape == "circle")) {
    refuse(o.o_cx, "--centre-x-mm", shape);
    refuse(o.o_cy, "--centre-y-mm", shape);
    refuse(o.o_elbow, "--elbow", shape);
  }
  if (shape != "tip-load") {
    refuse(o.o_ks, "--spring-stiffness-N-per-m", shape);
    refuse(o.o_ls, "--spring-rest-length-mm", shape);
  }
  if (shape != "sum" && !o.waves.empty()) throw UserError("--wave applies to --shape sum only");
  if (shape != "sequence" && !o.pieces.empty())
    throw UserError("--piece applies to --shape sequence only");
  const bool uses_sawtooth = shape == "sawtooth" || (is_frame(shape) && o.waveform == "sawtooth");
  if (!uses_sawtooth) refuse(o.o_rise, "--rise-fraction", shape, "it shapes a sawtooth");
  if (given(o.o_rise) && !(o.rise_fraction > 0 && o.rise_fraction <= 1)) {
    throw UserError("--rise-fraction " + num(o.rise_fraction) +
                    ": must be in (0, 1] (0.5 a symmetric triangle, 1 a classic sawtooth)");
  }
  if (!is_wave(shape) && shape != "hold") {
    refuse(o.o_column, "--output-column", shape, "its columns are fixed");
  }
  const auto duration_for = [&](double period_s) {
    return given(o.o_duration) ? o.duration_s : 2.0 * period_s;
  };

  Generated g;
  auto& meta = g.metadata;
  meta["generator"] = "smactl trajectory";
  meta["shape"] = shape;
  meta["rate_Hz"] = num(rate_Hz);
  if (rig) meta["rig"] = rig->name;
  const auto wrap = [](const std::string& flag, double value, const auto& f) {
    try {
      return f();
    } catch (const tr::TrajectoryError& e) {
      throw UserError(flag + " " + num(value) + ": " + e.what());
    }
  };

  if (is_wave(shape) || shape == "hold") {
    // One output follows the wave; the other joint of a finger holds at rest.
    std::string column = o.output_column;
    if (column.empty()) {
      column = rig_family == Family::finger ? "phi1_rad"
               : rig_family == Family::beam ? "curvature_per_m"
                                            : "q_mm";
    }
    const std::vector<std::string> allowed = {"q_mm", "phi1_rad", "phi2_rad", "curvature_per_m"};
    if (std::find(allowed.begin(), allowed.end(), column) == allowed.end()) {
      throw UserError("--output-column " + column + ": --shape " + shape +
                      " writes one of q_mm, phi1_rad, phi2_rad, curvature_per_m (x_mm, y_mm: "
                      "--shape circle; curvature1..4_per_m: --shape frame-*)");
    }
    const Family column_family = column == "q_mm"              ? Family::translational
                                 : column == "curvature_per_m" ? Family::beam
                                                               : Family::finger;
    if (rig_family != Family::none && column_family != rig_family) {
      throw UserError("--output-column " + column + " is not an output of " + rig_desc);
    }
    // Rest values: the rig's (a trajectory starts where the rig is), else 0 or phi_m.
    double rest = column_family == Family::finger ? kQuarterPi : 0.0;
    double other_rest = kQuarterPi;
    double wave_centre = rest;  // the default offset of a wave
    if (rig) {
      const std::vector<double> y = rest_outputs(*rig);
      const std::size_t i = column == "phi2_rad" ? 1 : 0;
      rest = wave_centre = y.at(i);
      if (column_family == Family::finger) other_rest = y.at(1 - i);
      meta["offset_default"] = "the rig at rest";
      // a wave around the rest state would ask for more than cold gives: centre it in the reach
      const md::RigReach reach = md::rig_reach(*rig);
      if (shape != "hold" && reach.computed) {
        const md::OutputReach& r = reach.outputs.at(i);
        wave_centre = 0.5 * (r.lo + r.hi);
        meta["offset_default"] = "the middle of the rig's reachable range [" + num(r.lo) + ", " +
                                 num(r.hi) + "] (rest " + num(r.rest) + ")";
      }
    }
    const double offset = given(o.o_offset) ? o.offset : shape == "hold" ? rest : wave_centre;
    const std::string unit = column.substr(column.find('_') + 1);
    tr::Waveform w = tr::hold(offset);
    double duration_s = 0;
    if (shape == "hold") {
      refuse(o.o_amp, "--amplitude", shape, "a hold stays at --offset");
      refuse(o.o_period, "--period", shape);
      refuse(o.o_phase, "--phase-rad", shape);
      duration_s = given(o.o_duration) ? o.duration_s : 10.0;
      meta["value_" + unit] = num(offset);
    } else {
      if (shape == "sum" || shape == "sequence") {
        refuse(o.o_amp, "--amplitude", shape, "give each wave's amplitude= in its spec");
        refuse(o.o_period, "--period", shape, "give each wave's period= in its spec");
        refuse(o.o_phase, "--phase-rad", shape, "give each wave's phase= in its spec");
      }
      if (shape == "sum") {
        if (o.waves.empty())
          throw UserError(
              "--shape sum needs one --wave per term, e.g. --wave sinusoid:amplitude=1,period=12");
        std::vector<tr::Waveform> terms;
        double longest_s = 0;
        for (const std::string& spec : o.waves) {
          tr::WaveSpec ws = [&] {
            try {
              return tr::parse_wave_spec(spec);
            } catch (const tr::TrajectoryError& e) {
              throw UserError(std::string("--wave: ") + e.what());
            }
          }();
          if (ws.duration_s > 0)
            throw UserError("--wave '" + spec +
                            "': duration= is for --piece; --duration sets the sum's");
          longest_s = std::max(longest_s, ws.period_s);
          terms.push_back(ws.wave);
        }
        w = tr::sum_of(terms, offset);
        duration_s = given(o.o_duration) ? o.duration_s : 2.0 * (longest_s > 0 ? longest_s : 10.0);
        meta["offset_" + unit] = num(offset);
        meta["waves"] = std::to_string(terms.size());
      } else if (shape == "sequence") {
        if (o.pieces.empty()) {
          throw UserError(
              "--shape sequence needs one --piece per segment, e.g. --piece "
              "hold:value=6,duration=5");
        }
        refuse(o.o_offset, "--offset", shape, "each piece gives its own values");
        std::vector<tr::Piece> pieces;
        for (const std::string& spec : o.pieces) {
          tr::WaveSpec ws = [&] {
            try {
              return tr::parse_wave_spec(spec);
            } catch (const tr::TrajectoryError& e) {
              throw UserError(std::string("--piece: ") + e.what());
            }
          }();
          if (!(ws.duration_s > 0))
            throw UserError("--piece '" + spec + "': needs duration= (s), the piece's length");
          pieces.push_back({ws.wave, ws.duration_s});
        }
        w = tr::sequence_of(pieces);
        duration_s = given(o.o_duration) ? o.duration_s : tr::total_duration_s(pieces);
        meta["pieces"] = std::to_string(pieces.size());
      } else {
        const WaveDefaults d = wave_defaults(column);
        tr::WaveParameters p;
        p.amplitude = given(o.o_amp) ? o.amplitude : d.amplitude;
        p.offset = offset;
        p.period_s = given(o.o_period) ? o.period_s : d.period_s;
        p.phase_rad = o.phase_rad;
        w = shape == "sinusoid"   ? tr::sinusoid(p)
            : shape == "sawtooth" ? tr::sawtooth(p, o.rise_fraction)
                                  : tr::block(p);
        duration_s = duration_for(p.period_s);
        meta["amplitude_" + unit] = num(p.amplitude);
        meta["offset_" + unit] = num(p.offset);
        meta["period_s"] = num(p.period_s);
        meta["phase_rad"] = num(p.phase_rad);
        if (shape == "sawtooth") meta["rise_fraction"] = num(o.rise_fraction);
        meta["phase_convention"] =
            "cycle position s = frac(t/T + phase/(2 pi)); at s = 0 sinusoid and sawtooth are at "
            "the offset going up, block at offset + amplitude";
        meta["defaults_from"] = d.source;
      }
    }
    g.trajectory = wrap("--duration", duration_s, [&] {
      tr::Trajectory t = tr::sample(w, duration_s, rate_Hz, column);
      if (column_family == Family::finger) {
        const std::string other = column == "phi1_rad" ? "phi2_rad" : "phi1_rad";
        t.add_column(other, std::vector<double>(t.rows(), other_rest));
        if (column == "phi2_rad") {  // phi1 first
          std::swap(t.columns[0], t.columns[1]);
          std::swap(t.values[0], t.values[1]);
        }
      }
      return t;
    });
    meta["waveform"] = w.description();
    return g;
  }

  if (shape == "circle") {
    refuse(o.o_offset, "--offset", shape, "use --centre-x-mm, --centre-y-mm");
    if (o.elbow != "positive" && o.elbow != "negative") {
      throw UserError("--elbow " + o.elbow + ": expected positive or negative");
    }
    const md::FingerGeometry geom = rig ? rig->finger->geometry : md::FingerGeometry{};
    tr::TipCircle c;
    if (given(o.o_amp)) {
      if (!(o.amplitude >= 0)) {
        throw UserError("--amplitude " + num(o.amplitude) +
                        ": the circle radius (mm) must be >= 0");
      }
      c.radius_m = 1e-3 * o.amplitude;
    }
    require_finite("--centre-x-mm", o.centre_x_mm);
    require_finite("--centre-y-mm", o.centre_y_mm);
    c.centre_x_m = 1e-3 * o.centre_x_mm;
    c.centre_y_m = 1e-3 * o.centre_y_mm;
    if (given(o.o_period)) c.period_s = o.period_s;
    c.phase_rad = o.phase_rad;
    const double duration_s = duration_for(c.period_s);
    try {
      g.trajectory = tr::finger_circle(
          c, duration_s, rate_Hz, geom,
          o.elbow == "negative" ? tr::ElbowBranch::negative : tr::ElbowBranch::positive);
    } catch (const tr::TrajectoryError& e) {
      const std::string what = e.what();
      if (what.find("out of reach") != std::string::npos) {
        throw UserError("--amplitude " + num(1e3 * c.radius_m) +
                        " (circle radius, mm) with centre (" + num(o.centre_x_mm) + ", " +
                        num(o.centre_y_mm) + ") mm: " + what);
      }
      throw UserError("--duration " + num(duration_s) + ": " + what);
    }
    meta["equation"] = "thesis 4.12, joints by the inverse of 4.2";
    meta["centre_x_mm"] = num(o.centre_x_mm);
    meta["centre_y_mm"] = num(o.centre_y_mm);
    meta["radius_mm"] = num(1e3 * c.radius_m);
    meta["period_s"] = num(c.period_s);
    meta["phase_rad"] = num(c.phase_rad);
    meta["elbow"] = o.elbow == "negative" ? "negative (phi2 <= 0)" : "positive (phi2 >= 0)";
    return g;
  }

  if (shape == "tip-load") {
    refuse(o.o_phase, "--phase-rad", shape, "4.14 has no phase");
    const md::FingerGeometry geom = rig ? rig->finger->geometry : md::FingerGeometry{};
    md::TipSpringLoad load;
    if (rig && rig->finger->tip_load) load = *rig->finger->tip_load;
    if (given(o.o_amp)) load.end_amplitude_m = 1e-3 * o.amplitude;
    if (given(o.o_offset)) load.end_mean_m = 1e-3 * o.offset;
    if (given(o.o_period)) load.period_s = o.period_s;
    if (given(o.o_ks)) {
      require_positive("--spring-stiffness-N-per-m", o.spring_stiffness_N_per_m,
                       "the spring stiffness (N/m)");
      load.stiffness_N_per_m = o.spring_stiffness_N_per_m;
    }
    if (given(o.o_ls)) {
      require_finite("--spring-rest-length-mm", o.spring_rest_length_mm);
      load.rest_length_m = 1e-3 * o.spring_rest_length_mm;
    }
    const double duration_s = duration_for(load.period_s);
    g.trajectory = wrap("--duration", duration_s, [&] {
      return tr::finger_tip_load(load, duration_s, rate_Hz, geom, geom.phi_m_rad);
    });
    meta["equation"] = "thesis 4.14-4.15: F = [0, k_s (r_s(t) + l_s,ref - r_yd)]";
    meta["spring_end_mean_mm"] = num(1e3 * load.end_mean_m);
    meta["spring_end_amplitude_mm"] = num(1e3 * load.end_amplitude_m);
    meta["spring_stiffness_N_per_m"] = num(load.stiffness_N_per_m);
    meta["spring_rest_length_mm"] = num(1e3 * load.rest_length_m);
    meta["period_s"] = num(load.period_s);
    return g;
  }

  // frame-sphere, frame-cylinder, frame-saddle
  const tr::FrameShape fs = shape == "frame-sphere"     ? tr::FrameShape::sphere
                            : shape == "frame-cylinder" ? tr::FrameShape::cylinder
                                                        : tr::FrameShape::saddle;
  tr::WaveParameters p;
  p.amplitude = given(o.o_amp) ? o.amplitude : 0.2;  // §5.6
  p.offset = given(o.o_offset) ? o.offset : 0.0;
  p.period_s = given(o.o_period) ? o.period_s : 10.0;  // §5.6: 5 and 10 s
  p.phase_rad = o.phase_rad;
  const tr::Waveform psi = o.waveform == "sawtooth" ? tr::sawtooth(p, o.rise_fraction)
                           : o.waveform == "block"  ? tr::block(p)
                                                    : tr::sinusoid(p);
  const double duration_s = duration_for(p.period_s);
  g.trajectory = wrap("--duration", duration_s,
                      [&] { return tr::frame_trajectory(fs, psi, duration_s, rate_Hz); });
  meta["equation"] = "thesis Table 5.10 (" + std::string(tr::to_string(fs)) + ")";
  meta["psi_d"] = psi.description();
  meta["amplitude_per_m"] = num(p.amplitude);
  meta["offset_per_m"] = num(p.offset);
  meta["period_s"] = num(p.period_s);
  meta["phase_rad"] = num(p.phase_rad);
  return g;
}

void run_trajectory(const TrajectoryOptions& o) {
  std::optional<md::Rig> rig;
  if (!o.rig.empty()) rig = md::resolve_rig(o.rig);
  Generated g = generate(o, rig);
  const tr::Trajectory& t = g.trajectory;
  // what the rig cannot follow (models/reachability.hpp): said on stderr, in the JSON and the file
  std::vector<md::UnreachableSpan> spans;
  if (rig) {
    const md::RigReach reach = md::rig_reach(*rig);
    if (reach.computed) {
      try {
        const optimizer::DesiredMotion m = optimizer::desired_motion_from_trajectory(*rig, t);
        spans = md::unreachable_spans_si(reach, m.time_s, m.outputs_si);
      } catch (const std::invalid_argument&) {
        // sampled at another rate than the rig's (--rate-Hz): `schedule` refuses it anyway
      }
      for (const md::OutputReach& r : reach.outputs) {
        std::string text;
        for (const md::UnreachableSpan& sp : spans) {
          if (sp.column == r.column) text += (text.empty() ? "" : "; ") + sp.text();
        }
        g.metadata["unreachable_" + r.column] =
            text.empty() ? "none (within [" + num(r.lo) + ", " + num(r.hi) + "])" : text;
      }
    }
  }
  std::ofstream out(o.output);
  if (!out) throw UserError(o.output + ": cannot write output file");
  tr::write_trajectory(out, t, g.metadata);
  out.close();
  if (!out) throw UserError(o.output + ": write failed");

  nlohmann::ordered_json j;
  j["shape"] = g.metadata["shape"];
  j["rig"] = rig ? nlohmann::ordered_json(rig->name) : nlohmann::ordered_json(nullptr);
  j["output"] = o.output;
  j["columns"] = t.columns;
  j["rows"] = t.rows();
  j["duration_s"] = t.duration_s();
  j["rate_Hz"] = tr::metadata_number(g.metadata, "rate_Hz", o.output).value_or(0.0);
  for (std::size_t c = 0; c < t.columns.size(); ++c) {
    const auto [lo, hi] = std::minmax_element(t.values[c].begin(), t.values[c].end());
    j["min"][t.columns[c]] = *lo;
    j["max"][t.columns[c]] = *hi;
    j["start"][t.columns[c]] = t.values[c].front();
  }
  j["unreachable"] = nlohmann::ordered_json::array();
  for (const md::UnreachableSpan& sp : spans) {
    j["unreachable"].push_back(
        {{"output", sp.column}, {"from_s", sp.from_s}, {"to_s", sp.to_s}, {"text", sp.text()}});
  }
  for (const md::UnreachableSpan& sp : spans) {
    std::cerr << "smactl trajectory: warning: rig '" << rig->name << "' cannot follow " << sp.column
              << " at " << sp.text() << "\n";
  }
  if (o.json) {
    std::cout << j.dump() << "\n";
    return;
  }
  std::cout << "trajectory: " << g.metadata["shape"] << (rig ? " for rig '" + rig->name + "'" : "")
            << ", " << t.rows() << " rows over " << t.duration_s() << " s at "
            << g.metadata["rate_Hz"] << " Hz -> " << o.output << ";";
  for (std::size_t c = 0; c < t.columns.size(); ++c) {
    std::cout << (c ? "," : "") << " " << t.columns[c] << " ["
              << j["min"][t.columns[c]].get<double>() << ", "
              << j["max"][t.columns[c]].get<double>() << "]";
  }
  std::cout << "\n";
}

}  // namespace

void add_trajectory_commands(CLI::App& app) {
  auto o = std::make_shared<TrajectoryOptions>();
  auto* cmd = app.add_subcommand(
      "trajectory",
      "Write a desired-motion file: waves, hold, finger circle (4.12), tip load (4.14-4.15), "
      "frame shapes (Table 5.10)");
  o->o_shape =
      cmd->add_option(
             "--shape", o->shape,
             "sinusoid|sawtooth|block|hold|sum|sequence|circle|tip-load|frame-sphere|"
             "frame-cylinder|frame-saddle (default: sinusoid; circle for a "
             "finger rig, frame-sphere for a frame rig); sum: --offset plus the --wave terms; "
             "sequence: the --piece segments one after another (docs/trajectories.md)")
          ->check(
              CLI::IsMember({"sinusoid", "sawtooth", "block", "hold", "sum", "sequence", "circle",
                             "tip-load", "frame-sphere", "frame-cylinder", "frame-saddle"}));
  cmd->add_option("--wave", o->waves,
                  "--shape sum: a term KIND:key=value,... e.g. sinusoid:amplitude=0.5,period=5 "
                  "(kinds sinusoid, "
                  "sawtooth, block: amplitude, offset, period, phase, rise; hold: value; ramp: "
                  "from, to, duration)");
  cmd->add_option(
      "--piece", o->pieces,
      "--shape sequence: a segment KIND:key=value,...,duration=S on its own clock, e.g. "
      "hold:value=6,duration=5 or sinusoid:offset=6,amplitude=1,period=10,duration=20");
  o->o_waveform = cmd->add_option("--waveform", o->waveform,
                                  "Psi_d(t) of a frame shape: sinusoid|sawtooth|block")
                      ->check(CLI::IsMember({"sinusoid", "sawtooth", "block"}));
  o->o_amp = cmd->add_option("--amplitude", o->amplitude,
                             "Amplitude in the output column's unit (mm, rad, 1/m); circle: "
                             "radius, mm; tip-load: spring end amplitude, mm");
  o->o_offset = cmd->add_option(
      "--offset", o->offset,
      "Mean value in the column's unit (default: waves, the middle of the rig's reachable range; "
      "hold, the rig at rest); "
      "hold: the value; tip-load: spring end mean r_s0, mm");
  o->o_period = cmd->add_option("--period", o->period_s, "Period T, s");
  o->o_duration = cmd->add_option("--duration", o->duration_s, "Duration, s (default: 2 periods)");
  o->o_rate = cmd->add_option("--rate-Hz", o->rate_Hz, "Sample rate (default: the rig's, or 20)");
  o->o_phase = cmd->add_option("--phase-rad", o->phase_rad,
                               "Phase: advances the wave by phase/(2 pi) of a period");
  o->o_rise = cmd->add_option("--rise-fraction", o->rise_fraction,
                              "Sawtooth: part of the period spent rising, (0, 1]; 0.5 triangle");
  o->o_column = cmd->add_option("--output-column", o->output_column,
                                "Waves and hold: q_mm, phi1_rad, phi2_rad or curvature_per_m "
                                "(default from the rig, else q_mm)");
  o->o_cx = cmd->add_option("--centre-x-mm", o->centre_x_mm, "Circle centre x (4.12: 135 mm)");
  o->o_cy = cmd->add_option("--centre-y-mm", o->centre_y_mm, "Circle centre y (4.12: 145 mm)");
  o->o_elbow = cmd->add_option("--elbow", o->elbow,
                               "Circle: joint solution, positive (phi2 >= 0) or negative")
                   ->check(CLI::IsMember({"positive", "negative"}));
  o->o_ks = cmd->add_option("--spring-stiffness-N-per-m", o->spring_stiffness_N_per_m,
                            "Tip-load spring k_s (4.15: 4 N/m)");
  o->o_ls = cmd->add_option("--spring-rest-length-mm", o->spring_rest_length_mm,
                            "Tip-load spring l_s,ref (4.15: 50 mm)");
  cmd->add_option("--rig", o->rig,
                  "Rig file or built-in rig (mass, bias-spring, differential, finger, beam, "
                  "frame): output column, rate and offset");
  cmd->add_option("-o,--output", o->output, "Trajectory CSV to write")->required();
  cmd->add_flag("--json", o->json, "Print a one-object JSON summary");
  cmd->callback([o] { run_trajectory(*o); });
}

}  // namespace smactl::cli
