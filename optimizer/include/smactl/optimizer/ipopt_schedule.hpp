// Optimal current schedules with Ipopt (DESIGN.md, Schedules): per-sample squared currents
// u_k = I_k^2 under zero-order hold are the decision variables, the wire temperatures follow the
// exact recursion of 2.39 (equality constraints), 0 <= I <= I_max, theta <= theta_max and the
// heating rate theta_dot <= r_max are bounds and linear constraints, one wire of a pair at a time
// (single amplifier, 3.15), and the objective is the tracking error of the model's quasi-static
// output plus a small penalty on current changes. The hysteresis is handled by fixing the branch
// sequence (which coordinate of each wire is frozen at every sample) from a simulation of the
// model, solving, re-simulating and repeating until the branches agree; the first schedule is the
// thesis's inverse model. Every candidate is judged by the exact simulation of the model plant.
#pragma once

#include <smactl/models/rig.hpp>
#include <smactl/optimizer/inverse_model.hpp>
#include <smactl/trajectories/schedule.hpp>

#include <string>
#include <vector>

namespace smactl::optimizer {

struct IpoptOptions {
  /// weight of sum (u_k - u_{k-1})^2, in (output file unit)^2 per A^4
  double smoothness_weight = 1e-4;
  int max_outer_iterations = 12;
  int max_ipopt_iterations = 80;
  double tolerance = 1e-7;
  /// heating-rate limit (K/s); NaN: the rig's limits.max_heating_rate_K_per_s
  double max_heating_rate_K_per_s = std::numeric_limits<double>::quiet_NaN();
  /// wire temperature limit (deg C); NaN: the rig's limits.max_temperature_C
  double max_temperature_C = std::numeric_limits<double>::quiet_NaN();
  double preparation_s = 10.0;
  bool verbose = false;
};

struct IpoptResult {
  trajectories::Schedule schedule;  ///< the best schedule found (by the exact model simulation)
  double preparation_s = 0;
  std::string ipopt_status;         ///< of the last solve, e.g. "Success", "Local_Infeasibility"
  bool converged = false;           ///< branch sequence agreed and Ipopt succeeded
  bool feasible = false;            ///< every limit holds in the exact simulation
  int outer_iterations = 0;
  int ipopt_iterations = 0;         ///< summed over the outer iterations
  double wall_s = 0;
  double predicted_rms = 0, predicted_max_abs = 0;   ///< exact model simulation, file units
  double inverse_rms = 0;           ///< the same for the warm start (the thesis open loop)
  int active_current_max = 0, active_current_zero = 0, active_temperature = 0, active_rate = 0;
  double max_temperature_C = 0;     ///< of the model wires over the schedule
  double max_heating_rate_K_per_s = 0;
};

/// Largest relative difference between the NLP's analytic objective gradient and central finite
/// differences, at the warm start of the first channel (a derivative check for tests).
double ipopt_gradient_check(const models::Rig& rig, const DesiredMotion& motion,
                            const IpoptOptions& options = {});

/// Mass, bias spring, differential and finger rigs (the beam and frame: not yet; throws
/// std::invalid_argument).
IpoptResult ipopt_schedule(const models::Rig& rig, const DesiredMotion& motion,
                           const IpoptOptions& options = {});

}  // namespace smactl::optimizer
