// What a rig can follow: the range of each output between the rest state (cold, no current) and
// the hottest state the limits allow, and how fast free cooling moves it back toward rest.
// A reference outside the range, or moving toward rest faster than free cooling does, cannot be
// tracked by any schedule; `smactl schedule` and `smactl trajectory` name those time spans.
#pragma once

#include <smactl/models/rig.hpp>

#include <string>
#include <utility>
#include <vector>

namespace smactl::models {

/// The most stress a NiTi wire develops at all: heated while clamped at both ends, "up to
/// 800 MPa" (thesis, Summary). parse_rig refuses a rig whose load puts more in a wire at rest
/// (cold, no current): the wire would break or stretch permanently.
inline constexpr double kMaxPlausibleWireStress_MPa = 800.0;

/// The nominal stress (MPa: force over wire.area_mm2) in each free wire of a rig at rest: cold, no
/// current, the load in equilibrium (the plant's rest state, §3.2, §3.4.1, §4.6); empty for the
/// beam and frame, whose wires are embedded. Names as the plant's wire_names().
std::vector<std::pair<std::string, double>> rest_wire_stresses_MPa(const Rig& rig);

/// One output (file units: mm, rad, 1/m).
struct OutputReach {
  std::string column;      ///< "q_mm"
  double file_per_si = 1;  ///< the column's value per SI unit
  double rest = 0;         ///< the rig at rest: cold, no current
  double hot = 0;          ///< the output's far end within the limits (single-channel rigs)
  double lo = 0, hi = 0;   ///< every state reached: rest and each wire held at its hottest
  std::string hot_state;   ///< how the far end was reached: "wire held at 100 C (0.559 A)"
  /// Free cooling from the hot end (single unsigned channel): positions along the way and the
  /// speed toward rest there (file units per second); empty where not computed.
  std::vector<double> cooling_position, cooling_speed;
};

struct RigReach {
  std::vector<OutputReach> outputs;  ///< in the plant's output order
  bool computed = false;             ///< false for the embedded-wire rigs (beam, frame)
  std::string note;                  ///< what was not checked and why
};

/// The reach of a rig's model (no mismatch): each channel (each sign of a signed one) held at the
/// current that brings its wire to limits.max_temperature_C in steady state (2.39: theta_amb +
/// c I^2), at most limits.max_current_A, for 6 tau from rest; then, for a rig with one unsigned
/// channel, zero current for 6 tau (free cooling). Wire-driven rigs only (mass .. finger).
RigReach rig_reach(const Rig& rig);

/// A time span of a reference that the rig cannot follow.
struct UnreachableSpan {
  std::string column;  ///< "q_mm"
  enum Kind { past_rest, past_hot, outside_range, faster_than_cooling } kind = past_rest;
  double from_s = 0, to_s = 0;  ///< reference times of the first and last sample
  double worst = 0;  ///< past_*, outside_range: the farthest distance past the end (file units);
                     ///< faster_than_cooling: the fastest speed asked toward rest (units/s)
  double limit = 0;  ///< past_*, outside_range: the end's value; faster_than_cooling: the speed
                     ///< free cooling gives there
  std::string text() const;  ///< "12.3-15.6 s: above the rest state 8.07 mm by up to 1.52 mm"
};

/// The spans of a reference (times, one column per output in the plant's order, file units; an
/// empty column is skipped) that `reach` says the rig cannot follow. Speeds toward rest are
/// flagged where they exceed 1.1 times free cooling's speed near that position plus 0.1 % of
/// the range per second.
std::vector<UnreachableSpan> unreachable_spans(const RigReach& reach,
                                               const std::vector<double>& time_s,
                                               const std::vector<std::vector<double>>& ref);

/// The same for a reference in SI (outputs_si[output][sample], the plant's order).
std::vector<UnreachableSpan> unreachable_spans_si(
    const RigReach& reach, const std::vector<double>& time_s,
    const std::vector<std::vector<double>>& outputs_si);

}  // namespace smactl::models
