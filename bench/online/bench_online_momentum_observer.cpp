// MomentumObserver step latency on the grid r in {2, 4, 6, 8, 12, 16, 20} x 1..4 IMUs (observable points),
// fixed against dynamic sizes.
#include "bench_common.hpp"

PROPRIO_BENCH_COUNT_ALLOCATIONS

namespace {
const int registered = [] {
  proprio_bench::register_grid<proprio::strategies::MomentumObserver>("MomentumObserver");
  return 0;
}();
}  // namespace

BENCHMARK_MAIN();
