// MovingContactEstimator (include/proprio/moving_contact.hpp, docs/math.md §8b): a sustained load
// moved abruptly between the chain's contact cases is identified with the full-order chain as the
// truth; with the reduced models as the truth (superposition exact) it is identified at once and
// never falsely; bad input is reported and leaves the state valid.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>

#include "helpers.hpp"
#include "models/chain.hpp"
#include "proprio/moving_contact.hpp"

using namespace proprio;
using namespace proprio_test;

namespace {

using Moving = MovingContactEstimator<ChainMovingCases>;
using CN = NoiseFor<Chain0, ChainImus<Chain0>>;

constexpr int kNodes[3] = {Chain0::node, Chain1::node, Chain2::node};
constexpr double kSigmaRate = 1e-5, kSigmaDisp = 1e-6;  // the simulated sensor noise

/// R of the simulated noise, the rate rows' variance times rate_scale (a step move rings the
/// truncated modes, which the reduced models cannot predict; the rate rows see them most).
CN noise(double rate_scale) {
  CN::RMatrix R = CN::RMatrix::Zero();
  R.diagonal().head<12>().setConstant(rate_scale * kSigmaRate * kSigmaRate);
  R.diagonal().tail<12>().setConstant(kSigmaDisp * kSigmaDisp);
  return CN::make(R, CN::QzMatrix::Identity() * 1e-14, CN::CfMatrix::Identity() * 1e-8);
}
Moving::NoiseTuple noises(double rate_scale) { return {noise(rate_scale), noise(rate_scale), noise(rate_scale)}; }

MovingContactOptions options(std::size_t initial_case) {
  MovingContactOptions o;
  o.initial_case = initial_case;
  o.challenger_force_sigma = 0.1;
  o.initial_force_variance = 0.25;
  return o;
}

Eigen::Vector3d press(int k) { return {0.3 + 0.05 * std::sin(2e-3 * k), 0.1, -0.25 + 0.03 * std::cos(1.3e-3 * k)}; }

Vec<24> noisy(Vec<24> y, std::mt19937& gen) {
  std::normal_distribution<double> n(0.0, 1.0);
  for (int i = 0; i < 24; ++i) y(i) += (i < 12 ? kSigmaRate : kSigmaDisp) * n(gen);
  return y;
}

}  // namespace

TEST(MovingContact, RejectsBadOptions) {
  auto make = [](MovingContactOptions o) { return std::make_unique<Moving>(noises(1.0), o)->status(); };
  EXPECT_EQ(make(options(0)), Status::ok);
  MovingContactOptions o = options(0);
  o.challenger_force_sigma = 0.0;  // required
  EXPECT_EQ(make(o), Status::invalid_argument);
  o = options(3);  // no such case
  EXPECT_EQ(make(o), Status::invalid_argument);
  o = options(0);
  o.window = 40;  // needs ceil(40 / 20) + 1 = 3 slots, the type has 2
  EXPECT_EQ(make(o), Status::invalid_argument);
  o = options(0);
  o.challenger_force_sigma = std::nan("");
  EXPECT_EQ(make(o), Status::invalid_argument);
  Moving::NoiseTuple bad = noises(1.0);
  std::get<1>(bad) = CN::make(-CN::RMatrix::Identity(), CN::QzMatrix::Identity(), CN::CfMatrix::Identity());
  auto e = std::make_unique<Moving>(bad, options(0));
  EXPECT_EQ(e->status(), Status::invalid_noise);
  EXPECT_EQ(e->step(Vec<24>::Zero()), Status::not_initialized);
}

