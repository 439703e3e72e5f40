// The reduction routes behind reduce_cases (MATH.md §3, docs/reduction.md):
//  dense - full generalized eigendecomposition of (K, M) and exact modal gramians;
//  ritz  - lowest k modes by shift-invert Lanczos plus static corrections K^{-1} B_u,
//          M-orthonormalized into V, exact gramians of the projected system; k doubled for all
//          cases together (the modes are the robot's, computed once, only the new ones per step)
//          until each case's retained Hankel values converge.
// Both share one ReductionWorkspace (factor of K, modes, output Gram) with the error evaluation.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <optional>
#include <string>

#include "proprio/codegen/modes.hpp"
#include "linalg/dense_algebra.hpp"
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
        "equation has a rank-n right-hand side, and one ADI shift (a complex sparse LU of s^2 M + s C + K) "
        "already costs 3x the whole Ritz reduction at 96,636 dof (docs/reduction.md, docs/performance.md); "
        "use 'ritz' or 'dense'");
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

// ---- the workspace -----------------------------------------------------------------------------

ReductionWorkspace::ReductionWorkspace(const StructuralModel& model) : impl_(std::make_unique<Impl>(model)) {}
ReductionWorkspace::~ReductionWorkspace() = default;
const std::vector<PhaseTime>& ReductionWorkspace::phases() const { return impl_->phases; }
int ReductionWorkspace::modes_computed() const { return impl_->size(); }

ModeSolver& ReductionWorkspace::Impl::modes_solver() {
  if (!solver) {
    PhaseTimer timer(*this, "factor K");
    try {
      if (model.K_factor) solver.emplace(model.K, model.M, model.K_factor);
      else solver.emplace(model.K, model.M, 0.0);
    } catch (const Error& e) {
      throw ReductionError(std::string("reduce: ") + e.what());
    }
  }
  return *solver;
}

const Modes& ReductionWorkspace::Impl::modes() const {
  static const Modes none;
  if (complete) return dense;
  return solver ? solver->modes() : none;
}

const Eigen::MatrixXd& ReductionWorkspace::Impl::output_gram() {
  const int k = size();
  if (gram_size != k) {
    const Modes& m = modes();
    if (model.all_positions()) {
      out_modes.resize(0, 0);
      out_gram = m.shapes.transpose() * m.shapes;
    } else {
      out_modes = model.C_o * m.shapes;
      out_gram = out_modes.transpose() * out_modes;
    }
    gram_size = k;
  }
  return out_gram;
}

void ReductionWorkspace::Impl::add_phase(const std::string& name, double wall_s, double cpu_s) {
  for (auto& p : phases)
    if (p.phase == name) {
      p.wall_s += wall_s;
      p.cpu_s += cpu_s;
      return;
    }
  phases.push_back({name, wall_s, cpu_s});
}

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

/// X made M-orthogonal to Phi and M-orthonormal itself (two passes of block Gram–Schmidt, Gram
/// matrix by eigen-decomposition so that dependent directions are dropped).
Eigen::MatrixXd orthonormalize_against(const SparseMatrix& M, const Eigen::Ref<const Eigen::MatrixXd>& Phi,
                                       Eigen::MatrixXd X) {
  const double scale0 = std::sqrt(std::max((X.transpose() * (M * X)).trace(), 0.0));
  for (int pass = 0; pass < 2; ++pass) {
    if (Phi.cols() > 0) X -= Phi * (Phi.transpose() * (M * X));
    const Eigen::MatrixXd MX = M * X;
    const Eigen::MatrixXd G = X.transpose() * MX;
    const dense_algebra::SymmetricEigen eig = dense_algebra::symmetric_eigen(0.5 * (G + G.transpose()));
    const Eigen::VectorXd& ev = eig.values;
    // Directions whose part outside span(Phi) is below 1e-10 of the static vectors' size are
    // already represented by the modes; keeping them would only add rounding noise.
    const double floor = std::max(1e-20 * scale0 * scale0, 1e-28);
    int keep = 0;
    for (Eigen::Index i = 0; i < ev.size(); ++i)
      if (ev(i) > floor) ++keep;
    Eigen::MatrixXd W(G.rows(), keep);
    int c = 0;
    for (Eigen::Index i = ev.size() - 1; i >= 0; --i)
      if (ev(i) > floor) W.col(c++) = eig.vectors.col(i) / std::sqrt(ev(i));
    X = X * W;
  }
  return X;
}

