// proprio online side: the filtering estimator of MATH.md §4 (thesis §3.2): a Kalman filter on
// the augmented state X = [xi'; xi; f] (2r + q) with the random-walk force model
//   X_{k+1} = [[A1, Af], [0, I]] X_k + [[Ap], [0]] p_k + w_k,  w ~ N(0, blkdiag(Q_z, C_f))
//   y_k     = Hx X_k + e_k,  Hx = [[H U_1, 0, 0], [0, H U_1, 0]] (velocity block optional)  (3.12)
//
// Update: Joseph form (I - K H) P (I - K H)^T + K R K^T, then symmetrized, so P stays symmetric
// positive definite over long runs (the 10^7-step soak checks it).
// Fast path (no IMU masked): the measurement is first compressed to its sufficient statistic
// z_m = (Hc^T R^-1 Hc)^-1 Hc^T R^-1 y of the measured block (Z = [xi'; xi] with rates, xi without),
// covariance R_c = (Hc^T R^-1 Hc)^-1 (both precomputed). This is the exact same Kalman update
// (H has full column rank on the measured block, MATH.md §7) with a 2r- instead of a 12m-row
// innovation. The innovation statistic is recovered exactly:
//   nu^T S^-1 nu = nu_c^T S_c^-1 nu_c + |L_w^T y|^2,   L_w L_w^T = R^-1 - R^-1 Hc R_c Hc^T R^-1,
//   log det S    = log det S_c + log det R - log det R_c.
// Masked IMUs: the general path zeroes their rows of H and the innovation and replaces their block
// of R by the identity, which is exactly the update with those rows removed.
// Outliers: chi-square gate on nu^T S^-1 nu (dof = active rows); a rejected sample keeps the
// prediction and is counted; after max_consecutive_rejections in a row the update is forced,
// because a persistent change (a real new contact) is not an outlier. By then the prediction has
// run max_consecutive_rejections samples without data and P^- is known to be too small for the
// innovation, so the forced update first inflates P^- by lambda = nu^T S^-1 nu / dof (one step of
// a fading-memory filter, lambda > 1 only): the innovation is then taken at the weight its size
// calls for, state and force re-converge at once instead of being rejected again and again.
// (In the compressed path the statistic is the in-range part nu_c^T S_c^-1 nu_c / n_c: the
// out-of-range part |L_w^T y|^2 does not depend on P and no inflation can explain it.)
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include <cmath>
#include <cstdint>

#include "proprio/detail/common.hpp"
#include "proprio/model.hpp"
#include "proprio/noise.hpp"
#include "proprio/sensors.hpp"
#include "proprio/status.hpp"

namespace proprio {

struct AugmentedKalmanOptions {
  double initial_state_variance = 1e-8;   ///< P0 on Z = [xi'; xi] (reduced coordinates)
  double initial_force_variance = 1.0;    ///< P0 on f; also the "wide covariance" after a switch (§8)
  double gate_probability = 1.0 - 1e-9;   ///< chi-square gate; >= 1 disables the gate
  int max_consecutive_rejections = 20;    ///< then the update is forced
  bool compute_likelihood = false;        ///< log-likelihood of every innovation (switching bank)
  bool compress_measurement = true;       ///< fast path (exact); false = always the general update
};

namespace detail {

/// Hz (ny x 2r): measurement matrix on Z = [xi'; xi] for the layout of (3.12).
template <int NY, int Z, int R, int ND>
void build_hz(const Mat<ND, R>& hu1, const MeasurementLayout& lay, Mat<NY, Z>& hz) {
  const Eigen::Index r = hu1.cols(), nd = hu1.rows();
  hz.setZero(lay.rows(), 2 * r);
  hz.block(lay.displacement_row(0), r, nd, r) = hu1;
  if (lay.rates) hz.block(0, 0, nd, r) = hu1;
}

/// Augmented transition F (x x x) and actuation G (x x p) of §4.
template <int X, int P, class MD>
void build_augmented(const MD& m, Mat<X, X>& F, Mat<X, P>& G) {
  const Eigen::Index z = m.A1.rows(), q = m.Af.cols(), x = z + q;
  F.setZero(x, x);
  F.block(0, 0, z, z) = m.A1;
  F.block(0, z, z, q) = m.Af;
  F.block(z, z, q, q).setIdentity();
  G.setZero(x, m.Ap.cols());
  G.block(0, 0, z, m.Ap.cols()) = m.Ap;
}

template <int R, int Q, int P, int ND, int NY, int NO>
class AugmentedKalmanCore {
 public:
  static constexpr int Z = times(2, R);
  static constexpr int X = plus(Z, Q);
  // compressed measurement: [xi'; xi] with rates, xi alone without
  static constexpr int NC = (NY == Eigen::Dynamic || ND == Eigen::Dynamic || R == Eigen::Dynamic)
                                ? Eigen::Dynamic
                                : (NY == 2 * ND ? 2 * R : R);
  static constexpr int NW = NC == Eigen::Dynamic ? Eigen::Dynamic : NY - NC;
  static constexpr int NT = NY == Eigen::Dynamic ? Eigen::Dynamic : NY + 1;
  using ModelT = ModelData<R, Q, P, NO>;
  using SensorsT = SensorData<R, ND>;
  using NoiseT = Noise<NY, Z, Q>;
  using Options = AugmentedKalmanOptions;
  static constexpr bool has_covariance = true;

