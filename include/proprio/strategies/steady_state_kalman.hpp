// proprio online side: steady-state Kalman filter on the augmented model of MATH.md §4.
// The constant gain comes from the filter's discrete algebraic Riccati equation (DARE)
//   P = F P F^T - F P H^T (H P H^T + R)^-1 H P F^T + Q_w,   Q_w = blkdiag(Q_z, C_f),
// solved once at construction by the structure-preserving doubling algorithm (SDA, quadratic
// convergence; Chu, Fan, Lin 2005) on X = F X (I + G X)^-1 F^T + Q_w with G = H^T R^-1 H, then
// validated by the residual of the DARE itself (status not_converged when it does not settle).
// A step is then X^- = F X + G_p p, X = X^- + K (y - H X^-): no covariance work at all.
// Fast path (no IMU masked): the measurement compression of augmented_kalman.hpp, K y = K_c z_m
// with z_m = C_c y and K_c = P^- Hc^T (Hc P^- Hc^T + R_c)^-1, the same gain on the 2r-row
// sufficient statistic; nu^T S^-1 nu = nu_c^T S_c^-1 nu_c + |L_w^T y|^2 exactly.
// The step whitens with constant matrices (L_c^-1 C_c, L_w^T and L_c^-1 F_c, precomputed), so
// no triangular substitution is left in it (step_compressed()); the DARE is the same. There the
// NaN/Inf check of the input is the finiteness of the gate statistic |w_c|^2, which every input
// entry reaches (step_compressed()): no separate pass over y before the products start.
// Gate: on the fast path it tests the in-range part nu_c^T S_c^-1 nu_c (nc degrees of freedom),
// the part of the innovation that moves the state: with a constant gain the rest,
// |L_w^T y|^2, changes nothing in the estimate, and leaving it out halves the step's whitening
// (r = 6, two IMUs: 12 of 24 rows). It is computed when the log-likelihood is (switching bank:
// the cases' residuals differ). The general path (an IMU masked, or compress_measurement off)
// gates on the whole nu^T S^-1 nu (dof: the active rows). last_nis() is the statistic tested.
// A persistent change (max_consecutive_rejections in a row) opens the gate until a sample
// passes again (see gate()).
// Masked IMUs: their innovation rows are zeroed (the full-set gain is then not optimal for the
// subset, but stays stable in practice; use AugmentedKalman when IMUs drop out often).
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <cstdint>

#include "proprio/detail/common.hpp"
#include "proprio/detail/compressed_measurement.hpp"
#include "proprio/detail/dense.hpp"
#include "proprio/detail/dense_decompositions.hpp"
#include "proprio/model.hpp"
#include "proprio/noise.hpp"
#include "proprio/sensors.hpp"
#include "proprio/status.hpp"

