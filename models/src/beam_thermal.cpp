#include <smactl/models/beam_thermal.hpp>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

namespace smactl::models {
namespace {

[[noreturn]] void fail(const char* where, const char* name, double value, const char* rule) {
  std::ostringstream os;
  os << where << ": " << name << " = " << value << " " << rule;
  throw std::invalid_argument(os.str());
}

void require_positive(const char* where, const char* name, double v) {
  if (!(v > 0) || !std::isfinite(v)) fail(where, name, v, "must be a positive finite number");
}

// 8-node serendipity quadrilateral on [-1, 1]^2: corners counter-clockwise from (-1, -1), then the
// mid-sides of the edges eta = -1, xi = 1, eta = 1, xi = -1.
constexpr double kNodeXi[8] = {-1, 1, 1, -1, 0, 1, 0, -1};
constexpr double kNodeEta[8] = {-1, -1, 1, 1, -1, 0, 1, 0};

using Vec8 = Eigen::Matrix<double, 8, 1>;
using Mat8 = Eigen::Matrix<double, 8, 8>;

struct ShapeAt {
  Vec8 n, dxi, deta;
};

ShapeAt shape(double xi, double eta) {
  ShapeAt s;
  for (int i = 0; i < 8; ++i) {
    const double a = kNodeXi[i], b = kNodeEta[i];
    if (a != 0 && b != 0) {
      s.n[i] = 0.25 * (1 + xi * a) * (1 + eta * b) * (xi * a + eta * b - 1);
      s.dxi[i] = 0.25 * a * (1 + eta * b) * (2 * xi * a + eta * b);
      s.deta[i] = 0.25 * b * (1 + xi * a) * (xi * a + 2 * eta * b);
    } else if (a == 0) {
      s.n[i] = 0.5 * (1 - xi * xi) * (1 + eta * b);
      s.dxi[i] = -xi * (1 + eta * b);
      s.deta[i] = 0.5 * (1 - xi * xi) * b;
    } else {
      s.n[i] = 0.5 * (1 + xi * a) * (1 - eta * eta);
      s.dxi[i] = 0.5 * a * (1 - eta * eta);
      s.deta[i] = -eta * (1 + xi * a);
    }
  }
  return s;
}

// 3-point Gauss-Legendre on [-1, 1]: exact to degree 5, so for the quartic (per direction)
// integrands of C, Lambda and the edge terms on rectangles.
const double kGaussX[3] = {-std::sqrt(0.6), 0.0, std::sqrt(0.6)};
constexpr double kGaussW[3] = {5.0 / 9, 8.0 / 9, 5.0 / 9};

// Reference-element integrals; an axis-parallel rectangle of size hx x hy maps affinely with
// det J = hx hy / 4, d/dx = (2 / hx) d/dxi, d/dy = (2 / hy) d/deta.
struct ReferenceIntegrals {
  Mat8 mass, stiff_xx, stiff_yy;  // int N N^T, int N_xi N_xi^T, int N_eta N_eta^T (3x3 Gauss)
  Vec8 load;                      // int N
  Mat8 edge_mass[4];              // bottom, right, top, left: int N N^T ds / (ds/dt), 3 points
  Vec8 edge_load[4];
};

ReferenceIntegrals reference_integrals() {
  ReferenceIntegrals r;
  r.mass.setZero();
  r.stiff_xx.setZero();
  r.stiff_yy.setZero();
  r.load.setZero();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      const ShapeAt s = shape(kGaussX[i], kGaussX[j]);
      const double w = kGaussW[i] * kGaussW[j];
      r.mass += w * s.n * s.n.transpose();
      r.stiff_xx += w * s.dxi * s.dxi.transpose();
      r.stiff_yy += w * s.deta * s.deta.transpose();
      r.load += w * s.n;
    }
  }
  for (int e = 0; e < 4; ++e) {
    r.edge_mass[e].setZero();
    r.edge_load[e].setZero();
    for (int g = 0; g < 3; ++g) {
      const double t = kGaussX[g];
      const ShapeAt s = e == 0   ? shape(t, -1)
                        : e == 1 ? shape(1, t)
                        : e == 2 ? shape(t, 1)
                                 : shape(-1, t);
      r.edge_mass[e] += kGaussW[g] * s.n * s.n.transpose();
      r.edge_load[e] += kGaussW[g] * s.n;
    }
  }
  return r;
}

