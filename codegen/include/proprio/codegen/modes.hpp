#pragma once
// Natural modes of the clamped model: the k lowest eigenpairs of K phi = omega^2 M phi, by
// shift-invert Lanczos (Spectra) with one sparse Cholesky factor (CHOLMOD) of K - sigma M.
// Used by `proprio modes`, the FEM tests, and the Ritz route of the model reduction (MATH.md §3).
#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <memory>

#include "proprio/codegen/sparse_cholesky.hpp"

namespace proprio::codegen {

struct Modes {
  Eigen::VectorXd eigenvalues;  ///< omega^2 (rad^2/s^2), ascending
  Eigen::MatrixXd shapes;       ///< n x k, M-orthonormal (Phi^T M Phi = I); each column's
                                ///< largest-magnitude entry made positive (deterministic sign)
  Eigen::VectorXd frequencies_hz() const;  ///< sqrt(omega^2) / (2 pi)
};

/// The `count` lowest modes of (K, M), both SPD n x n. `shift` sigma < lowest eigenvalue keeps
/// K - sigma M positive definite (0 is right for a clamped model). Throws Error if the solver
/// does not converge or K - sigma M is not positive definite (e.g. an unclamped model).
Modes lowest_modes(const Eigen::SparseMatrix<double>& K, const Eigen::SparseMatrix<double>& M,
                   int count, double shift = 0.0);

/// The lowest modes of (K, M), found in batches with ONE CHOLMOD factor of K - sigma M, which
/// also serves other solves with that matrix (the static responses K^{-1} B of the reduction).
///
/// grow(k) computes only the modes it does not have yet: shift-invert Lanczos (Spectra) on the
/// deflated operator (I - Phi Phi^T M) (K - sigma M)^{-1} M, whose eigenvalues are 0 on the modes
/// already found and 1 / (lambda_j - sigma) on the others, so its largest ones are the next
/// modes. Growing from k to 2k costs about what the k new modes cost, not a restart from scratch.
/// The modes are kept sorted by eigenvalue (a mode an earlier batch missed, e.g. one partner of a
/// symmetric pair, is merged in where it belongs). K and M are referenced: they must outlive it.
class ModeSolver {
 public:
  /// Factors K - shift M. Throws Error on mismatched sizes or a factor that fails (not positive
  /// definite: is the model clamped?).
  ModeSolver(const Eigen::SparseMatrix<double>& K, const Eigen::SparseMatrix<double>& M, double shift = 0.0);
  /// Shift 0 with a factor of K made elsewhere (FemModel::K_factor()): nothing is factored here.
  ModeSolver(const Eigen::SparseMatrix<double>& K, const Eigen::SparseMatrix<double>& M,
             std::shared_ptr<const SparseCholesky> K_factor);
  ~ModeSolver();
  ModeSolver(ModeSolver&&) noexcept;
  ModeSolver& operator=(ModeSolver&&) noexcept;
  ModeSolver(const ModeSolver&) = delete;
  ModeSolver& operator=(const ModeSolver&) = delete;

  /// At least `count` modes (1 <= count <= n - 1; more if a batch found more). Throws Error if
  /// Lanczos does not converge.
  const Modes& grow(int count);
  const Modes& modes() const;  ///< the modes found so far (possibly none)
  int size() const;            ///< number of modes found so far
  int n() const;
  double shift() const;
  /// (K - shift M)^{-1} B with the one factor. Throws Error if the result is not finite.
  Eigen::MatrixXd solve(const Eigen::MatrixXd& B) const;
  double factor_seconds() const;   ///< wall time of the factorization
  double lanczos_seconds() const;  ///< wall time of all grow() batches
  long solves() const;             ///< columns solved with the factor so far (Lanczos + solve())

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace proprio::codegen
