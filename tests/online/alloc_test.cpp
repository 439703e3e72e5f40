// Zero heap allocation in every step and switch, proven twice: (1) this binary replaces global
// operator new/delete and interposes malloc/calloc/realloc (glibc's __libc_* underneath) and
// counts every call; (2) it is compiled with EIGEN_RUNTIME_NO_MALLOC and runs the steps under
// Eigen::internal::set_is_malloc_allowed(false), with eigen_assert made active even in Release
// (it also checks every block size on the way).
#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <new>
#include <vector>

namespace proprio_test {
inline std::atomic<long> eigen_assert_failures{0};
inline void eigen_assert_failed(const char* what, const char* file, int line) {
  ++eigen_assert_failures;
  std::fprintf(stderr, "eigen_assert failed: %s (%s:%d)\n", what, file, line);
}
}  // namespace proprio_test
#define eigen_assert(x) \
  do { if (!(x)) ::proprio_test::eigen_assert_failed(#x, __FILE__, __LINE__); } while (false)

#include <gtest/gtest.h>

#include "helpers.hpp"
#include "models/chain.hpp"
#include "models/synthetic.hpp"
#include "proprio/proprio.hpp"

namespace {
std::atomic<long> g_allocs{0};
}

extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void __libc_free(void*);
void* malloc(std::size_t n) { ++g_allocs; return __libc_malloc(n); }
void* calloc(std::size_t a, std::size_t b) { ++g_allocs; return __libc_calloc(a, b); }
void* realloc(void* p, std::size_t n) { ++g_allocs; return __libc_realloc(p, n); }
void free(void* p) { __libc_free(p); }
}
void* operator new(std::size_t n) {
  ++g_allocs;
  if (void* p = __libc_malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void* operator new(std::size_t n, const std::nothrow_t&) noexcept { ++g_allocs; return __libc_malloc(n ? n : 1); }
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept { ++g_allocs; return __libc_malloc(n ? n : 1); }
void operator delete(void* p) noexcept { __libc_free(p); }
void operator delete[](void* p) noexcept { __libc_free(p); }
void operator delete(void* p, std::size_t) noexcept { __libc_free(p); }
void operator delete[](void* p, std::size_t) noexcept { __libc_free(p); }

using namespace proprio;
using namespace proprio_test;

namespace {

/// Runs `body` with both guards on and returns the number of allocations it made.
template <class F>
long allocations_in(F&& body) {
  const long before = g_allocs.load();
  Eigen::internal::set_is_malloc_allowed(false);
  body();
  Eigen::internal::set_is_malloc_allowed(true);
  return g_allocs.load() - before;
}

/// Feeds every kind of sample: normal, masked, all masked, NaN, an outlier.
template <class Est, class Y, class P>
void exercise(Est& est, const Y& y, const Y& y_bad, const Y& y_nan, const P& p, int steps) {
  for (int k = 0; k < steps; ++k) {
    if constexpr (std::is_same_v<P, std::nullptr_t>) {
      est.step(y);
      est.step(y, ImuMask::only_missing(1));
      est.step(y, ImuMask{3u});
      est.step(y_nan);
      est.step(y_bad);
    } else {
      est.step(y, p);
      est.step(y, p, ImuMask::only_missing(1));
      est.step(y, p, ImuMask{3u});
      est.step(y_nan, p);
      est.step(y_bad, p);
    }
    est.node_displacements();
  }
}

using Act = Synthetic<6, 3, 2>;
using Pas = Synthetic<6, 3, 0>;

template <class Model, class Strategy>
void check_strategy_allocs() {
  using S = SyntheticImus<Model, 2, true>;
  using N = NoiseFor<Model, S>;
  const N noise = diagonal_noise<N>(1e-4, 1e-8, 10.0);
  Estimator<Model, S, N, Strategy> fixed(noise);
  DynamicEstimator<Strategy> dyn(to_dynamic(model_data<Model>()), to_dynamic(sensor_data<S>()),
                                 DynamicNoise::make(noise.R(), noise.Qz(), noise.Cf()));
  ASSERT_EQ(fixed.status(), Status::ok);
  ASSERT_EQ(dyn.status(), Status::ok);
  const Vec<24> y = random_matrix(24, 1, 4) * 1e-3;
  Vec<24> y_bad = y, y_nan = y;
  y_bad(20) += 10.0;
  y_nan(2) = std::numeric_limits<double>::quiet_NaN();
  const Eigen::VectorXd yd = y, yd_bad = y_bad, yd_nan = y_nan;
  const Vec<Model::p> p = Vec<Model::p>::Constant(0.1);
  const Eigen::VectorXd pd = p;
  long n_fixed, n_dyn;
  if constexpr (Model::p > 0) {
    n_fixed = allocations_in([&] { exercise(fixed, y, y_bad, y_nan, p, 200); });
  } else {
    n_fixed = allocations_in([&] { exercise(fixed, y, y_bad, y_nan, nullptr, 200); });
  }
  n_dyn = allocations_in([&] { exercise(dyn, yd, yd_bad, yd_nan, pd, 200); });
  EXPECT_EQ(n_fixed, 0);
  EXPECT_EQ(n_dyn, 0);
  EXPECT_EQ(eigen_assert_failures.load(), 0);
  EXPECT_GT(fixed.core().steps(), 0u);
}

}  // namespace

TEST(Allocation, CountersWork) {
  // the test must be able to fail: an allocation inside the guarded region is seen
  const long n = allocations_in([] {
    Eigen::internal::set_is_malloc_allowed(true);
    volatile int* p = new int(3);
    delete p;
  });
  EXPECT_EQ(n, 1);
}

TEST(Allocation, AugmentedKalmanSteps) { check_strategy_allocs<Act, strategies::AugmentedKalman>(); }
TEST(Allocation, SteadyStateKalmanSteps) { check_strategy_allocs<Act, strategies::SteadyStateKalman>(); }
TEST(Allocation, StaticLeastSquaresSteps) { check_strategy_allocs<Pas, strategies::StaticLeastSquares>(); }
TEST(Allocation, MomentumObserverSteps) { check_strategy_allocs<Act, strategies::MomentumObserver>(); }

TEST(Allocation, SwitchingStepsAndSwitches) {
  using CN = NoiseFor<Chain0, ChainImus<Chain0>>;
  using E0 = Estimator<Chain0, ChainImus<Chain0>, CN, strategies::AugmentedKalman>;
  using E1 = Estimator<Chain1, ChainImus<Chain1>, CN, strategies::AugmentedKalman>;
  using E2 = Estimator<Chain2, ChainImus<Chain2>, CN, strategies::AugmentedKalman>;
  const CN n = diagonal_noise<CN>(1e-6, 1e-12, 1.0);
  SwitchingEstimator<ChainCases, E0, E1, E2> sched{E0{n}, E1{n}, E2{n}};
  SwitchingOptions o;
  o.mode = SwitchingOptions::Mode::identify;
  SwitchingEstimator<ChainCases, E0, E1, E2> ident(E0{n}, E1{n}, E2{n}, o);
  const Vec<24> y = random_matrix(24, 1, 8) * 1e-4;
  const long k = allocations_in([&] {
    for (int i = 0; i < 300; ++i) {
      sched.step(y);
      sched.switch_to(static_cast<std::size_t>(i % 3));
      sched.node_displacements();
      ident.step(y, ImuMask::only_missing(i % 2));
      ident.step(y);
    }
  });
  EXPECT_EQ(k, 0);
  EXPECT_EQ(eigen_assert_failures.load(), 0);
  EXPECT_GT(sched.switches(), 0u);
}

TEST(Allocation, MovingContactStepsSpawnsAndSwitches) {
  using Moving = MovingContactEstimator<ChainMovingCases>;
  using CN = NoiseFor<Chain0, ChainImus<Chain0>>;
  const CN n = diagonal_noise<CN>(1e-6, 1e-14, 1e-8);
  MovingContactOptions o;
  o.challenger_force_sigma = 0.1;
  o.initial_force_variance = 0.25;
  auto est = std::make_unique<Moving>(Moving::NoiseTuple{n, n, n}, o);  // construction may allocate
  ASSERT_EQ(est->status(), Status::ok);
  // the record first (allocates): the load on case 0, then 2, then 1 (exact superposition)
  ChainReducedSuperposition truth;
  std::vector<Vec<24>> ys;
  for (int k = 0; k < 1500; ++k) ys.push_back(truth.step(k < 500 ? 0 : k < 1000 ? 2 : 1, Eigen::Vector3d(0.3, 0.1, -0.25)));
  Vec<24> nan = ys[0];
  nan(3) = std::nan("");
  const long k = allocations_in([&] {
    for (std::size_t i = 0; i < ys.size(); ++i) {
      est->step(ys[i]);
      if (i % 100 == 7) est->step(nan);
      if (i % 100 == 9) est->step(ys[i], ImuMask::only_missing(0));
      est->node_displacements();
      est->force();
    }
  });
  EXPECT_EQ(k, 0);
  EXPECT_EQ(eigen_assert_failures.load(), 0);
  EXPECT_GE(est->switches(), 2u);
}

TEST(Allocation, ImuTracker) {
  ImuPlateTracker t;
  ASSERT_EQ(t.init(ImuPlate{Eigen::Vector3d(0.01, 0, 0), Eigen::Vector3d(0, 0.01, 0)}, Eigen::Quaterniond::Identity()), Status::ok);
  ImuMeasurement m;
  RawImuSample s;
  s.accel = Eigen::Vector3d(0.1, 0.0, 9.8);
  s.gyro = Eigen::Vector3d(0.1, -0.2, 0.05);
  const long k = allocations_in([&] {
    for (int i = 0; i < 1000; ++i) t.update(s, 1e-3, m);
  });
  EXPECT_EQ(k, 0);
}
