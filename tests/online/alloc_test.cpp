// The estimators' steps allocate nothing (alloc_guard.hpp): every strategy at fixed and at dynamic
// size, on every kind of sample. The banks and the IMU front end: alloc_banks_test.cpp.
#include "alloc_guard.hpp"
#include "models/synthetic.hpp"

namespace {

using Act = Synthetic<6, 3, 2>;
using Pas = Synthetic<6, 3, 0>;

template <class Model, class Strategy>
void check_strategy_allocs() {
  using S = SyntheticImus<Model, 2, true>;
  using N = NoiseFor<Model, S>;
  const N noise = diagonal_noise<N>(1e-4, 1e-8, 10.0);
  Estimator<Model, S, N, Strategy> fixed(noise);
  DynamicEstimator<Strategy> dyn(to_dynamic(model_data<Model>()), to_dynamic(sensor_data<S>()),
                                 DynamicNoise::make(noise.R(), noise.Qz(), noise.Cf()));
  ASSERT_EQ(fixed.status(), Status::ok);
  ASSERT_EQ(dyn.status(), Status::ok);
  const Vec<24> y = random_matrix(24, 1, 4) * 1e-3;
  Vec<24> y_bad = y, y_nan = y;
  y_bad(20) += 10.0;
  y_nan(2) = std::numeric_limits<double>::quiet_NaN();
  const Eigen::VectorXd yd = y, yd_bad = y_bad, yd_nan = y_nan;
  const Vec<Model::p> p = Vec<Model::p>::Constant(0.1);
  const Eigen::VectorXd pd = p;
  long n_fixed, n_dyn;
  if constexpr (Model::p > 0) {
    n_fixed = allocations_in([&] { exercise(fixed, y, y_bad, y_nan, p, 200); });
  } else {
    n_fixed = allocations_in([&] { exercise(fixed, y, y_bad, y_nan, nullptr, 200); });
  }
  n_dyn = allocations_in([&] { exercise(dyn, yd, yd_bad, yd_nan, pd, 200); });
  EXPECT_EQ(n_fixed, 0);
  EXPECT_EQ(n_dyn, 0);
  EXPECT_EQ(eigen_assert_failures.load(), 0);
  EXPECT_GT(fixed.core().steps(), 0u);
}

}  // namespace

TEST(Allocation, CountersWork) { expect_counters_work(); }

TEST(Allocation, AugmentedKalmanSteps) { check_strategy_allocs<Act, strategies::AugmentedKalman>(); }
TEST(Allocation, SteadyStateKalmanSteps) { check_strategy_allocs<Act, strategies::SteadyStateKalman>(); }
TEST(Allocation, StaticLeastSquaresSteps) { check_strategy_allocs<Pas, strategies::StaticLeastSquares>(); }
TEST(Allocation, MomentumObserverSteps) { check_strategy_allocs<Act, strategies::MomentumObserver>(); }
