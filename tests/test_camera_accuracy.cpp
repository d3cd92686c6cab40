// Accuracy of the camera shape measurement against thesis §5.5.2, and the camera sensor in a
// closed loop on the simulated frame. The renderer (render.hpp) is the truth: it knows every
// marker's position, the measurement does not.
#include <smactl/models/rig.hpp>
#include <smactl/models/virtual_rig.hpp>
#include <smactl/runtime/camera/from_rig.hpp>
#include <smactl/runtime/camera/sensor.hpp>
#include <smactl/runtime/pi.hpp>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <random>

namespace cam = smactl::runtime::camera;
namespace md = smactl::models;
namespace fs = std::filesystem;

namespace {

/// Pooled standard deviation: per-series variance about the series' own mean, averaged.
struct Pooled {
  std::vector<std::vector<double>> series;
  explicit Pooled(std::size_t n) : series(n) {}
  void add(std::size_t i, double v) { series[i].push_back(v); }
  double sigma() const {
    double var = 0;
    std::size_t dof = 0;
    for (const auto& s : series) {
      double mean = 0;
      for (double v : s) mean += v;
      mean /= static_cast<double>(s.size());
      for (double v : s) var += (v - mean) * (v - mean);
      dof += s.size() - 1;
    }
    return std::sqrt(var / static_cast<double>(dof));
  }
};

struct Spread {
  double p12_m = 0, p3_m = 0, w_m = 0, psi_per_m = 0;
};

/// Renders `frames` images of the frame with curvatures psi, each moved rigidly by a uniform
/// offset of +-jitter_m along a, b and w (0: a motionless frame), measures them with the full
/// scan + 5.35-5.40, and pools the errors against the rendered truth per marker and coordinate.
Spread measure_spread(const cam::CameraGeometry& g, const std::array<double, 4>& psi, double noise_grey,
                      double jitter_m, int frames, std::uint64_t seed) {
  cam::RenderOptions ro;
  ro.noise_grey = noise_grey;
  ro.seed = seed;
  cam::FrameRenderer r(g, ro);
  cam::MarkerDetector det(g, {});
  std::mt19937_64 rng(seed + 17);
  std::uniform_real_distribution<double> u(-jitter_m, jitter_m);
  Pooled p12(16), p3(8), w(8), curv(4);
  const auto w0 = cam::marker_deflections_m(g, psi);
  cam::GreyImage img;
  for (int f = 0; f < frames; ++f) {
    cam::CameraGeometry moved = g;
    moved.frame_offset_m += u(rng);
    moved.frame_height_m += u(rng);
    const double dw = u(rng);
    std::array<cam::Vec3, 8> P{};
    for (int m = 0; m < 8; ++m) {
      const auto ab = cam::marker_layout(g, m);
      P[m] = cam::frame_point(moved, ab[0], ab[1], w0[m] + dw);
    }
    r.render(P, img);
    EXPECT_EQ(det.scan(img), cam::DetectStatus::ok) << det.failure();
    std::array<cam::Vec3, 8> Q{};
    for (int m = 0; m < 8; ++m) Q[m] = cam::reconstruct(g, det.marker_images(m));  // 5.38
    std::array<double, 8> wq{}, wt{};
    std::array<double, 4> cq{}, ct{};
    cam::frame_shape(g, Q, wq, cq);
    cam::frame_shape(g, P, wt, ct);
    for (int m = 0; m < 8; ++m) {
      p12.add(2 * m, Q[m][0] - P[m][0]);
      p12.add(2 * m + 1, Q[m][1] - P[m][1]);
      p3.add(m, Q[m][2] - P[m][2]);
      w.add(m, wq[m] - wt[m]);
    }
    for (int b = 0; b < 4; ++b) curv.add(b, cq[b] - ct[b]);
  }
  return {p12.sigma(), p3.sigma(), w.sigma(), curv.sigma()};
}

void report(const char* what, const Spread& s) {
  std::cout << what << ": sigma P1,P2 " << s.p12_m * 1e6 << " um, P3 " << s.p3_m * 1e6 << " um, w "
            << s.w_m * 1e6 << " um, curvature " << s.psi_per_m << " 1/m\n";
  ::testing::Test::RecordProperty(std::string(what) + "_P12_um", std::to_string(s.p12_m * 1e6));
  ::testing::Test::RecordProperty(std::string(what) + "_P3_um", std::to_string(s.p3_m * 1e6));
  ::testing::Test::RecordProperty(std::string(what) + "_curvature_per_m", std::to_string(s.psi_per_m));
}

const cam::CameraGeometry& geometry() {
  static const cam::CameraGeometry g = cam::camera_geometry(md::resolve_rig("frame"));
  return g;
}

}  // namespace

