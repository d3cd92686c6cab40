// Internals of the plants (models/src/plant.cpp), shared with the virtual rig.
#pragma once

#include <smactl/models/plant.hpp>
#include <smactl/models/thesis_wire.hpp>
#include <smactl/models/wire.hpp>

#include <array>
#include <random>
#include <vector>

namespace smactl::models {

inline constexpr double kGravity_m_per_s2 = kStandardGravity_m_per_s2;

/// The per-wire perturbation of one plant wire (Mismatch, drawn in a fixed order).
struct PlantWireDraw {
  double tau_scale = 1, c_scale = 1, stress_offset_MPa = 0, prestrain_offset = 0;
  Material material_for(const Rig& rig) const;
};
PlantWireDraw draw_wire(const Rig& rig, bool apply, std::mt19937_64& rng);

/// A free wire in air: lumped thermal model (2.39) and the hysteresis state.
struct FreeWire {
  struct Evaluation {
    WireState<double> state;
    double strain = 0, stress_Pa = 0, force_N = 0;
    bool slack = false;
  };
  Material material;
  WireGeometry geometry;
  LumpedThermal thermal;
  WireState<double> state;  ///< committed
  Evaluation last;

  /// The wire stretched to length_m at theta_C from the committed state (not committed).
  Evaluation evaluate(double length_m, double theta_C) const;
  void commit(const Evaluation& ev);
  WireReport report() const;
};

FreeWire make_free_wire(const Rig& rig, const WireParameters& wp, const PlantWireDraw& d,
                        double ambient_C);

/// A wire embedded in the beam at a distance from the neutral axis (§5.3).
struct EmbeddedWire : FreeWire {
  double prestrain = 0;  ///< strain at embedding (zero stress)
  Evaluation evaluate(double psi_per_m, double offset_m) const;
};

/// Rigs whose free wires pull on a mechanism with one or two degrees of freedom x; the wire
/// lengths are affine in x: l_w = length0_w + sum_j length_gain_wj x_j.
class WirePlant : public Plant {
 public:
  WirePlant(int dof, double internal_step_s);
  void advance(std::span<const double> currents_A, double dt_s) override;
  void wire_reports(std::span<WireReport> out) const override;
  double restoring_stiffness(int dof, double dq_sign, double step) const;
  std::array<double, 3> inertia_now() const { return inertia(x_); }
  std::vector<FreeWireInfo> wire_info() const;
  std::array<double, 2> static_load_at(double t, const std::array<double, 2>& x) const {
    return static_load(t, x, 1.0);
  }
  std::array<double, 2> position() const { return x_; }
  /// dynamic_load - static_load - M(x) a: what moving at v, a adds to the load (models::motion_load)
  std::array<double, 2> motion_load_at(double t, const std::array<double, 2>& x, const std::array<double, 2>& v,
                                       const std::array<double, 2>& a) const {
    const std::array<double, 2> d = dynamic_load(t, x, v), s = static_load(t, x, 1.0);
    const std::array<double, 3> M = inertia(x);
    if (dof_ == 1) return {d[0] - s[0] - M[0] * a[0], 0.0};
    return {d[0] - s[0] - M[0] * a[0] - M[1] * a[1], d[1] - s[1] - M[1] * a[0] - M[2] * a[1]};
  }

 protected:
  /// M (1 dof: [M, 0, 0]; 2 dof: [M11, M12, M22])
  virtual std::array<double, 3> inertia(const std::array<double, 2>& x) const = 0;
  /// Generalised forces other than the wires' at rest (gravity, springs, loads), times scale.
  virtual std::array<double, 2> static_load(double t, const std::array<double, 2>& x,
                                            double scale) const = 0;
  /// All generalised forces other than the wires' (with damping and velocity terms).
  virtual std::array<double, 2> dynamic_load(double t, const std::array<double, 2>& x,
                                             const std::array<double, 2>& v) const = 0;

  void wire_lengths(const std::array<double, 2>& x, std::vector<double>& l) const;
  std::array<double, 2> wire_generalized_force(const std::array<double, 2>& x, bool commit);
  /// Static equilibrium at the wires' temperatures from the committed states.
  void solve_static(double load_scale);
  /// Loads applied slowly from zero (the rig assembled at rest): `steps` quasi-static steps.
  void settle_under_load(int steps);

  Rig rig_;
  bool mismatch_ = false;
  int dof_;
  double internal_step_s_;
  std::vector<FreeWire> wires_;
  std::vector<double> length0_;
  std::vector<std::array<double, 2>> length_gain_;
  std::vector<double> wire_current_A_;
  std::array<double, 2> x_{0, 0}, v_{0, 0};
  std::array<std::array<double, 2>, 2> bracket_{};
};

}  // namespace smactl::models
