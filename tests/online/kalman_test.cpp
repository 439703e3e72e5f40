// AugmentedKalman and SteadyStateKalman (MATH.md §4): DARE convergence, step-force recovery,
// NaN rejection, masking, the exactness of the compressed update, the chi-square gate, and
// noise validation.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <string>

#include "helpers.hpp"
#include "models/oscillator.hpp"
#include "models/synthetic.hpp"
#include "proprio/dynamic.hpp"
#include "proprio/estimator.hpp"
#include "proprio/strategies/augmented_kalman.hpp"
#include "proprio/strategies/steady_state_kalman.hpp"

using namespace proprio;
using namespace proprio_test;

namespace {
using Syn = Synthetic<4, 3, 2>;
using SynImus = SyntheticImus<Syn, 2, true>;
using SynNoise = NoiseFor<Syn, SynImus>;
using SynKF = Estimator<Syn, SynImus, SynNoise, strategies::AugmentedKalman>;
using SynSS = Estimator<Syn, SynImus, SynNoise, strategies::SteadyStateKalman>;
using OscNoise = NoiseFor<Oscillator, OscillatorImus>;
using OscKF = Estimator<Oscillator, OscillatorImus, OscNoise, strategies::AugmentedKalman>;
using OscSS = Estimator<Oscillator, OscillatorImus, OscNoise, strategies::SteadyStateKalman>;

/// The Syn tests' noise, for the sensor set N is made for (SynImus by default).
template <class N = SynNoise>
N syn_noise() { return diagonal_noise<N>(1e-4, 1e-8, 10.0); }
}  // namespace

TEST(SteadyStateKalman, DareSolvedAndValidated) {
  SynSS ss(syn_noise());
  ASSERT_EQ(ss.status(), Status::ok);
  const DareSolution& d = ss.core().dare();
  EXPECT_EQ(d.status, Status::ok);
  EXPECT_LT(d.residual, 1e-10);
  EXPECT_TRUE(is_spd(d.P_prior));
  EXPECT_TRUE(is_spd(d.P_post));
  // one doubling step is not enough: the solver must say so, not hand out a wrong gain
  SteadyStateKalmanOptions o;
  o.max_doubling_iterations = 1;
  SynSS bad(syn_noise(), o);
  EXPECT_EQ(bad.status(), Status::not_converged);
  Vec<24> y = Vec<24>::Zero();
  EXPECT_EQ(bad.step(y, Vec<2>::Zero()), Status::not_initialized);
}

TEST(AugmentedKalman, CovarianceConvergesToDareSolution) {
  // The covariance recursion does not depend on the data: with the gate off, P_k -> P_post.
  AugmentedKalmanOptions o;
  o.gate_probability = 1.0;
  SynKF kf(syn_noise(), o);
  SynSS ss(syn_noise());
  ASSERT_EQ(kf.status(), Status::ok);
  const Vec<24> y = Vec<24>::Zero();
  for (int k = 0; k < 20000; ++k) ASSERT_EQ(kf.step(y, Vec<2>::Zero()), Status::ok);
  const Eigen::MatrixXd P = kf.core().covariance();
  const Eigen::MatrixXd Pss = ss.core().dare().P_post;
  EXPECT_LT((P - Pss).norm() / Pss.norm(), 1e-8);
  // and the gains agree: the same data gives the same estimate once both have converged
  ReducedTruth<Syn, SynImus> truth;
  truth.sigma = 1e-4;
  Vec<2> p;
  Vec<3> f(1.0, -2.0, 0.5);
  double max_diff = 0.0;
  for (int k = 0; k < 4000; ++k) {
    p << std::sin(0.01 * k), std::cos(0.013 * k);
    truth.step(f, p);
    const Vec<24> yk = truth.measure();
    kf.step(yk, p);
    ss.step(yk, p);
    if (k > 3000) max_diff = std::max(max_diff, (kf.core().state() - ss.core().state()).norm());
  }
  EXPECT_LT(max_diff, 1e-6 * kf.core().state().norm());
}

