// proprio online side: SwitchingEstimator over the contact cases of one robot (MATH.md §8).
// Holds one Estimator per case in a std::tuple (no heap), steps the active one, and on
// switch_to(j) carries the state over with the precomputed M-orthogonal projection
//   T_ji = (U_j^T M U_j)^-1 U_j^T M U_i     (xi and xi'; covariance congruence; force restarted
//                                            at zero with the wide initial covariance)
// Beyond the thesis, Mode::identify runs the whole bank on every sample and picks the active case
// itself by the innovation log-likelihood (Kalman strategies), the likelihood ratio of the case's
// quasi-static hypothesis (static least squares) or the projection residual (momentum observer),
// accumulated as a score per case, with hysteresis: a challenger must lead the active case by
// `hysteresis` (log-likelihood units) for `dwell` consecutive samples. Two scores:
//   Score::forgotten  score_i = forgetting * score_i + log L_i  (every case's own evidence);
//   Score::cusum      lead_i = max(0, lead_i + log L_i - log L_active)  (Page's CUSUM of each
//                     challenger's log-likelihood ratio against the active case; all leads restart
//                     at 0 on a switch). The forgotten score carries the evidence of the last
//                     contact case into the next one, and a challenger first has to unlearn it
//                     (on the bar demo: scores 50-75 ahead after a 2 s dwell, 0.5 s to overturn);
//                     the CUSUM lead starts from zero when the change happens, so it reacts as
//                     soon as the new case explains the samples better, and it stays near zero
//                     (no drift) while the active case is right.
//
// The cases type (generated per robot; hand-written in tests):
//   struct Cases {
//     using models = std::tuple<Case0, Case1, ...>;   // reduced-model types, in case order
//     template <std::size_t To, std::size_t From>     // T_{To,From}: xi_To = T xi_From
//     static Eigen::Matrix<double, Case<To>::r, Case<From>::r> transfer();
//   };
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <tuple>
#include <type_traits>
#include <utility>

#include "proprio/detail/common.hpp"
#include "proprio/estimator.hpp"
#include "proprio/status.hpp"

namespace proprio {

struct SwitchingOptions {
  enum class Mode { scheduled, identify };
  enum class Score { forgotten, cusum };
  Mode mode = Mode::scheduled;
  Score score = Score::forgotten;  ///< identify mode: how the evidence accumulates (header comment)
  double forgetting = 0.98;   ///< Score::forgotten: score_k = forgetting * score_{k-1} + log-likelihood_k
  double hysteresis = 5.0;    ///< lead (log-likelihood units) a challenger needs over the active case
  int dwell = 10;             ///< consecutive samples the lead must hold
  std::size_t initial_case = 0;
};

namespace detail {

template <class Models, class Seq>
struct transfer_tuple;
template <class Models, std::size_t... K>
struct transfer_tuple<Models, std::index_sequence<K...>> {
  static constexpr std::size_t N = std::tuple_size_v<Models>;
  using type = std::tuple<Mat<std::tuple_element_t<K / N, Models>::r, std::tuple_element_t<K % N, Models>::r>...>;
};

template <class C, class = void>
struct has_models : std::false_type {};
template <class C>
struct has_models<C, std::void_t<decltype(std::tuple_size<typename C::models>::value)>> : std::true_type {};

template <class C, std::size_t To, std::size_t From, class = void>
struct has_transfer : std::false_type {};
template <class C, std::size_t To, std::size_t From>
struct has_transfer<C, To, From, std::void_t<decltype(C::template transfer<To, From>())>>
    : std::is_same<std::decay_t<decltype(C::template transfer<To, From>())>,
                   Mat<std::tuple_element_t<To, typename C::models>::r, std::tuple_element_t<From, typename C::models>::r>> {};

template <class C, std::size_t... K>
constexpr bool all_transfers(std::index_sequence<K...>) {
  constexpr std::size_t N = std::tuple_size_v<typename C::models>;
  return (has_transfer<C, K / N, K % N>::value && ...);
}

template <class Models, class... E, std::size_t... I>
constexpr bool models_match(std::index_sequence<I...>) {
  return (std::is_same_v<typename E::model, std::tuple_element_t<I, Models>> && ...);
}

}  // namespace detail

template <class Cases, class... Estimators>
class SwitchingEstimator {
  static_assert(detail::has_models<Cases>::value,
                "proprio: the cases type must declare `using models = std::tuple<Case0, Case1, ...>;`");
  static constexpr std::size_t N = sizeof...(Estimators);
  static_assert(N >= 1, "proprio: SwitchingEstimator needs one estimator per contact case");
  static_assert(std::tuple_size_v<typename Cases::models> == N,
                "proprio: SwitchingEstimator needs exactly one estimator per model in Cases::models");
  static_assert(detail::models_match<typename Cases::models, Estimators...>(std::make_index_sequence<N>{}),
                "proprio: estimator I must be built on std::tuple_element_t<I, Cases::models> (same order)");
  static_assert(detail::all_transfers<Cases>(std::make_index_sequence<N * N>{}),
                "proprio: Cases::transfer<To, From>() must return Eigen::Matrix<double, r_To, r_From> for every pair (MATH.md §8)");
  using First = std::tuple_element_t<0, std::tuple<Estimators...>>;
  static_assert(((Estimators::ny == First::ny) && ...), "proprio: all cases must share the same IMUs (same measurement rows)");
  static_assert(((Estimators::p == First::p) && ...), "proprio: all cases must share the same pressure chambers");
  static_assert((std::is_same_v<typename Estimators::strategy, typename First::strategy> && ...),
                "proprio: all cases must use the same strategy");

