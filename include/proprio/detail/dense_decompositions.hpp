// proprio online side, internal: the two construction-time decompositions beyond dense.hpp's
// Cholesky, on Eigen::MatrixXd only (dense.hpp says why dynamic sizes): the thin SVD (and the
// pseudo-inverse from it) and an LU.
// Apart from dense.hpp so that only the translation units that construct a strategy using them
// parse and instantiate Eigen/SVD and Eigen/LU.
#pragma once

#include <Eigen/Core>
#include <Eigen/LU>
#include <Eigen/SVD>

#include <algorithm>

#include "proprio/detail/dense.hpp"

namespace proprio::detail::dense {

using Eigen::MatrixXd;
using Eigen::VectorXd;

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
  return product(d.V.leftCols(k) * d.s.head(k).cwiseInverse().asDiagonal(), d.U.leftCols(k).transpose());
}

/// B <- A^-1 B for a square A (LU with partial pivoting; the DARE's (I + G X)^-1).
template <int = 0>
void general_solve_in_place(const MatrixXd& A, MatrixXd& B) {
  const Eigen::PartialPivLU<MatrixXd> lu(A);
  B = lu.solve(B);
}

}  // namespace proprio::detail::dense
