// StaticLeastSquares (MATH.md §5) against a direct dense solve, masked rows, and quasi-static
// force recovery on a full-order model; MomentumObserver (§9) converging to a constant load.
#include <gtest/gtest.h>

#include "helpers.hpp"
#include "models/chain.hpp"
#include "models/oscillator.hpp"
#include "models/synthetic.hpp"
#include "proprio/estimator.hpp"
#include "proprio/strategies/momentum_observer.hpp"
#include "proprio/strategies/static_least_squares.hpp"

using namespace proprio;
using namespace proprio_test;

namespace {
using CImus = ChainImus<Chain1>;
using CNoise = NoiseFor<Chain1, CImus>;
using CLS = Estimator<Chain1, CImus, CNoise, strategies::StaticLeastSquares>;

CNoise chain_noise() {
  Eigen::MatrixXd A = random_matrix(24, 24, 3);
  CNoise::RMatrix R = 1e-10 * (A * A.transpose() + 24.0 * Eigen::MatrixXd::Identity(24, 24));
  return CNoise::make(R, CNoise::QzMatrix::Identity() * 1e-10, CNoise::CfMatrix::Identity());
}
}  // namespace

TEST(StaticLeastSquares, MatchesDirectDenseSolve) {
  const CNoise noise = chain_noise();
  StaticLeastSquaresOptions o;
  o.lambda = 1e-3;
  CLS ls(noise, o);
  ASSERT_EQ(ls.status(), Status::ok);
  const Vec<24> y = random_matrix(24, 1, 11) * 1e-3;
  ASSERT_EQ(ls.step(y), Status::ok);
  // (3.4) as a stacked least-squares problem solved by QR: [L^-1 H U_1; sqrt(lambda) Kr^1/2] xi = [L^-1 y; 0]
  const Eigen::MatrixXd Rd = noise.R().bottomRightCorner(12, 12);
  const Eigen::MatrixXd Linv = Eigen::MatrixXd(Rd.llt().matrixL()).inverse();
  const Eigen::MatrixXd Ks = Eigen::MatrixXd(Chain1::Kr().llt().matrixL()).transpose();
  Eigen::MatrixXd A(12 + 9, 9);
  A << Linv * CImus::HU1(), std::sqrt(o.lambda) * Ks;
  Eigen::VectorXd b = Eigen::VectorXd::Zero(21);
  b.head(12) = Linv * y.tail<12>();
  const Eigen::VectorXd xi = A.colPivHouseholderQr().solve(b);
  EXPECT_LT((ls.xi() - xi).norm(), 1e-10 * xi.norm());
  const Eigen::VectorXd f = Chain1::projection_gain() * xi;
  EXPECT_LT((ls.force() - f).norm(), 1e-10 * f.norm());
  // rates present: xi' is the same least squares on the velocity rows
  const Eigen::MatrixXd Rv = noise.R().topLeftCorner(12, 12);
  const Eigen::MatrixXd Lv = Eigen::MatrixXd(Rv.llt().matrixL()).inverse();
  A.topRows(12) = Lv * CImus::HU1();
  b.head(12) = Lv * y.head<12>();
  EXPECT_LT((ls.xi_dot() - A.colPivHouseholderQr().solve(b)).norm(), 1e-10 * xi.norm() * 1e3);
  // constant covariance G R G^T
  const Eigen::MatrixXd G = ls.core().gain();
  EXPECT_LT((Eigen::MatrixXd(ls.xi_covariance()) - G * Rd * G.transpose()).norm(), 1e-12 * (G * Rd * G.transpose()).norm());
}

TEST(StaticLeastSquares, MaskedRowsMatchDirectSolveOnTheRest) {
  const CNoise noise = chain_noise();
  CLS ls(noise);
  const Vec<24> y = random_matrix(24, 1, 12) * 1e-3;
  // IMU 1 masked: only IMU 0's displacement rows (12..17) remain; 6 rows < r = 9 would be
  // rank deficient for lambda = 0, so use lambda > 0 here
  StaticLeastSquaresOptions o;
  o.lambda = 1e-2;
  CLS lsl(noise, o);
  ASSERT_EQ(lsl.step(y, ImuMask::only_missing(1)), Status::masked);
  const Eigen::MatrixXd Raa = noise.R().block(12, 12, 6, 6);
  const Eigen::MatrixXd H0 = CImus::HU1().topRows(6);
  const Eigen::MatrixXd N = H0.transpose() * Raa.inverse() * H0 + o.lambda * Eigen::MatrixXd(Chain1::Kr());
  const Eigen::VectorXd xi = N.ldlt().solve(H0.transpose() * Raa.inverse() * y.segment<6>(12));
  EXPECT_LT((lsl.xi() - xi).norm(), 1e-9 * xi.norm());
  EXPECT_EQ(ls.step(y, ImuMask{3u}), Status::predict_only);
}

