// A sensor set generated for one model used with another.
#include "common.hpp"

struct OtherModel : cf::Oscillator {};  // same sizes, different type: another contact case

int main() {
#ifdef PROPRIO_KO
  using Model = OtherModel;
#else
  using Model = cf::Oscillator;
#endif
  proprio::Estimator<Model, cf::OscillatorImus, cf::OscNoise, proprio::strategies::AugmentedKalman> e(cf::OscNoise{});
  return static_cast<int>(e.status());
}
