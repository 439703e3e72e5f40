// proprio online side: Estimator<Model, Sensors, Noise, Strategy>, the object a real-time loop
// owns. All sizes come from the types; the model's matrices are copied into the object at
// construction, so a step touches only the object's own fixed-size storage: no heap, no
// exceptions, no locks.
//
//   using Est = proprio::Estimator<Bar, BarImus, proprio::NoiseFor<Bar, BarImus>,
//                                  proprio::strategies::AugmentedKalman>;
//   Est est(noise);                          // check est.status() == Status::ok once
//   Status s = est.step(y);                  // model without chambers
//   Status s = est.step(y, pressures, mask); // model with chambers
//
// Each template argument is checked at the top with a readable static_assert (model.hpp,
// sensors.hpp, noise.hpp). Include the header of the strategy used
// (proprio/strategies/<name>.hpp), or proprio/proprio.hpp for all of them.
#pragma once

#include <Eigen/Core>

#include <type_traits>

#include "proprio/model.hpp"
#include "proprio/noise.hpp"
#include "proprio/sensors.hpp"
#include "proprio/status.hpp"

namespace proprio {

namespace detail {
template <class S, class = void>
struct is_strategy : std::false_type {};
template <class S>
struct is_strategy<S, std::void_t<typename S::Options, decltype(S::supports_actuation),
                                  typename S::template core<1, 1, 0, 6, 6, 0>>> : std::true_type {};
}  // namespace detail

template <class S>
constexpr bool check_strategy() {
  static_assert(detail::is_strategy<S>::value,
                "proprio: Strategy must be one of proprio::strategies::{StaticLeastSquares, AugmentedKalman, SteadyStateKalman, MomentumObserver}");
  return true;
}

template <class Model, class Sensors, class NoiseT, class Strategy>
class Estimator {
  static_assert(check_model<Model>(), "proprio: invalid model type");
  static_assert(check_sensors<Model, Sensors>(), "proprio: invalid sensor set");
  static_assert(check_noise<Model, Sensors, NoiseT>(), "proprio: invalid noise type");
  static_assert(check_strategy<Strategy>(), "proprio: invalid strategy");
  static_assert(Strategy::supports_actuation || detail::p_of<Model>() == 0,
                "proprio: StaticLeastSquares is quasi-static without actuation (MATH.md §5) but this model has pressure chambers (Model::p > 0); use AugmentedKalman or SteadyStateKalman");

 public:
  using model = Model;
  using sensors = Sensors;
  using noise_type = NoiseT;
  using strategy = Strategy;
  using Options = typename Strategy::Options;
  static constexpr int r = Model::r, q = Model::q, p = Model::p, outputs = Model::outputs;
  static constexpr int ny = measurement_rows_v<Sensors>;
  using Core = typename Strategy::template core<Model::r, Model::q, Model::p, 6 * Sensors::imus, ny, Model::outputs,
                                                transition_of<Model>()>;
  using Measurement = Vec<ny>;
  using Pressures = Vec<Model::p>;

  /// Construction: copies the model and sensor matrices, validates the noise, precomputes gains.
  /// Never throws on bad values: check status().
  explicit Estimator(const NoiseT& noise, const Options& options = Options{});

  Status status() const noexcept { return status_; }

  /// One sample of a model with pressure chambers.
  template <class DP>
  Status step(const Measurement& y, const Eigen::MatrixBase<DP>& pressures, ImuMask mask = ImuMask{}) noexcept {
    static_assert(Model::p > 0,
                  "proprio: actuation given to a model without pressure chambers (Model::p == 0): call step(y) or step(y, mask)");
    static_assert(DP::SizeAtCompileTime == Model::p || DP::SizeAtCompileTime == Eigen::Dynamic,
                  "proprio: size mismatch: pressures must have Model::p entries");
    return update(y, pressures, mask);
  }

  /// One sample of a model without actuation (a template only so that an explicit instantiation
  /// of a model with chambers does not instantiate it).
  template <int = 0>
  Status step(const Measurement& y, ImuMask mask = ImuMask{}) noexcept {
    static_assert(Model::p == 0,
                  "proprio: this model has pressure chambers (Model::p > 0): pass the pressures, step(y, p, mask)");
    return update(y, Pressures{}, mask);
  }

  void reset() noexcept { core_.reset(); }

  decltype(auto) xi() const noexcept { return core_.xi(); }
  decltype(auto) xi_dot() const noexcept { return core_.xi_dot(); }
  decltype(auto) force() const noexcept { return core_.force(); }
  decltype(auto) xi_covariance() const noexcept { return core_.xi_covariance(); }
  decltype(auto) force_covariance() const noexcept { return core_.force_covariance(); }
  /// Output-node displacements U_1 xi (3 per output node of the model).
  const Vec<times(3, Model::outputs)>& node_displacements() noexcept;
  std::uint64_t rejections() const noexcept { return core_.rejections(); }
  double last_log_likelihood() const noexcept { return core_.last_log_likelihood(); }

  Core& core() noexcept { return core_; }
  const Core& core() const noexcept { return core_; }

 private:
  /// The step itself, for both forms above: the member an explicit instantiation of the
  /// estimator (`template class Estimator<...>;`, the generated estimators library) compiles, so
  /// that a translation unit seeing the matching `extern template` compiles none of the filter.
  Status update(const Measurement& y, const Pressures& pressures, ImuMask mask) noexcept;

  Core core_;
  Status status_ = Status::not_initialized;
};

// Defined outside the class, so not inline: a translation unit that sees an `extern template
// class Estimator<...>;` (a generated estimators header) leaves them to the library that
// instantiates them.
template <class Model, class Sensors, class NoiseT, class Strategy>
Estimator<Model, Sensors, NoiseT, Strategy>::Estimator(const NoiseT& noise, const Options& options) {
  status_ = core_.init(model_data<Model>(), sensor_data<Sensors>(), noise, options);
}

template <class Model, class Sensors, class NoiseT, class Strategy>
Status Estimator<Model, Sensors, NoiseT, Strategy>::update(const Measurement& y, const Pressures& pressures,
                                                           ImuMask mask) noexcept {
  return core_.step(y, pressures, mask);
}

template <class Model, class Sensors, class NoiseT, class Strategy>
const Vec<times(3, Model::outputs)>& Estimator<Model, Sensors, NoiseT, Strategy>::node_displacements() noexcept {
  return core_.node_displacements();
}

}  // namespace proprio
