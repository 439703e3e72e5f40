// proprio online side: the momentum-based observer of MATH.md §9 (thesis Fig. 4.8, the
// comparison to the filtering estimator). Generalized momentum pm = Mr xi'; residual
//   rho_k = K_O (pm_k - pm_0 - S_k),
//   S_k   = S_{k-1} + T (Brp p_{k-1} - Cr xi'bar_k - Kr xibar_k + rho_{k-1}),
// with the bars midpoint averages of steps k-1 and k (PMI, MATH.md §2: it makes the discrete
// momentum balance exact for the PMI model, so rho_k = rho_{k-1} + K_O T (Brf f - rho_{k-1})):
// rho converges to the reduced contact load U_1^T A_e f with time constant 1/K_O (stable for
// K_O T < 2); f^ = Brf^+ rho (least squares through U_1^T A_e, pseudo-inverse at construction).
// xi and xi' come from the static least squares of §5 on the displacement and rate rows; without
// gyro rates xi' is the backward difference of xi (noisier; document your K_O accordingly).
// f's covariance is not modelled by this observer: force_covariance() is zero.
// Pressures: step(y_k, p) takes p = p_{k-1}, the pressure applied over the period that ends at
// sample k, the same convention as the Kalman strategies' predict. observe(xi, xi', p) runs the
// observer on a state estimated elsewhere (the thesis feeds it the filter's estimate, §4.2).
#pragma once

#include <Eigen/Core>

#include <cstdint>

#include "proprio/detail/common.hpp"
#include "proprio/detail/dense.hpp"
#include "proprio/detail/dense_decompositions.hpp"
#include "proprio/model.hpp"
#include "proprio/noise.hpp"
#include "proprio/sensors.hpp"
#include "proprio/status.hpp"
#include "proprio/strategies/static_least_squares.hpp"

namespace proprio {

struct MomentumObserverOptions {
  double observer_gain = 50.0;  ///< K_O in 1/s (scalar times identity); needs K_O T < 2
  double lambda = 0.0;          ///< energy-cost gain of the underlying least squares (3.3)
};

namespace detail {

template <int R, int Q, int P, int ND, int NY, int NO>
class MomentumObserverCore {
 public:
  static constexpr int Z = times(2, R);
  using ModelT = ModelData<R, Q, P, NO>;
  using SensorsT = SensorData<R, ND, Q>;
  using NoiseT = Noise<NY, Z, Q>;
  using Options = MomentumObserverOptions;

  Status init(const ModelT& m, const SensorsT& s, const NoiseT& n, const Options& o) {
    status_ = Status::not_initialized;
    if (!(o.observer_gain > 0.0) || !(o.observer_gain * m.dt < 2.0)) return status_ = Status::invalid_argument;
    StaticLeastSquaresOptions lo;
    lo.lambda = o.lambda;
    if (Status st = ls_.init(m, s, n, lo); st != Status::ok) return status_ = st;
    opt_ = o;
    r_ = m.r(); q_ = m.q(); p_ = m.p(); dt_ = m.dt; rates_ = s.rates;
    Mr_ = m.Mr; Cr_ = m.Cr; Kr_ = m.Kr; Brp_ = m.Brp; U1_out_ = m.U1_out;
    Eigen::Index rank = 0;
    Bpinv_ = dense::pseudo_inverse(m.Brf, &rank);  // construction time (detail/dense_decompositions.hpp)
    rank_ = static_cast<int>(rank);
    pm_.resize(r_); avg_.resize(r_); pm0_.resize(r_); S_.resize(r_); rho_.resize(r_); tmp_.resize(r_);
    xi_prev_.resize(r_); xid_prev_.resize(r_); xid_.resize(r_);
    f_.resize(q_); fcov_.setZero(q_, q_); out_.resize(U1_out_.rows());
    reset();
    return status_ = Status::ok;
  }

  void reset() noexcept {
    ls_.reset();
    pm_.setZero(); pm0_.setZero(); S_.setZero(); rho_.setZero(); xi_prev_.setZero();
    xid_prev_.setZero(); xid_.setZero(); f_.setZero();
    started_ = false;
    steps_ = 0;
  }

  template <class DY, class DP>
  Status step(const Eigen::MatrixBase<DY>& y, const Eigen::MatrixBase<DP>& pr, ImuMask mask) noexcept {
    if (status_ != Status::ok) return Status::not_initialized;
    const Status st = ls_.step(y, pr, mask);
    if (st == Status::rejected_nan || st == Status::size_mismatch || st == Status::numerical_failure ||
        st == Status::not_initialized)
      return st;
    if (rates_) xid_ = ls_.xi_dot();
    else if (started_) xid_ = (ls_.xi() - xi_prev_) * (1.0 / dt_);
    else xid_.setZero();
    integrate(ls_.xi(), pr);
    return st;
  }