  AugmentedKalmanCore() = default;

  /// Construction-time setup (may allocate for Eigen::Dynamic sizes; never again afterwards).
  Status init(const ModelT& m, const SensorsT& s, const NoiseT& n, const Options& o) {
    status_ = Status::not_initialized;
    if (Status st = m.validate(); st != Status::ok) return status_ = st;
    if (Status st = s.validate(m.r()); st != Status::ok) return status_ = st;
    if (!n.valid()) return status_ = Status::invalid_noise;
    r_ = m.r(); q_ = m.q(); p_ = m.p(); z_ = 2 * r_; x_ = z_ + q_;
    lay_ = s.layout(); ny_ = lay_.rows(); nd_ = 6 * lay_.imus;
    if (n.R().rows() != ny_ || n.Qz().rows() != z_ || n.Cf().rows() != q_) return status_ = Status::size_mismatch;
    if (!(o.initial_state_variance > 0.0) || !(o.initial_force_variance > 0.0) ||
        !(o.gate_probability > 0.0) || o.max_consecutive_rejections < 0)
      return status_ = Status::invalid_argument;
    opt_ = o;
    nc_ = lay_.rates ? z_ : r_;
    c0_ = lay_.rates ? 0 : r_;
    A1_ = m.A1; Af_ = m.Af; Ap_ = m.Ap; U1_out_ = m.U1_out;
    Qz_ = n.Qz(); Cf_ = n.Cf(); R_ = n.R();
    build_hz(s.HU1, lay_, Hz_);

    // Compression of the full measurement to its sufficient statistic (see header comment).
    // Fixed-size temporaries: for fixed sizes the construction needs no heap either (the
    // largest, ny x ny, live on the stack: 18 KiB each at ny = 48).
    Eigen::LLT<Mat<NY, NY>> rllt(R_);
    if (rllt.info() != Eigen::Success) return status_ = Status::invalid_noise;
    const Mat<NY, NY> Rinv = rllt.solve(Mat<NY, NY>::Identity(ny_, ny_));
    const Mat<NY, NC> Hc = Hz_.template block<NY, NC>(0, c0_, ny_, nc_);
    const Mat<NY, NC> RinvHc = Rinv * Hc;
    const Mat<NC, NC> info = Hc.transpose() * RinvHc;
    Eigen::LLT<Mat<NC, NC>> illt(info);
    if (illt.info() != Eigen::Success) return status_ = Status::numerical_failure;  // H U_1 rank deficient
    const Mat<NC, NC> Rc = illt.solve(Mat<NC, NC>::Identity(nc_, nc_));
    Rc_ = 0.5 * (Rc + Rc.transpose());
    Cc_.noalias() = Rc_ * RinvHc.transpose();
    Mat<NY, NY> W = Rinv;
    W.noalias() -= RinvHc * Cc_;
    const Mat<NY, NY> Ws = 0.5 * (W + W.transpose());
    Eigen::SelfAdjointEigenSolver<Mat<NY, NY>> es(Ws);
    const Eigen::Index nw = ny_ - nc_;
    const Vec<NW> ev = es.eigenvalues().template segment<NW>(nc_, nw).cwiseMax(0.0);
    LwT_.noalias() = ev.cwiseSqrt().asDiagonal() * es.eigenvectors().template block<NY, NW>(0, nc_, ny_, nw).transpose();
    double logdet_r = 0.0, logdet_info = 0.0;
    for (Eigen::Index i = 0; i < ny_; ++i) logdet_r += 2.0 * std::log(rllt.matrixLLT()(i, i));
    for (Eigen::Index i = 0; i < nc_; ++i) logdet_info += 2.0 * std::log(illt.matrixLLT()(i, i));
    logdet_offset_ = logdet_r + logdet_info;

    gate_.resize(ny_ + 1);
    for (int d = 0; d <= ny_; ++d) gate_(d) = chi_square_quantile(d, o.gate_probability);

    // Workspaces sized once, so that the dynamic-size path never allocates in a step.
    Xp_.resize(x_); Pp_.resize(x_, x_); T1_.resize(z_, z_); T2_.resize(z_, q_); tz_.resize(z_);
    zm_.resize(nc_); nuc_.resize(nc_); wc_.resize(nc_); Sc_.resize(nc_, nc_); if constexpr (NC == Eigen::Dynamic) lltc_ = Eigen::LLT<Mat<NC, NC>>(nc_);
    KTc_.resize(nc_, x_); M1_.resize(x_, x_); Wc_.resize(x_, nc_); Pn_.resize(x_, x_); res_.resize(nw);
    Hm_.resize(ny_, z_); Rm_.resize(ny_, ny_); nu_.resize(ny_); w_.resize(ny_); PHt_.resize(x_, ny_);
    S_.resize(ny_, ny_); if constexpr (NY == Eigen::Dynamic) llt_ = Eigen::LLT<Mat<NY, NY>>(ny_); KT_.resize(ny_, x_); W_.resize(x_, ny_);
    out_.resize(U1_out_.rows());
    reset();
    return status_ = Status::ok;
  }