void require_increasing(const std::vector<double>& lines, const char* name) {
  if (lines.size() < 2)
    fail("rectangle mesh", name, static_cast<double>(lines.size()),
         "grid lines given, need at least 2");
  for (std::size_t i = 1; i < lines.size(); ++i) {
    if (!(lines[i] > lines[i - 1]) || !std::isfinite(lines[i]) || !std::isfinite(lines[i - 1])) {
      fail("rectangle mesh", name, lines[i], "must be finite and strictly increasing");
    }
  }
}

// Splits each segment [b_k, b_k+1] into n_k equal parts.
std::vector<double> grid_lines(const std::vector<double>& breaks, const std::vector<int>& n) {
  std::vector<double> lines{breaks.front()};
  for (std::size_t k = 0; k + 1 < breaks.size(); ++k) {
    for (int i = 1; i <= n[k]; ++i) {
      lines.push_back(i == n[k] ? breaks[k + 1]
                                : breaks[k] + (breaks[k + 1] - breaks[k]) * i / n[k]);
    }
  }
  return lines;
}

// Subdivisions of one segment at refinement 1: elements no longer than kBaseSize_m, at least
// `minimum`; each further refinement level doubles them.
constexpr double kBaseSize_m = 0.5e-3;
int divisions(double length_m, int minimum, int refinement) {
  const int base = std::max(minimum, static_cast<int>(std::ceil(length_m / kBaseSize_m - 1e-9)));
  return base << (refinement - 1);
}

constexpr int kMaxRefinement = 6;

}  // namespace

