// Full-order simulator (MATH.md §2): PMI energy behaviour, static limit, agreement with an
// independent dense implementation, the random input scenario, and the ground-truth files.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <unsupported/Eigen/FFT>

#include "proprio/codegen/error.hpp"
#include "proprio/codegen/mesh.hpp"
#include "proprio/codegen/recordings.hpp"
#include "proprio/codegen/robot.hpp"
#include "proprio/codegen/simulate.hpp"
#include "sim_test_models.hpp"
#include "support/scratch_files.hpp"

namespace pc = proprio::codegen;
using pc::SparseMatrix;

// Counting allocator for Pmi.StepDoesNotAllocate: on glibc, an executable that defines malloc,
// calloc and realloc interposes them for every library it loads (Eigen, libstdc++'s operator
// new, CHOLMOD), so every heap allocation during a step is seen.
#ifdef __GLIBC__
extern "C" void* __libc_malloc(std::size_t);
extern "C" void* __libc_calloc(std::size_t, std::size_t);
extern "C" void* __libc_realloc(void*, std::size_t);
namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
}  // namespace
extern "C" void* malloc(std::size_t size) noexcept {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(size);
}
extern "C" void* calloc(std::size_t count, std::size_t size) noexcept {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(count, size);
}
extern "C" void* realloc(void* pointer, std::size_t size) noexcept {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(pointer, size);
}
#endif

namespace {

/// A clamped chain of n masses and springs (k to the wall at the first mass) with a
/// non-diagonal SPD mass matrix (a consistent-mass-like tridiagonal coupling).
struct Chain {
  SparseMatrix M, K;
};
Chain chain(int n, double k = 100.0, double m = 0.01) {
  std::vector<Eigen::Triplet<double>> kt, mt;
  for (int i = 0; i < n; ++i) {
    kt.emplace_back(i, i, i + 1 < n ? 2 * k : k);
    mt.emplace_back(i, i, 4 * m / 6);
    if (i + 1 < n) {
      kt.emplace_back(i, i + 1, -k);
      kt.emplace_back(i + 1, i, -k);
      mt.emplace_back(i, i + 1, m / 6);
      mt.emplace_back(i + 1, i, m / 6);
    }
  }
  Chain c;
  c.M.resize(n, n);
  c.M.setFromTriplets(mt.begin(), mt.end());
  c.K.resize(n, n);
  c.K.setFromTriplets(kt.begin(), kt.end());
  return c;
}

Eigen::VectorXd random_vector(int n, std::uint64_t seed, double scale) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, scale);
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v(i) = normal(rng);
  return v;
}

std::filesystem::path fresh_dir(const std::string& name) {
  static const proprio::test::ScratchFolder dir("proprio_sim_test");
  return dir / name;
}

}  // namespace

TEST(Pmi, ZeroInputEnergyNeverIncreasesAndDecaysWithDamping) {
  const int n = 60;
  const Chain c = chain(n);
  const double alpha = 0.5, beta = 1e-4;
  const SparseMatrix C = alpha * c.M + beta * c.K;
  pc::PmiSimulator sim(c.M, C, c.K, 1e-3);
  sim.set_state(random_vector(n, 1, 1e-3), random_vector(n, 2, 1e-2));
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n);
  const double e0 = sim.energy();
  ASSERT_GT(e0, 0.0);
  double previous = e0;
  for (int k = 0; k < 10000; ++k) {
    const Eigen::VectorXd v_before = sim.v();
    sim.step_load(zero);
    const double e = sim.energy();
    ASSERT_LE(e, previous * (1.0 + 1e-13)) << "energy increased at step " << k;
    // Exact discrete power balance (MATH.md §2): E_{k+1} - E_k = -T vbar^T C vbar.
    const Eigen::VectorXd vbar = 0.5 * (v_before + sim.v());
    const double dissipated = 1e-3 * vbar.dot(C * vbar);
    ASSERT_NEAR(previous - e, dissipated, 1e-12 * e0) << "step " << k;
    previous = e;
  }
  EXPECT_LT(previous, 0.5 * e0);  // it does decay: alpha = 0.5 /s over 10 s
  EXPECT_EQ(sim.steps(), 10000);
  EXPECT_DOUBLE_EQ(sim.time(), 10.0);
}

TEST(Pmi, ZeroInputEnergyConservedWithoutDamping) {
  const int n = 60;
  const Chain c = chain(n);
  const SparseMatrix C(n, n);
  pc::PmiSimulator sim(c.M, C, c.K, 1e-3);
  sim.set_state(random_vector(n, 3, 1e-3), random_vector(n, 4, 1e-2));
  const double e0 = sim.energy();
  const Eigen::VectorXd x0 = sim.x();
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n);
  double worst = 0.0;
  for (int k = 0; k < 10000; ++k) {
    sim.step_load(zero);
    worst = std::max(worst, std::abs(sim.energy() - e0));
  }
  // Round-off only: a wrong PMI coefficient would gain or lose O(T^2 w^2) per step.
  EXPECT_LT(worst, 1e-10 * e0);
  EXPECT_GT((sim.x() - x0).norm(), 1e-2 * x0.norm());  // it did move
}

TEST(Pmi, ConstantLoadConvergesToStaticSolution) {
  // The mass-spring network on a cube, with Rayleigh damping, through the FemModel interface:
  // u = A_e f + B_p p held constant, x -> K^{-1} u, v -> 0.
  const pc::FemModel model = pc::test::spring_model(pc::test::cube_mesh(true), 100.0, 0.01, 10.0, 1e-3);
  pc::PmiSimulator sim(model, 0);
  const Eigen::Vector3d f(0.3, -0.2, 0.5);
  Eigen::VectorXd p(1);
  p << 2000.0;
  for (int k = 0; k < 5000; ++k) sim.step(f, p);
  const Eigen::VectorXd u = model.contacts[0].A_e * f + model.B_p * p;
  const Eigen::MatrixXd K = Eigen::MatrixXd(model.K);
  const Eigen::VectorXd x_static = K.llt().solve(u);
  EXPECT_LT((sim.x() - x_static).norm(), 1e-9 * x_static.norm());
  EXPECT_LT(sim.v().norm(), 1e-7 * x_static.norm());
  EXPECT_LT((sim.load() - u).norm(), 1e-15 * u.norm());

  // Contact case 1 is twice case 0; -1 is no contact force.
  sim.set_contact_case(1);
  for (int k = 0; k < 5000; ++k) sim.step(f, Eigen::VectorXd::Zero(1));
  EXPECT_LT((sim.x() - K.llt().solve(Eigen::VectorXd(2.0 * (model.contacts[0].A_e * f)))).norm(),
            1e-9 * x_static.norm());
  sim.set_contact_case(-1);
  for (int k = 0; k < 8000; ++k) sim.step(f, Eigen::VectorXd::Zero(1));
  EXPECT_LT(sim.x().norm(), 1e-9 * x_static.norm());
  sim.reset();
  EXPECT_EQ(sim.x().norm(), 0.0);
  EXPECT_EQ(sim.steps(), 0);
}

