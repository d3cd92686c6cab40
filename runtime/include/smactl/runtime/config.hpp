// The runtime's plain configuration: what the loop needs to know about a rig, with no model or
// file-format code behind it (the rig-file layer in runtime/sim fills it). SI units inside,
// file units (mm, rad, per_m) only where a value is logged.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace smactl::runtime {

/// What a safety check does when it fires. Every firing writes a timestamped event line.
///   warn: log and continue;
///   hold: while the condition lasts, write the previous tick's current again (PI integrator
///         frozen, no new feedback); resume when it clears;
///   stop: end the run now with zero current on every channel.
enum class Policy : std::uint8_t { warn, hold, stop };
const char* to_string(Policy p);
Policy parse_policy(const std::string& text, const std::string& where);  ///< throws invalid_argument

/// What to do with a schedule whose currents exceed the channel limits (checked before the
/// first tick): refuse it, or clamp it to the limit (an event line per clamped row range).
enum class SchedulePolicy : std::uint8_t { refuse, clamp };

enum class ControllerMode : std::uint8_t { open_loop, pi, open_loop_pi };
const char* to_string(ControllerMode m);
ControllerMode parse_controller_mode(const std::string& text);  ///< "ol", "pi", "ol+pi"

/// What the PI of ol+pi drives the output toward. desired: the schedule's reference (thesis
/// §3.2.1). planned: the schedule's own prediction of the output (its pred_* columns), so that
/// the feedback corrects only the rig's deviation from the plan and does not fight the error the
/// plan accepts on purpose (two-degree-of-freedom control). automatic: what the schedule advises
/// (`# pi_reference:`, written by Ipopt after running both on the model rig); without advice
/// planned for `# method: ipopt` schedules and desired for every other schedule.
enum class PiReference : std::uint8_t { automatic, desired, planned };
const char* to_string(PiReference r);
PiReference parse_pi_reference(const std::string& text);  ///< "auto", "desired", "planned"

/// Lumped thermal model of one wire (thesis 2.39): tau dtheta/dt + theta - theta_inf = c I^2.
/// tau_s <= 0 disables the temperature estimate for the wire (e.g. wires in a beam, 5.17-5.28).
struct WireThermal {
  double tau_s = 0;       ///< thermal time constant, s
  double c_K_per_A2 = 0;  ///< steady temperature rise per A^2
};

/// One analog channel of a DAQ card (comedi numbering) and its scaling to physical units:
/// physical (file unit: mm, rad, per_m, A) = offset + per_volt * volts.
struct DaqChannelMap {
  int subdevice = -1;     ///< -1: not mapped (the sim backends do not need a mapping)
  int channel = 0;
  int range = 0;          ///< comedi range index
  int aref = 0;           ///< comedi AREF_GROUND 0, AREF_COMMON 1, AREF_DIFF 2, AREF_OTHER 3
  double offset = 0;      ///< file units
  double per_volt = 1;    ///< file units per volt
};

/// A measured output. Values cross the DAQ interface in SI (m, rad, 1/m).
struct OutputConfig {
  std::string name;       ///< "q", "phi1", "curvature"
  std::string file_unit;  ///< "mm", "rad", "per_m": logged as <name>_<file_unit>
  double file_per_si = 1;
  double min_si = -std::numeric_limits<double>::infinity();  ///< sensor's valid range
  double max_si = std::numeric_limits<double>::infinity();
  double max_step_si = std::numeric_limits<double>::infinity();  ///< largest credible change per tick
  double max_tracking_error_si = std::numeric_limits<double>::infinity();
  DaqChannelMap daq;
};

/// A current channel: one wire, or a signed pair (positive heats the first wire, eq. 3.15).
struct ChannelConfig {
  std::string name;       ///< logged as current_<name>_A
  bool is_signed = false;
  int output = 0;         ///< the output its feedback acts on
  double output_sign = -1;  ///< sign of d(output)/du (3.6: -1 where heating shortens q)
  double max_current_A = 1;  ///< hard limit, never exceeded whatever the schedule says
  /// The DA's step (A; 0: exact). Commands at the heating-rate or sustained-current limit are
  /// rounded down to a level, so that the DA's own rounding to nearest cannot exceed them.
  double da_resolution_A = 0;
  double kp = 0;          ///< A^2 per SI output unit (3.6)
  double ti_s = 1;
  WireThermal positive_wire, negative_wire;  ///< negative_wire only for a signed channel
  DaqChannelMap daq;
  /// Per-wire amplifiers of a differential pair: the antagonist's channel (on the same output,
  /// opposite output_sign), else -1. The pair has one PI, the first channel's (docs/runtime.md).
  int partner = -1;
};

struct SafetyConfig {
  SchedulePolicy schedule_current = SchedulePolicy::refuse;
  Policy temperature = Policy::stop;     ///< estimated wire temperature above max_temperature_C
  double max_temperature_C = 100;
  /// Estimated heating rate limit (limits.max_heating_rate_K_per_s), K/s: like I_max a limit on
  /// every command, never a policy; each limited stretch is a heating_rate event.
  double max_heating_rate_K_per_s = std::numeric_limits<double>::infinity();
  /// Sustained-current limit (limits.max_sustained_current_A, sustained_window_s): the channel
  /// current's exponentially weighted RMS s_{k+1} = a s_k + (1 - a) I_k^2, a = exp(-dt/window),
  /// is held to <= max^2 on every command, like the heating rate (a sustained_current event).
  double max_sustained_current_A = std::numeric_limits<double>::infinity();
  double sustained_window_s = 10;
  Policy sensor_range = Policy::stop;    ///< a reading outside [min_si, max_si]
  Policy sensor_stuck = Policy::stop;
  int stuck_ticks = 40;                  ///< identical readings for this many ticks ...
  double stuck_min_change_A = 0.1;       ///< ... while the channel's current moved this much
  Policy sensor_jump = Policy::stop;     ///< |y_k - y_k-1| > max_step_si
  Policy tracking = Policy::warn;        ///< |ref - meas| > max_tracking_error_si
  Policy overrun = Policy::stop;         ///< more than max_overruns ticks started a period late
  int max_overruns = 10;
  Policy daq_error = Policy::stop;       ///< a read or write that did not return ok
};

struct RuntimeConfig {
  std::string rig_name;
  double sample_rate_Hz = 20;
  double ambient_C = 22;
  std::vector<OutputConfig> outputs;
  std::vector<ChannelConfig> channels;
  SafetyConfig safety;
  ControllerMode mode = ControllerMode::open_loop_pi;
  PiReference pi_reference = PiReference::automatic;
  std::string daq_device;        ///< comedi device from the rig file (may be overridden)
  std::string calibration_file;  ///< comedi soft-calibration file, empty: the device's default

  double sample_period_s() const { return 1.0 / sample_rate_Hz; }
  /// Throws std::invalid_argument naming the field when the configuration is unusable.
  void check() const;
};

}  // namespace smactl::runtime
