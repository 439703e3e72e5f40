#pragma once
// Natural modes of the clamped model: the k lowest eigenpairs of K phi = omega^2 M phi, by
// shift-invert Lanczos (Spectra) with one sparse Cholesky factor (CHOLMOD) of K - sigma M.
// Used by `proprio modes`, the FEM tests, and the Ritz route of the model reduction (MATH.md §3).
#include <Eigen/Core>
#include <Eigen/SparseCore>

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

}  // namespace proprio::codegen
