// A rig file (YAML, format smactl-rig/1, docs/formats.md): one of the five thesis systems with
// its geometry, plant, thermal data, limits, PI gains, sample rate, sensors and the mismatch
// between the simulated plant and the model (thesis chapters 3-5).
#pragma once

#include <smactl/models/beam_thermal.hpp>
#include <smactl/models/finger.hpp>
#include <smactl/models/material.hpp>

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace smactl::models {

/// A user-facing error in a rig file; what() names the file, line, column, key and value.
class RigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class RigType { mass, bias_spring, differential, finger, beam, frame };
const char* to_string(RigType t);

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
  std::optional<FingerParameters> finger;
  std::optional<BeamParameters> beam;   ///< beam and frame (four identical beams)

  std::vector<PiGains> pi;              ///< one per channel
  std::vector<SensorParameters> sensors; ///< one per measured output
  Mismatch mismatch;
  std::vector<std::string> assumptions;

  int channel_count() const;
  int output_count() const;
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
