// A sensor set generated for one model used with another.
#include "common.hpp"
#include "proprio/strategies/augmented_kalman.hpp"

struct OtherModel : cf::Oscillator {};  // same sizes, different type: another contact case

int main() {
#ifdef PROPRIO_KO
  using Model = OtherModel;
#else
  using Model = cf::Oscillator;
#endif
  // the class-level checks fire when the type is instantiated: no member needs compiling
  return sizeof(proprio::Estimator<Model, cf::OscillatorImus, cf::OscNoise, proprio::strategies::AugmentedKalman>) > 0 ? 0 : 1;
}
