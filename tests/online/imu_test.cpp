// Raw IMU -> relative plate measurements (MATH.md §6): tilt from gravity fused with the gyro,
// the relative displacement (dR - I) p and rate w x dR p, and the rotation it cannot see.
#include <gtest/gtest.h>

#include <cmath>

#include "proprio/imu.hpp"
#include "proprio/sensors.hpp"

using namespace proprio;

namespace {
/// Raw sample of an IMU with orientation q (world from body) rotating at body rate w.
RawImuSample sample(const Eigen::Quaterniond& q, const Eigen::Vector3d& w) {
  RawImuSample s;
  s.accel = q.conjugate() * Eigen::Vector3d(0, 0, 9.80665);  // specific force at rest: +g up
  s.gyro = w;
  return s;
}
double angle_between(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return Eigen::AngleAxisd(a.conjugate() * b).angle();
}
}  // namespace

TEST(Imu, InitialTiltFromGravity) {
  const Eigen::Quaterniond q(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 0.5, 0).normalized()));
  ImuAttitudeFilter f;
  ASSERT_EQ(f.init_from_accel(sample(q, Eigen::Vector3d::Zero()).accel), Status::ok);
  // tilt agrees: the estimated up direction in the body frame is the true one
  const Eigen::Vector3d up_true = q.conjugate() * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d up_est = f.orientation().conjugate() * Eigen::Vector3d::UnitZ();
  EXPECT_LT((up_true - up_est).norm(), 1e-12);
  EXPECT_EQ(f.init_from_accel(Eigen::Vector3d::Zero()), Status::invalid_argument);
}

TEST(Imu, TracksRotationAndCorrectsTiltError) {
  ImuAttitudeFilter f;
  // start 0.2 rad off in tilt: the accelerometer must pull it back
  const Eigen::Quaterniond wrong(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitX()));
  ASSERT_EQ(f.init(wrong), Status::ok);
  Eigen::Quaterniond truth = Eigen::Quaterniond::Identity();
  const Eigen::Vector3d w(0.0, 0.3, 0.0);  // slow bend about body y
  const double dt = 1e-3;
  for (int k = 0; k < 5000; ++k) {
    truth = truth * Eigen::Quaterniond(Eigen::AngleAxisd(w.norm() * dt, w.normalized()));
    ASSERT_EQ(f.update(sample(truth, w), dt), Status::ok);
  }
  EXPECT_LT(angle_between(f.orientation(), truth), 1e-3);
}

TEST(Imu, CannotSeeRotationAboutGravity) {
  // A heading (yaw) error is invisible to the accelerometer: it stays, while a tilt error of the
  // same size decays. This is the documented blind direction of the helper.
  const double dt = 1e-3;
  ImuAttitudeFilter yaw, tilt;
  ASSERT_EQ(yaw.init(Eigen::Quaterniond(Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitZ()))), Status::ok);
  ASSERT_EQ(tilt.init(Eigen::Quaterniond(Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitY()))), Status::ok);
  for (int k = 0; k < 5000; ++k) {
    yaw.update(sample(Eigen::Quaterniond::Identity(), Eigen::Vector3d::Zero()), dt);
    tilt.update(sample(Eigen::Quaterniond::Identity(), Eigen::Vector3d::Zero()), dt);
  }
  EXPECT_NEAR(angle_between(yaw.orientation(), Eigen::Quaterniond::Identity()), 0.1, 1e-9);
  EXPECT_LT(angle_between(tilt.orientation(), Eigen::Quaterniond::Identity()), 1e-3);
}

