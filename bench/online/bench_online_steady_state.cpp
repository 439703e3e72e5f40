// SteadyStateKalman step latency, fixed vs dynamic sizes.
#include "bench_common.hpp"

PROPRIO_BENCH_COUNT_ALLOCATIONS

namespace {
using proprio::strategies::SteadyStateKalman;
const int registered = [] {
  using namespace proprio_bench;
  const char* n = "SteadyStateKalman";
  register_fixed<SteadyStateKalman, 2, 1>(n);
  register_fixed<SteadyStateKalman, 6, 2>(n);
  register_fixed<SteadyStateKalman, 12, 2>(n);
  register_fixed<SteadyStateKalman, 20, 4>(n);
  register_dynamic_grid<SteadyStateKalman>(n);
  return 0;
}();
}  // namespace

BENCHMARK_MAIN();
