#include <smactl/runtime/camera/detect.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace smactl::runtime::camera {

const char* to_string(DetectStatus s) {
  switch (s) {
    case DetectStatus::ok: return "ok";
    case DetectStatus::wrong_size: return "wrong_size";
    case DetectStatus::marker_lost: return "marker_lost";
    case DetectStatus::not_found: return "not_found";
  }
  return "?";
}

namespace {
constexpr int kMaxWindow = 1024;  // the rig parser caps search_window_px there
constexpr std::size_t kMaxBlobs = 4096;
}  // namespace

bool window_centre(const std::uint8_t* pixels, int width, int x0, int y0, int x1, int y1,
                   int threshold, WindowCentre& out) {
  // per column: first and last marker row (5.35 for v); per row: first and last column (u)
  std::array<int, kMaxWindow> col_first, col_last;
  const int nx = x1 - x0;
  if (nx <= 0 || y1 <= y0 || nx > kMaxWindow) return false;
  std::fill_n(col_first.begin(), nx, -1);
  double su2 = 0, su = 0;
  int area = 0;
  bool touches = false;
  for (int y = y0; y < y1; ++y) {
    const std::uint8_t* row = pixels + static_cast<std::size_t>(y) * width;
    int first = -1, last = -1;
    for (int x = x0; x < x1; ++x) {
      if (row[x] < threshold) continue;
      if (first < 0) first = x;
      last = x;
      ++area;
      const int k = x - x0;
      if (col_first[k] < 0) col_first[k] = y;
      col_last[k] = y;
    }
    if (first < 0) continue;
    const double umin = first, umax = last + 1.0;  // pixel edges
    su2 += umax * umax - umin * umin;
    su += umax - umin;
    if (first == x0 || last == x1 - 1 || y == y0 || y == y1 - 1) touches = true;
  }
  if (area == 0) return false;
  double sv2 = 0, sv = 0;
  for (int k = 0; k < nx; ++k) {
    if (col_first[k] < 0) continue;
    const double vmin = col_first[k], vmax = col_last[k] + 1.0;
    sv2 += vmax * vmax - vmin * vmin;
    sv += vmax - vmin;
  }
  out.x_px = su2 / (2.0 * su);  // 5.35
  out.y_px = sv2 / (2.0 * sv);
  out.area_px = area;
  out.touches = touches;
  return true;
}

MarkerDetector::MarkerDetector(const CameraGeometry& g, const DetectorConfig& c)
    : g_(g), config_(c) {
  g_.validate();
  if (c.window_px < 5 || c.window_px > kMaxWindow) {
    throw CameraError("detector: window_px = " + std::to_string(c.window_px) +
                      " must lie in [5, " + std::to_string(kMaxWindow) + "]");
  }
  if (c.threshold_grey < 1 || c.threshold_grey > 255) {
    throw CameraError("detector: threshold_grey = " + std::to_string(c.threshold_grey) +
                      " must lie in [1, 255]");
  }
  const std::size_t n = static_cast<std::size_t>(g.width_px) * g.height_px;
  visited_.assign(n, 0);
  stack_.resize(n);
  blobs_.resize(kMaxBlobs);
  // expected images of the flat frame, with the area of a disc seen at its distance and angle
  const double r = 0.5 * g.marker_diameter_m, f = g.focal_px();
  const double s = std::sin(g.frame_angle_rad), co = std::cos(g.frame_angle_rad);
  const Vec3 n_w = {s, -co, 0};
  for (int m = 0; m < kMarkers; ++m) {
    const auto ab = marker_layout(g, m);
    const Vec3 P = frame_point(g, ab[0], ab[1], 0);
    const MarkerImages im = project(g, P);
    const Vec3 cams[2] = {{g.distance_S_m, 0, 0}, {0, -g.distance_S_m, 0}};
    for (int view = 0; view < 2; ++view) {
      const Vec3 d = {P[0] - cams[view][0], P[1] - cams[view][1], P[2] - cams[view][2]};
      const double D = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      const double cos_g = std::abs(d[0] * n_w[0] + d[1] * n_w[1] + d[2] * n_w[2]) / D;
      WindowCentre& e = expected_[2 * m + view];
      e.x_px = view == 0 ? im.x_px : im.xm_px;
      e.y_px = view == 0 ? im.y_px : im.ym_px;
      e.area_px = static_cast<int>(std::lround(M_PI * r * r * f * f * cos_g / (D * D)));
    }
  }
  centres_ = expected_;
}

