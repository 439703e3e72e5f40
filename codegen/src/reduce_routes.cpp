// The reduction routes behind reduce_cases (MATH.md §3, docs/reduction.md):
//  dense - full generalized eigendecomposition of (K, M) and exact modal gramians;
//  ritz  - lowest k modes by shift-invert Lanczos plus static corrections K^{-1} B_u,
//          M-orthonormalized into V, exact gramians of the projected system, k doubled until the
//          leading Hankel values converge.
#include <Eigen/CholmodSupport>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <optional>
#include <string>

#include "proprio/codegen/modes.hpp"
#include "reduce_detail.hpp"

namespace proprio::codegen {

using namespace reduce_detail;

ReductionRoute parse_route(std::string_view name) {
  if (name == "dense") return ReductionRoute::dense;
  if (name == "ritz") return ReductionRoute::ritz;
  if (name == "auto" || name == "automatic") return ReductionRoute::automatic;
  if (name == "adi")
    throw ReductionError(
        "reduce: route 'adi' is not provided: with the default all-positions output the observability "
        "equation has a rank-n right-hand side, and the Ritz route is faster at every measured size "
        "(docs/reduction.md); use 'ritz' or 'dense'");
  throw ReductionError("reduce: unknown route '" + std::string(name) + "' (expected dense, ritz or auto)");
}

std::string route_name(ReductionRoute route) {
  switch (route) {
    case ReductionRoute::dense: return "dense";
    case ReductionRoute::ritz: return "ritz";
    case ReductionRoute::automatic: return "auto";
  }
  return "auto";
}

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

/// K^{-1} B by one CHOLMOD factor of K, shared by all cases.
class StaticSolver {
 public:
  explicit StaticSolver(const SparseMatrix& K) {
    factor_.compute(K);
    if (factor_.info() != Eigen::Success)
      throw ReductionError("reduce: K is not positive definite (is the model clamped?)");
  }
  Eigen::MatrixXd solve(const Eigen::MatrixXd& B) const {
    Eigen::MatrixXd X = factor_.solve(B);
    if (factor_.info() != Eigen::Success || !X.allFinite()) throw ReductionError("reduce: static solve K^{-1} B_u failed");
    return X;
  }

 private:
  Eigen::CholmodDecomposition<SparseMatrix, Eigen::Lower> factor_;
};

/// All modes (dense route), shared by the cases.
struct DenseModes {
  Eigen::VectorXd lambda;
  Eigen::MatrixXd Phi;   // M-orthonormal
  Eigen::MatrixXd Gout;  // (C_o Phi)^T (C_o Phi)
};

DenseModes dense_modes(const StructuralModel& model) {
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> eig(Eigen::MatrixXd(model.K), Eigen::MatrixXd(model.M));
  if (eig.info() != Eigen::Success) throw ReductionError("reduce (dense): generalized eigenproblem (K, M) failed");
  DenseModes d;
  d.lambda = eig.eigenvalues();
  d.Phi = eig.eigenvectors();
  const Eigen::MatrixXd CPhi = apply_output(model, d.Phi);
  d.Gout = CPhi.transpose() * CPhi;
  return d;
}

/// The lowest modes, computed once for the largest k any case asked for; smaller k use a prefix.
class ModeCache {
 public:
  explicit ModeCache(const StructuralModel& model) : model_(model) {}
  const Modes& get(int k) {
    if (modes_.shapes.cols() < k) {
      const auto t0 = Clock::now();
      modes_ = lowest_modes(model_.K, model_.M, k);
      seconds_ += seconds_since(t0);
    }
    return modes_;
  }
  double seconds() const { return seconds_; }

