// A sensor set the generator marked unobservable (rank H U_1 < r, MATH.md §7).
#include "common.hpp"

struct Imus : cf::OscillatorImus {
#ifdef PROPRIO_KO
  static constexpr bool observable = false;
#endif
};

int main() {
  proprio::Estimator<cf::Oscillator, Imus, cf::OscNoise, proprio::strategies::AugmentedKalman> e(cf::OscNoise{});
  return static_cast<int>(e.status());
}