TEST(Pmi, MatchesIndependentDenseMidpointImplementation) {
  // Reference: the midpoint rule as one dense 2n x 2n system in (x_{k+1}, v_{k+1}),
  //   M (v+ - v)/T + C (v+ + v)/2 + K (x+ + x)/2 = u,   x+ - x - T/2 (v+ + v) = 0,
  // solved by LU: independent of the M1/M2 form and of CHOLMOD.
  const int n = 24;
  const double T = 2e-3;
  Chain c = chain(n, 50.0, 0.02);
  // A denser M and K: add a random SPD coupling so every entry is exercised.
  Eigen::MatrixXd R = Eigen::MatrixXd::Random(n, n);
  const Eigen::MatrixXd Md = Eigen::MatrixXd(c.M) + 1e-3 * R * R.transpose() / n;
  const Eigen::MatrixXd Kd = Eigen::MatrixXd(c.K) + 5.0 * R.transpose() * R / n;
  const Eigen::MatrixXd Cd = 0.7 * Md + 2e-4 * Kd;
  const SparseMatrix M = Md.sparseView(), K = Kd.sparseView(), C = Cd.sparseView();
  pc::PmiSimulator sim(M, C, K, T);

  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(2 * n, 2 * n);
  A.topLeftCorner(n, n) = 0.5 * Kd;
  A.topRightCorner(n, n) = Md / T + 0.5 * Cd;
  A.bottomLeftCorner(n, n).setIdentity();
  A.bottomRightCorner(n, n) = -0.5 * T * Eigen::MatrixXd::Identity(n, n);
  const Eigen::PartialPivLU<Eigen::MatrixXd> lu(A);
  Eigen::VectorXd x = random_vector(n, 5, 1e-3), v = random_vector(n, 6, 1e-2);
  sim.set_state(x, v);
  double scale = x.cwiseAbs().maxCoeff(), worst = 0.0;
  for (int k = 0; k < 500; ++k) {
    const Eigen::VectorXd u = random_vector(n, 100 + static_cast<std::uint64_t>(k), 0.05);
    Eigen::VectorXd rhs(2 * n);
    rhs.head(n) = u + Md * v / T - 0.5 * Cd * v - 0.5 * Kd * x;
    rhs.tail(n) = x + 0.5 * T * v;
    const Eigen::VectorXd next = lu.solve(rhs);
    x = next.head(n);
    v = next.tail(n);
    sim.step_load(u);
    scale = std::max(scale, x.cwiseAbs().maxCoeff());
    worst = std::max(worst, (sim.x() - x).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 1e-12 * scale);
  EXPECT_GT(scale, 0.0);
}

TEST(Pmi, StepDoesNotAllocate) {
#ifndef __GLIBC__
  GTEST_SKIP() << "allocation counting needs glibc's malloc interposition";
#else
  const pc::FemModel model = pc::test::spring_model(pc::test::cube_mesh(true), 100.0, 0.01, 1.0, 1e-4);
  pc::PmiSimulator sim(model, 0);
  const Eigen::Vector3d f(0.1, 0.2, 0.3);
  const Eigen::VectorXd p = Eigen::VectorXd::Constant(1, 500.0);
  const Eigen::VectorXd u = Eigen::VectorXd::Constant(model.n(), 1e-3);
  sim.step(f, p);  // the first solve allocates CHOLMOD's reused workspace
  g_allocations = 0;
  g_counting = true;
  for (int k = 0; k < 100; ++k) sim.step(f, p);
  for (int k = 0; k < 100; ++k) sim.step_load(u);
  sim.set_contact_case(1);
  for (int k = 0; k < 100; ++k) sim.step(f, p);
  const double e = sim.energy();
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_GT(e, 0.0);
  // The counter works: a heap vector is seen.
  g_counting = true;
  const Eigen::VectorXd copy = sim.x() + sim.v();
  g_counting = false;
  EXPECT_GT(g_allocations.load(), 0);
  EXPECT_EQ(copy.size(), model.n());
#endif
}

TEST(Pmi, RejectsBadInput) {
  const pc::FemModel model = pc::test::spring_model(pc::test::cube_mesh(false));
  EXPECT_THROW(pc::PmiSimulator(model, 2), pc::ModelError);   // only cases 0, 1
  EXPECT_THROW(pc::PmiSimulator(model, -2), pc::ModelError);
  pc::PmiSimulator sim(model, 0);
  EXPECT_THROW(sim.step(Eigen::Vector3d::Zero(), Eigen::VectorXd::Zero(2)), pc::Error);  // 1 chamber
  EXPECT_THROW(sim.step_load(Eigen::VectorXd::Zero(model.n() + 1)), pc::Error);
  EXPECT_THROW(sim.set_state(Eigen::VectorXd::Zero(3), Eigen::VectorXd::Zero(3)), pc::Error);
  // An indefinite "mass" makes M1 indefinite: a clear error, not a garbage run.
  const SparseMatrix negative_M = -1.0 * model.M;
  EXPECT_THROW(pc::PmiSimulator(negative_M, SparseMatrix(model.n(), model.n()), model.K, 1e-3), pc::Error);
  EXPECT_THROW(pc::PmiSimulator(model.M, SparseMatrix(model.n(), model.n()), model.K, 0.0), pc::Error);
  EXPECT_THROW(pc::PmiSimulator(model.M, SparseMatrix(3, 3), model.K, 1e-3), pc::Error);
  try {
    pc::PmiSimulator(negative_M, SparseMatrix(model.n(), model.n()), model.K, 1e-3);
  } catch (const pc::Error& e) {
    EXPECT_NE(std::string(e.what()).find("not positive definite"), std::string::npos) << e.what();
  }
}

TEST(Butterworth, UnitDcGainHalfPowerAtCutoffAndExactNoiseGain) {
  const double fs = 1000.0, fc = 7.0;
  const pc::Butterworth2 f = pc::Butterworth2::lowpass(fc, fs);
  EXPECT_NEAR((f.b0 + f.b1 + f.b2) / (1.0 + f.a1 + f.a2), 1.0, 1e-12);
  const std::complex<double> z = std::polar(1.0, -2.0 * M_PI * fc / fs);  // z^-1 at the cutoff
  const std::complex<double> h = (f.b0 + f.b1 * z + f.b2 * z * z) / (1.0 + f.a1 * z + f.a2 * z * z);
  EXPECT_NEAR(std::norm(h), 0.5, 1e-12);
  // Noise gain against the brute-force sum of the squared impulse response.
  double x1 = 0, x2 = 0, y1 = 0, y2 = 0, sum = 0;
  for (int k = 0; k < 200000; ++k) {
    const double x = k == 0 ? 1.0 : 0.0;
    const double y = f.b0 * x + f.b1 * x1 + f.b2 * x2 - f.a1 * y1 - f.a2 * y2;
    x2 = x1, x1 = x, y2 = y1, y1 = y;
    sum += y * y;
  }
  EXPECT_NEAR(f.noise_gain(), sum, 1e-10 * sum);
  EXPECT_THROW(pc::Butterworth2::lowpass(500.0, fs), pc::Error);
  EXPECT_THROW(pc::Butterworth2::lowpass(0.0, fs), pc::Error);
}

TEST(Butterworth, HigherOrderCascadeHasButterworthMagnitudeAndExactNoiseGain) {
  const double fs = 1000.0, fc = 2.0;
  for (int order : {2, 4, 8}) {
    const pc::ButterworthLowpass f = pc::ButterworthLowpass::design(order, fc, fs);
    ASSERT_EQ(f.order(), order);
    auto power = [&](double hz) {
      const std::complex<double> z = std::polar(1.0, -2.0 * M_PI * hz / fs);
      std::complex<double> h = 1.0;
      for (const auto& s : f.sections) h *= (s.b0 + s.b1 * z + s.b2 * z * z) / (1.0 + s.a1 * z + s.a2 * z * z);
      return std::norm(h);
    };
    EXPECT_NEAR(power(0.0), 1.0, 1e-10) << order;  // b0 ~ 4e-5 at fc / fs = 0.002: rounding
    EXPECT_NEAR(power(fc), 0.5, 1e-9) << order;
    // 1 / (1 + (f / fc)^(2n)) of the analog prototype (the pre-warping moves it little at 10 fc).
    const double expected = 1.0 / (1.0 + std::pow(10.0, 2.0 * order));
    EXPECT_NEAR(std::log10(power(10.0 * fc)), std::log10(expected), 0.05) << order;
    // Noise gain against the brute-force sum of the squared impulse response of the cascade.
    std::vector<double> state(4 * f.sections.size(), 0.0);
    double sum = 0.0;
    for (int k = 0; k < 400000; ++k) {
      double x = k == 0 ? 1.0 : 0.0;
      for (std::size_t i = 0; i < f.sections.size(); ++i) {
        const auto& c = f.sections[i];
        double* st = &state[4 * i];  // x1 x2 y1 y2
        const double y = c.b0 * x + c.b1 * st[0] + c.b2 * st[1] - c.a1 * st[2] - c.a2 * st[3];
        st[1] = st[0], st[0] = x, st[3] = st[2], st[2] = y;
        x = y;
      }
      sum += x * x;
    }
    EXPECT_NEAR(f.noise_gain(), sum, 1e-9 * sum) << order;
  }
  EXPECT_NEAR(pc::ButterworthLowpass::design(2, fc, fs).noise_gain(), pc::Butterworth2::lowpass(fc, fs).noise_gain(), 1e-15);
  for (int bad : {0, 1, 3, 10}) EXPECT_THROW(pc::ButterworthLowpass::design(bad, fc, fs), pc::Error) << bad;
}

TEST(Butterworth, BandPassHasButterworthSkirtsOnBothSides) {
  const double fs = 1000.0, lo = 4.0, hi = 15.0;
  const pc::ButterworthLowpass f = pc::ButterworthLowpass::band(4, lo, hi, fs);
  ASSERT_EQ(f.sections.size(), 4u);
  auto power = [&](double hz) {
    const std::complex<double> z = std::polar(1.0, -2.0 * M_PI * hz / fs);
    std::complex<double> h = 1.0;
    for (const auto& s : f.sections) h *= (s.b0 + s.b1 * z + s.b2 * z * z) / (1.0 + s.a1 * z + s.a2 * z * z);
    return std::norm(h);
  };
  EXPECT_NEAR(power(0.0), 0.0, 1e-20);
  EXPECT_NEAR(power(std::sqrt(lo * hi)), 1.0, 0.02);  // the pass band, between the two cutoffs
  // Half power at each cutoff, less the other filter's skirt there: (1 + (lo / hi)^8)^-1.
  EXPECT_NEAR(power(lo), 0.5 / (1.0 + std::pow(lo / hi, 8)), 1e-3);
  EXPECT_NEAR(power(hi), 0.5 / (1.0 + std::pow(lo / hi, 8)), 1e-3);
  EXPECT_NEAR(std::log10(power(lo / 10.0)), -8.0, 0.05);  // 80 dB per decade below, as above
  EXPECT_THROW(pc::ButterworthLowpass::band(4, hi, lo, fs), pc::Error);
  EXPECT_THROW(pc::ButterworthLowpass::band(4, 0.0, hi, fs), pc::Error);
}

TEST(RandomInputs, SteepFilterAtALowCutoffKeepsTheRequestedRms) {
  // A steep filter at the demo bar's cutoff: 0.15 Hz at 1 kHz, 8th order (poles within 1e-3 of 1).
  pc::RandomInputOptions o;
  o.duration = 400.0;
  o.force_rms = 1.0;
  o.force_cutoff_hz = 0.15;
  o.force_filter_order = 8;
  o.ramp = 0.0;
  o.seed = 4;
  const pc::InputSeries s = pc::RandomInputs(o).generate(0);
  for (int c = 0; c < 3; ++c) {
    const double rms = std::sqrt(s.force.row(c).squaredNorm() / static_cast<double>(s.force.cols()));
    EXPECT_NEAR(rms, 1.0, 0.35) << c;  // 400 s at 0.15 Hz: ~60 independent values
  }
}

TEST(RandomInputs, ForceMeanAndFilterOrderAreApplied) {
  pc::RandomInputOptions o;
  o.duration = 40.0;
  o.force_rms = 0.1;
  o.force_cutoff_hz = 0.5;
  o.force_mean = Eigen::Vector3d(0.3, -0.2, 0.0);
  o.seed = 3;
  const pc::InputSeries two = pc::RandomInputs(o).generate(0);
  const Eigen::Vector3d mean = two.force.rowwise().mean();
  EXPECT_TRUE(mean.isApprox(o.force_mean, 0.2)) << mean.transpose();  // random part: ~0.03 N of mean error
  o.force_filter_order = 8;
  const pc::InputSeries eight = pc::RandomInputs(o).generate(0);
  // Same RMS of the random part, less power far above the cutoff: compare the second differences
  // (a high-pass that weights 10 x cutoff by 10^4 over the pass band).
  for (int c = 0; c < 3; ++c) {
    const Eigen::VectorXd a = two.force.row(c).transpose(), b = eight.force.row(c).transpose();
    const Eigen::Index n = a.size();
    const double rough2 = (a.segment(2, n - 2) - 2.0 * a.segment(1, n - 2) + a.head(n - 2)).norm();
    const double rough8 = (b.segment(2, n - 2) - 2.0 * b.segment(1, n - 2) + b.head(n - 2)).norm();
    EXPECT_LT(rough8, 0.5 * rough2) << c;
    const double rms2 = std::sqrt((a.array() - a.mean()).square().mean()), rms8 = std::sqrt((b.array() - b.mean()).square().mean());
    EXPECT_NEAR(rms8, o.force_rms, 0.35 * o.force_rms) << c;  // 40 s at 0.5 Hz: ~40 independent values
    EXPECT_NEAR(rms2, o.force_rms, 0.35 * o.force_rms) << c;
  }
  o.force_filter_order = 3;
  EXPECT_THROW(pc::RandomInputs{o}, pc::Error);
  o.force_filter_order = 2;
  o.force_mean(1) = std::nan("");
  EXPECT_THROW(pc::RandomInputs{o}, pc::Error);
}

TEST(RandomInputs, ReproducibleForASeedDifferentForAnother) {
  pc::RandomInputOptions o;
  o.duration = 2.0;
  o.force_rms = 0.1;
  o.seed = 42;
  const pc::InputSeries a = pc::RandomInputs(o).generate(2);
  const pc::InputSeries b = pc::RandomInputs(o).generate(2);
  ASSERT_EQ(a.steps(), 2000);
  ASSERT_EQ(a.force.cols(), 2001);
  EXPECT_TRUE((a.force.array() == b.force.array()).all());
  EXPECT_TRUE((a.pressure.array() == b.pressure.array()).all());
  o.seed = 43;
  const pc::InputSeries c = pc::RandomInputs(o).generate(2);
  EXPECT_GT((a.force - c.force).norm(), 0.1 * a.force.norm());
  EXPECT_GT((a.pressure - c.pressure).norm(), 0.01 * a.pressure.norm());
  // Channels are independent streams, not copies of one another.
  EXPECT_GT((a.force.row(0) - a.force.row(1)).norm(), 0.1 * a.force.row(0).norm());
  // The documented algorithm, first sample: z_0 = sqrt(-2 ln(1 - w_0)) cos(2 pi w_1) through
  // the filter from rest (y_0 = b0 z_0), times the fade-in envelope, which is 0 at t = 0.
  EXPECT_EQ(a.force.col(0).norm(), 0.0);
  EXPECT_EQ(a.pressure.col(0).norm(), 0.0);
}

TEST(RandomInputs, FirstSamplesFollowTheDocumentedAlgorithm) {
  pc::RandomInputOptions o;
  o.duration = 0.01;
  o.force_rms = 1.0;
  o.ramp = 0.0;  // no envelope: the raw filtered stream
  o.seed = 9;
  const pc::InputSeries s = pc::RandomInputs(o).generate(0);
  std::mt19937_64 engine(9);
  auto uniform = [&] { return static_cast<double>(engine() >> 11) * 0x1.0p-53; };
  const double u1 = 1.0 - uniform(), u2 = uniform();
  const double z0 = std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
  const double z1 = std::sqrt(-2.0 * std::log(u1)) * std::sin(2.0 * M_PI * u2);
  const pc::Butterworth2 f = pc::Butterworth2::lowpass(o.force_cutoff_hz, 1.0 / o.dt);
  const double scale = 1.0 / std::sqrt(f.noise_gain());
  EXPECT_NEAR(s.force(0, 0), scale * f.b0 * z0, 1e-15 * scale);
  EXPECT_NEAR(s.force(1, 0), scale * f.b0 * z1, 1e-15 * scale);
}

TEST(RandomInputs, BandLimitedScaledAndWithinPressureBounds) {
  pc::RandomInputOptions o;
  o.duration = 32.767;  // 2^15 samples: a fast FFT
  o.force_rms = 0.25;
  o.force_cutoff_hz = 20.0;
  o.pressure_cutoff_hz = 5.0;
  o.pressure_max = 20e3;
  o.seed = 5;
  const pc::InputSeries s = pc::RandomInputs(o).generate(1);
  const Eigen::Index N = s.force.cols();
  // RMS of each force component near the target (about 2 * 20 Hz * 33 s independent samples:
  // the sample RMS scatters by about 2 %).
  for (int c = 0; c < 3; ++c) {
    const double rms = std::sqrt(s.force.row(c).squaredNorm() / static_cast<double>(N));
    EXPECT_NEAR(rms, o.force_rms, 0.1 * o.force_rms) << "component " << c;
  }
  EXPECT_GE(s.pressure.minCoeff(), 0.0);
  EXPECT_LE(s.pressure.maxCoeff(), o.pressure_max);
  EXPECT_GT(s.pressure.maxCoeff() - s.pressure.minCoeff(), 0.4 * o.pressure_max);  // uses the range
  // Spectrum: power per bin above 10 x cutoff is far below the power in the pass band
  // (2nd order: -40 dB/decade, so about 1e-4 per bin; checked with margin).
  Eigen::FFT<double> fft;
  auto band_power = [&](const Eigen::VectorXd& signal, double cutoff, double& low, double& high) {
    std::vector<double> data(signal.data(), signal.data() + signal.size());
    std::vector<std::complex<double>> spectrum;
    fft.fwd(spectrum, data);
    const double df = 1.0 / (static_cast<double>(signal.size()) * o.dt);
    int nlow = 0, nhigh = 0;
    low = high = 0.0;
    for (std::size_t i = 1; i < spectrum.size() / 2; ++i) {
      const double freq = static_cast<double>(i) * df;
      if (freq <= cutoff) low += std::norm(spectrum[i]), ++nlow;
      if (freq >= 10 * cutoff) high += std::norm(spectrum[i]), ++nhigh;
    }
    low /= nlow;
    high /= nhigh;
  };
  double low = 0, high = 0;
  band_power(s.force.row(0).transpose(), o.force_cutoff_hz, low, high);
  EXPECT_LT(high, 1e-3 * low);
  Eigen::VectorXd p = s.pressure.row(0).transpose();
  p.array() -= p.mean();
  band_power(p, o.pressure_cutoff_hz, low, high);
  EXPECT_LT(high, 1e-3 * low);
  // Peak clipping.
  o.force_peak = 0.3;
  const pc::InputSeries clipped = pc::RandomInputs(o).generate(1);
  EXPECT_LE(clipped.force.cwiseAbs().maxCoeff(), 0.3);
  EXPECT_GT(s.force.cwiseAbs().maxCoeff(), 0.3);  // the clip did something
}

TEST(RandomInputs, MovingContactSwitchesOnScheduleWithForceFadedAtSwitches) {
  pc::RandomInputOptions o;
  o.duration = 1.0;
  o.force_rms = 1.0;
  o.contact_schedule = {3, 1, 4};
  o.switch_period = 0.25;
  o.switch_taper = 0.02;
  const pc::InputSeries s = pc::RandomInputs(o).generate(0);
  ASSERT_EQ(s.steps(), 1000);
  for (long k = 0; k <= s.steps(); ++k) {
    const std::size_t dwell = static_cast<std::size_t>((k / 250) % 3);  // cycles 3, 1, 4, 3, 1
    ASSERT_EQ(s.contact[static_cast<std::size_t>(k)], o.contact_schedule[dwell]) << "sample " << k;
    if (k % 250 == 0) {
      EXPECT_EQ(s.force.col(k).norm(), 0.0) << "force not zero at switch " << k;
    }
  }
  EXPECT_GT(s.force.col(125).norm(), 0.0);
  EXPECT_EQ(s.pressure.rows(), 0);
}

TEST(RandomInputs, RejectsBadOptions) {
  auto with = [](auto change) {
    pc::RandomInputOptions o;
    change(o);
    return o;
  };
  EXPECT_THROW(pc::RandomInputs(with([](auto& o) { o.duration = -1; })), pc::Error);
  EXPECT_THROW(pc::RandomInputs(with([](auto& o) { o.dt = 0; })), pc::Error);
  EXPECT_THROW(pc::RandomInputs(with([](auto& o) { o.force_cutoff_hz = 600; })), pc::Error);
  EXPECT_THROW(pc::RandomInputs(with([](auto& o) { o.pressure_cutoff_hz = -1; })), pc::Error);
  EXPECT_THROW(pc::RandomInputs(with([](auto& o) { o.force_rms = -1; })), pc::Error);
  EXPECT_THROW(pc::RandomInputs(with([](auto& o) { o.pressure_max = -1; })), pc::Error);
  EXPECT_THROW(pc::RandomInputs(with([](auto& o) {
                 o.switch_period = 0.01;
                 o.switch_taper = 0.02;
               })),
               pc::Error);
  EXPECT_THROW(pc::RandomInputs(with([](auto& o) { o.contact_schedule = {-3}; })), pc::Error);
}

TEST(Scenario, RecordsProbesEnergySnapshotsAndCallsObserver) {
  const pc::FemModel model = pc::test::spring_model(pc::test::cube_mesh(true), 100.0, 0.01, 2.0, 1e-4);
  pc::RandomInputOptions o;
  o.duration = 0.3;
  o.force_rms = 0.5;
  o.contact_schedule = {0, -1, 1};
  o.switch_period = 0.1;
  const pc::InputSeries inputs = pc::RandomInputs(o).generate(model.p());
  // Probe at node 7 (corner (1,1,1)): its interpolation is that node's displacement.
  const std::vector<pc::Probe> probes{{"corner", Eigen::Vector3d(1, 1, 1)},
                                      {"centre", Eigen::Vector3d(0.5, 0.5, 0.5)}};
  pc::ScenarioOptions options;
  options.snapshot_every = 70;
  long calls = 0;
  Eigen::MatrixXd corner(3, inputs.steps() + 1);
  options.observer = [&](long k, const pc::PmiSimulator& sim) {
    EXPECT_EQ(k, calls++);
    EXPECT_EQ(sim.steps(), k);
    for (int c = 0; c < 3; ++c)
      corner(c, k) = sim.x()(model.free_of_global[static_cast<std::size_t>(3 * 7 + c)]);
  };
  const pc::SimulationRecord r = pc::simulate(model, inputs, probes, options);
  EXPECT_EQ(calls, 301);
  ASSERT_EQ(r.probe_displacement.rows(), 6);
  ASSERT_EQ(r.probe_displacement.cols(), 301);
  EXPECT_LT((r.probe_displacement.topRows(3) - corner).cwiseAbs().maxCoeff(),
            1e-14 * corner.cwiseAbs().maxCoeff());
  EXPECT_GT(corner.cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(r.snapshot_steps, (std::vector<long>{0, 70, 140, 210, 280, 300}));
  ASSERT_EQ(r.snapshots.cols(), 6);
  for (int c = 0; c < 3; ++c)
    EXPECT_EQ(r.snapshots(model.free_of_global[static_cast<std::size_t>(3 * 7 + c)], 2), corner(c, 140));
  EXPECT_EQ(r.energy(0), 0.0);
  EXPECT_GT(r.energy.maxCoeff(), 0.0);

  // Replaying the same inputs by hand through PmiSimulator gives the same final state.
  pc::PmiSimulator sim(model, inputs.contact[0]);
  for (long k = 0; k < inputs.steps(); ++k) {
    sim.set_contact_case(inputs.contact[static_cast<std::size_t>(k)]);
    sim.step(inputs.force.col(k), inputs.pressure.col(k));
  }
  EXPECT_EQ((sim.x() - r.snapshots.col(5)).norm(), 0.0);

  pc::InputSeries bad = inputs;
  bad.contact[10] = 2;  // the model has cases 0 and 1
  EXPECT_THROW(pc::simulate(model, bad, probes), pc::ModelError);
  EXPECT_THROW(pc::simulate(model, inputs, {{"outside", Eigen::Vector3d(5, 5, 5)}}), pc::ModelError);
}

TEST(RandomInputs, WarmupStartsTheSeriesInsideTheStationaryProcess) {
  pc::RandomInputOptions o;
  o.ramp = 0.0;
  o.force_rms = 0.3;
  o.force_filter_order = 4;
  o.seed = 8;
  o.duration = 2.0;
  const pc::InputSeries whole = pc::RandomInputs(o).generate(2);
  o.duration = 1.0;
  o.warmup = 1.0;
  const pc::InputSeries tail = pc::RandomInputs(o).generate(2);
  // The warm-up consumes the stream exactly as the first second of the longer run does.
  EXPECT_EQ((tail.force - whole.force.rightCols(tail.force.cols())).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((tail.pressure - whole.pressure.rightCols(tail.pressure.cols())).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_GT(tail.force.col(0).norm(), 0.0);  // not from rest
  o.warmup = -1.0;
  EXPECT_THROW(pc::RandomInputs{o}, pc::Error);
}

TEST(Scenario, StartsAtTheStaticEquilibriumOfTheFirstInputs) {
  const pc::FemModel model = pc::test::spring_model(pc::test::cube_mesh(true), 100.0, 0.01, 0.0, 0.0);  // undamped
  pc::RandomInputOptions o;
  o.duration = 0.2;
  o.ramp = 0.0;
  o.force_mean = Eigen::Vector3d(0.2, -0.1, 0.3);  // constant force: force_rms = 0
  o.pressure_max = 0.0;                             // and no pressure
  const pc::InputSeries inputs = pc::RandomInputs(o).generate(model.p());
  auto run = [&](bool equilibrium) {
    pc::ScenarioOptions so;
    so.start_at_static_equilibrium = equilibrium;
    double vmax = 0.0;
    Eigen::VectorXd x0;
    so.observer = [&](long k, const pc::PmiSimulator& sim) {
      if (k == 0) x0 = sim.x();
      vmax = std::max(vmax, sim.v().norm());
    };
    (void)pc::simulate(model, inputs, {}, so);
    return std::make_pair(x0, vmax);
  };
  const auto [x_eq, v_eq] = run(true);
  const auto [x_rest, v_rest] = run(false);
  EXPECT_EQ(x_rest.norm(), 0.0);
  // K x_0 = A_e f_0 (+ B_p p_0): the run stays there, while the one from rest oscillates.
  const Eigen::VectorXd load = model.contacts[0].A_e * inputs.force.col(0) + model.B_p * inputs.pressure.col(0);
  EXPECT_LT((model.K * x_eq - load).norm(), 1e-10 * load.norm());
  EXPECT_GT(v_rest, 0.0);
  EXPECT_LT(v_eq, 1e-9 * v_rest) << v_rest;
  EXPECT_GT(v_rest, 0.01);  // m/s: 0.37 N on 100 N/m springs from rest
}

TEST(Scenario, UnderGravityTheRecordStartsAtRestInTheSaggedShape) {
  pc::FemModel model = pc::test::spring_model(pc::test::cube_mesh(true), 100.0, 0.01, 0.0, 0.0);
  model.body_load = Eigen::VectorXd::Constant(model.n(), -0.01 * 9.81);  // a load on every free dof
  pc::RandomInputOptions o;
  o.duration = 0.1;
  o.pressure_max = 0.0;
  const pc::InputSeries inputs = pc::RandomInputs(o).generate(model.p());  // no force: force_rms 0
  double vmax = 0.0;
  Eigen::VectorXd x0, x_end;
  pc::ScenarioOptions so;
  so.observer = [&](long k, const pc::PmiSimulator& sim) {
    if (k == 0) x0 = sim.x();
    x_end = sim.x();
    vmax = std::max(vmax, sim.v().norm());
  };
  (void)pc::simulate(model, inputs, {}, so);
  EXPECT_LT((model.K * x0 - model.body_load).norm(), 1e-10 * model.body_load.norm());
  EXPECT_LT(vmax, 1e-9);                                  // at rest, and it stays there
  EXPECT_LT((x_end - x0).norm(), 1e-10 * x0.norm());
}

TEST(RandomInputs, PressureRampRisesToTheMaximumAndHolds) {
  pc::RandomInputOptions o;
  o.duration = 1.0;
  o.dt = 0.01;
  o.pressure_max = 1000.0;
  o.pressure_ramp = 0.5;
  const pc::InputSeries s = pc::RandomInputs(o).generate(2);
  EXPECT_EQ(s.pressure(0, 0), 0.0);
  EXPECT_NEAR(s.pressure(1, 25), 500.0, 1e-9);  // half way up the raised cosine
  EXPECT_EQ(s.pressure(0, 50), 1000.0);
  EXPECT_EQ(s.pressure(1, 100), 1000.0);
  for (Eigen::Index k = 1; k <= 100; ++k) EXPECT_GE(s.pressure(0, k), s.pressure(0, k - 1));
  // The forces are drawn as without the ramp.
  o.pressure_ramp = 0.0;
  o.force_rms = 1.0;
  const pc::InputSeries random = pc::RandomInputs(o).generate(2);
  o.pressure_ramp = 0.5;
  EXPECT_EQ(pc::RandomInputs(o).generate(2).force, random.force);
  o.pressure_ramp = -1.0;
  EXPECT_THROW(pc::RandomInputs{o}, pc::Error);
}

TEST(Scenario, WritesTimeseriesSnapshotsAndMetadata) {
  const pc::FemModel model = pc::test::spring_model(pc::test::cube_mesh(true), 100.0, 0.01, 2.0, 1e-4);
  pc::RandomInputOptions o;
  o.duration = 0.1;
  o.force_rms = 0.5;
  const pc::InputSeries inputs = pc::RandomInputs(o).generate(model.p());
  pc::ScenarioOptions options;
  options.snapshot_every = 50;
  pc::SimulationRecord r = pc::simulate(model, inputs, {{"tip", Eigen::Vector3d(1, 1, 1)}}, options);
  r.generator = o;
  const auto dir = fresh_dir("write");
  const auto files = pc::write_simulation(model, r, dir, "cube");
  for (const auto& f : files) EXPECT_TRUE(std::filesystem::exists(f)) << f;

  std::ifstream csv(dir / "timeseries.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header, "step,time_s,contact,fx_N,fy_N,fz_N,p_c0_Pa,energy_J,tip_ux_m,tip_uy_m,tip_uz_m");
  std::vector<std::string> rows;
  for (std::string line; std::getline(csv, line);) rows.push_back(line);
  ASSERT_EQ(rows.size(), 101u);
  // Row 60: the numbers parse back to the record's values exactly.
  std::stringstream row(rows[60]);
  std::vector<std::string> cells;
  for (std::string cell; std::getline(row, cell, ',');) cells.push_back(cell);
  ASSERT_EQ(cells.size(), 11u);
  EXPECT_EQ(cells[0], "60");
  EXPECT_EQ(cells[2], "top");
  EXPECT_EQ(std::stod(cells[3]), r.inputs.force(0, 60));
  EXPECT_EQ(std::stod(cells[6]), r.inputs.pressure(0, 60));
  EXPECT_EQ(std::stod(cells[10]), r.probe_displacement(2, 60));

  // snapshots.bin: S x nodes x 3 float64, clamped nodes zero.
  const auto bytes = std::filesystem::file_size(dir / "snapshots.bin");
  EXPECT_EQ(bytes, 3u * 3u * static_cast<std::uintmax_t>(model.mesh.node_count()) * sizeof(double));
  std::ifstream bin(dir / "snapshots.bin", std::ios::binary);
  std::vector<double> values(static_cast<std::size_t>(bytes / sizeof(double)));
  bin.read(reinterpret_cast<char*>(values.data()), static_cast<std::streamsize>(bytes));
  const std::size_t last = 2u * static_cast<std::size_t>(model.mesh.node_count()) * 3u;
  EXPECT_EQ(values[last + 3 * 7 + 2], r.snapshots(model.free_of_global[3 * 7 + 2], 2));
  EXPECT_EQ(values[last + 3 * 0 + 1], 0.0);  // node 0 is clamped

  const auto j = nlohmann::json::parse(std::ifstream(dir / "scenario.json"));
  EXPECT_EQ(j["robot"], "cube");
  EXPECT_EQ(j["steps"], 100);
  EXPECT_EQ(j["snapshots"]["steps"], (std::vector<long>{0, 50, 100}));
  EXPECT_EQ(j["inputs"]["seed"], 1);
  EXPECT_EQ(j["probes"][0]["name"], "tip");
  std::ifstream pvd(dir / "snapshots.pvd");
  const std::string pvd_text((std::istreambuf_iterator<char>(pvd)), std::istreambuf_iterator<char>());
  EXPECT_NE(pvd_text.find("timestep=\"0.05\""), std::string::npos) << pvd_text;
  EXPECT_NE(pvd_text.find("file=\"snapshots/step_000050.vtu\""), std::string::npos);
  EXPECT_TRUE(std::filesystem::exists(dir / "snapshots" / "step_000100.vtu"));
  std::filesystem::remove_all(dir);
}

TEST(Scenario, AutomaticForceAmplitudeGivesTheTargetStaticDisplacement) {
  const pc::FemModel model = pc::test::spring_model(pc::test::cube_mesh(false));
  const double f = pc::auto_force_rms(model, {0, 1}, 0.02);
  // Case 1 ("double") is the stiffer-loaded one: its worst static displacement at force f
  // must be 2% of the cube's diagonal.
  const Eigen::MatrixXd K = Eigen::MatrixXd(model.K);
  double worst = 0.0;
  for (int d = 0; d < 3; ++d) {
    const Eigen::VectorXd x = K.llt().solve(Eigen::VectorXd(model.contacts[1].A_e.col(d)) * f);
    for (int i = 0; i < model.n(); i += 3) worst = std::max(worst, x.segment<3>(i).norm());
  }
  EXPECT_NEAR(worst, 0.02 * std::sqrt(3.0), 1e-12);
  EXPECT_EQ(pc::auto_force_rms(model, {-1}, 0.02), 0.0);
  EXPECT_THROW(pc::auto_force_rms(model, {5}, 0.02), pc::ModelError);
}

TEST(SimulateToDirectory, BoxRobotEndToEnd) {
  // The whole path `proprio simulate` takes: robot file -> gmsh mesh -> assembly -> random
  // scenario with the automatic force amplitude -> files, on a coarse box.
  const pc::RobotSpec robot = pc::parse_robot(R"(
name: box
geometry: {kind: box, size: [0.02, 0.02, 0.06]}
mesh: {element: tet10, size: 0.012}
material: {youngs_modulus: 1.0e5, poisson_ratio: 0.45, density: 1070, rayleigh: {mass: 0.5, stiffness: 0.002}}
fixed: [{plane: {point: [0, 0, 0], normal: [0, 0, 1]}}]
contacts:
  - {name: tip, region: {plane: {point: [0, 0, 0.06], normal: [0, 0, 1]}}}
  - {name: side, region: {plane: {point: [0.02, 0, 0], normal: [1, 0, 0]}}}
sensors: {imus: [{name: imu0, at: [0.01, 0.02, 0.05]}]}
simulation: {dt: 0.002}
)");
  const pc::FemModel model = pc::assemble(robot, pc::make_mesh(robot));
  pc::SimulateRequest request;
  request.inputs.duration = 0.4;
  request.inputs.seed = 3;
  request.inputs.switch_period = 0.2;
  request.snapshot_count = 4;
  request.probes = {{"top_centre", Eigen::Vector3d(0.01, 0.01, 0.06)}};
  const auto dir = fresh_dir("end_to_end");
  request.sensor_log = dir / "sensors.csv";
  request.force_log = dir / "force.csv";
  request.markers = dir / "markers.trc";
  request.marker_sites = {{"tip", Eigen::Vector3d(0.01, 0.01, 0.06)}, {"mid", Eigen::Vector3d(0.0, 0.01, 0.03)},
                          {"corner", Eigen::Vector3d(0.02, 0.02, 0.06)}};
  request.marker_noise = 0.0;
  request.camera_to_model = pc::random_camera(10.0, 0.05, 9);  // markers at 100 Hz, every 5th sample
  const pc::SimulateSummary summary = pc::simulate_to_directory(robot, model, request, dir);
  EXPECT_EQ(summary.steps, 200);
  EXPECT_EQ(summary.dt, 0.002);
  EXPECT_EQ(summary.n, model.n());
  EXPECT_GT(summary.force_rms, 0.0);
  // The automatic amplitude keeps the motion small: peaks of a few % of the 0.066 m diagonal.
  EXPECT_GT(summary.max_probe_displacement, 1e-5);
  EXPECT_LT(summary.max_probe_displacement, 0.066 * 0.2);
  const auto j = nlohmann::json::parse(std::ifstream(dir / "scenario.json"));
  EXPECT_EQ(j["probes"][0]["name"], "imu0");
  EXPECT_EQ(j["probes"][1]["name"], "top_centre");
  EXPECT_EQ(j["inputs"]["contact_schedule"], (std::vector<std::string>{"tip", "side"}));
  EXPECT_EQ(j["snapshots"]["steps"], (std::vector<long>{0, 50, 100, 150, 200}));
  std::ifstream csv(dir / "timeseries.csv");
  std::string line;
  std::vector<std::string> contacts;
  std::getline(csv, line);
  while (std::getline(csv, line)) contacts.push_back(line.substr(line.find(',', line.find(',') + 1) + 1, 4));
  ASSERT_EQ(contacts.size(), 201u);
  EXPECT_EQ(contacts[50], "tip,");
  EXPECT_EQ(contacts[150], "side");
  for (const auto& f : summary.files) EXPECT_TRUE(std::filesystem::exists(f)) << f;
  // The synthetic twin of a recording, read back as a recording is.
  const pc::SensorLog log = pc::read_sensor_log(dir / "sensors.csv", robot);
  ASSERT_EQ(log.samples(), 201u);
  EXPECT_EQ(log.t[100], 100 * 0.002);
  EXPECT_EQ(log.pressure.rows(), 0);
  // at rest the accelerometer reads g upward, MPU-9250 noise (3.8 mg per sample) aside
  EXPECT_NEAR(log.accel.col(0).norm(), 9.80665, 0.05);
  EXPECT_TRUE(log.accel.allFinite() && log.gyro.allFinite());
  EXPECT_GT(log.gyro.cwiseAbs().maxCoeff(), 1e-3);  // the bar moves
  const pc::ForceLog force = pc::read_force_log(dir / "force.csv");
  ASSERT_EQ(force.samples(), 201u);
  EXPECT_GT(force.force.cwiseAbs().maxCoeff(), 0.1 * summary.force_rms);
  // markers without noise: the site plus the probe's displacement at the same point (top_centre = tip)
  const pc::MarkerRecord markers = pc::read_markers(dir / "markers.trc");
  ASSERT_EQ(markers.markers, (std::vector<std::string>{"tip", "mid", "corner"}));
  ASSERT_EQ(markers.frames(), 41u);
  EXPECT_EQ(markers.t[10], 50 * 0.002);
  EXPECT_NEAR(Eigen::AngleAxisd(request.camera_to_model.rotation).angle(), 10.0 * M_PI / 180.0, 1e-12);
  EXPECT_NEAR(request.camera_to_model.translation.norm(), 0.05, 1e-15);
  EXPECT_EQ(pc::read_marker_sites(dir / "markers.trc.sites").size(), 3u);
  // the tip marker's site is the top_centre probe: the same displacement, sample by sample
  std::ifstream series(dir / "timeseries.csv");
  std::vector<std::vector<std::string>> rows;
  for (std::string l; std::getline(series, l);) {
    std::vector<std::string> cells;
    std::stringstream cs(l);
    for (std::string c; std::getline(cs, c, ',');) cells.push_back(c);
    rows.push_back(cells);
  }
  const auto ux = std::find(rows[0].begin(), rows[0].end(), "top_centre_ux_m") - rows[0].begin();
  ASSERT_LT(ux, static_cast<long>(rows[0].size()));
  double moved = 0.0;
  for (std::size_t k = 0; k <= 200; k += 50)
    for (int a = 0; a < 3; ++a) {
      const Eigen::Vector3d p = request.camera_to_model.apply(markers.positions.block<3, 1>(0, static_cast<Eigen::Index>(k / 5)));
      const double u = p[a] - request.marker_sites[0].at[a];
      EXPECT_NEAR(u, std::stod(rows[k + 1][static_cast<std::size_t>(ux + a)]), 1e-15 + 1e-12 * std::abs(u));
      moved = std::max(moved, std::abs(u));
    }
  EXPECT_GT(moved, 1e-6);
  std::filesystem::remove_all(dir);
}
