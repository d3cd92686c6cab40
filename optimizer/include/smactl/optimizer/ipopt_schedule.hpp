// Optimal current schedules with Ipopt (docs/ipopt.md, docs/design/branch-fixing.md): per-sample squared
// currents u_k = I_k^2 under zero-order hold are the decision variables; the wire temperatures
// follow a linear state-space model (free wires: the exact recursion of 2.39; embedded beam wires:
// a modal reduction of the FEM 5.28, corrected to the exact FEM at every outer iteration), as
// equality constraints; 0 <= I <= I_max, theta <= theta_max, the heating rate theta_dot <= r_max
// and an optional sustained-current limit (an exponentially weighted RMS of the channel current)
// are bounds and linear constraints; one wire of a pair at a time (single amplifier, 3.15); the
// objective is the tracking error of the model's quasi-static output (wire rigs: force balance;
// beam: the moment balance 5.33) plus a small penalty on current changes. The hysteresis is handled
// by fixing the branch sequence (which coordinate of each wire is frozen at every sample) from a
// simulation of the model, solving, re-simulating and repeating until the branches agree (where
// that is stuck, optionally by each sample's one-step return map from the previous sample's
// state); the first schedule is the thesis's inverse model. Every candidate is judged by the exact simulation
// of the model plant.
#pragma once

#include <smactl/models/rig.hpp>
#include <smactl/optimizer/inverse_model.hpp>
#include <smactl/trajectories/schedule.hpp>

#include <array>
#include <functional>
#include <limits>
#include <string>
#include <vector>

