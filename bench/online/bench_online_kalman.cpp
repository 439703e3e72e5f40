// AugmentedKalman step latency on the grid r in {2, 4, 6, 8, 12, 16, 20} x 1..4 IMUs (observable
// points), fixed against dynamic sizes, and Switching/Fixed/r:6/imus:2 (a SwitchingEstimator over
// two r = 6 cases, scheduled mode, stepping case 1) against Direct/Fixed/r:6/imus:2 (the same
// case's estimator stepped directly): the switching overhead is the dispatch on the active case.
#include "bench_common.hpp"
#include "proprio/strategies/augmented_kalman.hpp"

PROPRIO_BENCH_GRID(proprio::strategies::AugmentedKalman, "AugmentedKalman");

#ifndef PROPRIO_BENCH_FIXED_R  // the program's own translation unit (bench_common.hpp)
#include "proprio/switching.hpp"

namespace {
using proprio::strategies::AugmentedKalman;
using EA = proprio_bench::FixedEstimator<AugmentedKalman, 6, 2, 1>;
using EB = proprio_bench::FixedEstimator<AugmentedKalman, 6, 2, 2>;
struct BenchCases {
  using models = std::tuple<EA::model, EB::model>;
  template <std::size_t To, std::size_t From>
  static Eigen::Matrix<double, 6, 6> transfer() { return Eigen::Matrix<double, 6, 6>::Identity(); }
};

EB::noise_type case_noise(const proprio_bench::Problem& pb) {
  const proprio::DynamicNoise n = pb.noise();
  return EB::noise_type::make(n.R(), n.Qz(), n.Cf());
}

void switching_case(benchmark::State& state) {
  const proprio_bench::Problem pb(6, 2, 2, true, 2);  // case B's model and samples
  proprio::SwitchingEstimator<BenchCases, EA, EB> sw{EA{case_noise(pb)}, EB{case_noise(pb)}};
  if (sw.status() != proprio::Status::ok || sw.switch_to(1) != proprio::Status::ok) {
    state.SkipWithError("switching estimator not initialized");
    return;
  }
  const auto y = pb.fixed_y<EB::ny>();
  const auto p = pb.fixed_p<EB::p>();
  proprio_bench::timed_loop(state, proprio_bench::Problem::n, [&](int i) {
    return sw.step(y[static_cast<std::size_t>(i)], p[static_cast<std::size_t>(i)]);
  });
}

void direct_case(benchmark::State& state) {
  const proprio_bench::Problem pb(6, 2, 2, true, 2);
  EB est(case_noise(pb));
  proprio_bench::run_fixed(state, est, pb);
}

const int registered = [] {
  using namespace proprio_bench;
  benchmark::RegisterBenchmark("Switching/Fixed/r:6/imus:2", switching_case)
      ->Iterations(fixed_iterations)->Unit(benchmark::kNanosecond);
  benchmark::RegisterBenchmark("Direct/Fixed/r:6/imus:2", direct_case)
      ->Iterations(fixed_iterations)->Unit(benchmark::kNanosecond);
  return 0;
}();
}  // namespace
#endif