// §5.5.2's figures are the discretisation error (5.41, Peters 1987): "when a perfect white
// marker on a black background is scanned", i.e. no grey-level noise, the marker at a random
// sub-pixel position. So: noise-free renders, the frame moved rigidly by +-1 mm (several
// pixels) between frames, 120 frames x 8 markers.
// Thesis: 19 um in P1, P2 and w; 14 um (13.4 before rounding) in P3 (asserted in the next test,
// against the propagation that explains why it comes out at 17.4 um). For the curvature the
// thesis prints 1.7e-4 1/m, but its own 5.40 with independent 19 um errors in w gives
// 4 sqrt(6) 19 um / L^2 = 1.69e-2 1/m: the mantissa matches, the exponent does not (a misprint or
// an OCR loss); we assert the value 5.40 gives and leave the printed one in this comment.
// Tolerance 25 %: 5.41 is Peters' estimate for a circular marker image of diameter B d_m / S
// seen head-on, ours are ellipses (the frame is at 45 deg to both views) at 1650-1810 mm rather
// than S; the thesis itself calls 14.5 um "good agreement" with 19/14 um. The sampling error of
// a pooled sigma from 960 (P) or 480 (psi) values is 2.3-3.2 %.
TEST(CameraAccuracy, DiscretisationErrorMatchesSection552) {
  const std::array<double, 4> sphere = {0.1, 0.1, 0.1, 0.1};
  const Spread s = measure_spread(geometry(), sphere, 0.0, 1e-3, 120, 11);
  report("discretisation", s);
  const double su = cam::discretisation_sigma_m(geometry());            // 5.41: 0.547 um
  const double SB = geometry().distance_S_m / geometry().lens_to_ccd_B_m;  // 34.6
  const double L = geometry().side_m;
  EXPECT_NEAR(s.p12_m, SB * su, 0.25 * SB * su);
  EXPECT_NEAR(s.w_m, SB * su, 0.25 * SB * su);
  const double psi_552 = 4 * std::sqrt(6.0) * SB * su / (L * L);  // 5.40: 1.69e-2 1/m
  EXPECT_NEAR(s.psi_per_m, psi_552, 0.25 * psi_552);
}

