#pragma once
// The sparse Cholesky factorization of the offline side, one wrapper over CHOLMOD for every
// sparse SPD solve: K (FemModel::K_factor(), shared by the reduction, the projection gain,
// static responses and the demo), K - sigma M (ModeSolver), the PMI matrix M1 (PmiSimulator, the
// reduction's time-domain error).
#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <memory>
#include <string>

namespace proprio::codegen {

/// CHOLMOD factor of a sparse SPD matrix A (its lower triangle is read), made for many solves.
/// The numeric factorization is supernodal (dense BLAS-3 kernels). Solves go through
/// cholmod_solve2 with CHOLMOD's workspace kept between calls, on one of two forms of the factor:
///  - simplicial (the default): the factor converted to CHOLMOD's simplicial form, whose
///    triangular solves need no BLAS calls, faster than the supernodal ones with the Netlib
///    reference BLAS (docs/performance.md); a solve still allocates a little inside CHOLMOD;
///  - supernodal: a solve allocates nothing after the first one, for time stepping whose steps
///    must not allocate (PmiSimulator).
class SparseCholesky {
 public:
  enum class Form { simplicial, supernodal };
  /// Factors A. Throws Error naming `what` (e.g. "K") if A is not square, or if it is not
  /// positive definite: "<what> is not positive definite (CHOLMOD stopped at column j of n)",
  /// followed by ": <hint>" when a hint is given (e.g. "is the model clamped?").
  SparseCholesky(const Eigen::SparseMatrix<double>& A, const std::string& what, const std::string& hint = {},
                 Form form = Form::simplicial);
  ~SparseCholesky();
  SparseCholesky(const SparseCholesky&) = delete;
  SparseCholesky& operator=(const SparseCholesky&) = delete;
  /// X = A^{-1} B (any number of columns).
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

}  // namespace proprio::codegen
