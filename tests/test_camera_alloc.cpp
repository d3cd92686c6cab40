// No heap allocation in CameraDaq::read (runtime/camera/src/camera_daq.cpp), the frame camera
// as the runtime's curvature sensor inside the real-time loop (`smactl run --camera`). As in
// test_runtime_alloc.cpp: global operator new/delete are replaced by counting versions
// (alloc_counter.hpp) that count only on a thread that has switched counting on; RunOptions' on_loop_enter /
// on_loop_exit switch it on for the loop thread between the first and the last tick, so every
// CameraDaq::read of the run is inside the counted span (the log thread, which formats and
// allocates, is not the loop and is not counted). Its own executable, so that the replaced
// operators touch nothing else.
//
// What is covered: the whole loop tick (rt::run) with CameraDaq around the simulated frame rig
// (SimDaq), for two sources: SyntheticSource (each tick renders the plant's true shape: read
// of the inner backend, its diagnostics, set_shape, the render, tracking of the 16 windows
// 5.35, 5.37-5.38, 5.39-5.40) and DirectorySource replaying binary PGM files from disk, one
// file per tick (open/read/close into the buffer sized by the constructor, parse_pgm). The
// replayed frames include a jump that loses the markers' windows, so the full-scan path of
// read() (status rescanned) runs inside the counted span too; the test asserts that it did.
// PNG replay runs the same frames as PNG files through PngDecoder, whose arena gives libpng its
// memory (so libpng's malloc calls, which the counter does not see, do not reach the heap either).
// What is not covered: V4L2Source (there is no camera on this machine), and the error paths of read() (they format
// into the DAQ's fixed message buffer, but the run stops there; not counted here).
#include <smactl/models/rig.hpp>
#include <smactl/models/virtual_rig.hpp>
#include <smactl/runtime/camera/camera_daq.hpp>
#include <smactl/runtime/camera/from_rig.hpp>
#include <smactl/runtime/camera/sensor.hpp>
#include <smactl/runtime/camera/source.hpp>
#include <smactl/runtime/clock.hpp>
#include <smactl/runtime/log_sink.hpp>
#include <smactl/runtime/loop.hpp>
#include <smactl/runtime/rig_config.hpp>
#include <smactl/runtime/sim_daq.hpp>

#include <gtest/gtest.h>

#include "alloc_counter.hpp"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <new>

using alloc_counter::g_allocations;
using alloc_counter::start_counting;
using alloc_counter::stop_counting;

