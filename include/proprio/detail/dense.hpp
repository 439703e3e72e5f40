// proprio online side, internal: the construction-time dense linear algebra of every strategy
// (gains, whitening, projections, pseudo-inverses, the DARE), on Eigen::MatrixXd only. It may
// allocate and is never called in a step.
//
// Why one dynamic-size path: every fixed size of an Eigen decomposition (LLT, SVD, eigensolver)
// or of a large product is a template instantiation of its own of Eigen's blocked kernels, a few
// seconds of compile time each, and an estimator's construction touched a dozen sizes (one
// generated static estimator's translation unit: 84 s of GCC front end, docs/performance.md).
// These run once per construction, so a fixed size buys nothing: the strategies convert their
// fixed-size inputs to MatrixXd, call these, and copy the results into their fixed-size members.
// Each function is a template (the unused `int`) so that it is instantiated only in a
// translation unit that constructs an estimator, and then once for all sizes. Products go
// through product() alone, for the same reason. The Cholesky
// factor and the triangular solves are kernels.hpp's column operations, so no Eigen LLT is
// instantiated at all; nor is any for the square root of a positive semidefinite matrix
// (semidefinite_factor()). The two decompositions beyond them, the SVD and an LU, are in
// dense_decompositions.hpp, included only by the strategies that use them.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <cmath>

#include "proprio/detail/kernels.hpp"

namespace proprio::detail::dense {

using Eigen::MatrixXd;
using Eigen::VectorXd;

/// a * b (m x k times k x n) at construction: Eigen's coefficient-based product. Its blocked
/// product would instantiate a GEMM and its GEMV fallbacks for every combination of transposed
/// and plain operands (about a second of GCC's time each, docs/performance.md) for products that
/// run once. Any operand converts: a block or a fixed-size matrix is referenced, a transpose or
/// another expression copied into the Ref.
template <int = 0>
MatrixXd product(const Eigen::Ref<const MatrixXd>& a, const Eigen::Ref<const MatrixXd>& b) {
  return a.lazyProduct(b);
}

/// Lower Cholesky factor L (strict upper triangle zero) of a symmetric positive definite A
/// (lower triangle read); false when A is not numerically positive definite.
template <int = 0>
bool cholesky(const MatrixXd& A, MatrixXd& L) {
  L = A;
  if (A.rows() != A.cols() || !cholesky_in_place(L)) return false;
  for (Eigen::Index c = 1; c < L.cols(); ++c) L.col(c).head(c).setZero();
  return true;
}

/// B <- L^-1 B, L lower triangular with a nonzero diagonal.
template <int = 0>
void lower_solve_in_place(const MatrixXd& L, MatrixXd& B) {
  for (Eigen::Index j = 0; j < B.cols(); ++j) {
    auto c = B.col(j);
    forward_substitute(L, c);
  }
}

/// B <- L^-T B, L lower triangular with a nonzero diagonal.
template <int = 0>
void lower_transposed_solve_in_place(const MatrixXd& L, MatrixXd& B) {
  for (Eigen::Index j = 0; j < B.cols(); ++j) {
    auto c = B.col(j);
    back_substitute_transposed(L, c);
  }
}

/// B <- (L L^T)^-1 B with L the Cholesky factor of cholesky() (kept when it serves more).
template <int = 0>
void cholesky_solve_in_place(const MatrixXd& L, MatrixXd& B) {
  lower_solve_in_place(L, B);
  lower_transposed_solve_in_place(L, B);
}

/// L^-1 (the whitening matrix of a covariance L L^T).
template <int = 0>
MatrixXd lower_inverse(const MatrixXd& L) {
  MatrixXd I = MatrixXd::Identity(L.rows(), L.rows());
  lower_solve_in_place(L, I);
  return I;
}

/// B <- A^-1 B for a symmetric positive definite A; false (B unspecified) when A is not.
template <int = 0>
bool spd_solve(const MatrixXd& A, MatrixXd& B) {
  MatrixXd L;
  if (!cholesky(A, L)) return false;
  cholesky_solve_in_place(L, B);
  return true;
}

/// A = G G^T (G n x k) for a symmetric positive semidefinite A of known rank k: k steps of the
/// Cholesky factorization with diagonal pivoting (Higham, Accuracy and Stability of Numerical
/// Algorithms, §10.3), each on the largest remaining diagonal entry of the Schur complement;
/// G's columns in pivot order. False when a pivot is not positive (rank below k).
template <int = 0>
bool semidefinite_factor(const MatrixXd& A, Eigen::Index k, MatrixXd& G) {
  const Eigen::Index n = A.rows();
  if (A.cols() != n || k < 0 || k > n) return false;
  MatrixXd S = A;
  G.setZero(n, k);
  for (Eigen::Index j = 0; j < k; ++j) {
    Eigen::Index p = 0;
    const double d = S.diagonal().maxCoeff(&p);
    if (!(d > 0.0)) return false;
    G.col(j) = S.col(p) / std::sqrt(d);
    S.noalias() -= G.col(j) * G.col(j).transpose();
  }
  return true;
}

/// log det (L L^T) from the Cholesky factor L.
template <int = 0>
double log_det_from_cholesky(const MatrixXd& L) {
  double s = 0.0;
  for (Eigen::Index i = 0; i < L.rows(); ++i) s += 2.0 * std::log(L(i, i));
  return s;
}

/// Finite, symmetric to round-off (1e-12 of the largest entry) and positive definite.
template <int = 0>
bool is_spd(const MatrixXd& m) {
  if (m.rows() != m.cols() || m.rows() == 0 || !m.allFinite()) return false;
  const double scale = m.cwiseAbs().maxCoeff();
  if (!(scale > 0.0)) return false;
  if ((m - m.transpose()).cwiseAbs().maxCoeff() > 1e-12 * scale) return false;
  MatrixXd L;
  return cholesky(m, L);
}

}  // namespace proprio::detail::dense
