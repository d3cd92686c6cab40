// The comedi backend's conversions and open-time checks as pure functions (no comedilib), so
// that they are tested without a card. comedi_from_physical does not clamp: 10 V on a +-5 V
// 16-bit range gives raw 98302 and -1 V on 0..5 V wraps to 4294960742; the kernel then refuses the
// write. Here the raw value always lies in [0, maxdata].
#pragma once

#include <smactl/runtime/config.hpp>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>

namespace smactl::runtime::comedi_convert {

/// comedilib's comedi_polynomial_t, copied: value = sum_i coefficients[i] (x - origin)^i.
struct Polynomial {
  double coefficients[4] = {0, 1, 0, 0};
  double expansion_origin = 0;
  unsigned order = 1;
};

inline double evaluate(const Polynomial& p, double x) {
  double value = 0, term = 1;
  for (unsigned i = 0; i <= p.order && i < 4; ++i) {
    value += p.coefficients[i] * term;
    term *= x - p.expansion_origin;
  }
  return value;
}

/// Volts on the DA for a current: the channel's mapping current = offset + per_volt * volts.
inline double volts_for_current(double current_A, const DaqChannelMap& map) {
  return (current_A - map.offset) / map.per_volt;
}

/// The raw DA code for `volts` through the from-physical polynomial, rounded and clamped to
/// [0, maxdata]; a NaN (never meant to reach here) gives `nan_raw`, the code of zero current.
inline std::uint32_t raw_from_volts(double volts, const Polynomial& from_volts,
                                    std::uint32_t maxdata, std::uint32_t nan_raw) {
  const double raw = std::nearbyint(evaluate(from_volts, volts));
  if (std::isnan(raw)) return nan_raw;
  if (!(raw > 0)) return 0;
  if (raw >= static_cast<double>(maxdata)) return maxdata;
  return static_cast<std::uint32_t>(raw);
}

/// Why the channel's currents do not fit the card's AO range [min_V, max_V] (empty: they fit).
/// Checked: the zero current (what every stop writes) and both ends of the channel's current
/// range (0..max_current_A, or +-max_current_A for a signed channel). `what` names the channel.
inline std::string check_output_range(const std::string& what, int range, double min_V,
                                      double max_V, const DaqChannelMap& map, double max_current_A,
                                      bool is_signed) {
  char b[512];
  if (!(std::isfinite(map.per_volt) && map.per_volt != 0 && std::isfinite(map.offset))) {
    std::snprintf(b, sizeof b, "%s: per_volt %g and offset %g A do not map volts to a current",
                  what.c_str(), map.per_volt, map.offset);
    return b;
  }
  const double slack = 1e-9 * (std::abs(max_V) + std::abs(min_V));
  const double lo_A = is_signed ? -max_current_A : 0.0;
  const double checks[3] = {0.0, lo_A, max_current_A};
  const char* names[3] = {"zero current", "the lowest current", "the highest current"};
  for (int i = 0; i < 3; ++i) {
    const double v = volts_for_current(checks[i], map);
    if (v < min_V - slack || v > max_V + slack) {
      std::snprintf(
          b, sizeof b,
          "%s: %s (%g A) needs %g V, outside range %d of the card's analog output [%g, %g] V "
          "(offset %g A, per_volt %g A/V; pick another daq range or change offset/per_volt)",
          what.c_str(), names[i], checks[i], v, range, min_V, max_V, map.offset, map.per_volt);
      return b;
    }
  }
  return {};
}

}  // namespace smactl::runtime::comedi_convert