TEST(StaticLeastSquares, RecoversQuasiStaticForceOfTheFullModel) {
  // Full-order static shape under a load at case 1's node: x = K^-1 A_e f lies in U_1 (its
  // static correction), so (3.4)-(3.5) must return f exactly from noise-free measurements.
  const ChainFull& full = ChainFull::get();
  const Eigen::Vector3d f(0.3, -0.2, 0.5);
  const Eigen::VectorXd x = full.K.llt().solve(ChainFull::Ae(Chain1::node) * f);
  Vec<24> y;
  y << Eigen::VectorXd::Zero(12), full.H * x;
  CLS ls(chain_noise());
  ASSERT_EQ(ls.step(y), Status::ok);
  EXPECT_LT((ls.force() - f).norm(), 1e-8 * f.norm());
  EXPECT_LT((ls.node_displacements() - x.tail<3>()).norm(), 1e-8 * x.tail<3>().norm());
  EXPECT_LT((ls.core().smoothed_node_displacements() - x.tail<3>()).norm(), 1e-8 * x.tail<3>().norm());
}

// The identification score (switching bank) is the residual of y_d off the sensor set's static
// response: zero for y_d in its range. A sensor set that gives static_response() is scored with
// it, one that does not with the reduced H U_1 Kr^-1 Brf (sensors.hpp).
struct CImusWithResponse : CImus {
  static Eigen::Matrix<double, 12, 3> static_response() { return random_matrix(12, 3, 21); }
};
TEST(StaticLeastSquares, IdentificationScoreUsesTheSensorSetsStaticResponse) {
  StaticLeastSquaresOptions o;
  o.compute_likelihood = true;
  Estimator<Chain1, CImusWithResponse, CNoise, strategies::StaticLeastSquares> given(chain_noise(), o);
  CLS reduced(chain_noise(), o);
  ASSERT_EQ(given.status(), Status::ok);
  ASSERT_EQ(reduced.status(), Status::ok);
  const Eigen::Vector3d f(0.3, -0.2, 0.5);
  const Eigen::MatrixXd Rd = chain_noise().R().bottomRightCorner(12, 12);
  const double sigma = std::sqrt(Rd.diagonal().mean());
  Vec<24> y;
  auto at_1e3_sigma = [&](const Eigen::VectorXd& v) -> Eigen::VectorXd { return 1e3 * sigma * std::sqrt(12.0) * v.normalized(); };
  y << Eigen::VectorXd::Zero(12), at_1e3_sigma(CImusWithResponse::static_response() * f);
  ASSERT_EQ(given.step(y), Status::ok);
  ASSERT_EQ(reduced.step(y), Status::ok);
  EXPECT_GT(given.last_log_likelihood(), -1e-6) << "y_d lies in the given static response";
  EXPECT_LT(reduced.last_log_likelihood(), -1e3) << "the reduced response cannot explain it";
  // y_d in the reduced response's range: the default set scores it zero, the other does not
  y.tail<12>() = at_1e3_sigma(reduced_static_response(CImus::HU1(), Chain1::Kr(), Chain1::Brf()) * f);
  ASSERT_EQ(given.step(y), Status::ok);
  ASSERT_EQ(reduced.step(y), Status::ok);
  EXPECT_GT(reduced.last_log_likelihood(), -1e-6);
  EXPECT_LT(given.last_log_likelihood(), -1e3);
}

// The force prior (identification_force_sigma): -1/2 y_d^T (R_d + sigma_f^2 Psi Psi^T)^-1 y_d,
// and of two sensor sets whose responses differ only in scale the one needing the smaller force
// scores higher, where the plain likelihood ratio cannot tell them apart.
struct CImusStiffer : CImus {
  static Eigen::Matrix<double, 12, 3> static_response() { return CImusWithResponse::static_response() / 50.0; }
};

