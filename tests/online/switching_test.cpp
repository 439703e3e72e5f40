// SwitchingEstimator (MATH.md §8): the transfer preserves the shape, scheduled switching keeps
// tracking, and case identification picks the loaded case on a synthetic bank whose
// measurements come from the full-order model.
#include <gtest/gtest.h>

#include "helpers.hpp"
#include "models/chain.hpp"
#include "proprio/strategies/augmented_kalman.hpp"
#include "proprio/switching.hpp"

using namespace proprio;
using namespace proprio_test;

namespace {
using CN = NoiseFor<Chain0, ChainImus<Chain0>>;
using E0 = Estimator<Chain0, ChainImus<Chain0>, CN, strategies::AugmentedKalman>;
using E1 = Estimator<Chain1, ChainImus<Chain1>, CN, strategies::AugmentedKalman>;
using E2 = Estimator<Chain2, ChainImus<Chain2>, CN, strategies::AugmentedKalman>;
using Bank = SwitchingEstimator<ChainCases, E0, E1, E2>;
// The truth is the full-order chain, so the measurements also carry the truncated modes (MATH.md
// §6). Under the smooth loads below their share is below 1e-7 in the displacement rows but up to
// about 5e-6 per row in the rate rows (measured): the rate rows get sigma 1e-5 (gyro-derived
// rates are the noisier channel anyway), the displacement rows 1e-6. With sigma 1e-6 on the rates
// too, the true case's filter would rightly reject tens to hundreds of samples as outliers.
constexpr double sigma_rate = 1e-5, sigma_disp = 1e-6;
CN noise() {
  CN::RMatrix R = CN::RMatrix::Zero();
  R.diagonal().head<12>().setConstant(sigma_rate * sigma_rate);  // rates first, (3.12)
  R.diagonal().tail<12>().setConstant(sigma_disp * sigma_disp);
  return CN::make(R, CN::QzMatrix::Identity() * 1e-12, CN::CfMatrix::Identity());
}
/// y of the full-order simulator plus the measurement noise of noise().
Vec<24> noisy_measurement(const ChainSimulator& sim, std::mt19937& gen) {
  std::normal_distribution<double> n(0.0, 1.0);
  Vec<24> y = sim.measure();
  for (int i = 0; i < 24; ++i) y(i) += (i < 12 ? sigma_rate : sigma_disp) * n(gen);
  return y;
}
/// Contacts build up: raised-cosine ramp 0 -> 1 over the first 200 ms. A step load would excite
/// the truncated modes far beyond any measurement noise (5e-3 in the rate rows, measured).
double onset(int k) { return k >= 200 ? 1.0 : 0.5 - 0.5 * std::cos(M_PI * k / 200.0); }

Eigen::VectorXd load(int node, const Eigen::Vector3d& f) {
  return ChainFull::Ae(node) * f;
}
}  // namespace

TEST(Switching, TransferMatricesAreTheMOrthogonalProjection) {
  const Eigen::MatrixXd T00 = ChainCases::transfer<0, 0>();
  EXPECT_LT((T00 - Eigen::MatrixXd::Identity(9, 9)).norm(), 1e-10);
  // a shape in both bases (the shared lowest modes) is carried over exactly
  const Eigen::MatrixXd& M = ChainFull::get().M;
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> es(ChainFull::get().K, M);
  const Eigen::VectorXd x = es.eigenvectors().col(0) * 0.01 + es.eigenvectors().col(1) * 0.004;
  const Eigen::VectorXd xi0 = Chain0::U().transpose() * M * x;  // M-orthonormal basis
  const Eigen::VectorXd xi2 = ChainCases::transfer<2, 0>() * xi0;
  EXPECT_LT((Chain2::U() * xi2 - x).norm(), 1e-10 * x.norm());
}

// Scheduled switching: the case-0 filter tracks a smooth load on case 0's node with every sample
// accepted (no outlier, no numerical failure), then switch_to(2) carries xi, xi' over by T_20.
TEST(Switching, ScheduledSwitchPreservesShape) {
  Bank bank{E0{noise()}, E1{noise()}, E2{noise()}};
  ASSERT_EQ(bank.status(), Status::ok);
  ChainSimulator sim(1e-3);
  std::mt19937 gen(5);
  const Eigen::Vector3d f(0.2, -0.1, 0.3);
  for (int k = 0; k < 1500; ++k) {
    sim.step(load(Chain0::node, onset(k) * f));
    ASSERT_EQ(bank.step(noisy_measurement(sim, gen)), Status::ok) << "step " << k;
  }
  EXPECT_LT((bank.force() - f).norm(), 0.05 * f.norm());  // 4.2% measured: truncated modes still ring
  const Vec<3> tip_before = bank.node_displacements();
  const Vec<9> xi_before = bank.estimator<0>().xi();
  ASSERT_LT((tip_before - sim.x.tail<3>()).norm(), 0.02 * sim.x.tail<3>().norm());
  ASSERT_EQ(bank.switch_to(2), Status::ok);
  EXPECT_EQ(bank.active_case(), 2u);
  EXPECT_EQ(bank.switches(), 1u);
  const Vec<3> tip_after = bank.node_displacements();
  // the transfer is the best M-norm approximation of the old shape in the new basis
  const Eigen::VectorXd x_old = Chain0::U() * xi_before;
  const Eigen::VectorXd x_new = Chain2::U() * bank.estimator<2>().xi();
  const Eigen::VectorXd best = Chain2::U() * (Chain2::U().transpose() * ChainFull::get().M * x_old);
  EXPECT_LT((x_new - best).norm(), 1e-10 * best.norm());
  EXPECT_LT((tip_after - tip_before).norm(), 0.1 * tip_before.norm());  // basis 2 lacks case 0's static correction
  EXPECT_EQ(bank.force(), Vec<3>::Zero());  // the new case's force restarts at zero (§8)
  EXPECT_DOUBLE_EQ(bank.estimator<2>().force_covariance()(0, 0), AugmentedKalmanOptions{}.initial_force_variance);
  EXPECT_EQ(bank.switch_to(3), Status::invalid_argument);
}

