// The virtual rig: the plant of a rig file (with its mismatch) as a controller sees it. Commands
// pass a DA (quantised to da.resolution_A, clamped to +-limits.max_current_A, unsigned channels
// to >= 0) and are held for one sample period while the plant integrates at its own fine step;
// sensors are sampled, get seeded Gaussian noise and are quantised (LVDT 6 um, potentiometers
// 7.6e-4 rad, camera curvature sigma 1.7e-4 1/m: §3.2.1, §4.3, §5.5.2).
#pragma once

#include <smactl/models/plant.hpp>

#include <cstdint>
#include <memory>
#include <random>
#include <span>

namespace smactl::models {

class VirtualRig {
 public:
  explicit VirtualRig(const Rig& rig);

  const Rig& rig() const { return rig_; }
  const Plant& plant() const { return *plant_; }
  const std::vector<ChannelInfo>& channels() const { return plant_->channels(); }
  const std::vector<OutputInfo>& outputs() const { return plant_->outputs(); }
  double sample_period_s() const { return 1.0 / rig_.sample_rate_Hz; }
  double time_s() const { return plant_->time_s(); }

  /// Back to rest; the noise generator restarts from the seed (runs are reproducible).
  void reset();
  /// Sensor readings now (SI): true output + noise, quantised.
  void measure(std::span<double> y) const;
  /// What the DA writes for a command (A): quantised, clamped. Returns true if it clamped.
  bool da_output(int channel, double command_A, double& written_A) const;
  /// Writes the commands through the DA and holds them for dt_s (normally one sample period).
  /// `written_A` (optional, channel count) receives what the DA wrote; returns the number of
  /// channels that saturated.
  int apply(std::span<const double> command_A, double dt_s, std::span<double> written_A = {});

 private:
  Rig rig_;
  std::unique_ptr<Plant> plant_;
  mutable std::mt19937_64 noise_;
  mutable std::vector<double> y_true_;
  std::vector<double> written_;
};

}  // namespace smactl::models
