// Camera shape measurement of the frame (runtime/camera, thesis §5.5.1): geometry 5.36-5.40,
// image files, marker detection 5.35, the sensor object and calibration. Accuracy against
// §5.5.2 and the closed loop are in test_camera_accuracy.cpp.
#include <smactl/models/rig.hpp>
#include <smactl/runtime/camera/calibrate.hpp>
#include <smactl/runtime/camera/from_rig.hpp>
#include <smactl/runtime/camera/sensor.hpp>

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <new>
#include <random>
#include <sstream>

#include <unistd.h>

// Counts heap allocations of this test program (the zero-allocation tests read it).
namespace {
std::atomic<long> g_allocations{0};
}
void* operator new(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
// GCC sees the free() of a pointer from the (replaced) operator new as a mismatch: it is not.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
#pragma GCC diagnostic pop

namespace cam = smactl::runtime::camera;
namespace fs = std::filesystem;

namespace {

cam::CameraGeometry thesis_geometry() {
  return cam::camera_geometry(smactl::models::resolve_rig("frame"));
}

fs::path scratch_root() { return fs::temp_directory_path() / ("smactl_camera_" + std::to_string(::getpid())); }

fs::path fresh_dir(const std::string& name) {
  const fs::path d = scratch_root() / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

/// Removes this process's scratch directory when its tests end (ctest runs each test as a process).
class ScratchCleanup final : public ::testing::Environment {
 public:
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(scratch_root(), ec);
  }
};
[[maybe_unused]] ::testing::Environment* const g_scratch_cleanup = ::testing::AddGlobalTestEnvironment(new ScratchCleanup);

#define EXPECT_CONTAINS(haystack, needle) \
  EXPECT_NE(std::string(haystack).find(needle), std::string::npos) << "text: " << (haystack)

}  // namespace

TEST(CameraGeometry, RigFileHasTheThesisValues) {
  const cam::CameraGeometry g = thesis_geometry();
  // §5.5.1 and 5.41 as printed: S 1730 mm, B 50 mm, 11 um pixels, 7 mm markers, 45 deg, L 105 mm
  EXPECT_DOUBLE_EQ(g.distance_S_m, 1.730);
  EXPECT_DOUBLE_EQ(g.lens_to_ccd_B_m, 0.050);
  EXPECT_DOUBLE_EQ(g.pixel_size_m, 11e-6);
  EXPECT_EQ(g.width_px, 512);
  EXPECT_EQ(g.height_px, 512);
  EXPECT_DOUBLE_EQ(g.marker_diameter_m, 7e-3);
  EXPECT_NEAR(g.frame_angle_rad, M_PI / 4, 1e-12);
  EXPECT_DOUBLE_EQ(g.side_m, 0.105);
}

TEST(CameraGeometry, ProjectionAndLeastSquaresRoundTrip) {
  // 5.37 is exact for exact image coordinates: 5.38 returns P to rounding (1e-12 m)
  const cam::CameraGeometry g = thesis_geometry();
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-0.01, 0.01);
  for (int k = 0; k < 50; ++k) {
    const cam::Vec3 P = cam::frame_point(g, 0.05 + 5 * u(rng), 5 * u(rng), u(rng));
    const cam::Vec3 Q = cam::reconstruct(g, cam::project(g, P));
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(Q[i], P[i], 1e-12);
  }
}

TEST(CameraGeometry, ProjectionIs536) {
  const cam::CameraGeometry g = thesis_geometry();
  const cam::Vec3 P = {0.04, 0.03, 0.02};
  const cam::MarkerImages im = cam::project(g, P);
  const double S = 1.730, B = 0.050, dp = 11e-6;
  EXPECT_NEAR(im.x_px, 256 + B * 0.03 / (S - 0.04) / dp, 1e-9);
  EXPECT_NEAR(im.y_px, 256 - B * 0.02 / (S - 0.04) / dp, 1e-9);
  EXPECT_NEAR(im.xm_px, 256 - B * 0.04 / (S + 0.03) / dp, 1e-9);
  EXPECT_NEAR(im.ym_px, 256 - B * 0.02 / (S + 0.03) / dp, 1e-9);
  // 5.39 at 45 degrees
  EXPECT_NEAR(cam::out_of_plane_m(g, P), (0.04 - 0.03) / std::sqrt(2.0), 1e-15);
}