  /// Back to X = 0 and the initial covariance; counters cleared.
  void reset() noexcept {
    X_.setZero(x_);
    P_.setZero(x_, x_);
    P_.diagonal().head(z_).setConstant(opt_.initial_state_variance);
    P_.diagonal().tail(q_).setConstant(opt_.initial_force_variance);
    rejections_ = consecutive_ = steps_ = 0;
    forced_ = false;
    nis_ = 0.0; loglik_ = 0.0;
  }

  template <class DY, class DP>
  Status step(const Eigen::MatrixBase<DY>& y, const Eigen::MatrixBase<DP>& pr, ImuMask mask) noexcept {
    if (status_ != Status::ok) return Status::not_initialized;
    if (y.size() != ny_ || pr.size() != p_) return Status::size_mismatch;
    mask = clamp_mask(mask, lay_.imus);
    if (!measurement_finite(y, lay_, mask) || !pr.allFinite()) return Status::rejected_nan;
    predict(pr);
    const int active = active_rows(lay_, mask);
    Status st;
    if (active == 0) {
      X_ = Xp_;
      P_ = Pp_;
      st = Status::predict_only;
    } else if (!mask.any() && opt_.compress_measurement) {
      st = update_compressed(y);
    } else if (!mask.any()) {
      st = update_general(y, mask, active);
    } else {
      st = update_general(y, mask, active);
      if (st == Status::ok) st = Status::masked;
    }
    if (st != Status::numerical_failure) ++steps_;
    return st;
  }

