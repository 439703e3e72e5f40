#include "linalg/dense_algebra.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <Eigen/SVD>

namespace proprio::codegen::dense_algebra {

SymmetricEigen symmetric_eigen(const Eigen::MatrixXd& A, bool vectors) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(A, vectors ? Eigen::ComputeEigenvectors : Eigen::EigenvaluesOnly);
  SymmetricEigen out;
  out.ok = es.info() == Eigen::Success;
  out.values = es.eigenvalues();
  if (vectors) out.vectors = es.eigenvectors();
  return out;
}

SymmetricEigen generalized_symmetric_eigen(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, bool vectors) {
  const Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> es(
      A, B, (vectors ? Eigen::ComputeEigenvectors : Eigen::EigenvaluesOnly) | Eigen::Ax_lBx);
  SymmetricEigen out;
  out.ok = es.info() == Eigen::Success;
  out.values = es.eigenvalues();
  if (vectors) out.vectors = es.eigenvectors();
  return out;
}

namespace {
template <class Solver>
Svd svd_of(const Solver& s, unsigned int options) {
  Svd out;
  out.values = s.singularValues();
  if (options & (Eigen::ComputeFullU | Eigen::ComputeThinU)) out.U = s.matrixU();
  if (options & (Eigen::ComputeFullV | Eigen::ComputeThinV)) out.V = s.matrixV();
  return out;
}
}  // namespace

Svd jacobi_svd(const Eigen::MatrixXd& A, unsigned int options) {
  return svd_of(Eigen::JacobiSVD<Eigen::MatrixXd>(A, options), options);
}

Svd bdc_svd(const Eigen::MatrixXd& A, unsigned int options) {
  return svd_of(Eigen::BDCSVD<Eigen::MatrixXd>(A, options), options);
}

double spectral_radius(const Eigen::MatrixXd& A) {
  return Eigen::EigenSolver<Eigen::MatrixXd>(A, false).eigenvalues().cwiseAbs().maxCoeff();
}

ComplexSchurForm complex_schur(const Eigen::MatrixXd& A) {
  const Eigen::ComplexSchur<Eigen::MatrixXd> schur(A);
  ComplexSchurForm out;
  out.ok = schur.info() == Eigen::Success;
  if (out.ok) {
    out.T = schur.matrixT();
    out.U = schur.matrixU();
  }
  return out;
}

Eigen::MatrixXd least_squares_solve(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B) {
  return A.colPivHouseholderQr().solve(B);
}

struct Cholesky::Impl {
  explicit Impl(const Eigen::MatrixXd& A) : llt(A) {}
  Eigen::LLT<Eigen::MatrixXd> llt;
};

Cholesky::Cholesky(const Eigen::MatrixXd& A) : impl_(std::make_unique<Impl>(A)) {}
Cholesky::~Cholesky() = default;
Cholesky::Cholesky(Cholesky&&) noexcept = default;
Cholesky& Cholesky::operator=(Cholesky&&) noexcept = default;
bool Cholesky::ok() const { return impl_->llt.info() == Eigen::Success; }
Eigen::MatrixXd Cholesky::solve(const Eigen::MatrixXd& B) const { return impl_->llt.solve(B); }
Eigen::MatrixXd Cholesky::solve_lower(const Eigen::MatrixXd& B) const { return impl_->llt.matrixL().solve(B); }

}  // namespace proprio::codegen::dense_algebra
