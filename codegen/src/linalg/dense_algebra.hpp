#pragma once
// Dense decompositions of the offline library behind plain functions (not installed, not part of
// the API). Eigen's solvers are heavy templates: instantiated in every translation unit that
// names them, each costs seconds of compile time. Here each is instantiated once, in
// dense_algebra.cpp, at the one type the library uses (Eigen::MatrixXd). Every function returns
// what the Eigen solver it names computes for the same input.
#include <Eigen/Core>
#include <memory>

namespace proprio::codegen::dense_algebra {

/// Eigenvalues (ascending) and, when asked for, eigenvectors (columns, in the same order).
struct SymmetricEigen {
  Eigen::VectorXd values;
  Eigen::MatrixXd vectors;  ///< empty unless asked for
  bool ok = false;          ///< the solver's info() == Eigen::Success
};

/// Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> on A (only its lower triangle is read).
SymmetricEigen symmetric_eigen(const Eigen::MatrixXd& A, bool vectors = true);

/// Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd>: A x = lambda B x for symmetric A
/// and symmetric positive definite B (Eigen::Ax_lBx); the eigenvectors are B-orthonormal.
SymmetricEigen generalized_symmetric_eigen(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, bool vectors = true);

/// Singular values (descending) and the singular vectors asked for by `options` (Eigen's
/// Eigen::ComputeThinU | Eigen::ComputeFullV ...; 0: values only; the others stay empty).
struct Svd {
  Eigen::VectorXd values;
  Eigen::MatrixXd U, V;
};
/// Eigen::JacobiSVD<Eigen::MatrixXd> (two-sided Jacobi, column-pivoting QR preconditioner).
Svd jacobi_svd(const Eigen::MatrixXd& A, unsigned int options = 0);
/// Eigen::BDCSVD<Eigen::MatrixXd> (divide and conquer; Jacobi below its block size).
Svd bdc_svd(const Eigen::MatrixXd& A, unsigned int options = 0);

/// max |lambda_i| over the eigenvalues of the square A (Eigen::EigenSolver without vectors).
double spectral_radius(const Eigen::MatrixXd& A);

/// Complex Schur form A = U T U^* (T upper triangular, U unitary) of the real square A
/// (Eigen::ComplexSchur<Eigen::MatrixXd>).
struct ComplexSchurForm {
  Eigen::MatrixXcd T, U;
  bool ok = false;  ///< the solver's info() == Eigen::Success
};
ComplexSchurForm complex_schur(const Eigen::MatrixXd& A);

/// Least-squares solution of A X = B by Eigen::ColPivHouseholderQR<Eigen::MatrixXd>.
Eigen::MatrixXd least_squares_solve(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B);

/// Eigen::LLT<Eigen::MatrixXd> (lower triangle of A read) with its solves.
class Cholesky {
 public:
  explicit Cholesky(const Eigen::MatrixXd& A);
  ~Cholesky();
  Cholesky(Cholesky&&) noexcept;
  Cholesky& operator=(Cholesky&&) noexcept;
  /// info() == Eigen::Success: A was (numerically) positive definite.
  bool ok() const;
  /// A^{-1} B.
  Eigen::MatrixXd solve(const Eigen::MatrixXd& B) const;
  /// L^{-1} B for A = L L^T.
  Eigen::MatrixXd solve_lower(const Eigen::MatrixXd& B) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace proprio::codegen::dense_algebra
