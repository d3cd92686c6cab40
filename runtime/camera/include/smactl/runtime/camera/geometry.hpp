// Camera-mirror geometry of the frame's shape measurement (thesis §5.5.1, Figures 5.13-5.15).
//
// One camera looks at the frame directly and through a mirror. The camera's lens sits at
// (S, 0, 0) looking along -P1; the mirror is the plane P1 + P2 = 0 through the origin O, so the
// mirror view is the view of a virtual camera at (0, -S, 0) looking along +P2, and
//   u  = B P2 / (S - P1),  v  = B P3 / (S - P1),  u' = B P1 / (S + P2),  v' = B P3 / (S + P2) (5.36)
// (u, v on the CCD plane in metres). In the image (x right, y down, pixel k covers [k, k+1))
// the direct view lies right of the principal point (x = cx + u/dp, y = cy - v/dp) and the
// mirror view left of it (x = cx - u'/dp: the mirror flips it, y = cy - v'/dp).
//
// The frame: a square of side L (beam.length_mm) in the plane through O at `frame_angle` to the
// optical axis, spanned by e_a = (cos t, sin t, 0) (horizontal, away from the mirror) and e_3;
// e_w = (sin t, -cos t, 0) is its normal towards the camera, so w = P . e_w (5.39, t = 45 deg:
// w = (P1 - P2)/sqrt 2). A marker at frame coordinates (a, b, w) sits at
//   P = (frame_offset + a) e_a + (frame_height + b) e_3 + w e_w.
// Eight markers, numbered around the frame from the clamped corner (marker 1, a = 0 next to
// the mirror, b = -L/2): 1 corner, 2 centre of beam 1, 3 corner, 4 centre of beam 2, ...;
// beam i carries markers 2i-1, 2i, 2i+1 (marker 9 is marker 1). Beams 1 and 3 are parallel
// (along e_a), 2 and 4 along e_3, as Table 5.10's numbering needs.
#pragma once

#include <array>
#include <cmath>
#include <span>
#include <stdexcept>
#include <string>

namespace smactl::runtime::camera {

/// A user-facing error of the camera code (bad geometry, file, device); what() names it.
class CameraError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

inline constexpr int kMarkers = 8;        ///< physical markers (§5.5.1)
inline constexpr int kMarkerImages = 16;  ///< each seen directly and in the mirror
inline constexpr int kBeams = 4;

using Vec3 = std::array<double, 3>;

/// Everything the measurement needs to know about the set-up. Defaults: the thesis's values
/// and the assumptions of examples/rigs/frame.yaml.
struct CameraGeometry {
  double distance_S_m = 1.730;     ///< S (5.36)
  double lens_to_ccd_B_m = 0.050;  ///< B (5.36)
  double pixel_size_m = 11e-6;     ///< d_p (5.41)
  int width_px = 512, height_px = 512;
  double principal_x_px = 256, principal_y_px = 256;
  double frame_angle_rad = M_PI / 4;  ///< 5.39
  double marker_diameter_m = 7e-3;    ///< d_m (5.41)
  double side_m = 0.105;              ///< L, corner marker to corner marker (5.40)
  double frame_offset_m = 0.012;      ///< near edge of the frame from the mirror, along e_a
  double frame_height_m = 0;          ///< frame centre line above the optical axis

  /// B / d_p: the only combination of B and d_p the images determine.
  double focal_px() const { return lens_to_ccd_B_m / pixel_size_m; }
  /// Throws CameraError naming the first value that makes no sense.
  void validate() const;
};

/// Image coordinates (pixels) of one marker: its direct image and its mirror image.
struct MarkerImages {
  double x_px = 0, y_px = 0;    ///< direct view
  double xm_px = 0, ym_px = 0;  ///< mirror view
};

/// Frame-plane coordinates (a, b) of marker m (0-based) of the flat frame.
std::array<double, 2> marker_layout(const CameraGeometry& g, int m);
/// The markers (0-based) of beam i (0-based): corner, centre, corner (5.40).
std::array<int, 3> beam_markers(int beam);

/// Frame coordinates -> camera coordinates P (m).
Vec3 frame_point(const CameraGeometry& g, double a_m, double b_m, double w_m);
/// Camera coordinates -> image coordinates of both views (5.36).
MarkerImages project(const CameraGeometry& g, const Vec3& P);
/// Image coordinates of both views -> P by the unweighted least squares 5.37-5.38.
Vec3 reconstruct(const CameraGeometry& g, const MarkerImages& im);
/// Out-of-plane displacement w = P . e_w (5.39).
double out_of_plane_m(const CameraGeometry& g, const Vec3& P);
/// Psi = 4 (w1 - 2 w2 + w3) / L^2 (5.40).
inline double beam_curvature_per_m(double w1, double w2, double w3, double side_m) {
  return 4.0 * (w1 - 2.0 * w2 + w3) / (side_m * side_m);
}

/// The inverse of 5.39-5.40: the out-of-plane displacements of the eight markers of a frame
/// clamped (w = 0, zero slopes) at marker 1 whose beams have the given constant curvatures.
/// Beams are loaded by moments only (§5.5): no torsion, so a beam's slope across its length is
/// the slope it inherits at its first corner. Corner 3 follows from beam 1, corner 7 from beam
/// 4; corner 5 is reached along 1-2 and along 4-3, which agree only when Psi1 = Psi3 and
/// Psi2 = Psi4 (every shape of Table 5.10); otherwise the frame would twist and we take the
/// mean of the two paths. Each centre marker lies Psi L^2/8 off its corners' chord, so 5.40
/// returns the curvatures exactly whatever the corners do. Small deflections: in-plane motion
/// (w^2/L, < 0.05 um at 0.2 1/m) is ignored.
std::array<double, kMarkers> marker_deflections_m(const CameraGeometry& g,
                                                  std::span<const double> curvature_per_m);
/// marker_deflections_m placed in space: the markers' P for the given curvatures.
std::array<Vec3, kMarkers> marker_positions(const CameraGeometry& g,
                                            std::span<const double> curvature_per_m);
/// 5.39 and 5.40 over all markers: w of each marker and Psi of each beam.
void frame_shape(const CameraGeometry& g, std::span<const Vec3, kMarkers> P,
                 std::span<double, kMarkers> w_m, std::span<double, kBeams> curvature_per_m);

/// Peters' discretisation error of a marker centre on the CCD (5.41), metres:
/// sqrt(S d_p^3 / (22 B d_m)).
inline double discretisation_sigma_m(const CameraGeometry& g) {
  return std::sqrt(g.distance_S_m * std::pow(g.pixel_size_m, 3) /
                   (22.0 * g.lens_to_ccd_B_m * g.marker_diameter_m));
}

}  // namespace smactl::runtime::camera