namespace {

/// d P / d(image coordinates) of the least squares 5.37-5.38 at `im`: 3 x 4, columns x, y,
/// x', y' (direct and mirror view), in metres of P per metre on the CCD. Central differences
/// of reconstruct() itself, so it is the linearisation of exactly what the measurement does.
Eigen::Matrix<double, 3, 4> reconstruction_jacobian(const cam::CameraGeometry& g,
                                                    const cam::MarkerImages& im) {
  Eigen::Matrix<double, 3, 4> J;
  const double h = 1e-4;  // px; reconstruct() is smooth, rounding is ~1e-12 px here
  for (int k = 0; k < 4; ++k) {
    cam::MarkerImages a = im, b = im;
    double* const ca[4] = {&a.x_px, &a.y_px, &a.xm_px, &a.ym_px};
    double* const cb[4] = {&b.x_px, &b.y_px, &b.xm_px, &b.ym_px};
    *ca[k] += h;
    *cb[k] -= h;
    const cam::Vec3 pa = cam::reconstruct(g, a), pb = cam::reconstruct(g, b);
    for (int i = 0; i < 3; ++i) J(i, k) = (pa[i] - pb[i]) / (2 * h * g.pixel_size_m);
  }
  return J;
}

/// Extents on the CCD (m) of marker disc P's images across x and y: {x, y, x', y'} of both
/// views, from 3600 points of its rim (a disc of d_m in the frame plane, as the renderer draws).
std::array<double, 4> image_extents_m(const cam::CameraGeometry& g, const cam::Vec3& P) {
  const double c = std::cos(g.frame_angle_rad), s = std::sin(g.frame_angle_rad),
               r = 0.5 * g.marker_diameter_m;
  std::array<double, 4> lo, hi;
  lo.fill(1e300);
  hi.fill(-1e300);
  for (int k = 0; k < 3600; ++k) {
    const double ph = 2 * M_PI * k / 3600;
    const cam::MarkerImages im = cam::project(
        g, {P[0] + r * std::cos(ph) * c, P[1] + r * std::cos(ph) * s, P[2] + r * std::sin(ph)});
    const double v[4] = {im.x_px, im.y_px, im.xm_px, im.ym_px};
    for (int i = 0; i < 4; ++i) {
      lo[i] = std::min(lo[i], v[i]);
      hi[i] = std::max(hi[i], v[i]);
    }
  }
  std::array<double, 4> e;
  for (int i = 0; i < 4; ++i) e[i] = (hi[i] - lo[i]) * g.pixel_size_m;
  return e;
}

/// Peters' discretisation error of one centre coordinate of 5.35 (m on the CCD) when the
/// marker image extends `across_m` across the pixel lines that coordinate averages over:
/// sqrt(d_p^3 / (22 across)), which is 5.41 for a head-on circle (across = B d_m / S).
double peters_sigma_m(const cam::CameraGeometry& g, double across_m) {
  return std::sqrt(std::pow(g.pixel_size_m, 3) / (22.0 * across_m));
}

struct Propagated {
  double p12_m = 0, p3_m = 0;  ///< rms over the markers of the linearised sigma (5.38)
};

/// Image-coordinate errors, independent, of sigma sig(m) = {x, y, x', y'} (m on the CCD),
/// through the Jacobian of 5.37-5.38 at each marker of the shape psi; pooled like Pooled.
template <class Sigma>
Propagated propagate(const cam::CameraGeometry& g, const std::array<double, 4>& psi, Sigma&& sig) {
  const auto P = cam::marker_positions(g, psi);
  double v12 = 0, v3 = 0;
  for (int m = 0; m < cam::kMarkers; ++m) {
    const auto J = reconstruction_jacobian(g, cam::project(g, P[m]));
    const std::array<double, 4> s = sig(P[m]);
    const Eigen::Vector4d var(s[0] * s[0], s[1] * s[1], s[2] * s[2], s[3] * s[3]);
    const Eigen::Matrix3d C = J * var.asDiagonal() * J.transpose();
    v12 += C(0, 0) + C(1, 1);
    v3 += C(2, 2);
  }
  return {std::sqrt(v12 / (2 * cam::kMarkers)), std::sqrt(v3 / cam::kMarkers)};
}

}  // namespace

