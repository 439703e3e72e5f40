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
#include <string>
#include <vector>

#include "helpers.hpp"
#include "models/synthetic.hpp"
#include "proprio/dynamic.hpp"
#include "proprio/estimator.hpp"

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

/// Pre-generated noisy samples of the reduced model (inputs cycle through them).
template <class Model, class Sensors>
struct Samples {
  static constexpr int n = 1024;
  std::vector<proprio::Vec<proprio::measurement_rows_v<Sensors>>> y;
  std::vector<proprio::Vec<Model::p>> p;
  Samples() {
    proprio_test::ReducedTruth<Model, Sensors> truth;
    truth.sigma = 1e-4;
    for (int k = 0; k < n; ++k) {
      proprio::Vec<Model::p> pk;
      for (int j = 0; j < Model::p; ++j) pk(j) = std::sin(0.01 * k + j);
      truth.step(proprio::Vec<Model::q>::Constant(0.5), pk);
      y.push_back(truth.measure());
      p.push_back(pk);
    }
  }
};

template <class Model, class Sensors>
using BenchNoise = proprio::NoiseFor<Model, Sensors>;

template <class Model, class Sensors>
BenchNoise<Model, Sensors> bench_noise() {
  return proprio_test::diagonal_noise<BenchNoise<Model, Sensors>>(1e-4, 1e-8, 10.0);
}

/// Gyro-rate rows for the filters (3.12); the static estimator of §5 uses displacements only.
template <class Strategy>
inline constexpr bool with_rates = !std::is_same_v<Strategy, proprio::strategies::StaticLeastSquares>;

template <class Strategy, int R, int M>
void fixed_case(benchmark::State& state) {
  constexpr int P = Strategy::supports_actuation ? 2 : 0;
  using Model = proprio_test::Synthetic<R, 3, P>;
  using S = proprio_test::SyntheticImus<Model, M, with_rates<Strategy>>;
  using N = BenchNoise<Model, S>;
  proprio::Estimator<Model, S, N, Strategy> est(bench_noise<Model, S>());
  if (est.status() != proprio::Status::ok) {
    state.SkipWithError(proprio::to_string(est.status()));
    return;
  }
  const Samples<Model, S> s;
  timed_loop(state, Samples<Model, S>::n, [&](int i) {
    if constexpr (P > 0) return est.step(s.y[static_cast<std::size_t>(i)], s.p[static_cast<std::size_t>(i)]);
    else return est.step(s.y[static_cast<std::size_t>(i)]);
  });
}

template <class Strategy, int R, int M>
void dynamic_case(benchmark::State& state) {
  constexpr int P = Strategy::supports_actuation ? 2 : 0;
  using Model = proprio_test::Synthetic<R, 3, P>;
  using S = proprio_test::SyntheticImus<Model, M, with_rates<Strategy>>;
  const auto noise = bench_noise<Model, S>();
  proprio::DynamicEstimator<Strategy> est(proprio::to_dynamic(proprio::model_data<Model>()),
                                          proprio::to_dynamic(proprio::sensor_data<S>()),
                                          proprio::DynamicNoise::make(noise.R(), noise.Qz(), noise.Cf()));
  if (est.status() != proprio::Status::ok) {
    state.SkipWithError(proprio::to_string(est.status()));
    return;
  }
  const Samples<Model, S> s;
  std::vector<Eigen::VectorXd> y(s.y.begin(), s.y.end()), p(s.p.begin(), s.p.end());
  timed_loop(state, Samples<Model, S>::n, [&](int i) {
    return est.step(y[static_cast<std::size_t>(i)], p[static_cast<std::size_t>(i)]);
  });
}

inline std::string bench_name(const char* strategy, const char* kind, int r, int m) {
  return std::string(strategy) + "/" + kind + "/r:" + std::to_string(r) + "/imus:" + std::to_string(m);
}

template <class Strategy, int R, int M>
void register_fixed(const char* name) {
  benchmark::RegisterBenchmark(bench_name(name, "Fixed", R, M).c_str(), fixed_case<Strategy, R, M>)
      ->Iterations(200000)->Unit(benchmark::kNanosecond);
}

/// The dynamic path for every observable (r, m) of the grid (6m >= r).
template <class Strategy>
void register_dynamic_grid(const char* name) {
  auto reg = [&](auto rc, auto mc) {
    constexpr int R = decltype(rc)::value, M = decltype(mc)::value;
    if constexpr (6 * M >= R)
      benchmark::RegisterBenchmark(bench_name(name, "Dynamic", R, M).c_str(), dynamic_case<Strategy, R, M>)
          ->Iterations(50000)->Unit(benchmark::kNanosecond);
  };
  auto for_m = [&](auto rc) {
    reg(rc, std::integral_constant<int, 1>{});
    reg(rc, std::integral_constant<int, 2>{});
    reg(rc, std::integral_constant<int, 3>{});
    reg(rc, std::integral_constant<int, 4>{});
  };
  for_m(std::integral_constant<int, 2>{});
  for_m(std::integral_constant<int, 4>{});
  for_m(std::integral_constant<int, 6>{});
  for_m(std::integral_constant<int, 8>{});
  for_m(std::integral_constant<int, 12>{});
  for_m(std::integral_constant<int, 16>{});
  for_m(std::integral_constant<int, 20>{});
}

}  // namespace proprio_bench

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