namespace proprio {

struct SteadyStateKalmanOptions {
  double gate_probability = 1.0 - 1e-9;  ///< chi-square gate on the innovation; >= 1 disables
  int max_consecutive_rejections = 20;   ///< then the update is forced
  int max_doubling_iterations = 100;     ///< SDA iterations (each doubles the horizon)
  double tolerance = 1e-12;              ///< relative change of the SDA iterate to stop
  double residual_tolerance = 1e-8;      ///< accepted relative DARE residual
  bool compute_likelihood = false;       ///< log-likelihood of every innovation (switching bank)
  bool compress_measurement = true;      ///< fast path (exact, no IMU masked); false = the full gain
};

/// Result of the DARE solve (dynamic sizes: construction time only).
struct DareSolution {
  Eigen::MatrixXd P_prior;    ///< a-priori steady-state covariance (the DARE solution)
  Eigen::MatrixXd P_post;     ///< a-posteriori covariance (I - K H) P_prior
  Eigen::MatrixXd K;          ///< steady-state gain P_prior H^T (H P_prior H^T + R)^-1
  Eigen::MatrixXd S;          ///< innovation covariance H P_prior H^T + R
  double residual = 0.0;      ///< |P - Ric(P)| / |P|
  int iterations = 0;
  Status status = Status::not_initialized;
};

/// Filter DARE by doubling. F: n x n, H: m x n, Qw: n x n PSD, R: m x m SPD. Construction time
/// (dynamic sizes, detail/dense.hpp; a template only so that it is compiled where it is called).
template <int = 0>
DareSolution solve_filter_dare(const Eigen::MatrixXd& F, const Eigen::MatrixXd& H,
                               const Eigen::MatrixXd& Qw, const Eigen::MatrixXd& R,
                               int max_iterations = 100, double tolerance = 1e-12,
                               double residual_tolerance = 1e-8) {
  using Eigen::MatrixXd;
  using detail::dense::product;
  DareSolution out;
  const Eigen::Index n = F.rows();
  MatrixXd RiH = H;
  if (!detail::dense::spd_solve(R, RiH)) { out.status = Status::invalid_noise; return out; }
  MatrixXd A = F.transpose();
  MatrixXd G = product(H.transpose(), RiH);
  MatrixXd X = Qw;
  const MatrixXd I = MatrixXd::Identity(n, n);
  MatrixXd WAG(n, 2 * n);
  out.status = Status::not_converged;
  for (int k = 0; k < max_iterations; ++k) {
    out.iterations = k + 1;
    WAG << A, G;
    detail::dense::general_solve_in_place(I + product(G, X), WAG);  // (I + G X)^-1 [A G]
    const MatrixXd WA = WAG.leftCols(n), WG = WAG.rightCols(n);
    const MatrixXd Xn = X + product(product(A.transpose(), X), WA);
    G = G + product(product(A, WG), A.transpose());
    A = product(A, WA);
    G = 0.5 * (G + G.transpose()).eval();
    const MatrixXd Xs = 0.5 * (Xn + Xn.transpose());
    const double change = (Xs - X).norm() / std::max(Xs.norm(), 1e-300);
    X = Xs;
    if (!X.allFinite()) { out.status = Status::numerical_failure; return out; }
    if (change < tolerance) { out.status = Status::ok; break; }
  }
  // Validate on the DARE itself, whatever the iteration said.
  const MatrixXd S = product(product(H, X), H.transpose()) + R;
  const MatrixXd PHt = product(X, H.transpose());
  MatrixXd SiHP = PHt.transpose();  // S^-1 H P
  if (!detail::dense::spd_solve(S, SiHP)) { out.status = Status::numerical_failure; return out; }
  const MatrixXd ric = product(product(F, X - product(PHt, SiHP)), F.transpose()) + Qw;
  out.residual = (ric - X).norm() / std::max(X.norm(), 1e-300);
  if (out.residual > residual_tolerance) out.status = Status::not_converged;
  else if (out.status == Status::not_converged) out.status = Status::ok;  // settled below tolerance
  out.P_prior = X;
  out.S = S;
  out.K = SiHP.transpose();
  out.P_post = X - product(out.K, PHt.transpose());
  out.P_post = 0.5 * (out.P_post + out.P_post.transpose()).eval();
  return out;
}

namespace detail {

template <int R, int Q, int P, int ND, int NY, int NO>
class SteadyStateKalmanCore {
 public:
  static constexpr int Z = times(2, R);
  static constexpr int X = plus(Z, Q);
  static constexpr int NT = NY == Eigen::Dynamic ? Eigen::Dynamic : NY + 1;
  static constexpr int NC = compressed_rows<R, ND, NY>;
  static constexpr int NW = NC == Eigen::Dynamic ? Eigen::Dynamic : NY - NC;
  using ModelT = ModelData<R, Q, P, NO>;
  using SensorsT = SensorData<R, ND, Q>;
  using NoiseT = Noise<NY, Z, Q>;
  using Options = SteadyStateKalmanOptions;

