// Time per frame of the frame's camera measurement (thesis §5.5.1; its loop ran at 50 Hz, 20 ms
// per frame): tracking the 16 search windows vs scanning the whole 512 x 512 image, and the
// reconstruction 5.37-5.40. The image is rendered once, outside the timing (noise 2 grey).
#include <smactl/runtime/camera/detect.hpp>
#include <smactl/runtime/camera/render.hpp>

#include <benchmark/benchmark.h>

namespace cam = smactl::runtime::camera;

namespace {

struct Scene {
  cam::CameraGeometry g;  // the thesis's geometry (defaults = examples/rigs/frame.yaml)
  cam::GreyImage img;
  Scene() {
    cam::FrameRenderer r(g, cam::RenderOptions{});
    const std::array<double, 4> psi = {0.2, -0.2, 0.2, -0.2};  // a saddle of Table 5.10
    r.render_curvatures(psi, img);
  }
};

const Scene& scene() {
  static const Scene s;
  return s;
}

void BM_TrackWindows(benchmark::State& st) {
  cam::MarkerDetector d(scene().g, {});
  if (d.scan(scene().img) != cam::DetectStatus::ok) st.SkipWithError("scan failed");
  for (auto _ : st) benchmark::DoNotOptimize(d.track(scene().img));
}
BENCHMARK(BM_TrackWindows)->Unit(benchmark::kMicrosecond);

void BM_FullScan(benchmark::State& st) {
  cam::MarkerDetector d(scene().g, {});
  for (auto _ : st) benchmark::DoNotOptimize(d.scan(scene().img));
}
BENCHMARK(BM_FullScan)->Unit(benchmark::kMicrosecond);

void BM_Reconstruct(benchmark::State& st) {
  cam::MarkerDetector d(scene().g, {});
  if (d.scan(scene().img) != cam::DetectStatus::ok) st.SkipWithError("scan failed");
  std::array<cam::Vec3, 8> P{};
  std::array<double, 8> w{};
  std::array<double, 4> psi{};
  for (auto _ : st) {
    for (int m = 0; m < 8; ++m) P[m] = cam::reconstruct(scene().g, d.marker_images(m));  // 5.38
    cam::frame_shape(scene().g, P, w, psi);  // 5.39-5.40
    benchmark::DoNotOptimize(psi);
  }
}
BENCHMARK(BM_Reconstruct)->Unit(benchmark::kMicrosecond);

void BM_TrackAndReconstruct(benchmark::State& st) {
  cam::MarkerDetector d(scene().g, {});
  if (d.scan(scene().img) != cam::DetectStatus::ok) st.SkipWithError("scan failed");
  std::array<cam::Vec3, 8> P{};
  std::array<double, 8> w{};
  std::array<double, 4> psi{};
  for (auto _ : st) {
    benchmark::DoNotOptimize(d.track(scene().img));
    for (int m = 0; m < 8; ++m) P[m] = cam::reconstruct(scene().g, d.marker_images(m));
    cam::frame_shape(scene().g, P, w, psi);
    benchmark::DoNotOptimize(psi);
  }
}
BENCHMARK(BM_TrackAndReconstruct)->Unit(benchmark::kMicrosecond);

void BM_Render(benchmark::State& st) {
  cam::FrameRenderer r(scene().g, cam::RenderOptions{});
  cam::GreyImage img;
  const std::array<double, 4> psi = {0.2, -0.2, 0.2, -0.2};
  for (auto _ : st) {
    r.render_curvatures(psi, img);
    benchmark::DoNotOptimize(img.pixels.data());
  }
}
BENCHMARK(BM_Render)->Unit(benchmark::kMicrosecond);

}  // namespace
