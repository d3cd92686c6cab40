// Calibration of the camera geometry from images of known marker positions: Gauss-Newton with
// Levenberg damping on the pixel residuals of 5.36 (both views). Fitted: S, B (through B/d_p:
// d_p is held at the rig file's value, the images cannot tell B from the pixel size), the
// frame angle, and the frame's placement (frame_offset, frame_height) that the known positions
// are relative to. The principal point is held. Offline code (not for the loop).
#pragma once

#include <smactl/runtime/camera/geometry.hpp>

#include <array>
#include <span>
#include <string>

namespace smactl::runtime::camera {

/// One marker in one image: its known frame coordinates (m: a from the frame's near edge along
/// e_a, b from its centre line, w out of plane; marker_layout gives a, b of the flat frame) and
/// where its two images were found. The marker index only names it in messages.
struct CalibrationObservation {
  int marker = 0;  ///< 0-based
  double a_m = 0, b_m = 0, w_m = 0;
  MarkerImages images;
};

struct CalibrationResult {
  CameraGeometry geometry;
  static constexpr int kParameters = 5;
  /// S (m), B (m), frame angle (rad), frame offset (m), frame height (m), in this order.
  std::array<double, kParameters> value{}, sigma{};
  static const std::array<const char*, kParameters>& names();
  double rms_px = 0;   ///< residual of all image coordinates
  int observations = 0, iterations = 0;
  bool converged = false;
};

/// Throws CameraError when there are too few observations (6, of 3 markers at least) or the
/// normal equations are singular.
CalibrationResult calibrate(const CameraGeometry& start,
                            std::span<const CalibrationObservation> observations);

}  // namespace smactl::runtime::camera
