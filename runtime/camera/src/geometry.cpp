#include <smactl/runtime/camera/geometry.hpp>

#include <Eigen/Dense>

#include <sstream>

namespace smactl::runtime::camera {

namespace {

std::string num(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

}  // namespace

void CameraGeometry::validate() const {
  const auto bad = [](const std::string& key, double v, const std::string& rule) {
    throw CameraError("camera geometry: " + key + " = " + num(v) + " " + rule);
  };
  if (!(lens_to_ccd_B_m > 0)) bad("lens_to_ccd_B_m", lens_to_ccd_B_m, "must be > 0");
  if (!(distance_S_m > 10 * lens_to_ccd_B_m)) {
    bad("distance_S_m", distance_S_m, "must be > 10 B (" + num(10 * lens_to_ccd_B_m) + " m)");
  }
  if (!(pixel_size_m > 0)) bad("pixel_size_m", pixel_size_m, "must be > 0");
  if (width_px < 16 || height_px < 16) bad("width_px/height_px", std::min(width_px, height_px), "must be >= 16");
  if (!(frame_angle_rad > 0.05 && frame_angle_rad < M_PI / 2 - 0.05)) {
    bad("frame_angle_rad", frame_angle_rad, "must lie in (0.05, pi/2 - 0.05)");
  }
  if (!(marker_diameter_m > 0)) bad("marker_diameter_m", marker_diameter_m, "must be > 0");
  if (!(side_m > 2 * marker_diameter_m)) {
    bad("side_m", side_m, "must exceed two marker diameters (" + num(2 * marker_diameter_m) + " m)");
  }
  if (!(frame_offset_m > 0.5 * marker_diameter_m)) {
    bad("frame_offset_m", frame_offset_m,
        "must keep the markers off the mirror (> marker radius " + num(0.5 * marker_diameter_m) + " m)");
  }
  // every marker image of the flat frame must lie in the image, with a marker radius to spare
  const double r_px = 0.5 * marker_diameter_m * focal_px() / (distance_S_m - 0.2 * side_m);
  for (int m = 0; m < kMarkers; ++m) {
    const auto ab = marker_layout(*this, m);
    const MarkerImages im = project(*this, frame_point(*this, ab[0], ab[1], 0));
    for (double x : {im.x_px, im.xm_px}) {
      if (x - r_px < 0 || x + r_px > width_px) {
        bad("marker " + std::to_string(m + 1) + " image x_px", x,
            "lies outside the image width " + std::to_string(width_px) +
                " (check S, B, pixel size, frame_offset)");
      }
    }
    for (double y : {im.y_px, im.ym_px}) {
      if (y - r_px < 0 || y + r_px > height_px) {
        bad("marker " + std::to_string(m + 1) + " image y_px", y,
            "lies outside the image height " + std::to_string(height_px) +
                " (check S, B, pixel size, frame_height)");
      }
    }
  }
}

std::array<double, 2> marker_layout(const CameraGeometry& g, int m) {
  const double h = 0.5 * g.side_m;
  // around the frame from the clamped corner: (a, b) of markers 1..8
  static constexpr std::array<std::array<int, 2>, kMarkers> k = {
      {{0, -1}, {1, -1}, {2, -1}, {2, 0}, {2, 1}, {1, 1}, {0, 1}, {0, 0}}};
  return {k[m][0] * h, k[m][1] * h};
}

std::array<int, 3> beam_markers(int beam) {
  return {2 * beam, 2 * beam + 1, (2 * beam + 2) % kMarkers};
}

Vec3 frame_point(const CameraGeometry& g, double a_m, double b_m, double w_m) {
  const double c = std::cos(g.frame_angle_rad), s = std::sin(g.frame_angle_rad);
  const double a = g.frame_offset_m + a_m;
  return {a * c + w_m * s, a * s - w_m * c, g.frame_height_m + b_m};
}

MarkerImages project(const CameraGeometry& g, const Vec3& P) {
  const double B = g.lens_to_ccd_B_m, S = g.distance_S_m, dp = g.pixel_size_m;
  const double u = B * P[1] / (S - P[0]), v = B * P[2] / (S - P[0]);    // 5.36, direct
  const double um = B * P[0] / (S + P[1]), vm = B * P[2] / (S + P[1]);  // 5.36, mirror
  return {g.principal_x_px + u / dp, g.principal_y_px - v / dp, g.principal_x_px - um / dp,
          g.principal_y_px - vm / dp};
}

Vec3 reconstruct(const CameraGeometry& g, const MarkerImages& im) {
  const double B = g.lens_to_ccd_B_m, S = g.distance_S_m, dp = g.pixel_size_m;
  const double u = (im.x_px - g.principal_x_px) * dp, v = (g.principal_y_px - im.y_px) * dp;
  const double um = (g.principal_x_px - im.xm_px) * dp, vm = (g.principal_y_px - im.ym_px) * dp;
  Eigen::Matrix<double, 4, 3> A;  // 5.37
  A << u, B, 0, v, 0, B, B, -um, 0, 0, -vm, B;
  const Eigen::Vector4d y(u * S, v * S, um * S, vm * S);
  const Eigen::Vector3d P = (A.transpose() * A).ldlt().solve(A.transpose() * y);  // 5.38
  return {P[0], P[1], P[2]};
}

double out_of_plane_m(const CameraGeometry& g, const Vec3& P) {
  return P[0] * std::sin(g.frame_angle_rad) - P[1] * std::cos(g.frame_angle_rad);  // 5.39
}

std::array<double, kMarkers> marker_deflections_m(const CameraGeometry& g,
                                                  std::span<const double> psi) {
  if (psi.size() != kBeams) {
    throw std::invalid_argument("marker_deflections_m: expected 4 curvatures, got " +
                                std::to_string(psi.size()));
  }
  const double L2 = g.side_m * g.side_m;
  std::array<double, kMarkers> w{};
  w[0] = 0;                                                 // clamped corner
  w[2] = 0.5 * psi[0] * L2;                                 // end of beam 1
  w[6] = 0.5 * psi[3] * L2;                                 // end of beam 4 (from the clamp)
  w[4] = 0.5 * (w[2] + 0.5 * psi[1] * L2 + w[6] + 0.5 * psi[2] * L2);  // mean of both paths
  for (int b = 0; b < kBeams; ++b) {
    const auto k = beam_markers(b);
    w[k[1]] = 0.5 * (w[k[0]] + w[k[2]]) - psi[b] * L2 / 8.0;  // so that 5.40 gives psi[b]
  }
  return w;
}

std::array<Vec3, kMarkers> marker_positions(const CameraGeometry& g, std::span<const double> psi) {
  const auto w = marker_deflections_m(g, psi);
  std::array<Vec3, kMarkers> P{};
  for (int m = 0; m < kMarkers; ++m) {
    const auto ab = marker_layout(g, m);
    P[m] = frame_point(g, ab[0], ab[1], w[m]);
  }
  return P;
}

void frame_shape(const CameraGeometry& g, std::span<const Vec3, kMarkers> P,
                 std::span<double, kMarkers> w, std::span<double, kBeams> psi) {
  for (int m = 0; m < kMarkers; ++m) w[m] = out_of_plane_m(g, P[m]);
  for (int b = 0; b < kBeams; ++b) {
    const auto k = beam_markers(b);
    psi[b] = beam_curvature_per_m(w[k[0]], w[k[1]], w[k[2]], g.side_m);
  }
}

}  // namespace smactl::runtime::camera