  Status init(const ModelT& m, const SensorsT& s, const NoiseT& n, const Options& o) {
    status_ = Status::not_initialized;
    if (Status st = m.validate(); st != Status::ok) return status_ = st;
    if (Status st = s.validate(m.r()); st != Status::ok) return status_ = st;
    if (!n.valid()) return status_ = Status::invalid_noise;
    r_ = m.r(); q_ = m.q(); p_ = m.p(); z_ = 2 * r_; x_ = z_ + q_;
    lay_ = s.layout(); ny_ = lay_.rows();
    if (n.R().rows() != ny_ || n.Qz().rows() != z_ || n.Cf().rows() != q_) return status_ = Status::size_mismatch;
    if (!(o.gate_probability > 0.0) || o.max_consecutive_rejections < 0 || o.max_doubling_iterations < 1)
      return status_ = Status::invalid_argument;
    opt_ = o;
    U1_out_ = m.U1_out;
    build_hz(s.HU1, lay_, Hz_);
    // Construction-time linear algebra at dynamic sizes (detail/dense.hpp: one instantiation).
    using Eigen::MatrixXd;
    MatrixXd F, G;
    build_augmented(m, F, G);
    MatrixXd H = MatrixXd::Zero(ny_, x_);
    H.leftCols(z_) = Hz_;
    const MatrixXd Qw = augmented_process_noise(n.Qz(), n.Cf());
    dare_ = solve_filter_dare(F, H, Qw, MatrixXd(n.R()), o.max_doubling_iterations, o.tolerance, o.residual_tolerance);
    if (dare_.status != Status::ok) return status_ = dare_.status;
    K_ = dare_.K;
    P_ = dare_.P_post;
    MatrixXd L;
    if (!dense::cholesky(dare_.S, L)) return status_ = Status::numerical_failure;
    Linv_ = dense::lower_inverse(L);
    logdetS_ = dense::log_det_from_cholesky(L);
    gate_.resize(ny_ + 1);
    for (int d = 0; d <= ny_; ++d) gate_(d) = chi_square_quantile(d, o.gate_probability);
    // Compressed gain (header comment): the DARE solution and its full gain K are unchanged.
    nc_ = lay_.rates ? z_ : r_;
    c0_ = lay_.rates ? 0 : r_;
    CompressedMeasurement cm;
    if (const Compression c = cm.init(MatrixXd(n.R()), MatrixXd(Hz_.middleCols(c0_, nc_))); c != Compression::ok)
      return status_ = c == Compression::noise_not_positive_definite ? Status::invalid_noise : Status::numerical_failure;
    const MatrixXd Sc = dare_.P_prior.block(c0_, c0_, nc_, nc_) + cm.Rc;
    // The step whitens with constant matrices (step_compressed()), so that no triangular
    // substitution (a chain of dependent divisions) is left: L_c^-1 C_c and L_w^T for y, the
    // prediction's whitened compressed rows L_c^-1 (F X + G_p p)_c stacked under F's top rows
    // (one product, no wait for X^- before whitening it), and K_c L_c = P_x,c L_c^-T (one
    // triangular solve). L_c^-1 C_c gets zero rows up to a whole number of vector packets (12
    // rows took an 8- and a 4-packet, each with its own broadcast of y's entry, per column).
    MatrixXd Lc;
    if (!dense::cholesky(Sc, Lc)) return status_ = Status::numerical_failure;
    MatrixXd KwT = dare_.P_prior.middleCols(c0_, nc_).transpose();
    dense::lower_solve_in_place(Lc, KwT);  // L_c^-1 P_c,x
    const MatrixXd Lci = dense::lower_inverse(Lc);
    MatrixXd Ftop(z_, x_);
    Ftop << m.A1, m.Af;
    MatrixXd Fs(z_ + nc_, x_);
    Fs.topRows(z_) = Ftop;
    Fs.bottomRows(nc_) = dense::product(Lci, Ftop.middleRows(c0_, nc_));
    Fs_ = Fs;
    const MatrixXd Ap = m.Ap;
    MatrixXd Aps(z_ + nc_, p_);
    Aps.topRows(z_) = Ap;
    Aps.bottomRows(nc_) = dense::product(Lci, Ap.middleRows(c0_, nc_));
    Aps_ = Aps;
    CLc_.setZero(NCK == Eigen::Dynamic ? nc_ : NCK, ny_);
    CLc_.topRows(nc_) = dense::product(Lci, cm.Cc);
    LwT_ = cm.LwT;
    // K_c L_c with zero rows up to XK (a multiple of 4): each of its columns is then whole
    // vector packets (15 rows took 8 + 4 + 2 + 1 entries per column, 16 take 8 + 8).
    Kw_.setZero(XK == Eigen::Dynamic ? x_ : XK, nc_);
    Kw_.topRows(x_) = KwT.transpose();
    t_.resize(z_ + nc_); wc_.resize(CLc_.rows()); ww_.resize(ny_ - nc_); dx_.resize(Kw_.rows());
    nu_.resize(ny_); w_.resize(ny_); out_.resize(U1_out_.rows());
    reset();
    return status_ = Status::ok;
  }

