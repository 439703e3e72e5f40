// MomentumObserver step latency, fixed vs dynamic sizes.
#include "bench_common.hpp"

PROPRIO_BENCH_COUNT_ALLOCATIONS

namespace {
using proprio::strategies::MomentumObserver;
const int registered = [] {
  using namespace proprio_bench;
  const char* n = "MomentumObserver";
  register_fixed<MomentumObserver, 2, 1>(n);
  register_fixed<MomentumObserver, 6, 2>(n);
  register_fixed<MomentumObserver, 12, 2>(n);
  register_fixed<MomentumObserver, 20, 4>(n);
  register_dynamic_grid<MomentumObserver>(n);
  return 0;
}();
}  // namespace

BENCHMARK_MAIN();
