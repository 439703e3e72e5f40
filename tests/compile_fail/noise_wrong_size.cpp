// A noise type whose R does not match the sensor set's measurement rows.
#include "common.hpp"
#include "proprio/strategies/augmented_kalman.hpp"

int main() {
#ifdef PROPRIO_KO
  using N = proprio::Noise<6, 4, 1>;  // forgot the rate rows: ny is 12
#else
  using N = proprio::Noise<12, 4, 1>;
#endif
  // the class-level checks fire when the type is instantiated: no member needs compiling
  return sizeof(proprio::Estimator<cf::Oscillator, cf::OscillatorImus, N, proprio::strategies::AugmentedKalman>) > 0 ? 0 : 1;
}
