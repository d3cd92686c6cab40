// A rig file (YAML, format smactl-rig/1, docs/formats.md): one of the five thesis systems with
// its geometry, plant, thermal data, limits, PI gains, sample rate, sensors and the mismatch
// between the simulated plant and the model (thesis chapters 3-5).
#pragma once

#include <smactl/models/beam_thermal.hpp>
#include <smactl/models/finger.hpp>
#include <smactl/models/material.hpp>

#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace smactl::models {

/// A user-facing error in a rig file; what() names the file, line, column, key and value.
class RigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class RigType { mass, bias_spring, differential, finger, beam, frame };
const char* to_string(RigType t);

/// How a differential pair is driven: one amplifier whose sign picks the heated wire (3.15), a
/// signed channel `pair`; or one amplifier per wire (`amplifier: per-wire`), two unsigned channels
/// `wire1`, `wire2` that may both be heated at once (the antagonist pre-heated, docs/ipopt.md).
enum class Amplifier { single, per_wire };

/// A free NiTi wire in air: geometry and the lumped thermal model 2.39.
struct WireParameters {
  double l_ref_m = 0;       ///< unloaded austenite length at room temperature (§3.2)
  double area_m2 = 0;       ///< A_ref
  double tau_s = 0;         ///< thermal time constant
  double c_K_per_A2 = 0;    ///< steady temperature rise per A^2
};

/// How a wire is set before installation: at zero stress and ambient temperature, either with a
/// martensite fraction (§3.4: m = 0.5) or with a strain (§5.3: e0 = 2.2 %).
struct Prestrain {
  std::optional<double> martensite_fraction;
  std::optional<double> strain;
};

struct BiasSpring {
  double stiffness_N_per_m = 0;  ///< k_s (3.13)
  double pretension_m = 0;       ///< Delta l_pr (3.13)
};

struct FingerParameters {
  FingerGeometry geometry;
  double wire_length_m = 0;              ///< l_m, each wire half at phi = phi_m (assumption)
  std::array<double, 2> damping_ratio{};  ///< §4.2 impulse test: 0.08, 0.09
  std::optional<TipSpringLoad> tip_load;  ///< §4.7.3
};

struct BeamParameters {
  BeamCrossSection section;
  BeamThermalProperties thermal;
  double matrix_modulus_Pa = 1.5e9;  ///< D (Table 5.9)
  double length_m = 0.166;           ///< L (§5.3); 0.105 m between frame corner markers (§5.5)
  int mesh_refinement = 2;
  double thermal_step_s = 0.02;      ///< implicit Euler step of the FEM (5.28)
};

/// Perturbations of the simulated plant away from the model the optimiser uses. Fixed offsets
/// and scales apply to every wire; the *_sigma entries draw an independent extra perturbation
/// per wire from a normal distribution seeded with `seed`, so every run is reproducible.
struct Mismatch {
  std::uint64_t seed = 1;
  double ambient_offset_K = 0;
  double tau_scale = 1, c_scale = 1;      ///< lumped wires (2.39)
  double heat_transfer_scale = 1;         ///< beam: H (5.25)
  double transformation_stress_offset_MPa = 0;
  double prestrain_offset = 0;            ///< added to the pre-strain (strain)
  double tau_rel_sigma = 0, c_rel_sigma = 0, transformation_stress_sigma_MPa = 0,
         prestrain_sigma = 0;
  bool any() const;
};

/// Sampling of one output: quantisation step (0 = none) and Gaussian noise, SI units.
struct SensorParameters {
  double resolution = 0;
  double noise_sigma = 0;
};

/// PI feedback per channel (3.6): u_fb = -Kp e - Kp/ti int e, u = I^2.
struct PiGains {
  double kp = 0;    ///< A^2 per output unit (SI: per m, per rad, per 1/m)
  double ti_s = 0;
};

struct Limits {
  double max_current_A = 1.0;
  double max_temperature_C = 100.0;
  double max_heating_rate_K_per_s = 50.0;
  /// Sustained-current limit per channel where the host would melt (the beam, 0.7 A, §6):
  /// the exponentially weighted RMS sqrt(s_k), s_{k+1} = a s_k + (1 - a) I_k^2,
  /// a = exp(-dt / sustained_window_s), s_0 = 0, must stay <= this. Infinity: no limit.
  double max_sustained_current_A = std::numeric_limits<double>::infinity();
  double sustained_window_s = 10.0;  ///< time constant of that RMS
};

