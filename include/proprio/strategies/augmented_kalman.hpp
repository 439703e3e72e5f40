// proprio online side: the filtering estimator of MATH.md §4 (thesis §3.2): a Kalman filter on
// the augmented state X = [xi'; xi; f] (2r + q) with the random-walk force model
//   X_{k+1} = [[A1, Af], [0, I]] X_k + [[Ap], [0]] p_k + w_k,  w ~ N(0, blkdiag(Q_z, C_f))
//   y_k     = Hx X_k + e_k,  Hx = [[H U_1, 0, 0], [0, H U_1, 0]] (velocity block optional)  (3.12)
//
// General update (IMUs masked, or compress_measurement = false): Joseph form
// (I - K H) P (I - K H)^T + K R K^T, evaluated as P + N K^T + K N^T with N = K S / 2 - P H^T
// (S = H P H^T + R): the same matrix for any gain K, so a rounding error in K enters only to
// second order, and exactly symmetric (P^- is made exactly symmetric by the prediction).
// Fast path (no IMU masked): the measurement is first compressed to its sufficient statistic
// z_m = (Hc^T R^-1 Hc)^-1 Hc^T R^-1 y of the measured block (Z = [xi'; xi] with rates, xi without),
// covariance R_c = (Hc^T R^-1 Hc)^-1 (both precomputed). This is the exact same Kalman update
// (H has full column rank on the measured block, MATH.md §7) with a 2r- instead of a 12m-row
// innovation. The innovation statistic is recovered exactly:
//   nu^T S^-1 nu = nu_c^T S_c^-1 nu_c + |L_w^T y|^2,   L_w L_w^T = R^-1 - R^-1 Hc R_c Hc^T R^-1,
//   log det S    = log det S_c + log det R - log det R_c.
// Its covariance update is the optimal-gain form in the Cholesky factor L of S_c:
// P = P^- - V V^T, V = G L^-T, G = P^- Hc^T (update_compressed()), half the work of the Joseph
// form, the lower triangle computed and mirrored (exactly symmetric).
// Why it is the default, and why it is stable: S_c, G are the covariance of the innovation and
// its cross-covariance with the state, and L, V are the first block column of the Cholesky
// factorization of the joint covariance of (innovation, state),
//   [[S_c, G^T], [G, P^-]] = [[L, 0], [V, I]] [[I, 0], [0, P]] [[L^T, V^T], [0, I]],
// whose trailing block P = P^- - V V^T (the Schur complement) is the posterior covariance. The
// code computes it exactly as that factorization does: cholesky_in_place() runs on the first nc
// columns of the joint matrix, [S_c; G; nu_c^T] ((nc + x + 1) x nc), and leaves L, V = G L^-T
// and w^T = nu_c^T L^-T (w = L^-1 nu_c, the whitened innovation) in one left-looking pass
// (V(:, i) = (G(:, i) - sum_{k<i} L(i, k) V(:, k)) / L(i, i), the rows below S_c of the joint
// matrix's factorization; one chain of nc pivots where the factor, the solve for V and the
// whitening were three, each waiting on the one before: 912 -> 731 ns at r = 6, two IMUs), and each
// entry of the lower triangle of P as P^-(i, j) minus the terms V(i, k) V(j, k), k = 0 .. nc-1
// in order (symmetric_downdate(), what it would apply to the trailing block). Cholesky is backward
// stable (Higham, Accuracy and Stability of Numerical Algorithms, ch. 10: the computed L, V, P
// are exact for the joint matrix plus a perturbation bounded entrywise by about (nc + 1) u
// (|[L; V]| |[L; V]|^T + |blkdiag(0, P)|), u the unit roundoff; forming S_c = P^-_cc + R_c adds
// one rounding per entry), so the computed P is the exact posterior covariance of a joint
// covariance perturbed at rounding level: the stability argument of the array square-root
// filters, without carrying the factor of P. Unlike a square-root filter's S S^T, P is not
// positive semidefinite by construction: it is positive definite whenever the perturbed joint
// covariance is, that is unless P has eigenvalues at rounding level of the joint covariance's
// entries. The general path
// (masked IMUs, compress_measurement = false) keeps the Joseph form above. The two agree to
// rounding (tested, also across the forced update after a jump); the soak tests check that P
// stays symmetric positive definite on this path (10^5 steps by default, 10^7 in
// the suite SoakLong of online_soak_test).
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

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <type_traits>

#include "proprio/detail/common.hpp"
#include "proprio/detail/compressed_measurement.hpp"
#include "proprio/detail/dense.hpp"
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

