// The frame's curvature sensor for the runtime (thesis §5.5.1): frames from an ImageSource,
// markers tracked in their search windows (5.35), positions by 5.37-5.38, out-of-plane
// displacements 5.39 and the four beam curvatures 5.40 (1/m, Table 5.10 numbering).
//
//   CameraCurvatureSensor s(geometry, detector_config);
//   s.open(source);                       // first frame, full scan; throws CameraError
//   CameraStatus st = s.read(psi);        // in the loop: psi has 4 entries
//
// read() takes the next frame, tracks, and on a lost marker scans the whole frame once more
// (status rescanned). It does not allocate; its cost is the source's plus ~16 window scans
// (bench/bench_camera.cpp). On any status other than ok/rescanned the curvatures are left
// unchanged and the caller decides (the runtime's safe state: zero current).
#pragma once

#include <smactl/runtime/camera/detect.hpp>
#include <smactl/runtime/camera/source.hpp>

#include <array>
#include <span>

namespace smactl::runtime::camera {

enum class CameraStatus {
  ok,
  rescanned,      ///< tracking lost a marker, the full scan found all 16 again
  marker_lost,    ///< neither tracking nor a full scan found all 16 marker images
  end_of_stream,  ///< a replayed directory has no more frames
  source_error,   ///< the source failed (source().error() says why)
  not_open,
};
const char* to_string(CameraStatus s);

/// What one frame gave.
struct FrameMeasurement {
  std::array<MarkerImages, kMarkers> images{};  ///< pixel centres, direct and mirror
  std::array<Vec3, kMarkers> P{};               ///< m (5.38)
  std::array<double, kMarkers> w_m{};           ///< 5.39
  std::array<double, kBeams> curvature_per_m{}; ///< 5.40
  double time_s = 0;  ///< the frame's time stamp (NaN when the source has none)
  long frame = -1;    ///< frames read since open()
};

class CameraCurvatureSensor {
 public:
  CameraCurvatureSensor(const CameraGeometry& g, const DetectorConfig& c);

  /// Attaches a source (not owned; it must outlive the sensor's use), reads its first frame and
  /// scans it. Throws CameraError naming the source and what was not found.
  void open(ImageSource& source);
  /// Next frame -> curvature_per_m (size kBeams, else std::invalid_argument). No allocation.
  CameraStatus read(std::span<double> curvature_per_m);
  const FrameMeasurement& last() const { return m_; }
  /// The frame last read (e.g. to record it with write_pgm outside the loop).
  const GreyImage& frame() const { return frame_; }
  const MarkerDetector& detector() const { return detector_; }
  const CameraGeometry& geometry() const { return g_; }

 private:
  void measure();
  CameraGeometry g_;
  MarkerDetector detector_;
  ImageSource* source_ = nullptr;
  GreyImage frame_;
  FrameMeasurement m_;
};

}  // namespace smactl::runtime::camera