TEST(AugmentedKalman, RecoversStepForce) {
  OscKF kf(diagonal_noise<OscNoise>(1e-5, 1e-10, 50.0));
  OscSS ss(diagonal_noise<OscNoise>(1e-5, 1e-10, 50.0));
  ASSERT_EQ(kf.status(), Status::ok);
  ASSERT_EQ(ss.status(), Status::ok);
  ReducedTruth<Oscillator, OscillatorImus> truth;
  truth.sigma = 1e-5;
  Vec<1> f = Vec<1>::Zero();
  for (int k = 0; k < 3000; ++k) {
    if (k == 500) f(0) = 3.0;
    truth.step(f, Vec<0>{});
    const Vec<6 * 2> y = truth.measure();
    ASSERT_TRUE(advanced(kf.step(y)));
    ASSERT_TRUE(advanced(ss.step(y)));
    if (k == 499) {
      EXPECT_LT(std::abs(kf.force()(0)), 0.1);
    }
  }
  EXPECT_NEAR(kf.force()(0), 3.0, 0.03);
  EXPECT_NEAR(ss.force()(0), 3.0, 0.03);
  EXPECT_LT(std::abs(kf.force()(0) - 3.0), 4.0 * std::sqrt(kf.force_covariance()(0, 0)));
  EXPECT_LT((kf.xi() - truth.xi()).norm(), 1e-3 * truth.xi().norm());
  EXPECT_LT((kf.node_displacements() - Oscillator::U1_out() * truth.xi()).norm(),
            1e-3 * (Oscillator::U1_out() * truth.xi()).norm());
}

namespace {
/// NaN or Inf in y or p: rejected_nan, state and covariance untouched (SteadyStateKalman's fast
/// path finds it through its gate statistic, the other paths by a pass over the input); a finite
/// but huge entry whose statistic overflows is an outlier, not a NaN.
template <class E>
void nan_rejected_state_unchanged() {
  E kf(syn_noise());
  ReducedTruth<Syn, SynImus> truth;
  truth.sigma = 1e-4;
  for (int k = 0; k < 50; ++k) {
    truth.step(Vec<3>(1, 2, 3), Vec<2>(0.1, 0.2));
    kf.step(truth.measure(), Vec<2>(0.1, 0.2));
  }
  const Vec<4 * 2 + 3> X = kf.core().state();
  const Mat<11, 11> P = kf.core().covariance();
  const std::uint64_t steps = kf.core().steps();
  truth.step(Vec<3>(1, 2, 3), Vec<2>(0.1, 0.2));
  Vec<24> y = truth.measure();
  for (int row : {3, 20}) {
    const double v = y(row);
    y(row) = std::numeric_limits<double>::quiet_NaN();
    EXPECT_EQ(kf.step(y, Vec<2>(0.1, 0.2)), Status::rejected_nan) << "row " << row;
    y(row) = std::numeric_limits<double>::infinity();
    EXPECT_EQ(kf.step(y, Vec<2>(0.1, 0.2)), Status::rejected_nan) << "row " << row;
    y(row) = -std::numeric_limits<double>::infinity();
    EXPECT_EQ(kf.step(y, Vec<2>(0.1, 0.2)), Status::rejected_nan) << "row " << row;
    y(row) = v;
  }
  EXPECT_EQ(kf.step(y, Vec<2>(std::nan(""), 0.2)), Status::rejected_nan);
  EXPECT_EQ(kf.step(y, Vec<2>(0.1, std::numeric_limits<double>::infinity())), Status::rejected_nan);
  EXPECT_TRUE((kf.core().state().array() == X.array()).all());
  EXPECT_TRUE((kf.core().covariance().array() == P.array()).all());
  EXPECT_EQ(kf.core().steps(), steps);
  for (double big : {1e200, 1e308}) {  // |w|^2 overflows; 1e308 - (-1e308) overflows in w itself
    E huge = kf;
    Vec<24> yh = y;
    yh(3) = big;
    yh(4) = -big;
    EXPECT_EQ(huge.step(yh, Vec<2>(0.1, 0.2)), Status::outlier_rejected) << big;
    EXPECT_TRUE(huge.core().state().allFinite()) << big;
    E general = kf;  // IMU 1 masked: the general update (rows 3 and 4 are IMU 0's)
    EXPECT_EQ(general.step(yh, Vec<2>(0.1, 0.2), ImuMask::only_missing(1)), Status::outlier_rejected) << big;
    EXPECT_TRUE(general.core().state().allFinite()) << big;
    EXPECT_TRUE(general.core().covariance().allFinite()) << big;
  }
  // NaN in the rows of a masked IMU is not looked at (row 3 is IMU 0's velocity block)
  y(3) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(kf.step(y, Vec<2>(0.1, 0.2), ImuMask::only_missing(0)), Status::masked);
  EXPECT_TRUE(kf.core().state().allFinite());
}
}  // namespace

TEST(AugmentedKalman, NaNRejectedStateUnchanged) { nan_rejected_state_unchanged<SynKF>(); }
TEST(SteadyStateKalman, NaNRejectedStateUnchanged) { nan_rejected_state_unchanged<SynSS>(); }

