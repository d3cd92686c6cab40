// Marker detection in 8-bit grey images (thesis §5.5.1): a pixel belongs to a marker when its
// grey value passes the threshold; a full-image scan finds the 16 marker images (8 markers,
// direct and mirrored) before a run; afterwards only a search window around each marker image is
// scanned, centred on where the marker was in the previous frame. The centre of a marker image
// is 5.35: per pixel row l, u_min,l and u_max,l are the left edge of its first and the right
// edge of its last marker pixel (pixel k spans [k, k+1)), and likewise per column for v.
// All buffers are allocated by the constructor: scan() and track() do not allocate.
#pragma once

#include <smactl/runtime/camera/geometry.hpp>
#include <smactl/runtime/camera/image.hpp>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace smactl::runtime::camera {

struct DetectorConfig {
  int threshold_grey = 127;  ///< marker pixels: grey >= threshold
  int window_px = 41;        ///< side of a search window (odd: centred on a pixel)
  /// A blob of the full scan counts as a marker image when its area lies within these
  /// fractions of the area the geometry predicts for the flat frame.
  double min_area_ratio = 0.4, max_area_ratio = 2.5;
};

enum class DetectStatus {
  ok,
  wrong_size,      ///< image size differs from the geometry's
  marker_lost,     ///< a window holds no marker pixels, or the marker touches its window edge
  not_found,       ///< full scan: not exactly one acceptable blob near each expected image
};
const char* to_string(DetectStatus s);

/// Centre (5.35) of the marker pixels inside [x0, x1) x [y0, y1): false when there are none.
/// `touches` reports marker pixels on the window's border (the marker may extend beyond).
struct WindowCentre {
  double x_px = 0, y_px = 0;
  int area_px = 0;
  bool touches = false;
};
bool window_centre(const std::uint8_t* pixels, int width, int x0, int y0, int x1, int y1,
                   int threshold, WindowCentre& out);

class MarkerDetector {
 public:
  MarkerDetector(const CameraGeometry& g, const DetectorConfig& c);

  /// Full-image scan: labels every blob of marker pixels, keeps those of marker-like area and
  /// assigns one to each of the 16 images the flat frame would give (nearest, within a third of
  /// the marker spacing). On success the search windows start there.
  DetectStatus scan(const GreyImage& img);
  /// Search windows only, each re-centred on its marker (a marker touching its window edge is
  /// searched again once from its new centre).
  DetectStatus track(const GreyImage& img);

  /// Centres of the last successful scan/track: index 2 m is marker m's direct image, 2 m + 1
  /// its mirror image.
  const std::array<WindowCentre, kMarkerImages>& centres() const { return centres_; }
  MarkerImages marker_images(int m) const {
    return {centres_[2 * m].x_px, centres_[2 * m].y_px, centres_[2 * m + 1].x_px,
            centres_[2 * m + 1].y_px};
  }
  /// Where the flat frame's marker images are expected (scan assignment).
  const std::array<WindowCentre, kMarkerImages>& expected() const { return expected_; }
  /// After a failure: which image and why (builds a string: call outside the loop).
  std::string failure() const;
  int blobs_found() const { return blob_count_; }
  const DetectorConfig& config() const { return config_; }

 private:
  CameraGeometry g_;
  DetectorConfig config_;
  std::array<WindowCentre, kMarkerImages> centres_{}, expected_{};
  std::vector<std::uint8_t> visited_;
  std::vector<std::int32_t> stack_;
  struct Blob {
    int x0, y0, x1, y1, area;
    double x, y;
  };
  std::vector<Blob> blobs_;
  int blob_count_ = 0;
  double expected_area_px_ = 0;
  int fail_index_ = -1;
  DetectStatus fail_status_ = DetectStatus::ok;
};

}  // namespace smactl::runtime::camera