// Case identification over the bank, starting from a wrong case: a smooth, slowly varying load on
// the true case's node. The three contact nodes are told apart by the IMUs (see chain.hpp); the
// wrong cases' filters cannot explain the static strain pattern and fall far behind.
TEST(Switching, IdentifiesTheLoadedCase) {
  for (int true_case = 0; true_case < 3; ++true_case) {
    SwitchingOptions o;
    o.mode = SwitchingOptions::Mode::identify;
    o.initial_case = static_cast<std::size_t>((true_case + 1) % 3);
    Bank bank(E0{noise()}, E1{noise()}, E2{noise()}, o);
    ASSERT_EQ(bank.status(), Status::ok);
    const int nodes[3] = {Chain0::node, Chain1::node, Chain2::node};
    ChainSimulator sim(1e-3);
    std::mt19937 gen(7 + static_cast<unsigned>(true_case));
    for (int k = 0; k < 3000; ++k) {
      const Eigen::Vector3d f(0.3 * std::sin(2e-3 * k) + 0.2, 0.1, -0.25 * std::cos(1.3e-3 * k));
      sim.step(load(nodes[true_case], onset(k) * f));
      bank.step(noisy_measurement(sim, gen));
    }
    EXPECT_EQ(bank.active_case(), static_cast<std::size_t>(true_case)) << "true case " << true_case;
    const auto& s = bank.likelihood_scores();
    for (std::size_t c = 0; c < 3; ++c) {
      if (c != static_cast<std::size_t>(true_case)) {
        EXPECT_GT(s[static_cast<std::size_t>(true_case)], s[c] + o.hysteresis) << "true case " << true_case;
      }
    }
    EXPECT_GE(bank.switches(), 1u);
    // the true case's filter saw a consistent model: no sample rejected as an outlier
    bank.visit_active([&](const auto& e) { EXPECT_EQ(e.rejections(), 0u) << "true case " << true_case; });
  }
}

// Score::cusum against Score::forgotten on a change of contact case: case 0 loaded for 3 s, then
// (with the same raised-cosine landing) case 2. The forgotten score carries case 0's evidence into
// the new dwell and the challenger must first unlearn it; the CUSUM lead starts from zero at the
// change. Both must end on case 2 with one switch (no false alarm while case 0 is right), and
// CUSUM must get there sooner.
TEST(Switching, CusumLeadReactsToAChangeSoonerThanTheForgottenScore) {
  auto switch_sample = [](SwitchingOptions::Score score) {
    SwitchingOptions o;
    o.mode = SwitchingOptions::Mode::identify;
    o.score = score;
    o.forgetting = 0.995;
    o.hysteresis = 20.0;
    o.initial_case = 0;
    Bank bank(E0{noise()}, E1{noise()}, E2{noise()}, o);
    EXPECT_EQ(bank.status(), Status::ok);
    ChainSimulator sim(1e-3);
    std::mt19937 gen(11);
    const Eigen::Vector3d f(0.3, 0.1, -0.25);
    int switched_at = -1;
    for (int k = 0; k < 6000; ++k) {
      const bool second = k >= 3000;
      // case 0 lifts off over the 200 samples before the change, case 2 lands over those after it
      const double envelope = second ? onset(k - 3000) : std::min(onset(k), onset(2999 - k));
      sim.step(load(second ? Chain2::node : Chain0::node, envelope * f));
      bank.step(noisy_measurement(sim, gen));
      if (k < 3000) {
        EXPECT_EQ(bank.active_case(), 0u) << "false alarm at sample " << k;
      }
      if (second && switched_at < 0 && bank.active_case() == 2u) switched_at = k - 3000;
    }
    EXPECT_EQ(bank.active_case(), 2u);
    EXPECT_EQ(bank.switches(), 1u);
    return switched_at;
  };
  const int cusum = switch_sample(SwitchingOptions::Score::cusum);
  const int forgotten = switch_sample(SwitchingOptions::Score::forgotten);
  ASSERT_GE(cusum, 0);
  ASSERT_GE(forgotten, 0);
  EXPECT_LT(cusum, forgotten) << "CUSUM " << cusum << " samples, forgotten " << forgotten;
}