/// One case in the Ritz subspace V = [Phi_k, X] (the k lowest modes and the case's static
/// corrections, M-orthonormalized): the projected system and its exact balancing.
struct RitzStep {
  int k = 0;
  Eigen::MatrixXd X;  // n x s, M-orthonormal and M-orthogonal to Phi_k
  SubspaceBalance bal;
};

RitzStep ritz_step(ReductionWorkspace::Impl& ws, int k, const Eigen::MatrixXd& corrections, const Eigen::MatrixXd& Bw,
                   int leading) {
  const StructuralModel& model = ws.model;
  const Modes& modes = ws.modes();
  const auto Phi = modes.shapes.leftCols(k);
  RitzStep st;
  st.k = k;
  st.X = orthonormalize_against(model.M, Phi, corrections);
  const Eigen::MatrixXd& X = st.X;
  const Eigen::Index s = X.cols();
  // Projected stiffness Kv = V^T K V: the modes' block is diag(lambda) (Phi^T K Phi = Lambda to
  // Lanczos accuracy); the border Phi^T K X is not assumed zero.
  const Eigen::MatrixXd KX = model.K * X;
  Eigen::MatrixXd Kv(k + s, k + s);
  Kv.topLeftCorner(k, k) = modes.eigenvalues.head(k).asDiagonal();
  Kv.topRightCorner(k, s) = Phi.transpose() * KX;
  Kv.bottomLeftCorner(s, k) = Kv.topRightCorner(k, s).transpose();
  Kv.bottomRightCorner(s, s) = X.transpose() * KX;
  Eigen::MatrixXd Bv(k + s, Bw.cols());
  Bv.topRows(k) = Phi.transpose() * Bw;
  Bv.bottomRows(s) = X.transpose() * Bw;
  // Output Gram (C_o V)^T (C_o V); the modes' block is computed once per k for all cases.
  const Eigen::MatrixXd& gram = ws.output_gram();
  Eigen::MatrixXd Gout(k + s, k + s);
  Gout.topLeftCorner(k, k) = gram.topLeftCorner(k, k);
  if (model.all_positions()) {
    Gout.topRightCorner(k, s) = Phi.transpose() * X;
    Gout.bottomRightCorner(s, s) = X.transpose() * X;
  } else {
    const Eigen::MatrixXd CX = model.C_o * X;
    Gout.topRightCorner(k, s) = ws.out_modes.leftCols(k).transpose() * CX;
    Gout.bottomRightCorner(s, s) = CX.transpose() * CX;
  }
  Gout.bottomLeftCorner(s, k) = Gout.topRightCorner(k, s).transpose();
  st.bal = balance_in_subspace(Kv, Bv, Gout, model.alpha, model.beta, leading);
  return st;
}

/// The convergence test of the Ritz route (ReductionOptions): over the values the reduced model
/// keeps, sigma_1 .. sigma_{r + extra}, the largest relative change of those above the floor and
/// the largest change / sigma_1 of those below it.
struct Change {
  double relative = 1.0, absolute = 1.0;
  bool converged(const ReductionOptions& o) const {
    return relative < o.ritz_tolerance && absolute < o.ritz_abs_tolerance;
  }
};

Change hankel_change(const Eigen::VectorXd& now, const Eigen::VectorXd& before, const ReductionOptions& o) {
  Change c{0.0, 0.0};
  if (now.size() == 0 || before.size() == 0) return {1.0, 1.0};
  const int r = std::min(order_for_energy(now, o.energy), o.max_order);
  const int count = std::min<int>(r + o.extra_columns, static_cast<int>(now.size()));
  const double s1 = now(0);
  for (int i = 0; i < count; ++i) {
    // A value the previous subspace did not have at all counts as fully changed.
    const double d = i < before.size() ? std::abs(now(i) - before(i)) : now(i);
    if (now(i) >= o.ritz_floor * s1) c.relative = std::max(c.relative, d / now(i));
    else c.absolute = std::max(c.absolute, d / s1);
  }
  return c;
}