  void reset() noexcept {
    X_.setZero(x_);
    rejections_ = consecutive_ = steps_ = 0;
    reacquiring_ = false;
    nis_ = loglik_ = 0.0;
  }

  template <class DY, class DP>
  Status step(const Eigen::MatrixBase<DY>& y, const Eigen::MatrixBase<DP>& pr, ImuMask mask) noexcept {
    if (status_ != Status::ok) return Status::not_initialized;
    if (y.size() != ny_ || pr.size() != p_) return Status::size_mismatch;
    mask = clamp_mask(mask, lay_.imus);
    if (!mask.any() && opt_.compress_measurement) return step_compressed(y, pr);
    if (!measurement_finite(y, lay_, mask) || !all_finite(pr)) return Status::rejected_nan;
    // X^- = F X + G_p p in place (F = [[A1, Af], [0, I]]: the force rows stay)
    product_pair_into<Accumulate::assign>(t_, Fs_, X_, Aps_, pr);
    X_.template segment<Z>(0, z_) = t_.template segment<Z>(0, z_);
    ++steps_;
    const int active = active_rows(lay_, mask);
    if (active == 0) return Status::predict_only;
    nu_ = y;
    product_into<Accumulate::subtract>(nu_, Hz_, X_.template segment<Z>(0, z_));
    if (mask.any()) {
      for (int i = 0; i < lay_.imus; ++i) {
        if (!mask.is_missing(i)) continue;
        nu_.template segment<6>(lay_.displacement_row(i)).setZero();
        if (lay_.rates) nu_.template segment<6>(lay_.velocity_row(i)).setZero();
      }
    }
    if (gate_or_likelihood()) {
      product_into<Accumulate::assign>(w_, Linv_, nu_);
      const double nis = sum_of_squares(w_);
      if (gate(nis, mask.any() ? active : ny_, nis)) return Status::outlier_rejected;
    }
    // a finite but absurd input can overflow K nu (an Inf innovation, or a NaN statistic that
    // passes the gate's comparison): never taken, the state stays X^- (a rejection)
    auto dx = dx_.template segment<X>(0, x_);
    product_into<Accumulate::assign>(dx, K_, nu_);
    if (!all_finite(dx)) {
      ++rejections_;
      return Status::outlier_rejected;
    }
    X_ += dx;
    return mask.any() ? Status::masked : Status::ok;
  }

