// A sensor set declaring a different number of pressure inputs than the model has chambers.
#include "common.hpp"

struct Imus : cf::ActuatedImus {
#ifdef PROPRIO_KO
  static constexpr int pressures = 3;
#endif
};

int main() {
  using N = proprio::NoiseFor<cf::Actuated, cf::ActuatedImus>;
  proprio::Estimator<cf::Actuated, Imus, N, proprio::strategies::AugmentedKalman> e(N{});
  return static_cast<int>(e.status());
}
