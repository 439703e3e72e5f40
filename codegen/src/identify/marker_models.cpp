// The identification's marker models (MATH.md §10) and its input samples.
#include <algorithm>
#include <cmath>
#include <deque>
#include <optional>
#include <string>
#include <utility>

#include "linalg/dense_algebra.hpp"
#include "marker_fit.hpp"
#include "proprio/codegen/error.hpp"
#include "proprio/codegen/modes.hpp"
#include "proprio/codegen/sparse_cholesky.hpp"

namespace proprio::codegen::identify_detail {
namespace {

/// Linear interpolation weights of time t in the uniform samples t0 + k dt (k = 0..n-1).
std::pair<Eigen::Index, double> locate(double t, double t0, double dt, Eigen::Index n) {
  const double s = std::clamp((t - t0) / dt, 0.0, static_cast<double>(n - 1));
  const Eigen::Index k = std::min<Eigen::Index>(static_cast<Eigen::Index>(std::floor(s)), n - 2);
  return {std::max<Eigen::Index>(k, 0), s - static_cast<double>(std::max<Eigen::Index>(k, 0))};
}

class QuasiStatic final : public MarkerModel {
 public:
  QuasiStatic(const MaterialBasis& basis, Eigen::MatrixXd loads, const SparseMatrix& T, Eigen::MatrixXd frame_inputs)
      : basis_(basis), loads_(std::move(loads)), T_(T), U_(std::move(frame_inputs)) {}

  // D = (G_u U + rho g 1^T) / E with [G_u, g] = T K_1(nu)^-1 [B, G_1 g].
  void predict(const Theta& theta, Eigen::MatrixXd& D) override { combine(response(theta[1]).G, theta, D); }

  // d/d ln E = -D, d/d ln rho = the gravity part, d/d nu from dK_1^-1 = -K_1^-1 (dK_1/dnu) K_1^-1.
  bool derivative(int i, const Theta& theta, Eigen::MatrixXd& dD) override {
    const Response& r = response(theta[1]);
    const Eigen::Index q = U_.rows();
    if (i == 0) {
      combine(r.G, theta, dD);
      dD = -dD;
    } else if (i == 1) {
      combine(r.dG, theta, dD);
    } else if (i == 2) {
      dD.resize(r.G.rows(), U_.cols());
      dD.colwise() = (std::exp(theta[2]) / std::exp(theta[0])) * r.G.col(q);
    } else {
      dD.setZero(r.G.rows(), U_.cols());
    }
    return true;
  }

 private:
  struct Response {
    double nu;
    Eigen::MatrixXd G, dG;  // T K_1^-1 [B, G_1 g] and its derivative in nu
  };

  void combine(const Eigen::MatrixXd& G, const Theta& theta, Eigen::MatrixXd& D) const {
    const Eigen::Index q = U_.rows();
    D.noalias() = G.leftCols(q) * U_;
    D.colwise() += std::exp(theta[2]) * G.col(q);
    D /= std::exp(theta[0]);
  }

  const Response& response(double nu) {
    for (const Response& r : cache_)
      if (r.nu == nu) return r;
    const SparseCholesky K(basis_.K(1.0, nu), "K", "is the model clamped?");
    // Lame parameters at E = 1: lambda = nu / ((1 + nu)(1 - 2 nu)), mu = 1 / (2 (1 + nu)).
    const double den = (1.0 + nu) * (1.0 - 2.0 * nu);
    const SparseMatrix dK = ((1.0 + 2.0 * nu * nu) / (den * den)) * basis_.K_lambda -
                            (0.5 / ((1.0 + nu) * (1.0 + nu))) * basis_.K_mu;
    const Eigen::MatrixXd X = K.solve(loads_);
    if (cache_.size() == 4) cache_.pop_front();
    cache_.push_back({nu, T_ * X, -(T_ * K.solve(Eigen::MatrixXd(dK * X)))});
    return cache_.back();
  }

