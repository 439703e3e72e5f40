// proprio online side: the optimization-based (static) estimator of MATH.md §5 (thesis §3.1),
// for robots without actuation:
//   xi^ = (U_1^T H^T R^-1 H U_1 + lambda Kr)^-1 U_1^T H^T R^-1 y_d  = G_s y_d          (3.4)
//   f^  = (Phi^T Phi)^-1 Phi^T U_1 xi^ = G_f xi^,  smoothed shape x~ = Phi f^          (3.5)
// with R the displacement block of the noise's R. Both gains are constant: a step is two small
// matrix-vector products. With gyro rates present, xi'^ is the same least squares on the
// velocity rows (R's velocity block); without, it is reported as zero.
// Covariances are the constant propagated measurement noise: cov(xi^) = G_s R G_s^T,
// cov(f^) = G_f cov(xi^) G_f^T.
// Masked IMUs: the gain is recomputed for the remaining rows in the step (fixed-size r x r
// Cholesky, no allocation), so a dropout costs a few hundred flops more, not a wrong answer.
// Case identification (switching bank): the score is the generalized likelihood ratio of the
// quasi-static hypothesis "y_d = Psi f + e", Psi = H K^-1 A_e the case's static response at the
// sensors (the sensor set's static_response(); the reduced H U_1 Kr^-1 Brf if it has none: the
// reduction does not keep the static response exactly, and a 1 % error on a signal hundreds of
// noise sigmas large is a residual no case can tell from a wrong contact case, docs/demo.md):
//   -1/2 min_f |y_d - Psi f|^2_{R^-1} = -1/2 |(I - W W^+) L^-1 y_d|^2,  W = L^-1 Psi, L L^T = R_d,
// the R^-1-orthogonal residual of y_d off the case's disturbance space (one constant matrix;
// W W^+ = U_k U_k^T from the SVD on the numerically nonzero singular values, so a force
// direction the sensors barely see does not blow it up). Every case leaves nd - rank(Psi)
// residual dimensions, so the scores compare.
// With a force prior f ~ N(0, sigma_f^2 I) (Options::identification_force_sigma) the score is
// the same minimum with the force's cost added:
//   -1/2 min_f (|y_d - Psi f|^2_{R^-1} + |f|^2 / sigma_f^2) = -1/2 y_d^T (R_d + sigma_f^2 Psi Psi^T)^-1 y_d
//   = -1/2 |(I + U diag((1 + sigma_f^2 s_i^2)^-1/2 - 1) U^T) L^-1 y_d|^2,   W = U S V^T,
// still one constant matrix, and sigma_f -> infinity gives the projection above. Two cases whose
// responses differ only in scale (a cantilever turns every IMU beyond a load at a alike for any
// a, with a force ~ 1/a^2: docs/demo.md) have equal likelihood ratios; the prior
// prefers the one that needs the plausible force. The log-determinant of the marginal likelihood
// is left out on purpose: it would favour the stiffer case on every sample by a constant
// that has nothing to do with the data.
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <cstdint>
#include <limits>

#include "proprio/detail/common.hpp"
#include "proprio/detail/dense.hpp"
#include "proprio/detail/dense_decompositions.hpp"
#include "proprio/model.hpp"
#include "proprio/noise.hpp"
#include "proprio/sensors.hpp"
#include "proprio/status.hpp"

namespace proprio {

struct StaticLeastSquaresOptions {
  double lambda = 0.0;              ///< energy-cost gain lambda_e of (3.3); 0 = plain weighted LS
  bool compute_likelihood = false;  ///< projection residual per step (switching bank)
  /// Identification score only: the contact force's prior standard deviation sigma_f (N, each
  /// force-basis component); infinity (the default) = no prior, the plain likelihood ratio.
  /// Give it a few times the largest force expected, header comment.
  double identification_force_sigma = std::numeric_limits<double>::infinity();
};

namespace detail {

template <int R, int Q, int P, int ND, int NY, int NO>
class StaticLeastSquaresCore {
 public:
  static constexpr int Z = times(2, R);
  using ModelT = ModelData<R, Q, P, NO>;
  using SensorsT = SensorData<R, ND, Q>;
  using NoiseT = Noise<NY, Z, Q>;
  using Options = StaticLeastSquaresOptions;