  // ---- results (no allocation) --------------------------------------------------------------
  auto xi_dot() const noexcept { return X_.template segment<R>(0, r_); }
  auto xi() const noexcept { return X_.template segment<R>(r_, r_); }
  auto force() const noexcept { return X_.template segment<Q>(z_, q_); }
  const Vec<X>& state() const noexcept { return X_; }
  const Mat<X, X>& covariance() const noexcept { return P_; }
  auto xi_covariance() const noexcept { return P_.template block<R, R>(r_, r_, r_, r_); }
  auto force_covariance() const noexcept { return P_.template block<Q, Q>(z_, z_, q_, q_); }
  /// Displacements of the model's output nodes, x = U_1 xi (3 per node).
  const Vec<times(3, NO)>& node_displacements() noexcept {
    out_.noalias() = U1_out_ * xi();
    return out_;
  }
  std::uint64_t rejections() const noexcept { return rejections_; }
  std::uint64_t steps() const noexcept { return steps_; }
  double last_nis() const noexcept { return nis_; }
  double last_log_likelihood() const noexcept { return loglik_; }
  Status status() const noexcept { return status_; }
  int r() const noexcept { return r_; }
  /// Switching bank: compute the innovation log-likelihood (or projection residual) every step.
  void enable_likelihood(bool on) noexcept { opt_.compute_likelihood = on; }

  /// MATH.md §8: xi, xi' (and their covariance) carried over by T from another case's filter,
  /// force restarted at zero with the wide initial covariance.
  template <class Src, class TM>
  void transfer_from(const Src& src, const TM& T) noexcept {
    X_.setZero();
    X_.template segment<R>(0, r_).noalias() = T * src.xi_dot();
    X_.template segment<R>(r_, r_).noalias() = T * src.xi();
    P_.setZero();
    const auto& Ps = src.covariance();
    const int rs = src.r();
    for (int a = 0; a < 2; ++a)
      for (int b = 0; b < 2; ++b) {
        // block (a, b) of blkdiag(T, T) P_zz,src blkdiag(T, T)^T
        auto dst = P_.template block<R, R>(a * r_, b * r_, r_, r_);
        dst.noalias() = T * Ps.block(a * rs, b * rs, rs, rs) * T.transpose();
      }
    P_.diagonal().template segment<Q>(z_, q_).setConstant(opt_.initial_force_variance);
    consecutive_ = 0;
  }

 private:
  template <class DP>
  void predict(const Eigen::MatrixBase<DP>& pr) noexcept {
    // X^- = F X + G p, F = [[A1, Af], [0, I]] used blockwise (no product with the identity).
    tz_.noalias() = A1_ * X_.template segment<Z>(0, z_);
    tz_.noalias() += Af_ * X_.template segment<Q>(z_, q_);
    if (p_ > 0) tz_.noalias() += Ap_ * pr;
    Xp_.template segment<Z>(0, z_) = tz_;
    Xp_.template segment<Q>(z_, q_) = X_.template segment<Q>(z_, q_);
    // P^- = F P F^T + blkdiag(Qz, Cf), blockwise.
    const auto Pzz = P_.template block<Z, Z>(0, 0, z_, z_);
    const auto Pzf = P_.template block<Z, Q>(0, z_, z_, q_);
    const auto Pff = P_.template block<Q, Q>(z_, z_, q_, q_);
    T1_.noalias() = A1_ * Pzz;
    T1_.noalias() += Af_ * Pzf.transpose();
    T2_.noalias() = A1_ * Pzf;
    T2_.noalias() += Af_ * Pff;
    auto Ppzz = Pp_.template block<Z, Z>(0, 0, z_, z_);
    Ppzz.noalias() = T1_ * A1_.transpose();
    Ppzz.noalias() += T2_ * Af_.transpose();
    Ppzz += Qz_;
    Pp_.template block<Z, Q>(0, z_, z_, q_) = T2_;
    Pp_.template block<Q, Z>(z_, 0, q_, z_) = T2_.transpose();
    Pp_.template block<Q, Q>(z_, z_, q_, q_) = Pff + Cf_;
  }

  bool gate_enabled() const noexcept { return opt_.gate_probability < 1.0; }

  /// Returns true when the sample is rejected (state set to the prediction). Sets forced_ when
  /// the sample is taken only because max_consecutive_rejections were reached.
  bool gate(int dof) noexcept {
    forced_ = false;
    if (!gate_enabled() || !(nis_ > gate_(dof))) {
      consecutive_ = 0;
      return false;
    }
    ++rejections_;
    if (++consecutive_ > opt_.max_consecutive_rejections) {
      consecutive_ = 0;
      forced_ = true;
      return false;  // forced update
    }
    return true;
  }

