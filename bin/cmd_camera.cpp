// `smactl camera render|measure|calibrate`: the frame's camera shape measurement (thesis
// §5.5.1, runtime/camera, docs/camera.md). Thin: parses, calls the camera library, prints.
#include "commands.hpp"

#include <smactl/models/rig.hpp>
#include <smactl/runtime/camera/calibrate.hpp>
#include <smactl/runtime/camera/from_rig.hpp>
#include <smactl/runtime/camera/sensor.hpp>
#include <smactl/trajectories/csv.hpp>

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>

namespace smactl::cli {

namespace {

namespace cam = smactl::runtime::camera;
namespace tr = smactl::trajectories;
namespace fs = std::filesystem;

struct CameraOptions {
  std::string rig = "frame", images, positions, curvatures, log, output, format = "pgm";
  double noise_grey = 2.0;
  std::uint64_t seed = 1;
  bool json = false;
};

struct RigCamera {
  models::Rig rig;
  cam::CameraGeometry geometry;
  cam::DetectorConfig detector;
};

RigCamera load(const std::string& rig) {
  RigCamera r{models::resolve_rig(rig), {}, {}};
  try {
    r.geometry = cam::camera_geometry(r.rig);
  } catch (const cam::CameraError& e) {
    throw UserError(e.what());
  }
  r.detector = cam::detector_config(r.rig);
  return r;
}

std::string num(double v) { return tr::format_number(v); }

/// Curvature columns of a curvature CSV or a run log: curvatureN_per_m, else
/// true_curvatureN_per_m (the plant's truth in a run log), else meas_curvatureN_per_m.
std::vector<std::size_t> curvature_columns(const tr::CsvTable& t, std::string& used) {
  for (const std::string prefix : {"", "true_", "meas_"}) {
    std::vector<std::size_t> cols;
    for (int b = 1; b <= 4; ++b) {
      if (auto c = t.find(prefix + "curvature" + std::to_string(b) + "_per_m")) cols.push_back(*c);
    }
    if (cols.size() == 4) {
      used = prefix + "curvatureN_per_m";
      return cols;
    }
  }
  std::string have;
  for (const auto& c : t.columns) have += (have.empty() ? "" : ", ") + c;
  throw UserError(t.source + ":" + std::to_string(t.header_line) +
                  ": expected the columns curvature1_per_m .. curvature4_per_m (or true_/meas_ "
                  "ones of a run log); the file has " + have);
}

void run_render(const CameraOptions& o) {
  const RigCamera rc = load(o.rig);
  const std::string in = !o.curvatures.empty() ? o.curvatures : o.log;
  const tr::CsvTable t = tr::read_csv_file(in);
  std::string used;
  const std::vector<std::size_t> cols = curvature_columns(t, used);
  const auto tcol = t.find("time_s");
  if (t.rows.empty()) throw UserError(in + ": no data rows");
  std::error_code ec;
  fs::create_directories(o.output, ec);
  if (!fs::is_directory(o.output)) throw UserError(o.output + ": cannot create the output directory");
  cam::RenderOptions ro;
  ro.noise_grey = o.noise_grey;
  ro.seed = o.seed;
  cam::FrameRenderer r(rc.geometry, ro);
  cam::GreyImage img;
  std::vector<std::vector<std::string>> known;
  for (std::size_t k = 0; k < t.rows.size(); ++k) {
    std::array<double, 4> psi{};
    for (int b = 0; b < 4; ++b) {
      psi[b] = t.rows[k][cols[b]];
      if (std::abs(psi[b]) > 2.0) {
        throw UserError(in + ":" + std::to_string(t.line_numbers[k]) + ": curvature " + num(psi[b]) +
                        " 1/m is beyond +-2 1/m, where the markers leave the camera's view of the "
                        "flat frame (the thesis's shapes reach 0.2 1/m)");
      }
    }
    r.render_curvatures(psi, img);
    img.time_s = tcol ? t.rows[k][*tcol] : std::nan("");
    char name[40];
    std::snprintf(name, sizeof name, "frame_%06zu.%s", k, o.format.c_str());
    const std::string path = (fs::path(o.output) / name).string();
    try {
      if (o.format == "png") cam::write_png(path, img);
      else cam::write_pgm(path, img);
    } catch (const cam::CameraError& e) {
      throw UserError(e.what());
    }
    const auto w = cam::marker_deflections_m(rc.geometry, psi);
    for (int m = 0; m < cam::kMarkers; ++m) {
      const auto ab = cam::marker_layout(rc.geometry, m);
      known.push_back({std::to_string(k), std::to_string(m + 1), num(ab[0] * 1e3), num(ab[1] * 1e3),
                       num(w[m] * 1e3)});
    }
  }
  if (!o.positions.empty()) {
    std::ofstream out(o.positions);
    if (!out) throw UserError(o.positions + ": cannot write");
    tr::write_csv(out, {"image", "marker", "a_mm", "b_mm", "w_mm"}, known,
                  {{"what", "true marker positions of the rendered frames (frame coordinates)"},
                   {"images", o.output}});
  }
  if (o.json) {
    nlohmann::ordered_json j;
    j["frames"] = t.rows.size();
    j["directory"] = o.output;
    j["curvatures_from"] = used;
    j["noise_grey"] = o.noise_grey;
    std::cout << j.dump() << "\n";
  } else {
    std::cout << "wrote " << t.rows.size() << " frames (" << used << " of " << in << ", noise "
              << o.noise_grey << " grey) to " << o.output << "\n";
  }
}

std::unique_ptr<cam::ImageSource> open_images(const std::string& images, const cam::CameraGeometry& g) {
  try {
    return cam::open_source(images, g);
  } catch (const cam::CameraError& e) {
    throw UserError(e.what());
  }
}

void run_measure(const CameraOptions& o) {
  const RigCamera rc = load(o.rig);
  if (o.images.rfind("/dev/", 0) == 0) {
    throw UserError(o.images + ": measure replays a directory of frames; a live camera is the "
                    "runtime's sensor (smactl run)");
  }
  const auto src = open_images(o.images, rc.geometry);
  const auto* dir = dynamic_cast<const cam::DirectorySource*>(src.get());
  cam::CameraCurvatureSensor s(rc.geometry, rc.detector);
  try {
    s.open(*src);
  } catch (const cam::CameraError& e) {
    throw UserError(dir->files().front() + ": " + e.what());
  }
  std::vector<std::string> cols = {"image", "time_s"};
  for (int b = 1; b <= 4; ++b) cols.push_back("curvature" + std::to_string(b) + "_per_m");
  for (int m = 1; m <= 8; ++m) cols.push_back("w" + std::to_string(m) + "_mm");
  for (int m = 1; m <= 8; ++m) {
    for (int i = 1; i <= 3; ++i) cols.push_back("marker" + std::to_string(m) + "_P" + std::to_string(i) + "_mm");
  }
  std::vector<std::vector<std::string>> rows;
  int rescans = 0;
  std::array<double, 4> sum{};
  const auto add = [&](const cam::FrameMeasurement& f) {
    std::vector<std::string> r = {std::to_string(f.frame),
                                  std::isfinite(f.time_s) ? num(f.time_s) : num(0.05 * f.frame)};
    for (int b = 0; b < 4; ++b) {
      r.push_back(num(f.curvature_per_m[b]));
      sum[b] += f.curvature_per_m[b];
    }
    for (int m = 0; m < 8; ++m) r.push_back(num(f.w_m[m] * 1e3));
    for (int m = 0; m < 8; ++m) for (int i = 0; i < 3; ++i) r.push_back(num(f.P[m][i] * 1e3));
    rows.push_back(std::move(r));
  };
  add(s.last());
  std::array<double, 4> psi{};
  for (;;) {
    const cam::CameraStatus st = s.read(psi);
    if (st == cam::CameraStatus::end_of_stream) break;
    const std::string file = dir->files()[dir->position() - 1];
    if (st == cam::CameraStatus::source_error) throw UserError(src->error());
    if (st == cam::CameraStatus::marker_lost) throw UserError(file + ": " + s.detector().failure());
    if (st == cam::CameraStatus::rescanned) ++rescans;
    add(s.last());
  }
  std::ofstream out(o.output);
  if (!out) throw UserError(o.output + ": cannot write");
  tr::write_csv(out, cols, rows,
                {{"images", o.images}, {"rig", rc.rig.name},
                 {"time_s", "from the frames' '# time_s' comments, else image * 0.05 s"}});
  if (o.json) {
    nlohmann::ordered_json j;
    j["frames"] = rows.size();
    j["rescans"] = rescans;
    nlohmann::ordered_json mean = nlohmann::ordered_json::array();
    for (double v : sum) mean.push_back(v / static_cast<double>(rows.size()));
    j["mean_curvature_per_m"] = mean;
    j["output"] = o.output;
    std::cout << j.dump() << "\n";
  } else {
    std::cout << "measured " << rows.size() << " frames (" << rescans << " full rescans) -> " << o.output << "\n";
  }
}

void run_calibrate(const CameraOptions& o) {
  const RigCamera rc = load(o.rig);
  const tr::CsvTable t = tr::read_csv_file(o.positions);
  const std::size_t ci = t.require("image"), cm = t.require("marker"), ca = t.require("a_mm"),
                    cb = t.require("b_mm"), cw = t.require("w_mm");
  cam::DirectorySource src = [&] {
    try {
      return cam::DirectorySource(o.images);
    } catch (const cam::CameraError& e) {
      throw UserError(e.what());
    }
  }();
  // the marker images of every frame, found with the rig file's geometry as the first guess
  std::vector<std::array<cam::MarkerImages, cam::kMarkers>> found;
  cam::MarkerDetector det(rc.geometry, rc.detector);
  cam::GreyImage img(src.width_px(), src.height_px());
  while (true) {
    const cam::SourceStatus st = src.next(img);
    if (st == cam::SourceStatus::end_of_stream) break;
    if (st != cam::SourceStatus::ok) throw UserError(src.error());
    if (det.scan(img) != cam::DetectStatus::ok) {
      throw UserError(src.files()[found.size()] + ": " + det.failure());
    }
    std::array<cam::MarkerImages, cam::kMarkers> f{};
    for (int m = 0; m < cam::kMarkers; ++m) f[m] = det.marker_images(m);
    found.push_back(f);
  }
  std::vector<cam::CalibrationObservation> obs;
  for (std::size_t r = 0; r < t.rows.size(); ++r) {
    const auto& row = t.rows[r];
    const std::string at = o.positions + ":" + std::to_string(t.line_numbers[r]) + ": ";
    const double image = row[ci], marker = row[cm];
    if (image != std::floor(image) || image < 0 || image >= static_cast<double>(found.size())) {
      throw UserError(at + "image " + num(image) + " is not one of the " + std::to_string(found.size()) +
                      " frames of " + o.images + " (0-based, in file-name order)");
    }
    if (marker != std::floor(marker) || marker < 1 || marker > 8) {
      throw UserError(at + "marker " + num(marker) + " is not one of 1..8");
    }
    cam::CalibrationObservation ob;
    ob.marker = static_cast<int>(marker) - 1;
    ob.a_m = row[ca] * 1e-3;
    ob.b_m = row[cb] * 1e-3;
    ob.w_m = row[cw] * 1e-3;
    ob.images = found[static_cast<std::size_t>(image)][static_cast<std::size_t>(ob.marker)];
    obs.push_back(ob);
  }
  cam::CalibrationResult res;
  try {
    res = cam::calibrate(rc.geometry, obs);
  } catch (const cam::CameraError& e) {
    throw UserError(o.positions + ": " + e.what());
  }
  const cam::CameraGeometry& g = res.geometry;
  if (o.json) {
    nlohmann::ordered_json j;
    j["distance_S_mm"] = g.distance_S_m * 1e3;
    j["lens_to_ccd_B_mm"] = g.lens_to_ccd_B_m * 1e3;
    j["pixel_size_um"] = g.pixel_size_m * 1e6;
    j["frame_angle_deg"] = g.frame_angle_rad * 180 / M_PI;
    j["frame_offset_mm"] = g.frame_offset_m * 1e3;
    j["frame_height_mm"] = g.frame_height_m * 1e3;
    j["sigma"] = {{"distance_S_mm", res.sigma[0] * 1e3}, {"lens_to_ccd_B_mm", res.sigma[1] * 1e3},
                  {"frame_angle_deg", res.sigma[2] * 180 / M_PI}, {"frame_offset_mm", res.sigma[3] * 1e3},
                  {"frame_height_mm", res.sigma[4] * 1e3}};
    j["rms_px"] = res.rms_px;
    j["observations"] = res.observations;
    j["iterations"] = res.iterations;
    j["converged"] = res.converged;
    std::cout << j.dump() << "\n";
    return;
  }
  std::ostringstream s;
  s.precision(6);
  s << "# smactl camera calibrate: " << res.observations << " marker observations in " << found.size()
    << " images, rms residual " << res.rms_px << " px, " << res.iterations << " iterations"
    << (res.converged ? "" : " (NOT converged)") << "\n"
    << "camera:\n"
    << "  distance_S_mm: " << g.distance_S_m * 1e3 << "   # +- " << res.sigma[0] * 1e3 << "\n"
    << "  lens_to_ccd_B_mm: " << g.lens_to_ccd_B_m * 1e3 << "   # +- " << res.sigma[1] * 1e3 << "\n"
    << "  pixel_size_um: " << g.pixel_size_m * 1e6
    << "   # held: images fix only B / pixel size\n"
    << "  image_width_px: " << g.width_px << "\n  image_height_px: " << g.height_px << "\n"
    << "  principal_point_px: [" << g.principal_x_px << ", " << g.principal_y_px << "]   # held\n"
    << "  frame_angle_deg: " << g.frame_angle_rad * 180 / M_PI << "   # +- " << res.sigma[2] * 180 / M_PI << "\n"
    << "  marker_diameter_mm: " << g.marker_diameter_m * 1e3 << "\n"
    << "  frame_offset_mm: " << g.frame_offset_m * 1e3 << "   # +- " << res.sigma[3] * 1e3 << "\n"
    << "  frame_height_mm: " << g.frame_height_m * 1e3 << "   # +- " << res.sigma[4] * 1e3 << "\n"
    << "  threshold_grey: " << rc.detector.threshold_grey << "\n"
    << "  search_window_px: " << rc.detector.window_px << "\n";
  std::cout << s.str();
}

}  // namespace

void add_camera_commands(CLI::App& app) {
  auto opts = std::make_shared<CameraOptions>();
  auto* c = app.add_subcommand("camera", "The frame's camera shape measurement (thesis 5.5.1, docs/camera.md)");
  c->require_subcommand(1);

  auto* r = c->add_subcommand("render", "Write synthetic camera frames (PGM) of frame shapes");
  r->add_option("--rig", opts->rig, "Frame rig file or built-in 'frame' (its camera section)")->capture_default_str();
  auto* cu = r->add_option("--curvatures", opts->curvatures, "CSV: [time_s,] curvature1_per_m .. curvature4_per_m")
                 ->check(CLI::ExistingFile);
  auto* lg = r->add_option("--log", opts->log, "Run log CSV (true_curvatureN_per_m, else meas_)")->check(CLI::ExistingFile);
  cu->excludes(lg);
  r->add_option("-o,--output", opts->output, "Directory for frame_NNNNNN.pgm")->required();
  r->add_option("--noise-grey", opts->noise_grey, "Grey-level noise sigma (0..255 scale)")
      ->check(CLI::Range(0.0, 100.0))->capture_default_str();
  r->add_option("--seed", opts->seed, "Noise seed")->capture_default_str();
  r->add_option("--format", opts->format, "pgm or png")->check(CLI::IsMember({"pgm", "png"}))->capture_default_str();
  r->add_option("--positions-out", opts->positions, "Also write the true marker positions (calibrate --positions)");
  r->add_flag("--json", opts->json, "Print a JSON summary");
  r->callback([opts, cu, lg] {
    if (cu->count() + lg->count() == 0) throw CLI::RequiredError("--curvatures or --log");
    run_render(*opts);
  });

  auto* m = c->add_subcommand("measure", "Replay a directory of frames: marker positions and curvatures per frame");
  m->add_option("--rig", opts->rig, "Frame rig file or built-in 'frame'")->capture_default_str();
  m->add_option("--images", opts->images, "Directory of *.pgm / *.png frames")->required();
  m->add_option("-o,--output", opts->output, "CSV of curvatures, w and P per frame")->required();
  m->add_flag("--json", opts->json, "Print a JSON summary");
  m->callback([opts] { run_measure(*opts); });

  auto* k = c->add_subcommand("calibrate", "Fit S, B, frame angle and placement from images of known marker positions");
  k->add_option("--rig", opts->rig, "Frame rig file (its camera section is the first guess)")->capture_default_str();
  k->add_option("--images", opts->images, "Directory of calibration frames")->required();
  k->add_option("--positions", opts->positions, "CSV: image, marker, a_mm, b_mm, w_mm")->required()->check(CLI::ExistingFile);
  k->add_flag("--json", opts->json, "Print a JSON object instead of the camera section");
  k->callback([opts] { run_calibrate(*opts); });
}

}  // namespace smactl::cli
