#include <smactl/runtime/camera/sensor.hpp>

#include <stdexcept>

namespace smactl::runtime::camera {

const char* to_string(CameraStatus s) {
  switch (s) {
    case CameraStatus::ok: return "ok";
    case CameraStatus::rescanned: return "rescanned";
    case CameraStatus::marker_lost: return "marker_lost";
    case CameraStatus::end_of_stream: return "end_of_stream";
    case CameraStatus::source_error: return "source_error";
    case CameraStatus::not_open: return "not_open";
  }
  return "?";
}

CameraCurvatureSensor::CameraCurvatureSensor(const CameraGeometry& g, const DetectorConfig& c)
    : g_(g), detector_(g, c), frame_(g.width_px, g.height_px) {}

void CameraCurvatureSensor::open(ImageSource& source) {
  if (source.width_px() != g_.width_px || source.height_px() != g_.height_px) {
    throw CameraError(source.name() + ": frames are " + std::to_string(source.width_px()) + " x " +
                      std::to_string(source.height_px()) + ", the camera geometry expects " +
                      std::to_string(g_.width_px) + " x " + std::to_string(g_.height_px));
  }
  source_ = nullptr;
  m_ = FrameMeasurement{};
  const SourceStatus st = source.next(frame_);
  if (st == SourceStatus::end_of_stream) throw CameraError(source.name() + ": no frame to start from");
  if (st != SourceStatus::ok) throw CameraError(source.error());
  if (detector_.scan(frame_) != DetectStatus::ok) {
    throw CameraError(source.name() + ": first frame: " + detector_.failure());
  }
  source_ = &source;
  measure();
}

CameraStatus CameraCurvatureSensor::read(std::span<double> curvature_per_m) {
  if (curvature_per_m.size() != kBeams) {
    throw std::invalid_argument("CameraCurvatureSensor::read: expected 4 curvatures, got " +
                                std::to_string(curvature_per_m.size()));
  }
  if (!source_) return CameraStatus::not_open;
  const SourceStatus st = source_->next(frame_);
  if (st == SourceStatus::end_of_stream) return CameraStatus::end_of_stream;
  if (st != SourceStatus::ok) return CameraStatus::source_error;
  CameraStatus result = CameraStatus::ok;
  if (detector_.track(frame_) != DetectStatus::ok) {
    if (detector_.scan(frame_) != DetectStatus::ok) return CameraStatus::marker_lost;
    result = CameraStatus::rescanned;
  }
  measure();
  for (int b = 0; b < kBeams; ++b) curvature_per_m[b] = m_.curvature_per_m[b];
  return result;
}

void CameraCurvatureSensor::measure() {
  for (int m = 0; m < kMarkers; ++m) {
    m_.images[m] = detector_.marker_images(m);
    m_.P[m] = reconstruct(g_, m_.images[m]);  // 5.37-5.38
  }
  frame_shape(g_, m_.P, m_.w_m, m_.curvature_per_m);  // 5.39-5.40
  m_.time_s = frame_.time_s;
  ++m_.frame;
}

}  // namespace smactl::runtime::camera