TEST(AugmentedKalman, MaskedImuEqualsEstimatorWithoutIt) {
  // The masked update must be exactly the update with IMU 1's rows removed (R's marginal block).
  Eigen::MatrixXd A = random_matrix(24, 24, 99);
  SynNoise::RMatrix R = 1e-8 * (A * A.transpose() + 24.0 * Eigen::MatrixXd::Identity(24, 24));
  const SynNoise noise = SynNoise::make(R, SynNoise::QzMatrix::Identity() * 1e-8, SynNoise::CfMatrix::Identity() * 10.0);
  ASSERT_TRUE(noise.valid());
  SynKF kf(noise);
  // reduced set: IMU 0 only, rows [v_0 (0..5); d_0 (12..17)]
  const int keep[12] = {0, 1, 2, 3, 4, 5, 12, 13, 14, 15, 16, 17};
  Eigen::MatrixXd R0(12, 12);
  for (int i = 0; i < 12; ++i)
    for (int j = 0; j < 12; ++j) R0(i, j) = R(keep[i], keep[j]);
  DynamicSensors s0;
  s0.HU1 = SynImus::HU1().topRows(6);
  s0.imus = 1;
  s0.rates = true;
  DynamicEstimator<strategies::AugmentedKalman> one(to_dynamic(model_data<Syn>()), s0,
                                                    DynamicNoise::make(R0, noise.Qz(), noise.Cf()));
  ASSERT_EQ(one.status(), Status::ok);
  ReducedTruth<Syn, SynImus> truth;
  truth.sigma = 1e-4;
  Eigen::VectorXd y0(12);
  for (int k = 0; k < 200; ++k) {
    const Vec<2> p(std::sin(0.05 * k), 0.3);
    truth.step(Vec<3>(1, -1, 2), p);
    Vec<24> y = truth.measure();
    for (int i = 0; i < 12; ++i) y0(i) = y(keep[i]);
    y.segment<6>(6).setConstant(1e9);  // garbage in the masked rows must not matter
    ASSERT_EQ(kf.step(y, p, ImuMask::only_missing(1)), Status::masked);
    ASSERT_EQ(one.step(y0, Eigen::VectorXd(p)), Status::ok);
  }
  EXPECT_LT((kf.core().state() - one.core().state()).norm(), 1e-9 * one.core().state().norm());
  EXPECT_LT((kf.core().covariance() - one.core().covariance()).norm(), 1e-9 * one.core().covariance().norm());
  // every IMU masked: prediction only
  SynKF copy = kf;
  EXPECT_EQ(kf.step(Vec<24>::Zero(), Vec<2>::Zero(), ImuMask{3u}), Status::predict_only);
  const Vec<11> Xp = copy.core().state();
  Vec<8> zp = Syn::A1() * Xp.head<8>() + Syn::Af() * Xp.tail<3>();
  EXPECT_LT((kf.core().state().head<8>() - zp).norm(), 1e-14 * zp.norm() + 1e-300);
}

namespace {
/// 500 noisy samples of the Syn truth (constant force, two chambers) seen by the sensor set
/// Imus, for comparing two evaluations of the same filter: `step(k, y, p)` steps both and checks them.
template <class Imus = SynImus, class Step>
void same_samples(Step&& step) {
  ReducedTruth<Syn, Imus> truth;
  truth.sigma = 1e-4;
  for (int k = 0; k < 500; ++k) {
    const Vec<2> p(0.2, std::cos(0.02 * k));
    truth.step(Vec<3>(0.5, 0.0, -1.0), p);
    step(k, truth.measure(), p);
  }
}

/// The compressed update against the general one (compress_measurement = false) on the same
/// samples: every statistic, log-likelihood, estimate and covariance equal to rounding.
template <class Imus>
void compressed_update_is_exact() {
  using N = NoiseFor<Syn, Imus>;
  using KF = Estimator<Syn, Imus, N, strategies::AugmentedKalman>;
  AugmentedKalmanOptions fast, general;
  fast.compute_likelihood = general.compute_likelihood = true;
  general.compress_measurement = false;
  KF a(syn_noise<N>(), fast), b(syn_noise<N>(), general);
  same_samples<Imus>([&](int, const auto& y, const Vec<2>& p) {
    ASSERT_EQ(a.step(y, p), Status::ok);
    ASSERT_EQ(b.step(y, p), Status::ok);
    ASSERT_NEAR(a.core().last_nis(), b.core().last_nis(), 1e-8 * b.core().last_nis());
    ASSERT_NEAR(a.last_log_likelihood(), b.last_log_likelihood(), 1e-8 * std::abs(b.last_log_likelihood()));
  });
  EXPECT_LT((a.core().state() - b.core().state()).norm(), 1e-10 * b.core().state().norm());
  EXPECT_LT((a.core().covariance() - b.core().covariance()).norm(), 1e-10 * b.core().covariance().norm());
}
}  // namespace