  Status init(const ModelT& m, const SensorsT& s, const NoiseT& n, const Options& o) {
    status_ = Status::not_initialized;
    if (Status st = m.validate(); st != Status::ok) return status_ = st;
    if (Status st = s.validate(m.r()); st != Status::ok) return status_ = st;
    if (!n.valid()) return status_ = Status::invalid_noise;
    r_ = m.r(); q_ = m.q(); p_ = m.p();
    lay_ = s.layout(); ny_ = lay_.rows(); nd_ = 6 * lay_.imus;
    if (n.R().rows() != ny_) return status_ = Status::size_mismatch;
    if (!(o.lambda >= 0.0) || !(o.identification_force_sigma > 0.0)) return status_ = Status::invalid_argument;
    opt_ = o;
    HU1_ = s.HU1; Kr_ = m.Kr; Gf_ = m.projection_gain; U1_out_ = m.U1_out; Phi_out_ = m.Phi_out;
    Rd_ = n.R().block(lay_.displacement_row(0), lay_.displacement_row(0), nd_, nd_);
    // Construction-time linear algebra at dynamic sizes (detail/dense.hpp: one instantiation).
    using Eigen::MatrixXd;
    const MatrixXd Rd = Rd_;
    MatrixXd Gs;
    if (Status st = gain(Rd, Gs); st != Status::ok) return status_ = st;
    Gs_ = Gs;
    MatrixXd Gxf(r_ + q_, nd_);
    Gxf << Gs, dense::product(Gf_, Gs);
    Gxf_ = Gxf;
    const MatrixXd cov_xi = dense::product(dense::product(Gs, Rd), Gs.transpose());
    cov_xi_ = cov_xi;
    if (lay_.rates) {
      Rv_ = n.R().block(0, 0, nd_, nd_);
      MatrixXd Gv;
      if (Status st = gain(MatrixXd(Rv_), Gv); st != Status::ok) return status_ = st;
      Gv_ = Gv;
    } else {
      Rv_ = Rd_;
      Gv_.setZero(r_, nd_);
    }
    const MatrixXd Gf = Gf_;
    cov_f_ = dense::product(dense::product(Gf, cov_xi), Gf.transpose());
    // whitened residual operator of the quasi-static hypothesis (identification only)
    if (s.static_response.size() != 0 && s.static_response.cols() != q_) return status_ = Status::size_mismatch;
    const MatrixXd psi = s.static_response.size() != 0 ? MatrixXd(s.static_response)
                                                       : MatrixXd(reduced_static_response(HU1_, m.Kr, m.Brf));
    if (!psi.allFinite()) return status_ = Status::numerical_failure;  // Kr not positive definite
    MatrixXd L;
    if (!dense::cholesky(Rd, L)) return status_ = Status::invalid_noise;
    const MatrixXd Linv = dense::lower_inverse(L);
    const MatrixXd W = dense::product(Linv, psi);
    const dense::ThinSvd svd = dense::thin_svd(W);
    if (std::isinf(o.identification_force_sigma)) {
      // (I - W W^+) L^-1, W W^+ = U_k U_k^T on the k = rank(W) nonzero singular values
      const auto Uk = svd.U.leftCols(svd.rank);
      Pres_ = MatrixXd(Linv - dense::product(Uk, dense::product(Uk.transpose(), Linv)));
    } else {
      const Eigen::ArrayXd s2 = (o.identification_force_sigma * svd.s.array()).square();
      Pres_ = MatrixXd(Linv + dense::product(svd.U * ((1.0 + s2).rsqrt() - 1.0).matrix().asDiagonal(),
                                            dense::product(svd.U.transpose(), Linv)));
    }
    xi_.setZero(r_); xid_.setZero(r_); f_.setZero(q_); res_.setZero(nd_); yd_.setZero(nd_); xf_.setZero(r_ + q_);
    W_.resize(nd_, nd_); Hw_.resize(nd_, r_); A_.resize(r_, r_); rhs_.resize(r_); out_.resize(U1_out_.rows());
    steps_ = 0;
    return status_ = Status::ok;
  }