// Why P3 is not §5.5.2's 14 um. The thesis: "For large values of S/B (~34.6), the standard
// deviation for P_m1, P_m2 is approximately S/B sigma_u, while for P_m3 it is S/(sqrt2 B)
// sigma_u" = 18.9 and 13.4 um with sigma_u = 0.547 um (5.41). Measured on our renders (same run
// as DiscretisationErrorMatchesSection552): P1, P2 20.4 um, P3 17.4 um (+30 % on 13.4).
// (1) The thesis's propagation step holds for this geometry: the exact linearisation of our
//     5.36-5.38 (frame at 45 deg, markers 1650-1810 mm from the lenses, unweighted 4 x 3 least
//     squares) with an isotropic 0.547 um gives 18.9 and 13.39 um. Asserted within 2 %: the
//     neglected terms are of order P/S ~ 5 % per marker (P1 19.0-19.8, P2 18.0-18.8 um) and
//     cancel in the pool; 0.1 % is left.
// (2) What does not hold is one sigma_u for both image coordinates. 5.41 is Peters' figure for
//     a head-on circle; a 5.35 centre coordinate averages over the pixel lines across the image,
//     so its error goes with the extent across them: sigma_x ~ 1/sqrt(extent in y), sigma_y ~
//     1/sqrt(extent in x) (peters_sigma_m; CameraAccuracy.CentreErrorFollows541AcrossTheLines
//     checks this on plain discs and ellipses). The frame stands at 45 deg to both views, so the
//     marker images are only ~0.71 as wide (x: 12-14 px) as they are high (y: 18-19 px): sigma_y =
//     0.62-0.68 um instead of 0.547, and P3, which comes from y and y' alone, rises to 15.96 um
//     (P1, P2, from x and x', stay at 18.9). This is what the thesis's own 5.41 predicts for its
//     own 45 deg set-up; its 14 um uses the head-on value for both coordinates.
// (3) Asserted: measured P3 against that propagation, 25 % (the tolerance of the other §5.5.2
//     comparisons; the pooled sigma's sampling error is 3.2 %). The remaining +9 % is about the
//     excess P1, P2 show over 5.41 (+8 %): for one fixed marker image size the discretisation
//     error departs from Peters' size-averaged formula (-13 % to +31 % in four sizes tried:
//     lattice effects; the 16 images here come in six sizes, three per view, and their own
//     sigmas range 0.38-0.81 um), plus +3 % from the y and y' errors being correlated when the
//     frame moves rigidly (both views see the same P3 shift).
// Numbers: thesis (approximation) 13.4 um; exact propagation of the thesis's isotropic sigma_u
// 13.39 um; exact propagation of 5.41 per image direction 15.96 um; measured 17.4 um.
TEST(CameraAccuracy, DiscretisationErrorP3MatchesSection552PropagatedPerImageDirection) {
  const cam::CameraGeometry& g = geometry();
  const std::array<double, 4> sphere = {0.1, 0.1, 0.1, 0.1};
  const double su = cam::discretisation_sigma_m(g);  // 5.41: 0.547 um
  const double SB = g.distance_S_m / g.lens_to_ccd_B_m;
  const Propagated iso = propagate(g, sphere, [&](const cam::Vec3&) {
    return std::array<double, 4>{su, su, su, su};
  });
  const Propagated dir = propagate(g, sphere, [&](const cam::Vec3& P) {
    const auto e = image_extents_m(g, P);  // x, y, x', y'
    return std::array<double, 4>{peters_sigma_m(g, e[1]), peters_sigma_m(g, e[0]),
                                 peters_sigma_m(g, e[3]), peters_sigma_m(g, e[2])};
  });
  const Spread s = measure_spread(g, sphere, 0.0, 1e-3, 120, 11);
  std::cout << "P3: thesis S/(sqrt2 B) sigma_u " << SB * su / std::sqrt(2.0) * 1e6
            << " um; exact propagation, isotropic sigma_u " << iso.p3_m * 1e6
            << " um; per image direction " << dir.p3_m * 1e6 << " um; measured " << s.p3_m * 1e6
            << " um (P1,P2: " << SB * su * 1e6 << ", " << iso.p12_m * 1e6 << ", " << dir.p12_m * 1e6
            << ", " << s.p12_m * 1e6 << " um)\n";
  ::testing::Test::RecordProperty("P3_thesis_um", std::to_string(SB * su / std::sqrt(2.0) * 1e6));
  ::testing::Test::RecordProperty("P3_propagated_isotropic_um", std::to_string(iso.p3_m * 1e6));
  ::testing::Test::RecordProperty("P3_propagated_per_direction_um", std::to_string(dir.p3_m * 1e6));
  ::testing::Test::RecordProperty("P3_measured_um", std::to_string(s.p3_m * 1e6));
  EXPECT_NEAR(iso.p12_m, SB * su, 0.02 * SB * su);                                   // (1)
  EXPECT_NEAR(iso.p3_m, SB * su / std::sqrt(2.0), 0.02 * SB * su / std::sqrt(2.0));  // (1)
  EXPECT_NEAR(s.p3_m, dir.p3_m, 0.25 * dir.p3_m);                                    // (3)
  EXPECT_NEAR(s.p12_m, dir.p12_m, 0.25 * dir.p12_m);
}

