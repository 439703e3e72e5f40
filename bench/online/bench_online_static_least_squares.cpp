// StaticLeastSquares step latency, fixed vs dynamic sizes.
#include "bench_common.hpp"

PROPRIO_BENCH_COUNT_ALLOCATIONS

namespace {
using proprio::strategies::StaticLeastSquares;
const int registered = [] {
  using namespace proprio_bench;
  const char* n = "StaticLeastSquares";
  register_fixed<StaticLeastSquares, 2, 1>(n);
  register_fixed<StaticLeastSquares, 6, 2>(n);
  register_fixed<StaticLeastSquares, 12, 2>(n);
  register_fixed<StaticLeastSquares, 20, 4>(n);
  register_dynamic_grid<StaticLeastSquares>(n);
  return 0;
}();
}  // namespace

BENCHMARK_MAIN();
