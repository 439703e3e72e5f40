// A sensor set the generator marked unobservable (rank H U_1 < r, MATH.md §7).
#include "common.hpp"
#include "proprio/strategies/augmented_kalman.hpp"

struct Imus : cf::OscillatorImus {
#ifdef PROPRIO_KO
  static constexpr bool observable = false;
#endif
};

int main() {
  // the class-level checks fire when the type is instantiated: no member needs compiling
  return sizeof(proprio::Estimator<cf::Oscillator, Imus, cf::OscNoise, proprio::strategies::AugmentedKalman>) > 0 ? 0 : 1;
}
