// The LDL^T solver behind Ipopt's Pardiso interface (optimizer/src/kkt_ldl.cpp): it solves KKT
// systems to rounding, counts their inertia as Ipopt needs it, and reports a singular matrix.
#include <smactl/optimizer/kkt_ldl.hpp>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

namespace {

/// Pardiso's format of a symmetric matrix: upper triangle by rows, one-based, every diagonal.
struct UpperCsr {
  std::vector<int> ia, ja;
  std::vector<double> a;
};

UpperCsr to_upper_csr(const Eigen::MatrixXd& K) {
  UpperCsr m;
  m.ia.push_back(1);
  for (int i = 0; i < K.rows(); ++i) {
    for (int j = i; j < K.cols(); ++j) {
      if (j == i || K(i, j) != 0.0) {
        m.ja.push_back(j + 1);
        m.a.push_back(K(i, j));
      }
    }
    m.ia.push_back(static_cast<int>(m.ja.size()) + 1);
  }
  return m;
}

struct Solved {
  int error = 0, positive = 0, negative = 0;
  Eigen::MatrixXd x;
};

/// The Pardiso handle and its calls, as Ipopt makes them; released at the end of its scope.
class Pardiso {
 public:
  explicit Pardiso(int n) : n_(n) {
    pardisoinit(pt_, &mtype_, iparm_);
    iparm_[5] = 1;  // the solution overwrites the right-hand side (Ipopt's setting)
  }
  ~Pardiso() { call(-1, nullptr, nullptr, nullptr, 0, nullptr, nullptr); }
  Pardiso(const Pardiso&) = delete;
  Pardiso& operator=(const Pardiso&) = delete;
  int call(int phase, const double* a, const int* ia, const int* ja, int nrhs, double* b, double* x) {
    int error = 0;
    pardiso(pt_, &one_, &one_, &mtype_, &phase, &n_, a, ia, ja, nullptr, &nrhs, iparm_, nullptr, b, x, &error);
    return error;
  }
  int* iparm() { return iparm_; }

 private:
  void* pt_[64];
  int iparm_[64];
  int n_;
  const int mtype_ = -2, one_ = 1;
};

/// Analysis, factorisation and solve of K x = rhs.
Solved solve(const Eigen::MatrixXd& K, const Eigen::MatrixXd& rhs) {
  const UpperCsr m = to_upper_csr(K);
  Pardiso solver(static_cast<int>(K.rows()));
  Solved s;
  Eigen::MatrixXd b = rhs, x(rhs.rows(), rhs.cols());
  const int nrhs = static_cast<int>(rhs.cols());
  for (int phase : {11, 22, 33}) {
    s.error = solver.call(phase, m.a.data(), m.ia.data(), m.ja.data(), nrhs, b.data(), x.data());
    if (s.error != 0) break;
    if (phase == 22) {
      s.positive = solver.iparm()[21];
      s.negative = solver.iparm()[22];
    }
  }
  s.x = b;
  return s;
}

Eigen::MatrixXd random_rhs(int rows, int cols, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::MatrixXd b(rows, cols);
  for (int j = 0; j < cols; ++j) {
    for (int i = 0; i < rows; ++i) b(i, j) = u(rng);
  }
  return b;
}

/// [H J^T; J 0]: H tridiagonal (diagonal `h_diag`, off-diagonal 0.3), J sparse with full row rank;
/// some rows of J fix a single variable (x_i = c), so that a minimum-degree order would take
/// their multiplier first, on a zero pivot.
Eigen::MatrixXd kkt(int n_x, int n_c, const std::vector<double>& h_diag, std::mt19937& rng) {
  std::uniform_real_distribution<double> coef(0.5, 2.0);
  std::uniform_int_distribution<int> var(0, n_x - 1);
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n_x + n_c, n_x + n_c);
  for (int i = 0; i < n_x; ++i) {
    K(i, i) = h_diag[i];
    if (i + 1 < n_x) K(i, i + 1) = K(i + 1, i) = 0.3;
  }
  for (int r = 0; r < n_c; ++r) {
    const int row = n_x + r;
    K(row, r) = K(r, row) = coef(rng);  // full row rank: constraint r holds variable r
    if (r % 3 != 0) {
      const int j = var(rng);
      K(row, j) = K(j, row) = K(row, j) + coef(rng);
    }
  }
  return K;
}

void expect_inertia_and_solution(const Eigen::MatrixXd& K, const Solved& s, const Eigen::MatrixXd& rhs) {
  ASSERT_EQ(s.error, 0);
  const Eigen::VectorXd ev = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(K).eigenvalues();
  EXPECT_EQ(s.positive, (ev.array() > 0).count());
  EXPECT_EQ(s.negative, (ev.array() < 0).count());
  const double residual = (K * s.x - rhs).norm() / (K.norm() * s.x.norm() + rhs.norm());
  EXPECT_LT(residual, 1e-14) << "relative residual";
}

