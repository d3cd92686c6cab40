// PI tuning by simulation (docs/tuning.md, "Tuning by simulation"): the PI gains of every channel
// that minimise the simulated tracking error of the virtual rig (the plant WITH the rig file's
// mismatch and sensor noise) over a set of test schedules, subject to the stability margins of
// the linearised models (optimizer/linear_models.hpp).
//
// Decision variables: log(K_p) and log(tau_i) per channel, from the gain-margin gains
// (tune_gain_margin at min_gain_margin, tau_i = tau), within K_p in [start/30, start*30] and
// tau_i in [0.25 s, 40 s]. Constraints: on each channel's transformation and elastic model with
// the candidate PI, gain margin >= min_gain_margin (an infinite one is fine) and phase margin >=
// min_phase_margin_deg. Objective: the sum over the schedules and outputs of the RMS of
// (reference - true output), in file units (mm, rad, 1/m), after each schedule's preparation
// segment, each run on a fresh models::VirtualRig(rig) (the same seeded mismatch and noise every
// evaluation). Optimiser: NLopt LN_COBYLA with the margins as inequality constraints; the
// result is the best evaluated point that satisfies them (never worse than the start when the
// start does). Deterministic: the same inputs give the same gains.
//
// The beam and the frame have no linearised model (§5.6): they are tuned without margin
// constraints from the rig file's gains, with K_p and tau_i both in [start/30, start*30].
#pragma once

#include <smactl/models/rig.hpp>
#include <smactl/optimizer/inverse_model.hpp>
#include <smactl/optimizer/linear_models.hpp>
#include <smactl/runtime/closed_loop.hpp>
#include <smactl/trajectories/schedule.hpp>
#include <smactl/trajectories/trajectory.hpp>

#include <functional>
#include <string>
#include <vector>

namespace smactl::optimizer {

/// One evaluation of the objective, for progress output.
struct SimulationTuningProgress {
  int evaluation = 0;                  ///< 1-based; 1 is the start
  std::vector<models::PiGains> gains;  ///< SI (A^2 per m, rad or 1/m; s)
  double objective = 0;                ///< sum of RMS, file units
  bool feasible = false;               ///< the margin constraints hold
};

struct SimulationTuningOptions {
  /// Test schedules at the rig's sample rate (e.g. from inverse_schedule); the leading
  /// `preparation_s` seconds of each (its metadata key, 0 when absent) are left out of the RMS.
  std::vector<trajectories::Schedule> schedules;
  runtime::ControllerMode mode = runtime::ControllerMode::open_loop_pi;
  double min_gain_margin = 2.5;        ///< factor (not dB), > 0
  double min_phase_margin_deg = 45.0;  ///< in (-180, 180)
  int max_evaluations = 80;            ///< simulation runs of the whole set, start included; >= 1
  /// The linearised models for the constraints and the start (moduli etc.).
  LinearModelOptions linear;
  /// Called after each evaluation (optional).
  std::function<void(const SimulationTuningProgress&)> progress;
};

/// The margins of one channel's two linearised loops at some gains.
struct ChannelMargins {
  std::string channel;
  LoopAnalysis elastic, transformation;
};

struct SimulationTuningResult {
  std::vector<std::string> channels;         ///< the rig file's pi: channels
  std::vector<std::string> kp_keys;          ///< the rig file's gain keys (kp_A2_per_m, ...)
  std::vector<models::PiGains> start_gains;  ///< SI
  std::vector<models::PiGains> gains;        ///< the result, SI
  double rms_before = 0;                     ///< objective at the start (sum of RMS, file units)
  double rms_after = 0;                      ///< objective at the result
  std::vector<double> schedule_rms_before;   ///< per schedule (sum over its outputs)
  std::vector<double> schedule_rms_after;
  int evaluations = 0;         ///< simulation runs of the whole schedule set
  bool constrained = true;     ///< false for the beam and frame (no linearised model)
  bool start_feasible = true;  ///< the start satisfies the margin constraints
  std::vector<ChannelMargins> start_margins;  ///< empty when !constrained
  std::vector<ChannelMargins> margins;        ///< at the result; empty when !constrained
  std::string optimiser;                      ///< "NLopt LN_COBYLA"
  std::string stop_reason;                    ///< NLopt's result code, or the exception it threw
};

/// Tunes the rig's PI gains on its virtual rig. Throws std::invalid_argument for bad options
/// (no schedules, non-positive margins or evaluations, a schedule that does not fit the rig).
SimulationTuningResult tune_by_simulation(const models::Rig& rig,
                                          const SimulationTuningOptions& options);

/// The objective for given gains: per schedule, the sum over outputs of the RMS of
/// (reference - true output) after the schedule's preparation segment, in file units, on a fresh
/// VirtualRig(rig).
std::vector<double> simulated_tracking_rms(const models::Rig& rig,
                                           const std::vector<trajectories::Schedule>& schedules,
                                           runtime::ControllerMode mode,
                                           const std::vector<models::PiGains>& gains);

/// The default test motions of a rig (docs/tuning.md): mass and bias spring a sinusoid and a
/// sawtooth of 1.5 mm amplitude, period 10 s, 3 periods, about rest - 2 mm; differential the
/// same about the rest position; finger the tip circle 4.12 with T = 60 s, one period; beam a
/// sinusoid of 0.2 1/m, 10 s, 3 periods; frame the sphere shape with that sinusoid, 2 periods.
/// Each has a name ("sinusoid", "sawtooth", "circle", "sphere").
struct NamedMotion {
  std::string name;
  DesiredMotion motion;
};
std::vector<NamedMotion> default_test_motions(const models::Rig& rig);


/// The test schedules: inverse_schedule of each motion (default InverseOptions), with the
/// metadata keys `trajectory` (the name) and `preparation_s`.
std::vector<trajectories::Schedule> test_schedules(const models::Rig& rig,
                                                   const std::vector<NamedMotion>& motions);

}  // namespace smactl::optimizer
