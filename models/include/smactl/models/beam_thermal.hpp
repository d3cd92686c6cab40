// 2D thermal finite-element model of the cross-section of the SMA-polypropylene beam (thesis
// §5.3.4, eq. 5.17-5.28): C theta_dot + Lambda theta = R + Q on half the section, 8-node
// quadratic quadrilaterals, implicit Euler in time. Temperatures in deg C, everything else SI and
// per unit length of beam.
#pragma once

#include <Eigen/Core>
#include <Eigen/Sparse>

#include <array>
#include <functional>
#include <vector>

namespace smactl::models {

/// Cross-section of §5.3 (Table 5.9 geometry), lengths in m. Four wires: two at y = +d, two at
/// y = -d, centred at x = +-wire_centre_x.
struct BeamCrossSection {
  double width_m = 8.5e-3, thickness_m = 1.6e-3;
  double wire_width_m = 0.6e-3, wire_thickness_m = 0.1e-3;
  double wire_offset_m = 0.7e-3;      ///< d: wire centre to neutral axis
  double wire_centre_x_m = 2.125e-3;  ///< |x| of each wire centre (not in the thesis; W/4 assumed)
  double wire_area_m2() const { return wire_width_m * wire_thickness_m; }
};

/// Table 5.9 and §5.3.2 (H fitted to Fig. 5.4). H = 0 makes the section insulated.
struct BeamThermalProperties {
  double matrix_density_kg_per_m3 = 900, matrix_specific_heat_J_per_kgK = 2500,
         matrix_conductivity_W_per_mK = 0.15;
  double wire_density_kg_per_m3 = 6700, wire_specific_heat_J_per_kgK = 530,
         wire_conductivity_W_per_mK = 56;
  double wire_resistivity_ohm_m = 1.5e-6;
  double heat_transfer_W_per_m2K = 22;
  double ambient_C = 22;
};

enum class BeamSide { top, bottom };

/// Half the cross-section (x in [0, W/2], symmetry plane x = 0 adiabatic) meshed with a
/// structured grid following the wire edges; convection (5.25) on top, bottom and x = W/2. The
/// two wires of a side are in series and carry the same current. `refinement` 1 is the coarse
/// mesh (wires 2 elements across, as in the thesis); each level doubles the subdivisions.
class CrossSectionThermal {
 public:
  CrossSectionThermal(const BeamCrossSection& section, const BeamThermalProperties& props,
                      int refinement, double dt_s);

  void reset(double uniform_C);  ///< all nodes
  void set_temperatures_C(const Eigen::VectorXd& nodal_C);
  /// Steady state of 5.23 for constant currents (Lambda theta = R + Q); needs H > 0. Allocates
  /// (Lambda is factored on the first call).
  void set_steady_state(double current_top_A, double current_bottom_A);
  /// One implicit Euler step of dt with constant currents (5.28); does not allocate.
  void step(double current_top_A, double current_bottom_A);

  double wire_temperature_C(BeamSide side) const;     ///< area average over the wire's elements
  double surface_temperature_C(BeamSide side) const;  ///< at x = 0, y = +-T/2

  // Energy bookkeeping for the full section (both halves), per unit beam length.
  /// int rho c_p (theta - theta_inf) = 1^T C (theta - theta_inf)
  double stored_energy_J_per_m() const;
  double joule_power_W_per_m(double current_top_A, double current_bottom_A) const;
  double convected_power_W_per_m() const;  ///< closed int H (theta - theta_inf)

  int node_count() const { return static_cast<int>(nodes_m_.rows()); }
  int element_count() const { return element_count_; }
  double dt_s() const { return dt_s_; }
  const Eigen::VectorXd& temperatures_C() const { return theta_; }
  const Eigen::MatrixX2d& node_coordinates_m() const { return nodes_m_; }  ///< (x, y) per node

  // The linear system of the half section (5.23), for optimisers:
  // C theta_dot + Lambda theta = I_top^2 source_per_A2(top) + I_bottom^2 source_per_A2(bottom) + Q.
  const Eigen::SparseMatrix<double>& capacity_matrix() const { return capacity_; }
  const Eigen::SparseMatrix<double>& conductance_matrix() const { return conductance_; }
  const Eigen::VectorXd& source_per_A2(BeamSide side) const;
  const Eigen::VectorXd& ambient_load() const { return ambient_load_; }  ///< Q
  /// wire_temperature_C(side) = wire_average_weights(side) . temperatures_C().
  const Eigen::VectorXd& wire_average_weights(BeamSide side) const;

 private:
  double dt_s_, ambient_C_, heat_transfer_W_per_m2K_ = 0, wire_resistance_ohm_per_m_ = 0;
  int element_count_ = 0;
  int surface_node_[2] = {0, 0};
  Eigen::MatrixX2d nodes_m_;
  Eigen::SparseMatrix<double> capacity_, capacity_over_dt_, conductance_;
  // C / dt + Lambda = P^T L D L^T P: the strictly lower part of L, P as indices, D^-1.
  Eigen::SparseMatrix<double> step_factor_l_;
  Eigen::VectorXi step_permutation_;
  Eigen::VectorXd source_[2], wire_weights_[2], ambient_load_, convection_weights_,
      capacity_row_sum_;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> steady_solver_;
  bool steady_factored_ = false;
  Eigen::VectorXd step_inverse_d_, theta_, rhs_, work_;
};

namespace detail {

/// Element data for assemble_rectangle: rho c_p, kappa, and the source group the element's
/// volumetric source belongs to (-1: none).
struct ThermalCell {
  double heat_capacity_J_per_m3K = 0;
  double conductivity_W_per_mK = 0;
  int source_group = -1;
};

/// Which outer edges of the rectangle convect (5.25); the others are adiabatic.
struct ConvectiveEdges {
  bool left = false, right = true, bottom = true, top = true;
};

/// 5.23 assembled on a structured mesh of 8-node serendipity quadrilaterals whose corners lie on
/// the grid lines x_lines_m x y_lines_m. The building block of CrossSectionThermal, exposed for
/// tests. Element nodes: 4 corners counter-clockwise from (x0, y0), then the mid-sides of the
/// bottom, right, top and left edges.
struct RectangleSystem {
  Eigen::MatrixX2d nodes_m;
  std::vector<std::array<int, 8>> elements;
  Eigen::SparseMatrix<double> capacity;          ///< C = int N rho c_p N^T
  Eigen::SparseMatrix<double> conductance;       ///< Lambda = int kappa B B^T + closed int H N N^T
  std::vector<Eigen::VectorXd> unit_sources;     ///< int_group N: R = r * unit_sources[group]
  Eigen::VectorXd convection_weights;            ///< closed int H N: Q = theta_inf * this
  int node_index(int grid_i, int grid_j) const;  ///< node at grid line x_i, y_j (corner)
  int nx = 0, ny = 0;
  std::vector<int> position_to_node;  ///< (2 nx + 1) x (2 ny + 1) positions, -1 at centres
};

RectangleSystem assemble_rectangle(const std::vector<double>& x_lines_m,
                                   const std::vector<double>& y_lines_m,
                                   const std::function<ThermalCell(double, double)>& cell_at_centre,
                                   int source_groups, double heat_transfer_W_per_m2K,
                                   const ConvectiveEdges& edges);

}  // namespace detail
}  // namespace smactl::models
