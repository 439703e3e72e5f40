#pragma once
// A sparse Cholesky factor for many repeated solves (internal to modes.cpp and reduce*.cpp).
#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <memory>

namespace proprio::codegen::reduce_detail {

/// CHOLMOD factor of a sparse SPD matrix A (its lower triangle is read), made for many solves:
/// the numeric factorization is supernodal (dense BLAS-3 kernels), then the factor is converted
/// to CHOLMOD's simplicial form, whose triangular solves need no BLAS calls. With the Netlib
/// reference BLAS this machine's CHOLMOD links against, that makes a solve 1.6x (one column) to
/// 1.9x (ten columns) faster than with the supernodal factor (bar, n = 6,294:
/// docs/performance.md); the Lanczos iterations and the time-domain error check are made of solves.
class SparseCholesky {
 public:
  /// Throws Error naming `what` if A is not square or not positive definite.
  SparseCholesky(const Eigen::SparseMatrix<double>& A, const char* what);
  ~SparseCholesky();
  SparseCholesky(const SparseCholesky&) = delete;
  SparseCholesky& operator=(const SparseCholesky&) = delete;
  /// X = A^{-1} B (any number of columns); CHOLMOD's workspace is kept between calls.
  void solve(const Eigen::MatrixXd& B, Eigen::MatrixXd& X) const;
  Eigen::MatrixXd solve(const Eigen::MatrixXd& B) const;
  /// The same on raw column-major storage: b and x are rows() x cols (x may not alias b).
  void solve(const double* b, double* x, int cols) const;
  int rows() const;
  double factor_nonzeros() const;  ///< entries of L

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace proprio::codegen::reduce_detail