  const MaterialBasis& basis_;
  Eigen::MatrixXd loads_;  // n x (q + 1): [B, G_1 g]
  const SparseMatrix& T_;
  Eigen::MatrixXd U_;      // q x frames
  std::deque<Response> cache_;
};

class Modal final : public MarkerModel {
 public:
  Modal(const MaterialBasis& basis, Eigen::MatrixXd loads, const SparseMatrix& T, const InputSamples& inputs,
        const std::vector<double>& frame_t, int modes)
      : basis_(basis), loads_(std::move(loads)), T_(T), U_(inputs.u), dt_(inputs.dt), modes_(modes) {
    const Eigen::Index n = inputs.u.cols();
    Uf_.resize(inputs.u.rows(), static_cast<Eigen::Index>(frame_t.size()));
    for (std::size_t f = 0; f < frame_t.size(); ++f) {
      const auto [k, w] = locate(frame_t[f], inputs.t0, inputs.dt, n);
      frame_k_.push_back(k);
      frame_w_.push_back(w);
      Uf_.col(static_cast<Eigen::Index>(f)) = inputs.at(frame_t[f]);
    }
  }

  void predict(const Theta& theta, Eigen::MatrixXd& D) override {
    const ModalBasis& b = basis_at(theta[1]);
    const double E = std::exp(theta[0]), rho = std::exp(theta[2]), alpha = theta[3], beta = theta[4];
    const Eigen::Index k = b.lambda.size(), n = b.Lu.cols();
    Z_.resize(k, n);
    for (Eigen::Index i = 0; i < k; ++i) {
      // PMI (MATH.md §2) of  rho z'' + c z' + s z = l:  M1 v+ = l - M2 v - s z,  z+ = z + T/2 (v + v+).
      const double s = E * b.lambda[i], c = alpha * rho + beta * s;
      const double M1 = rho / dt_ + c / 2 + s * dt_ / 4, M2 = -rho / dt_ + c / 2 + s * dt_ / 4;
      double z = (b.Lu(i, 0) + rho * b.Lg[i]) / s, v = 0.0;  // static equilibrium of the first sample
      for (Eigen::Index j = 0; j < n; ++j) {
        Z_(i, j) = z;
        const double l = b.Lu(i, j) + rho * b.Lg[i];
        const double v_next = (l - M2 * v - s * z) / M1;
        z += dt_ / 2 * (v + v_next);
        v = v_next;
      }
    }
    const Eigen::Index frames = static_cast<Eigen::Index>(frame_k_.size());
    Zf_.resize(k, frames);
    for (Eigen::Index f = 0; f < frames; ++f) {
      const Eigen::Index j = frame_k_[static_cast<std::size_t>(f)];
      const double w = frame_w_[static_cast<std::size_t>(f)];
      Zf_.col(f) = (1.0 - w) * Z_.col(j) + w * Z_.col(std::min(j + 1, n - 1));
    }
    D.noalias() = b.Tm * Zf_;
    D += b.Su / E;
    D.colwise() += (rho / E) * b.Sg;
  }

  void differentiate_at(const Theta& theta) override {
    if (subspace_ && std::abs(theta[1] - subspace_->nu) > kRecentre / 2) subspace_.reset();
    subspace_near(theta[1]);
  }

 private:
  /// What the run needs of the modes of (K_1(nu), M_1): eigenvalues, marker rows T Phi, modal loads
  /// of the inputs and of gravity, and the other modes' static response at the frames.
  struct ModalBasis {
    double nu;
    Eigen::VectorXd lambda, Lg, Sg;
    Eigen::MatrixXd Tm, Lu, Su;
  };

  /// The Ritz subspace the modes at nu are found in: V (n x c, orthonormal) spans, at its centre
  /// nu_c, the lowest modes Phi, the static response X = K_1^-1 [B, G_1 g], and K_1^-1 K_mu Phi,
  /// K_1^-1 K_mu X. Since K_1(nu) = lambda(nu) K_lambda + mu(nu) K_mu is a combination of K_1(nu_c)
  /// and K_mu, the last two are the first-order change of Phi and X with nu: near nu_c the modes
  /// and the static response in the subspace are exact to second order in nu - nu_c, and at nu_c
  /// the full model's. One factor and one Lanczos run per centre instead of per value of nu.
  struct Subspace {
    double nu;
    Eigen::MatrixXd V, TV, VtLoads, M;  // V, T V, V^T [B, G_1 g], V^T M_1 V
  };

  /// The subspace is re-centred when nu moves further than this from its centre, and at a point
  /// where derivatives are taken (differentiate_at()) when it is half as far: the central
  /// differences in nu (steps of 1e-5 nu) then stay in one subspace, where the model is smooth.
  static constexpr double kRecentre = 0.02;

