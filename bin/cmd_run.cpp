// `smactl run --rig R --schedule S --daq sim|sim-remote[:[HOST:]PORT]|comedi:/dev/comediN -o run.csv`
// (docs/runtime.md): validates the schedule, opens the DAQ, plays the schedule through the
// runtime loop, prints the summary. `--camera dir:PATH|v4l2:/dev/videoN|synthetic` (frame rigs,
// docs/camera.md) takes the four curvatures from the camera instead of the DAQ's inputs. Also built into the small `smactl-run` executable, which
// links only the runtime targets (no Ipopt, Ceres or NLopt).
#include "commands.hpp"

#include <smactl/models/virtual_rig.hpp>
#include <smactl/runtime/camera/camera_daq.hpp>
#include <smactl/runtime/camera/from_rig.hpp>
#include <smactl/runtime/comedi_daq.hpp>
#include <smactl/runtime/fault_daq.hpp>
#include <smactl/runtime/log_sink.hpp>
#include <smactl/runtime/loop.hpp>
#include <smactl/runtime/remote.hpp>
#include <smactl/runtime/rig_config.hpp>
#include <smactl/runtime/sim_daq.hpp>
#include <smactl/trajectories/csv.hpp>
#include <smactl/trajectories/tracking.hpp>

#include <nlohmann/json.hpp>

#include <filesystem>
#include <iostream>
#include <memory>

