#include <smactl/models/history.hpp>

namespace smactl::models {

std::vector<HistoryPoint> evaluate_history(const Material& mat, HistoryDriver driver,
                                           const std::vector<std::array<double, 2>>& inputs,
                                           const WireState<double>& initial) {
  std::vector<HistoryPoint> out;
  out.reserve(inputs.size());
  WireState<double> state = initial;
  const TemperatureDriverOptions topt = mat.temperature_driver_options();
  for (const auto& in : inputs) {
    DriverResult<double> r;
    switch (driver) {
      case HistoryDriver::stress_from_strain_temperature:
        r = stress_from_strain(mat.coeffs, state, in[0], in[1]);
        break;
      case HistoryDriver::strain_from_stress_temperature:
        r = strain_from_stress(mat.coeffs, state, in[0], in[1]);
        break;
      case HistoryDriver::temperature_from_strain_stress:
        r = temperature_from_strain_stress(mat.coeffs, state, in[0], in[1], topt);
        break;
    }
    if (r.status != DriverStatus::no_solution) state = r.state;
    out.push_back({r.strain, r.stress_Pa, r.state.theta_C, r.state.m, r.state.xi, r.branch, r.status});
  }
  return out;
}

}  // namespace smactl::models
