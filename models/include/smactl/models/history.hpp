// Walks a strain/stress/temperature history row by row with one of the three drivers
// (`smactl model eval`, docs/formats.md). Each row is one return-mapping step at that row's values.
#pragma once

#include <smactl/models/material.hpp>

#include <array>
#include <vector>

namespace smactl::models {

enum class HistoryDriver {
  stress_from_strain_temperature,  ///< inputs (strain, theta_C) -> stress
  strain_from_stress_temperature,  ///< inputs (stress_Pa, theta_C) -> strain
  temperature_from_strain_stress,  ///< inputs (strain, stress_Pa) -> theta
};

struct HistoryPoint {
  double strain = 0, stress_Pa = 0, theta_C = 0, m = 0, xi = 0;
  Branch branch = Branch::elastic;
  DriverStatus status = DriverStatus::ok;
};

/// inputs[i] holds the two given quantities of row i in the order named by the driver.
/// `initial` supplies m (and the previous temperature the temperature driver starts from).
std::vector<HistoryPoint> evaluate_history(const Material& mat, HistoryDriver driver,
                                           const std::vector<std::array<double, 2>>& inputs,
                                           const WireState<double>& initial);

}  // namespace smactl::models
