#include <smactl/models/wire.hpp>

#include <numbers>

namespace smactl::models {

LumpedThermal LumpedThermal::from_physics(const WireThermalPhysics& w, double ambient_C) {
  const auto positive = [](double v, const char* name) {
    if (!(v > 0) || !std::isfinite(v)) {
      throw std::invalid_argument(std::string("wire thermal physics: ") + name + " = " +
                                  std::to_string(v) + " must be a positive finite number");
    }
  };
  positive(w.density_kg_per_m3, "density_kg_per_m3");
  positive(w.specific_heat_J_per_kgK, "specific_heat_J_per_kgK");
  positive(w.resistivity_ohm_m, "resistivity_ohm_m");
  positive(w.heat_transfer_W_per_m2K, "heat_transfer_W_per_m2K");
  positive(w.diameter_m, "diameter_m");
  const double area = std::numbers::pi * w.diameter_m * w.diameter_m / 4.0;
  const double circumference = std::numbers::pi * w.diameter_m;
  LumpedThermal t;
  t.tau_s = w.density_kg_per_m3 * w.specific_heat_J_per_kgK * area /
            (w.heat_transfer_W_per_m2K * circumference);  // 2.39
  t.c_K_per_A2 = w.resistivity_ohm_m / (w.heat_transfer_W_per_m2K * area * circumference);
  t.ambient_C = ambient_C;
  return t;
}

}  // namespace smactl::models