TEST(AugmentedKalman, CompressedUpdateIsExact) { compressed_update_is_exact<SynImus>(); }

// IMUs without rates: the compressed block is xi alone (entries r .. 2r - 1 of X, not the
// leading ones), the rest of the fast path as with rates.
TEST(AugmentedKalman, CompressedUpdateIsExactWithoutRates) { compressed_update_is_exact<SyntheticImus<Syn, 2, false>>(); }

namespace {
bool exactly_symmetric(const Eigen::MatrixXd& P) { return (P.array() == P.transpose().array()).all(); }
}  // namespace

TEST(AugmentedKalman, FastUpdateAgreesWithJosephUpdateAcrossAJump) {
  // The compressed update (P^- - V V^T, V = G L^-T, update_compressed()) against the general
  // Joseph-form update on the full measurement, through a jump of the state (rejections, then
  // the re-convergence). Every status equal, P exactly
  // symmetric after every step (ok, rejected and predict-only steps) on both paths, the estimates
  // and covariances close, P positive definite at the end.
  AugmentedKalmanOptions fast, joseph;
  joseph.compress_measurement = false;
  SynKF a(syn_noise(), fast), b(syn_noise(), joseph);
  ReducedTruth<Syn, SynImus> truth;
  truth.sigma = 1e-4;
  int rejected = 0;
  double worst_x = 0.0, worst_p = 0.0;
  for (int k = 0; k < 1200; ++k) {
    const Vec<2> p(0.2, std::cos(0.02 * k));
    if (k == 600) truth.Z *= -1.0;  // the jump
    truth.step(Vec<3>(0.5, 0.0, -1.0), p);
    const Vec<24> y = truth.measure();
    const ImuMask mask = (k % 173 == 11) ? ImuMask{3u} : ImuMask{};  // some predict-only steps
    const Status sa = a.step(y, p, mask), sb = b.step(y, p, mask);
    ASSERT_EQ(sa, sb) << "step " << k;
    rejected += sa == Status::outlier_rejected;
    ASSERT_TRUE(exactly_symmetric(a.core().covariance())) << "step " << k;
    ASSERT_TRUE(exactly_symmetric(b.core().covariance())) << "step " << k;
    const Eigen::VectorXd xa = a.core().state(), xb = b.core().state();
    worst_x = std::max(worst_x, (xa - xb).norm() / xb.norm());
    worst_p = std::max(worst_p, (a.core().covariance() - b.core().covariance()).norm() / b.core().covariance().norm());
  }
  EXPECT_GE(rejected, 5);  // the jump trips the gate on both paths alike (13 samples, measured)
  auto sci = [](double v) {
    std::ostringstream o;
    o << std::scientific << v;
    return o.str();
  };
  RecordProperty("worst_state_difference", sci(worst_x));
  RecordProperty("worst_covariance_difference", sci(worst_p));
  // the forced update right after the jump is ill-conditioned (P^- inflated by the innovation
  // statistic); the two evaluations differ most there
  EXPECT_LT(worst_x, 1e-7);
  EXPECT_LT(worst_p, 1e-9);
  EXPECT_TRUE(is_spd(a.core().covariance()));
}

namespace {
/// A gated sample on the fast path of a Kalman strategy leaves exactly the prediction (state and,
/// for AugmentedKalman, covariance: the predict-only step of a copy); the next sample updates.
template <class E>
void rejected_sample_leaves_the_prediction() {
  E kf(syn_noise());
  ASSERT_EQ(kf.status(), Status::ok);
  ReducedTruth<Syn, SynImus> truth;
  truth.sigma = 1e-4;
  const Vec<2> p(0.1, 0.0);
  for (int k = 0; k < 300; ++k) {
    truth.step(Vec<3>(1, 0, 0), p);
    ASSERT_EQ(kf.step(truth.measure(), p), Status::ok);
  }
  E pred = kf;
  ASSERT_EQ(pred.step(Vec<24>::Zero(), p, ImuMask{3u}), Status::predict_only);
  truth.step(Vec<3>(1, 0, 0), p);
  Vec<24> y = truth.measure();
  y(20) -= 0.3;
  ASSERT_EQ(kf.step(y, p), Status::outlier_rejected);
  EXPECT_EQ(kf.core().rejections(), 1u);
  EXPECT_TRUE((kf.core().state().array() == pred.core().state().array()).all());
  EXPECT_TRUE((kf.core().covariance().array() == pred.core().covariance().array()).all());
  truth.step(Vec<3>(1, 0, 0), p);
  EXPECT_EQ(kf.step(truth.measure(), p), Status::ok);
}
}  // namespace

