// MomentumObserver step latency on the grid r in {2, 4, 6, 8, 12, 16, 20} x 1..4 IMUs (observable points),
// fixed against dynamic sizes.
#include "bench_common.hpp"
#include "proprio/strategies/momentum_observer.hpp"

PROPRIO_BENCH_GRID(proprio::strategies::MomentumObserver, "MomentumObserver");