namespace smactl::optimizer {

/// One outer iteration's outcome (IpoptOptions::progress). RMS in the outputs' file units, summed
/// over outputs, after the preparation segment, on the exact model simulation.
struct IpoptProgress {
  int outer_iteration = 0;       ///< 1-based
  int outer_budget = 0;          ///< the budget then (the one-step model may extend it)
  bool accepted = false;         ///< better than the best schedule so far (feasible first)
  double predicted_rms = 0;      ///< this iteration's schedule
  double best_rms = 0;           ///< the best schedule after this iteration
  double thesis_rms = 0;         ///< the warm start, the thesis open loop
  double violation = 0;          ///< of the limits by this iteration's schedule (0: none)
  std::string ipopt_status;      ///< of its last solve
  double elapsed_s = 0;          ///< wall time since the start of ipopt_schedule
};

struct IpoptOptions {
  /// weight of sum (u_k - u_{k-1})^2, in (output file unit)^2 per A^4
  double smoothness_weight = 1e-4;
  /// outer iterations on frozen branches (0: the warm start is written)
  int max_outer_iterations = 12;
  /// then, where the frozen branches are stuck (five rejections in a row, or the budget above
  /// spent), up to this many with the one-step model of the hysteresis (each sample's return
  /// map from the previous sample's martensite fraction: block waves, docs/ipopt.md); wire rigs.
  /// Opt-in (`--one-step-iterations`): on the tracking table it mends three block rows and spoils
  /// one, at 2-25 times the time, and its inner solves never converge
  int one_step_outer_iterations = 0;
  /// the one-step model's smoothing of the loop's ends, in the loop coordinate and m (-)
  double one_step_smoothing = 3e-3;
  /// the one-step model from the first outer iteration (tests and studies; wire rigs)
  bool one_step_from_start = false;
  int max_ipopt_iterations = 80;
  /// Ipopt's tol; the inner solves also stop at an "acceptable" point whose objective changes by
  /// less than acceptable_objective_change (relative) over 3 iterations
  double tolerance = 1e-6;
  double acceptable_objective_change = 1e-4;
  /// current limit of every channel (A); NaN: the rig's limits.max_current_A. It replaces the
  /// rig's for the warm start and the NLP; the closed-loop choice runs the runtime as it will run,
  /// clamping at the rig's (the difference is the PI's headroom)
  double max_current_A = std::numeric_limits<double>::quiet_NaN();
  /// heating-rate limit (K/s); NaN: the rig's limits.max_heating_rate_K_per_s
  double max_heating_rate_K_per_s = std::numeric_limits<double>::quiet_NaN();
  /// wire temperature limit (deg C); NaN: the rig's limits.max_temperature_C
  double max_temperature_C = std::numeric_limits<double>::quiet_NaN();
  /// sustained-current limit (A) and its window (s); NaN: the rig's limits (models/rig.hpp)
  double max_sustained_current_A = std::numeric_limits<double>::quiet_NaN();
  double sustained_window_s = std::numeric_limits<double>::quiet_NaN();
  double preparation_s = 10.0;
  /// write the warm start instead of Ipopt's schedule where it tracks better in closed loop on
  /// the model rig (IpoptResult::kept_warm_start); false: Ipopt's schedule, advice made all the same
  bool may_keep_warm_start = true;
  /// wire rigs: start the outer loop from the currents the runtime applies when it plays the
  /// thesis open loop with the PI on the reference on the model rig (one pass of iterative
  /// learning), where that is feasible and tracks better in open loop than the open loop itself
  bool closed_loop_warm_start = false;
  /// solve even where the warm start already tracks within a sixth of the sensor resolution on
  /// the model (by default it is written as it is: nothing to gain on the rig), and go on past
  /// outer iterations that gain less than that (the negligible-gain stop); tests and studies
  bool solve_within_sensor_resolution = false;
  /// wire rigs: the NLP's output balances the static load only, without the damping and inertia
  /// of following the reference (models::motion_load); for comparisons
  bool without_motion_load = false;
  bool verbose = false;
  /// called after every outer iteration, on the calling thread (e.g. progress lines on long solves)
  std::function<void(const IpoptProgress&)> progress;
};

/// One NLP (one output's channels) at the point Ipopt returned, before anything is clamped to
/// the limits or to the allowed wire: what the NLP itself predicts. Tests check it against every
/// limit (IpoptResult::limits); nothing in the schedule is taken from here.
struct IpoptNlpSolution {
  int output = 0;
  double dt_s = 0;
  std::vector<std::vector<double>> u_A2;     ///< [wire][k], k < N - 1: the decision variables
  std::vector<std::vector<double>> theta_C;  ///< [wire][k]: its predicted wire temperatures
  /// [wire][k], k < N - 1: its predicted heating rates (theta_k+1 - theta_k) / dt
  std::vector<std::vector<double>> heating_rate_K_per_s;
  std::vector<double> sustained_A2;          ///< the sustained-current filter's s_k (empty: no limit)
  /// every constraint row g(x) with its bounds (thermal recursion, temperature outputs, heating
  /// rate, sustained filter; the row layout is the NLP's)
  std::vector<double> constraint, constraint_lower, constraint_upper;
};

struct IpoptResult {
  trajectories::Schedule schedule;  ///< the best schedule found (by the exact model simulation)
  double preparation_s = 0;
  std::string ipopt_status;         ///< of the last solve, e.g. "Success", "Local_Infeasibility"
  bool converged = false;           ///< branch sequence agreed and Ipopt succeeded
  bool feasible = false;            ///< every limit holds in the exact simulation
  int outer_iterations = 0;
  int one_step_outer_iterations = 0;  ///< of outer_iterations, with the one-step model
  int ipopt_iterations = 0;         ///< summed over the outer iterations
  /// Ipopt's linear solver: "ldl" (the wire rigs' default, optimizer/src/kkt_ldl.cpp), "mumps"
  /// (the beams'), how it fell back to MUMPS, e.g. "ldl, then mumps (Restoration_Failure)", or
  /// "none" where no NLP was solved (the warm start kept as it is)
  std::string linear_solver;
  double wall_s = 0;
  double predicted_rms = 0, predicted_max_abs = 0;   ///< exact model simulation, file units
  double inverse_rms = 0;           ///< the same for the warm start (the thesis open loop)
  /// The NLP's own prediction for the accepted schedule's solve: its frozen-branch quasi-static
  /// output against the reference at the NLP's solution (before the currents are clamped to
  /// the limits and the allowed wire), RMS and max after the preparation, file units, summed
  /// over outputs like predicted_rms; NaN where no solve was accepted or the warm start is
  /// written. What separates it from predicted_rms is what the NLP leaves out: the branch
  /// switches within a solve, the motion made instead of the reference's (wire rigs: its
  /// damping and inertia), the plant's own integration step (docs/ipopt.md, output model).
  double nlp_model_rms = std::numeric_limits<double>::quiet_NaN();
  double nlp_model_max_abs = std::numeric_limits<double>::quiet_NaN();
  /// The NLPs of the last solve, one per output, whether its schedule was accepted or not
  /// (last_solve_accepted); empty where no NLP was solved.
  std::vector<IpoptNlpSolution> last_solve;
  bool last_solve_accepted = false;
  int active_current_max = 0, active_current_zero = 0, active_temperature = 0, active_rate = 0,
      active_sustained = 0;
  /// the limits the schedule keeps (the rig's, or the options'); without a sustained-current
  /// limit max_sustained_current_A is infinite and sustained_window_s NaN
  models::Limits limits;
  double max_temperature_C = 0;     ///< of the model wires over the schedule
  double max_heating_rate_K_per_s = 0;
  double max_sustained_current_A = 0;  ///< the largest sustained RMS (models::Limits) reached
  /// What the runtime's PI should follow with this schedule (runtime::PiReference, "planned" or
  /// "desired"; the schedule's '# pi_reference:'): the one whose ol+pi run on the model rig
  /// (the rig file without mismatch) tracks better; RMS of both after the preparation segment,
  /// in the outputs' file units (mm, rad, 1/m), summed over outputs like predicted_rms.
  std::string pi_reference;
  double closed_loop_rms_planned = 0, closed_loop_rms_desired = 0;  ///< Ipopt's schedule
  double closed_loop_rms_warm_start = 0;  ///< the thesis open loop + PI on the reference, same run
  /// The warm start is written instead of Ipopt's schedule: it tracked better in closed loop on
  /// the model rig (an open-loop gain Ipopt found did not survive the PI, the sensor, the DA).
  bool kept_warm_start = false;
  /// the outer loop started from the closed-loop currents (IpoptOptions::closed_loop_warm_start)
  bool started_from_closed_loop = false;
  double closed_loop_start_rms = 0;  ///< their open-loop RMS on the model (0: not tried)
};

/// Largest relative difference between the NLP's analytic objective gradient and central finite
/// differences, at the warm start of the first channel (a derivative check for tests).
double ipopt_gradient_check(const models::Rig& rig, const DesiredMotion& motion,
                            const IpoptOptions& options = {});

/// What Ipopt's own derivative checker (`derivative_test`) reported on every NLP of the first
/// outer iteration, at the starting point (the warm start), with no iterations made.
struct IpoptCheckerResult {
  int nlps_checked = 0;  ///< one per output of the rig
  int errors = 0;        ///< entries off by more than Ipopt's derivative_test_tol (1e-4 relative)
  std::string log;       ///< the checker's report
};
/// order 1: gradient and constraint Jacobian; 2: also the Hessian of the Lagrangian.
IpoptCheckerResult ipopt_derivative_check(const models::Rig& rig, const DesiredMotion& motion, int order,
                                          const IpoptOptions& options = {});

/// The largest sustained RMS current (A) of a channel's currents sampled at dt_s (models::Limits).
double sustained_current_A(const std::vector<double>& current_A, double dt_s, double window_s);

/// The embedded wires' temperatures of a beam as a small linear system at the sample period:
/// z_{k+1} = alpha .* z_k + input^T [I_top^2, I_bottom^2], theta_w = ambient + output_w . z.
/// It is the Galerkin projection of the implicit-Euler FEM (5.28) onto a Krylov space (rational
/// moments of the transfer from the wire heat sources to the wire temperatures), diagonalised.
struct BeamThermalModes {
  std::vector<double> alpha;                  ///< per-sample decay of each mode, in (0, 1)
  std::vector<std::array<double, 2>> input;   ///< [mode][heated side], K-equivalent per A^2
  std::vector<std::array<double, 2>> output;  ///< [mode][wire side: top, bottom]
  double ambient_C = 22;
};
BeamThermalModes beam_thermal_modes(const models::Rig& rig, double sample_period_s);

/// Every rig type. The beam and the frame: one signed channel per beam (top or bottom wires).
IpoptResult ipopt_schedule(const models::Rig& rig, const DesiredMotion& motion,
                           const IpoptOptions& options = {});

}  // namespace smactl::optimizer