void report(const ProgressCallback& progress, const std::string& stage, double fraction) {
  if (progress) progress(stage, fraction);
}

std::string sci(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.1e", x);
  return buf;
}

}  // namespace

std::vector<ReducedModel> reduce_cases(const StructuralModel& model, const std::vector<CaseInputs>& cases,
                                       const ReductionOptions& options, const ProgressCallback& progress) {
  ReductionWorkspace ws(model);
  return reduce_cases(model, cases, options, ws, progress);
}

std::vector<ReducedModel> reduce_cases(const StructuralModel& model, const std::vector<CaseInputs>& cases,
                                       const ReductionOptions& options, ReductionWorkspace& workspace,
                                       const ProgressCallback& progress) {
  ReductionWorkspace::Impl& ws = workspace.impl();
  if (&ws.model != &model) throw ReductionError("reduce: the workspace was made for another model");
  if (cases.empty()) throw ReductionError("reduce: no contact case to reduce");
  for (const auto& c : cases) check_inputs(model, c, options);
  if (options.ritz_static_blocks < 1) throw ReductionError("reduce: ritz_static_blocks must be >= 1");
  if (!(options.ritz_tolerance > 0.0) || !(options.ritz_abs_tolerance > 0.0))
    throw ReductionError("reduce: ritz_tolerance and ritz_abs_tolerance must be > 0");
  const int n = model.n();
  ReductionRoute route = options.route;
  if (route == ReductionRoute::automatic) route = n <= options.dense_limit ? ReductionRoute::dense : ReductionRoute::ritz;
  const int leading = options.max_order + options.extra_columns;  // columns of U we need
  const auto t_all = Clock::now();

  report(progress, "factor K", 0.0);
  ModeSolver& solver = ws.modes_solver();

  // Per case: static responses K^{-1} B_u (one factor for all), the order check, input weights.
  const std::size_t nc = cases.size();
  std::vector<Eigen::MatrixXd> Bw(nc), corrections(nc);
  std::vector<Eigen::VectorXd> weights(nc);
  {
    PhaseTimer timer(ws, "static corrections");
    for (std::size_t ci = 0; ci < nc; ++ci) {
      const CaseInputs& inputs = cases[ci];
      const Eigen::MatrixXd Xs = solver.solve(inputs.B_u);
      const int needed = static_output_rank(model, Xs);
      if (options.max_order < needed)
        throw ReductionError("reduce: case '" + inputs.name + "': max_order " + std::to_string(options.max_order) +
                             " is smaller than " + std::to_string(needed) +
                             ", the rank of the outputs' static response to the case's inputs (every input must "
                             "be reproducible at steady state); raise reduction.max_order");
      weights[ci] = input_weights(model, Xs, options.weighting);
      Bw[ci] = inputs.B_u * weights[ci].asDiagonal();
      if (route == ReductionRoute::ritz) {
        // The Krylov blocks K^{-1} B_u, (K^{-1} M) K^{-1} B_u, ... about s = 0 (one factor).
        const Eigen::Index m = Xs.cols();
        corrections[ci].resize(n, m * options.ritz_static_blocks);
        corrections[ci].leftCols(m) = Xs;
        for (int b = 1; b < options.ritz_static_blocks; ++b)
          corrections[ci].middleCols(b * m, m) = solver.solve(model.M * corrections[ci].middleCols((b - 1) * m, m));
      }
    }
  }

  std::vector<ReducedModel> out(nc);
  if (route == ReductionRoute::dense) {
    if (!ws.complete) {
      report(progress, "dense eigendecomposition (n = " + std::to_string(n) + ")", 0.0);
      PhaseTimer timer(ws, "modes (dense eigendecomposition)");
      dense_algebra::SymmetricEigen eig =
          dense_algebra::generalized_symmetric_eigen(Eigen::MatrixXd(model.K), Eigen::MatrixXd(model.M));
      if (!eig.ok) throw ReductionError("reduce (dense): generalized eigenproblem (K, M) failed");
      ws.dense.eigenvalues = std::move(eig.values);
      ws.dense.shapes = std::move(eig.vectors);
      ws.complete = true;
      ws.gram_size = -1;
    }
    const Modes& modes = ws.modes();
    const Eigen::MatrixXd& gram = ws.output_gram();
    PhaseTimer timer(ws, "balancing");
    for (std::size_t ci = 0; ci < nc; ++ci) {
      report(progress, "case '" + cases[ci].name + "': exact gramians", static_cast<double>(ci) / nc);
      const SubspaceBalance bal = balance_in_subspace(modes.eigenvalues.asDiagonal().toDenseMatrix(),
                                                      modes.shapes.transpose() * Bw[ci], gram, model.alpha,
                                                      model.beta, leading);
      ReducedModel& rm = out[ci];
      rm.route = route;
      finish_reduced_model(model, cases[ci], weights[ci], bal.sigma, modes.shapes * bal.T, options, rm);
      rm.basis_size = n;
      rm.modes_used = n;
      const int nf = std::min<int>(n, 200);
      rm.natural_frequencies_hz = modes.eigenvalues.head(nf).cwiseMax(0.0).cwiseSqrt() / (2.0 * std::numbers::pi);
    }
  } else {
    // Ritz route: k grows for all cases together (the modes do not depend on the case); a case
    // whose retained Hankel values have converged is finished at that k and leaves the loop.
    const int kmax = std::min(options.ritz_max_modes, n - 1);
    int k = options.ritz_initial_modes > 0 ? options.ritz_initial_modes : std::max(24, leading);
    k = std::min(k, kmax);
    std::vector<std::optional<RitzStep>> previous(nc);
    std::vector<bool> done(nc, false);
    std::size_t remaining = nc;
    for (;;) {
      report(progress, std::to_string(k) + " modes (Lanczos)", 1.0 - static_cast<double>(remaining) / nc);
      {
        PhaseTimer timer(ws, "modes (Lanczos)");
        solver.grow(k);
      }
      PhaseTimer timer(ws, "balancing");
      for (std::size_t ci = 0; ci < nc; ++ci) {
        if (done[ci]) continue;
        report(progress, "case '" + cases[ci].name + "': " + std::to_string(k) + " modes",
               1.0 - static_cast<double>(remaining) / nc);
        RitzStep st = ritz_step(ws, k, corrections[ci], Bw[ci], leading);
        const Change change = previous[ci] ? hankel_change(st.bal.sigma, previous[ci]->bal.sigma, options) : Change{};
        const bool last = k >= n - 1;
        if (change.converged(options) || last) {
          ReducedModel& rm = out[ci];
          rm.route = route;
          const auto Phi = ws.modes().shapes.leftCols(k);
          const Eigen::Index s = st.X.cols();
          Eigen::MatrixXd U = Phi * st.bal.T.topRows(k) + st.X * st.bal.T.bottomRows(s);
          finish_reduced_model(model, cases[ci], weights[ci], st.bal.sigma, std::move(U), options, rm);
          rm.basis_size = static_cast<int>(k + s);
          rm.modes_used = k;
          rm.ritz_change = change.relative;
          rm.ritz_abs_change = change.absolute;
          rm.natural_frequencies_hz = ws.modes().frequencies_hz().head(std::min(k, 200));
          done[ci] = true;
          --remaining;
        } else if (k >= kmax) {
          throw ReductionError("reduce (ritz): case '" + cases[ci].name + "': the retained Hankel values still change by " +
                               sci(change.relative) + " (relative, values >= " + sci(options.ritz_floor) +
                               " sigma_1) / " + sci(change.absolute) + " sigma_1 (smaller values) with " +
                               std::to_string(k) + " modes; raise ritz_max_modes, loosen ritz_tolerance / "
                               "ritz_abs_tolerance, or use the dense route");
        } else {
          previous[ci] = std::move(st);
        }
      }
      if (remaining == 0) break;
      k = std::min(2 * k, kmax);
    }
  }
  // Everything here is shared by the cases (the factor, the modes, the loop over k): split evenly.
  const double total = seconds_since(t_all);
  for (auto& m : out) m.time_s = total / static_cast<double>(nc);
  report(progress, "reduction done", 1.0);
  return out;
}

ReducedModel reduce_case(const StructuralModel& model, const CaseInputs& inputs, const ReductionOptions& options) {
  return reduce_cases(model, {inputs}, options).front();
}

}  // namespace proprio::codegen
