// A noise type whose R does not match the sensor set's measurement rows.
#include "common.hpp"

int main() {
#ifdef PROPRIO_KO
  using N = proprio::Noise<6, 4, 1>;  // forgot the rate rows: ny is 12
#else
  using N = proprio::Noise<12, 4, 1>;
#endif
  proprio::Estimator<cf::Oscillator, cf::OscillatorImus, N, proprio::strategies::AugmentedKalman> e(N{});
  return static_cast<int>(e.status());
}
