#include "proprio/codegen/modes.hpp"

#include <Eigen/CholmodSupport>
#include <Spectra/MatOp/SparseSymMatProd.h>
#include <Spectra/SymGEigsShiftSolver.h>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "proprio/codegen/error.hpp"

namespace proprio::codegen {
namespace {

/// y = (K - sigma M)^{-1} x with one CHOLMOD factor: the operation Spectra's shift-invert mode needs.
class CholmodShiftInvert {
 public:
  using Scalar = double;
  CholmodShiftInvert(const Eigen::SparseMatrix<double>& K, const Eigen::SparseMatrix<double>& M)
      : K_(K), M_(M) {}
  Eigen::Index rows() const { return K_.rows(); }
  Eigen::Index cols() const { return K_.cols(); }
  void set_shift(double sigma) {
    Eigen::SparseMatrix<double> shifted = K_ - sigma * M_;
    factor_.compute(shifted);
    if (factor_.info() != Eigen::Success)
      throw Error("modes: K - sigma M is not positive definite (sigma = " + std::to_string(sigma) +
                  "); is the model clamped?");
  }
  void perform_op(const double* x_in, double* y_out) const {
    Eigen::Map<const Eigen::VectorXd> x(x_in, rows());
    Eigen::Map<Eigen::VectorXd> y(y_out, rows());
    y = factor_.solve(x);
  }

 private:
  const Eigen::SparseMatrix<double>& K_;
  const Eigen::SparseMatrix<double>& M_;
  Eigen::CholmodSupernodalLLT<Eigen::SparseMatrix<double>, Eigen::Lower> factor_;
};

}  // namespace

Eigen::VectorXd Modes::frequencies_hz() const {
  return eigenvalues.cwiseMax(0.0).cwiseSqrt() / (2.0 * std::numbers::pi);
}

Modes lowest_modes(const Eigen::SparseMatrix<double>& K, const Eigen::SparseMatrix<double>& M,
                   int count, double shift) {
  const auto n = K.rows();
  if (K.cols() != n || M.rows() != n || M.cols() != n)
    throw Error("modes: K and M must be square and of the same size");
  if (count < 1 || count >= n)
    throw Error("modes: count must be in [1, " + std::to_string(n - 1) + "], got " + std::to_string(count));

  CholmodShiftInvert op(K, M);
  Spectra::SparseSymMatProd<double> bop(M);
  // Krylov dimension: Spectra's recommendation (>= 2 nev), bounded by n.
  const Eigen::Index ncv = std::min<Eigen::Index>(n, std::max<Eigen::Index>(2 * count + 1, 20));
  Spectra::SymGEigsShiftSolver<CholmodShiftInvert, Spectra::SparseSymMatProd<double>,
                               Spectra::GEigsMode::ShiftInvert>
      solver(op, bop, count, ncv, shift);
  solver.init();
  solver.compute(Spectra::SortRule::LargestMagn, 1000, 1e-12, Spectra::SortRule::SmallestAlge);
  if (solver.info() != Spectra::CompInfo::Successful)
    throw Error("modes: shift-invert Lanczos did not converge for " + std::to_string(count) + " modes");

  Modes modes;
  modes.eigenvalues = solver.eigenvalues();
  modes.shapes = solver.eigenvectors();
  for (Eigen::Index j = 0; j < modes.shapes.cols(); ++j) {
    Eigen::Index imax = 0;
    modes.shapes.col(j).cwiseAbs().maxCoeff(&imax);
    if (modes.shapes(imax, j) < 0) modes.shapes.col(j) *= -1.0;
  }
  return modes;
}

}  // namespace proprio::codegen
