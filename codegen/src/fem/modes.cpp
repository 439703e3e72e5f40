#include "proprio/codegen/modes.hpp"

#include <Spectra/MatOp/SparseSymMatProd.h>
#include <Spectra/SymGEigsShiftSolver.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <numeric>
#include <string>

#include "proprio/codegen/error.hpp"

namespace proprio::codegen {

using SparseMatrixD = Eigen::SparseMatrix<double>;
using Factor = SparseCholesky;

struct ModeSolver::Impl {
  Impl(const SparseMatrixD& K_, const SparseMatrixD& M_, double shift_) : K(K_), M(M_), shift(shift_) {}
  const SparseMatrixD& K;
  const SparseMatrixD& M;
  double shift;
  std::shared_ptr<const Factor> factor;
  Modes modes;
  double factor_seconds = 0.0, lanczos_seconds = 0.0;
  mutable long solves = 0;
};

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

/// y = (I - Phi Phi^T M) (K - sigma M)^{-1} x: the operation Spectra's shift-invert mode needs
/// (it applies M first, so the iteration operator is the deflated (K - sigma M)^{-1} M), with the
/// modes already found projected out M-orthogonally. The factor is the solver's own, made once
/// for its shift, so set_shift only checks that Spectra asks for that shift.
class DeflatedShiftInvert {
 public:
  using Scalar = double;
  DeflatedShiftInvert(const Factor& factor, const SparseMatrixD& M, const Eigen::MatrixXd& Phi, double shift,
                      long& solves)
      : factor_(factor), M_(M), Phi_(Phi), shift_(shift), solves_(solves) {}
  Eigen::Index rows() const { return M_.rows(); }
  Eigen::Index cols() const { return M_.cols(); }
  void set_shift(double sigma) {
    if (sigma != shift_) throw Error("modes: internal error, Lanczos asked for a shift the factor was not made for");
  }
  void perform_op(const double* x_in, double* y_out) const {
    Eigen::Map<Eigen::VectorXd> y(y_out, rows());
    factor_.solve(x_in, y_out, 1);
    ++solves_;
    if (Phi_.cols() > 0) y.noalias() -= Phi_ * (Phi_.transpose() * (M_ * y));
  }

 private:
  const Factor& factor_;
  const SparseMatrixD& M_;
  const Eigen::MatrixXd& Phi_;
  double shift_;
  long& solves_;
};

void make_signs_deterministic(Eigen::MatrixXd& shapes) {
  for (Eigen::Index j = 0; j < shapes.cols(); ++j) {
    Eigen::Index imax = 0;
    shapes.col(j).cwiseAbs().maxCoeff(&imax);
    if (shapes(imax, j) < 0) shapes.col(j) *= -1.0;
  }
}

}  // namespace

Eigen::VectorXd Modes::frequencies_hz() const {
  return eigenvalues.cwiseMax(0.0).cwiseSqrt() / (2.0 * std::numbers::pi);
}

namespace {

void check_sizes(const SparseMatrixD& K, const SparseMatrixD& M) {
  const auto n = K.rows();
  if (n == 0 || K.cols() != n || M.rows() != n || M.cols() != n)
    throw Error("modes: K and M must be square, non-empty and of the same size");
}

}  // namespace

ModeSolver::ModeSolver(const SparseMatrixD& K, const SparseMatrixD& M, double shift)
    : impl_(std::make_unique<Impl>(K, M, shift)) {
  check_sizes(K, M);
  const auto t0 = Clock::now();
  const std::string what = "modes: K - sigma M (sigma = " + std::to_string(shift) + ")";
  const char* hint = "is the model clamped?";
  impl_->factor = shift == 0.0 ? std::make_shared<const Factor>(K, what, hint)
                               : std::make_shared<const Factor>(SparseMatrixD(K - shift * M), what, hint);
  impl_->factor_seconds = seconds_since(t0);
  impl_->modes.shapes.resize(K.rows(), 0);
}

ModeSolver::ModeSolver(const SparseMatrixD& K, const SparseMatrixD& M, std::shared_ptr<const SparseCholesky> K_factor)
    : impl_(std::make_unique<Impl>(K, M, 0.0)) {
  check_sizes(K, M);
  if (!K_factor || K_factor->rows() != K.rows()) throw Error("modes: the given factor is not one of this K");
  impl_->factor = std::move(K_factor);
  impl_->modes.shapes.resize(K.rows(), 0);
}

ModeSolver::~ModeSolver() = default;
ModeSolver::ModeSolver(ModeSolver&&) noexcept = default;
ModeSolver& ModeSolver::operator=(ModeSolver&&) noexcept = default;

