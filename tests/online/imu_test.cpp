// Raw IMU -> relative plate measurements (MATH.md §6): tilt from gravity fused with the gyro,
// the relative displacement theta x p and rate theta' x p (imu.hpp header), and the rotation it cannot see.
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
constexpr double kPi = 3.14159265358979323846;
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

TEST(Imu, WorldUpFromTheRobotsGravity) {
  // A robot lying on its side: gravity along -y of the model's frame. At rest, the accelerometer of
  // a body aligned with the model reads +g along y; with up = +y the filter finds no tilt, and it
  // holds that orientation while the tilt correction runs.
  ImuFilterOptions o;
  o.up = Eigen::Vector3d(0, 2, 0);  // normalised by the filter
  RawImuSample s;
  s.accel = Eigen::Vector3d(0, 9.80665, 0);
  ImuAttitudeFilter f;
  ASSERT_EQ(f.init_from_accel(s.accel, 0.0, o), Status::ok);
  EXPECT_LT(angle_between(f.orientation(), Eigen::Quaterniond::Identity()), 1e-12);
  for (int k = 0; k < 100; ++k) ASSERT_EQ(f.update(s, 0.01), Status::ok);
  EXPECT_LT(angle_between(f.orientation(), Eigen::Quaterniond::Identity()), 1e-12);
  // With the default up (world z) the same reading is a quarter turn of tilt.
  ASSERT_EQ(f.init_from_accel(s.accel), Status::ok);
  EXPECT_NEAR(angle_between(f.orientation(), Eigen::Quaterniond::Identity()), kPi / 2, 1e-12);
  o.up = Eigen::Vector3d::Zero();
  EXPECT_EQ(f.init_from_accel(s.accel, 0.0, o), Status::invalid_argument);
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
  // a constant body rate turns the plate about one world axis a = q0 w: theta = a t, theta' = a
  const Eigen::AngleAxisd dR(truth * q0.conjugate());
  const Eigen::Vector3d theta = dR.angle() * dR.axis(), a = q0 * w;
  ASSERT_NEAR(theta.norm(), 200 * dt * w.norm(), 1e-9);
  Eigen::Matrix<double, 6, 1> d;
  d << theta.cross(plate.p_ij), theta.cross(plate.p_jk);
  EXPECT_LT((m.displacement - d).norm(), 1e-6 * d.norm());
  Eigen::Matrix<double, 6, 1> v;
  v << a.cross(plate.p_ij), a.cross(plate.p_jk);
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

// The rate rows are the time derivative of the displacement rows (the linear model's H x' = H v)
// for a rotation whose axis moves, where w x dR p (the first-order form) is off by O(theta w p).
TEST(Imu, RateRowsAreTheDerivativeOfTheDisplacementRows) {
  const ImuPlate plate{Eigen::Vector3d(0.01, 0.0, 0.002), Eigen::Vector3d(0.0, 0.012, -0.001)};
  const Eigen::Quaterniond rest(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 1, 0).normalized()));
  auto orientation = [&](double t) {  // world from body: a bend that grows and turns its axis
    const Eigen::Vector3d theta(0.25 * std::sin(3 * t), 0.2 * t, 0.1 * std::cos(2 * t) - 0.1);
    return Eigen::Quaterniond(Eigen::AngleAxisd(theta.norm(), theta.normalized())) * rest;
  };
  auto measure = [&](double t, const Eigen::Vector3d& gyro_body) {
    ImuPlateTracker tr;
    EXPECT_EQ(tr.init(plate, rest, orientation(t)), Status::ok);
    ImuMeasurement m;
    tr.measurement(gyro_body, m);
    return m;
  };
  const double t = 0.7, h = 1e-5;
  // body rate: vee(R^T R'), by a central difference of the orientation
  const Eigen::Matrix3d R = orientation(t).toRotationMatrix();
  const Eigen::Matrix3d W = R.transpose() * (orientation(t + h).toRotationMatrix() - orientation(t - h).toRotationMatrix()) / (2 * h);
  const Eigen::Vector3d gyro(0.5 * (W(2, 1) - W(1, 2)), 0.5 * (W(0, 2) - W(2, 0)), 0.5 * (W(1, 0) - W(0, 1)));
  const ImuMeasurement m = measure(t, gyro);
  const Eigen::Matrix<double, 6, 1> d_dot = (measure(t + h, gyro).displacement - measure(t - h, gyro).displacement) / (2 * h);
  EXPECT_LT((m.velocity - d_dot).norm(), 1e-7 * d_dot.norm());
  // the first-order form w x dR p misses by far more
  const Eigen::Vector3d w = R * gyro;
  const Eigen::Matrix3d dR = (orientation(t) * rest.conjugate()).toRotationMatrix();
  Eigen::Matrix<double, 6, 1> first_order;
  first_order << w.cross(dR * plate.p_ij), w.cross(dR * plate.p_jk);
  EXPECT_GT((first_order - d_dot).norm(), 0.05 * d_dot.norm());
  // near a half turn the rotation vector and J_l^-1 stay finite
  ImuPlateTracker half;
  ASSERT_EQ(half.init(plate, Eigen::Quaterniond::Identity(), Eigen::Quaterniond(Eigen::AngleAxisd(kPi - 1e-9, Eigen::Vector3d::UnitY()))), Status::ok);
  ImuMeasurement mh;
  half.measurement(Eigen::Vector3d(0.1, 0.2, 0.3), mh);
  EXPECT_TRUE(mh.displacement.allFinite() && mh.velocity.allFinite());
  EXPECT_NEAR((mh.displacement.head<3>() - kPi * Eigen::Vector3d::UnitY().cross(plate.p_ij)).norm(), 0.0, 1e-8);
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
  const Eigen::Vector3d theta = 0.2 * Eigen::Vector3d::UnitX();
  Eigen::Matrix<double, 6, 1> truth;
  truth << theta.cross(plate.p_ij), theta.cross(plate.p_jk);
  EXPECT_LT((b.displacement - truth).norm(), 1e-9 * truth.norm());  // relative to rest, at once
  EXPECT_GT((a.displacement - truth).norm(), 0.9 * truth.norm());    // still near rest: converging at tilt_gain
  ImuPlateTracker bad;
  EXPECT_EQ(bad.init(plate, rest, Eigen::Quaterniond(0, 0, 0, 0)), Status::invalid_argument);
}