  const Subspace& subspace_near(double nu) {
    if (subspace_ && std::abs(nu - subspace_->nu) <= kRecentre) return *subspace_;
    const SparseMatrix K1 = basis_.K(1.0, nu);
    ModeSolver solver(K1, basis_.M_1);
    const int n = static_cast<int>(K1.rows());
    const Eigen::MatrixXd Phi = solver.grow(std::min(modes_ + 4, n - 1)).shapes;
    const Eigen::MatrixXd X = solver.solve(loads_);
    Eigen::MatrixXd W(n, 2 * (Phi.cols() + X.cols()));
    W << Phi, X, solver.solve(Eigen::MatrixXd(basis_.K_mu * Phi)), solver.solve(Eigen::MatrixXd(basis_.K_mu * X));
    // An orthonormal basis of the columns' span from their Gram matrix W^T W = Q D Q^T: V = W Q D^-1/2
    // over the directions with D above 1e-12 of its largest (nearly dependent ones dropped).
    for (Eigen::Index j = 0; j < W.cols(); ++j) W.col(j).normalize();
    const dense_algebra::SymmetricEigen gram = dense_algebra::symmetric_eigen(W.transpose() * W);
    Eigen::Index drop = 0;
    while (drop < gram.values.size() && gram.values[drop] <= 1e-12 * gram.values.maxCoeff()) ++drop;
    const Eigen::Index c = gram.values.size() - drop;
    Subspace sub;
    sub.nu = nu;
    sub.V = W * (gram.vectors.rightCols(c) * gram.values.tail(c).cwiseSqrt().cwiseInverse().asDiagonal());
    sub.TV = T_ * sub.V;
    sub.VtLoads = sub.V.transpose() * loads_;
    sub.M = sub.V.transpose() * (basis_.M_1 * sub.V);
    subspace_ = std::move(sub);
    cache_.clear();
    return *subspace_;
  }

  const ModalBasis& basis_at(double nu) {
    for (const ModalBasis& b : cache_)
      if (b.nu == nu) return b;
    const Subspace& sub = subspace_near(nu);
    const Eigen::MatrixXd Kr = sub.V.transpose() * (basis_.K(1.0, nu) * sub.V);
    const dense_algebra::SymmetricEigen eig = dense_algebra::generalized_symmetric_eigen(Kr, sub.M);
    const dense_algebra::Cholesky Kr_factor(Kr);
    if (!eig.ok || !Kr_factor.ok())
      throw ModelError("identify: the modes of the model at poisson_ratio " + std::to_string(nu) + " were not found");
    const Eigen::VectorXd& ev = eig.values;
    // Never split a group of (nearly) equal eigenvalues, a symmetric body's pair of bending modes:
    // which half would be kept is arbitrary, the pair's plane is not.
    Eigen::Index k = std::min<Eigen::Index>(modes_, ev.size());
    while (k < ev.size() && ev[k] < 1.01 * ev[k - 1]) ++k;
    ModalBasis b;
    b.nu = nu;
    b.lambda = ev.head(k);
    const Eigen::MatrixXd Y = eig.vectors.leftCols(k);  // M_1-orthonormal: Phi = V Y
    const Eigen::Index q = U_.rows();
    const Eigen::MatrixXd L = Y.transpose() * sub.VtLoads;  // k x (q + 1)
    b.Tm = sub.TV * Y;
    const Eigen::MatrixXd S = sub.TV * Kr_factor.solve(sub.VtLoads) - b.Tm * b.lambda.cwiseInverse().asDiagonal() * L;
    b.Lu = L.leftCols(q) * U_;
    b.Lg = L.col(q);
    b.Su = S.leftCols(q) * Uf_;
    b.Sg = S.col(q);
    if (cache_.size() == 3) cache_.pop_front();
    cache_.push_back(std::move(b));
    return cache_.back();
  }

