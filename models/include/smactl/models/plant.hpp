// The simulated plants of the five thesis rigs (chapters 3-5), built from a rig file:
//   mass on a wire        M q_dd + b q_d - M g = -f                         (3.1)
//   bias spring           M q_dd + b q_d - M g = k_s (Dl_pr - q) - f        (3.11, 3.13)
//   differential pair     M q_dd + b q_d - M g = f_2 - f_1                  (3.16)
//   two-link finger       M(phi) phi_dd + B + g = [R (f_11 - f_12), R (f_21 - f_22)] + J^T F
//                                                                     (4.4-4.7, App. A)
//   SMA-PP beam / frame   D J Psi = 2 d (f_t - f_b) with a 2D thermal FEM     (5.28, 5.33)
// Every free wire heats by 2.39 (exact under zero-order hold) and follows the hysteresis model
// of chapter 2 at every internal step. Channels carry currents; a signed channel heats its
// first wire with positive and its second with negative current (3.15). Outputs in SI (m, rad,
// 1/m); q is the wire's elongation l - l_ref (§3.2).
#pragma once

#include <smactl/models/rig.hpp>
#include <smactl/models/wire.hpp>

#include <array>

#include <memory>
#include <span>
#include <string>
#include <vector>

namespace smactl::models {

struct ChannelInfo {
  std::string name;   ///< current_<name>_A in files
  bool is_signed = false;
  std::vector<int> positive_wires, negative_wires;  ///< wires heated by each sign
  int output = 0;           ///< the output this channel's feedback acts on
  double output_sign = 1;   ///< sign of d(output)/du: -1 where heating shortens q (§3.2)
};

struct OutputInfo {
  std::string name;        ///< e.g. "q"
  std::string file_unit;   ///< "mm", "rad", "per_m": the column is <name>_<file_unit>
  double file_per_si = 1;  ///< value in the file = SI value * file_per_si
};

/// What one wire is doing, for logs and tests.
struct WireReport {
  double temperature_C = 0, m = 0, xi = 0, strain = 0, stress_Pa = 0, force_N = 0;
  bool slack = false;  ///< a free wire cannot push: at zero force below its zero-stress length
};

class Plant {
 public:
  virtual ~Plant() = default;
  const std::vector<ChannelInfo>& channels() const { return channels_; }
  const std::vector<OutputInfo>& outputs() const { return outputs_; }
  const std::vector<std::string>& wire_names() const { return wire_names_; }

  /// Back to the rig at rest at ambient temperature (§3.2, §3.4.1, §4.6, §5.2: 5.24).
  virtual void reset() = 0;
  /// Integrates over dt with constant channel currents (A), at the plant's internal step.
  virtual void advance(std::span<const double> channel_currents_A, double dt_s) = 0;
  /// True (not sampled) outputs, SI.
  virtual void outputs_si(std::span<double> y) const = 0;
  virtual void wire_reports(std::span<WireReport> out) const = 0;
  double time_s() const { return time_s_; }
  /// Free wires driving degrees of freedom (mass .. finger), not the beam.
  bool is_wire_driven() const { return wire_driven_; }

 protected:
  bool wire_driven_ = false;
  std::vector<ChannelInfo> channels_;
  std::vector<OutputInfo> outputs_;
  std::vector<std::string> wire_names_;
  double time_s_ = 0;
};

/// The plant of a rig. With `apply_mismatch` the rig's mismatch section perturbs it (the truth
/// of the virtual rig); without, it is the model the optimiser and the open loop use.
std::unique_ptr<Plant> make_plant(const Rig& rig, bool apply_mismatch);

/// The material a wire of the plant uses: the rig's, with the transformation stresses moved by
/// offset_MPa along the elastic lines of the pure phases (the austenite and martensite lines
/// stay; the four vertices move by offset in stress and by offset / modulus in strain, moduli
/// taken at the rig's ambient temperature).
Material shifted_transformation_stresses(const Material& m, double offset_MPa, double at_C);

/// The rig whose nominal model is its own virtual plant: the mismatch folded into the
/// parameters (ambient, the wires' tau and c, the transformation stresses, the beam's H) and none
/// left (the seed stays: same sensor noise). For studies of how much of a run's error is model
/// error, e.g. an Ipopt schedule made for the true plant (`smactl schedule --fold-mismatch`).
/// Throws RigError for mismatches with random parts (the sigmas) or a pre-strain offset: those
/// differ per wire or are not a parameter of the rig file.
Rig with_mismatch_folded_in(const Rig& rig);

/// Zero-stress state of a wire pre-strained at ambient temperature (Prestrain), with
/// prestrain_offset added to the strain. Throws RigError if no admissible state has that strain.
WireState<double> prestrained_state(const Material& m, const Prestrain& p, double ambient_C,
                                    double prestrain_offset, double* strain_out);

/// Linearised stiffness of a one-degree-of-freedom rig at its current state: the derivative of
/// the total restoring force with respect to q at fixed wire temperatures, one-sided in the
/// direction `dq_sign` (the branch the motion takes), N/m. Available for mass, bias spring and
/// differential plants; for the finger per joint (N m/rad) with the other joint fixed.
double restoring_stiffness(const Plant& plant, int dof, double dq_sign, double step);
/// Mass (kg) or joint inertia M_ii (kg m^2) of a degree of freedom at the current state.
double generalized_inertia(const Plant& plant, int dof);

/// How a free wire of a wire-driven plant (mass .. finger) sits in the mechanism: its length is
/// l = length0_m + sum_j gain_m[j] x_j over the degrees of freedom x (q in m, phi in rad), so
/// it pulls on x_j with the generalised force -gain_m[j] f.
struct FreeWireInfo {
  WireGeometry geometry;
  LumpedThermal thermal;
  double length0_m = 0;
  std::array<double, 2> gain_m{0, 0};
  WireState<double> state;  ///< now
  const Material* material = nullptr;
};
/// The free wires of a wire-driven plant, in wire_names() order (throws for the beam).
std::vector<FreeWireInfo> free_wires(const Plant& plant);
/// The generalised forces other than the wires' on a plant at rest at position x and time t:
/// gravity, springs, a rig's tip load (N for q, N m for phi).
std::array<double, 2> static_load(const Plant& plant, double t_s, const std::array<double, 2>& x);
/// What moving along a path adds to static_load at position x, velocity v (m/s, rad/s) and
/// acceleration a (m/s^2, rad/s^2): the damping and velocity terms less the inertia M(x) a
/// (3.1 with the rig's damping; the finger's 4.4), so that the wires' generalised force balances
/// static_load + motion_load (N for q, N m for phi; zero at rest).
std::array<double, 2> motion_load(const Plant& plant, double t_s, const std::array<double, 2>& x,
                                  const std::array<double, 2>& v, const std::array<double, 2>& a);
/// Green-Lagrange strain of a wire embedded in a beam at offset_m from the neutral axis
/// (negative: above it) when the beam bends to curvature psi; e0 is its strain at embedding:
/// stretch sqrt(1 + 2 e0)(1 + offset psi) (2.19, §5.3).
double embedded_wire_strain(double prestrain, double offset_m, double psi_per_m);

/// The plant's degrees of freedom now (q in m, or phi1, phi2 in rad).
std::array<double, 2> positions(const Plant& plant);

}  // namespace smactl::models
