// Online step-latency benchmarks: every call is timed individually (TSC, calibrated against
// steady_clock) into a preallocated buffer; counters p50_ns, p99_ns, p999_ns, max_ns and
// allocs_per_step (global operator new and malloc are counted in the benchmark binary).
#pragma once

#include <benchmark/benchmark.h>
#include <x86intrin.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <new>
#include <random>
#include <string>
#include <vector>

#include "helpers.hpp"
#include "models/synthetic.hpp"
#include "proprio/dynamic.hpp"
#include "proprio/estimator.hpp"
#include "proprio/strategies/static_least_squares.hpp"

namespace proprio_bench {

inline std::atomic<long>& alloc_counter() {
  static std::atomic<long> n{0};
  return n;
}

/// TSC ticks per nanosecond (constant_tsc machines), measured once.
inline double ticks_per_ns() {
  static const double t = [] {
    const auto t0 = std::chrono::steady_clock::now();
    const unsigned long long c0 = __rdtsc();
    while (std::chrono::steady_clock::now() - t0 < std::chrono::milliseconds(50)) {
    }
    const unsigned long long c1 = __rdtsc();
    const double ns = std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count();
    return static_cast<double>(c1 - c0) / ns;
  }();
  return t;
}

/// Median cost of the timing itself (two back-to-back fenced TSC reads), subtracted below.
inline double timer_overhead_ticks() {
  static const double o = [] {
    std::vector<unsigned long long> d(10000);
    for (auto& x : d) {
      _mm_lfence();
      const unsigned long long a = __rdtsc();
      _mm_lfence();
      const unsigned long long b = __rdtsc();
      _mm_lfence();
      x = b - a;
    }
    std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
    return static_cast<double>(d[d.size() / 2]);
  }();
  return o;
}

/// Times `step(i)` for every benchmark iteration; i cycles through `samples` inputs.
template <class Step>
void timed_loop(benchmark::State& state, int samples, Step&& step) {
  const std::size_t cap = 1 << 20;
  std::vector<double> ticks;
  ticks.reserve(cap);
  const double overhead = timer_overhead_ticks();
  long steps = 0;
  int i = 0;
  const long allocs_before = alloc_counter().load();
  for (auto _ : state) {
    _mm_lfence();
    const unsigned long long a = __rdtsc();
    _mm_lfence();
    benchmark::DoNotOptimize(step(i));
    _mm_lfence();
    const unsigned long long b = __rdtsc();
    _mm_lfence();
    if (ticks.size() < cap) ticks.push_back(static_cast<double>(b - a) - overhead);
    ++steps;
    if (++i == samples) i = 0;
  }
  const long allocs = alloc_counter().load() - allocs_before;
  std::sort(ticks.begin(), ticks.end());
  const double tpn = ticks_per_ns();
  auto q = [&](double p) {
    const std::size_t k = std::min(ticks.size() - 1, static_cast<std::size_t>(p * static_cast<double>(ticks.size())));
    return std::max(0.0, ticks[k]) / tpn;
  };
  state.counters["p50_ns"] = q(0.5);
  state.counters["p99_ns"] = q(0.99);
  state.counters["p999_ns"] = q(0.999);
  state.counters["max_ns"] = std::max(0.0, ticks.back()) / tpn;
  state.counters["allocs_per_step"] = static_cast<double>(allocs) / static_cast<double>(std::max(1L, steps));
}

/// Pre-generated noisy samples of a synthetic reduced model (MATH.md §4), dynamic sizes: one
/// instantiation for every (r, m), which keeps the build time of these programs down. Same
/// recursion and noise as proprio_test::ReducedTruth: Z+ = A1 Z + Af f + Ap p, y = Hx Z + e.
/// Force components of a grid point: 3 (one contact group), except at r = 2, where only
/// rank(Brf) <= r = 2 force directions reach the modes (MATH.md §7): with q = 3 one direction is
/// unobservable, the augmented pair is not detectable, its random-walk covariance grows without
/// bound and the DARE has no solution (the steady-state filter reported not_converged there:
/// |P| grew to 1e7 over the 100 doubling iterations, measured).
constexpr int bench_q(int r) { return r < 3 ? r : 3; }

struct Problem {
  static constexpr int n = 1024;
  int q = 3;
  proprio::DynamicModel model;
  proprio::DynamicSensors sensors;
  std::vector<Eigen::VectorXd> y, p;
  Problem(int r, int m, int chambers, bool rates, unsigned seed = 1) : q(bench_q(r)) {
    model = proprio_test::synthetic_model(r, q, chambers, 1, seed);
    sensors.HU1 = proprio_test::synthetic_hu1(m, r, 7);
    sensors.imus = m;
    sensors.rates = rates;
    std::mt19937 gen(12345);
    std::normal_distribution<double> normal(0.0, 1.0);
    const double sigma = 1e-4;
    Eigen::VectorXd Z = Eigen::VectorXd::Zero(2 * r);
    const Eigen::VectorXd f = Eigen::VectorXd::Constant(q, 0.5);
    const int nd = 6 * m;
    for (int k = 0; k < n; ++k) {
      Eigen::VectorXd pk(chambers);
      for (int j = 0; j < chambers; ++j) pk(j) = std::sin(0.01 * k + j);
      Eigen::VectorXd zn = model.A1 * Z + model.Af * f;
      if (chambers > 0) zn += model.Ap * pk;
      Z = zn;
      Eigen::VectorXd yk(rates ? 2 * nd : nd);
      if (rates) yk << sensors.HU1 * Z.head(r), sensors.HU1 * Z.tail(r);
      else yk = sensors.HU1 * Z.tail(r);
      for (Eigen::Index i = 0; i < yk.size(); ++i) yk(i) += sigma * normal(gen);
      y.push_back(yk);
      p.push_back(pk);
    }
  }
  int rows() const { return static_cast<int>(y.front().size()); }
  /// R = (1e-4)^2 I, Q_z = 1e-8 I, C_f = 10 I (the benchmark noise).
  proprio::DynamicNoise noise() const {
    const Eigen::Index ny = rows(), z = model.A1.rows(), nq = model.Af.cols();
    return proprio::DynamicNoise::make(Eigen::MatrixXd::Identity(ny, ny) * 1e-8, Eigen::MatrixXd::Identity(z, z) * 1e-8,
                                       Eigen::MatrixXd::Identity(nq, nq) * 10.0);
  }
  template <int NY>
  std::vector<proprio::Vec<NY>> fixed_y() const { return std::vector<proprio::Vec<NY>>(y.begin(), y.end()); }
  template <int P>
  std::vector<proprio::Vec<P>> fixed_p() const { return std::vector<proprio::Vec<P>>(p.begin(), p.end()); }
};

/// Gyro-rate rows for the filters (3.12); the static estimator of §5 uses displacements only.
template <class Strategy>
inline constexpr bool with_rates = !std::is_same_v<Strategy, proprio::strategies::StaticLeastSquares>;
template <class Strategy>
inline constexpr int chambers = Strategy::supports_actuation ? 2 : 0;

/// Fixed-size estimator over Synthetic<R, bench_q(R), P> (the same numbers as Problem(R, M, P, rates)).
template <class Strategy, int R, int M, unsigned Seed = 1>
using FixedEstimator = proprio::Estimator<
    proprio_test::Synthetic<R, bench_q(R), chambers<Strategy>, 1, Seed>,
    proprio_test::SyntheticImus<proprio_test::Synthetic<R, bench_q(R), chambers<Strategy>, 1, Seed>, M, with_rates<Strategy>>,
    proprio::Noise<(with_rates<Strategy> ? 12 : 6) * M, 2 * R, bench_q(R)>, Strategy>;

/// Times a fixed-size estimator on the problem's samples.
template <class E>
void run_fixed(benchmark::State& state, E& est, const Problem& pb) {
  if (est.status() != proprio::Status::ok) {
    state.SkipWithError(proprio::to_string(est.status()));
    return;
  }
  const auto y = pb.fixed_y<E::ny>();
  const auto p = pb.fixed_p<E::p>();
  timed_loop(state, Problem::n, [&](int i) {
    if constexpr (E::p > 0) return est.step(y[static_cast<std::size_t>(i)], p[static_cast<std::size_t>(i)]);
    else return est.step(y[static_cast<std::size_t>(i)]);
  });
}

template <class Strategy, int R, int M>
void fixed_case(benchmark::State& state) {
  using E = FixedEstimator<Strategy, R, M>;
  const Problem pb(R, M, chambers<Strategy>, with_rates<Strategy>);
  const proprio::DynamicNoise n = pb.noise();
  E est(E::noise_type::make(n.R(), n.Qz(), n.Cf()));
  run_fixed(state, est, pb);
}

template <class Strategy>
void dynamic_case(benchmark::State& state, int r, int m) {
  const Problem pb(r, m, chambers<Strategy>, with_rates<Strategy>);
  proprio::DynamicEstimator<Strategy> est(pb.model, pb.sensors, pb.noise());
  if (est.status() != proprio::Status::ok) {
    state.SkipWithError(proprio::to_string(est.status()));
    return;
  }
  timed_loop(state, Problem::n, [&](int i) {
    return est.step(pb.y[static_cast<std::size_t>(i)], pb.p[static_cast<std::size_t>(i)]);
  });
}

inline std::string bench_name(const char* strategy, const char* kind, int r, int m) {
  return std::string(strategy) + "/" + kind + "/r:" + std::to_string(r) + "/imus:" + std::to_string(m);
}

/// The grid of the issue: r in {2, 4, 6, 8, 12, 16, 20}, 1 to 4 IMUs, only the observable
/// combinations (6m >= r, MATH.md §7; the others do not compile, as a generated unobservable
/// sensor set would not).
template <class F>
void for_each_grid_point(F&& f) {
  auto for_m = [&](auto rc) {
    f(rc, std::integral_constant<int, 1>{});
    f(rc, std::integral_constant<int, 2>{});
    f(rc, std::integral_constant<int, 3>{});
    f(rc, std::integral_constant<int, 4>{});
  };
  for_m(std::integral_constant<int, 2>{});
  for_m(std::integral_constant<int, 4>{});
  for_m(std::integral_constant<int, 6>{});
  for_m(std::integral_constant<int, 8>{});
  for_m(std::integral_constant<int, 12>{});
  for_m(std::integral_constant<int, 16>{});
  for_m(std::integral_constant<int, 20>{});
}

constexpr long fixed_iterations = 200000, dynamic_iterations = 50000;

/// Dynamic sizes for every observable grid point, in the program's own translation unit (one
/// instantiation serves every size). The fixed-size points are registered by
/// register_fixed_point(), one translation unit each (see below).
template <class Strategy>
void register_grid(const char* name) {
  for_each_grid_point([&](auto rc, auto mc) {
    constexpr int R = decltype(rc)::value, M = decltype(mc)::value;
    if constexpr (6 * M >= R)
      benchmark::RegisterBenchmark(bench_name(name, "Dynamic", R, M).c_str(), dynamic_case<Strategy>, R, M)
          ->Iterations(dynamic_iterations)->Unit(benchmark::kNanosecond);
  });
}

/// One fixed-size grid point. A fixed-size filter costs minutes of compiler time at -O3, nearly
/// all of it Eigen's and the strategy's code instantiated for that size, so bench/online/
/// CMakeLists.txt compiles each fixed point in its own translation unit (a generated file that
/// defines PROPRIO_BENCH_FIXED_R and PROPRIO_BENCH_FIXED_M and includes the program's source):
/// the points build in parallel and a changed point rebuilds alone. The default build has the
/// points (2, 1), (6, 2), (12, 2), (20, 4); -DPROPRIO_BENCH_FULL_GRID=ON all 21 observable ones.
template <class Strategy, int R, int M>
void register_fixed_point(const char* name) {
  static_assert(6 * M >= R, "unobservable grid point (6m >= r, MATH.md §7)");
  benchmark::RegisterBenchmark(bench_name(name, "Fixed", R, M).c_str(), fixed_case<Strategy, R, M>)
      ->Iterations(fixed_iterations)->Unit(benchmark::kNanosecond);
}

}  // namespace proprio_bench