TEST(AugmentedKalman, RejectedSampleLeavesThePrediction) { rejected_sample_leaves_the_prediction<SynKF>(); }

namespace {
template <Transition T>
using SynCore = strategies::AugmentedKalman::core<Syn::r, Syn::q, Syn::p, 6 * SynImus::imus, SynKF::ny, Syn::outputs, T>;
}  // namespace

TEST(AugmentedKalman, PmiPredictionEqualsGenericPrediction) {
  // predict_pmi() (r x^2 + r^2 x multiply-adds) against the blockwise F P F^T, each the only
  // prediction its core compiles (Transition::pmi, Transition::general), on a PMI model and on
  // masked samples too (the prediction is shared by both update paths).
  SynCore<Transition::pmi> a;
  SynCore<Transition::general> b;
  const auto m = model_data<Syn>();
  const auto s = sensor_data<SynImus>();
  ASSERT_EQ(a.init(m, s, syn_noise(), AugmentedKalmanOptions{}), Status::ok);
  ASSERT_EQ(b.init(m, s, syn_noise(), AugmentedKalmanOptions{}), Status::ok);
  ASSERT_TRUE(a.pmi_prediction());
  ASSERT_FALSE(b.pmi_prediction());
  same_samples([&](int k, const Vec<24>& y, const Vec<2>& p) {
    const ImuMask mask = (k % 50 == 7) ? ImuMask::only_missing(1) : ImuMask{};
    ASSERT_EQ(a.step(y, p, mask), b.step(y, p, mask)) << "step " << k;
  });
  EXPECT_LT((a.state() - b.state()).norm(), 1e-10 * b.state().norm());
  EXPECT_LT((a.covariance() - b.covariance()).norm(), 1e-10 * b.covariance().norm());
  // a model that does not declare it (the oscillator) is found to be PMI at construction
  static_assert(transition_of<Syn>() == Transition::pmi && transition_of<Oscillator>() == Transition::unknown);
  OscKF detected(diagonal_noise<OscNoise>(1e-4, 1e-8, 10.0));
  ASSERT_EQ(detected.status(), Status::ok);
  EXPECT_TRUE(detected.core().pmi_prediction());
}

TEST(AugmentedKalman, TransitionWithoutThePmiStructureIsNotMistakenForOne) {
  auto m = model_data<Syn>();
  EXPECT_TRUE(pmi_structured(m));
  m.A1(4, 1) += 1e-6;  // lower-left block (xi row) of A1
  EXPECT_FALSE(pmi_structured(m));
  // a core compiled for the PMI prediction refuses it; the detecting one takes the generic
  SynCore<Transition::pmi> pmi;
  EXPECT_EQ(pmi.init(m, sensor_data<SynImus>(), syn_noise(), AugmentedKalmanOptions{}), Status::invalid_model);
  EXPECT_EQ(pmi.step(Vec<24>::Zero(), Vec<2>::Zero(), ImuMask{}), Status::not_initialized);
  SynCore<Transition::unknown> detect;
  ASSERT_EQ(detect.init(m, sensor_data<SynImus>(), syn_noise(), AugmentedKalmanOptions{}), Status::ok);
  EXPECT_FALSE(detect.pmi_prediction());
  m = model_data<Syn>();
  m.Af(7, 2) += 1e-9;  // lower half of Af (tolerance: 1e-12 of the largest entry of A1, Af, Ap)
  EXPECT_FALSE(pmi_structured(m));
}

TEST(SteadyStateKalman, CompressedStepIsExact) {
  SteadyStateKalmanOptions fast, full;
  fast.compute_likelihood = full.compute_likelihood = true;
  full.compress_measurement = false;
  SynSS a(syn_noise(), fast), b(syn_noise(), full);
  ASSERT_EQ(a.status(), Status::ok);
  same_samples([&](int k, Vec<24> y, const Vec<2>& p) {
    if (k == 300) y(3) += 1.0;  // an outlier: both gates must fire
    ASSERT_EQ(a.step(y, p), b.step(y, p)) << "step " << k;
    // the whole nu^T S^-1 nu enters the likelihood on both paths; the fast path's gate tests its
    // in-range part only (steady_state_kalman.hpp), never more than the whole
    ASSERT_NEAR(a.core().last_log_likelihood(), b.core().last_log_likelihood(),
                1e-8 * std::abs(b.core().last_log_likelihood()));
    ASSERT_LE(a.core().last_nis(), b.core().last_nis() * (1.0 + 1e-8));
  });
  EXPECT_EQ(a.core().rejections(), 1u);
  EXPECT_LT((a.core().state() - b.core().state()).norm(), 1e-10 * b.core().state().norm());
}