  void reset() noexcept {
    xi_.setZero(); xid_.setZero(); f_.setZero();
    steps_ = 0;
  }

  template <class DY, class DP>
  Status step(const Eigen::MatrixBase<DY>& y, const Eigen::MatrixBase<DP>& pr, ImuMask mask) noexcept {
    if (status_ != Status::ok) return Status::not_initialized;
    if (y.size() != ny_ || pr.size() != p_) return Status::size_mismatch;
    mask = clamp_mask(mask, lay_.imus);
    if (!measurement_finite(y, lay_, mask) || !all_finite(pr)) return Status::rejected_nan;
    const auto yd = y.template segment<ND>(lay_.displacement_row(0), nd_);
    if (!mask.any()) {
      // [xi; f] = [G_s; G_f G_s] y_d: one product, f not waiting for xi (kernels.hpp)
      product_into<Accumulate::assign>(xf_, Gxf_, yd);
      xi_ = xf_.template head<R>(r_);
      f_ = xf_.template segment<Q>(r_, q_);
      if (lay_.rates) product_into<Accumulate::assign>(xid_, Gv_, y.template segment<ND>(0, nd_));
      if (opt_.compute_likelihood) score(yd);
      ++steps_;
      return Status::ok;
    }
    if (active_rows(lay_, mask) == 0) {
      ++steps_;
      return Status::predict_only;  // nothing measured: keep the last estimate
    }
    if (!masked_solve(Rd_, mask, lay_.displacement_row(0), y, xi_)) return Status::numerical_failure;
    if (lay_.rates && !masked_solve(Rv_, mask, 0, y, xid_)) return Status::numerical_failure;
    product_into<Accumulate::assign>(f_, Gf_, xi_);
    ++steps_;
    return Status::masked;
  }

  const Vec<R>& xi() const noexcept { return xi_; }
  const Vec<R>& xi_dot() const noexcept { return xid_; }
  const Vec<Q>& force() const noexcept { return f_; }
  const Mat<R, R>& xi_covariance() const noexcept { return cov_xi_; }
  const Mat<Q, Q>& force_covariance() const noexcept { return cov_f_; }
  const Mat<R, ND>& gain() const noexcept { return Gs_; }
  const Vec<times(3, NO)>& node_displacements() noexcept {
    product_into<Accumulate::assign>(out_, U1_out_, xi_);
    return out_;
  }
  /// Smoothed output displacements x~ = Phi f^ of (3.5).
  const Vec<times(3, NO)>& smoothed_node_displacements() noexcept {
    product_into<Accumulate::assign>(out_, Phi_out_, f_);
    return out_;
  }
  std::uint64_t rejections() const noexcept { return 0; }
  std::uint64_t steps() const noexcept { return steps_; }
  double last_log_likelihood() const noexcept { return loglik_; }
  Status status() const noexcept { return status_; }
  int r() const noexcept { return r_; }
  /// Switching bank: compute the innovation log-likelihood (or projection residual) every step.
  void enable_likelihood(bool on) noexcept { opt_.compute_likelihood = on; }

  /// Stateless: nothing to carry over on a switch (§8).
  template <class Src, class TM>
  void transfer_from(const Src&, const TM&) noexcept {}

 private:
  /// (3.4): G = (U_1^T H^T Rb^-1 H U_1 + lambda Kr)^-1 U_1^T H^T Rb^-1.
  Status gain(const Eigen::MatrixXd& Rb, Eigen::MatrixXd& G) const {
    const Eigen::MatrixXd H = HU1_;
    Eigen::MatrixXd RiH = H;
    if (!dense::spd_solve(Rb, RiH)) return Status::invalid_noise;
    const Eigen::MatrixXd A = dense::product(H.transpose(), RiH) + opt_.lambda * Eigen::MatrixXd(Kr_);
    G = RiH.transpose();
    if (!dense::spd_solve(A, G)) return Status::numerical_failure;  // rank(H U_1) < r, lambda = 0
    return Status::ok;
  }