namespace detail {

int RectangleSystem::node_index(int grid_i, int grid_j) const {
  return position_to_node[static_cast<std::size_t>(2 * grid_i + (2 * nx + 1) * (2 * grid_j))];
}

RectangleSystem assemble_rectangle(const std::vector<double>& x_lines_m,
                                   const std::vector<double>& y_lines_m,
                                   const std::function<ThermalCell(double, double)>& cell_at_centre,
                                   int source_groups, double heat_transfer_W_per_m2K,
                                   const ConvectiveEdges& edges) {
  require_increasing(x_lines_m, "x_lines_m");
  require_increasing(y_lines_m, "y_lines_m");
  if (source_groups < 0) fail("rectangle mesh", "source_groups", source_groups, "must be >= 0");
  if (!(heat_transfer_W_per_m2K >= 0) || !std::isfinite(heat_transfer_W_per_m2K)) {
    fail("rectangle mesh", "heat_transfer_W_per_m2K", heat_transfer_W_per_m2K,
         "must be a non-negative finite number");
  }
  RectangleSystem sys;
  sys.nx = static_cast<int>(x_lines_m.size()) - 1;
  sys.ny = static_cast<int>(y_lines_m.size()) - 1;
  const int px = 2 * sys.nx + 1, py = 2 * sys.ny + 1;
  const auto coordinate = [](const std::vector<double>& lines, int p) {
    return p % 2 == 0 ? lines[p / 2] : 0.5 * (lines[p / 2] + lines[p / 2 + 1]);
  };
  sys.position_to_node.assign(static_cast<std::size_t>(px) * py, -1);
  int n = 0;
  for (int j = 0; j < py; ++j) {
    for (int i = 0; i < px; ++i) {
      if (i % 2 == 0 || j % 2 == 0) sys.position_to_node[i + px * j] = n++;
    }
  }
  sys.nodes_m.resize(n, 2);
  for (int j = 0; j < py; ++j) {
    for (int i = 0; i < px; ++i) {
      const int k = sys.position_to_node[i + px * j];
      if (k >= 0) sys.nodes_m.row(k) << coordinate(x_lines_m, i), coordinate(y_lines_m, j);
    }
  }

  static const ReferenceIntegrals ref = reference_integrals();
  std::vector<Eigen::Triplet<double>> c_triplets, l_triplets;
  c_triplets.reserve(static_cast<std::size_t>(64) * sys.nx * sys.ny);
  l_triplets.reserve(static_cast<std::size_t>(64) * sys.nx * sys.ny + 128 * (sys.nx + sys.ny));
  sys.unit_sources.assign(static_cast<std::size_t>(source_groups), Eigen::VectorXd::Zero(n));
  sys.convection_weights = Eigen::VectorXd::Zero(n);
  const double h_conv = heat_transfer_W_per_m2K;
  for (int ey = 0; ey < sys.ny; ++ey) {
    for (int ex = 0; ex < sys.nx; ++ex) {
      const int i0 = 2 * ex, j0 = 2 * ey;
      const int pos[8][2] = {{i0, j0},     {i0 + 2, j0},     {i0 + 2, j0 + 2}, {i0, j0 + 2},
                             {i0 + 1, j0}, {i0 + 2, j0 + 1}, {i0 + 1, j0 + 2}, {i0, j0 + 1}};
      std::array<int, 8> el;
      for (int a = 0; a < 8; ++a) el[a] = sys.position_to_node[pos[a][0] + px * pos[a][1]];
      sys.elements.push_back(el);

      const double hx = x_lines_m[ex + 1] - x_lines_m[ex], hy = y_lines_m[ey + 1] - y_lines_m[ey];
      const ThermalCell cell = cell_at_centre(0.5 * (x_lines_m[ex] + x_lines_m[ex + 1]),
                                              0.5 * (y_lines_m[ey] + y_lines_m[ey + 1]));
      require_positive("rectangle mesh cell", "heat_capacity_J_per_m3K",
                       cell.heat_capacity_J_per_m3K);
      require_positive("rectangle mesh cell", "conductivity_W_per_mK", cell.conductivity_W_per_mK);
      if (cell.source_group < -1 || cell.source_group >= source_groups) {
        fail("rectangle mesh cell", "source_group", cell.source_group,
             "must be -1 or a group below source_groups");
      }
      const double det_j = 0.25 * hx * hy;
      const Mat8 me = cell.heat_capacity_J_per_m3K * det_j * ref.mass;  // 5.17: int N rho c_p N^T
      Mat8 ke = cell.conductivity_W_per_mK *
                (hy / hx * ref.stiff_xx + hx / hy * ref.stiff_yy);  // 5.17: int kappa B B^T
      // 5.25 on convecting edges: H N N^T into Lambda, H N into the weights of Q.
      const bool on_edge[4] = {edges.bottom && ey == 0, edges.right && ex == sys.nx - 1,
                               edges.top && ey == sys.ny - 1, edges.left && ex == 0};
      for (int e = 0; e < 4; ++e) {
        if (!on_edge[e]) continue;
        const double ds = 0.5 * (e % 2 == 0 ? hx : hy);
        ke += h_conv * ds * ref.edge_mass[e];
        for (int a = 0; a < 8; ++a)
          sys.convection_weights[el[a]] += h_conv * ds * ref.edge_load[e][a];
      }
      for (int a = 0; a < 8; ++a) {
        for (int b = 0; b < 8; ++b) {
          c_triplets.emplace_back(el[a], el[b], me(a, b));
          l_triplets.emplace_back(el[a], el[b], ke(a, b));
        }
      }
      if (cell.source_group >= 0) {
        auto& r = sys.unit_sources[static_cast<std::size_t>(cell.source_group)];
        for (int a = 0; a < 8; ++a) r[el[a]] += det_j * ref.load[a];  // 5.17: int N r
      }
    }
  }
  sys.capacity.resize(n, n);
  sys.capacity.setFromTriplets(c_triplets.begin(), c_triplets.end());
  sys.conductance.resize(n, n);
  sys.conductance.setFromTriplets(l_triplets.begin(), l_triplets.end());
  return sys;
}

}  // namespace detail