TEST(SteadyStateKalman, FastPathGatesOnThePartThatMovesTheState) {
  // A disturbance d with K d = 0 (orthogonal to the measurement's range, R = sigma^2 I) changes
  // nothing in the steady-state estimate: the fast path takes the sample, the same estimate as
  // without d, while the full statistic of the general path rejects it.
  SteadyStateKalmanOptions full;
  full.compress_measurement = false;
  SynSS a(syn_noise()), b(syn_noise(), full);
  same_samples([&](int k, const Vec<24>& y, const Vec<2>& p) {
    if (k < 499) {
      ASSERT_EQ(a.step(y, p), Status::ok) << "step " << k;
      ASSERT_EQ(b.step(y, p), Status::ok) << "step " << k;
      return;
    }
    const Eigen::MatrixXd Kt = a.core().gain().transpose();
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(Kt, Eigen::ComputeFullU);
    const Eigen::Index rank = (svd.singularValues().array() > 1e-9 * svd.singularValues()(0)).count();
    ASSERT_EQ(rank, 8);  // 2r: the compressed rows [xi'; xi]
    const Eigen::MatrixXd U = svd.matrixU().leftCols(rank);
    Vec<24> d = Vec<24>::LinSpaced(-1.0, 2.0);
    d -= U * (U.transpose() * d);
    d *= 0.05 / d.norm();  // 500 sigma
    SynSS plain = a;
    ASSERT_EQ(plain.step(y, p), Status::ok);
    EXPECT_EQ(a.step(y + d, p), Status::ok);
    EXPECT_LT((a.core().state() - plain.core().state()).norm(), 1e-9 * plain.core().state().norm());
    EXPECT_NEAR(a.core().last_nis(), plain.core().last_nis(), 1e-6 * plain.core().last_nis());
    EXPECT_EQ(b.step(y + d, p), Status::outlier_rejected);
  });
}

TEST(AugmentedKalman, GateRejectsOutliersAndCounts) {
  SynKF kf(syn_noise());
  ReducedTruth<Syn, SynImus> truth;
  truth.sigma = 1e-4;
  for (int k = 0; k < 300; ++k) {
    truth.step(Vec<3>(1, 0, 0), Vec<2>::Zero());
    ASSERT_EQ(kf.step(truth.measure(), Vec<2>::Zero()), Status::ok);
  }
  EXPECT_EQ(kf.rejections(), 0u);
  SynKF pred = kf;
  pred.step(Vec<24>::Zero(), Vec<2>::Zero(), ImuMask{3u});  // the prediction alone
  truth.step(Vec<3>(1, 0, 0), Vec<2>::Zero());
  Vec<24> y = truth.measure();
  y(15) += 0.5;  // a 5000-sigma glitch on one row
  EXPECT_EQ(kf.step(y, Vec<2>::Zero()), Status::outlier_rejected);
  EXPECT_EQ(kf.rejections(), 1u);
  EXPECT_TRUE((kf.core().state().array() == pred.core().state().array()).all());
  // a persistent change is accepted after max_consecutive_rejections
  int rejected = 0;
  while (rejected < 100 && kf.step(y, Vec<2>::Zero()) == Status::outlier_rejected) ++rejected;
  EXPECT_EQ(rejected, AugmentedKalmanOptions{}.max_consecutive_rejections - 1);
  EXPECT_EQ(kf.rejections(), static_cast<std::uint64_t>(AugmentedKalmanOptions{}.max_consecutive_rejections + 1));
}

// A real new contact (a force step) on a settled filter whose random walk is slow (small C_f):
// the gate rejects max_consecutive_rejections samples, then the forced update inflates P^- (see
// augmented_kalman.hpp) and the filter re-converges at once. Without the inflation it stays
// overconfident and rejects most of the following samples (about 950 of 2000, measured).
void persistent_change_reconverges(bool compress) {
  AugmentedKalmanOptions o;
  o.compress_measurement = compress;
  SynKF kf(diagonal_noise<SynNoise>(1e-4, 1e-14, 1e-8), o);
  ASSERT_EQ(kf.status(), Status::ok);
  ReducedTruth<Syn, SynImus> truth;
  truth.sigma = 1e-4;
  const Vec<2> p(0.1, 0.2);
  for (int k = 0; k < 1000; ++k) {
    truth.step(Vec<3>::Zero(), p);
    ASSERT_EQ(kf.step(truth.measure(), p), Status::ok) << "settling, step " << k;
  }
  const Vec<3> f(0.5, -0.3, 0.8);
  const int nmax = o.max_consecutive_rejections;
  for (int k = 0; k < 2000; ++k) {
    truth.step(f, p);
    const Status st = kf.step(truth.measure(), p);
    if (k < nmax) {
      ASSERT_EQ(st, Status::outlier_rejected) << "step " << k << " after the change";
    } else {  // k == nmax is the forced update
      ASSERT_EQ(st, Status::ok) << "step " << k << " after the change";
      if (k >= nmax + 5) {
        ASSERT_LT((kf.force() - f).norm(), 0.05 * f.norm()) << "step " << k;
      }
    }
  }
  EXPECT_EQ(kf.rejections(), static_cast<std::uint64_t>(nmax + 1));  // the forced sample counts too
  EXPECT_TRUE(is_spd(kf.core().covariance()));
}

