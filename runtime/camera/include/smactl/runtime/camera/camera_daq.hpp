// The frame's camera as the runtime's curvature sensor (docs/camera.md): a DAQ
// decorator that drives the inner backend's lifecycle, forwards its writes (the currents) and
// replaces the four curvature readings with the camera's (5.35-5.40). A camera that yields no
// measurement (marker lost, source error, replay exhausted) is a read_error of the DAQ, so the
// runtime's daq_error safety policy applies unchanged.
//
// With a SyntheticSource the camera renders the plant's true shape each tick: the inner
// backend must report true_curvature1..4_per_m among its diagnostics (the sim backend does).
// read() and write() do not allocate (the sources' own rule applies: PNG replay does).
#pragma once

#include <smactl/runtime/camera/sensor.hpp>
#include <smactl/runtime/daq.hpp>

#include <array>
#include <cstdint>
#include <vector>

namespace smactl::runtime::camera {

class CameraDaq final : public ForwardingDaq {
 public:
  /// `inner` must be unopened; `sensor` must be open() on `source` already (a SyntheticSource
  /// is recognised and fed the plant's truth). `replay_first_frame`: the first read() reports
  /// the frame open() scanned (a replayed directory: tick k is frame k) instead of taking a
  /// new one. All referenced objects must outlive this one.
  CameraDaq(Daq& inner, CameraCurvatureSensor& sensor, ImageSource& source, bool replay_first_frame);
  std::int64_t rescans() const { return rescans_; }

 protected:
  DaqStatus do_configure(const RuntimeConfig& cfg) override;
  DaqStatus do_start() override;
  DaqStatus do_read(std::span<double> outputs_si) override;

 private:
  CameraCurvatureSensor& sensor_;
  ImageSource& source_;
  SyntheticSource* synthetic_;
  bool replay_first_;
  bool first_ = true;
  double dt_s_ = 0;
  std::int64_t reads_ = 0, rescans_ = 0;
  std::array<int, kBeams> truth_index_{};  // inner diagnostics column of true_curvatureN_per_m
  std::vector<double> diag_;               // sized in configure()
  std::array<double, kBeams> psi_{};
};

}  // namespace smactl::runtime::camera