CrossSectionThermal::CrossSectionThermal(const BeamCrossSection& s, const BeamThermalProperties& p,
                                         int refinement, double dt_s)
    : dt_s_(dt_s), ambient_C_(p.ambient_C) {
  const char* sec = "beam cross-section";
  require_positive(sec, "width_m", s.width_m);
  require_positive(sec, "thickness_m", s.thickness_m);
  require_positive(sec, "wire_width_m", s.wire_width_m);
  require_positive(sec, "wire_thickness_m", s.wire_thickness_m);
  require_positive(sec, "wire_offset_m", s.wire_offset_m);
  require_positive(sec, "wire_centre_x_m", s.wire_centre_x_m);
  const double hw = 0.5 * s.wire_width_m, ht = 0.5 * s.wire_thickness_m;
  if (!(s.wire_centre_x_m - hw > 0)) {
    fail(sec, "wire_centre_x_m", s.wire_centre_x_m,
         "must exceed wire_width_m / 2 (a wire may not reach the symmetry plane x = 0)");
  }
  if (!(s.wire_centre_x_m + hw < 0.5 * s.width_m)) {
    fail(sec, "wire_centre_x_m", s.wire_centre_x_m,
         "must be below (width_m - wire_width_m) / 2 (wire outside the section)");
  }
  if (!(s.wire_offset_m - ht > 0)) {
    fail(sec, "wire_offset_m", s.wire_offset_m,
         "must exceed wire_thickness_m / 2 (top and bottom wires overlap)");
  }
  if (!(s.wire_offset_m + ht < 0.5 * s.thickness_m)) {
    fail(sec, "wire_offset_m", s.wire_offset_m,
         "must be below (thickness_m - wire_thickness_m) / 2 (wire outside the section)");
  }
  const char* pr = "beam thermal properties";
  require_positive(pr, "matrix_density_kg_per_m3", p.matrix_density_kg_per_m3);
  require_positive(pr, "matrix_specific_heat_J_per_kgK", p.matrix_specific_heat_J_per_kgK);
  require_positive(pr, "matrix_conductivity_W_per_mK", p.matrix_conductivity_W_per_mK);
  require_positive(pr, "wire_density_kg_per_m3", p.wire_density_kg_per_m3);
  require_positive(pr, "wire_specific_heat_J_per_kgK", p.wire_specific_heat_J_per_kgK);
  require_positive(pr, "wire_conductivity_W_per_mK", p.wire_conductivity_W_per_mK);
  require_positive(pr, "wire_resistivity_ohm_m", p.wire_resistivity_ohm_m);
  if (!(p.heat_transfer_W_per_m2K >= 0) || !std::isfinite(p.heat_transfer_W_per_m2K)) {
    fail(pr, "heat_transfer_W_per_m2K", p.heat_transfer_W_per_m2K,
         "must be a non-negative finite number");
  }
  if (!std::isfinite(p.ambient_C)) fail(pr, "ambient_C", p.ambient_C, "must be finite");
  if (refinement < 1 || refinement > kMaxRefinement) {
    fail("cross-section thermal model", "refinement", refinement,
         ("must be in 1.." + std::to_string(kMaxRefinement)).c_str());
  }
  require_positive("cross-section thermal model", "dt_s", dt_s);
  heat_transfer_W_per_m2K_ = p.heat_transfer_W_per_m2K;

  // Grid lines follow the wire edges; wires 2 elements across at refinement 1.
  const double xw = s.wire_centre_x_m, d = s.wire_offset_m, t2 = 0.5 * s.thickness_m;
  const std::vector<double> xb{0, xw - hw, xw + hw, 0.5 * s.width_m};
  const std::vector<double> yb{-t2, -d - ht, -d + ht, d - ht, d + ht, t2};
  std::vector<int> xn, yn;
  for (std::size_t k = 0; k + 1 < xb.size(); ++k) {
    xn.push_back(divisions(xb[k + 1] - xb[k], k == 1 ? 2 : 1, refinement));
  }
  for (std::size_t k = 0; k + 1 < yb.size(); ++k) {
    yn.push_back(divisions(yb[k + 1] - yb[k], 1, refinement));
  }
  const detail::ThermalCell matrix{p.matrix_density_kg_per_m3 * p.matrix_specific_heat_J_per_kgK,
                                   p.matrix_conductivity_W_per_mK, -1};
  const double wire_rho_cp = p.wire_density_kg_per_m3 * p.wire_specific_heat_J_per_kgK;
  const auto cell = [&](double x, double y) {
    if (x > xw - hw && x < xw + hw) {
      if (y > d - ht && y < d + ht)
        return detail::ThermalCell{wire_rho_cp, p.wire_conductivity_W_per_mK, 0};
      if (y > -d - ht && y < -d + ht)
        return detail::ThermalCell{wire_rho_cp, p.wire_conductivity_W_per_mK, 1};
    }
    return matrix;
  };
  detail::RectangleSystem sys = detail::assemble_rectangle(
      grid_lines(xb, xn), grid_lines(yb, yn), cell, 2, p.heat_transfer_W_per_m2K,
      detail::ConvectiveEdges{.left = false, .right = true, .bottom = true, .top = true});

  element_count_ = static_cast<int>(sys.elements.size());
  nodes_m_ = std::move(sys.nodes_m);
  capacity_ = std::move(sys.capacity);
  conductance_ = std::move(sys.conductance);
  const double area = s.wire_area_m2();
  wire_resistance_ohm_per_m_ = p.wire_resistivity_ohm_m / area;
  for (int k = 0; k < 2; ++k) {
    wire_weights_[k] = sys.unit_sources[k] / area;
    // Joule heating r = I^2 r_el / A^2 per unit volume of wire.
    source_[k] = sys.unit_sources[k] * (p.wire_resistivity_ohm_m / (area * area));
  }
  convection_weights_ = std::move(sys.convection_weights);
  ambient_load_ = p.ambient_C * convection_weights_;  // 5.25: Q = closed int H theta_inf N
  capacity_row_sum_ = capacity_ * Eigen::VectorXd::Ones(capacity_.rows());
  surface_node_[0] = sys.node_index(0, sys.ny);
  surface_node_[1] = sys.node_index(0, 0);

  capacity_over_dt_ = capacity_ / dt_s;
  capacity_over_dt_.makeCompressed();
  // 5.28: C / dt + Lambda = P^T L D L^T P, factored once; step() applies the factors itself.
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(capacity_over_dt_ + conductance_);
  if (ldlt.info() != Eigen::Success) {
    throw std::runtime_error(
        "cross-section thermal model: factorisation of C / dt + Lambda failed");
  }
  step_factor_l_ = ldlt.matrixL().nestedExpression().triangularView<Eigen::StrictlyLower>();
  step_factor_l_.makeCompressed();
  step_inverse_d_ = ldlt.vectorD().cwiseInverse();
  step_permutation_ = ldlt.permutationP().indices();
  theta_ = Eigen::VectorXd::Constant(node_count(), ambient_C_);
  rhs_.resize(node_count());
  work_.resize(node_count());
}

