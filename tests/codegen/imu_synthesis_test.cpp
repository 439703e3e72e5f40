#include "proprio/codegen/imu_synthesis.hpp"

#include <gtest/gtest.h>

#include <random>

#include "proprio/codegen/mesh.hpp"

namespace {

using namespace proprio::codegen;

const FemModel& bar() {
  static const FemModel model = [] {
    const RobotSpec robot = parse_robot(R"(name: imu_bar
geometry: {kind: box, size: [0.01, 0.01, 0.1]}
mesh: {element: tet4, size: 0.005}
material: {youngs_modulus: 1.0e6, poisson_ratio: 0.3, density: 1000}
fixed: [{plane: {point: [0, 0, 0], normal: [0, 0, 1]}}]
)");
    return assemble(robot, make_mesh(robot));
  }();
  return model;
}

// Fields of a rigid motion about the origin: x = (R - I) X, v = w x (R X), a = const.
void rigid_fields(const Eigen::Matrix3d& R, const Eigen::Vector3d& w, const Eigen::Vector3d& acc,
                  Eigen::VectorXd& x, Eigen::VectorXd& v, Eigen::VectorXd& a) {
  const FemModel& m = bar();
  x.resize(m.n());
  v.resize(m.n());
  a.resize(m.n());
  for (int i = 0; i < m.n(); ++i) {
    const int g = m.global_of_free[i];
    const Eigen::Vector3d X = m.mesh.nodes.col(g / 3);
    x(i) = ((R - Eigen::Matrix3d::Identity()) * X)(g % 3);
    v(i) = w.cross(R * X)(g % 3);
    a(i) = acc(g % 3);
  }
}

TEST(PlateMotion, RecoversARigidRotationAndRate) {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.2, Eigen::Vector3d(1, -1, 0.3).normalized()).toRotationMatrix();
  const Eigen::Vector3d w(0.5, -0.2, 0.1), acc(0.1, 0.2, -0.3);
  Eigen::VectorXd x, v, a;
  rigid_fields(R, w, acc, x, v, a);
  const ImuPlate plate = make_plate(bar(), "imu", {0.01, 0.005, 0.08});
  const PlateMotion m = plate_motion(bar(), plate, x, v, a);
  EXPECT_LT((m.rotation - R).norm(), 1e-12);
  EXPECT_LT((m.omega - w).norm(), 1e-12);
  EXPECT_LT((m.acceleration - acc).norm(), 1e-12);
}

TEST(ImuSynthesizer, NoiseFreeReadingsAreGravityAndRateInTheBodyFrame) {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Eigen::Vector3d w(0.3, 0.0, 0.0);
  Eigen::VectorXd x, v, a;
  rigid_fields(R, w, Eigen::Vector3d::Zero(), x, v, a);
  const Eigen::Quaterniond mount(Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitZ()));
  ImuSynthesizer synth(bar(), {make_plate(bar(), "imu", {0.01, 0.005, 0.08})}, ImuNoise::none(), 1,
                       Eigen::Vector3d(0, 0, -9.80665), {mount});
  std::vector<ImuReading> out;
  synth.sample(x, v, a, out);
  ASSERT_EQ(out.size(), 1u);
  const Eigen::Matrix3d body = R * mount.toRotationMatrix();
  EXPECT_LT((out[0].accel - body.transpose() * Eigen::Vector3d(0, 0, 9.80665)).norm(), 1e-9);
  EXPECT_LT((out[0].gyro - body.transpose() * w).norm(), 1e-12);
  EXPECT_LT((synth.rest_reading(0).accel - mount.toRotationMatrix().transpose() * Eigen::Vector3d(0, 0, 9.80665)).norm(),
            1e-12);
}

TEST(ImuSynthesizer, NoiseHasTheDataSheetSpread) {
  const ImuNoise n = ImuNoise::mpu9250();
  EXPECT_NEAR(n.gyro_sigma(), 0.01 * M_PI / 180 * std::sqrt(1.57 * 184), 1e-12);
  ImuNoise white = n;
  white.gyro_bias = 0.0;
  ImuSynthesizer synth(bar(), {make_plate(bar(), "imu", {0.01, 0.005, 0.08})}, white, 42);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(bar().n());
  std::vector<ImuReading> out;
  double sum2 = 0.0;
  const int N = 4000;
  for (int k = 0; k < N; ++k) {
    synth.sample(zero, zero, zero, out);
    sum2 += out[0].gyro.squaredNorm();
  }
  EXPECT_NEAR(std::sqrt(sum2 / (3 * N)), n.gyro_sigma(), 0.05 * n.gyro_sigma());
}

// The same seed gives every compiler the same record: each IMU's gyro bias is drawn component by
// component, z first (normal_vector3(), linalg/normal_draws.hpp), not as three draws in a
// constructor's arguments, whose evaluation order is unspecified (GCC and Clang took them in
// opposite orders).
TEST(ImuSynthesizer, TheBiasIsDrawnInAFixedOrder) {
  ImuNoise bias_only = ImuNoise::none();
  bias_only.gyro_bias = 0.01;
  ImuSynthesizer synth(bar(), {make_plate(bar(), "a", {0.01, 0.005, 0.08}), make_plate(bar(), "b", {0.0, 0.005, 0.05})},
                       bias_only, 7);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(bar().n());
  std::vector<ImuReading> out;
  synth.sample(zero, zero, zero, out);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (const ImuReading& r : out) {
    Eigen::Vector3d expected;
    for (int c = 2; c >= 0; --c) expected(c) = 0.01 * normal(rng);
    EXPECT_LT((r.gyro - expected).norm(), 1e-15 * expected.norm()) << r.gyro.transpose() << " against " << expected.transpose();
  }
}

}  // namespace