// The premise of (2) above, on the 5.35 centre alone: a marker image rendered as a perfect
// white ellipse on black (pixel = marker when its centre lies inside: the thresholded image of
// 5.41), x extent sx D, y extent D, D uniform in 16-22 px (Peters' formula is an average over
// sizes: for one size the error swings by +-30 %), 20000 random sub-pixel positions. Peters:
// sigma_x = sqrt(1/(22 D_y)), sigma_y = sqrt(1/(22 D_x)) px. Tolerance 10 % (chosen before the
// run; sampling error 0.5 %, Peters' derivation treats the line ends as independent). Measured:
// head-on circle x 1.01, y 1.01 of Peters (so 5.35 here is 5.41's estimator); ellipse at
// 45 deg (sx = 0.71) x 1.06, y 1.01: y's error is 1.13 x x's.
TEST(CameraAccuracy, CentreErrorFollows541AcrossTheLines) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u01(0, 1);
  constexpr int W = 40;
  std::vector<std::uint8_t> px(W * W);
  for (double sx : {1.0, std::cos(M_PI / 4)}) {
    const int n = 20000;
    double ex = 0, ex2 = 0, ey = 0, ey2 = 0, peters_x = 0, peters_y = 0;
    for (int k = 0; k < n; ++k) {
      const double D = 16 + 6 * u01(rng), cx = 20 + u01(rng), cy = 20 + u01(rng);
      const double rx = 0.5 * D * sx, ry = 0.5 * D;
      peters_x += 1 / (22 * D);       // variance, px^2: across x's lines is the y extent D
      peters_y += 1 / (22 * D * sx);  // across y's lines is the x extent sx D
      for (int y = 0; y < W; ++y) {
        for (int x = 0; x < W; ++x) {
          const double X = (x + 0.5 - cx) / rx, Y = (y + 0.5 - cy) / ry;
          px[y * W + x] = X * X + Y * Y <= 1 ? 255 : 0;
        }
      }
      cam::WindowCentre c;
      ASSERT_TRUE(cam::window_centre(px.data(), W, 0, 0, W, W, 127, c));  // 5.35
      ex += c.x_px - cx;
      ex2 += (c.x_px - cx) * (c.x_px - cx);
      ey += c.y_px - cy;
      ey2 += (c.y_px - cy) * (c.y_px - cy);
    }
    const double sxm = std::sqrt(ex2 / n - ex * ex / n / n),
                 sym = std::sqrt(ey2 / n - ey * ey / n / n);
    const double psx = std::sqrt(peters_x / n), psy = std::sqrt(peters_y / n);
    std::cout << "ellipse x/y " << sx << ": sigma_x " << sxm << " px (Peters " << psx
              << "), sigma_y " << sym << " px (Peters " << psy << ")\n";
    EXPECT_NEAR(sxm, psx, 0.10 * psx) << "x extent " << sx;
    EXPECT_NEAR(sym, psy, 0.10 * psy) << "x extent " << sx;
  }
}

// The thesis's other figure: a motionless marker scanned 50 times, sigma 14.5 um: the effect of
// the boundary pixels' grey values crossing the threshold at random (light, CCD charge). The
// thesis gives no grey-level noise, so the renderer's is a documented choice, not a fit
// (docs/camera.md): marker 220, background 30 (a white marker on black, contrast 190 of 255),
// noise sigma 2 grey levels, about what a 1990s CCD camera (S/N ~ 48 dB: 1 level) and an 8-bit
// frame grabber (0.3 level) give with some light flicker. Here we only record what it gives for
// a motionless frame: the assertion is against the thesis's 14.5 um with the 25 % above, and is
// DISABLED because with this noise level the result comes out several times smaller (see
// docs/camera.md: pixel-exact rendering has few boundary pixels near the threshold); a noise
// level chosen to reach 14.5 um would be a fit.
TEST(CameraAccuracy, DISABLED_MotionlessFrameNoiseMatchesThe50Scans) {
  const std::array<double, 4> sphere = {0.1, 0.1, 0.1, 0.1};
  const Spread s = measure_spread(geometry(), sphere, 2.0, 0.0, 60, 12);
  report("motionless_noise2", s);
  EXPECT_NEAR(s.p12_m, 14.5e-6, 0.25 * 14.5e-6);
}