void CrossSectionThermal::reset(double uniform_C) {
  if (!std::isfinite(uniform_C))
    fail("cross-section thermal model", "uniform_C", uniform_C, "must be finite");
  theta_.setConstant(uniform_C);
}

void CrossSectionThermal::set_temperatures_C(const Eigen::VectorXd& nodal_C) {
  if (nodal_C.size() != theta_.size()) {
    fail("cross-section thermal model", "nodal_C.size()", static_cast<double>(nodal_C.size()),
         "must equal node_count()");
  }
  theta_ = nodal_C;
}

void CrossSectionThermal::set_steady_state(double current_top_A, double current_bottom_A) {
  if (!(heat_transfer_W_per_m2K_ > 0)) {
    fail("cross-section thermal model", "heat_transfer_W_per_m2K", heat_transfer_W_per_m2K_,
         "must be positive for a steady state");
  }
  if (!steady_factored_) {
    steady_solver_.compute(conductance_);
    if (steady_solver_.info() != Eigen::Success) {
      throw std::runtime_error("cross-section thermal model: factorisation of Lambda failed");
    }
    steady_factored_ = true;
  }
  rhs_ = ambient_load_ + current_top_A * current_top_A * source_[0] +
         current_bottom_A * current_bottom_A * source_[1];
  theta_ = steady_solver_.solve(rhs_);  // 5.23 with theta_dot = 0
}