DetectStatus MarkerDetector::scan(const GreyImage& img) {
  fail_index_ = -1;
  if (img.width != g_.width_px || img.height != g_.height_px) {
    fail_status_ = DetectStatus::wrong_size;
    return fail_status_;
  }
  const int W = img.width, H = img.height, thr = config_.threshold_grey;
  const std::uint8_t* px = img.pixels.data();
  std::fill(visited_.begin(), visited_.end(), 0);
  blob_count_ = 0;
  int kept = 0;
  for (int y = 0; y < H; ++y) {
    for (int x = 0; x < W; ++x) {
      const std::size_t i0 = static_cast<std::size_t>(y) * W + x;
      if (visited_[i0] || px[i0] < thr) continue;
      // 4-connected flood fill with the preallocated stack
      Blob b{x, y, x + 1, y + 1, 0, 0, 0};
      std::size_t top = 0;
      stack_[top++] = static_cast<std::int32_t>(i0);
      visited_[i0] = 1;
      while (top > 0) {
        const std::int32_t i = stack_[--top];
        const int cx = i % W, cy = i / W;
        ++b.area;
        b.x0 = std::min(b.x0, cx);
        b.x1 = std::max(b.x1, cx + 1);
        b.y0 = std::min(b.y0, cy);
        b.y1 = std::max(b.y1, cy + 1);
        const std::int32_t nb[4] = {cx > 0 ? i - 1 : -1, cx + 1 < W ? i + 1 : -1,
                                    cy > 0 ? i - W : -1, cy + 1 < H ? i + W : -1};
        for (std::int32_t j : nb) {
          if (j < 0 || visited_[j] || px[j] < thr) continue;
          visited_[j] = 1;
          stack_[top++] = j;
        }
      }
      ++blob_count_;
      if (static_cast<std::size_t>(kept) < blobs_.size()) blobs_[kept++] = b;
    }
  }
  // marker-like blobs: area within the bounds of the smallest/largest expected image
  int amin = std::numeric_limits<int>::max(), amax = 0;
  for (const WindowCentre& e : expected_) {
    amin = std::min(amin, e.area_px);
    amax = std::max(amax, e.area_px);
  }
  int accepted = 0;
  for (int k = 0; k < kept; ++k) {
    Blob& b = blobs_[k];
    if (b.area < config_.min_area_ratio * amin || b.area > config_.max_area_ratio * amax) continue;
    WindowCentre c;
    window_centre(px, W, std::max(0, b.x0 - 1), std::max(0, b.y0 - 1), std::min(W, b.x1 + 1),
                  std::min(H, b.y1 + 1), thr, c);
    b.x = c.x_px;
    b.y = c.y_px;
    blobs_[accepted++] = b;
  }
  const double spacing_px = g_.focal_px() * 0.5 * g_.side_m / g_.distance_S_m;
  const double reach = spacing_px / 3.0;
  std::array<int, kMarkerImages> pick{};
  for (int i = 0; i < kMarkerImages; ++i) {
    pick[i] = -1;
    double best = reach;
    for (int k = 0; k < accepted; ++k) {
      const double d = std::hypot(blobs_[k].x - expected_[i].x_px, blobs_[k].y - expected_[i].y_px);
      if (d < best) {
        best = d;
        pick[i] = k;
      }
    }
    for (int j = 0; j < i && pick[i] >= 0; ++j) {
      if (pick[j] == pick[i]) pick[i] = -1;  // one blob for two images: refuse
    }
    if (pick[i] < 0) {
      fail_index_ = i;
      fail_status_ = DetectStatus::not_found;
      return fail_status_;
    }
  }
  for (int i = 0; i < kMarkerImages; ++i) {
    const Blob& b = blobs_[pick[i]];
    centres_[i] = {b.x, b.y, b.area, false};
  }
  fail_status_ = DetectStatus::ok;
  return DetectStatus::ok;
}

DetectStatus MarkerDetector::track(const GreyImage& img) {
  fail_index_ = -1;
  if (img.width != g_.width_px || img.height != g_.height_px) {
    fail_status_ = DetectStatus::wrong_size;
    return fail_status_;
  }
  const int W = img.width, H = img.height, half = config_.window_px / 2;
  for (int i = 0; i < kMarkerImages; ++i) {
    WindowCentre c = centres_[i];
    bool found = false;
    for (int attempt = 0; attempt < 2; ++attempt) {
      const int px = static_cast<int>(std::floor(c.x_px)), py = static_cast<int>(std::floor(c.y_px));
      const int x0 = std::max(0, px - half), y0 = std::max(0, py - half);
      const int x1 = std::min(W, px - half + config_.window_px), y1 = std::min(H, py - half + config_.window_px);
      WindowCentre n;
      if (!window_centre(img.pixels.data(), W, x0, y0, x1, y1, config_.threshold_grey, n)) break;
      c = n;
      if (!n.touches) {
        found = true;
        break;
      }
    }
    if (!found) {
      fail_index_ = i;
      fail_status_ = DetectStatus::marker_lost;
      return fail_status_;
    }
    centres_[i] = c;
  }
  fail_status_ = DetectStatus::ok;
  return DetectStatus::ok;
}

std::string MarkerDetector::failure() const {
  std::ostringstream s;
  if (fail_status_ == DetectStatus::ok) return "";
  if (fail_status_ == DetectStatus::wrong_size) {
    s << "image size differs from the camera geometry's " << g_.width_px << " x " << g_.height_px;
    return s.str();
  }
  const int m = fail_index_ / 2;
  const char* view = fail_index_ % 2 == 0 ? "direct" : "mirror";
  if (fail_status_ == DetectStatus::not_found) {
    s << "full scan found " << blob_count_ << " blob(s) of grey >= " << config_.threshold_grey
      << ", but none (or one shared with another image) near marker " << (m + 1) << "'s " << view
      << " image, expected at pixel (" << expected_[fail_index_].x_px << ", "
      << expected_[fail_index_].y_px << ") with about " << expected_[fail_index_].area_px
      << " pixels (check the camera section of the rig file and the threshold)";
  } else {
    s << "marker " << (m + 1) << "'s " << view << " image left its " << config_.window_px
      << "-pixel search window near (" << centres_[fail_index_].x_px << ", "
      << centres_[fail_index_].y_px << ")";
  }
  return s.str();
}

}  // namespace smactl::runtime::camera
