// Soak of AugmentedKalman steps with noise (r = 6, q = 3, two IMUs with rates, two chambers):
// the covariance stays symmetric positive definite and the estimate bounded.
#pragma once

#include <gtest/gtest.h>

#include <cmath>

#include "helpers.hpp"
#include "models/synthetic.hpp"
#include "proprio/estimator.hpp"
#include "proprio/strategies/augmented_kalman.hpp"

namespace proprio_test {

inline void run_soak(long steps, long checks) {
  using namespace proprio;
  using M = Synthetic<6, 3, 2>;
  using S = SyntheticImus<M, 2, true>;
  using N = NoiseFor<M, S>;
  Estimator<M, S, N, strategies::AugmentedKalman> kf(diagonal_noise<N>(1e-4, 1e-8, 10.0));
  ASSERT_EQ(kf.status(), Status::ok);
  ReducedTruth<M, S> truth;
  truth.sigma = 1e-4;
  std::mt19937 gen(3);
  std::normal_distribution<double> n(0.0, 1.0);
  Vec<3> f = Vec<3>::Zero();
  double worst_error = 0.0, truth_ms = 0.0;
  long failures = 0, checked = 0;
  for (long k = 0; k < steps; ++k) {
    if (k % 5000 == 0) f = Vec<3>(n(gen), n(gen), n(gen));  // piecewise-constant contact force
    const Vec<2> p(std::sin(1e-3 * k), std::cos(7e-4 * k));
    truth.step(f, p);
    const ImuMask mask = (k % 1009 == 0) ? ImuMask::only_missing(static_cast<int>(k / 1009) % 2) : ImuMask{};
    const Status st = kf.step(truth.measure(), p, mask);
    if (!advanced(st)) ++failures;
    if ((k + 1) % (steps / checks) == 0) {
      const Eigen::MatrixXd P = kf.core().covariance();
      ASSERT_TRUE(is_spd(P)) << "covariance lost definiteness at step " << k;
      ASSERT_TRUE(kf.core().state().allFinite());
      // Absolute error against the run's RMS shape (below): relative to the instantaneous |xi|,
      // a check that lands where the shape passes near zero says nothing about boundedness (the
      // 10^7-step run's worst instantaneous relative error was 5.4 %, at such a point).
      worst_error = std::max(worst_error, (kf.xi() - truth.xi()).norm());
      truth_ms += truth.xi().squaredNorm();
      ++checked;
    }
  }
  EXPECT_EQ(failures, 0);
  const double truth_rms = std::sqrt(truth_ms / static_cast<double>(std::max(1L, checked)));
  EXPECT_LT(worst_error, 0.02 * truth_rms) << "worst |xi^ - xi| " << worst_error << ", RMS |xi| " << truth_rms;
}

}  // namespace proprio_test
