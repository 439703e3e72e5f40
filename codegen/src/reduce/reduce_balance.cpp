// Position balancing (MATH.md §3) in an M-orthonormal basis, the exact modal gramian blocks,
// the reduced model's matrices and the reduced PMI model (§4).
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "linalg/dense_algebra.hpp"
#include "reduce_detail.hpp"

namespace proprio::codegen {
namespace reduce_detail {

void modal_gramian_blocks(const Eigen::VectorXd& lambda, double alpha, double beta, const Eigen::MatrixXd& G,
                          const Eigen::MatrixXd& H, Eigen::MatrixXd& Dc, Eigen::MatrixXd& Do) {
  // Mode i in the modal coordinates [eta_i'; eta_i]: A_i = [[-c_i, -l_i], [1, 0]], c_i = alpha +
  // beta l_i. The 2x2 block P_ij of A P + P A^T + B B^T = 0 solves A_i P_ij + P_ij A_j^T +
  // [[G_ij, 0], [0, 0]] = 0; eliminating its four entries by hand gives the position entry
  //   (P_ij)_eta = G_ij S / d,  S = c_i + c_j,  d = S (c_j l_i + c_i l_j) + (l_i - l_j)^2,
  // and for A^T Q + Q A + [[0, 0], [0, H_ij]] = 0 (position output)
  //   (Q_ij)_eta = H_ij S (c_i c_j + (c_i l_i + c_j l_j) / S) / d.
  // (i = j: G / (2 c l) and H (c^2 + l) / (2 c l), the single-oscillator values.)
  const Eigen::Index k = lambda.size();
  Dc.resize(k, k);
  Do.resize(k, k);
  for (Eigen::Index j = 0; j < k; ++j) {
    const double lj = lambda(j), cj = alpha + beta * lj;
    for (Eigen::Index i = 0; i < k; ++i) {
      const double li = lambda(i), ci = alpha + beta * li;
      const double S = ci + cj;
      const double dl = li - lj;
      const double d = S * (cj * li + ci * lj) + dl * dl;
      Dc(i, j) = G(i, j) * S / d;
      Do(i, j) = H(i, j) * S * (ci * cj + (ci * li + cj * lj) / S) / d;
    }
  }
}

Eigen::MatrixXd psd_factor(const Eigen::MatrixXd& D) {
  // Eigen-decomposition rather than Cholesky: gramians are numerically semidefinite (their
  // eigenvalues decay to rounding level), and only the part above rounding carries information.
  const dense_algebra::SymmetricEigen eig = dense_algebra::symmetric_eigen(0.5 * (D + D.transpose()));
  if (!eig.ok) throw ReductionError("reduce: eigen-decomposition of a gramian failed");
  const Eigen::VectorXd& ev = eig.values;
  const double top = std::max(ev.cwiseAbs().maxCoeff(), std::numeric_limits<double>::min());
  const double floor = top * static_cast<double>(D.rows()) * std::numeric_limits<double>::epsilon();
  int keep = 0;
  for (Eigen::Index i = 0; i < ev.size(); ++i)
    if (ev(i) > floor) ++keep;
  Eigen::MatrixXd F(D.rows(), keep);
  int c = 0;
  for (Eigen::Index i = ev.size() - 1; i >= 0; --i)  // descending
    if (ev(i) > floor) F.col(c++) = eig.vectors.col(i) * std::sqrt(ev(i));
  return F;
}

namespace {
dense_algebra::Svd cross_svd(const Eigen::MatrixXd& Ro, const Eigen::MatrixXd& Rc, bool vectors) {
  // L^T S = Z Sigma Y^T (MATH.md §3) with S = Phi Rc, L = M Phi Ro and Phi^T M Phi = I.
  return dense_algebra::bdc_svd(Ro.transpose() * Rc, vectors ? Eigen::ComputeThinV : 0);
}
}  // namespace

Eigen::VectorXd hankel_from_factors(const Eigen::MatrixXd& Rc, const Eigen::MatrixXd& Ro) {
  if (Rc.cols() == 0 || Ro.cols() == 0) return Eigen::VectorXd();
  return cross_svd(Ro, Rc, false).values;
}

SubspaceBalance balance_in_subspace(const Eigen::MatrixXd& Kv, const Eigen::MatrixXd& Bv,
                                    const Eigen::MatrixXd& Gout, double alpha, double beta, int ncols) {
  const Eigen::Index k = Kv.rows();
  SubspaceBalance out;
  // Already modal (the dense route passes diag(lambda)): Psi = I, no O(k^3) eigen-decomposition.
  const bool modal = Kv.isDiagonal(0.0);
  dense_algebra::SymmetricEigen eig;
  if (modal) {
    out.omega2 = Kv.diagonal();
  } else {
    eig = dense_algebra::symmetric_eigen(0.5 * (Kv + Kv.transpose()));
    if (!eig.ok) throw ReductionError("reduce: eigen-decomposition of the projected K failed");
    out.omega2 = eig.values;
  }
  if (k > 0 && out.omega2.minCoeff() <= 0.0)
    throw ReductionError("reduce: K is not positive definite on the reduction basis (is the model clamped?)");
  const Eigen::MatrixXd Psi = modal ? Eigen::MatrixXd::Identity(k, k) : eig.vectors;
  const Eigen::MatrixXd Bm = modal ? Bv : Eigen::MatrixXd(Psi.transpose() * Bv);
  const Eigen::MatrixXd G = Bm * Bm.transpose();
  const Eigen::MatrixXd H = modal ? Gout : Eigen::MatrixXd(Psi.transpose() * Gout * Psi);
  Eigen::MatrixXd Dc, Do;
  modal_gramian_blocks(out.omega2, alpha, beta, G, H, Dc, Do);
  const Eigen::MatrixXd Rc = psd_factor(Dc);
  const Eigen::MatrixXd Ro = psd_factor(Do);
  if (Rc.cols() == 0) throw ReductionError("reduce: the inputs do not excite the model (B_u = 0?)");
  if (Ro.cols() == 0) throw ReductionError("reduce: the outputs see nothing (C_o = 0?)");
  const auto svd = cross_svd(Ro, Rc, ncols > 0);
  out.sigma = svd.values;
  const int cols = std::min<int>(ncols, static_cast<int>(out.sigma.size()));
  if (cols > 0) {
    // U = S Y Sigma^{-1/2} with S = V Psi Rc: T = Psi Rc Y_1 Sigma_1^{-1/2}.
    Eigen::VectorXd inv_sqrt = out.sigma.head(cols).cwiseSqrt().cwiseInverse();
    out.T = Rc * (svd.V.leftCols(cols) * inv_sqrt.asDiagonal());
    if (!modal) out.T = (Psi * out.T).eval();
  } else {
    out.T.resize(k, 0);
  }
  return out;
}

Eigen::MatrixXd apply_output(const StructuralModel& model, const Eigen::MatrixXd& X) {
  if (model.all_positions()) return X;
  return model.C_o * X;
}

Eigen::VectorXd input_weights(const StructuralModel& model, const Eigen::MatrixXd& static_response,
                              InputWeighting weighting) {
  Eigen::VectorXd w = Eigen::VectorXd::Ones(static_response.cols());
  if (weighting == InputWeighting::none) return w;
  const Eigen::MatrixXd Y = apply_output(model, static_response);
  for (Eigen::Index j = 0; j < Y.cols(); ++j) {
    const double norm = Y.col(j).norm();
    if (!(norm > 0.0))
      throw ReductionError("reduce: input column " + std::to_string(j) +
                           " has no static effect on the outputs (an empty contact group or chamber?)");
    w(j) = 1.0 / norm;
  }
  return w;
}

int static_output_rank(const StructuralModel& model, const Eigen::MatrixXd& static_response) {
  Eigen::MatrixXd Y = apply_output(model, static_response);
  for (Eigen::Index j = 0; j < Y.cols(); ++j)
    if (Y.col(j).norm() > 0.0) Y.col(j).normalize();
  const Eigen::VectorXd s = dense_algebra::jacobi_svd(Y).values;
  if (s.size() == 0 || s(0) == 0.0) return 0;
  int rank = 0;
  for (Eigen::Index i = 0; i < s.size(); ++i)
    if (s(i) > 1e-8 * s(0)) ++rank;
  return rank;
}

int order_for_energy(const Eigen::VectorXd& sigma, double energy) {
  const double total = sigma.sum();
  double acc = 0.0;
  for (Eigen::Index i = 0; i < sigma.size(); ++i) {
    acc += sigma(i);
    // The small slack keeps energy = 1 reachable despite rounding in the sum.
    if (acc >= energy * total * (1.0 - 1e-14)) return static_cast<int>(i + 1);
  }
  return static_cast<int>(sigma.size());
}

void check_inputs(const StructuralModel& model, const CaseInputs& inputs, const ReductionOptions& options) {
  const int n = model.n();
  if (!(options.energy > 0.0 && options.energy <= 1.0))
    throw ReductionError("reduce: energy must be in (0, 1], got " + std::to_string(options.energy));
  if (options.max_order < 1)
    throw ReductionError("reduce: max_order must be >= 1, got " + std::to_string(options.max_order));
  if (options.extra_columns < 0) throw ReductionError("reduce: extra_columns must be >= 0");
  if (n == 0 || model.M.cols() != n || model.K.rows() != n || model.K.cols() != n)
    throw ReductionError("reduce: M and K must be square, non-empty and of the same size");
  if (!model.all_positions() && model.C_o.cols() != n)
    throw ReductionError("reduce: the output matrix C_o has " + std::to_string(model.C_o.cols()) +
                         " columns, expected n = " + std::to_string(n));
  if (!(model.alpha >= 0.0 && model.beta >= 0.0) || (model.alpha == 0.0 && model.beta == 0.0))
    throw ReductionError("reduce: Rayleigh damping (alpha, beta) must be >= 0 and not both 0: the gramians of "
                         "an undamped model are infinite");
  if (!(model.dt > 0.0)) throw ReductionError("reduce: dt must be > 0");
  if (inputs.B_u.rows() != n)
    throw ReductionError("reduce: case '" + inputs.name + "': B_u has " + std::to_string(inputs.B_u.rows()) +
                         " rows, expected n = " + std::to_string(n));
  if (inputs.B_u.cols() == 0) throw ReductionError("reduce: case '" + inputs.name + "' has no inputs");
  if (inputs.force_inputs < 0 || inputs.force_inputs > inputs.B_u.cols())
    throw ReductionError("reduce: case '" + inputs.name + "': force_inputs out of range");
  if (!inputs.B_u.allFinite()) throw ReductionError("reduce: case '" + inputs.name + "': B_u is not finite");
}

void finish_reduced_model(const StructuralModel& model, const CaseInputs& inputs, const Eigen::VectorXd& weights,
                          const Eigen::VectorXd& sigma, Eigen::MatrixXd U, const ReductionOptions& options,
                          ReducedModel& out) {
  out.name = inputs.name;
  out.n = model.n();
  out.alpha = model.alpha;
  out.beta = model.beta;
  out.dt = model.dt;
  out.all_positions = model.all_positions();
  out.force_inputs = inputs.force_inputs;
  out.pressure_inputs = inputs.pressure_inputs();
  out.input_weights = weights;
  out.hankel_values = sigma;
  out.energy_target = options.energy;
  out.energy_order = order_for_energy(sigma, options.energy);
  const int r = std::min({out.energy_order, options.max_order, static_cast<int>(U.cols())});
  out.r = r;
  out.energy_retained = sigma.head(r).sum() / sigma.sum();

  // Deterministic signs (the code generator relies on them): largest-magnitude entry positive.
  for (Eigen::Index j = 0; j < U.cols(); ++j) {
    Eigen::Index imax = 0;
    U.col(j).cwiseAbs().maxCoeff(&imax);
    if (U(imax, j) < 0.0) U.col(j) *= -1.0;
  }
  out.U1 = U.leftCols(r);
  const int extra = std::min<int>(options.extra_columns, static_cast<int>(U.cols()) - r);
  out.U2 = U.middleCols(r, extra);
  out.sigma2 = sigma.segment(r, extra);

  // One-sided congruence (MATH.md §3, thesis 3.7).
  const Eigen::MatrixXd MU = model.M * out.U1;
  const Eigen::MatrixXd KU = model.K * out.U1;
  out.Mr = out.U1.transpose() * MU;
  out.Kr = out.U1.transpose() * KU;
  out.Mr = 0.5 * (out.Mr + out.Mr.transpose()).eval();
  out.Kr = 0.5 * (out.Kr + out.Kr.transpose()).eval();
  out.Cr = model.alpha * out.Mr + model.beta * out.Kr;
  const Eigen::MatrixXd Br = out.U1.transpose() * inputs.B_u;
  out.Br_f = Br.leftCols(inputs.force_inputs);
  out.Br_p = Br.rightCols(inputs.pressure_inputs());

  // The reduced model's own position Hankel values, in an Mr-orthonormal basis Lr^{-T}.
  const dense_algebra::Cholesky llt(out.Mr);
  if (!llt.ok()) throw ReductionError("reduce: reduced mass matrix is not positive definite");
  const Eigen::MatrixXd Linv = llt.solve_lower(Eigen::MatrixXd::Identity(r, r));
  const Eigen::MatrixXd Kv = Linv * out.Kr * Linv.transpose();
  const Eigen::MatrixXd Bv = Linv * (Br * weights.asDiagonal());
  const Eigen::MatrixXd CU = apply_output(model, out.U1);
  const Eigen::MatrixXd Gout = Linv * (CU.transpose() * CU) * Linv.transpose();
  out.reduced_hankel_values = balance_in_subspace(Kv, Bv, Gout, model.alpha, model.beta, 0).sigma;
}

}  // namespace reduce_detail

ReducedDiscreteModel discretize(const ReducedModel& model) { return discretize(model, model.dt); }

ReducedDiscreteModel discretize(const ReducedModel& model, double dt) {
  if (!(dt > 0.0)) throw ReductionError("discretize: dt must be > 0");
  const Eigen::Index r = model.r;
  if (model.Mr.rows() != r || model.Kr.rows() != r || model.Cr.rows() != r)
    throw ReductionError("discretize: reduced model '" + model.name + "' has inconsistent sizes");
  // MATH.md §4: R1 = Mr/T + Cr/2 + Kr T/4, R2 = -Mr/T + Cr/2 + Kr T/4.
  const Eigen::MatrixXd R1 = model.Mr / dt + model.Cr / 2.0 + model.Kr * (dt / 4.0);
  const Eigen::MatrixXd R2 = -model.Mr / dt + model.Cr / 2.0 + model.Kr * (dt / 4.0);
  const dense_algebra::Cholesky R1f(R1);
  if (!R1f.ok()) throw ReductionError("discretize: R1 is not positive definite");
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(r, r);
  const Eigen::MatrixXd R1R2 = R1f.solve(R2);
  const Eigen::MatrixXd R1K = R1f.solve(model.Kr);
  ReducedDiscreteModel d;
  d.dt = dt;
  d.A1.resize(2 * r, 2 * r);
  d.A1 << -R1R2, -R1K, (dt / 2.0) * (I - R1R2), I - (dt / 2.0) * R1K;
  const Eigen::MatrixXd Rf = R1f.solve(model.Br_f);
  const Eigen::MatrixXd Rp = R1f.solve(model.Br_p);
  d.Af.resize(2 * r, Rf.cols());
  d.Af << Rf, (dt / 2.0) * Rf;
  d.Ap.resize(2 * r, Rp.cols());
  d.Ap << Rp, (dt / 2.0) * Rp;
  return d;
}

double energy_gain(const ReducedModel& model, const ReducedDiscreteModel& discrete) {
  // E(Z) = 1/2 Z^T G Z with G = blkdiag(Mr, Kr); passivity of PMI (MATH.md §2) means
  // A1^T G A1 <= G, i.e. the largest generalized eigenvalue of (A1^T G A1, G) is <= 1.
  const Eigen::Index r = model.r;
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(2 * r, 2 * r);
  G.topLeftCorner(r, r) = model.Mr;
  G.bottomRightCorner(r, r) = model.Kr;
  const Eigen::MatrixXd AGA = discrete.A1.transpose() * G * discrete.A1;
  const dense_algebra::SymmetricEigen eig = dense_algebra::generalized_symmetric_eigen(0.5 * (AGA + AGA.transpose()), G);
  if (!eig.ok) throw ReductionError("passivity: G = blkdiag(Mr, Kr) is not positive definite");
  return eig.values.maxCoeff();
}

bool is_passive(const ReducedModel& model, const ReducedDiscreteModel& discrete, double tolerance) {
  return energy_gain(model, discrete) <= 1.0 + tolerance;
}

}  // namespace proprio::codegen
