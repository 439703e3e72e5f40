// proprio online side: the same strategies with Eigen::Dynamic sizes, for prototyping with a
// model known only at run time and as the benchmark baseline. The matrices are given at
// construction (loading a reduction file is the offline side's job); construction allocates,
// a step never does: every workspace is sized in init and products write into it with noalias.
//
//   proprio::DynamicEstimator<proprio::strategies::AugmentedKalman> est(model, sensors, noise);
//   Status s = est.step(y, pressures, mask);   // sizes checked at run time (size_mismatch)
#pragma once

#include <Eigen/Core>

#include "proprio/estimator.hpp"
#include "proprio/model.hpp"
#include "proprio/noise.hpp"
#include "proprio/sensors.hpp"
#include "proprio/status.hpp"

namespace proprio {

template <class Strategy>
class DynamicEstimator {
  static_assert(check_strategy<Strategy>(), "proprio: invalid strategy");

 public:
  static constexpr int D = Eigen::Dynamic;
  using Core = typename Strategy::template core<D, D, D, D, D, D>;
  using Options = typename Strategy::Options;

  DynamicEstimator(const DynamicModel& model, const DynamicSensors& sensors, const DynamicNoise& noise,
                   const Options& options = Options{}) {
    if (!Strategy::supports_actuation && model.Ap.cols() > 0) {
      status_ = Status::invalid_argument;  // StaticLeastSquares needs a model without chambers (§5)
      return;
    }
    status_ = core_.init(model, sensors, noise, options);
  }

  Status status() const noexcept { return status_; }

  Status step(const Eigen::Ref<const Eigen::VectorXd>& y, const Eigen::Ref<const Eigen::VectorXd>& pressures,
              ImuMask mask = ImuMask{}) noexcept {
    return core_.step(y, pressures, mask);
  }
  /// Model without chambers.
  Status step(const Eigen::Ref<const Eigen::VectorXd>& y, ImuMask mask = ImuMask{}) noexcept {
    return core_.step(y, Eigen::Map<const Eigen::VectorXd>(nullptr, 0), mask);
  }

  void reset() noexcept { core_.reset(); }
  decltype(auto) xi() const noexcept { return core_.xi(); }
  decltype(auto) xi_dot() const noexcept { return core_.xi_dot(); }
  decltype(auto) force() const noexcept { return core_.force(); }
  decltype(auto) xi_covariance() const noexcept { return core_.xi_covariance(); }
  decltype(auto) force_covariance() const noexcept { return core_.force_covariance(); }
  const Eigen::VectorXd& node_displacements() noexcept { return core_.node_displacements(); }
  std::uint64_t rejections() const noexcept { return core_.rejections(); }
  double last_log_likelihood() const noexcept { return core_.last_log_likelihood(); }

  Core& core() noexcept { return core_; }
  const Core& core() const noexcept { return core_; }

 private:
  Core core_;
  Status status_ = Status::not_initialized;
};

}  // namespace proprio