// The heading-drift term covers exactly what a heading error does to the displacement rows.
TEST(Imu, HeadingDriftCovarianceSpansTheDisplacementOfAHeadingError) {
  const ImuPlate plate{Eigen::Vector3d(0.01, 0.0, 0.002), Eigen::Vector3d(0.0, 0.012, -0.001)};
  const Eigen::Vector3d gravity(0, 0, -9.80665);
  Eigen::Matrix<double, 6, 6> C;
  ASSERT_EQ(heading_drift_covariance(plate, gravity, 0.02, C), Status::ok);
  // a tracker whose heading drifted by eps about gravity, the plate otherwise at rest
  const double eps = 1e-3;
  ImuPlateTracker t;
  ASSERT_EQ(t.init(plate, Eigen::Quaterniond::Identity(), Eigen::Quaterniond(Eigen::AngleAxisd(eps, Eigen::Vector3d::UnitZ()))),
            Status::ok);
  ImuMeasurement m;
  t.measurement(Eigen::Vector3d::Zero(), m);
  const Eigen::Matrix<double, 6, 1> d = m.displacement;
  ASSERT_GT(d.norm(), 0.0);
  // C = sigma^2 a a^T with a = d / eps up to the sign of the gravity axis: rank 1, along d
  EXPECT_NEAR(C.trace(), 0.02 * 0.02 * (d / eps).squaredNorm(), 1e-12 * C.trace());
  EXPECT_LT((C * d - C.trace() * d).norm(), 1e-9 * (C.trace() * d).norm());
  EXPECT_LT((C - C.transpose()).norm(), 1e-18);
  // a tilt error is not covered: it is what the accelerometer corrects
  ImuPlateTracker tilt;
  ASSERT_EQ(tilt.init(plate, Eigen::Quaterniond::Identity(), Eigen::Quaterniond(Eigen::AngleAxisd(eps, Eigen::Vector3d::UnitX()))),
            Status::ok);
  tilt.measurement(Eigen::Vector3d::Zero(), m);
  const Eigen::Matrix<double, 6, 1> dt = m.displacement;
  EXPECT_LT(std::abs(dt.dot(C * dt)), 0.05 * C.trace() * dt.squaredNorm());
  // bad input: a status, the output untouched
  const Eigen::Matrix<double, 6, 6> before = C;
  EXPECT_EQ(heading_drift_covariance(plate, Eigen::Vector3d::Zero(), 0.02, C), Status::invalid_argument);
  EXPECT_EQ(heading_drift_covariance(plate, gravity, -1.0, C), Status::invalid_argument);
  EXPECT_EQ(heading_drift_covariance(plate, Eigen::Vector3d(0, std::nan(""), 1), 0.02, C), Status::invalid_argument);
  EXPECT_EQ(C, before);
}
