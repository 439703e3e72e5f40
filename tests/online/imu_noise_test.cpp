// The IMU front end's errors as covariances (imu_noise.hpp, MATH.md §6): against the attitude
// filter itself and the plate tracker's rows.
#include "proprio/imu_noise.hpp"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <random>

using namespace proprio;

namespace {
/// Raw sample of an IMU at rest (world from body = identity) reading body rate w.
RawImuSample at_rest(const Eigen::Vector3d& w) {
  RawImuSample s;
  s.accel = Eigen::Vector3d(0, 0, 9.80665);  // specific force at rest: +g up
  s.gyro = w;
  return s;
}
}  // namespace

// The attitude filter's error covariance is what the filter does: a filter at rest fed white gyro
// and accelerometer noise has that tilt variance, a constant gyro bias leaves that tilt offset.
TEST(ImuNoise, AttitudeErrorCovarianceIsTheFiltersError) {
  ImuNoiseFigures n{3e-3, 0.05, 0.0};
  ImuFilterOptions o;
  o.tilt_gain = 20.0;  // a short correlation time (50 samples), so that 200,000 samples average well
  const double dt = 1e-3;
  Eigen::Matrix3d S;
  ASSERT_EQ(attitude_error_covariance(n, o, dt, 10.0, S), Status::ok);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n01;
  ImuAttitudeFilter f;
  ASSERT_EQ(f.init(Eigen::Quaterniond::Identity(), o), Status::ok);
  double tilt2 = 0.0;
  const int steps = 200000, skip = 1000;
  for (int k = 0; k < steps; ++k) {
    RawImuSample s = at_rest(Eigen::Vector3d::Zero());
    for (int c = 0; c < 3; ++c) s.gyro(c) += n.gyro_sigma * n01(rng), s.accel(c) += n.accel_sigma * n01(rng);
    ASSERT_EQ(f.update(s, dt), Status::ok);
    const Eigen::Vector3d theta = ImuPlateTracker::rotation_vector(f.orientation());
    if (k >= skip) tilt2 += theta.head<2>().squaredNorm() / 2.0;  // up = z: x, y are the tilt axes
  }
  EXPECT_NEAR(tilt2 / (steps - skip), S(0, 0), 0.1 * S(0, 0));
  EXPECT_NEAR(S(0, 0), S(1, 1), 1e-15);
  EXPECT_NEAR(S(2, 2), 0.5 * n.gyro_sigma * n.gyro_sigma * dt * 10.0, 1e-15);  // heading: the gyro's walk, no bias
  // a bias alone: the tilt settles at (1 - c) b / tilt_gain
  ImuNoiseFigures biased{0.0, 0.0, 1e-3};
  ASSERT_EQ(attitude_error_covariance(biased, o, dt, 10.0, S), Status::ok);
  ASSERT_EQ(f.init(Eigen::Quaterniond::Identity(), o), Status::ok);
  for (int k = 0; k < 5000; ++k) {
    RawImuSample s = at_rest(Eigen::Vector3d(1e-3, 0.0, 0.0));
    ASSERT_EQ(f.update(s, dt), Status::ok);
  }
  EXPECT_NEAR(ImuPlateTracker::rotation_vector(f.orientation()).x(), std::sqrt(S(0, 0)), 1e-3 * std::sqrt(S(0, 0)));
  EXPECT_NEAR(S(2, 2), 1e-6 * 100.0 / 3.0, 1e-15);  // heading: b^2 T^2 / 3
  // bad input: a status, the output untouched
  const Eigen::Matrix3d before = S;
  EXPECT_EQ(attitude_error_covariance({-1.0, 0.0, 0.0}, o, dt, 10.0, S), Status::invalid_argument);
  EXPECT_EQ(attitude_error_covariance(n, o, 0.0, 10.0, S), Status::invalid_argument);
  EXPECT_EQ(attitude_error_covariance(n, o, dt, std::nan(""), S), Status::invalid_argument);
  o.tilt_gain = 2000.0;  // c = tilt_gain dt >= 1: the discrete filter overshoots
  EXPECT_EQ(attitude_error_covariance(n, o, dt, 10.0, S), Status::invalid_argument);
  EXPECT_EQ(S, before);
}

// The rows of a plate carry A theta: their covariance is A sigma A^T on range(A), and positive
// definite off it, where neither the rows nor the model put anything.
TEST(ImuNoise, PlateRowsCovarianceIsTheRotationsImage) {
  const ImuPlate plate{Eigen::Vector3d(0.01, 0.0, 0.002), Eigen::Vector3d(0.0, 0.012, -0.001)};
  Eigen::Matrix3d sigma;
  sigma << 4e-6, 1e-6, 0.0, 1e-6, 3e-6, 0.0, 0.0, 0.0, 9e-6;
  Eigen::Matrix<double, 6, 6> C;
  ASSERT_EQ(plate_rows_covariance(plate, sigma, C), Status::ok);
  // a tracker's rows for a rotation theta are A theta
  Eigen::Matrix<double, 6, 3> A;
  for (int e = 0; e < 3; ++e) {
    ImuPlateTracker t;
    const double eps = 1e-7;
    ASSERT_EQ(t.init(plate, Eigen::Quaterniond::Identity(), Eigen::Quaterniond(Eigen::AngleAxisd(eps, Eigen::Vector3d::Unit(e)))), Status::ok);
    ImuMeasurement m;
    t.measurement(Eigen::Vector3d::Zero(), m);
    A.col(e) = m.displacement / eps;
  }
  const Eigen::Matrix<double, 6, 6> in_range = A * sigma * A.transpose();
  const Eigen::Matrix<double, 6, 6> P = A * (A.transpose() * A).llt().solve(A.transpose());
  EXPECT_LT((P * C * P - in_range).norm(), 1e-6 * in_range.norm());
  EXPECT_LT((P * C * (Eigen::Matrix<double, 6, 6>::Identity() - P)).norm(), 1e-6 * in_range.norm());
  EXPECT_EQ((Eigen::LLT<Eigen::Matrix<double, 6, 6>>(C).info()), Eigen::Success);
  const Eigen::Matrix<double, 6, 6> before = C;
  const ImuPlate parallel{plate.p_ij, 2.0 * plate.p_ij};
  EXPECT_EQ(plate_rows_covariance(parallel, sigma, C), Status::invalid_argument);
  Eigen::Matrix3d asym = sigma;
  asym(0, 1) = 0.0;
  EXPECT_EQ(plate_rows_covariance(plate, asym, C), Status::invalid_argument);
  EXPECT_EQ(C, before);
}