TEST(KktLdl, SolvesAKktSystemAndCountsItsInertia) {
  std::mt19937 rng(7);
  const int n_x = 40, n_c = 15;
  std::vector<double> h(n_x);
  for (int i = 0; i < n_x; ++i) h[i] = 1.0 + 0.1 * i;  // with the barrier terms: positive
  const Eigen::MatrixXd K = kkt(n_x, n_c, h, rng);
  const Eigen::MatrixXd rhs = random_rhs(n_x + n_c, 2, 1);  // two right-hand sides
  const Solved s = solve(K, rhs);
  expect_inertia_and_solution(K, s, rhs);
  EXPECT_EQ(s.positive, n_x);  // H positive definite, J full rank: n_x positive, n_c negative
  EXPECT_EQ(s.negative, n_c);
}

TEST(KktLdl, CountsTheExtraNegativeEigenvaluesOfANonconvexHessian) {
  // Ipopt's inertia test: a Hessian negative on the constraints' null space must show as more
  // negative eigenvalues than constraints, so that Ipopt adds delta_w
  std::mt19937 rng(11);
  const int n_x = 30, n_c = 10;
  std::vector<double> h(n_x, 2.0);
  h[25] = h[27] = -4.0;  // variables no constraint holds directly
  const Eigen::MatrixXd K = kkt(n_x, n_c, h, rng);
  const Eigen::MatrixXd rhs = random_rhs(n_x + n_c, 1, 2);
  const Solved s = solve(K, rhs);
  expect_inertia_and_solution(K, s, rhs);
  EXPECT_GT(s.negative, n_c);
}

TEST(KktLdl, RefactorisesNewValuesOnOneAnalysisAndSolvesIntoX) {
  // Ipopt analyses once per structure, then factorises new values (new barrier terms, its
  // perturbations) and solves, at every iteration; iparm[5] = 0 puts the solution into x
  std::mt19937 rng(5);
  const int n_x = 24, n_c = 9, n = n_x + n_c;
  std::vector<double> h(n_x, 1.5);
  const Eigen::MatrixXd K0 = kkt(n_x, n_c, h, rng);
  UpperCsr m = to_upper_csr(K0);
  Pardiso solver(n);
  ASSERT_EQ(solver.call(11, m.a.data(), m.ia.data(), m.ja.data(), 1, nullptr, nullptr), 0);
  for (int round = 0; round < 3; ++round) {
    Eigen::MatrixXd K = K0;
    for (int i = 0; i < n_x; ++i) K(i, i) += std::pow(10.0, 2 * round) * (1 + i % 4);  // barrier terms
    for (int i = n_x; i < n; ++i) K(i, i) = -1e-8 * round;                          // -delta_c
    const UpperCsr mk = to_upper_csr(K);
    ASSERT_EQ(mk.ja, m.ja);  // the same structure: every diagonal is stored
    m.a = mk.a;
    ASSERT_EQ(solver.call(22, m.a.data(), m.ia.data(), m.ja.data(), 1, nullptr, nullptr), 0) << round;
    EXPECT_EQ(solver.iparm()[21], n_x) << round;
    EXPECT_EQ(solver.iparm()[22], n_c) << round;
    const Eigen::MatrixXd rhs = random_rhs(n, 1, 10 + round);
    Eigen::MatrixXd b = rhs, x = Eigen::MatrixXd::Zero(n, 1);
    solver.iparm()[5] = 0;
    ASSERT_EQ(solver.call(33, m.a.data(), m.ia.data(), m.ja.data(), 1, b.data(), x.data()), 0);
    EXPECT_EQ(b, rhs) << "the right-hand side is kept";
    EXPECT_LT((K * x - rhs).norm() / (K.norm() * x.norm() + rhs.norm()), 1e-14) << round;
  }
}

TEST(KktLdl, ReportsANearlySingularPivotAndRefusesToSolveWithoutAFactor) {
  Eigen::MatrixXd K(2, 2);
  K << 1, 1,
       1, 1 + 1e-15;  // the second pivot 1e-15: below 1e-14 of its column
  const Solved s = solve(K, Eigen::MatrixXd::Ones(2, 1));
  EXPECT_EQ(s.error, -4);
  const UpperCsr m = to_upper_csr(K);
  Eigen::MatrixXd b = Eigen::MatrixXd::Ones(2, 1), x(2, 1);
  {
    Pardiso fresh(2);
    EXPECT_EQ(fresh.call(33, m.a.data(), m.ia.data(), m.ja.data(), 1, b.data(), x.data()), -1);
  }
  Pardiso failed(2);  // analysed, its factorisation failed: still nothing to solve with
  ASSERT_EQ(failed.call(11, m.a.data(), m.ia.data(), m.ja.data(), 1, nullptr, nullptr), 0);
  const int failures = smactl_kkt_ldl_failures();
  EXPECT_EQ(failed.call(22, m.a.data(), m.ia.data(), m.ja.data(), 1, nullptr, nullptr), -4);
  EXPECT_EQ(smactl_kkt_ldl_failures(), failures + 1);
  EXPECT_EQ(failed.call(33, m.a.data(), m.ia.data(), m.ja.data(), 1, b.data(), x.data()), -1);
}

TEST(KktLdl, ReportsASingularMatrix) {
  Eigen::MatrixXd K(3, 3);
  K << 1, 1, 0,
       1, 1, 0,
       0, 0, 2;  // rank 2
  const Solved s = solve(K, Eigen::MatrixXd::Ones(3, 1));
  EXPECT_EQ(s.error, -4);  // Pardiso's "zero pivot": Ipopt perturbs the system
}

}  // namespace
