// End-to-end tests of `smactl camera render|measure|calibrate` (bin/cmd_camera.cpp).
#include "cli_helpers.hpp"

#include <smactl/trajectories/csv.hpp>

#include <nlohmann/json.hpp>

#include <cmath>

namespace {

using smactl::cli_test::CliTest;
using smactl::cli_test::read_text;
using smactl::cli_test::write_text;
namespace tr = smactl::trajectories;

class CameraCli : public CliTest {};

// 4 sigma of one frame's curvature error: the discretisation error of §5.5.2 by 5.40
// (1.7e-2 1/m, test_camera_accuracy.cpp) with the renderer's noise on top: 0.08 1/m.
constexpr double kCurvatureTol = 0.08;

TEST_F(CameraCli, RenderThenMeasureRecoversTheCurvatures) {
  write_text(path("shapes.csv"),
             "time_s,curvature1_per_m,curvature2_per_m,curvature3_per_m,curvature4_per_m\n"
             "0,0,0,0,0\n0.05,0.2,0.2,0.2,0.2\n0.1,0.2,0,0.2,0\n0.15,0.2,-0.2,0.2,-0.2\n0.2,-0.3,0.1,0.05,0.25\n");
  const auto r = smactl("camera render --curvatures " + qpath("shapes.csv") + " -o " + qpath("frames") + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["frames"], 5);
  const auto m = smactl("camera measure --rig frame --images " + qpath("frames") + " -o " + qpath("meas.csv") + " --json");
  ASSERT_EQ(m.exit_code, 0) << m.err;
  EXPECT_EQ(nlohmann::json::parse(m.out)["frames"], 5);
  const tr::CsvTable in = tr::read_csv_file(path("shapes.csv").string());
  const tr::CsvTable out = tr::read_csv_file(path("meas.csv").string());
  ASSERT_EQ(out.rows.size(), 5u);
  for (std::size_t k = 0; k < 5; ++k) {
    EXPECT_DOUBLE_EQ(out.rows[k][out.require("time_s")], in.rows[k][0]) << "time from the PGM comment";
    for (int b = 1; b <= 4; ++b) {
      const std::string c = "curvature" + std::to_string(b) + "_per_m";
      EXPECT_NEAR(out.rows[k][out.require(c)], in.rows[k][in.require(c)], kCurvatureTol) << "frame " << k << " " << c;
    }
    EXPECT_NEAR(out.rows[k][out.require("w1_mm")], 0.0, 0.1) << "the clamped corner (4 sigma of 19 um)";
  }
}

TEST_F(CameraCli, ReplaysASimulatedRunLog) {
  // a short frame run: beams 1 and 3 heated on top, 2 and 4 on the bottom (a saddle)
  std::string cur = "time_s,current_beam1_A,current_beam2_A,current_beam3_A,current_beam4_A\n";
  cur += "0,0.4,-0.4,0.4,-0.4\n3,0.4,-0.4,0.4,-0.4\n";
  write_text(path("cur.csv"), cur);
  const auto s = smactl("simulate --rig frame --input " + qpath("cur.csv") + " -o " + qpath("log.csv"));
  ASSERT_EQ(s.exit_code, 0) << s.err;
  const auto r = smactl("camera render --log " + qpath("log.csv") + " -o " + qpath("frames") + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["curvatures_from"], "true_curvatureN_per_m");
  const auto m = smactl("camera measure --images " + qpath("frames") + " -o " + qpath("meas.csv"));
  ASSERT_EQ(m.exit_code, 0) << m.err;
  const tr::CsvTable log = tr::read_csv_file(path("log.csv").string());
  const tr::CsvTable out = tr::read_csv_file(path("meas.csv").string());
  ASSERT_EQ(out.rows.size(), log.rows.size());
  double max_abs = 0;
  for (std::size_t k = 0; k < log.rows.size(); ++k) {
    EXPECT_DOUBLE_EQ(out.rows[k][out.require("time_s")], log.rows[k][log.require("time_s")]);
    for (int b = 1; b <= 4; ++b) {
      const double truth = log.rows[k][log.require("true_curvature" + std::to_string(b) + "_per_m")];
      max_abs = std::max(max_abs, std::abs(truth));
      EXPECT_NEAR(out.rows[k][out.require("curvature" + std::to_string(b) + "_per_m")], truth, kCurvatureTol);
    }
  }
  EXPECT_GT(max_abs, 0.1) << "the run must bend the beams for the replay to show anything";
}

TEST_F(CameraCli, CalibrateRecoversAKnownGeometry) {
  // "true" set-up: S 1700 mm, B 50.8 mm, 43 deg, frame 14 mm from the mirror, 1 mm high
  std::string rig = read_text(std::string(SMACTL_SOURCE_DIR) + "/examples/rigs/frame.yaml");
  const auto swap = [&](const std::string& a, const std::string& b) {
    const auto at = rig.find(a);
    ASSERT_NE(at, std::string::npos) << a;
    rig.replace(at, a.size(), b);
  };
  swap("distance_S_mm: 1730", "distance_S_mm: 1700");
  swap("lens_to_ccd_B_mm: 50", "lens_to_ccd_B_mm: 50.8");
  swap("frame_angle_deg: 45", "frame_angle_deg: 43");
  swap("frame_offset_mm: 12", "frame_offset_mm: 14");
  swap("frame_height_mm: 0", "frame_height_mm: 1");
  write_text(path("truth.yaml"), rig);
  std::string shapes = "curvature1_per_m,curvature2_per_m,curvature3_per_m,curvature4_per_m\n";
  for (double p : {-1.0, -0.5, 0.0, 0.5, 1.0}) {
    shapes += std::to_string(p) + "," + std::to_string(-p) + "," + std::to_string(p) + "," + std::to_string(0.5 * p) + "\n";
  }
  write_text(path("shapes.csv"), shapes);
  const auto r = smactl("camera render --rig " + qpath("truth.yaml") + " --curvatures " + qpath("shapes.csv") +
                        " -o " + qpath("cal") + " --positions-out " + qpath("known.csv"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto c = smactl("camera calibrate --rig frame --images " + qpath("cal") + " --positions " +
                        qpath("known.csv") + " --json");
  ASSERT_EQ(c.exit_code, 0) << c.err;
  const auto j = nlohmann::json::parse(c.out);
  std::cout << c.out << "\n";
  // within 5 of the fit's own standard errors, and those small (S to 1 %, angle to 0.2 deg)
  const auto check = [&](const char* key, double truth, double max_sigma) {
    const double v = j[key], s = j["sigma"][key];
    EXPECT_NEAR(v, truth, 5 * s) << key;
    EXPECT_LT(s, max_sigma) << key;
  };
  check("distance_S_mm", 1700, 17);
  check("lens_to_ccd_B_mm", 50.8, 0.5);
  check("frame_angle_deg", 43, 0.2);
  check("frame_offset_mm", 14, 0.5);
  check("frame_height_mm", 1, 0.5);
  EXPECT_LT(j["rms_px"].get<double>(), 0.2) << "residual of a right model: the discretisation error, 0.05 px";
  // the text form is a camera section for the rig file
  const auto t = smactl("camera calibrate --rig frame --images " + qpath("cal") + " --positions " + qpath("known.csv"));
  ASSERT_EQ(t.exit_code, 0) << t.err;
  EXPECT_CONTAINS(t.out, "camera:\n  distance_S_mm: ");
  EXPECT_CONTAINS(t.out, "pixel_size_um: 11");
}

TEST_F(CameraCli, ErrorsNameWhatIsWrong) {
  auto r = smactl("camera measure --rig beam --images " + qpath(".") + " -o " + qpath("x.csv"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_CONTAINS(r.err, "has no camera");
  r = smactl("camera measure --images " + qpath("nothing") + " -o " + qpath("x.csv"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_CONTAINS(r.err, "not a directory of frames");
  r = smactl("camera measure --images /dev/video0 -o " + qpath("x.csv"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_CONTAINS(r.err, "/dev/video0");
  write_text(path("shapes.csv"), "curvature1_per_m,curvature2_per_m,curvature3_per_m,curvature4_per_m\n0,0,0,0\n");
  ASSERT_EQ(smactl("camera render --curvatures " + qpath("shapes.csv") + " -o " + qpath("f")).exit_code, 0);
  write_text(path("known.csv"), "image,marker,a_mm,b_mm,w_mm\n0,1,0,-52.5,0\n7,2,52.5,-52.5,0\n");
  r = smactl("camera calibrate --images " + qpath("f") + " --positions " + qpath("known.csv"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_CONTAINS(r.err, "known.csv:3: image 7 is not one of the 1 frames");
  write_text(path("bad.csv"), "time_s,curvature1_per_m\n0,0.1\n");
  r = smactl("camera render --curvatures " + qpath("bad.csv") + " -o " + qpath("g"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_CONTAINS(r.err, "bad.csv:1: expected the columns curvature1_per_m");
  r = smactl("camera render -o " + qpath("g"));
  EXPECT_EQ(r.exit_code, 2);
}

}  // namespace
