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
// W^+ by complete orthogonal decomposition, so a force direction the sensors barely see does not
// blow it up). Every case leaves nd - rank(Psi) residual dimensions, so the scores compare.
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

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/QR>
#include <Eigen/SVD>

#include <cmath>
#include <cstdint>
#include <limits>

#include "proprio/detail/common.hpp"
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
  static constexpr bool has_covariance = true;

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
    if (Status st = gain(Rd_, Gs_); st != Status::ok) return status_ = st;
    cov_xi_ = Gs_ * Rd_ * Gs_.transpose();
    if (lay_.rates) {
      Rv_ = n.R().block(0, 0, nd_, nd_);
      if (Status st = gain(Rv_, Gv_); st != Status::ok) return status_ = st;
    } else {
      Rv_ = Rd_;
      Gv_.setZero(r_, nd_);
    }
    cov_f_ = Gf_ * cov_xi_ * Gf_.transpose();
    // whitened residual operator of the quasi-static hypothesis (identification only)
    if (s.static_response.size() != 0 && s.static_response.cols() != q_) return status_ = Status::size_mismatch;
    const Eigen::MatrixXd Rdd = Rd_;
    const Eigen::MatrixXd psi = s.static_response.size() != 0 ? Eigen::MatrixXd(s.static_response)
                                                              : Eigen::MatrixXd(reduced_static_response(HU1_, m.Kr, m.Brf));
    if (!psi.allFinite()) return status_ = Status::numerical_failure;  // Kr not positive definite
    Eigen::LLT<Eigen::MatrixXd> rl(Rdd);
    const Eigen::MatrixXd Linv = Eigen::MatrixXd(rl.matrixL()).triangularView<Eigen::Lower>().solve(Eigen::MatrixXd::Identity(nd_, nd_));
    const Eigen::MatrixXd W = Linv * psi;
    if (std::isinf(o.identification_force_sigma)) {
      Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(W);
      Pres_ = Linv - W * cod.solve(Linv);
    } else {
      const Eigen::JacobiSVD<Eigen::MatrixXd> svd(W, Eigen::ComputeThinU);
      const Eigen::ArrayXd s2 = (o.identification_force_sigma * svd.singularValues().array()).square();
      const Eigen::MatrixXd& U = svd.matrixU();
      Pres_ = Linv + U * ((1.0 + s2).rsqrt() - 1.0).matrix().asDiagonal() * (U.transpose() * Linv);
    }
    xi_.setZero(r_); xid_.setZero(r_); f_.setZero(q_); res_.setZero(nd_); yd_.setZero(nd_);
    W_.resize(nd_, nd_); if constexpr (ND == Eigen::Dynamic) wllt_ = Eigen::LLT<Mat<ND, ND>>(nd_); HtW_.resize(r_, nd_); A_.resize(r_, r_); if constexpr (R == Eigen::Dynamic) llt_ = Eigen::LLT<Mat<R, R>>(r_);
    rhs_.resize(r_); out_.resize(U1_out_.rows());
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
    if (!measurement_finite(y, lay_, mask) || !pr.allFinite()) return Status::rejected_nan;
    const auto yd = y.template segment<ND>(lay_.displacement_row(0), nd_);
    if (!mask.any()) {
      xi_.noalias() = Gs_ * yd;
      if (lay_.rates) xid_.noalias() = Gv_ * y.template segment<ND>(0, nd_);
      f_.noalias() = Gf_ * xi_;
      if (opt_.compute_likelihood) score(yd);
      ++steps_;
      return Status::ok;
    }
    if (active_rows(lay_, mask) == 0) {
      ++steps_;
      return Status::predict_only;  // nothing measured: keep the last estimate
    }
    yd_ = yd;
    if (!masked_solve(Rd_, mask, lay_.displacement_row(0), y, xi_)) return Status::numerical_failure;
    if (lay_.rates && !masked_solve(Rv_, mask, 0, y, xid_)) return Status::numerical_failure;
    f_.noalias() = Gf_ * xi_;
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
    out_.noalias() = U1_out_ * xi_;
    return out_;
  }
  /// Smoothed output displacements x~ = Phi f^ of (3.5).
  const Vec<times(3, NO)>& smoothed_node_displacements() noexcept {
    out_.noalias() = Phi_out_ * f_;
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
  template <class RD, class GS>
  Status gain(const RD& Rb, GS& G) const {
    const Eigen::MatrixXd Rbd = Rb;
    Eigen::LLT<Eigen::MatrixXd> rl(Rbd);
    if (rl.info() != Eigen::Success) return Status::invalid_noise;
    const Eigen::MatrixXd H = HU1_;
    const Eigen::MatrixXd RiH = rl.solve(H);
    Eigen::LLT<Eigen::MatrixXd> al(H.transpose() * RiH + opt_.lambda * Eigen::MatrixXd(Kr_));
    if (al.info() != Eigen::Success) return Status::numerical_failure;  // rank(H U_1) < r, lambda = 0
    G = al.solve(RiH.transpose());
    return Status::ok;
  }

  template <class DY>
  void score(const Eigen::MatrixBase<DY>& yd) noexcept {
    res_.noalias() = Pres_ * yd;
    loglik_ = -0.5 * res_.squaredNorm();
  }

  /// Weighted LS on the unmasked rows: R's masked block replaced by the identity and then
  /// dropped from the weight, which is R_aa^-1 on the remaining rows exactly.
  template <class RB, class DY>
  bool masked_solve(const RB& Rb, ImuMask mask, int row0, const Eigen::MatrixBase<DY>& y, Vec<R>& out) noexcept {
    W_ = Rb;
    yd_ = y.template segment<ND>(row0, nd_);
    for (int i = 0; i < lay_.imus; ++i) {
      if (!mask.is_missing(i)) continue;
      W_.template middleRows<6>(6 * i).setZero();
      W_.template middleCols<6>(6 * i).setZero();
      W_.template block<6, 6>(6 * i, 6 * i).setIdentity();
      yd_.template segment<6>(6 * i).setZero();
    }
    Eigen::LLT<Mat<ND, ND>>& wl = wllt_;
    wl.compute(W_);
    if (wl.info() != Eigen::Success) return false;
    W_.setIdentity();
    wl.solveInPlace(W_);  // W = R_m^-1
    for (int i = 0; i < lay_.imus; ++i)
      if (mask.is_missing(i)) W_.template block<6, 6>(6 * i, 6 * i).setZero();
    HtW_.noalias() = HU1_.transpose() * W_;
    A_ = opt_.lambda * Kr_;
    A_.noalias() += HtW_ * HU1_;
    llt_.compute(A_);
    if (llt_.info() != Eigen::Success) return false;
    rhs_.noalias() = HtW_ * yd_;
    out = llt_.solve(rhs_);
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
  Mat<R, R> cov_xi_;
  Mat<Q, Q> cov_f_;
  Vec<R> xi_, xid_;
  Vec<Q> f_;
  std::uint64_t steps_ = 0;
  double loglik_ = 0.0;
  // workspaces
  Vec<ND> res_, yd_;
  Mat<ND, ND> W_;
  Eigen::LLT<Mat<ND, ND>> wllt_;
  Mat<R, ND> HtW_;
  Mat<R, R> A_;
  Eigen::LLT<Mat<R, R>> llt_;
  Vec<R> rhs_;
  Vec<times(3, NO)> out_;
};

}  // namespace detail

namespace strategies {
/// MATH.md §5: constant-gain least squares and disturbance-space projection (no actuation).
struct StaticLeastSquares {
  using Options = StaticLeastSquaresOptions;
  static constexpr bool stateful = false;
  static constexpr bool supports_actuation = false;
  template <int R, int Q, int P, int ND, int NY, int NO>
  using core = detail::StaticLeastSquaresCore<R, Q, P, ND, NY, NO>;
};
}  // namespace strategies

}  // namespace proprio
