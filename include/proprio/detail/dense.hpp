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
// translation unit that constructs an estimator, and then once for all sizes. The Cholesky
// factor and the triangular solves are kernels.hpp's column operations, so no Eigen LLT is
// instantiated at all; the one decomposition beyond them is the SVD (thin_svd()), plus an LU for
// the DARE's non-symmetric solves.
#pragma once

#include <Eigen/Core>
#include <Eigen/LU>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>

#include "proprio/detail/kernels.hpp"

namespace proprio::detail::dense {

using Eigen::MatrixXd;
using Eigen::VectorXd;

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

/// Thin singular value decomposition A = U diag(s) V^T (s descending) and the numerical rank
/// (singular values above Eigen's default threshold, epsilon * min(rows, cols) relative to the
/// largest). The one decomposition for pseudo-inverses, disturbance-space projections and the
/// square root of a positive semidefinite matrix (for which U = V on the nonzero values).
struct ThinSvd {
  MatrixXd U, V;
  VectorXd s;
  Eigen::Index rank = 0;
};

/// The rectangular case runs as the square [A 0] or [A; 0] (zero rows or columns change neither
/// the nonzero singular values nor their vectors), so that Eigen's JacobiSVD needs no QR
/// preconditioner: half of its compile cost (measured) for a negligible cost at construction.
template <int = 0>
ThinSvd thin_svd(const MatrixXd& A) {
  const Eigen::Index m = A.rows(), n = A.cols(), k = std::min(m, n), s = std::max(m, n);
  MatrixXd sq = MatrixXd::Zero(s, s);
  sq.topLeftCorner(m, n) = A;
  const Eigen::JacobiSVD<MatrixXd, Eigen::NoQRPreconditioner> svd(sq, Eigen::ComputeFullU | Eigen::ComputeFullV);
  return ThinSvd{svd.matrixU().topLeftCorner(m, k), svd.matrixV().topLeftCorner(n, k), svd.singularValues().head(k),
                 std::min(svd.rank(), k)};
}

/// Moore-Penrose pseudo-inverse, singular values below the rank threshold of thin_svd() dropped.
template <int = 0>
MatrixXd pseudo_inverse(const MatrixXd& A, Eigen::Index* rank = nullptr) {
  const ThinSvd d = thin_svd(A);
  if (rank != nullptr) *rank = d.rank;
  const Eigen::Index k = d.rank;
  return d.V.leftCols(k) * d.s.head(k).cwiseInverse().asDiagonal() * d.U.leftCols(k).transpose();
}

/// B <- A^-1 B for a square A (LU with partial pivoting; the DARE's (I + G X)^-1).
template <int = 0>
void general_solve_in_place(const MatrixXd& A, MatrixXd& B) {
  const Eigen::PartialPivLU<MatrixXd> lu(A);
  B = lu.solve(B);
}

}  // namespace proprio::detail::dense