 public:
  using Mode = SwitchingOptions::Mode;
  using Score = SwitchingOptions::Score;
  static constexpr std::size_t cases = N;
  static constexpr int ny = First::ny, p = First::p;
  using Measurement = Vec<ny>;
  using Transfers = typename detail::transfer_tuple<typename Cases::models, std::make_index_sequence<N * N>>::type;

  explicit SwitchingEstimator(const Estimators&... estimators, const SwitchingOptions& options = SwitchingOptions{})
      : est_(estimators...), opt_(options) {
    status_ = Status::ok;
    bool ok = true;
    ((ok = ok && estimators.status() == Status::ok), ...);
    if (!ok) status_ = Status::not_initialized;
    if (options.initial_case >= N || !(options.forgetting > 0.0 && options.forgetting <= 1.0) ||
        !(options.hysteresis >= 0.0) || options.dwell < 1)
      status_ = Status::invalid_argument;
    active_ = options.initial_case < N ? options.initial_case : 0;
    fill_transfers(std::make_index_sequence<N * N>{});
    if (opt_.mode == Mode::identify)
      std::apply([](auto&... e) { (e.core().enable_likelihood(true), ...); }, est_);
    scores_.fill(0.0);
    loglik_.fill(0.0);
  }

  Status status() const noexcept { return status_; }
  std::size_t active_case() const noexcept { return active_; }
  /// Identify mode: every case's score, the exponentially forgotten log-likelihood
  /// (Score::forgotten) or its CUSUM lead over the active case (Score::cusum; the active case's is 0).
  const std::array<double, N>& likelihood_scores() const noexcept { return scores_; }
  const std::array<double, N>& last_log_likelihoods() const noexcept { return loglik_; }
  std::uint64_t switches() const noexcept { return switches_; }

  /// Scheduled switch to contact case j with the state transfer of §8. No allocation.
  Status switch_to(std::size_t j) noexcept {
    if (status_ != Status::ok) return Status::not_initialized;
    if (j >= N) return Status::invalid_argument;
    if (j == active_) return Status::ok;
    detail::visit_index<N>(active_, [&](auto I) {
      detail::visit_index<N>(j, [&](auto J) {
        constexpr std::size_t from = decltype(I)::value, to = decltype(J)::value;
        if constexpr (from != to)
          std::get<to>(est_).core().transfer_from(std::get<from>(est_).core(), std::get<to * N + from>(transfers_));
      });
    });
    active_ = j;
    ++switches_;
    return Status::ok;
  }

