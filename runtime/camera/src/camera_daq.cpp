#include <smactl/runtime/camera/camera_daq.hpp>

#include <string>

namespace smactl::runtime::camera {

CameraDaq::CameraDaq(Daq& inner, CameraCurvatureSensor& sensor, ImageSource& source, bool replay_first_frame)
    : ForwardingDaq(inner),
      sensor_(sensor),
      source_(source),
      synthetic_(dynamic_cast<SyntheticSource*>(&source)),
      replay_first_(replay_first_frame) {}

DaqStatus CameraDaq::do_configure(const RuntimeConfig& cfg) {
  // Table 5.10's numbering: the camera gives exactly these four, in this order
  bool frame = cfg.outputs.size() == kBeams;
  for (std::size_t b = 0; frame && b < cfg.outputs.size(); ++b) {
    frame = cfg.outputs[b].name == "curvature" + std::to_string(b + 1) && cfg.outputs[b].file_unit == "per_m";
  }
  if (!frame) {
    return fail(DaqStatus::config_error,
                "camera: rig '%s' has %zu outputs; the camera measures a frame's curvature1..4 (per_m)",
                cfg.rig_name.c_str(), cfg.outputs.size());
  }
  if (const DaqStatus s = ForwardingDaq::do_configure(cfg); s != DaqStatus::ok) return s;
  dt_s_ = cfg.sample_period_s();
  if (synthetic_) {
    const std::vector<std::string>& names = inner_.diagnostic_names();
    for (int b = 0; b < kBeams; ++b) {
      const std::string want = "true_curvature" + std::to_string(b + 1) + "_per_m";
      truth_index_[b] = -1;
      for (std::size_t i = 0; i < names.size(); ++i) {
        if (names[i] == want) truth_index_[b] = static_cast<int>(i);
      }
      if (truth_index_[b] < 0) {
        return fail(DaqStatus::config_error,
                    "camera synthetic: backend '%s' does not report %s; the synthetic camera renders the "
                    "simulated plant's true shape (use --daq sim)",
                    inner_.name(), want.c_str());
      }
    }
    diag_.assign(names.size(), 0.0);
  }
  return DaqStatus::ok;
}

DaqStatus CameraDaq::do_start() {
  first_ = true;
  reads_ = 0;
  return ForwardingDaq::do_start();
}

DaqStatus CameraDaq::do_read(std::span<double> y) {
  // the inner backend is read as well: the simulated plant samples its truth here
  if (const DaqStatus s = ForwardingDaq::do_read(y); s != DaqStatus::ok) return s;
  const std::int64_t n = reads_++;
  if (first_ && replay_first_) {
    first_ = false;
    const FrameMeasurement& m = sensor_.last();
    for (int b = 0; b < kBeams; ++b) y[b] = m.curvature_per_m[b];
    return DaqStatus::ok;
  }
  first_ = false;
  if (synthetic_) {
    inner_.diagnostics(diag_);
    for (int b = 0; b < kBeams; ++b) psi_[b] = diag_[truth_index_[b]];  // file unit per_m = SI 1/m
    synthetic_->set_shape(psi_, static_cast<double>(n) * dt_s_);
  }
  const CameraStatus cs = sensor_.read(psi_);
  switch (cs) {
    case CameraStatus::ok: break;
    case CameraStatus::rescanned: ++rescans_; break;
    // detector().failure() would build a string: not inside the loop
    case CameraStatus::marker_lost:
      return fail(DaqStatus::read_error,
                  "camera %s: tick %lld: markers lost (neither tracking nor a full scan found all 16 images)",
                  source_.name().c_str(), static_cast<long long>(n));
    case CameraStatus::end_of_stream:
      return fail(DaqStatus::read_error, "camera %s: tick %lld: no more frames (%lld replayed)",
                  source_.name().c_str(), static_cast<long long>(n), static_cast<long long>(sensor_.last().frame + 1));
    case CameraStatus::source_error:
      return fail(DaqStatus::read_error, "camera %s: tick %lld: %s", source_.name().c_str(),
                  static_cast<long long>(n), source_.error().c_str());
    case CameraStatus::not_open:
      return fail(DaqStatus::read_error, "camera %s: tick %lld: the sensor was not opened", source_.name().c_str(),
                  static_cast<long long>(n));
  }
  for (int b = 0; b < kBeams; ++b) y[b] = psi_[b];
  return DaqStatus::ok;
}

}  // namespace smactl::runtime::camera