TEST(AugmentedKalman, ForcedUpdateAfterPersistentChangeReconverges) { persistent_change_reconverges(true); }
TEST(AugmentedKalman, ForcedUpdateReconvergesOnTheGeneralPath) { persistent_change_reconverges(false); }

TEST(SteadyStateKalman, ReacquiresAfterAJumpOfTheState) {
  // The benchmark's failure: samples that jump (its input sequence wraps around) trip the gate;
  // with one forced update per max_consecutive_rejections + 1 samples the constant-gain filter
  // diverged geometrically. Now it takes every sample after the forced one until the gate passes.
  SynSS ss(syn_noise());
  ASSERT_EQ(ss.status(), Status::ok);
  ReducedTruth<Syn, SynImus> truth;
  truth.sigma = 1e-4;
  const Vec<3> f(0.5, -0.3, 0.8);
  auto p_at = [](int k) { return Vec<2>(std::sin(0.01 * k), std::cos(0.013 * k)); };
  for (int k = 0; k < 1000; ++k) {
    truth.step(f, p_at(k));
    ASSERT_TRUE(advanced(ss.step(truth.measure(), p_at(k))));
  }
  truth.Z *= -1.0;  // the jump
  const int nmax = SteadyStateKalmanOptions{}.max_consecutive_rejections;
  for (int k = 1000; k < 1600; ++k) {
    truth.step(f, p_at(k));
    const Status st = ss.step(truth.measure(), p_at(k));
    if (k < 1000 + nmax) {
      ASSERT_EQ(st, Status::outlier_rejected) << "step " << k;
    } else {
      ASSERT_EQ(st, Status::ok) << "step " << k;
    }
  }
  EXPECT_EQ(ss.core().rejections(), static_cast<std::uint64_t>(nmax + 1));
  EXPECT_LT((ss.force() - f).norm(), 0.05 * f.norm());
  EXPECT_LT((ss.xi() - truth.xi()).norm(), 1e-2 * truth.xi().norm());
}

TEST(SteadyStateKalman, RejectedSampleLeavesThePrediction) { rejected_sample_leaves_the_prediction<SynSS>(); }

TEST(Noise, ValidatedAtConstruction) {
  SynNoise::RMatrix R = SynNoise::RMatrix::Identity();
  R(0, 0) = -1.0;
  EXPECT_EQ(SynNoise::make(R, SynNoise::QzMatrix::Identity(), SynNoise::CfMatrix::Identity()).status(), Status::invalid_noise);
  R = SynNoise::RMatrix::Identity();
  R(0, 1) = 0.5;  // not symmetric
  EXPECT_EQ(SynNoise::make(R, SynNoise::QzMatrix::Identity(), SynNoise::CfMatrix::Identity()).status(), Status::invalid_noise);
  R(0, 1) = 0.0;
  SynNoise::CfMatrix Cf = SynNoise::CfMatrix::Identity();
  Cf(2, 2) = std::nan("");
  const SynNoise bad = SynNoise::make(R, SynNoise::QzMatrix::Identity(), Cf);
  EXPECT_EQ(bad.status(), Status::invalid_noise);
  SynKF kf(bad);
  EXPECT_EQ(kf.status(), Status::invalid_noise);
  EXPECT_EQ(kf.step(Vec<24>::Zero(), Vec<2>::Zero()), Status::not_initialized);
  EXPECT_EQ(SynKF(SynNoise{}).status(), Status::invalid_noise);
  // truncation term (MATH.md §6): adds H U_2 Sigma_2 U_2^T H^T to the displacement block only
  SynNoise n = syn_noise();
  const Eigen::MatrixXd hu2 = random_matrix(12, 2, 5);
  const Eigen::Vector2d sig(0.3, 0.1);
  ASSERT_EQ(n.add_truncation_term(MeasurementLayout{2, true}, hu2, sig, 2.0), Status::ok);
  const Eigen::MatrixXd expected = 1e-8 * Eigen::MatrixXd::Identity(12, 12) + 2.0 * hu2 * sig.asDiagonal() * hu2.transpose();
  EXPECT_LT((n.R().bottomRightCorner(12, 12) - expected).norm(), 1e-15);
  EXPECT_EQ((n.R().topLeftCorner(12, 12) - 1e-8 * Eigen::MatrixXd::Identity(12, 12)).norm(), 0.0);
  EXPECT_EQ(n.add_truncation_term(MeasurementLayout{2, true}, hu2, Eigen::Vector3d(1, 1, 1), 1.0), Status::size_mismatch);
  // model error (a generated model_error_R()): added to R over every row
  SynNoise e = syn_noise();
  const Eigen::MatrixXd F = random_matrix(24, 3, 6);
  ASSERT_EQ(e.add_model_error(F * F.transpose()), Status::ok);
  EXPECT_LT((e.R() - syn_noise().R() - F * F.transpose()).norm(), 1e-15);
  EXPECT_EQ(e.add_model_error(random_matrix(24, 12, 7)), Status::size_mismatch);
  EXPECT_EQ(e.add_model_error(-1e3 * Eigen::MatrixXd::Identity(24, 24)), Status::invalid_noise);
}

