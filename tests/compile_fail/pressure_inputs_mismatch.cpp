// A sensor set declaring a different number of pressure inputs than the model has chambers.
#include "common.hpp"
#include "proprio/strategies/augmented_kalman.hpp"

struct Imus : cf::ActuatedImus {
#ifdef PROPRIO_KO
  static constexpr int pressures = 3;
#endif
};

int main() {
  using N = proprio::NoiseFor<cf::Actuated, cf::ActuatedImus>;
  // the class-level checks fire when the type is instantiated: no member needs compiling
  return sizeof(proprio::Estimator<cf::Actuated, Imus, N, proprio::strategies::AugmentedKalman>) > 0 ? 0 : 1;
}