/// A program's registration. In the program's own translation unit: the dynamic grid, the
/// allocation counting and main(); in a one-point translation unit generated by
/// bench/online/CMakeLists.txt (PROPRIO_BENCH_FIXED_R and PROPRIO_BENCH_FIXED_M defined): that
/// fixed-size point only.
#ifdef PROPRIO_BENCH_FIXED_R
#define PROPRIO_BENCH_GRID(Strategy, name)                                                       \
  namespace {                                                                                    \
  const int proprio_bench_registered =                                                           \
      (proprio_bench::register_fixed_point<Strategy, PROPRIO_BENCH_FIXED_R, PROPRIO_BENCH_FIXED_M>(name), 0); \
  }                                                                                              \
  static_assert(PROPRIO_BENCH_FIXED_R > 0, "a grid point") /* takes the caller's ';' */
#else
#define PROPRIO_BENCH_GRID(Strategy, name)                                                       \
  PROPRIO_BENCH_COUNT_ALLOCATIONS                                                                \
  namespace {                                                                                    \
  const int proprio_bench_registered = (proprio_bench::register_grid<Strategy>(name), 0);        \
  }                                                                                              \
  BENCHMARK_MAIN()
#endif

/// Counts every heap allocation of the benchmark binary (allocs_per_step): operator new and
/// malloc/calloc/realloc (Eigen's dynamic matrices use malloc directly), glibc underneath.
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void __libc_free(void*);
}
#define PROPRIO_BENCH_COUNT_ALLOCATIONS                                                        \
  extern "C" void* malloc(std::size_t n) { ++proprio_bench::alloc_counter(); return __libc_malloc(n); } \
  extern "C" void* calloc(std::size_t a, std::size_t b) { ++proprio_bench::alloc_counter(); return __libc_calloc(a, b); } \
  extern "C" void* realloc(void* p, std::size_t n) { ++proprio_bench::alloc_counter(); return __libc_realloc(p, n); } \
  extern "C" void free(void* p) { __libc_free(p); }                                            \
  void* operator new(std::size_t n) {                                                          \
    ++proprio_bench::alloc_counter();                                                          \
    if (void* p = __libc_malloc(n ? n : 1)) return p;                                          \
    throw std::bad_alloc();                                                                    \
  }                                                                                            \
  void* operator new[](std::size_t n) { return operator new(n); }                              \
  void operator delete(void* p) noexcept { __libc_free(p); }                                   \
  void operator delete[](void* p) noexcept { __libc_free(p); }                                 \
  void operator delete(void* p, std::size_t) noexcept { __libc_free(p); }                      \
  void operator delete[](void* p, std::size_t) noexcept { __libc_free(p); }
