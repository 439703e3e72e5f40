#include "proprio/codegen/modes.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "proprio/codegen/error.hpp"

namespace {

using proprio::codegen::lowest_modes;
using proprio::codegen::ModeSolver;
using Sparse = Eigen::SparseMatrix<double>;

// Fixed-fixed chain of N masses m joined by springs k: omega_j^2 = 4 (k/m) sin^2(j pi / (2 (N+1))).
void chain(int N, double k, double m, Sparse& K, Sparse& M) {
  std::vector<Eigen::Triplet<double>> tk, tm;
  for (int i = 0; i < N; ++i) {
    tk.emplace_back(i, i, 2 * k);
    if (i + 1 < N) {
      tk.emplace_back(i, i + 1, -k);
      tk.emplace_back(i + 1, i, -k);
    }
    tm.emplace_back(i, i, m);
  }
  K.resize(N, N);
  M.resize(N, N);
  K.setFromTriplets(tk.begin(), tk.end());
  M.setFromTriplets(tm.begin(), tm.end());
}

TEST(Modes, SpringChainMatchesClosedForm) {
  const int N = 400;
  const double k = 1e3, m = 0.01;
  Sparse K, M;
  chain(N, k, m, K, M);
  const auto modes = lowest_modes(K, M, 6);
  ASSERT_EQ(modes.eigenvalues.size(), 6);
  for (int j = 1; j <= 6; ++j) {
    const double s = std::sin(j * std::numbers::pi / (2.0 * (N + 1)));
    EXPECT_NEAR(modes.eigenvalues(j - 1), 4 * k / m * s * s, 1e-9 * 4 * k / m * s * s) << "mode " << j;
  }
  // M-orthonormal shapes, and each is an eigenvector.
  const Eigen::MatrixXd G = modes.shapes.transpose() * (M * modes.shapes);
  EXPECT_LT((G - Eigen::MatrixXd::Identity(6, 6)).norm(), 1e-9);
  for (int j = 0; j < 6; ++j) {
    const Eigen::VectorXd res = K * modes.shapes.col(j) - modes.eigenvalues(j) * (M * modes.shapes.col(j));
    EXPECT_LT(res.norm(), 1e-6 * (K * modes.shapes.col(j)).norm());
  }
  const Eigen::VectorXd f = modes.frequencies_hz();
  EXPECT_NEAR(f(0), std::sqrt(modes.eigenvalues(0)) / (2 * std::numbers::pi), 1e-12);
}

TEST(Modes, SignConventionIsDeterministic) {
  Sparse K, M;
  chain(50, 1.0, 1.0, K, M);
  const auto a = lowest_modes(K, M, 3);
  const auto b = lowest_modes(K, M, 3);
  EXPECT_EQ((a.shapes - b.shapes).cwiseAbs().maxCoeff(), 0.0);
  for (int j = 0; j < 3; ++j) {
    Eigen::Index imax;
    a.shapes.col(j).cwiseAbs().maxCoeff(&imax);
    EXPECT_GT(a.shapes(imax, j), 0.0);
  }
}

TEST(Modes, UnclampedStiffnessIsAClearError) {
  // A free-free chain: K is singular, so the factor of K - 0 M fails.
  Sparse K, M;
  chain(20, 1.0, 1.0, K, M);
  K.coeffRef(0, 0) = 1.0;
  K.coeffRef(19, 19) = 1.0;
  try {
    lowest_modes(K, M, 3);
    FAIL() << "expected an error";
  } catch (const proprio::codegen::Error& e) {
    EXPECT_NE(std::string(e.what()).find("not positive definite"), std::string::npos) << e.what();
  }
}

TEST(Modes, BadCountIsAClearError) {
  Sparse K, M;
  chain(10, 1.0, 1.0, K, M);
  EXPECT_THROW(lowest_modes(K, M, 0), proprio::codegen::Error);
  EXPECT_THROW(lowest_modes(K, M, 10), proprio::codegen::Error);
}

// Growing the mode set computes only the new modes (deflated Lanczos): the first batch is kept
// bit for bit, the union matches the closed form and is M-orthonormal.
TEST(ModeSolver, GrowingKeepsEarlierModesAndMatchesClosedForm) {
  const int N = 400;
  const double k = 1e3, m = 0.01;
  Sparse K, M;
  chain(N, k, m, K, M);
  ModeSolver solver(K, M);
  EXPECT_EQ(solver.size(), 0);
  const Eigen::MatrixXd first = solver.grow(5).shapes;
  const long solves_first = solver.solves();
  const auto& modes = solver.grow(14);
  ASSERT_GE(modes.eigenvalues.size(), 14);
  EXPECT_EQ((modes.shapes.leftCols(5) - first).cwiseAbs().maxCoeff(), 0.0);
  for (int j = 1; j <= 14; ++j) {
    const double s = std::sin(j * std::numbers::pi / (2.0 * (N + 1)));
    EXPECT_NEAR(modes.eigenvalues(j - 1), 4 * k / m * s * s, 1e-9 * 4 * k / m * s * s) << "mode " << j;
  }
  const Eigen::MatrixXd G = modes.shapes.transpose() * (M * modes.shapes);
  EXPECT_LT((G - Eigen::MatrixXd::Identity(G.rows(), G.cols())).norm(), 1e-9);
  EXPECT_GT(solver.solves(), solves_first);
  // Asking for fewer modes than held computes nothing.
  const long solves = solver.solves();
  solver.grow(10);
  EXPECT_EQ(solver.solves(), solves);
}

// Two identical uncoupled chains: every eigenvalue is double. Growing in batches must end with
// both partners of each pair, in order (a partner missed by one batch is merged in later).
TEST(ModeSolver, DoubleEigenvaluesAcrossBatches) {
  const int N = 60;
  Sparse K1, M1;
  chain(N, 1.0, 1.0, K1, M1);
  std::vector<Eigen::Triplet<double>> tk, tm;
  for (int c = 0; c < K1.outerSize(); ++c)
    for (Sparse::InnerIterator it(K1, c); it; ++it) {
      tk.emplace_back(it.row(), it.col(), it.value());
      tk.emplace_back(it.row() + N, it.col() + N, it.value());
    }
  for (int i = 0; i < 2 * N; ++i) tm.emplace_back(i, i, 1.0);
  Sparse K(2 * N, 2 * N), M(2 * N, 2 * N);
  K.setFromTriplets(tk.begin(), tk.end());
  M.setFromTriplets(tm.begin(), tm.end());
  ModeSolver solver(K, M);
  solver.grow(3);
  const auto& modes = solver.grow(10);
  for (int i = 0; i < 10; ++i) {
    const int j = i / 2 + 1;
    const double s = std::sin(j * std::numbers::pi / (2.0 * (N + 1)));
    EXPECT_NEAR(modes.eigenvalues(i), 4 * s * s, 1e-9) << i;
  }
}

TEST(ModeSolver, SolveUsesTheFactorAndChecksSizes) {
  Sparse K, M;
  chain(30, 2.0, 1.0, K, M);
  ModeSolver solver(K, M);
  const Eigen::MatrixXd B = Eigen::MatrixXd::Random(30, 3);
  const Eigen::MatrixXd X = solver.solve(B);
  EXPECT_LT((K * X - B).norm(), 1e-12 * B.norm() * 1e3);
  EXPECT_EQ(solver.solves(), 3);
  EXPECT_THROW(solver.solve(Eigen::MatrixXd::Ones(29, 1)), proprio::codegen::Error);
  EXPECT_THROW(solver.grow(30), proprio::codegen::Error);
  EXPECT_THROW(solver.grow(0), proprio::codegen::Error);
}

}  // namespace
