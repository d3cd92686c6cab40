#include <smactl/models/finger.hpp>

#include <cmath>

namespace smactl::models {

bool finger_inverse_kinematics(const FingerGeometry& g, double x_m, double y_m, double& phi1,
                               double& phi2) {
  // inverse of 4.2 with angles measured from the vertical (y) towards x
  const double yr = y_m - g.L0_m;
  const double c2 = (x_m * x_m + yr * yr - g.L1_m * g.L1_m - g.L2_m * g.L2_m) / (2.0 * g.L1_m * g.L2_m);
  if (c2 > 1.0 || c2 < -1.0) return false;
  phi2 = std::acos(c2);
  phi1 = std::atan2(x_m, yr) - std::atan2(g.L2_m * std::sin(phi2), g.L1_m + g.L2_m * c2);
  return true;
}

}  // namespace smactl::models