 private:
  const StructuralModel& model_;
  Modes modes_;
  double seconds_ = 0.0;
};

/// [Phi, X] with X made M-orthogonal to Phi and M-orthonormal itself (two passes of block
/// Gram–Schmidt, Gram matrix by eigen-decomposition so dependent directions are dropped).
Eigen::MatrixXd extend_basis(const SparseMatrix& M, const Eigen::MatrixXd& Phi, Eigen::MatrixXd X) {
  const double scale0 = std::sqrt(std::max((X.transpose() * (M * X)).trace(), 0.0));
  for (int pass = 0; pass < 2; ++pass) {
    X -= Phi * (Phi.transpose() * (M * X));
    const Eigen::MatrixXd MX = M * X;
    const Eigen::MatrixXd G = X.transpose() * MX;
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(0.5 * (G + G.transpose()));
    const Eigen::VectorXd& ev = eig.eigenvalues();
    // Directions whose part outside span(Phi) is below 1e-10 of the static vectors' size are
    // already represented by the modes; keeping them would only add rounding noise.
    const double floor = std::max(1e-20 * scale0 * scale0, 1e-28);
    int keep = 0;
    for (Eigen::Index i = 0; i < ev.size(); ++i)
      if (ev(i) > floor) ++keep;
    Eigen::MatrixXd W(G.rows(), keep);
    int c = 0;
    for (Eigen::Index i = ev.size() - 1; i >= 0; --i)
      if (ev(i) > floor) W.col(c++) = eig.eigenvectors().col(i) / std::sqrt(ev(i));
    X = X * W;
  }
  Eigen::MatrixXd V(Phi.rows(), Phi.cols() + X.cols());
  V << Phi, X;
  return V;
}

double max_relative_change(const Eigen::VectorXd& now, const Eigen::VectorXd& before, int count, double floor) {
  const int c = std::min<int>({count, static_cast<int>(now.size()), static_cast<int>(before.size())});
  if (c == 0) return 1.0;
  double worst = 0.0;
  for (int i = 0; i < c && now(i) >= floor * now(0); ++i)
    worst = std::max(worst, std::abs(now(i) - before(i)) / now(i));
  return worst;
}

void report(const ProgressCallback& progress, const std::string& stage, double fraction) {
  if (progress) progress(stage, fraction);
}

}  // namespace

