// AugmentedKalman step latency (fixed vs dynamic sizes) and Switching vs the direct estimator.
#include "bench_common.hpp"
#include "proprio/switching.hpp"

PROPRIO_BENCH_COUNT_ALLOCATIONS

namespace {
using proprio::strategies::AugmentedKalman;

// Two r = 6 cases for the switching benchmark (identity transfers: only the dispatch is timed).
using CaseA = proprio_test::Synthetic<6, 3, 2, 1, 1>;
using CaseB = proprio_test::Synthetic<6, 3, 2, 1, 2>;
struct BenchCases {
  using models = std::tuple<CaseA, CaseB>;
  template <std::size_t To, std::size_t From>
  static Eigen::Matrix<double, 6, 6> transfer() { return Eigen::Matrix<double, 6, 6>::Identity(); }
};

void switching_case(benchmark::State& state) {
  using SA = proprio_test::SyntheticImus<CaseA, 2, true>;
  using SB = proprio_test::SyntheticImus<CaseB, 2, true>;
  using N = proprio::NoiseFor<CaseA, SA>;
  using EA = proprio::Estimator<CaseA, SA, N, AugmentedKalman>;
  using EB = proprio::Estimator<CaseB, SB, N, AugmentedKalman>;
  const N noise = proprio_bench::bench_noise<CaseA, SA>();
  proprio::SwitchingEstimator<BenchCases, EA, EB> sw{EA{noise}, EB{noise}};
  sw.switch_to(1);
  const proprio_bench::Samples<CaseB, SB> s;
  proprio_bench::timed_loop(state, proprio_bench::Samples<CaseB, SB>::n, [&](int i) {
    return sw.step(s.y[static_cast<std::size_t>(i)], s.p[static_cast<std::size_t>(i)]);
  });
}

void direct_case(benchmark::State& state) {
  using SB = proprio_test::SyntheticImus<CaseB, 2, true>;
  using N = proprio::NoiseFor<CaseB, SB>;
  proprio::Estimator<CaseB, SB, N, AugmentedKalman> est(proprio_bench::bench_noise<CaseB, SB>());
  const proprio_bench::Samples<CaseB, SB> s;
  proprio_bench::timed_loop(state, proprio_bench::Samples<CaseB, SB>::n, [&](int i) {
    return est.step(s.y[static_cast<std::size_t>(i)], s.p[static_cast<std::size_t>(i)]);
  });
}

const int registered = [] {
  using namespace proprio_bench;
  const char* n = "AugmentedKalman";
  register_fixed<AugmentedKalman, 2, 1>(n);
  register_fixed<AugmentedKalman, 4, 1>(n);
  register_fixed<AugmentedKalman, 6, 1>(n);
  register_fixed<AugmentedKalman, 6, 2>(n);
  register_fixed<AugmentedKalman, 6, 3>(n);
  register_fixed<AugmentedKalman, 6, 4>(n);
  register_fixed<AugmentedKalman, 8, 2>(n);
  register_fixed<AugmentedKalman, 12, 2>(n);
  register_fixed<AugmentedKalman, 16, 3>(n);
  register_fixed<AugmentedKalman, 20, 4>(n);
  register_dynamic_grid<AugmentedKalman>(n);
  benchmark::RegisterBenchmark("Switching/Fixed/r:6/imus:2", switching_case)->Iterations(200000)->Unit(benchmark::kNanosecond);
  benchmark::RegisterBenchmark("Direct/Fixed/r:6/imus:2", direct_case)->Iterations(200000)->Unit(benchmark::kNanosecond);
  return 0;
}();
}  // namespace

BENCHMARK_MAIN();
