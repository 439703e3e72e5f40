// `proprio estimate`'s run-time-sized path (codegen/src/replay, docs/replay.md) against the
// fixed-size generated estimator of the same case on the same sensor log: the tiny cantilever's
// `tip` AugmentedKalman and StaticLeastSquares of the estimators library (compiled there, not
// here), fed through the same raw-IMU front end. They must agree to 1e-9: the run-time model is
// the generator's own numbers, not a second copy of them.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include "proprio/codegen/emit.hpp"
#include "proprio/codegen/fem.hpp"
#include "proprio/codegen/replay.hpp"
#include "proprio/codegen/simulate.hpp"
#include "proprio/robots/tiny/estimators.hpp"
#include "support/scratch_files.hpp"

namespace {

namespace pc = proprio::codegen;
namespace tiny = proprio::robots::tiny;

// The fixed-size estimator `Fixed` (options `options`) and the replay with `strategy` on one log.
template <class Fixed>
void expect_same_as_fixed(const pc::GeneratedRobot& g, const pc::SensorLog& log, pc::ReplayStrategy strategy,
                          const typename Fixed::Options& options) {
  pc::CaseReplay replay(g, "tip", strategy);
  pc::ImuLogFrontEnd front(g.plates, g.rates);
  using Noise = proprio::NoiseFor<tiny::tip, tiny::tip_sensors>;
  const Noise noise = Noise::make(tiny::tip_sensors::default_R_diagonal().asDiagonal(),
                                  tiny::tip_sensors::default_Qz_diagonal().asDiagonal(),
                                  tiny::tip_sensors::default_Cf_diagonal().asDiagonal());
  Fixed fixed(noise, options);
  ASSERT_EQ(fixed.status(), proprio::Status::ok);
  double largest = 0.0;
  for (Eigen::Index k = 0; k < static_cast<Eigen::Index>(log.samples()); ++k) {
    const double t = log.t[static_cast<std::size_t>(k)];
    const pc::ReplayStep& s = replay.step(t, log.accel.col(k), log.gyro.col(k), log.pressure.col(k));
    const typename Fixed::Measurement y = front.measure(t, log.accel.col(k), log.gyro.col(k));
    ASSERT_EQ(s.status, fixed.step(y, front.mask())) << "sample " << k;
    const Eigen::Vector3d f = tiny::tip::force_basis() * fixed.force();
    largest = std::max(largest, f.norm());
    ASSERT_LE((s.force - f).norm(), 1e-9 * (1.0 + f.norm())) << "sample " << k;
    ASSERT_LE((replay.xi() - fixed.xi()).norm(), 1e-9 * (1.0 + fixed.xi().norm())) << "sample " << k;
  }
  EXPECT_GT(largest, 1e-3);  // a load was seen, so the comparison is not of zeros
}

TEST(Replay, RunTimeSizedEstimatorsRunTheLogAsTheGeneratedFixedSizeOnes) {
  const std::filesystem::path robot_file = std::filesystem::path(PROPRIO_GENERATED_DATA_DIR) / "tiny.yaml";
  pc::RobotSpec robot;
  const pc::FemModel model = pc::load_model(robot_file, &robot);
  const pc::GeneratedRobot g = pc::generate(robot_file);
  const proprio::test::ScratchFolder dir("proprio_generated_replay_test");
  pc::SimulateRequest request;
  request.inputs.duration = 0.4;
  request.inputs.seed = 7;
  request.inputs.contact_schedule = {tiny::tip::contact_case};
  request.snapshot_count = 0;
  request.sensor_log = dir / "sensors.csv";
  pc::simulate_to_directory(robot, model, request, dir);
  const pc::SensorLog log = pc::read_sensor_log(dir / "sensors.csv", robot);
  expect_same_as_fixed<tiny::tip_augmented_kalman>(g, log, pc::ReplayStrategy::AugmentedKalman, {});
  proprio::StaticLeastSquaresOptions o;  // as the replay sets them (replay.hpp)
  o.lambda = tiny::tip_sensors::lambda;
  o.compute_likelihood = true;
  expect_same_as_fixed<tiny::tip_static_least_squares>(g, log, pc::ReplayStrategy::StaticLeastSquares, o);
  std::filesystem::remove_all(dir);
}

}  // namespace