namespace smactl::cli {

namespace {

namespace rt = smactl::runtime;
namespace md = smactl::models;
namespace tr = smactl::trajectories;
namespace cam = smactl::runtime::camera;

struct RunOptions {
  std::string rig, schedule, output, daq = "sim", pace = "simulated", controller = "ol+pi",
              pi_reference = "auto";
  std::string schedule_current, camera;
  std::vector<std::string> faults;
  double timeout_s = 0.2;
  bool realtime = false, json = false;
};

nlohmann::ordered_json summary_json(const rt::RunSummary& s, const RunOptions& o, const std::string& rig) {
  nlohmann::ordered_json j;
  j["rig"] = rig;
  j["schedule"] = o.schedule;
  j["daq"] = o.daq;
  if (!o.camera.empty()) j["camera"] = o.camera;
  j["output"] = o.output;
  j["controller"] = o.controller;
  j["completed"] = s.completed;
  j["outcome"] = s.outcome;
  j["ticks"] = s.ticks;
  j["schedule_rows"] = s.schedule_rows;
  for (const rt::TrackingSummary& t : s.tracking) {
    j["tracking"][t.output] = {{"rms", t.rms}, {"max_abs", t.max_abs}, {"samples", t.samples}};
  }
  j["saturated_ticks"] = s.saturated_ticks;
  j["saturated_s"] = s.saturated_s;
  j["lateness_us"] = {{"p50", s.late_p50_us}, {"p99", s.late_p99_us}, {"max", s.late_max_us}};
  j["overruns"] = s.overruns;
  j["max_estimated_temperature_C"] = s.max_estimated_temperature_C;
  j["events"] = s.events;
  j["log_rows"] = s.log_rows - s.log_rows_lost;
  j["log_rows_lost"] = s.log_rows_lost;
  j["schedule_clamped_ranges"] = s.clamped.size();
  j["realtime"] = {{"requested", s.realtime_requested}, {"granted", s.realtime_granted}};
  j["warnings"] = s.warnings;
  j["zero_current"] = {{"confirmed", s.zero_confirmed}, {"attempts", s.zero_attempts}};
  if (!s.zero_confirmed) j["zero_current"]["error"] = s.zero_error;
  if (s.signal) j["signal"] = s.signal;
  j["log_failed"] = s.log_failed;
  return j;
}

/// The camera of --camera, opened on its first frame (throws UserError naming the value).
struct RunCamera {
  std::unique_ptr<cam::ImageSource> source;
  std::unique_ptr<cam::CameraCurvatureSensor> sensor;
  bool replay = false;
};

RunCamera open_run_camera(const RunOptions& o, const md::Rig& rig) {
  const std::string& spec = o.camera;
  const std::string what = "--camera '" + spec + "'";
  const bool dir = spec.rfind("dir:", 0) == 0, v4l2 = spec.rfind("v4l2:", 0) == 0, synthetic = spec == "synthetic";
  if (!dir && !v4l2 && !synthetic) throw UserError(what + ": expected dir:PATH, v4l2:/dev/videoN or synthetic");
  if (rig.type != md::RigType::frame) {
    throw UserError(what + ": rig '" + rig.name + "' (" + rig.source + ") is a " + md::to_string(rig.type) +
                    " rig; the camera measures the four curvatures of a frame rig (examples/rigs/frame.yaml)");
  }
  if (synthetic && o.daq != "sim") {
    throw UserError(what + ": the synthetic camera renders the simulated plant's true shape; it needs --daq sim, not '" +
                    o.daq + "'");
  }
  RunCamera c;
  try {
    const cam::CameraGeometry g = cam::camera_geometry(rig);
    if (dir) {
      const std::string path = spec.substr(4);
      if (path.empty()) throw UserError(what + ": dir: needs a directory of frames (dir:PATH)");
      c.source = std::make_unique<cam::DirectorySource>(path);
      c.replay = true;
    } else if (v4l2) {
      const std::string dev = spec.substr(5);
      if (dev.rfind("/dev/", 0) != 0) throw UserError(what + ": expected v4l2:/dev/videoN");
      c.source = std::make_unique<cam::V4L2Source>(dev, g.width_px, g.height_px);
    } else {
      c.source = std::make_unique<cam::SyntheticSource>(g, cam::RenderOptions{});  // flat frame to start
    }
    c.sensor = std::make_unique<cam::CameraCurvatureSensor>(g, cam::detector_config(rig));
    c.sensor->open(*c.source);
  } catch (const cam::CameraError& e) {
    throw UserError(what + ": " + e.what());
  }
  return c;
}

void run_run(const RunOptions& o) {
  if (std::error_code ec; o.output == o.schedule || std::filesystem::equivalent(o.output, o.schedule, ec)) {
    throw UserError("-o " + o.output + ": is the --schedule file; the run log would overwrite it");
  }
  const md::Rig rig = [&] {
    try {
      return md::resolve_rig(o.rig);
    } catch (const md::RigError& e) {
      throw UserError(e.what());
    }
  }();
  md::VirtualRig vr(rig);
  rt::RuntimeConfig cfg;
  try {
    cfg = rt::runtime_config(vr);
  } catch (const std::invalid_argument& e) {
    throw UserError(e.what());
  }
  cfg.mode = rt::parse_controller_mode(o.controller);
  cfg.pi_reference = rt::parse_pi_reference(o.pi_reference);
  if (!o.schedule_current.empty()) {
    cfg.safety.schedule_current = o.schedule_current == "clamp" ? rt::SchedulePolicy::clamp : rt::SchedulePolicy::refuse;
  }
  // the camera's value and rig next, then the schedule: refused before anything touches the DAQ
  RunCamera camera;
  if (!o.camera.empty()) camera = open_run_camera(o, rig);
  rt::ScheduleData data;
  tr::Schedule schedule;
  try {
    schedule = tr::read_schedule_file(o.schedule);
    data = rt::schedule_data(schedule, cfg);
    rt::ScheduleData check = data;
    rt::validate_schedule(cfg, check);
  } catch (const tr::CsvError& e) {
    throw UserError(e.what());
  } catch (const rt::ScheduleError& e) {
    throw UserError(e.what());
  }

  std::unique_ptr<rt::Daq> backend;
  bool simulated_time = false;
  if (o.daq == "sim") {
    if (o.pace != "simulated" && o.pace != "realtime") {
      throw CLI::ValidationError("--pace", "'" + o.pace + "' is not simulated or realtime");
    }
    backend = std::make_unique<rt::SimDaq>(vr);
    simulated_time = o.pace == "simulated";
  } else if (o.daq.rfind("sim-remote", 0) == 0) {
    std::string host;
    int port = 0;
    try {
      rt::parse_remote_spec(o.daq, host, port);
    } catch (const std::invalid_argument& e) {
      throw UserError(e.what());
    }
    backend = std::make_unique<rt::RemoteDaq>(host, port, o.timeout_s);
  } else if (o.daq.rfind("comedi", 0) == 0) {
    try {
      backend = std::make_unique<rt::ComediDaq>(rt::comedi_device(o.daq, cfg.daq_device));
    } catch (const std::invalid_argument& e) {
      throw UserError(e.what());
    }
  } else {
    throw UserError("--daq '" + o.daq + "': expected sim, sim-remote[:[HOST:]PORT] or comedi:/dev/comediN");
  }
  std::vector<rt::Fault> faults;
  for (const std::string& f : o.faults) {
    try {
      faults.push_back(rt::parse_fault(f));
    } catch (const std::invalid_argument& e) {
      throw UserError(e.what());
    }
  }
  if (!faults.empty() && o.daq.rfind("comedi", 0) == 0) throw UserError("--fault: only for the sim backends");
  std::unique_ptr<rt::Daq> faulty;
  if (!faults.empty()) faulty = std::make_unique<rt::FaultInjectingDaq>(*backend, faults);
  rt::Daq& inner = faulty ? *faulty : *backend;
  std::unique_ptr<cam::CameraDaq> camera_daq;
  if (camera.sensor) camera_daq = std::make_unique<cam::CameraDaq>(inner, *camera.sensor, *camera.source, camera.replay);
  rt::Daq& daq = camera_daq ? static_cast<rt::Daq&>(*camera_daq) : inner;
  if (daq.open() != rt::DaqStatus::ok) throw UserError(daq.error_message());

  rt::install_stop_signals();
  rt::SimulatedClock sim_clock;
  rt::MonotonicClock mono;
  rt::Clock& clock = simulated_time ? static_cast<rt::Clock&>(sim_clock) : mono;
  rt::RunSummary s;
  {
    std::unique_ptr<rt::CsvLogSink> sink;
    try {
      auto meta = rt::run_log_metadata(rig, o.schedule, schedule);
      if (!o.camera.empty()) meta.emplace_back("camera", o.camera + " (meas_curvatureN_per_m from the camera)");
      sink = std::make_unique<rt::CsvLogSink>(o.output, meta);
    } catch (const std::runtime_error& e) {
      daq.close();
      throw UserError(e.what());
    } catch (const std::invalid_argument& e) {
      daq.close();
      throw UserError(e.what());
    }
    rt::RunOptions ro;
    ro.realtime = o.realtime;
    try {
      s = rt::run(cfg, std::move(data), daq, clock, *sink, ro);
    } catch (const rt::ScheduleError& e) {
      daq.close();
      throw UserError(e.what());
    } catch (const std::runtime_error& e) {
      daq.close();
      if (!sink->ok()) throw UserError(o.output + ": writing the run log failed: " + e.what());
      throw UserError(e.what());
    }
    // close() zeroes once more if the exit path's zero was not confirmed (the DAQ stayed active)
    const bool still_active = daq.state() == rt::DaqState::active;
    const rt::DaqStatus closed = daq.close();
    if (still_active) {
      ++s.zero_attempts;
      if (closed == rt::DaqStatus::ok) s.zero_confirmed = true;
      else s.zero_error = daq.error_message();
    }
    if (!sink->ok()) s.log_failed = true;
  }
  for (const std::string& w : s.warnings) std::cerr << "smactl run: warning: " << w << "\n";
  // the log's tracking error as `simulate` and `report` state it (trajectories/tracking.hpp),
  // from the file just written, not the loop's running sums (those include the preparation)
  s.tracking.clear();
  std::vector<std::string> definitions;
  // (a schedule without a reference for every output leaves NaN in the log's ref_ columns,
  // which the CSV reader refuses: such a run has no tracking error to state)
  if (s.log_rows > s.log_rows_lost && schedule.ref_columns.size() == cfg.outputs.size()) {
    try {
      const tr::CsvTable log = tr::read_csv_file(o.output);
      const double prep_s = tr::preparation_of(log.metadata, o.output);
      for (const rt::OutputConfig& out : cfg.outputs) {
        const tr::TrackingError e =
            tr::tracking_error_after(log.columns, log.rows, out.name + "_" + out.file_unit, prep_s);
        if (e.samples == 0) continue;
        s.tracking.push_back({out.name + "_" + out.file_unit, e.rms, e.max_abs, e.samples});
        definitions.push_back(e.definition());
      }
    } catch (const std::exception& e) {
      throw UserError(o.output + ": reading the run log back for its tracking error: " + e.what());
    }
  }
  nlohmann::ordered_json j = summary_json(s, o, rig.name);
  for (std::size_t i = 0; i < s.tracking.size(); ++i)
    j["tracking"][s.tracking[i].output]["error"] = definitions[i];
  if (camera_daq) j["camera_rescans"] = camera_daq->rescans();
  if (o.json) {
    std::cout << j.dump() << "\n";
  } else {
    std::cout << "run: rig '" << rig.name << "' on " << o.daq << ", " << s.ticks << "/" << s.schedule_rows
              << " ticks at " << rig.sample_rate_Hz << " Hz -> " << o.output << ": " << s.outcome << "\n";
    if (camera_daq) {
      std::cout << "  curvatures from camera " << o.camera << " (" << camera_daq->rescans() << " full rescans)\n";
    }
    for (const rt::TrackingSummary& t : s.tracking) {
      std::cout << "  tracking error " << t.output << ": RMS " << t.rms << ", max " << t.max_abs
                << " of " << j["tracking"][t.output]["error"].get<std::string>() << "\n";
    }
    std::cout << "  saturated " << s.saturated_s << " s; lateness p50 " << s.late_p50_us << " us, p99 "
              << s.late_p99_us << " us, max " << s.late_max_us << " us; overruns " << s.overruns << "\n";
    std::cout << "  max estimated wire temperature " << s.max_estimated_temperature_C << " C; " << s.events
              << " safety events (see '# event:' lines in the log)\n";
  }
  if (!s.zero_confirmed) {
    throw UserError("run " + s.outcome + "; zero current NOT confirmed: " + daq.name() + " did not confirm the zero write in " +
                    std::to_string(s.zero_attempts) + " attempts (" + s.zero_error +
                    "): the DA may still hold the last current: switch the amplifier off; log " + o.output);
  }
  if (s.log_failed) {
    throw UserError("run " + s.outcome + "; zero current written to every channel (confirmed by the DAQ); " + o.output +
                    ": writing the run log failed (disk full?): the log is complete only up to its last flush");
  }
  if (!s.completed) {
    throw UserError("run stopped (" + s.outcome + "); zero current written to every channel (confirmed by the DAQ); log " +
                    o.output);
  }
}

}  // namespace

void add_run_commands(CLI::App& app) {
  auto o = std::make_shared<RunOptions>();
  auto* r = app.add_subcommand("run", "Play a schedule on the rig through a DAQ backend, with PI feedback and safety");
  r->add_option("--rig", o->rig, "Rig file or built-in rig")->required();
  r->add_option("--schedule", o->schedule, "Schedule CSV (smactl-schedule/1)")->required()->check(CLI::ExistingFile);
  r->add_option("--daq", o->daq, "sim | sim-remote[:[HOST:]PORT] | comedi:/dev/comediN")->capture_default_str();
  r->add_option("--pace", o->pace, "sim backend: simulated (as fast as it computes) or realtime")
      ->check(CLI::IsMember({"simulated", "realtime"}))
      ->capture_default_str();
  r->add_option("--controller", o->controller, "ol (open loop alone), pi (PI alone), ol+pi")
      ->check(CLI::IsMember({"ol", "pi", "ol+pi"}))
      ->capture_default_str();
  r->add_option("--pi-reference", o->pi_reference,
                "With ol+pi: what the PI follows: desired (ref_*), planned (the schedule's pred_*), "
                "auto (planned for Ipopt schedules)")
      ->check(CLI::IsMember({"auto", "desired", "planned"}))
      ->capture_default_str();
  r->add_option("--schedule-current", o->schedule_current,
                "A schedule above the current limits: refuse or clamp (default: the rig's safety.schedule_current)")
      ->check(CLI::IsMember({"refuse", "clamp"}));
  r->add_option("--fault", o->faults,
                "Inject a fault on a sim backend: read-error@TICK, write-error@TICK, stuck@TICK, jump@TICK:VALUE_SI, "
                "stall@TICK:SECONDS ([xCOUNT] after TICK repeats it)");
  r->add_option("--camera", o->camera,
                "Frame rigs: curvatures from the camera instead of the DAQ: dir:PATH (replay *.pgm/*.png frames, "
                "one per tick), v4l2:/dev/videoN, or synthetic (renders the simulated plant's true shape each tick: "
                "only with --daq sim)");
  r->add_option("--timeout-s", o->timeout_s, "sim-remote: reply timeout")->check(finite_number(false))->capture_default_str();
  r->add_flag("--realtime", o->realtime, "SCHED_FIFO and mlockall (warns and continues when not permitted)");
  r->add_option("-o,--output", o->output, "Run log CSV")->required();
  r->add_flag("--json", o->json, "Print a one-object JSON summary");
  r->callback([o] { run_run(*o); });
}

}  // namespace smactl::cli
