#include <smactl/models/virtual_rig.hpp>

#include <cassert>
#include <cmath>

namespace smactl::models {

namespace {
// The sensor noise stream is separate from the plant's mismatch draws.
constexpr std::uint64_t kNoiseStream = 0x9e3779b97f4a7c15ULL;
}  // namespace

VirtualRig::VirtualRig(const Rig& rig)
    : rig_(rig), plant_(make_plant(rig, /*apply_mismatch=*/true)) {
  y_true_.resize(plant_->outputs().size());
  written_.resize(plant_->channels().size());
  noise_.seed(rig_.mismatch.seed ^ kNoiseStream);
}

void VirtualRig::reset() {
  plant_->reset();
  noise_.seed(rig_.mismatch.seed ^ kNoiseStream);
}

void VirtualRig::measure(std::span<double> y) const {
  assert(y.size() == y_true_.size());
  plant_->outputs_si(y_true_);
  std::normal_distribution<double> n01(0.0, 1.0);
  for (std::size_t i = 0; i < y.size(); ++i) {
    const SensorParameters& s = rig_.sensors[i];
    double v = y_true_[i];
    if (s.noise_sigma > 0) v += s.noise_sigma * n01(noise_);
    if (s.resolution > 0) v = s.resolution * std::round(v / s.resolution);
    y[i] = v;
  }
}

bool VirtualRig::da_output(int channel, double command_A, double& written_A) const {
  const ChannelInfo& ch = plant_->channels()[channel];
  const double hi = rig_.limits.max_current_A;
  const double lo = ch.is_signed ? -hi : 0.0;
  double v = command_A;
  if (rig_.da_resolution_A > 0) v = rig_.da_resolution_A * std::round(v / rig_.da_resolution_A);
  const bool clamped = v > hi || v < lo;
  written_A = std::clamp(v, lo, hi);
  return clamped;
}

int VirtualRig::apply(std::span<const double> command_A, double dt_s, std::span<double> written_A) {
  assert(command_A.size() == written_.size());
  int saturated = 0;
  for (std::size_t c = 0; c < written_.size(); ++c) {
    if (da_output(static_cast<int>(c), command_A[c], written_[c])) ++saturated;
  }
  if (!written_A.empty()) {
    assert(written_A.size() == written_.size());
    std::copy(written_.begin(), written_.end(), written_A.begin());
  }
  plant_->advance(written_, dt_s);
  return saturated;
}

}  // namespace smactl::models