/// Tr (the model's Transition) selects the prediction compiled: predict_pmi() for pmi, the generic
/// blockwise F P F^T for general, both for unknown (chosen at construction by pmi_structured()).
template <int R, int Q, int P, int ND, int NY, int NO, Transition Tr = Transition::unknown>
class AugmentedKalmanCore {
  static constexpr bool kPmi = Tr != Transition::general;  // predict_pmi() compiled
  static constexpr bool kGeneric = Tr != Transition::pmi;  // predict_generic() compiled

 public:
  static constexpr int Z = times(2, R);
  static constexpr int X = plus(Z, Q);
  // compressed measurement: [xi'; xi] with rates, xi alone without
  static constexpr int NC = compressed_rows<R, ND, NY>;
  static constexpr int NW = NC == Eigen::Dynamic ? Eigen::Dynamic : NY - NC;
  static constexpr int NT = NY == Eigen::Dynamic ? Eigen::Dynamic : NY + 1;
  static constexpr int NJ = plus(plus(NC, X), 1);  // rows of the joint factor [L; V; w^T]
  using ModelT = ModelData<R, Q, P, NO>;
  using SensorsT = SensorData<R, ND, Q>;
  using NoiseT = Noise<NY, Z, Q>;
  using Options = AugmentedKalmanOptions;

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
    pmi_ = kPmi && pmi_structured(m);
    if (Tr == Transition::pmi && !pmi_) return status_ = Status::invalid_model;
    if (pmi_) {
      h_ = 0.5 * m.dt;
      C_.resize(r_, x_);
      C_ << m.A1.template topRows<R>(r_), m.Af.template topRows<R>(r_);
      Bp_ = m.Ap.template topRows<R>(r_);
    }
    build_hz(s.HU1, lay_, Hz_);

    // Compression of the full measurement to its sufficient statistic (see header comment).
    CompressedMeasurement cm;
    if (const Compression c = cm.init(Eigen::MatrixXd(R_), Eigen::MatrixXd(Hz_.middleCols(c0_, nc_))); c != Compression::ok)
      return status_ = c == Compression::noise_not_positive_definite ? Status::invalid_noise : Status::numerical_failure;
    Rc_ = cm.Rc; logdet_offset_ = cm.logdet_offset;
    CL_.resize(ny_, ny_);
    CL_ << cm.Cc, cm.LwT;

    gate_.resize(ny_ + 1);
    for (int d = 0; d <= ny_; ++d) gate_(d) = chi_square_quantile(d, o.gate_probability);

