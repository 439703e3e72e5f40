// The estimators library of proprio_generate(... INSTANTIATE ...): this translation unit sees the
// generated `extern template` declarations (estimators.hpp), so it compiles none of the
// estimators it runs; they come from the library's estimators.cpp. The results are those of the
// header-only dynamic-size estimator on the same matrices (the fixed and dynamic paths round
// alike), and estimators_library_is_linked_not_compiled checks the object file itself.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "proprio/dynamic.hpp"
#include "proprio/robots/tiny/estimators.hpp"
#include "proprio/strategies/augmented_kalman.hpp"
#include "proprio/strategies/static_least_squares.hpp"
#include "proprio/strategies/steady_state_kalman.hpp"

namespace {

namespace tiny = proprio::robots::tiny;

template <class M, class S>
proprio::NoiseFor<M, S> default_noise() {
  return proprio::NoiseFor<M, S>::make(S::default_R_diagonal().asDiagonal(), S::default_Qz_diagonal().asDiagonal(),
                                        S::default_Cf_diagonal().asDiagonal());
}

template <class Fixed, class Strategy, class M, class S>
void expect_same_as_dynamic() {
  const auto noise = default_noise<M, S>();
  Fixed fixed(noise);
  ASSERT_EQ(fixed.status(), proprio::Status::ok);
  const proprio::DynamicNoise dn = proprio::DynamicNoise::make(noise.R(), noise.Qz(), noise.Cf());
  proprio::DynamicEstimator<Strategy> dynamic(proprio::to_dynamic(proprio::model_data<M>()),
                                              proprio::to_dynamic(proprio::sensor_data<S>()), dn);
  ASSERT_EQ(dynamic.status(), proprio::Status::ok);
  // a static load seen through the full model's static response, ramped in and slowly varying
  typename Fixed::Measurement y = Fixed::Measurement::Zero();
  double largest = 0.0;
  int ok = 0;
  for (int k = 0; k < 300; ++k) {
    const double ramp = std::min(1.0, k / 100.0);
    const Eigen::Vector3d f = ramp * Eigen::Vector3d(0.2 * std::sin(0.01 * k), -0.1, 0.3 * std::cos(0.02 * k));
    y.tail(6 * S::imus) = S::static_response() * f;
    const proprio::Status a = fixed.step(y), b = dynamic.step(y);
    ASSERT_EQ(a, b) << "sample " << k;  // the same decisions (update, gate) as the same numbers
    ASSERT_TRUE(a == proprio::Status::ok || a == proprio::Status::outlier_rejected) << "sample " << k;
    ok += a == proprio::Status::ok;
    largest = std::max(largest, fixed.force().norm());
    ASSERT_LE((fixed.force() - dynamic.force()).norm(), 1e-9 * (1.0 + dynamic.force().norm())) << "sample " << k;
    ASSERT_LE((fixed.xi() - dynamic.xi()).norm(), 1e-9 * (1.0 + dynamic.xi().norm())) << "sample " << k;
  }
  EXPECT_GT(ok, 100);        // updates happened (the gate rejects part of the ramp: the same samples in both)
  EXPECT_GT(largest, 1e-3);  // the load was seen
}

TEST(EstimatorsLibrary, AugmentedKalmanFromTheLibraryRunsAsTheHeaderOnlyOne) {
  expect_same_as_dynamic<tiny::tip_augmented_kalman, proprio::strategies::AugmentedKalman, tiny::tip, tiny::tip_sensors>();
}

TEST(EstimatorsLibrary, SteadyStateKalmanFromTheLibraryRunsAsTheHeaderOnlyOne) {
  expect_same_as_dynamic<tiny::mid_steady_state_kalman, proprio::strategies::SteadyStateKalman, tiny::mid, tiny::mid_sensors>();
}

TEST(EstimatorsLibrary, StaticLeastSquaresForEveryCase) {
  expect_same_as_dynamic<tiny::mid_static_least_squares, proprio::strategies::StaticLeastSquares, tiny::mid, tiny::mid_sensors>();
  expect_same_as_dynamic<tiny::tip_static_least_squares, proprio::strategies::StaticLeastSquares, tiny::tip, tiny::tip_sensors>();
}

}  // namespace