/// The frame's camera (thesis §5.5.1, eq. 5.36-5.41): one camera sees the frame directly and
/// through a mirror; parsed from the rig file's `camera:` section (frame rigs only), SI units.
/// runtime/camera (docs/camera.md) uses it; the marker spacing is beam.length_mm / 2.
struct CameraParameters {
  double distance_S_m = 1.730;        ///< S, lens to the origin O on the mirror (5.36)
  double lens_to_ccd_B_m = 0.050;     ///< B, lens to the CCD plane (5.36)
  double pixel_size_m = 11e-6;        ///< d_p (5.41)
  int image_width_px = 512, image_height_px = 512;
  std::array<double, 2> principal_point_px{256, 256};  ///< optical axis in the image (x right, y down)
  double frame_angle_rad = 0.785398163397448;  ///< frame plane to the optical axis (5.39: 45 deg)
  double marker_diameter_m = 7e-3;    ///< d_m (5.41)
  double frame_offset_m = 0.012;      ///< near (marker 1) edge of the frame from the mirror
  double frame_height_m = 0;          ///< frame centre line above the optical axis
  int threshold_grey = 127;           ///< marker pixels have grey >= this (0 black, 255 white)
  int search_window_px = 41;          ///< side of the per-marker search window
};

/// One analog channel of the rig's DAQ card (comedi numbering) and its scaling to physical
/// units: value (file unit: mm, rad, per_m, A) = offset + per_volt * volts (docs/runtime.md).
struct DaqChannelSpec {
  int subdevice = -1, channel = 0, range = 0;  ///< subdevice -1: not mapped
  std::string aref = "ground";  ///< ground, common, diff, other
  double offset = 0;            ///< file units at 0 V
  double per_volt = 1;          ///< file units per volt
};
/// A sensor input: its channel, the range of readings it can credibly give and the largest
/// credible change per sample (file units; absent: not checked).
struct DaqInputSpec {
  DaqChannelSpec channel;
  std::optional<std::array<double, 2>> valid;
  std::optional<double> max_step;
};
/// The rig file's `daq:` section: inputs per output name, outputs per channel name.
struct DaqSpec {
  std::string device;            ///< e.g. /dev/comedi0 (empty: give it with --daq comedi:DEV)
  std::string calibration_file;  ///< comedi soft-calibration file (empty: the device default)
  std::vector<std::pair<std::string, DaqInputSpec>> inputs;
  std::vector<std::pair<std::string, DaqChannelSpec>> outputs;
};
/// The rig file's `safety:` section (policies warn | hold | stop, docs/runtime.md).
struct SafetySpec {
  std::string schedule_current = "refuse";  ///< refuse | clamp a schedule above the limits
  std::string temperature = "stop";         ///< estimate (2.39) above limits.max_temperature_C
  std::string sensor_range = "stop";
  std::string sensor_jump = "stop";
  std::string sensor_stuck = "warn";
  int stuck_ticks = 0;                      ///< 0: 2 s of samples, at least 40
  double stuck_min_change_A = 0.2;
  std::string tracking_error = "warn";
  std::vector<std::optional<double>> max_tracking_error;  ///< per output, file units
  std::string overruns = "stop";
  int max_overruns = 10;
  std::string daq_error = "stop";
  double estimate_tau_s = 0, estimate_c_K_per_A2 = 0;  ///< lumped estimate where no wire: section
};

struct Rig {
  std::string name;
  std::string source;   ///< file it came from (for messages)
  RigType type = RigType::mass;
  Material material;
  double ambient_C = 22.0;
  double sample_rate_Hz = 20.0;
  double internal_step_s = 2e-4;   ///< plant integration step, independent of the sample rate
  double da_resolution_A = 5e-4;   ///< §3.2.1: 0.5 mA
  Limits limits;

  // mass, bias spring, differential: one translational degree of freedom
  WireParameters wire;            ///< all lumped wires of the rig (mass .. finger)
  double mass_kg = 0;
  double damping_N_s_per_m = 0;
  std::optional<BiasSpring> spring;
  Prestrain prestrain;            ///< differential, finger, beam
  Amplifier amplifier = Amplifier::single;  ///< differential only
  std::optional<FingerParameters> finger;
  std::optional<BeamParameters> beam;   ///< beam and frame (four identical beams)
  std::optional<CameraParameters> camera;  ///< frame: the `camera:` section, if present

  std::vector<PiGains> pi;              ///< one per channel
  std::vector<SensorParameters> sensors; ///< one per measured output
  Mismatch mismatch;
  std::vector<std::string> assumptions;
  std::optional<DaqSpec> daq;           ///< `daq:` (the runtime's hardware mapping)
  SafetySpec safety;                    ///< `safety:` (defaults when absent)

  int channel_count() const;
  int output_count() const;
  /// current_<name>_A of each channel, in the plant's order (pi: and daq.outputs: keys too)
  std::vector<std::string> channel_names() const;
};

/// Parses a rig file's text; `source` names it in errors, `base_dir` resolves a relative
/// material path.
Rig parse_rig(const std::string& yaml_text, const std::string& source,
              const std::string& base_dir = ".");
Rig load_rig_file(const std::string& path);
/// A rig file path, or the name of a built-in rig (mass, bias-spring, differential, finger,
/// beam, frame: the files in examples/rigs/, compiled in).
Rig resolve_rig(const std::string& name_or_path);
std::vector<std::string> builtin_rig_names();

}  // namespace smactl::models