  template <class DP>
  Status step(const Measurement& y, const Eigen::MatrixBase<DP>& pressures, ImuMask mask = ImuMask{}) noexcept {
    static_assert(p > 0, "proprio: actuation given to a model without pressure chambers (Model::p == 0): call step(y) or step(y, mask)");
    return step_impl(y, pressures, mask);
  }
  Status step(const Measurement& y, ImuMask mask = ImuMask{}) noexcept {
    static_assert(p == 0, "proprio: this model has pressure chambers (Model::p > 0): pass the pressures, step(y, p, mask)");
    return step_impl(y, Vec<p>{}, mask);
  }

  template <std::size_t I>
  auto& estimator() noexcept { return std::get<I>(est_); }
  template <std::size_t I>
  const auto& estimator() const noexcept { return std::get<I>(est_); }

  /// f(estimator) on the active case's estimator.
  template <class F>
  void visit_active(F&& f) noexcept {
    detail::visit_index<N>(active_, [&](auto I) { f(std::get<decltype(I)::value>(est_)); });
  }

  /// Output-node displacements of the active case (all cases share the output nodes).
  const Vec<times(3, First::outputs)>& node_displacements() noexcept {
    static_assert(((Estimators::outputs == First::outputs) && ...), "proprio: cases have different output nodes");
    const Vec<times(3, First::outputs)>* out = nullptr;
    visit_active([&](auto& e) { out = &e.node_displacements(); });
    return *out;
  }
  /// Contact force of the active case (all cases have q components).
  Vec<First::q> force() const noexcept {
    static_assert(((Estimators::q == First::q) && ...), "proprio: cases have different force sizes; use estimator<I>()");
    Vec<First::q> f;
    detail::visit_index<N>(active_, [&](auto I) { f = std::get<decltype(I)::value>(est_).force(); });
    return f;
  }

 private:
  template <std::size_t... K>
  void fill_transfers(std::index_sequence<K...>) {
    ((std::get<K>(transfers_) = Cases::template transfer<K / N, K % N>()), ...);
  }

  template <class E, class DP>
  static Status step_one(E& e, const Measurement& y, const Eigen::MatrixBase<DP>& pr, ImuMask mask) noexcept {
    if constexpr (p > 0) return e.step(y, pr, mask);
    else return e.step(y, mask);
  }

  template <class DP>
  Status step_impl(const Measurement& y, const Eigen::MatrixBase<DP>& pr, ImuMask mask) noexcept {
    if (status_ != Status::ok) return Status::not_initialized;
    if (opt_.mode == Mode::scheduled) {
      Status st = Status::not_initialized;
      detail::visit_index<N>(active_, [&](auto I) { st = step_one(std::get<decltype(I)::value>(est_), y, pr, mask); });
      return st;
    }
    // identify: the whole bank sees the sample
    std::array<Status, N> st{};
    std::size_t k = 0;
    std::apply([&](auto&... e) { ((st[k] = step_one(e, y, pr, mask), loglik_[k] = e.last_log_likelihood(), ++k), ...); }, est_);
    if (!advanced(st[active_])) return st[active_];
    std::size_t best = active_;
    const bool active_scored = st[active_] != Status::predict_only;
    for (std::size_t i = 0; i < N; ++i) {
      if (advanced(st[i]) && st[i] != Status::predict_only) {
        if (opt_.score == Score::forgotten) scores_[i] = opt_.forgetting * scores_[i] + loglik_[i];
        else if (active_scored) scores_[i] = std::max(0.0, scores_[i] + loglik_[i] - loglik_[active_]);
      }
      if (scores_[i] > scores_[best]) best = i;
    }
    if (best != active_ && scores_[best] - scores_[active_] > opt_.hysteresis) {
      pending_ = (pending_case_ == best) ? pending_ + 1 : 1;
      pending_case_ = best;
      if (pending_ >= opt_.dwell) {
        active_ = best;  // every case is already tracking its own hypothesis: no transfer needed
        ++switches_;
        pending_ = 0;
        if (opt_.score == Score::cusum) scores_.fill(0.0);  // leads are against the active case
      }
    } else {
      pending_ = 0;
    }
    return st[active_];
  }

  std::tuple<Estimators...> est_;
  Transfers transfers_;
  SwitchingOptions opt_;
  Status status_ = Status::not_initialized;
  std::size_t active_ = 0, pending_case_ = 0;
  int pending_ = 0;
  std::uint64_t switches_ = 0;
  std::array<double, N> scores_{}, loglik_{};
};

}  // namespace proprio