  /// Forced update (header comment): P^- *= lambda when lambda > 1. Returns true if it did.
  bool inflate_if_forced(double lambda) noexcept {
    const bool inflate = forced_ && lambda > 1.0;
    forced_ = false;
    if (inflate) Pp_ *= lambda;
    return inflate;
  }

  template <class DY>
  Status update_compressed(const Eigen::MatrixBase<DY>& y) noexcept {
    zm_.noalias() = Cc_ * y;
    nuc_ = zm_ - Xp_.template segment<NC>(c0_, nc_);
    Sc_ = Pp_.template block<NC, NC>(c0_, c0_, nc_, nc_) + Rc_;
    lltc_.compute(Sc_);
    if (lltc_.info() != Eigen::Success) return Status::numerical_failure;
    if (gate_enabled() || opt_.compute_likelihood) {
      wc_ = nuc_;
      lltc_.matrixL().solveInPlace(wc_);
      res_.noalias() = LwT_ * y;
      nis_ = wc_.squaredNorm() + res_.squaredNorm();
      if (opt_.compute_likelihood) {
        double logdet = logdet_offset_;
        for (int i = 0; i < nc_; ++i) logdet += 2.0 * std::log(lltc_.matrixLLT()(i, i));
        loglik_ = -0.5 * (nis_ + logdet + ny_ * log_two_pi);
      }
      if (gate(ny_)) {
        X_ = Xp_;
        P_ = Pp_;
        return Status::outlier_rejected;
      }
      if (inflate_if_forced(wc_.squaredNorm() / nc_)) {
        Sc_ = Pp_.template block<NC, NC>(c0_, c0_, nc_, nc_) + Rc_;
        lltc_.compute(Sc_);
        if (lltc_.info() != Eigen::Success) return Status::numerical_failure;
      }
    }
    // K^T = S_c^-1 (P^- Hc^T)^T, Hc selecting rows c0..c0+nc of X.
    KTc_ = Pp_.template block<NC, X>(c0_, 0, nc_, x_);
    lltc_.solveInPlace(KTc_);
    X_ = Xp_;
    X_.noalias() += KTc_.transpose() * nuc_;
    // Joseph form: (I - K Hc) P (I - K Hc)^T + K R_c K^T = M1 + (K R_c - M1 Hc^T) K^T,
    // M1 = (I - K Hc) P^-.
    M1_ = Pp_;
    M1_.noalias() -= KTc_.transpose() * Pp_.template block<NC, X>(c0_, 0, nc_, x_);
    Wc_.noalias() = KTc_.transpose() * Rc_;
    Wc_ -= M1_.template block<X, NC>(0, c0_, x_, nc_);
    Pn_ = M1_;
    Pn_.noalias() += Wc_ * KTc_;
    P_ = 0.5 * (Pn_ + Pn_.transpose());
    return Status::ok;
  }