TEST(CameraGeometry, CurvatureFromParabolaIs540) {
  // w = Psi x^2 / 2 sampled at 0, L/2, L: 5.40 returns Psi exactly (a second difference)
  const double L = 0.105, psi = 0.2;
  const auto w = [&](double x) { return 0.5 * psi * x * x + 0.003 * x - 0.001; };  // + rigid tilt
  EXPECT_NEAR(cam::beam_curvature_per_m(w(0), w(L / 2), w(L), L), psi, 1e-12);
}

TEST(CameraGeometry, MarkerPositionsInvert539And540) {
  const cam::CameraGeometry g = thesis_geometry();
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-0.3, 0.3);
  for (int k = 0; k < 20; ++k) {
    const std::array<double, 4> psi = {u(rng), u(rng), u(rng), u(rng)};
    const auto P = cam::marker_positions(g, psi);
    std::array<double, 8> w{};
    std::array<double, 4> back{};
    cam::frame_shape(g, P, w, back);
    for (int b = 0; b < 4; ++b) EXPECT_NEAR(back[b], psi[b], 1e-10) << "beam " << b + 1;
    EXPECT_NEAR(w[0], 0, 1e-15) << "the clamped corner does not move";
  }
  // a sphere of Table 5.10 is compatible: corner 5 lies (Psi1 + Psi2) L^2 / 2 out of plane
  const std::array<double, 4> sphere = {0.2, 0.2, 0.2, 0.2};
  const auto w = cam::marker_deflections_m(g, sphere);
  EXPECT_NEAR(w[4], 0.2 * 0.105 * 0.105, 1e-15);
  EXPECT_NEAR(w[2], 0.1 * 0.105 * 0.105, 1e-15);
  EXPECT_NEAR(w[1], 0.2 * 0.105 * 0.105 / 8, 1e-15);  // centre of beam 1: Psi (L/2)^2 / 2
}

TEST(CameraGeometry, DiscretisationErrorIs541) {
  // §5.5.2: sigma_u = 0.55 um; S/B sigma_u = 19 um (P1, P2), S/(sqrt 2 B) sigma_u = 14 um (P3).
  // Tolerance: half a unit of the thesis's last printed digit.
  const cam::CameraGeometry g = thesis_geometry();
  const double s = cam::discretisation_sigma_m(g);
  EXPECT_NEAR(s, 0.55e-6, 0.005e-6);
  EXPECT_NEAR(g.distance_S_m / g.lens_to_ccd_B_m * s, 19e-6, 0.5e-6);
  EXPECT_NEAR(g.distance_S_m / (std::sqrt(2.0) * g.lens_to_ccd_B_m) * s, 13.4e-6, 0.5e-6);
}

TEST(CameraGeometry, BadGeometryNamesTheValue) {
  cam::CameraGeometry g = thesis_geometry();
  g.distance_S_m = 0.3;
  try {
    g.validate();
    FAIL() << "no error";
  } catch (const cam::CameraError& e) {
    EXPECT_CONTAINS(e.what(), "distance_S_m = 0.3");
  }
  g = thesis_geometry();
  g.frame_offset_m = 0.08;  // pushes the far markers out of the 512 px image
  try {
    g.validate();
    FAIL() << "no error";
  } catch (const cam::CameraError& e) {
    EXPECT_CONTAINS(e.what(), "outside the image width 512");
  }
}

TEST(CameraRigFile, CameraSectionErrorsNameFileLineKey) {
  std::ifstream in(std::string(SMACTL_SOURCE_DIR) + "/examples/rigs/frame.yaml");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  const auto with = [&](const std::string& from, const std::string& to) {
    std::string t = text;
    const auto at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return t.replace(at, from.size(), to);
  };
  try {
    smactl::models::parse_rig(with("frame_angle_deg: 45", "frame_angle_deg: 95"), "f.yaml");
    FAIL() << "no error";
  } catch (const smactl::models::RigError& e) {
    EXPECT_CONTAINS(e.what(), "f.yaml:");
    EXPECT_CONTAINS(e.what(), "camera.frame_angle_deg");
    EXPECT_CONTAINS(e.what(), "95");
  }
  try {
    smactl::models::parse_rig(with("threshold_grey: 127", "threshold_grey: 127\n  focus_mm: 3"), "f.yaml");
    FAIL() << "no error";
  } catch (const smactl::models::RigError& e) {
    EXPECT_CONTAINS(e.what(), "focus_mm");
  }
  // no camera section: a frame rig without a camera, and camera_geometry says so
  std::string none = text;
  const auto from = none.find("\ncamera:") + 1;
  none.erase(from, none.find("\nassumptions:") + 1 - from);
  const auto rig = smactl::models::parse_rig(none, "f.yaml");
  EXPECT_FALSE(rig.camera.has_value());
  EXPECT_THROW(cam::camera_geometry(rig), cam::CameraError);
  EXPECT_THROW(cam::camera_geometry(smactl::models::resolve_rig("beam")), cam::CameraError);
}

