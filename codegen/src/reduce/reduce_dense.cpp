// Exact gramians: the dense route's modal form and the Bartels–Stewart reference (MATH.md §3).
#include <complex>

#include "linalg/dense_algebra.hpp"
#include "reduce_detail.hpp"

namespace proprio::codegen {

using reduce_detail::hankel_from_factors;
using reduce_detail::modal_gramian_blocks;
using reduce_detail::psd_factor;

Eigen::MatrixXd solve_lyapunov(const Eigen::MatrixXd& A, const Eigen::MatrixXd& Q) {
  // Bartels–Stewart with the complex Schur form A = U T U^*: T Y + Y T^* = -U^* Q U is solved
  // column by column from the last one (T^* is lower triangular), each column a triangular solve.
  const Eigen::Index N = A.rows();
  if (A.cols() != N || Q.rows() != N || Q.cols() != N)
    throw ReductionError("solve_lyapunov: A and Q must be square and of the same size");
  using C = std::complex<double>;
  const dense_algebra::ComplexSchurForm schur = dense_algebra::complex_schur(A);
  if (!schur.ok) throw ReductionError("solve_lyapunov: Schur decomposition failed");
  const Eigen::MatrixXcd& T = schur.T;
  const Eigen::MatrixXcd& U = schur.U;
  for (Eigen::Index i = 0; i < N; ++i)
    if (!(T(i, i).real() < 0.0)) throw ReductionError("solve_lyapunov: A is not stable (Hurwitz)");
  const Eigen::MatrixXcd F = U.adjoint() * Q.cast<C>() * U;
  Eigen::MatrixXcd Y = Eigen::MatrixXcd::Zero(N, N);
  Eigen::VectorXcd rhs(N);
  for (Eigen::Index j = N - 1; j >= 0; --j) {
    rhs = -F.col(j);
    if (j + 1 < N) rhs.noalias() -= Y.rightCols(N - 1 - j) * T.row(j).tail(N - 1 - j).adjoint();
    const C shift = std::conj(T(j, j));
    for (Eigen::Index i = N - 1; i >= 0; --i) {
      C s = rhs(i);
      if (i + 1 < N) s -= (T.row(i).tail(N - 1 - i) * Y.col(j).tail(N - 1 - i)).value();
      Y(i, j) = s / (T(i, i) + shift);
    }
  }
  const Eigen::MatrixXd X = (U * Y * U.adjoint()).real();
  return 0.5 * (X + X.transpose());
}

PositionGramians lyapunov_position_gramians(const StructuralModel& model, const Eigen::MatrixXd& B_u) {
  const Eigen::Index n = model.n();
  const Eigen::MatrixXd Md = Eigen::MatrixXd(model.M);
  const Eigen::MatrixXd Kd = Eigen::MatrixXd(model.K);
  const dense_algebra::Cholesky Mf(Md);
  if (!Mf.ok()) throw ReductionError("lyapunov gramians: M is not positive definite");
  // Standard form of E z' = A z + B u, z = [v; x]: the gramian P is the same; the standard-form
  // Q~ = E^T Q E has the same position block because E's position block is I (MATH.md §3).
  Eigen::MatrixXd As = Eigen::MatrixXd::Zero(2 * n, 2 * n);
  As.topLeftCorner(n, n) = -Mf.solve(model.alpha * Md + model.beta * Kd);
  As.topRightCorner(n, n) = -Mf.solve(Kd);
  As.bottomLeftCorner(n, n).setIdentity();
  Eigen::MatrixXd Bs = Eigen::MatrixXd::Zero(2 * n, B_u.cols());
  Bs.topRows(n) = Mf.solve(B_u);
  const Eigen::MatrixXd Co = model.all_positions() ? Eigen::MatrixXd::Identity(n, n) : Eigen::MatrixXd(model.C_o);
  Eigen::MatrixXd Cz = Eigen::MatrixXd::Zero(Co.rows(), 2 * n);
  Cz.rightCols(n) = Co;
  const Eigen::MatrixXd P = solve_lyapunov(As, Bs * Bs.transpose());
  const Eigen::MatrixXd Q = solve_lyapunov(As.transpose(), Cz.transpose() * Cz);
  PositionGramians g;
  g.W_c = P.bottomRightCorner(n, n);
  g.W_o = Q.bottomRightCorner(n, n);
  g.hankel_values = hankel_from_factors(psd_factor(g.W_c), psd_factor(g.W_o));
  return g;
}

PositionGramians modal_position_gramians(const StructuralModel& model, const Eigen::MatrixXd& B_u) {
  const Eigen::MatrixXd Md = Eigen::MatrixXd(model.M);
  const dense_algebra::SymmetricEigen eig = dense_algebra::generalized_symmetric_eigen(Eigen::MatrixXd(model.K), Md);
  if (!eig.ok) throw ReductionError("modal gramians: generalized eigenproblem (K, M) failed");
  const Eigen::MatrixXd& Phi = eig.vectors;  // M-orthonormal
  const Eigen::MatrixXd Bm = Phi.transpose() * B_u;
  const Eigen::MatrixXd CPhi = reduce_detail::apply_output(model, Phi);
  Eigen::MatrixXd Dc, Do;
  modal_gramian_blocks(eig.values, model.alpha, model.beta, Bm * Bm.transpose(), CPhi.transpose() * CPhi, Dc,
                       Do);
  PositionGramians g;
  // x = Phi eta: W_c = Phi Dc Phi^T; the observability gramian transforms with Phi^{-1} = Phi^T M.
  g.W_c = Phi * Dc * Phi.transpose();
  g.W_o = Md * Phi * Do * Phi.transpose() * Md;
  g.hankel_values = hankel_from_factors(psd_factor(Dc), psd_factor(Do));
  return g;
}

}  // namespace proprio::codegen
