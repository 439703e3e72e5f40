// The banks' steps and switches allocate nothing (alloc_guard.hpp): SwitchingEstimator,
// MovingContactEstimator (fixed and run-time sizes) and the IMU plate tracker. The strategies:
// alloc_test.cpp.
#include "alloc_guard.hpp"
#include "models/chain.hpp"
#include "models/synthetic.hpp"  // random_matrix()

TEST(AllocationInBanks, CountersWork) { expect_counters_work(); }

TEST(AllocationInBanks, SwitchingStepsAndSwitches) {
  using CN = NoiseFor<Chain0, ChainImus<Chain0>>;
  using E0 = Estimator<Chain0, ChainImus<Chain0>, CN, strategies::AugmentedKalman>;
  using E1 = Estimator<Chain1, ChainImus<Chain1>, CN, strategies::AugmentedKalman>;
  using E2 = Estimator<Chain2, ChainImus<Chain2>, CN, strategies::AugmentedKalman>;
  const CN n = diagonal_noise<CN>(1e-6, 1e-12, 1.0);
  SwitchingEstimator<ChainCases, E0, E1, E2> sched{E0{n}, E1{n}, E2{n}};
  SwitchingOptions o;
  o.mode = SwitchingOptions::Mode::identify;
  SwitchingEstimator<ChainCases, E0, E1, E2> ident(E0{n}, E1{n}, E2{n}, o);
  const Vec<24> y = random_matrix(24, 1, 8) * 1e-4;
  const long k = allocations_in([&] {
    for (int i = 0; i < 300; ++i) {
      sched.step(y);
      sched.switch_to(static_cast<std::size_t>(i % 3));
      sched.node_displacements();
      ident.step(y, ImuMask::only_missing(i % 2));
      ident.step(y);
    }
  });
  EXPECT_EQ(k, 0);
  EXPECT_EQ(eigen_assert_failures.load(), 0);
  EXPECT_GT(sched.switches(), 0u);
}

TEST(AllocationInBanks, MovingContactStepsSpawnsAndSwitches) {
  using Moving = MovingContactEstimator<ChainMovingCases>;
  using CN = NoiseFor<Chain0, ChainImus<Chain0>>;
  const CN n = diagonal_noise<CN>(1e-6, 1e-14, 1e-8);
  MovingContactOptions o;
  o.challenger_force_sigma = 0.1;
  o.initial_force_variance = 0.25;
  auto est = std::make_unique<Moving>(Moving::NoiseTuple{n, n, n}, o);  // construction may allocate
  ASSERT_EQ(est->status(), Status::ok);
  // the record first (allocates): the load on case 0, then 2, then 1 (exact superposition)
  ChainReducedSuperposition truth;
  std::vector<Vec<24>> ys;
  for (int k = 0; k < 1500; ++k) ys.push_back(truth.step(k < 500 ? 0 : k < 1000 ? 2 : 1, Eigen::Vector3d(0.3, 0.1, -0.25)));
  Vec<24> nan = ys[0];
  nan(3) = std::nan("");
  const long k = allocations_in([&] {
    for (std::size_t i = 0; i < ys.size(); ++i) {
      est->step(ys[i]);
      if (i % 100 == 7) est->step(nan);
      if (i % 100 == 9) est->step(ys[i], ImuMask::only_missing(0));
      est->node_displacements();
      est->force();
    }
  });
  EXPECT_EQ(k, 0);
  EXPECT_EQ(eigen_assert_failures.load(), 0);
  EXPECT_GE(est->switches(), 2u);
}

TEST(AllocationInBanks, DynamicMovingContactStepsSpawnsAndSwitches) {
  using CN = NoiseFor<Chain0, ChainImus<Chain0>>;
  const CN n = diagonal_noise<CN>(1e-6, 1e-14, 1e-8);
  const DynamicNoise dn = DynamicNoise::make(n.R(), n.Qz(), n.Cf());
  MovingContactOptions o;
  o.challenger_force_sigma = 0.1;
  o.initial_force_variance = 0.25;
  DynamicMovingContactEstimator<> est({{to_dynamic(model_data<Chain0>()), to_dynamic(sensor_data<ChainImus<Chain0>>()), dn, {}},
                                       {to_dynamic(model_data<Chain1>()), to_dynamic(sensor_data<ChainImus<Chain1>>()), dn, {}},
                                       {to_dynamic(model_data<Chain2>()), to_dynamic(sensor_data<ChainImus<Chain2>>()), dn, {}}},
                                      o);  // construction may allocate
  ASSERT_EQ(est.status(), Status::ok);
  ChainReducedSuperposition truth;
  std::vector<Eigen::VectorXd> ys;
  for (int k = 0; k < 1500; ++k) ys.emplace_back(truth.step(k < 500 ? 0 : k < 1000 ? 2 : 1, Eigen::Vector3d(0.3, 0.1, -0.25)));
  Eigen::VectorXd nan = ys[0], xi = Eigen::VectorXd::Zero(9);
  nan(3) = std::nan("");
  const long k = allocations_in([&] {
    for (std::size_t i = 0; i < ys.size(); ++i) {
      est.step(ys[i]);
      if (i % 100 == 7) est.step(nan);
      if (i % 100 == 9) est.step(ys[i], ImuMask::only_missing(0));
      est.case_shape(i % 3, xi);
    }
  });
  EXPECT_EQ(k, 0);
  EXPECT_EQ(eigen_assert_failures.load(), 0);
  EXPECT_GE(est.switches(), 2u);
}

TEST(AllocationInBanks, ImuTracker) {
  ImuPlateTracker t;
  ASSERT_EQ(t.init(ImuPlate{Eigen::Vector3d(0.01, 0, 0), Eigen::Vector3d(0, 0.01, 0)}, Eigen::Quaterniond::Identity()), Status::ok);
  ImuMeasurement m;
  RawImuSample s;
  s.accel = Eigen::Vector3d(0.1, 0.0, 9.8);
  s.gyro = Eigen::Vector3d(0.1, -0.2, 0.05);
  const long k = allocations_in([&] {
    for (int i = 0; i < 1000; ++i) t.update(s, 1e-3, m);
  });
  EXPECT_EQ(k, 0);
}