// The estimator's own model as the truth: the right case within tens of samples of each move, no
// switch while the load stays, the force tracked.
TEST(MovingContact, ExactSuperpositionIsIdentifiedWithoutFalseAlarms) {
  const int schedule[4] = {0, 2, 1, 2};
  constexpr int dwell = 1500;
  auto est = std::make_unique<Moving>(noises(1.0), options(0));
  ASSERT_EQ(est->status(), Status::ok);
  ChainReducedSuperposition truth;
  std::mt19937 gen(3);
  int right = 0, counted = 0;
  double f_err2 = 0.0, f_norm2 = 0.0, nis = 0.0;
  for (int k = 0; k < 4 * dwell; ++k) {
    const int c = schedule[k / dwell];
    const Vec<24> y = noisy(truth.step(c, press(k)), gen);
    ASSERT_EQ(est->step(y), Status::ok) << "sample " << k;
    if (k % dwell >= 100) {
      ++counted;
      nis += est->last_nis();
      right += static_cast<int>(est->active_case()) == c;
      f_err2 += (est->force() - press(k)).squaredNorm();
      f_norm2 += press(k).squaredNorm();
    }
  }
  EXPECT_EQ(right, counted);
  // R is the simulated noise: the active filter is consistent, its NIS mean near ny = 24 (MATH.md §11)
  EXPECT_NEAR(nis / counted, 24.0, 0.1 * 24.0);
  EXPECT_EQ(est->switches(), 3u);  // exactly the three moves
  EXPECT_LT(std::sqrt(f_err2 / f_norm2), 0.05);
}

// The full-order chain as the truth: the moves are found, with no false switch, and the estimator
// ends on the right case with the right force. A step move rings the truncated modes, up to about
// 5e-3 in the rate rows against their noise of 1e-5 (switching_test.cpp), which no reduced model
// predicts: the rate rows' variance is taken x 1000. Measured: x 1 identifies 0.65 of the samples
// with 14 switches, x 10 and x 100 all of them with 7 and 5 switches (false alarms undone), x 1000
// all with exactly the 3 moves.
TEST(MovingContact, IdentifiesAbruptMovesOnTheFullOrderChain) {
  const int schedule[4] = {2, 0, 1, 2};
  constexpr int dwell = 2000;
  auto est = std::make_unique<Moving>(noises(1000.0), options(2));
  ASSERT_EQ(est->status(), Status::ok);
  ChainSimulator sim(1e-3);
  std::mt19937 gen(5);
  int right = 0, counted = 0;
  for (int k = 0; k < 4 * dwell; ++k) {
    const int c = schedule[k / dwell];
    sim.step(ChainFull::Ae(kNodes[c]) * press(k));
    ASSERT_EQ(est->step(noisy(sim.measure(), gen)), Status::ok) << "sample " << k;
    if (k >= dwell && k % dwell >= 200) {
      ++counted;
      right += static_cast<int>(est->active_case()) == c;
    }
  }
  EXPECT_GT(static_cast<double>(right) / counted, 0.95);
  EXPECT_EQ(est->switches(), 3u);
  EXPECT_EQ(est->active_case(), 2u);
  EXPECT_LT((est->force() - press(4 * dwell - 1)).norm(), 0.05 * press(4 * dwell - 1).norm());
}

// A NaN sample is rejected and changes nothing: the estimator then runs exactly as a twin that
// never saw it. A masked IMU makes the step predict-only.
TEST(MovingContact, NanIsRejectedAndMaskedIsPredictOnly) {
  auto a = std::make_unique<Moving>(noises(1.0), options(0));
  auto b = std::make_unique<Moving>(noises(1.0), options(0));
  ChainReducedSuperposition truth;
  std::mt19937 gen(9);
  for (int k = 0; k < 600; ++k) {
    const Vec<24> y = noisy(truth.step(k < 300 ? 0 : 2, press(k)), gen);
    if (k == 100 || k == 320) {
      Vec<24> bad = y;
      bad(5) = std::nan("");
      EXPECT_EQ(a->step(bad), Status::rejected_nan);
    }
    ASSERT_EQ(a->step(y), Status::ok);
    ASSERT_EQ(b->step(y), Status::ok);
  }
  EXPECT_EQ(a->active_case(), b->active_case());
  EXPECT_EQ(a->switches(), b->switches());
  EXPECT_EQ(a->force(), b->force());
  EXPECT_EQ(a->node_displacements(), b->node_displacements());
  EXPECT_EQ(a->step(Vec<24>::Zero(), ImuMask::only_missing(1)), Status::predict_only);
  EXPECT_TRUE(a->force().allFinite());
}

namespace {

std::vector<DynamicContactCase> dynamic_chain_cases(const CN& n) {
  const DynamicNoise dn = DynamicNoise::make(n.R(), n.Qz(), n.Cf());
  return {{to_dynamic(model_data<Chain0>()), to_dynamic(sensor_data<ChainImus<Chain0>>()), dn, {}},
          {to_dynamic(model_data<Chain1>()), to_dynamic(sensor_data<ChainImus<Chain1>>()), dn, {}},
          {to_dynamic(model_data<Chain2>()), to_dynamic(sensor_data<ChainImus<Chain2>>()), dn, {}}};
}

}  // namespace