// Hand-written loops over the compressed columns: no temporaries, no heap, and fast in Debug too.
void CrossSectionThermal::step(double current_top_A, double current_bottom_A) {
  const double i_top2 = current_top_A * current_top_A;
  const double i_bottom2 = current_bottom_A * current_bottom_A;
  if (!std::isfinite(i_top2 + i_bottom2)) {
    fail("cross-section thermal step", std::isfinite(i_top2) ? "current_bottom_A" : "current_top_A",
         std::isfinite(i_top2) ? current_bottom_A : current_top_A, "must be finite");
  }
  const int n = node_count();
  const int* perm = step_permutation_.data();
  const double *q = ambient_load_.data(), *r_top = source_[0].data(), *r_bottom = source_[1].data();
  double* theta = theta_.data();
  double* w = work_.data();
  // 5.28: right-hand side R_i + Q + C / dt theta_{i-1}, permuted to the factor's ordering (C is
  // symmetric, so column j gives row j).
  {
    const int* outer = capacity_over_dt_.outerIndexPtr();
    const int* inner = capacity_over_dt_.innerIndexPtr();
    const double* value = capacity_over_dt_.valuePtr();
    for (int j = 0; j < n; ++j) {
      double acc = q[j] + i_top2 * r_top[j] + i_bottom2 * r_bottom[j];
      for (int k = outer[j]; k < outer[j + 1]; ++k) acc += value[k] * theta[inner[k]];
      w[perm[j]] = acc;
    }
  }
  // 5.28: solve L D L^T w = P rhs (L unit lower, its strictly lower part stored by columns).
  const int* outer = step_factor_l_.outerIndexPtr();
  const int* inner = step_factor_l_.innerIndexPtr();
  const double* value = step_factor_l_.valuePtr();
  const double* inverse_d = step_inverse_d_.data();
  for (int j = 0; j < n; ++j) {
    const double wj = w[j];
    for (int k = outer[j]; k < outer[j + 1]; ++k) w[inner[k]] -= value[k] * wj;
  }
  for (int j = 0; j < n; ++j) w[j] *= inverse_d[j];
  for (int j = n - 1; j >= 0; --j) {
    double acc = w[j];
    for (int k = outer[j]; k < outer[j + 1]; ++k) acc -= value[k] * w[inner[k]];
    w[j] = acc;
  }
  for (int j = 0; j < n; ++j) theta[j] = w[perm[j]];
}

double CrossSectionThermal::wire_temperature_C(BeamSide side) const {
  return wire_average_weights(side).dot(theta_);
}

double CrossSectionThermal::surface_temperature_C(BeamSide side) const {
  return theta_[surface_node_[side == BeamSide::top ? 0 : 1]];
}

double CrossSectionThermal::stored_energy_J_per_m() const {
  return 2 * capacity_row_sum_.dot((theta_.array() - ambient_C_).matrix());
}

double CrossSectionThermal::joule_power_W_per_m(double current_top_A,
                                                double current_bottom_A) const {
  // Two wires per side, each I^2 r_el / A per unit length.
  return 2 * wire_resistance_ohm_per_m_ *
         (current_top_A * current_top_A + current_bottom_A * current_bottom_A);
}

double CrossSectionThermal::convected_power_W_per_m() const {
  return 2 * convection_weights_.dot((theta_.array() - ambient_C_).matrix());  // 5.25
}

const Eigen::VectorXd& CrossSectionThermal::source_per_A2(BeamSide side) const {
  return source_[side == BeamSide::top ? 0 : 1];
}

const Eigen::VectorXd& CrossSectionThermal::wire_average_weights(BeamSide side) const {
  return wire_weights_[side == BeamSide::top ? 0 : 1];
}

}  // namespace smactl::models
