// The fixed-size and the dynamic-size paths agree to 1e-12 on the same data, every strategy.
#include <gtest/gtest.h>

#include "helpers.hpp"
#include "models/synthetic.hpp"
#include "proprio/dynamic.hpp"
#include "proprio/strategies/augmented_kalman.hpp"
#include "proprio/strategies/momentum_observer.hpp"
#include "proprio/strategies/static_least_squares.hpp"
#include "proprio/strategies/steady_state_kalman.hpp"

using namespace proprio;
using namespace proprio_test;

namespace {
using Act = Synthetic<6, 3, 2>;
using Pas = Synthetic<6, 3, 0>;

/// jump_at >= 0: the truth's state jumps there (the Kalman filters' gate rejects, then forces an
/// update: AugmentedKalman inflates P^- by the innovation statistic, which must then round alike)
template <class Model, class Strategy>
void compare(double tol, int jump_at = -1) {
  using S = SyntheticImus<Model, 2, true>;
  using N = NoiseFor<Model, S>;
  const N noise = diagonal_noise<N>(1e-4, 1e-8, 10.0);
  Estimator<Model, S, N, Strategy> fixed(noise);
  DynamicEstimator<Strategy> dyn(to_dynamic(model_data<Model>()), to_dynamic(sensor_data<S>()),
                                 DynamicNoise::make(noise.R(), noise.Qz(), noise.Cf()));
  ASSERT_EQ(fixed.status(), Status::ok);
  ASSERT_EQ(dyn.status(), Status::ok);
  ReducedTruth<Model, S> truth;
  truth.sigma = 1e-4;
  double worst = 0.0;
  for (int k = 0; k < 2000; ++k) {
    Vec<Model::p> p;
    for (int i = 0; i < Model::p; ++i) p(i) = std::sin(0.01 * k + i);
    if (k == jump_at) truth.Z *= -1.0;
    truth.step(Vec<3>(1.0, -0.5, 0.25), p);
    const Vec<24> y = truth.measure();
    const ImuMask mask = (k % 97 == 5) ? ImuMask::only_missing(k % 2) : ImuMask{};
    Status a, b;
    if constexpr (Model::p > 0) {
      a = fixed.step(y, p, mask);
    } else {
      a = fixed.step(y, mask);
    }
    b = dyn.step(y, Eigen::VectorXd(p), mask);
    ASSERT_EQ(a, b) << "step " << k;
    const double scale = std::max(1.0, Eigen::VectorXd(fixed.force()).norm());
    worst = std::max(worst, (Eigen::VectorXd(fixed.force()) - Eigen::VectorXd(dyn.force())).norm() / scale);
    worst = std::max(worst, (Eigen::VectorXd(fixed.xi()) - Eigen::VectorXd(dyn.xi())).norm() /
                                std::max(1e-300, Eigen::VectorXd(fixed.xi()).norm()));
  }
  EXPECT_LT(worst, tol);
  EXPECT_LT((Eigen::MatrixXd(fixed.force_covariance()) - Eigen::MatrixXd(dyn.force_covariance())).norm(),
            tol * std::max(1e-300, Eigen::MatrixXd(fixed.force_covariance()).norm()) + 1e-300);
}
}  // namespace

TEST(FixedVsDynamic, AugmentedKalman) { compare<Act, strategies::AugmentedKalman>(1e-12); }
TEST(FixedVsDynamic, SteadyStateKalman) { compare<Act, strategies::SteadyStateKalman>(1e-12); }
TEST(FixedVsDynamic, StaticLeastSquares) { compare<Pas, strategies::StaticLeastSquares>(1e-12); }
TEST(FixedVsDynamic, MomentumObserver) { compare<Act, strategies::MomentumObserver>(1e-12); }
TEST(FixedVsDynamic, AugmentedKalmanAcrossAJump) { compare<Act, strategies::AugmentedKalman>(1e-12, 1000); }
TEST(FixedVsDynamic, SteadyStateKalmanAcrossAJump) { compare<Act, strategies::SteadyStateKalman>(1e-12, 1000); }