  auto xi_dot() const noexcept { return X_.template segment<R>(0, r_); }
  auto xi() const noexcept { return X_.template segment<R>(r_, r_); }
  auto force() const noexcept { return X_.template segment<Q>(z_, q_); }
  const Vec<X>& state() const noexcept { return X_; }
  /// Constant a-posteriori covariance of the steady state.
  const Mat<X, X>& covariance() const noexcept { return P_; }
  auto xi_covariance() const noexcept { return P_.template block<R, R>(r_, r_, r_, r_); }
  auto force_covariance() const noexcept { return P_.template block<Q, Q>(z_, z_, q_, q_); }
  const Mat<X, NY>& gain() const noexcept { return K_; }
  const DareSolution& dare() const noexcept { return dare_; }
  const Vec<times(3, NO)>& node_displacements() noexcept {
    product_into<Accumulate::assign>(out_, U1_out_, xi());
    return out_;
  }
  std::uint64_t rejections() const noexcept { return rejections_; }
  std::uint64_t steps() const noexcept { return steps_; }
  /// The statistic the gate tested last (header comment: the in-range part on the fast path).
  double last_nis() const noexcept { return nis_; }
  /// Innovation log-likelihood of the last update (kept up to date when compute_likelihood is set).
  double last_log_likelihood() const noexcept { return loglik_; }
  Status status() const noexcept { return status_; }
  int r() const noexcept { return r_; }
  /// Switching bank: compute the innovation log-likelihood (or projection residual) every step.
  void enable_likelihood(bool on) noexcept { opt_.compute_likelihood = on; }

  template <class Src, class TM>
  void transfer_from(const Src& src, const TM& T) noexcept {
    X_.setZero();
    product_into<Accumulate::assign>(X_.template segment<R>(0, r_), T, src.xi_dot());
    product_into<Accumulate::assign>(X_.template segment<R>(r_, r_), T, src.xi());
    consecutive_ = 0;
    reacquiring_ = false;
  }

 private:
  bool gate_or_likelihood() const noexcept { return opt_.gate_probability < 1.0 || opt_.compute_likelihood; }

  /// Records the innovation statistic; true when the sample is rejected (the state stays X^-).
  /// After max_consecutive_rejections in a row the change is taken as real (a new contact, a
  /// jump of the state) and every sample is taken until one passes the gate again
  /// (re-acquisition). A single forced update is not enough with a constant gain: measured on the
  /// benchmark data (r = 6, two IMUs, a jump of the state), one update per 21 samples moved the
  /// force 50x too far, the next 20 samples were rejected again and the estimate grew
  /// geometrically (|f| ~ 1e10 after 150 samples), while updating every sample is the stable
  /// steady-state filter ((I - K H) F has spectral radius < 1).
  /// statistic: what the gate tests against the chi-square quantile with dof degrees of freedom
  /// (last_nis()); nis: the whole nu^T S^-1 nu, for the log-likelihood.
  bool gate(double statistic, int dof, double nis) noexcept {
    nis_ = statistic;
    if (opt_.compute_likelihood) loglik_ = -0.5 * (nis + logdetS_ + ny_ * log_two_pi);
    if (opt_.gate_probability < 1.0 && statistic > gate_(dof)) {
      if (reacquiring_) return false;
      ++rejections_;
      if (++consecutive_ <= opt_.max_consecutive_rejections) return true;  // X_ is X^-
      reacquiring_ = true;
    } else {
      reacquiring_ = false;
    }
    consecutive_ = 0;
    return false;
  }