TEST(CameraImage, PgmBinaryRoundTripKeepsTime) {
  const fs::path d = fresh_dir("pgm");
  cam::GreyImage img(7, 3);
  for (std::size_t i = 0; i < img.pixels.size(); ++i) img.pixels[i] = static_cast<std::uint8_t>(i * 11);
  img.time_s = 1.25;
  cam::write_pgm((d / "a.pgm").string(), img);
  const cam::GreyImage back = cam::read_image((d / "a.pgm").string());
  EXPECT_EQ(back.width, 7);
  EXPECT_EQ(back.height, 3);
  EXPECT_EQ(back.pixels, img.pixels);
  EXPECT_DOUBLE_EQ(back.time_s, 1.25);
}

TEST(CameraImage, PgmAsciiWithCommentsAndMaxval) {
  const std::string t = "P2\n# a comment\n3 2\n# time_s: 0.5\n15\n0 15 7\n1 2 3\n";
  cam::GreyImage img;
  cam::parse_pgm(reinterpret_cast<const std::uint8_t*>(t.data()), t.size(), "x.pgm", img);
  ASSERT_EQ(img.pixels.size(), 6u);
  EXPECT_EQ(img.pixels[1], 255);  // 15 of 15
  EXPECT_EQ(img.pixels[2], (7 * 255 + 7) / 15);
  EXPECT_DOUBLE_EQ(img.time_s, 0.5);
}