TEST(Estimator, DynamicSizeMismatchIsAStatus) {
  DynamicEstimator<strategies::AugmentedKalman> d(to_dynamic(model_data<Syn>()), to_dynamic(sensor_data<SynImus>()),
                                                  DynamicNoise::make(syn_noise().R(), syn_noise().Qz(), syn_noise().Cf()));
  ASSERT_EQ(d.status(), Status::ok);
  EXPECT_EQ(d.step(Eigen::VectorXd::Zero(23), Eigen::VectorXd::Zero(2)), Status::size_mismatch);
  EXPECT_EQ(d.step(Eigen::VectorXd::Zero(24), Eigen::VectorXd::Zero(1)), Status::size_mismatch);
  DynamicNoise wrong = DynamicNoise::make(Eigen::MatrixXd::Identity(12, 12), syn_noise().Qz(), syn_noise().Cf());
  DynamicEstimator<strategies::AugmentedKalman> w(to_dynamic(model_data<Syn>()), to_dynamic(sensor_data<SynImus>()), wrong);
  EXPECT_EQ(w.status(), Status::size_mismatch);
}

TEST(SteadyStateKalman, MeasurementNoLargerThanItsCompressionHasNoResidualRows) {
  // r = 6, one IMU with rates: 12 rows compress to the 12 rows of [xi'; xi], so L_w^T has no
  // rows at compile time (NW = 0) in both filters' fast paths; found by the benchmarks' full
  // grid (sum_of_squares() took a 4-segment of the empty residual).
  using Syn6 = Synthetic<6, 3, 2>;
  using Imu1 = SyntheticImus<Syn6, 1, true>;
  using Noise1 = NoiseFor<Syn6, Imu1>;
  static_assert(detail::SteadyStateKalmanCore<6, 3, 2, 6, 12, 1>::NW == 0, "no residual rows");
  SteadyStateKalmanOptions likelihood;
  likelihood.compute_likelihood = true;
  Estimator<Syn6, Imu1, Noise1, strategies::SteadyStateKalman> ss(diagonal_noise<Noise1>(1e-4, 1e-8, 10.0), likelihood);
  Estimator<Syn6, Imu1, Noise1, strategies::AugmentedKalman> kf(diagonal_noise<Noise1>(1e-4, 1e-8, 10.0));
  ASSERT_EQ(ss.status(), Status::ok);
  ASSERT_EQ(kf.status(), Status::ok);
  ReducedTruth<Syn6, Imu1> truth;
  truth.sigma = 1e-4;
  const Vec<3> f(0.5, 0.0, -1.0);
  for (int k = 0; k < 400; ++k) {
    const Vec<2> p(0.2, std::cos(0.02 * k));
    truth.step(f, p);
    const Vec<12> y = truth.measure();
    ASSERT_EQ(ss.step(y, p), Status::ok) << "step " << k;
    ASSERT_EQ(kf.step(y, p), Status::ok) << "step " << k;
  }
  EXPECT_LT((ss.core().force() - f).norm(), 0.05 * f.norm());
  EXPECT_LT((kf.core().force() - f).norm(), 0.05 * f.norm());
  EXPECT_TRUE(std::isfinite(ss.core().last_log_likelihood()));
}
