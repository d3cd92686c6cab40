// Synthetic camera images for tests, replay files and users (`smactl camera render`): the
// frame's markers, flat white discs of diameter d_m parallel to the flat frame's plane (normal
// e_w; the few-mrad tilt a bent beam gives them is left out), seen directly and through the mirror with the geometry of
// geometry.hpp. Each pixel's grey value is background + coverage (marker - background) + noise,
// rounded and clamped to 0..255: coverage is the fraction of the pixel's area inside the
// marker's image (16 x 16 samples per edge pixel, each a ray cast to the marker's plane), the
// noise is Gaussian, independent per pixel and frame (a CCD's temporal noise). What the
// renderer leaves out: lens blur and distortion, uneven lighting, the mirror's loss.
#pragma once

#include <smactl/runtime/camera/geometry.hpp>
#include <smactl/runtime/camera/image.hpp>

#include <cstdint>
#include <span>
#include <vector>

namespace smactl::runtime::camera {

struct RenderOptions {
  double background_grey = 30;  ///< black frame and background
  double marker_grey = 220;     ///< white marker
  double noise_grey = 2.0;      ///< standard deviation of the grey-level noise (docs/camera.md)
  std::uint64_t seed = 1;
  int edge_samples = 16;        ///< per axis, in pixels the marker's edge crosses
};

class FrameRenderer {
 public:
  FrameRenderer(const CameraGeometry& g, const RenderOptions& o);
  /// Renders the eight markers at P into `out` (resized on the first call only: later calls do
  /// not allocate).
  void render(std::span<const Vec3, kMarkers> P, GreyImage& out);
  /// The frame with the given beam curvatures (marker_positions).
  void render_curvatures(std::span<const double> curvature_per_m, GreyImage& out);
  const CameraGeometry& geometry() const { return g_; }
  const RenderOptions& options() const { return o_; }

 private:
  double noise();
  CameraGeometry g_;
  RenderOptions o_;
  std::vector<float> gauss_;  // N(0, 1) table, indexed by a fast generator
  std::uint64_t state_;
};

}  // namespace smactl::runtime::camera