TEST(CameraImage, PgmErrorsSayWhat) {
  cam::GreyImage img;
  const auto err = [&](const std::string& t) {
    try {
      cam::parse_pgm(reinterpret_cast<const std::uint8_t*>(t.data()), t.size(), "bad.pgm", img);
    } catch (const cam::CameraError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_CONTAINS(err("P6\n1 1\n255\nabc"), "expected the magic 'P5' or 'P2'");
  EXPECT_CONTAINS(err("P5\n4 4\n255\nabc"), "truncated");
  EXPECT_CONTAINS(err("P5\n4 4\n65535\n"), "maxval 65535 is outside [1, 255] (8-bit grey images only)");
  EXPECT_CONTAINS(err("P5\nx 4\n255\n"), "expected the width");
  EXPECT_CONTAINS(err("P2\n2 1\n255\n3 300\n"), "pixel value 300 is outside [0, 255]");
  EXPECT_CONTAINS(err("P5\n2 1\n255\n"), "needs 2 pixel bytes, the file has 0");
}

TEST(CameraImage, PngRoundTrip) {
  if (!cam::png_supported()) GTEST_SKIP() << "built without libpng";
  const fs::path d = fresh_dir("png");
  cam::GreyImage img(5, 4);
  for (std::size_t i = 0; i < img.pixels.size(); ++i) img.pixels[i] = static_cast<std::uint8_t>(255 - i * 9);
  cam::write_png((d / "a.png").string(), img);
  const cam::GreyImage back = cam::read_image((d / "a.png").string());
  EXPECT_EQ(back.width, 5);
  EXPECT_EQ(back.pixels, img.pixels);
}

TEST(CameraDetect, WindowCentreOfARectangleIsItsMiddle) {
  // 5.35 with pixel edges: pixels 10..14 x 20..22 span [10, 15) x [20, 23)
  cam::GreyImage img(40, 40, 0);
  for (int y = 20; y <= 22; ++y) for (int x = 10; x <= 14; ++x) img.at(x, y) = 200;
  cam::WindowCentre c;
  ASSERT_TRUE(cam::window_centre(img.pixels.data(), 40, 0, 0, 40, 40, 127, c));
  EXPECT_DOUBLE_EQ(c.x_px, 12.5);
  EXPECT_DOUBLE_EQ(c.y_px, 21.5);
  EXPECT_EQ(c.area_px, 15);
  EXPECT_FALSE(c.touches);
  ASSERT_TRUE(cam::window_centre(img.pixels.data(), 40, 12, 0, 40, 40, 127, c));
  EXPECT_TRUE(c.touches);
}

TEST(CameraDetect, ScanFindsAllSixteenNearTheirProjections) {
  const cam::CameraGeometry g = thesis_geometry();
  cam::RenderOptions ro;
  ro.noise_grey = 0;
  cam::FrameRenderer r(g, ro);
  const std::array<double, 4> psi = {0.2, -0.1, 0.15, 0.05};
  cam::GreyImage img;
  r.render_curvatures(psi, img);
  cam::MarkerDetector det(g, {});
  ASSERT_EQ(det.scan(img), cam::DetectStatus::ok) << det.failure();
  EXPECT_EQ(det.blobs_found(), 16);
  // Peters' discretisation sigma is 0.05 px (5.41 / d_p): every centre within 0.25 px (5 sigma)
  const auto P = cam::marker_positions(g, psi);
  for (int m = 0; m < 8; ++m) {
    const cam::MarkerImages want = cam::project(g, P[m]), got = det.marker_images(m);
    EXPECT_NEAR(got.x_px, want.x_px, 0.25) << "marker " << m + 1;
    EXPECT_NEAR(got.y_px, want.y_px, 0.25) << "marker " << m + 1;
    EXPECT_NEAR(got.xm_px, want.xm_px, 0.25) << "marker " << m + 1;
    EXPECT_NEAR(got.ym_px, want.ym_px, 0.25) << "marker " << m + 1;
  }
}

TEST(CameraDetect, ScanOfAnEmptyImageSaysWhichMarker) {
  const cam::CameraGeometry g = thesis_geometry();
  cam::MarkerDetector det(g, {});
  cam::GreyImage img(512, 512, 30);
  EXPECT_EQ(det.scan(img), cam::DetectStatus::not_found);
  EXPECT_CONTAINS(det.failure(), "found 0 blob(s)");
  EXPECT_CONTAINS(det.failure(), "marker 1's direct image");
  cam::GreyImage small(100, 100, 30);
  EXPECT_EQ(det.scan(small), cam::DetectStatus::wrong_size);
}

TEST(CameraSensor, TracksAMovingFrameAndRescansWhenLost) {
  const cam::CameraGeometry g = thesis_geometry();
  cam::RenderOptions ro;
  ro.noise_grey = 2;
  cam::SyntheticSource src(g, ro);
  cam::CameraCurvatureSensor s(g, {});
  std::array<double, 4> psi = {0, 0, 0, 0};
  src.set_shape(psi, 0);
  s.open(src);
  std::array<double, 4> meas{};
  // 0 -> 0.4 1/m in 40 frames: corner 5 moves 0.1 mm (0.3 px) per frame, well inside the window
  for (int k = 1; k <= 40; ++k) {
    psi = {0.01 * k, -0.01 * k, 0.01 * k, -0.01 * k};
    src.set_shape(psi, 0.05 * k);
    ASSERT_EQ(s.read(meas), cam::CameraStatus::ok) << "frame " << k << ": " << s.detector().failure();
    // noise and discretisation: a few 1e-2 1/m (test_camera_accuracy.cpp measures it)
    for (int b = 0; b < 4; ++b) EXPECT_NEAR(meas[b], psi[b], 0.08) << "frame " << k << " beam " << b + 1;
  }
  EXPECT_DOUBLE_EQ(s.last().time_s, 2.0);
  // Psi = 3 1/m puts corner 5 33 mm out of plane, ~60 px from where the windows and the flat
  // frame's expected images are (the scan reaches a third of the 138 px marker spacing)
  psi = {3, 3, 3, 3};
  src.set_shape(psi, 2.05);
  EXPECT_EQ(s.read(meas), cam::CameraStatus::marker_lost);
  // Psi = -1: corner 5 ~29 px from its last window (outside it), ~20 px from the flat frame's
  // image: tracking loses it, the full scan finds all 16 again
  psi = {-1, -1, -1, -1};
  src.set_shape(psi, 2.10);
  const cam::CameraStatus st2 = s.read(meas);
  EXPECT_EQ(st2, cam::CameraStatus::rescanned) << cam::to_string(st2);
  for (int b = 0; b < 4; ++b) EXPECT_NEAR(meas[b], -1.0, 0.08);
}

TEST(CameraSensor, ReadDoesNotAllocate) {
  const cam::CameraGeometry g = thesis_geometry();
  cam::SyntheticSource src(g, cam::RenderOptions{});
  cam::CameraCurvatureSensor s(g, {});
  const std::array<double, 4> psi = {0.1, 0.1, 0.1, 0.1};
  src.set_shape(psi, 0);
  s.open(src);
  std::array<double, 4> meas{};
  ASSERT_EQ(s.read(meas), cam::CameraStatus::ok);
  const long before = g_allocations.load();
  for (int k = 0; k < 10; ++k) ASSERT_EQ(s.read(meas), cam::CameraStatus::ok);
  EXPECT_EQ(g_allocations.load() - before, 0) << "allocations in 10 reads (render + track + 5.38)";

  // replay from PGM files: the directory source reads into preallocated buffers
  const fs::path d = fresh_dir("noalloc");
  cam::FrameRenderer r(g, cam::RenderOptions{});
  cam::GreyImage img;
  for (int k = 0; k < 12; ++k) {
    r.render_curvatures(psi, img);
    char name[32];
    std::snprintf(name, sizeof name, "frame_%06d.pgm", k);
    cam::write_pgm((d / name).string(), img);
  }
  cam::DirectorySource dir(d.string());
  cam::CameraCurvatureSensor s2(g, {});
  s2.open(dir);
  ASSERT_EQ(s2.read(meas), cam::CameraStatus::ok);
  const long before2 = g_allocations.load();
  for (int k = 0; k < 10; ++k) ASSERT_EQ(s2.read(meas), cam::CameraStatus::ok);
  EXPECT_EQ(g_allocations.load() - before2, 0) << "allocations in 10 replayed PGM reads";
  EXPECT_EQ(s2.read(meas), cam::CameraStatus::end_of_stream);
}

TEST(CameraSource, MissingCameraDeviceNamesIt) {
  ASSERT_FALSE(fs::exists("/dev/video0")) << "this test expects no camera on the build machine";
  try {
    cam::V4L2Source v("/dev/video0", 512, 512);
    FAIL() << "opened /dev/video0";
  } catch (const cam::CameraError& e) {
    EXPECT_CONTAINS(e.what(), "/dev/video0: cannot open the camera");
    EXPECT_CONTAINS(e.what(), "No such file or directory");
  }
  EXPECT_THROW(cam::open_source("/dev/video0", thesis_geometry()), cam::CameraError);
}

TEST(CameraSource, DirectoryErrors) {
  try {
    cam::DirectorySource d("/nonexistent/frames");
    FAIL();
  } catch (const cam::CameraError& e) {
    EXPECT_CONTAINS(e.what(), "/nonexistent/frames: not a directory");
  }
  const fs::path empty = fresh_dir("empty");
  try {
    cam::DirectorySource d(empty.string());
    FAIL();
  } catch (const cam::CameraError& e) {
    EXPECT_CONTAINS(e.what(), "no *.pgm or *.png frames");
  }
  const fs::path mixed = fresh_dir("mixed");
  cam::write_pgm((mixed / "a.pgm").string(), cam::GreyImage(512, 512, 30));
  cam::write_pgm((mixed / "b.pgm").string(), cam::GreyImage(64, 64, 30));
  cam::DirectorySource d(mixed.string());
  cam::GreyImage img(512, 512);
  EXPECT_EQ(d.next(img), cam::SourceStatus::ok);
  EXPECT_EQ(d.next(img), cam::SourceStatus::error);
  EXPECT_CONTAINS(d.error(), "b.pgm: frame is 64 x 64");
  // a blank first frame: open() says what the scan missed
  cam::CameraCurvatureSensor s(thesis_geometry(), {});
  cam::DirectorySource d2(mixed.string());
  try {
    s.open(d2);
    FAIL();
  } catch (const cam::CameraError& e) {
    EXPECT_CONTAINS(e.what(), "first frame: full scan found 0 blob(s)");
  }
}