  template <class DY, class DP>
  Status step_compressed(const Eigen::MatrixBase<DY>& y, const Eigen::MatrixBase<DP>& pr) noexcept {
    // X^- = F X + G_p p (F = [[A1, Af], [0, I]]: the force rows stay) with its whitened
    // compressed rows L_c^-1 X^-_c below it in t_, and the whitened innovation
    // w = [w_c; w_r] = [L_c^-1 (z_m - Hc X^-); L_w^T y] with z_m = C_c y: nu^T S^-1 nu = |w|^2, the
    // gate on |w_c|^2 (header comment), X = X^- + (K_c L_c) w_c. Constant-matrix products only.
    product_pair_into<Accumulate::assign>(t_, Fs_, X_, Aps_, pr);
    product_into<Accumulate::assign>(wc_, CLc_, y);
    auto wc = wc_.template segment<NC>(0, nc_);
    wc -= t_.template segment<NC>(z_, nc_);
    const double in_range = sum_of_squares(wc);
    // The NaN/Inf check of the input, folded into the statistic: a non-finite entry of y or p
    // reaches every entry of w_c (every column of L_c^-1 C_c and of the prediction's matrices
    // multiplies it; 0 * NaN and 0 * Inf are NaN), so |w_c|^2 is finite unless the input is not
    // or a finite input overflows it. The state is not written yet.
    if (!std::isfinite(in_range)) {
      if (!(all_finite(y) && all_finite(pr))) return Status::rejected_nan;
      // finite but absurd input (|w_c|^2 overflows, or Inf - Inf in it): never an update, whether
      // the gate is on or not (a NaN statistic would pass the gate's comparison)
      X_.template segment<Z>(0, z_) = t_.template segment<Z>(0, z_);  // X^-
      ++steps_;
      ++rejections_;
      nis_ = in_range;
      return Status::outlier_rejected;
    }
    ++steps_;
    if (gate_or_likelihood()) {
      double residual = 0.0;
      if (opt_.compute_likelihood) {
        product_into<Accumulate::assign>(ww_, LwT_, y);
        residual = sum_of_squares(ww_);
      }
      if (gate(in_range, nc_, in_range + residual)) {
        X_.template segment<Z>(0, z_) = t_.template segment<Z>(0, z_);  // X^-
        return Status::outlier_rejected;
      }
    }
    product_into<Accumulate::assign>(dx_, Kw_, wc);
    X_.template segment<Z>(0, z_) = t_.template segment<Z>(0, z_) + dx_.template segment<Z>(0, z_);
    X_.template segment<Q>(z_, q_) += dx_.template segment<Q>(z_, q_);
    return Status::ok;
  }

  Status status_ = Status::not_initialized;
  Options opt_{};
  MeasurementLayout lay_{};
  int r_ = 0, q_ = 0, p_ = 0, z_ = 0, x_ = 0, ny_ = 0;
  static constexpr int ZC = plus(Z, NC);
  static constexpr int XK = X == Eigen::Dynamic ? Eigen::Dynamic : (X + 3) / 4 * 4;
  Mat<ZC, X> Fs_;    // [A1 Af; L_c^-1 [A1 Af]_c]
  Mat<ZC, P> Aps_;   // [Ap; L_c^-1 Ap_c]
  Mat<times(3, NO), R> U1_out_;
  Mat<NY, Z> Hz_;
  Mat<X, NY> K_;
  Mat<X, X> P_;
  Mat<NY, NY> Linv_;
  int nc_ = 0, c0_ = 0;
  static constexpr int PK = Eigen::internal::packet_traits<double>::size;
  static constexpr int NCK = NC == Eigen::Dynamic ? Eigen::Dynamic : (NC + PK - 1) / PK * PK;
  Mat<NCK, NY> CLc_;  // L_c^-1 C_c, zero rows below nc_
  Mat<NW, NY> LwT_;  // L_w^T
  Mat<XK, NC> Kw_;   // K_c L_c, zero rows below x_
  double logdetS_ = 0.0;
  Vec<NT> gate_;
  DareSolution dare_;
  Vec<X> X_;
  Vec<ZC> t_;        // [X^-_z; L_c^-1 X^-_c]
  Vec<NCK> wc_;      // whitened compressed innovation (head nc_)
  Vec<NW> ww_;       // L_w^T y
  Vec<XK> dx_;       // (K_c L_c) w_c
  Vec<NY> nu_, w_;
  Vec<times(3, NO)> out_;
  std::uint64_t rejections_ = 0, steps_ = 0;
  int consecutive_ = 0;
  bool reacquiring_ = false;  // taking every sample after a persistent change (gate())
  double nis_ = 0.0, loglik_ = 0.0;
};

}  // namespace detail

namespace strategies {
/// Constant-gain Kalman filter (gain from the DARE at construction).
struct SteadyStateKalman {
  using Options = SteadyStateKalmanOptions;
  static constexpr bool supports_actuation = true;
  template <int R, int Q, int P, int ND, int NY, int NO, Transition = Transition::unknown>
  using core = detail::SteadyStateKalmanCore<R, Q, P, ND, NY, NO>;  // the prediction does not use F's structure
};
}  // namespace strategies

}  // namespace proprio