namespace {

namespace rt = smactl::runtime;
namespace cam = smactl::runtime::camera;
namespace md = smactl::models;
namespace fs = std::filesystem;


/// A schedule for the frame rig: `ticks` rows at the rig's rate, every wire heated with a
/// current that steps up and down, so that the frame bends and the curvatures change.
rt::ScheduleData frame_schedule(const rt::RuntimeConfig& c, int ticks) {
  rt::ScheduleData s;
  s.source = "mem";
  s.format = "smactl-schedule/1";
  s.rig = "frame";
  s.sample_rate_Hz = c.sample_rate_Hz;
  s.ref_si.assign(c.outputs.size(), {});
  s.current_A.assign(c.channels.size(), {});
  for (int k = 0; k < ticks; ++k) {
    s.time_s.push_back(k / c.sample_rate_Hz);
    for (auto& r : s.ref_si) r.push_back(0.0);
    for (auto& i : s.current_A) i.push_back(k % 100 < 60 ? 0.8 : 0.0);
  }
  return s;
}

/// The camera's four curvature columns of a run log: non-empty, all finite, each changing
/// over the run by more than `min_change` 1/m (the frames were really measured).
void expect_measured_curvatures(const rt::MemoryLogSink& log, std::size_t ticks,
                                double min_change) {
  ASSERT_EQ(log.rows.size(), ticks + 1);  // and the zero current after the last tick
  for (int b = 0; b < cam::kBeams; ++b) {
    const std::string name = "meas_curvature" + std::to_string(b + 1) + "_per_m";
    const auto it = std::find(log.columns.begin(), log.columns.end(), name);
    ASSERT_NE(it, log.columns.end()) << name;
    const std::size_t col = static_cast<std::size_t>(it - log.columns.begin());
    double lo = log.rows[0][col], hi = lo;
    for (const auto& r : log.rows) {
      ASSERT_TRUE(std::isfinite(r[col])) << name;
      lo = std::min(lo, r[col]);
      hi = std::max(hi, r[col]);
    }
    std::cout << name << ": " << lo << " .. " << hi << " 1/m over " << ticks << " ticks\n";
    EXPECT_GT(hi - lo, min_change) << name;
  }
}

TEST(CameraAlloc, CountingWorks) {
  start_counting();
  void* p = ::operator new(16);  // an explicit call: not elided like a new-expression may be
  stop_counting();
  ::operator delete(p);
  EXPECT_EQ(g_allocations.load(), 1);  // the counter sees an allocation on this thread
}

// The synthetic camera (`smactl run --camera synthetic`): each tick CameraDaq::read renders
// the simulated plant's true shape and measures it (5.35-5.40). 300 ticks = 15 s at 20 Hz.
TEST(CameraAlloc, NoAllocationInTheLoopWithTheSyntheticCamera) {
  const md::Rig rig = md::resolve_rig("frame");
  md::VirtualRig vr(rig);
  const rt::RuntimeConfig c = rt::runtime_config(vr);
  const int ticks = 300;
  const cam::CameraGeometry g = cam::camera_geometry(rig);
  cam::SyntheticSource source(g, cam::RenderOptions{});  // the flat frame to start, as cmd_run
  cam::CameraCurvatureSensor sensor(g, cam::detector_config(rig));
  sensor.open(source);
  rt::SimDaq sim(vr);
  cam::CameraDaq daq(sim, sensor, source, false);
  ASSERT_EQ(daq.open(), rt::DaqStatus::ok) << daq.error_message();
  rt::SimulatedClock clock;
  rt::MemoryLogSink log;
  rt::RunOptions opt;
  opt.on_loop_enter = start_counting;
  opt.on_loop_exit = stop_counting;
  const rt::RunSummary sum = rt::run(c, frame_schedule(c, ticks), daq, clock, log, opt);
  daq.close();
  EXPECT_TRUE(sum.completed) << sum.outcome;
  EXPECT_EQ(sum.ticks, static_cast<std::size_t>(ticks));
  EXPECT_EQ(sensor.last().frame, ticks);  // open()'s frame is frame 0, then one per tick
  std::cout << "synthetic: " << sum.ticks << " ticks, " << daq.rescans() << " rescans, "
            << g_allocations.load() << " allocations in the loop\n";
  expect_measured_curvatures(log, ticks, 0.05);
  // each tick measured the shape the plant had: the sim backend's true curvatures (logged as
  // diagnostics), within the discretisation + noise error (a few 1e-2 1/m)
  const auto column = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(log.columns.begin(), log.columns.end(), name) -
                                    log.columns.begin());
  };
  for (int b = 0; b < cam::kBeams; ++b) {
    const std::size_t meas = column("meas_curvature" + std::to_string(b + 1) + "_per_m");
    const std::size_t truth = column("true_curvature" + std::to_string(b + 1) + "_per_m");
    ASSERT_LT(truth, log.columns.size());
    for (int k = 0; k < ticks; ++k) {
      EXPECT_NEAR(log.rows[k][meas], log.rows[k][truth], 0.08) << "tick " << k << " beam " << b + 1;
    }
  }
  EXPECT_EQ(g_allocations.load(), 0);
}