// What can be asserted about the noise-only spread without a thesis figure for the noise: the
// threshold-flip model. A boundary pixel flips when its noise-free grey lies within about one
// noise sigma of the threshold; the number of such pixels, hence the centre's variance, grows
// in proportion to sigma while sigma << contrast (190), so the spread grows as sqrt(sigma):
// noise 8 instead of 2 doubles it. Tolerance 25 %: the sampling error of each pooled sigma
// (480 values) is 3.2 %, and the model holds only to first order.
TEST(CameraAccuracy, MotionlessFrameNoiseFollowsTheThresholdFlipModel) {
  const std::array<double, 4> sphere = {0.1, 0.1, 0.1, 0.1};
  const Spread s2 = measure_spread(geometry(), sphere, 2.0, 0.0, 60, 12);
  const Spread s8 = measure_spread(geometry(), sphere, 8.0, 0.0, 60, 13);
  report("motionless_noise2", s2);
  report("motionless_noise8", s8);
  EXPECT_NEAR(s8.p12_m / s2.p12_m, 2.0, 0.5);
  EXPECT_NEAR(s8.p3_m / s2.p3_m, 2.0, 0.5);
}

namespace {

/// A closed loop of PI feedback alone (thesis §5.6, Table 5.11 gains from the rig file) on the
/// simulated frame, for a sphere of Table 5.10 with a sinusoid: amplitude 0.2 1/m, period 8 s.
/// `measure(k, truth, out)` returns the feedback signal of tick k.
struct LoopRun {
  std::vector<std::array<double, 4>> current_A, measured, truth, reference;
  double rms_error_per_m = 0;  ///< true curvature vs reference, all beams and ticks
};

template <class Measure>
LoopRun run_loop(int ticks, Measure&& measure) {
  const md::Rig rig = md::resolve_rig("frame");
  md::VirtualRig vr(rig);
  std::vector<smactl::runtime::PiController> pi;
  for (std::size_t c = 0; c < vr.channels().size(); ++c) {
    smactl::runtime::PiConfig p;  // as runtime::pi_configs
    p.kp = rig.pi[c].kp;
    p.ti_s = rig.pi[c].ti_s;
    p.output_sign = vr.channels()[c].output_sign;
    p.u_max_A2 = rig.limits.max_current_A * rig.limits.max_current_A;
    p.u_min_A2 = -p.u_max_A2;
    p.dt_s = vr.sample_period_s();
    pi.emplace_back(p);
  }
  LoopRun out;
  double se = 0;
  std::array<double, 4> truth{}, meas{}, cur{};
  for (int k = 0; k < ticks; ++k) {
    const double t = k * vr.sample_period_s();
    vr.plant().outputs_si(truth);
    measure(k, t, truth, meas);
    const double ref = 0.2 * std::sin(2 * M_PI * t / 8.0);
    for (int b = 0; b < 4; ++b) {
      cur[b] = smactl::runtime::current_from_input(pi[b].update(ref, meas[b], 0.0));  // 3.6, 3.15
      se += (truth[b] - ref) * (truth[b] - ref);
    }
    out.current_A.push_back(cur);
    out.measured.push_back(meas);
    out.truth.push_back(truth);
    out.reference.push_back({ref, ref, ref, ref});
    vr.apply(cur, vr.sample_period_s());
  }
  out.rms_error_per_m = std::sqrt(se / (4.0 * ticks));
  return out;
}

}  // namespace