  template <class DY>
  Status update_general(const Eigen::MatrixBase<DY>& y, ImuMask mask, int active) noexcept {
    Hm_ = Hz_;
    Rm_ = R_;
    nu_ = y;
    for (int i = 0; i < lay_.imus; ++i) {
      if (!mask.is_missing(i)) continue;
      for (int part = 0; part < (lay_.rates ? 2 : 1); ++part) {
        const int row = part == 0 ? lay_.displacement_row(i) : lay_.velocity_row(i);
        Hm_.template middleRows<6>(row).setZero();
        Rm_.template middleRows<6>(row).setZero();
        Rm_.template middleCols<6>(row).setZero();
        Rm_.template block<6, 6>(row, row).setIdentity();
        nu_.template segment<6>(row).setZero();
      }
    }
    nu_.noalias() -= Hm_ * Xp_.template segment<Z>(0, z_);
    PHt_.noalias() = Pp_.template leftCols<Z>(z_) * Hm_.transpose();
    S_ = Rm_;
    S_.noalias() += Hm_ * PHt_.template topRows<Z>(z_);
    llt_.compute(S_);
    if (llt_.info() != Eigen::Success) return Status::numerical_failure;
    if (gate_enabled() || opt_.compute_likelihood) {
      w_ = nu_;
      llt_.matrixL().solveInPlace(w_);
      nis_ = w_.squaredNorm();
      if (opt_.compute_likelihood) {
        double logdet = 0.0;
        for (int i = 0; i < ny_; ++i) logdet += 2.0 * std::log(llt_.matrixLLT()(i, i));
        loglik_ = -0.5 * (nis_ + logdet + active * log_two_pi);
      }
      if (gate(active)) {
        X_ = Xp_;
        P_ = Pp_;
        return Status::outlier_rejected;
      }
      if (inflate_if_forced(nis_ / active)) {
        PHt_.noalias() = Pp_.template leftCols<Z>(z_) * Hm_.transpose();
        S_ = Rm_;
        S_.noalias() += Hm_ * PHt_.template topRows<Z>(z_);
        llt_.compute(S_);
        if (llt_.info() != Eigen::Success) return Status::numerical_failure;
      }
    }
    KT_ = PHt_.transpose();
    llt_.solveInPlace(KT_);
    X_ = Xp_;
    X_.noalias() += KT_.transpose() * nu_;
    M1_ = Pp_;
    M1_.noalias() -= KT_.transpose() * PHt_.transpose();
    W_.noalias() = KT_.transpose() * Rm_;
    W_.noalias() -= M1_.template leftCols<Z>(z_) * Hm_.transpose();
    Pn_ = M1_;
    Pn_.noalias() += W_ * KT_;
    P_ = 0.5 * (Pn_ + Pn_.transpose());
    return Status::ok;
  }

  Status status_ = Status::not_initialized;
  Options opt_{};
  MeasurementLayout lay_{};
  int r_ = 0, q_ = 0, p_ = 0, z_ = 0, x_ = 0, ny_ = 0, nd_ = 0, nc_ = 0, c0_ = 0;
  Mat<Z, Z> A1_;
  Mat<Z, Q> Af_;
  Mat<Z, P> Ap_;
  Mat<times(3, NO), R> U1_out_;
  Mat<Z, Z> Qz_;
  Mat<Q, Q> Cf_;
  Mat<NY, NY> R_;
  Mat<NY, Z> Hz_;
  Mat<NC, NC> Rc_;
  Mat<NC, NY> Cc_;
  Mat<NW, NY> LwT_;
  double logdet_offset_ = 0.0;
  Vec<NT> gate_;
  // state
  Vec<X> X_;
  Mat<X, X> P_;
  std::uint64_t rejections_ = 0, steps_ = 0;
  int consecutive_ = 0;
  bool forced_ = false;
  double nis_ = 0.0, loglik_ = 0.0;
  // workspaces
  Vec<X> Xp_;
  Mat<X, X> Pp_, M1_, Pn_;
  Mat<Z, Z> T1_;
  Mat<Z, Q> T2_;
  Vec<Z> tz_;
  Vec<NC> zm_, nuc_, wc_;
  Mat<NC, NC> Sc_;
  Eigen::LLT<Mat<NC, NC>> lltc_;
  Mat<NC, X> KTc_;
  Mat<X, NC> Wc_;
  Vec<NW> res_;
  Mat<NY, Z> Hm_;
  Mat<NY, NY> Rm_, S_;
  Vec<NY> nu_, w_;
  Mat<X, NY> PHt_, W_;
  Eigen::LLT<Mat<NY, NY>> llt_;
  Mat<NY, X> KT_;
  Vec<times(3, NO)> out_;
};

}  // namespace detail

namespace strategies {
/// MATH.md §4: Kalman filter on [xi'; xi; f], Joseph-form update.
struct AugmentedKalman {
  using Options = AugmentedKalmanOptions;
  static constexpr bool stateful = true;
  static constexpr bool supports_actuation = true;
  template <int R, int Q, int P, int ND, int NY, int NO>
  using core = detail::AugmentedKalmanCore<R, Q, P, ND, NY, NO>;
};
}  // namespace strategies

}  // namespace proprio
