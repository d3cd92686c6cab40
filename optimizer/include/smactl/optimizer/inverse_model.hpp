// The thesis's open loop: the inverse model of a rig (eqs. 2.52-2.66, §3.2-§3.4, §4.5.1, §5.4).
// Along a desired motion it integrates the desired wire states with the return mapping of §2.4.3
// (temperature from strain and stress), takes the desired temperature rate with the
// interpolation 2.65-2.66 and sets u_ol from 2.64, tau theta_dot + theta - theta_inf = c u,
// discretised exactly under zero-order hold (the input that takes the model wire from its
// predicted temperature to theta_d + theta_dot_d dt in one sample), or without the rate
// (quasi-static, 3.10: u = (theta_d - theta_inf) / c). Differential pairs pick the active wire as in
// §3.4.2; the beam iterates each increment with the secant rule 5.34 through the thermal FEM.
#pragma once

#include <smactl/models/rig.hpp>
#include <smactl/trajectories/schedule.hpp>
#include <smactl/trajectories/trajectory.hpp>

#include <map>
#include <string>
#include <vector>

namespace smactl::optimizer {

/// Desired outputs at uniform times (the rig's sample period), SI: q in m, phi in rad,
/// curvature in 1/m; outputs_si[o][k] in the order of the plant's outputs.
struct DesiredMotion {
  std::vector<double> time_s;
  std::vector<std::vector<double>> outputs_si;
};

struct InverseOptions {
  bool temperature_rate = true;  ///< false: quasi-static open loop 3.10 (theta_dot_d = 0)
  bool interpolate = true;       ///< 2.65-2.66 inside the loop; false: the pure elastic rate 2.62
  /// A preparation segment (a smooth move from the rig at rest to the first desired value)
  /// is prepended when they differ by more than this fraction of the motion's range... in SI.
  double preparation_s = 10.0;   ///< its duration; 0 disables it
  double preparation_hold_s = 2.0;
  /// false: the pred_ columns are named but left empty, for a caller that runs the model itself
  bool predict = true;
};

struct InverseResult {
  trajectories::Schedule schedule;  ///< ref_, current_ (signed for pairs), pred_ (model run; empty without InverseOptions::predict)
  double preparation_s = 0;         ///< leading seconds that bring the rig to the start
  std::map<std::string, int> driver_statuses;  ///< temperature driver outcomes over all steps
  int clamped_samples = 0;         ///< u_ol outside [0, I_max^2] (or the pair's range)
  int wrong_wire_retries = 0;      ///< §3.4.2: wire 1 assumed, wire 2 taken
  int zeroed_samples = 0;          ///< §3.4.2: neither wire gave u_ol >= 0, set to zero
  std::vector<std::vector<double>> desired_temperature_C;  ///< [wire][row] of the inverse model
  std::vector<std::string> wire_names;
};

/// A trajectory (file units) as the rig's DesiredMotion (SI): the columns of the plant's outputs,
/// or for the finger the tip x_mm, y_mm through the inverse of 4.2 (positive elbow). Throws
/// std::invalid_argument naming the source when the sampling or the columns do not fit.
DesiredMotion desired_motion_from_trajectory(const models::Rig& rig,
                                             const trajectories::Trajectory& trajectory);

/// The desired outputs of the rig at rest (where a schedule starts).
std::vector<double> rest_outputs_si(const models::Rig& rig);

/// The thesis open loop for any of the six rigs, from the rig at rest (the model: no mismatch).
InverseResult inverse_schedule(const models::Rig& rig, const DesiredMotion& motion,
                               const InverseOptions& options = {});

}  // namespace smactl::optimizer