// What this shows: the camera pipeline (render of the plant's true shape with noise -> tracking
// windows -> 5.35 -> 5.38 -> 5.39-5.40) can stand in for the curvature sensor of a PI loop on
// the simulated frame: its measurement error per tick is the discretisation + noise error of
// §5.5.2, and the loop tracks about as well as with a perfect sensor. Then the frames it saw are
// written to a directory and replayed: a loop on a fresh simulated rig fed from the replayed
// directory (not from the plant) gives bit-identical currents, so the directory source is a
// drop-in for the live camera. What it does not show: a replay cannot react to a different
// plant (the images are fixed), the renderer is not a real camera, and timing is not tested.
TEST(CameraClosedLoop, CameraFeedbackTracksAndReplayReproducesTheRun) {
  const int ticks = 120;  // 6 s at the rig's 20 Hz: three quarters of a period
  const LoopRun ideal = run_loop(ticks, [](int, double, const std::array<double, 4>& truth,
                                           std::array<double, 4>& meas) { meas = truth; });

  const fs::path dir = fs::temp_directory_path() / ("smactl_camera_loop_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  cam::RenderOptions ro;  // noise 2 grey levels, as in the accuracy tests
  cam::SyntheticSource camera(geometry(), ro);
  cam::CameraCurvatureSensor sensor(geometry(), {});
  bool opened = false;
  int not_ok = 0;
  const LoopRun live = run_loop(ticks, [&](int k, double t, const std::array<double, 4>& truth,
                                           std::array<double, 4>& meas) {
    camera.set_shape(truth, t);
    if (!opened) {
      sensor.open(camera);  // the first frame: full scan
      opened = true;
      meas = sensor.last().curvature_per_m;
    } else if (sensor.read(meas) != cam::CameraStatus::ok) {
      ++not_ok;
    }
    char name[32];
    std::snprintf(name, sizeof name, "frame_%06d.pgm", k);
    cam::write_pgm((dir / name).string(), sensor.frame());
  });
  EXPECT_EQ(not_ok, 0);
  double se = 0;
  for (int k = 0; k < ticks; ++k)
    for (int b = 0; b < 4; ++b) se += std::pow(live.measured[k][b] - live.truth[k][b], 2);
  const double meas_rms = std::sqrt(se / (4.0 * ticks));
  std::cout << "closed loop: tracking rms ideal sensor " << ideal.rms_error_per_m << " 1/m, camera "
            << live.rms_error_per_m << " 1/m; camera measurement rms error " << meas_rms << " 1/m\n";
  // the measurement error is the §5.5.2 discretisation error (1.69e-2 1/m by 5.40, asserted in
  // DiscretisationErrorMatchesSection552) plus noise: bounded by twice that figure
  const double SB = geometry().distance_S_m / geometry().lens_to_ccd_B_m, L = geometry().side_m;
  const double psi_552 = 4 * std::sqrt(6.0) * SB * cam::discretisation_sigma_m(geometry()) / (L * L);
  EXPECT_LT(meas_rms, 2 * psi_552);
  EXPECT_GT(meas_rms, 0.0);
  // the loop closes through the camera: the tracking error is well below the reference's own rms
  // (0.2/sqrt 2 = 0.141 1/m, what no control at all would leave). It is larger than with a
  // perfect sensor (the PI passes the 1.7e-2 1/m sensor error on: Kp 20 A^2 m makes it 0.34 A^2
  // of a 1 A^2 range); the two numbers are printed, the test asserts only the first claim.
  const double ref_rms = 0.2 / std::sqrt(2.0);
  EXPECT_LT(live.rms_error_per_m, 0.5 * ref_rms);
  EXPECT_LT(ideal.rms_error_per_m, 0.5 * ref_rms);

  cam::DirectorySource replay(dir.string());
  ASSERT_EQ(replay.files().size(), static_cast<std::size_t>(ticks));
  cam::CameraCurvatureSensor sensor2(geometry(), {});
  bool opened2 = false;
  const LoopRun replayed = run_loop(ticks, [&](int, double, const std::array<double, 4>&,
                                               std::array<double, 4>& meas) {
    if (!opened2) {
      sensor2.open(replay);
      opened2 = true;
      meas = sensor2.last().curvature_per_m;
    } else {
      ASSERT_EQ(sensor2.read(meas), cam::CameraStatus::ok);
    }
  });
  for (int k = 0; k < ticks; ++k) {
    for (int b = 0; b < 4; ++b) {
      ASSERT_EQ(replayed.current_A[k][b], live.current_A[k][b]) << "tick " << k << " beam " << b + 1;
    }
  }
  EXPECT_DOUBLE_EQ(sensor2.last().time_s, (ticks - 1) * 0.05);
  fs::remove_all(dir);
}
