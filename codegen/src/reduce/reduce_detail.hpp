#pragma once
// Internals shared by the reduce*.cpp sources (not installed, not part of the API).
#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <chrono>
#include <ctime>
#include <optional>
#include <string>
#include <vector>

#include "proprio/codegen/modes.hpp"
#include "proprio/codegen/reduce.hpp"

namespace proprio::codegen {

struct ReductionWorkspace::Impl {
  explicit Impl(const StructuralModel& m) : model(m) {}
  const StructuralModel& model;
  /// The factor of K and the Lanczos modes (made on first use, timed as "factor K").
  std::optional<ModeSolver> solver;
  /// Dense route: all n modes of (K, M) (then `complete`).
  bool complete = false;
  Modes dense;
  /// (C_o Phi)^T (C_o Phi) for the modes held (Phi^T Phi for all positions), and C_o Phi for a
  /// sensor output; recomputed when the modes change.
  Eigen::MatrixXd out_gram, out_modes;
  int gram_size = -1;
  std::vector<PhaseTime> phases;

  ModeSolver& modes_solver();
  const Modes& modes() const;
  int size() const { return static_cast<int>(modes().eigenvalues.size()); }
  const Eigen::MatrixXd& output_gram();
  void add_phase(const std::string& name, double wall_s, double cpu_s);
};

namespace reduce_detail {

/// Wall and CPU time of a scope, added to a workspace phase by stop() (or the destructor).
class PhaseTimer {
 public:
  PhaseTimer(ReductionWorkspace::Impl& ws, std::string name)
      : ws_(&ws), name_(std::move(name)), wall0_(std::chrono::steady_clock::now()), cpu0_(std::clock()) {}
  ~PhaseTimer() { stop(); }
  PhaseTimer(const PhaseTimer&) = delete;
  PhaseTimer& operator=(const PhaseTimer&) = delete;
  void stop() {
    if (!ws_) return;
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0_).count();
    const double cpu = static_cast<double>(std::clock() - cpu0_) / CLOCKS_PER_SEC;
    ws_->add_phase(name_, wall, cpu);
    ws_ = nullptr;
  }

 private:
  ReductionWorkspace::Impl* ws_;
  std::string name_;
  std::chrono::steady_clock::time_point wall0_;
  std::clock_t cpu0_;
};

/// Balancing inside an M-orthonormal basis V (V^T M V = I) of a Rayleigh-damped system:
/// Kv = V^T K V, Bv = V^T B (weighted inputs), Gout = (C_o V)^T (C_o V).
struct SubspaceBalance {
  Eigen::VectorXd sigma;   ///< all Hankel values of the projected system, descending
  Eigen::MatrixXd T;       ///< k x ncols: the leading balancing columns are U = V T
  Eigen::VectorXd omega2;  ///< eigenvalues of Kv, ascending (omega^2 of the projected system)
};
SubspaceBalance balance_in_subspace(const Eigen::MatrixXd& Kv, const Eigen::MatrixXd& Bv,
                                    const Eigen::MatrixXd& Gout, double alpha, double beta, int ncols);

/// Exact modal blocks of the position gramians (docs/reduction.md): for modes with omega^2
/// `lambda`, damping c_i = alpha + beta lambda_i, input Gram G = Bm Bm^T and output Gram H,
/// Dc = eta-eta block of P, Do = eta-eta block of Q, in modal coordinates.
void modal_gramian_blocks(const Eigen::VectorXd& lambda, double alpha, double beta, const Eigen::MatrixXd& G,
                          const Eigen::MatrixXd& H, Eigen::MatrixXd& Dc, Eigen::MatrixXd& Do);

/// F with D = F F^T for a symmetric positive semidefinite D (eigen-decomposition; eigenvalues
/// below a relative threshold are dropped, so the factor has the numerical rank of D).
Eigen::MatrixXd psd_factor(const Eigen::MatrixXd& D);

/// sqrt(eig(W_c W_o)) from the two gramians' factors, descending.
Eigen::VectorXd hankel_from_factors(const Eigen::MatrixXd& Rc, const Eigen::MatrixXd& Ro);

/// Column scaling of B_u used in the gramians (ReductionOptions::weighting); `static_response`
/// is K^{-1} B_u.
Eigen::VectorXd input_weights(const StructuralModel& model, const Eigen::MatrixXd& static_response,
                              InputWeighting weighting);

/// Numerical rank of C_o K^{-1} B_u: the order any reduced model needs to reproduce the static
/// output response of every input independently.
int static_output_rank(const StructuralModel& model, const Eigen::MatrixXd& static_response);

/// Output applied to a block of position vectors: C_o X (or X when C_o = I).
Eigen::MatrixXd apply_output(const StructuralModel& model, const Eigen::MatrixXd& X);

/// Fills a ReducedModel from a balancing basis U (n x (r + extra)) and the Hankel values.
void finish_reduced_model(const StructuralModel& model, const CaseInputs& inputs, const Eigen::VectorXd& weights,
                          const Eigen::VectorXd& sigma, Eigen::MatrixXd U, const ReductionOptions& options,
                          ReducedModel& out);

/// Checks options and the case's sizes; throws ReductionError.
void check_inputs(const StructuralModel& model, const CaseInputs& inputs, const ReductionOptions& options);

/// Order by energy: smallest r with sum_{i<=r} sigma_i >= energy sum_i sigma_i.
int order_for_energy(const Eigen::VectorXd& sigma, double energy);

}  // namespace reduce_detail
}  // namespace proprio::codegen
