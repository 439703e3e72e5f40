// `proprio estimate`'s run-time-sized path (codegen/src/replay, docs/replay.md) against the
// fixed-size generated estimator of the same case on the same sensor log: the tiny cantilever's
// `tip` AugmentedKalman and StaticLeastSquares of the estimators library (compiled there, not
// here), and the moving contact over its two cases (MovingContactEstimator<tiny::cases>, compiled
// here: r = 6), fed through the same raw-IMU front end. They must agree to 1e-9: the run-time model
// is the generator's own numbers, not a second copy of them, and the detector is written once.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <vector>

#include "proprio/codegen/emit.hpp"
#include "proprio/codegen/fem.hpp"
#include "proprio/codegen/replay.hpp"
#include "proprio/codegen/simulate.hpp"
#include "proprio/moving_contact.hpp"
#include "proprio/robots/tiny/cases.hpp"
#include "proprio/robots/tiny/estimators.hpp"
#include "support/scratch_files.hpp"

namespace {

namespace pc = proprio::codegen;
namespace tiny = proprio::robots::tiny;

template <class S>
proprio::NoiseFor<typename S::model, S> default_noise() {
  using Noise = proprio::NoiseFor<typename S::model, S>;
  return Noise::make(S::default_R_diagonal().asDiagonal(), S::default_Qz_diagonal().asDiagonal(), S::default_Cf_diagonal().asDiagonal());
}

// The tiny cantilever generated once, and its synthetic records.
class Replay : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const std::filesystem::path robot_file = std::filesystem::path(PROPRIO_GENERATED_DATA_DIR) / "tiny.yaml";
    robot_ = std::make_unique<pc::RobotSpec>();
    model_ = std::make_unique<pc::FemModel>(pc::load_model(robot_file, robot_.get()));
    g_ = std::make_unique<pc::GeneratedRobot>(pc::generate(*robot_, *model_, {}));
  }
  static void TearDownTestSuite() {
    g_.reset();
    model_.reset();
    robot_.reset();
  }
  // A record of `duration` s pressing the cases of `schedule` in turn, `switch_period` s each.
  static pc::SensorLog record(std::vector<int> schedule, double switch_period, std::uint64_t seed, double duration) {
    const proprio::test::ScratchFolder dir("proprio_generated_replay_test");
    pc::SimulateRequest request;
    request.inputs.duration = duration;
    request.inputs.seed = seed;
    request.inputs.contact_schedule = std::move(schedule);
    request.inputs.switch_period = switch_period;
    request.snapshot_count = 0;
    request.sensor_log = dir / "sensors.csv";
    pc::simulate_to_directory(*robot_, *model_, request, dir / "truth");
    return pc::read_sensor_log(dir / "sensors.csv", *robot_);
  }
  static inline std::unique_ptr<pc::RobotSpec> robot_;
  static inline std::unique_ptr<pc::FemModel> model_;
  static inline std::unique_ptr<pc::GeneratedRobot> g_;
};

// The fixed-size estimator `Fixed` (options `options`) and the replay with `strategy` on one log.
template <class Fixed>
void expect_same_as_fixed(const pc::GeneratedRobot& g, const pc::SensorLog& log, pc::ReplayStrategy strategy,
                          const typename Fixed::Options& options) {
  pc::CaseReplay replay(g, "tip", strategy);
  pc::ImuLogFrontEnd front(g.plates, g.rates);
  Fixed fixed(default_noise<tiny::tip_sensors>(), options);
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

TEST_F(Replay, RunTimeSizedEstimatorsRunTheLogAsTheGeneratedFixedSizeOnes) {
  const pc::SensorLog log = record({tiny::tip::contact_case}, 0.0, 7, 0.4);
  expect_same_as_fixed<tiny::tip_augmented_kalman>(*g_, log, pc::ReplayStrategy::AugmentedKalman, {});
  proprio::StaticLeastSquaresOptions o;  // as the replay sets them (replay.hpp)
  o.lambda = tiny::tip_sensors::lambda;
  o.compute_likelihood = true;
  expect_same_as_fixed<tiny::tip_static_least_squares>(*g_, log, pc::ReplayStrategy::StaticLeastSquares, o);
}

// The moving contact: a record that starts on `tip` and moves to `mid` at 0.25 s, through
// `estimate --moving`'s MovingReplay and the fixed-size detector over the generated case list.
TEST_F(Replay, MovingContactRunsTheLogAsTheGeneratedFixedSizeDetector) {
  const pc::SensorLog log = record({tiny::tip::contact_case, tiny::mid::contact_case}, 0.25, 3, 0.5);
  const pc::GeneratedRobot& g = *g_;

  const proprio::MovingContactOptions options = pc::replay_moving_options(g);
  pc::MovingReplay replay(g, options);
  pc::ImuLogFrontEnd front(g.plates, g.rates);
  using Fixed = proprio::MovingContactEstimator<tiny::cases>;
  const auto fixed = std::make_unique<Fixed>(Fixed::NoiseTuple{default_noise<tiny::mid_sensors>(), default_noise<tiny::tip_sensors>()},
                                             options);
  ASSERT_EQ(fixed->status(), proprio::Status::ok);
  const Eigen::VectorXd none(0);
  double largest = 0.0;
  for (Eigen::Index k = 0; k < static_cast<Eigen::Index>(log.samples()); ++k) {
    const double t = log.t[static_cast<std::size_t>(k)];
    const pc::ReplayStep& s = replay.step(t, log.accel.col(k), log.gyro.col(k), none);
    const Fixed::Measurement y = front.measure(t, log.accel.col(k), log.gyro.col(k));
    ASSERT_EQ(s.status, fixed->step(y, front.mask())) << "sample " << k;
    ASSERT_EQ(s.contact_case, fixed->active_case()) << "sample " << k;
    largest = std::max(largest, fixed->force().norm());
    ASSERT_LE((s.force - fixed->force()).norm(), 1e-9 * (1.0 + fixed->force().norm())) << "sample " << k;
    ASSERT_NEAR(s.nis, fixed->last_nis(), 1e-9 * (1.0 + std::abs(fixed->last_nis()))) << "sample " << k;
  }
  EXPECT_GT(largest, 1e-3);  // a load was seen
  EXPECT_GE(fixed->switches(), 1u);  // and the detector moved, so the comparison covers a switch
  EXPECT_EQ(replay.switches(), fixed->switches());
  EXPECT_EQ(replay.case_name(), g.cases[fixed->active_case()].model.name);
}

}  // namespace
