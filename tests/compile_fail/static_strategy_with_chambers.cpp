// The static least-squares strategy (no actuation, MATH.md §5) on a model with chambers.
#include "common.hpp"
#include "proprio/strategies/augmented_kalman.hpp"
#include "proprio/strategies/static_least_squares.hpp"

int main() {
  using N = proprio::NoiseFor<cf::Actuated, cf::ActuatedImus>;
#ifdef PROPRIO_KO
  using Strategy = proprio::strategies::StaticLeastSquares;
#else
  using Strategy = proprio::strategies::AugmentedKalman;
#endif
  // the class-level checks fire when the type is instantiated: no member needs compiling
  return sizeof(proprio::Estimator<cf::Actuated, cf::ActuatedImus, N, Strategy>) > 0 ? 0 : 1;
}