  /// The observer over a state estimated elsewhere (the thesis's arrangement, §4.2: the momentum
  /// observer runs on the Kalman filter's xi and xi'): one sample of (xi_k, xi'_k) and the
  /// pressures applied over the sample period that ends at this sample (as for step()). force() and residual() then refer to
  /// that state; xi() keeps the internal least-squares estimate, which this call does not update.
  template <class DX, class DV, class DP>
  Status observe(const Eigen::MatrixBase<DX>& xi, const Eigen::MatrixBase<DV>& xi_dot,
                 const Eigen::MatrixBase<DP>& pr) noexcept {
    if (status_ != Status::ok) return Status::not_initialized;
    if (xi.size() != r_ || xi_dot.size() != r_ || pr.size() != p_) return Status::size_mismatch;
    if (!all_finite(xi) || !all_finite(xi_dot) || !all_finite(pr)) return Status::rejected_nan;
    xid_ = xi_dot;
    integrate(xi, pr);
    return Status::ok;
  }

  const Vec<R>& xi() const noexcept { return ls_.xi(); }
  const Vec<R>& xi_dot() const noexcept { return xid_; }
  const Vec<Q>& force() const noexcept { return f_; }
  /// Reduced contact load estimate rho ~ U_1^T A_e f.
  const Vec<R>& residual() const noexcept { return rho_; }
  const Mat<R, R>& xi_covariance() const noexcept { return ls_.xi_covariance(); }
  const Mat<Q, Q>& force_covariance() const noexcept { return fcov_; }
  /// Rank of U_1^T A_e: force directions beyond it are not observable (MATH.md §7).
  int force_rank() const noexcept { return rank_; }
  const Vec<times(3, NO)>& node_displacements() noexcept {
    product_into<Accumulate::assign>(out_, U1_out_, ls_.xi());
    return out_;
  }
  std::uint64_t rejections() const noexcept { return 0; }
  std::uint64_t steps() const noexcept { return steps_; }
  double last_log_likelihood() const noexcept { return ls_.last_log_likelihood(); }
  Status status() const noexcept { return status_; }
  int r() const noexcept { return r_; }
  /// Switching bank: compute the innovation log-likelihood (or projection residual) every step.
  void enable_likelihood(bool on) noexcept { ls_.enable_likelihood(on); }

  /// On a switch the observer restarts (its momentum baseline belongs to the old case).
  template <class Src, class TM>
  void transfer_from(const Src&, const TM&) noexcept { reset(); }

 private:
  // The residual recursion of MATH.md §9 for (xi, xid_), then f^ by least squares through
  // U_1^T A_e.
  template <class DX, class DP>
  void integrate(const Eigen::MatrixBase<DX>& xi, const Eigen::MatrixBase<DP>& pr) noexcept {
    product_into<Accumulate::assign>(pm_, Mr_, xid_);
    if (!started_) {
      pm0_ = pm_;
      started_ = true;
    } else {
      // S_k = S_{k-1} + T (Brp p_{k-1} - Cr xi'bar - Kr xibar + rho_{k-1}); p_{k-1} is this call's
      // pressure, the one applied over the period that ends now (the Kalman step's convention)
      tmp_ = rho_;
      if (p_ > 0) product_into<Accumulate::add>(tmp_, Brp_, pr);
      avg_ = 0.5 * (xid_ + xid_prev_);
      product_into<Accumulate::subtract>(tmp_, Cr_, avg_);
      avg_ = 0.5 * (xi + xi_prev_);
      product_into<Accumulate::subtract>(tmp_, Kr_, avg_);
      S_ += dt_ * tmp_;
      rho_ = opt_.observer_gain * (pm_ - pm0_ - S_);
    }
    product_into<Accumulate::assign>(f_, Bpinv_, rho_);
    xi_prev_ = xi;
    xid_prev_ = xid_;
    ++steps_;
  }

  Status status_ = Status::not_initialized;
  Options opt_{};
  StaticLeastSquaresCore<R, Q, P, ND, NY, NO> ls_;
  int r_ = 0, q_ = 0, p_ = 0, rank_ = 0;
  double dt_ = 0.0;
  bool rates_ = false, started_ = false;
  Mat<R, R> Mr_, Cr_, Kr_;
  Mat<R, P> Brp_;
  Mat<Q, R> Bpinv_;
  Mat<times(3, NO), R> U1_out_;
  Vec<R> pm_, avg_, pm0_, S_, rho_, tmp_, xi_prev_, xid_prev_, xid_;
  Vec<Q> f_;
  Mat<Q, Q> fcov_;
  Vec<times(3, NO)> out_;
  std::uint64_t steps_ = 0;
};

}  // namespace detail

namespace strategies {
/// MATH.md §9: generalized-momentum residual observer (comparison to the Kalman filter).
struct MomentumObserver {
  using Options = MomentumObserverOptions;
  static constexpr bool supports_actuation = true;
  template <int R, int Q, int P, int ND, int NY, int NO, Transition = Transition::unknown>
  using core = detail::MomentumObserverCore<R, Q, P, ND, NY, NO>;  // the prediction does not use F's structure
};
}  // namespace strategies

}  // namespace proprio