// Replay of a directory of PGM frames (`smactl run --camera dir:PATH`): one file read from disk
// per tick. The frames show a sphere (Table 5.10) whose curvature follows a sinusoid, so the
// measured curvatures are compared with what was rendered, frame by frame. Frame 100 jumps to
// Psi = -1 1/m (corner marker 5 ~29 px away from its window, as in CameraSensor.
// TracksAMovingFrameAndRescansWhenLost): tracking loses it (once in this run: 1 rescan) and
// the full scan finds all 16 images.
void replay_without_allocation(bool png) {
  if (png && !cam::png_supported()) GTEST_SKIP() << "this build has no libpng";
  const md::Rig rig = md::resolve_rig("frame");
  md::VirtualRig vr(rig);
  const rt::RuntimeConfig c = rt::runtime_config(vr);
  const int ticks = 200;
  const cam::CameraGeometry g = cam::camera_geometry(rig);
  const fs::path dir =
      fs::temp_directory_path() / ("smactl_camera_alloc_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::vector<double> psi_true(ticks);
  {
    cam::FrameRenderer r(g, cam::RenderOptions{});
    cam::GreyImage img;
    for (int k = 0; k < ticks; ++k) {
      psi_true[k] = k == 100 ? -1.0 : 0.2 * std::sin(2 * M_PI * k / 80.0);
      const std::array<double, 4> psi = {psi_true[k], psi_true[k], psi_true[k], psi_true[k]};
      r.render_curvatures(psi, img);
      img.time_s = k / c.sample_rate_Hz;
      char name[32];
      std::snprintf(name, sizeof name, "frame_%06d.%s", k, png ? "png" : "pgm");
      if (png) cam::write_png((dir / name).string(), img);
      else cam::write_pgm((dir / name).string(), img);
    }
  }
  cam::DirectorySource source(dir.string());
  ASSERT_EQ(source.files().size(), static_cast<std::size_t>(ticks));
  cam::CameraCurvatureSensor sensor(g, cam::detector_config(rig));
  sensor.open(source);  // frame 0, full scan; tick k reports frame k (replay_first_frame)
  rt::SimDaq sim(vr);
  cam::CameraDaq daq(sim, sensor, source, true);
  ASSERT_EQ(daq.open(), rt::DaqStatus::ok) << daq.error_message();
  rt::SimulatedClock clock;
  rt::MemoryLogSink log;
  rt::RunOptions opt;
  opt.on_loop_enter = start_counting;
  opt.on_loop_exit = stop_counting;
  const rt::RunSummary sum = rt::run(c, frame_schedule(c, ticks), daq, clock, log, opt);
  daq.close();
  EXPECT_TRUE(sum.completed) << sum.outcome;
  EXPECT_EQ(sum.ticks, static_cast<std::size_t>(ticks));
  EXPECT_EQ(source.position(), static_cast<std::size_t>(ticks));  // every file was read
  std::cout << (png ? "png" : "pgm") << " replay: " << sum.ticks << " ticks, " << daq.rescans() << " rescans, "
            << g_allocations.load() << " allocations in the loop\n";
  EXPECT_GE(daq.rescans(), 1);  // the jump at frame 100: scan() ran in the counted loop
  expect_measured_curvatures(log, ticks, 0.3);
  // tick k measured frame k: within the discretisation + noise error (a few 1e-2 1/m,
  // test_camera_accuracy.cpp) of the rendered curvature
  const auto col = static_cast<std::size_t>(
      std::find(log.columns.begin(), log.columns.end(), "meas_curvature1_per_m") -
      log.columns.begin());
  for (int k = 0; k < ticks; ++k) EXPECT_NEAR(log.rows[k][col], psi_true[k], 0.08) << "tick " << k;
  EXPECT_EQ(g_allocations.load(), 0);
  fs::remove_all(dir);
}

TEST(CameraAlloc, NoAllocationInTheLoopReplayingPgmFrames) { replay_without_allocation(false); }
TEST(CameraAlloc, NoAllocationInTheLoopReplayingPngFrames) { replay_without_allocation(true); }

}  // namespace
