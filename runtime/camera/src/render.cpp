#include <smactl/runtime/camera/render.hpp>

#include <algorithm>
#include <cmath>
#include <random>

namespace smactl::runtime::camera {

namespace {
constexpr int kTableBits = 16;
}

FrameRenderer::FrameRenderer(const CameraGeometry& g, const RenderOptions& o)
    : g_(g), o_(o), gauss_(std::size_t{1} << kTableBits), state_(o.seed * 0x9E3779B97F4A7C15ull + 1) {
  g_.validate();
  if (!(o.noise_grey >= 0)) throw CameraError("render: noise_grey = " + std::to_string(o.noise_grey) + " must be >= 0");
  if (o.edge_samples < 1 || o.edge_samples > 64) {
    throw CameraError("render: edge_samples = " + std::to_string(o.edge_samples) + " must lie in [1, 64]");
  }
  std::mt19937_64 rng(o.seed);
  std::normal_distribution<float> n01(0.0f, 1.0f);
  for (float& v : gauss_) v = n01(rng);
}

double FrameRenderer::noise() {
  // xorshift64* picks a table entry: cheap enough for a quarter million pixels per frame
  state_ ^= state_ >> 12;
  state_ ^= state_ << 25;
  state_ ^= state_ >> 27;
  const std::uint64_t r = state_ * 0x2545F4914F6CDD1Dull;
  return o_.noise_grey * gauss_[r >> (64 - kTableBits)];
}

void FrameRenderer::render(std::span<const Vec3, kMarkers> P, GreyImage& out) {
  const int W = g_.width_px, H = g_.height_px;
  if (out.width != W || out.height != H || out.pixels.size() != static_cast<std::size_t>(W) * H) {
    out = GreyImage(W, H);
  }
  const auto grey = [](double v) {
    return static_cast<std::uint8_t>(std::clamp(std::floor(v + 0.5), 0.0, 255.0));
  };
  for (std::uint8_t& p : out.pixels) p = grey(o_.background_grey + noise());

  const double S = g_.distance_S_m, B = g_.lens_to_ccd_B_m, dp = g_.pixel_size_m;
  const double r = 0.5 * g_.marker_diameter_m, r2 = r * r;
  const Vec3 n = {std::sin(g_.frame_angle_rad), -std::cos(g_.frame_angle_rad), 0};
  const int ns = o_.edge_samples;
  for (int m = 0; m < kMarkers; ++m) {
    const Vec3& Pm = P[m];
    const MarkerImages im = project(g_, Pm);
    for (int view = 0; view < 2; ++view) {
      // the view's (virtual) camera centre and the ray through image point (X, Y), 5.36
      const Vec3 C = view == 0 ? Vec3{S, 0, 0} : Vec3{0, -S, 0};
      const double nPC = n[0] * (Pm[0] - C[0]) + n[1] * (Pm[1] - C[1]) + n[2] * (Pm[2] - C[2]);
      const auto inside = [&](double X, double Y) {
        Vec3 d;
        if (view == 0) {
          d = {-B, (X - g_.principal_x_px) * dp, (g_.principal_y_px - Y) * dp};
        } else {
          d = {(g_.principal_x_px - X) * dp, B, (g_.principal_y_px - Y) * dp};
        }
        const double nd = n[0] * d[0] + n[1] * d[1] + n[2] * d[2];
        if (nd == 0) return false;
        const double t = nPC / nd;
        const double e0 = C[0] + t * d[0] - Pm[0], e1 = C[1] + t * d[1] - Pm[1],
                     e2 = C[2] + t * d[2] - Pm[2];
        return e0 * e0 + e1 * e1 + e2 * e2 <= r2;
      };
      const double depth = view == 0 ? S - Pm[0] : S + Pm[1];
      const double rpx = r * g_.focal_px() / (depth - r) + 2.0;
      const double cx = view == 0 ? im.x_px : im.xm_px, cy = view == 0 ? im.y_px : im.ym_px;
      const int x0 = std::max(0, static_cast<int>(std::floor(cx - rpx)));
      const int x1 = std::min(W, static_cast<int>(std::ceil(cx + rpx)) + 1);
      const int y0 = std::max(0, static_cast<int>(std::floor(cy - rpx)));
      const int y1 = std::min(H, static_cast<int>(std::ceil(cy + rpx)) + 1);
      for (int y = y0; y < y1; ++y) {
        for (int x = x0; x < x1; ++x) {
          const int corners = inside(x, y) + inside(x + 1, y) + inside(x, y + 1) + inside(x + 1, y + 1);
          double c = corners == 4 ? 1.0 : 0.0;
          // a convex marker of > 10 px cannot cover more than ~2 % of a pixel without
          // covering one of its corners: those pixels stay background
          if (corners > 0 && corners < 4) {
            int hits = 0;
            for (int j = 0; j < ns; ++j) {
              for (int i = 0; i < ns; ++i) hits += inside(x + (i + 0.5) / ns, y + (j + 0.5) / ns);
            }
            c = static_cast<double>(hits) / (ns * ns);
          }
          if (c > 0) {
            out.at(x, y) = grey(o_.background_grey + c * (o_.marker_grey - o_.background_grey) + noise());
          }
        }
      }
    }
  }
}

void FrameRenderer::render_curvatures(std::span<const double> curvature_per_m, GreyImage& out) {
  const std::array<Vec3, kMarkers> P = marker_positions(g_, curvature_per_m);
  render(P, out);
}

}  // namespace smactl::runtime::camera