std::vector<ReducedModel> reduce_cases(const StructuralModel& model, const std::vector<CaseInputs>& cases,
                                       const ReductionOptions& options, const ProgressCallback& progress) {
  if (cases.empty()) throw ReductionError("reduce: no contact case to reduce");
  for (const auto& c : cases) check_inputs(model, c, options);
  const int n = model.n();
  ReductionRoute route = options.route;
  if (route == ReductionRoute::automatic) route = n <= options.dense_limit ? ReductionRoute::dense : ReductionRoute::ritz;
  const int leading = options.max_order + options.extra_columns;  // columns of U we need

  const auto t_shared = Clock::now();
  report(progress, "factor K", 0.0);
  const StaticSolver statics(model.K);
  std::optional<DenseModes> dense;
  if (route == ReductionRoute::dense) {
    report(progress, "dense eigendecomposition (n = " + std::to_string(n) + ")", 0.0);
    dense = dense_modes(model);
  }
  double shared_seconds = seconds_since(t_shared);
  ModeCache cache(model);

  std::vector<ReducedModel> out(cases.size());
  std::vector<double> own_seconds(cases.size(), 0.0);
  for (std::size_t ci = 0; ci < cases.size(); ++ci) {
    const CaseInputs& inputs = cases[ci];
    const auto t0 = Clock::now();
    const double modes_before = cache.seconds();
    const double frac = static_cast<double>(ci) / static_cast<double>(cases.size());
    report(progress, "case '" + inputs.name + "': static corrections", frac);
    const Eigen::MatrixXd Xs = statics.solve(inputs.B_u);
    if (options.ritz_static_blocks < 1) throw ReductionError("reduce: ritz_static_blocks must be >= 1");
    const int needed = static_output_rank(model, Xs);
    if (options.max_order < needed)
      throw ReductionError("reduce: case '" + inputs.name + "': max_order " + std::to_string(options.max_order) +
                           " is smaller than " + std::to_string(needed) +
                           ", the rank of the outputs' static response to the case's inputs (every input must "
                           "be reproducible at steady state); raise reduction.max_order");
    const Eigen::VectorXd w = input_weights(model, Xs, options.weighting);
    const Eigen::MatrixXd Bw = inputs.B_u * w.asDiagonal();
    ReducedModel& rm = out[ci];
    rm.route = route;
    if (route == ReductionRoute::dense) {
      report(progress, "case '" + inputs.name + "': exact gramians", frac);
      const SubspaceBalance bal = balance_in_subspace(dense->lambda.asDiagonal().toDenseMatrix(),
                                                      dense->Phi.transpose() * Bw, dense->Gout, model.alpha,
                                                      model.beta, leading);
      finish_reduced_model(model, inputs, w, bal.sigma, dense->Phi * bal.T, options, rm);
      rm.basis_size = n;
      rm.modes_used = n;
      const int nf = std::min<int>(n, 200);
      rm.natural_frequencies_hz = dense->lambda.head(nf).cwiseMax(0.0).cwiseSqrt() / (2.0 * std::numbers::pi);
    } else {
      // k: at least twice the columns we keep, doubled until the leading Hankel values settle.
      const int kmax = std::min(options.ritz_max_modes, n - 1);
      int k = options.ritz_initial_modes > 0 ? options.ritz_initial_modes : std::max(24, 2 * leading);
      k = std::min(k, kmax);
      // Static corrections: the Krylov blocks K^{-1} B_u, (K^{-1} M) K^{-1} B_u, ... (one factor).
      Eigen::MatrixXd corrections(n, Xs.cols() * options.ritz_static_blocks);
      corrections.leftCols(Xs.cols()) = Xs;
      for (int b = 1; b < options.ritz_static_blocks; ++b)
        corrections.middleCols(b * Xs.cols(), Xs.cols()) =
            statics.solve(model.M * corrections.middleCols((b - 1) * Xs.cols(), Xs.cols()));
      Eigen::VectorXd previous;
      SubspaceBalance bal;
      Eigen::MatrixXd V;
      double change = 1.0;
      for (;;) {
        report(progress, "case '" + inputs.name + "': " + std::to_string(k) + " modes", frac);
        const Modes& modes = cache.get(k);
        V = extend_basis(model.M, modes.shapes.leftCols(k), corrections);
        const Eigen::MatrixXd KV = model.K * V;
        const Eigen::MatrixXd CV = apply_output(model, V);
        bal = balance_in_subspace(V.transpose() * KV, V.transpose() * Bw, CV.transpose() * CV, model.alpha,
                                  model.beta, leading);
        if (previous.size() > 0) change = max_relative_change(bal.sigma, previous, leading, options.ritz_floor);
        if (change < options.ritz_tolerance || k >= n - 1) break;
        if (k >= kmax)
          throw ReductionError("reduce (ritz): case '" + inputs.name + "': the leading Hankel values still change by " +
                               std::to_string(change) + " (relative) with " + std::to_string(k) +
                               " modes; raise ritz_max_modes or use the dense route");
        previous = bal.sigma;
        k = std::min(2 * k, kmax);
      }
      finish_reduced_model(model, inputs, w, bal.sigma, V * bal.T, options, rm);
      rm.basis_size = static_cast<int>(V.cols());
      rm.modes_used = k;
      rm.ritz_change = change;
      const Modes& modes = cache.get(k);
      rm.natural_frequencies_hz = modes.frequencies_hz().head(std::min<Eigen::Index>(k, 200));
    }
    const double modes_here = cache.seconds() - modes_before;
    shared_seconds += modes_here;
    own_seconds[ci] = seconds_since(t0) - modes_here;
  }
  // The factor of K, the dense eigendecomposition and the Lanczos modes serve every case.
  for (std::size_t ci = 0; ci < cases.size(); ++ci)
    out[ci].time_s = own_seconds[ci] + shared_seconds / static_cast<double>(cases.size());
  report(progress, "reduction done", 1.0);
  return out;
}

ReducedModel reduce_case(const StructuralModel& model, const CaseInputs& inputs, const ReductionOptions& options) {
  return reduce_cases(model, {inputs}, options).front();
}

}  // namespace proprio::codegen