  const MaterialBasis& basis_;
  Eigen::MatrixXd loads_;  // n x (q + 1): [B, G_1 g]
  const SparseMatrix& T_;
  Eigen::MatrixXd U_, Uf_;  // inputs at the samples and at the frames
  double dt_;
  int modes_;
  std::vector<Eigen::Index> frame_k_;
  std::vector<double> frame_w_;
  std::optional<Subspace> subspace_;
  std::deque<ModalBasis> cache_;
  Eigen::MatrixXd Z_, Zf_;
};

Eigen::MatrixXd load_columns(const SparseMatrix& B, const MaterialBasis& basis, const Eigen::Vector3d& gravity) {
  Eigen::MatrixXd loads(B.rows(), B.cols() + 1);
  loads.leftCols(B.cols()) = Eigen::MatrixXd(B);
  loads.col(B.cols()) = basis.G_1 * gravity;
  return loads;
}

}  // namespace

Eigen::VectorXd InputSamples::at(double t) const {
  const auto [k, w] = locate(t, t0, dt, u.cols());
  if (u.cols() == 1) return u.col(0);
  return (1.0 - w) * u.col(k) + w * u.col(k + 1);
}

InputSamples input_samples(const IdentificationRecord& record, int chambers) {
  const SensorLog& log = record.inputs;
  const std::size_t n = log.samples();
  if (n < 2) throw RecordingError("the inputs log has " + std::to_string(n) + " samples; at least 2 are needed");
  if (log.pressure.rows() != chambers)
    throw RecordingError("the inputs log has " + std::to_string(log.pressure.rows()) + " chamber columns, the robot " +
                         std::to_string(chambers));
  InputSamples s;
  s.t0 = log.t.front();
  s.dt = (log.t.back() - log.t.front()) / static_cast<double>(n - 1);
  for (std::size_t k = 1; k < n; ++k)
    if (std::abs(log.t[k] - log.t[k - 1] - s.dt) > 0.01 * s.dt)
      throw RecordingError("the inputs log's sampling is not uniform: samples " + std::to_string(k - 1) + " and " +
                           std::to_string(k) + " are " + std::to_string(log.t[k] - log.t[k - 1]) +
                           " s apart, the mean period is " + std::to_string(s.dt) + " s (the model steps uniformly)");
  s.u.setZero(3 + chambers, static_cast<Eigen::Index>(n));
  for (int c = 0; c < chambers; ++c) {
    s.u.row(3 + c) = log.pressure.row(c);
    fill_missing_samples(log.t, s.u.row(3 + c), "the inputs log's column '" + log.chambers[static_cast<std::size_t>(c)] + ".p'");
  }
  if (record.force) {
    const ForceLog& f = *record.force;
    if (f.samples() < 2) throw RecordingError("the force log has fewer than 2 samples");
    const double half = 0.5 * s.dt;
    if (f.t.front() > log.t.front() + half || f.t.back() < log.t.back() - half)
      throw RecordingError("the force log (t from " + std::to_string(f.t.front()) + " to " + std::to_string(f.t.back()) +
                           " s) does not cover the inputs log (" + std::to_string(log.t.front()) + " to " +
                           std::to_string(log.t.back()) + " s)");
    Eigen::Matrix3Xd force = f.force;
    for (int c = 0; c < 3; ++c)
      fill_missing_samples(f.t, force.row(c), std::string("the force log's column 'f") + "xyz"[c] + "'");
    std::size_t j = 0;
    for (std::size_t k = 0; k < n; ++k) {
      const double t = log.t[k];
      while (j + 2 < f.samples() && f.t[j + 1] < t) ++j;
      const double w = std::clamp((t - f.t[j]) / (f.t[j + 1] - f.t[j]), 0.0, 1.0);
      s.u.block<3, 1>(0, static_cast<Eigen::Index>(k)) =
          (1.0 - w) * force.col(static_cast<Eigen::Index>(j)) + w * force.col(static_cast<Eigen::Index>(j + 1));
    }
  }
  return s;
}

std::unique_ptr<MarkerModel> quasi_static_model(const MaterialBasis& basis, const SparseMatrix& B,
                                                const Eigen::Vector3d& gravity, const SparseMatrix& T,
                                                const InputSamples& inputs, const std::vector<double>& frame_t) {
  Eigen::MatrixXd U(inputs.u.rows(), static_cast<Eigen::Index>(frame_t.size()));
  for (std::size_t f = 0; f < frame_t.size(); ++f) U.col(static_cast<Eigen::Index>(f)) = inputs.at(frame_t[f]);
  return std::make_unique<QuasiStatic>(basis, load_columns(B, basis, gravity), T, std::move(U));
}

std::unique_ptr<MarkerModel> modal_model(const MaterialBasis& basis, const SparseMatrix& B, const Eigen::Vector3d& gravity,
                                         const SparseMatrix& T, const InputSamples& inputs,
                                         const std::vector<double>& frame_t, int modes) {
  return std::make_unique<Modal>(basis, load_columns(B, basis, gravity), T, inputs, frame_t, modes);
}

}  // namespace proprio::codegen::identify_detail