  template <class DY>
  void score(const Eigen::MatrixBase<DY>& yd) noexcept {
    product_into<Accumulate::assign>(res_, Pres_, yd);
    loglik_ = -0.5 * res_.squaredNorm();
  }

  /// Weighted LS on the unmasked rows: R's masked block replaced by the identity (its coupling to
  /// the other rows dropped), so the Cholesky factor L keeps the masked rows apart, and those rows
  /// of H U_1 and y zeroed: with Hw = L^-1 H U_1, yw = L^-1 y the normal equations
  /// (Hw^T Hw + lambda Kr) xi = Hw^T yw weigh the remaining rows by R_aa^-1 exactly. kernels.hpp's
  /// column operations (no Eigen decomposition instantiated in the step, no allocation).
  template <class RB, class DY>
  bool masked_solve(const RB& Rb, ImuMask mask, int row0, const Eigen::MatrixBase<DY>& y, Vec<R>& out) noexcept {
    W_ = Rb;
    Hw_ = HU1_;
    yd_ = y.template segment<ND>(row0, nd_);
    for (int i = 0; i < lay_.imus; ++i) {
      if (!mask.is_missing(i)) continue;
      W_.template middleRows<6>(6 * i).setZero();
      W_.template middleCols<6>(6 * i).setZero();
      W_.template block<6, 6>(6 * i, 6 * i).setIdentity();
      Hw_.template middleRows<6>(6 * i).setZero();
      yd_.template segment<6>(6 * i).setZero();
    }
    if (!cholesky_in_place(W_)) return false;
    for (int j = 0; j < r_; ++j) {
      auto c = Hw_.col(j);
      forward_substitute(W_, c);
    }
    forward_substitute(W_, yd_);
    for (int j = 0; j < r_; ++j) {
      for (int i = j; i < r_; ++i) A_(i, j) = Hw_.col(i).dot(Hw_.col(j)) + opt_.lambda * Kr_(i, j);
      rhs_(j) = Hw_.col(j).dot(yd_);
    }
    if (!cholesky_in_place(A_)) return false;
    forward_substitute(A_, rhs_);
    back_substitute_transposed(A_, rhs_);
    out = rhs_;
    return true;
  }

  Status status_ = Status::not_initialized;
  Options opt_{};
  MeasurementLayout lay_{};
  int r_ = 0, q_ = 0, p_ = 0, ny_ = 0, nd_ = 0;
  Mat<ND, R> HU1_;
  Mat<R, R> Kr_;
  Mat<Q, R> Gf_;
  Mat<times(3, NO), R> U1_out_;
  Mat<times(3, NO), Q> Phi_out_;
  Mat<ND, ND> Rd_, Rv_, Pres_;
  Mat<R, ND> Gs_, Gv_;
  Mat<plus(R, Q), ND> Gxf_;  // [G_s; G_f G_s]
  Mat<R, R> cov_xi_;
  Mat<Q, Q> cov_f_;
  Vec<R> xi_, xid_;
  Vec<Q> f_;
  std::uint64_t steps_ = 0;
  double loglik_ = 0.0;
  // workspaces
  Vec<ND> res_, yd_;
  Vec<plus(R, Q)> xf_;
  Mat<ND, ND> W_;  // masked R, then its Cholesky factor
  Mat<ND, R> Hw_;  // L^-1 H U_1 (masked_solve())
  Mat<R, R> A_;    // normal equations, then their Cholesky factor
  Vec<R> rhs_;
  Vec<times(3, NO)> out_;
};

}  // namespace detail

namespace strategies {
/// MATH.md §5: constant-gain least squares and disturbance-space projection (no actuation).
struct StaticLeastSquares {
  using Options = StaticLeastSquaresOptions;
  static constexpr bool supports_actuation = false;
  template <int R, int Q, int P, int ND, int NY, int NO, Transition = Transition::unknown>
  using core = detail::StaticLeastSquaresCore<R, Q, P, ND, NY, NO>;  // the prediction does not use F's structure
};
}  // namespace strategies

}  // namespace proprio