// The run-time-sized form is the same detector (MovingContactCore): on moves over all three cases
// it switches at the same samples and gives the same force, leads and shape.
TEST(MovingContact, RunTimeSizedFormRunsAsTheFixedSizeOne) {
  auto fixed = std::make_unique<Moving>(noises(1.0), options(0));
  DynamicMovingContactEstimator<> dynamic(dynamic_chain_cases(noise(1.0)), options(0));
  ASSERT_EQ(dynamic.status(), Status::ok);
  ASSERT_EQ(dynamic.case_count(), 3u);
  ChainReducedSuperposition truth;
  std::mt19937 gen(4);
  Eigen::VectorXd xi;
  for (int k = 0; k < 1800; ++k) {
    const Vec<24> y = noisy(truth.step(k < 600 ? 0 : k < 1200 ? 2 : 1, press(k)), gen);
    const ImuMask mask = k % 97 == 5 ? ImuMask::only_missing(1) : ImuMask{};
    ASSERT_EQ(dynamic.step(y, mask), fixed->step(y, mask)) << k;
    ASSERT_EQ(dynamic.active_case(), fixed->active_case()) << k;
    ASSERT_LE((dynamic.force() - fixed->force()).norm(), 1e-9 * (1.0 + fixed->force().norm())) << k;
    ASSERT_LE((dynamic.node_displacements() - fixed->node_displacements()).norm(), 1e-9 * (1e-3 + fixed->node_displacements().norm())) << k;
    for (std::size_t b = 0; b < 3; ++b)
      if (std::isfinite(fixed->leads()[b])) ASSERT_NEAR(dynamic.leads()[b], fixed->leads()[b], 1e-6 * (1.0 + std::abs(fixed->leads()[b]))) << k;
  }
  EXPECT_GE(fixed->switches(), 2u);
  EXPECT_EQ(dynamic.switches(), fixed->switches());
  // the shape is the sum of the cases' shares
  Eigen::VectorXd shape = Eigen::VectorXd::Zero(3 * Moving::outputs);
  dynamic.case_shape(0, xi), shape += Chain0::U1_out() * xi;
  dynamic.case_shape(1, xi), shape += Chain1::U1_out() * xi;
  dynamic.case_shape(2, xi), shape += Chain2::U1_out() * xi;
  EXPECT_LE((shape - dynamic.node_displacements()).norm(), 1e-12 * (1e-3 + shape.norm()));
}

// What the fixed form's static_asserts refuse, the run-time form refuses by its status.
TEST(MovingContact, RunTimeSizedFormRefusesBadCases) {
  std::vector<DynamicContactCase> cases = dynamic_chain_cases(noise(1.0));
  EXPECT_EQ(DynamicMovingContactEstimator<>({cases[0]}, options(0)).status(), Status::invalid_argument);  // one case
  std::vector<DynamicContactCase> wrong = cases;
  wrong[1].sensors.HU1 = Eigen::MatrixXd::Zero(12, 3);  // r = 9 in the model
  EXPECT_EQ(DynamicMovingContactEstimator<>(wrong, options(0)).status(), Status::size_mismatch);
  wrong = cases;
  wrong[2].force_basis = Eigen::MatrixXd::Identity(2, 3);
  EXPECT_EQ(DynamicMovingContactEstimator<>(wrong, options(0)).status(), Status::size_mismatch);
  wrong = cases;
  wrong[0].noise = DynamicNoise::make(-Eigen::MatrixXd::Identity(24, 24), Eigen::MatrixXd::Identity(18, 18), Eigen::MatrixXd::Identity(3, 3));
  EXPECT_EQ(DynamicMovingContactEstimator<>(wrong, options(0)).status(), Status::invalid_noise);
  DynamicMovingContactEstimator<> ok(cases, options(0));
  ASSERT_EQ(ok.status(), Status::ok);
  EXPECT_EQ(ok.step(Eigen::VectorXd::Zero(23)), Status::size_mismatch);
  EXPECT_EQ(ok.step(Eigen::VectorXd::Zero(24)), Status::ok);
}