const Modes& ModeSolver::modes() const { return impl_->modes; }
int ModeSolver::size() const { return static_cast<int>(impl_->modes.eigenvalues.size()); }
int ModeSolver::n() const { return static_cast<int>(impl_->K.rows()); }
double ModeSolver::shift() const { return impl_->shift; }
double ModeSolver::factor_seconds() const { return impl_->factor_seconds; }
double ModeSolver::lanczos_seconds() const { return impl_->lanczos_seconds; }
long ModeSolver::solves() const { return impl_->solves; }

Eigen::MatrixXd ModeSolver::solve(const Eigen::MatrixXd& B) const {
  if (B.rows() != n()) throw Error("modes: right-hand side has " + std::to_string(B.rows()) + " rows, expected " +
                                   std::to_string(n()));
  Eigen::MatrixXd X = impl_->factor->solve(B);
  impl_->solves += B.cols();
  if (!X.allFinite()) throw Error("modes: solve with K - sigma M gave a non-finite result");
  return X;
}

const Modes& ModeSolver::grow(int count) {
  Impl& s = *impl_;
  const int n = this->n();
  if (count < 1 || count >= n)
    throw Error("modes: count must be in [1, " + std::to_string(n - 1) + "], got " + std::to_string(count));
  const int have = size();
  if (count <= have) return s.modes;
  const auto t0 = Clock::now();
  const int want = count - have;
  // Krylov dimension: Spectra's recommendation (>= 2 nev), bounded by the dimension of the
  // deflated space (n - have: the operator is 0 on the modes already found).
  const Eigen::Index ncv = std::min<Eigen::Index>(n - have, std::max<Eigen::Index>(2 * want + 1, 20));
  DeflatedShiftInvert op(*s.factor, s.M, s.modes.shapes, s.shift, s.solves);
  Spectra::SparseSymMatProd<double> bop(s.M);
  Spectra::SymGEigsShiftSolver<DeflatedShiftInvert, Spectra::SparseSymMatProd<double>, Spectra::GEigsMode::ShiftInvert>
      solver(op, bop, want, ncv, s.shift);
  solver.init();
  solver.compute(Spectra::SortRule::LargestMagn, 1000, 1e-12, Spectra::SortRule::SmallestAlge);
  if (solver.info() != Spectra::CompInfo::Successful)
    throw Error("modes: shift-invert Lanczos did not converge for " + std::to_string(want) + " modes (after " +
                std::to_string(have) + " found)");
  Eigen::VectorXd lambda = solver.eigenvalues();
  Eigen::MatrixXd Y = solver.eigenvectors();
  if (have > 0) {
    // One more M-orthogonal projection against the earlier modes (the Lanczos basis was kept
    // orthogonal to them only to the solver's rounding), then M-normalize each column again.
    Y -= s.modes.shapes * (s.modes.shapes.transpose() * (s.M * Y));
    for (Eigen::Index j = 0; j < Y.cols(); ++j) Y.col(j) /= std::sqrt(Y.col(j).dot(s.M * Y.col(j)));
  }
  make_signs_deterministic(Y);

  // Merge, sorted by eigenvalue.
  Eigen::VectorXd all_lambda(have + lambda.size());
  all_lambda << s.modes.eigenvalues, lambda;
  Eigen::MatrixXd all_shapes(n, have + Y.cols());
  all_shapes << s.modes.shapes, Y;
  std::vector<int> order(static_cast<std::size_t>(all_lambda.size()));
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return all_lambda(a) < all_lambda(b); });
  if (!std::is_sorted(order.begin(), order.end())) {
    Eigen::VectorXd l2(all_lambda.size());
    Eigen::MatrixXd p2(n, all_shapes.cols());
    for (std::size_t i = 0; i < order.size(); ++i) {
      l2(static_cast<Eigen::Index>(i)) = all_lambda(order[i]);
      p2.col(static_cast<Eigen::Index>(i)) = all_shapes.col(order[i]);
    }
    all_lambda.swap(l2);
    all_shapes.swap(p2);
  }
  s.modes.eigenvalues = std::move(all_lambda);
  s.modes.shapes = std::move(all_shapes);
  s.lanczos_seconds += seconds_since(t0);
  return s.modes;
}

Modes lowest_modes(const Eigen::SparseMatrix<double>& K, const Eigen::SparseMatrix<double>& M,
                   int count, double shift) {
  const auto n = K.rows();
  if (K.cols() != n || M.rows() != n || M.cols() != n)
    throw Error("modes: K and M must be square and of the same size");
  if (count < 1 || count >= n)
    throw Error("modes: count must be in [1, " + std::to_string(n - 1) + "], got " + std::to_string(count));
  ModeSolver solver(K, M, shift);
  return solver.grow(count);
}

}  // namespace proprio::codegen