    // Workspaces sized once, so that the dynamic-size path never allocates in a step.
    Xp_.resize(x_); Pp_.resize(x_, x_); Y_.resize(r_, x_); W_pmi_.resize(r_, r_); Z_pmi_.resize(r_, r_); tv_.resize(r_); T1_.resize(z_, z_); T2_.resize(z_, q_); tz_.resize(z_);
    zm_.resize(ny_); nuc_.resize(nc_); J_.resize(nc_ + x_ + 1, nc_); Pn_.resize(x_, x_);
    Hm_.resize(ny_, z_); Rm_.resize(ny_, ny_); nu_.resize(ny_); w_.resize(ny_); PHt_.resize(x_, ny_);
    S_.resize(ny_, ny_); L_.resize(ny_, ny_); K_.resize(x_, ny_); d_.resize(ny_); W_.resize(x_, ny_);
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
    if (!measurement_finite(y, lay_, mask) || !all_finite(pr)) return Status::rejected_nan;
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
    product_into<Accumulate::assign>(out_, U1_out_, xi());
    return out_;
  }
  std::uint64_t rejections() const noexcept { return rejections_; }
  std::uint64_t steps() const noexcept { return steps_; }
  double last_nis() const noexcept { return nis_; }
  double last_log_likelihood() const noexcept { return loglik_; }
  Status status() const noexcept { return status_; }
  int r() const noexcept { return r_; }
  /// The prediction uses the PMI structure of A1, Af, Ap (predict_pmi()): always for a model that
  /// declares it, never for one that declares a general transition, else found at construction.
  bool pmi_prediction() const noexcept { return pmi_; }
  /// Switching bank: compute the innovation log-likelihood (or projection residual) every step.
  void enable_likelihood(bool on) noexcept { opt_.compute_likelihood = on; }

  /// MATH.md §8: xi, xi' (and their covariance) carried over by T from another case's filter,
  /// force restarted at zero with the wide initial covariance.
  template <class Src, class TM>
  void transfer_from(const Src& src, const TM& T) noexcept {
    X_.setZero();
    product_into<Accumulate::assign>(X_.template segment<R>(0, r_), T, src.xi_dot());
    product_into<Accumulate::assign>(X_.template segment<R>(r_, r_), T, src.xi());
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
    if constexpr (!kGeneric) predict_pmi(pr);
    else if constexpr (!kPmi) predict_generic(pr);
    else if (pmi_) predict_pmi(pr);
    else predict_generic(pr);
  }

  template <class DP>
  void predict_generic(const Eigen::MatrixBase<DP>& pr) noexcept {
    // X^- = F X + G p, F = [[A1, Af], [0, I]] used blockwise (no product with the identity).
    product_into<Accumulate::assign>(tz_, A1_, X_.template segment<Z>(0, z_));
    product_into<Accumulate::add>(tz_, Af_, X_.template segment<Q>(z_, q_));
    if (p_ > 0) product_into<Accumulate::add>(tz_, Ap_, pr);
    Xp_.template segment<Z>(0, z_) = tz_;
    Xp_.template segment<Q>(z_, q_) = X_.template segment<Q>(z_, q_);
    // P^- = F P F^T + blkdiag(Qz, Cf), blockwise.
    const auto Pzz = P_.template block<Z, Z>(0, 0, z_, z_);
    const auto Pzf = P_.template block<Z, Q>(0, z_, z_, q_);
    const auto Pff = P_.template block<Q, Q>(z_, z_, q_, q_);
    product_into<Accumulate::assign>(T1_, A1_, Pzz);
    product_into<Accumulate::add>(T1_, Af_, Pzf.transpose());
    product_into<Accumulate::assign>(T2_, A1_, Pzf);
    product_into<Accumulate::add>(T2_, Af_, Pff);
    auto Ppzz = Pp_.template block<Z, Z>(0, 0, z_, z_);
    product_into<Accumulate::assign>(Ppzz, T1_, A1_.transpose());
    product_into<Accumulate::add>(Ppzz, T2_, Af_.transpose());
    Ppzz += Qz_;
    Pp_.template block<Z, Q>(0, z_, z_, q_) = T2_;
    Pp_.template block<Q, Z>(z_, 0, q_, z_) = T2_.transpose();
    Pp_.template block<Q, Q>(z_, z_, q_, q_) = Pff + Cf_;
    mirror_lower(Pp_);  // exactly symmetric P^- for both updates (predict_pmi() too)
  }

  /// The prediction with the PMI structure (pmi_structured()): with C = [A11, A12, Bf] (the
  /// velocity row of F), F = D + J C, D = [[0, 0, 0], [h I, I, 0], [0, 0, I]], J = [I; h I; 0].
  /// With Y = C P (r x x) and W = C P C^T = Y C^T (r x r), by blocks of [xi'; xi; f] = [v; x; f]:
  ///   P^-_vv = W,   P^-_vx = Y_x + h (Y_v + W),   P^-_vf = Y_f,
  ///   P^-_xx = P_xx + h (P_vx + P_xv) + h^2 P_vv + h (Z + Z^T) + h^2 W,  Z = h Y_v + Y_x,
  ///   P^-_xf = P_xf + h (P_vf + Y_f),   P^-_ff = P_ff   (+ blkdiag(Q_z, C_f)),
  /// only the lower triangle assembled and mirrored (P^- exactly symmetric): r x^2 + r^2 x
  /// multiply-adds (r = 6, q = 3: 1,890) against the 2 r x^2 of (F P) D^T + ((F P) C^T) J^T
  /// (2,700) and the 2 (2r)^2 x of the blockwise generic form (4,860).
  template <class DP>
  void predict_pmi(const Eigen::MatrixBase<DP>& pr) noexcept {
    const auto v = X_.template segment<R>(0, r_);
    product_into<Accumulate::assign>(tv_, C_, X_);
    if (p_ > 0) product_into<Accumulate::add>(tv_, Bp_, pr);
    Xp_.template segment<R>(r_, r_) = X_.template segment<R>(r_, r_) + h_ * (v + tv_);
    Xp_.template segment<R>(0, r_) = tv_;
    Xp_.template segment<Q>(z_, q_) = X_.template segment<Q>(z_, q_);
    product_into<Accumulate::assign>(Y_, C_, P_);               // C P
    product_into<Accumulate::assign>(W_pmi_, Y_, C_.transpose());  // C P C^T
    const auto Yv = Y_.template middleCols<R>(0, r_);
    const auto Yx = Y_.template middleCols<R>(r_, r_);
    const auto Yf = Y_.template middleCols<Q>(z_, q_);
    const auto Pvv = P_.template block<R, R>(0, 0, r_, r_);
    const auto Pxv = P_.template block<R, R>(r_, 0, r_, r_);
    const auto Pxx = P_.template block<R, R>(r_, r_, r_, r_);
    const auto Pfv = P_.template block<Q, R>(z_, 0, q_, r_);
    const auto Pfx = P_.template block<Q, R>(z_, r_, q_, r_);
    const auto Qvv = Qz_.template block<R, R>(0, 0, r_, r_);
    const auto Qxv = Qz_.template block<R, R>(r_, 0, r_, r_);
    const auto Qxx = Qz_.template block<R, R>(r_, r_, r_, r_);
    Z_pmi_ = h_ * Yv + Yx;
    const double h2 = h_ * h_;
    Pp_.template block<R, R>(0, 0, r_, r_) = W_pmi_ + Qvv;
    Pp_.template block<R, R>(r_, 0, r_, r_) = (Z_pmi_ + h_ * W_pmi_).transpose() + Qxv;
    Pp_.template block<R, R>(r_, r_, r_, r_) =
        Pxx + h_ * (Pxv + Pxv.transpose()) + h2 * Pvv + h_ * (Z_pmi_ + Z_pmi_.transpose()) + h2 * W_pmi_ + Qxx;
    Pp_.template block<Q, R>(z_, 0, q_, r_) = Yf.transpose();
    Pp_.template block<Q, R>(z_, r_, q_, r_) = Pfx + h_ * (Pfv + Yf.transpose());
    Pp_.template block<Q, Q>(z_, z_, q_, q_) = P_.template block<Q, Q>(z_, z_, q_, q_) + Cf_;
    mirror_lower(Pp_);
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

  /// A finite input can still overflow the update (entries near the largest double: the
  /// innovation or its statistic becomes Inf or NaN, and a NaN statistic passes the gate's
  /// comparison). Such a sample is never taken: state and covariance go back to the prediction
  /// and it counts as a rejection. True when that happened.
  bool update_overflowed() noexcept {
    if (all_finite(X_)) return false;
    X_ = Xp_;
    P_ = Pp_;
    ++rejections_;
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
    // z_m = C_c y, and with the gate L_w^T y below it (one product over the stacked rows)
    const bool statistic = gate_enabled() || opt_.compute_likelihood;
    if (statistic) product_into<Accumulate::assign>(zm_, CL_, y);
    else product_into<Accumulate::assign>(zm_.template head<NC>(nc_), CL_.template topRows<NC>(nc_), y);
    nuc_ = zm_.template head<NC>(nc_) - Xp_.template segment<NC>(c0_, nc_);
    // The joint factorization of the header comment in one pass: the first nc columns of the
    // Cholesky factorization of [[S_c, G^T, nu_c], [G, P^-, .], [nu_c^T, ., .]], G = P^- Hc^T
    // (a block of P^-), S_c = Hc P^- Hc^T + R_c: L (nc x nc), V = G L^-T and w^T = nu_c^T L^-T
    // (w = L^-1 nu_c) below it (cholesky_in_place() of a tall matrix). One chain of nc pivots
    // instead of three passes (the factor, the solve for V, the whitening), each waiting on the
    // one before.
    auto factor = [&] {
      J_.template middleRows<X>(nc_, x_) = Pp_.template middleCols<NC>(c0_, nc_);
      J_.template topRows<NC>(nc_) = J_.template middleRows<NC>(nc_ + c0_, nc_) + Rc_;
      J_.row(nc_ + x_) = nuc_.transpose();
      return cholesky_in_place(J_);
    };
    if (!factor()) return Status::numerical_failure;
    const auto V = J_.template middleRows<X>(nc_, x_);
    const auto w = J_.row(nc_ + x_).transpose();
    if (statistic) {
      const double in_range = sum_of_squares(w);
      nis_ = in_range + sum_of_squares(zm_.template segment<NW>(nc_, ny_ - nc_));
      if (opt_.compute_likelihood) {
        double logdet = logdet_offset_;
        for (int i = 0; i < nc_; ++i) logdet += 2.0 * std::log(J_(i, i));
        loglik_ = -0.5 * (nis_ + logdet + ny_ * log_two_pi);
      }
      if (gate(ny_)) {
        X_ = Xp_;
        P_ = Pp_;
        return Status::outlier_rejected;
      }
      if (inflate_if_forced(in_range / nc_) && !factor()) return Status::numerical_failure;
    }
    // The optimal-gain update in the joint factor: K = V L^-1, so
    //   X = X^- + K nu_c = X^- + V w,   P = P^- - K S_c K^T = P^- - V V^T,
    // the lower triangle of V V^T (about x^2 nc / 2 multiply-adds) instead of the gain's two
    // triangular solves, K S_c and the full N K^T of the Joseph form (general update): 3,300
    // against 6,800 multiply-adds at r = 6, two IMUs. Same matrix to rounding (tested against
    // the Joseph update of update_general()).
    X_ = Xp_;
    product_into<Accumulate::add>(X_, V, w);
    if (update_overflowed()) return Status::outlier_rejected;
    symmetric_downdate(P_, Pp_, V);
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
    product_into<Accumulate::subtract>(nu_, Hm_, Xp_.template segment<Z>(0, z_));
    product_into<Accumulate::assign>(PHt_, Pp_.template leftCols<Z>(z_), Hm_.transpose());
    S_ = Rm_;
    product_into<Accumulate::add>(S_, Hm_, PHt_.template topRows<Z>(z_));
    L_ = S_;
    if (!cholesky_in_place(L_)) return Status::numerical_failure;
    if (gate_enabled() || opt_.compute_likelihood) {
      w_ = nu_;
      forward_substitute(L_, w_);
      nis_ = sum_of_squares(w_);
      if (opt_.compute_likelihood) {
        double logdet = 0.0;
        for (int i = 0; i < ny_; ++i) logdet += 2.0 * std::log(L_(i, i));
        loglik_ = -0.5 * (nis_ + logdet + active * log_two_pi);
      }
      if (gate(active)) {
        X_ = Xp_;
        P_ = Pp_;
        return Status::outlier_rejected;
      }
      if (inflate_if_forced(nis_ / active)) {
        product_into<Accumulate::assign>(PHt_, Pp_.template leftCols<Z>(z_), Hm_.transpose());
        S_ = Rm_;
        product_into<Accumulate::add>(S_, Hm_, PHt_.template topRows<Z>(z_));
        L_ = S_;
        if (!cholesky_in_place(L_)) return Status::numerical_failure;
      }
    }
    // K = G S^-1 with G = P^- Hm^T; Joseph form expanded as in update_compressed.
    K_ = PHt_;
    solve_right_llt(K_, L_, d_);
    X_ = Xp_;
    product_into<Accumulate::add>(X_, K_, nu_);
    if (update_overflowed()) return Status::outlier_rejected;
    W_ = -PHt_;
    L_ = 0.5 * S_;  // the factor of S is not needed after the gain: its storage holds S / 2
    product_into<Accumulate::add>(W_, K_, L_);
    product_into<Accumulate::assign>(Pn_, W_, K_.transpose());
    // exactly symmetric: P^- is (predict()), and Pn + Pn^T summed first is (Pp + Pn) + Pn^T
    // would round entries (i, j) and (j, i) in different orders
    P_ = Pp_ + (Pn_ + Pn_.transpose());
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
  bool pmi_ = false;          // predict_pmi() (A1, Af, Ap have the PMI structure)
  double h_ = 0.0;            // T / 2
  Mat<R, X> C_;               // [A11, A12, Bf]: the velocity row of F
  Mat<R, P> Bp_;
  Mat<NY, Z> Hz_;
  Mat<NC, NC> Rc_;
  Mat<NY, NY> CL_;  // [C_c; L_w^T]: z_m and the out-of-range residual in one product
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
  Mat<X, X> Pp_, Pn_;
  Mat<R, X> Y_;
  Mat<R, R> W_pmi_, Z_pmi_;
  Vec<R> tv_;
  Mat<Z, Z> T1_;
  Mat<Z, Q> T2_;
  Vec<Z> tz_;
  Vec<NY> zm_;  // [z_m; L_w^T y]
  Vec<NC> nuc_;
  Mat<NJ, NC> J_;   // [L; V; w^T] of update_compressed() (lower triangle of L only)
  Mat<NY, Z> Hm_;
  Mat<NY, NY> Rm_, S_;
  Vec<NY> nu_, w_;
  Mat<X, NY> PHt_, W_, K_;
  Vec<NY> d_;
  Mat<NY, NY> L_;   // Cholesky factor of S_ (lower triangle)
  Vec<times(3, NO)> out_;
};

}  // namespace detail

namespace strategies {
/// MATH.md §4: Kalman filter on [xi'; xi; f]; covariance update P^- - V V^T (all IMUs present) or
/// Joseph form (masked IMUs), see the header comment.
struct AugmentedKalman {
  using Options = AugmentedKalmanOptions;
  static constexpr bool supports_actuation = true;
  template <int R, int Q, int P, int ND, int NY, int NO, Transition Tr = Transition::unknown>
  using core = detail::AugmentedKalmanCore<R, Q, P, ND, NY, NO, Tr>;
};
}  // namespace strategies

}  // namespace proprio
