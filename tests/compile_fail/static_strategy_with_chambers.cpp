// The static least-squares strategy (no actuation, MATH.md §5) on a model with chambers.
#include "common.hpp"

int main() {
  using N = proprio::NoiseFor<cf::Actuated, cf::ActuatedImus>;
#ifdef PROPRIO_KO
  using Strategy = proprio::strategies::StaticLeastSquares;
#else
  using Strategy = proprio::strategies::AugmentedKalman;
#endif
  proprio::Estimator<cf::Actuated, cf::ActuatedImus, N, Strategy> e(N{});
  return static_cast<int>(e.status());
}