TEST(StaticLeastSquares, ForcePriorPrefersTheCaseThatNeedsThePlausibleForce) {
  const double sigma_f = 0.1;
  StaticLeastSquaresOptions o;
  o.compute_likelihood = true;
  StaticLeastSquaresOptions op = o;
  op.identification_force_sigma = sigma_f;
  Estimator<Chain1, CImusWithResponse, CNoise, strategies::StaticLeastSquares> plain(chain_noise(), o), prior(chain_noise(), op);
  Estimator<Chain1, CImusStiffer, CNoise, strategies::StaticLeastSquares> plain_stiff(chain_noise(), o), prior_stiff(chain_noise(), op);
  ASSERT_EQ(prior.status(), Status::ok);
  ASSERT_EQ(prior_stiff.status(), Status::ok);
  // a random y_d: the score is the marginal's quadratic form (a dense solve)
  Vec<24> y = random_matrix(24, 1, 31) * 1e-4;
  const Eigen::MatrixXd Rd = chain_noise().R().bottomRightCorner(12, 12);
  const Eigen::MatrixXd psi = CImusWithResponse::static_response();
  const Eigen::VectorXd yd = y.tail<12>();
  const double expected = -0.5 * yd.dot((Rd + sigma_f * sigma_f * psi * psi.transpose()).ldlt().solve(yd));
  ASSERT_EQ(prior.step(y), Status::ok);
  EXPECT_NEAR(prior.last_log_likelihood(), expected, 1e-9 * std::abs(expected));
  // y_d = Psi f with |f| = sigma_f / 5: both hypotheses explain it exactly; the stiffer one
  // needs 50 f, i.e. 10 sigma_f
  const Eigen::Vector3d f = sigma_f / 5.0 * Eigen::Vector3d(0.6, -0.48, 0.64);
  y << Eigen::VectorXd::Zero(12), psi * f;
  for (auto* e : {&plain, &prior}) ASSERT_EQ(e->step(y), Status::ok);
  for (auto* e : {&plain_stiff, &prior_stiff}) ASSERT_EQ(e->step(y), Status::ok);
  EXPECT_NEAR(plain.last_log_likelihood(), plain_stiff.last_log_likelihood(), 1e-6) << "no prior: indistinguishable";
  EXPECT_NEAR(prior.last_log_likelihood(), -0.5 * f.squaredNorm() / (sigma_f * sigma_f), 0.01);
  EXPECT_NEAR(prior_stiff.last_log_likelihood(), -0.5 * (50.0 * f).squaredNorm() / (sigma_f * sigma_f), 0.5);
  // sigma_f must be positive (infinity: no prior)
  for (double bad : {0.0, -1.0, std::numeric_limits<double>::quiet_NaN()}) {
    op.identification_force_sigma = bad;
    EXPECT_EQ(CLS(chain_noise(), op).status(), Status::invalid_argument) << bad;
  }
}

TEST(MomentumObserver, ConvergesToConstantLoad) {
  using ON = NoiseFor<Oscillator, OscillatorImus>;
  using MO = Estimator<Oscillator, OscillatorImus, ON, strategies::MomentumObserver>;
  MomentumObserverOptions o;
  o.observer_gain = 100.0;
  MO mo(diagonal_noise<ON>(1e-6, 1e-10, 1.0), o);
  ASSERT_EQ(mo.status(), Status::ok);
  ReducedTruth<Oscillator, OscillatorImus> truth;
  const Vec<1> f(2.5);
  for (int k = 0; k < 2000; ++k) {
    truth.step(f, Vec<0>{});
    ASSERT_EQ(mo.step(truth.measure()), Status::ok);
  }
  // rho -> U_1^T A_e f, f^ -> f (noise-free measurements)
  EXPECT_LT((mo.core().residual() - Oscillator::Brf() * f).norm(), 1e-6 * (Oscillator::Brf() * f).norm());
  EXPECT_NEAR(mo.force()(0), 2.5, 1e-6);
  // and tracks with the first-order lag 1/K_O: after one time constant of a new load ~63 %
  for (int k = 0; k < 10; ++k) {
    truth.step(Vec<1>(3.5), Vec<0>{});
    mo.step(truth.measure());
  }
  EXPECT_GT(mo.force()(0), 2.5 + 0.55);
  EXPECT_LT(mo.force()(0), 2.5 + 0.72);
  MomentumObserverOptions bad;
  bad.observer_gain = 5000.0;  // K_O T >= 2: unstable
  EXPECT_EQ(MO(diagonal_noise<ON>(1e-6, 1e-10, 1.0), bad).status(), Status::invalid_argument);
}