TEST(Imu, RelativeDisplacementAndRateOfThePlate) {
  const ImuPlate plate{Eigen::Vector3d(0.01, 0.0, 0.002), Eigen::Vector3d(0.0, 0.012, -0.001)};
  const Eigen::Quaterniond q0(Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitX()));
  ImuPlateTracker t;
  ASSERT_EQ(t.init(plate, q0), Status::ok);
  const Eigen::Vector3d w(0.4, -0.2, 0.1);
  Eigen::Quaterniond truth = q0;
  ImuMeasurement m;
  const double dt = 1e-3;
  for (int k = 0; k < 200; ++k) {
    truth = truth * Eigen::Quaterniond(Eigen::AngleAxisd(w.norm() * dt, w.normalized()));
    ASSERT_EQ(t.update(sample(truth, w), dt, m), Status::ok);
  }
  ASSERT_TRUE(m.valid);
  const Eigen::Matrix3d dR = (truth * q0.conjugate()).toRotationMatrix();
  Eigen::Matrix<double, 6, 1> d;
  d << (dR - Eigen::Matrix3d::Identity()) * plate.p_ij, (dR - Eigen::Matrix3d::Identity()) * plate.p_jk;
  EXPECT_LT((m.displacement - d).norm(), 1e-6 * d.norm());
  const Eigen::Vector3d ww = truth * w;
  Eigen::Matrix<double, 6, 1> v;
  v << ww.cross(dR * plate.p_ij), ww.cross(dR * plate.p_jk);
  EXPECT_LT((m.velocity - v).norm(), 1e-6 * v.norm());
  // NaN sample: rejected, marked invalid, orientation unchanged
  const Eigen::Quaterniond before = t.filter().orientation();
  RawImuSample bad = sample(truth, w);
  bad.gyro(1) = std::nan("");
  EXPECT_EQ(t.update(bad, dt, m), Status::rejected_nan);
  EXPECT_FALSE(m.valid);
  EXPECT_EQ(before.coeffs(), t.filter().orientation().coeffs());
  // packing: an invalid IMU becomes a mask bit and zero rows
  std::array<ImuMeasurement, 2> both{m, m};
  both[0].valid = true;
  Eigen::Matrix<double, 24, 1> y;
  const ImuMask mask = pack_measurements(both, true, y);
  EXPECT_TRUE(mask.is_missing(1));
  EXPECT_FALSE(mask.is_missing(0));
  EXPECT_EQ(y.segment<6>(18), (Eigen::Matrix<double, 6, 1>::Zero()));
  EXPECT_EQ(y.segment<6>(12), both[0].displacement);
  EXPECT_EQ(y.segment<6>(0), both[0].velocity);
}

TEST(Imu, TrackerStartingDeformedMeasuresFromRestAtOnce) {
  const ImuPlate plate{Eigen::Vector3d(0.01, 0, 0), Eigen::Vector3d(0, 0.01, 0)};
  const Eigen::Quaterniond rest = Eigen::Quaterniond::Identity();
  const Eigen::Quaterniond bent(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitX()));  // tilt: visible to the accelerometer
  const RawImuSample s = sample(bent, Eigen::Vector3d::Zero());
  ImuAttitudeFilter first;
  ASSERT_EQ(first.init_from_accel(s.accel), Status::ok);
  ImuPlateTracker from_rest, deformed;
  ASSERT_EQ(from_rest.init(plate, rest), Status::ok);
  ASSERT_EQ(deformed.init(plate, rest, first.orientation()), Status::ok);
  ImuMeasurement a, b;
  ASSERT_EQ(from_rest.update(s, 1e-3, a), Status::ok);
  ASSERT_EQ(deformed.update(s, 1e-3, b), Status::ok);
  const Eigen::Matrix3d dR = bent.toRotationMatrix();
  Eigen::Matrix<double, 6, 1> truth;
  truth << dR * plate.p_ij - plate.p_ij, dR * plate.p_jk - plate.p_jk;
  EXPECT_LT((b.displacement - truth).norm(), 1e-9 * truth.norm());  // relative to rest, at once
  EXPECT_GT((a.displacement - truth).norm(), 0.9 * truth.norm());    // still near rest: converging at tilt_gain
  ImuPlateTracker bad;
  EXPECT_EQ(bad.init(plate, rest, Eigen::Quaterniond(0, 0, 0, 0)), Status::invalid_argument);
}
