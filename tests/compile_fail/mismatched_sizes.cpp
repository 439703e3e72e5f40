// A sensor set whose H U_1 block does not have r columns.
#include "common.hpp"
#include "proprio/strategies/steady_state_kalman.hpp"

struct BadImus {
  using model = cf::Oscillator;
  static constexpr int imus = 1;
  static constexpr bool rates = true;
  static constexpr bool observable = true;
  static constexpr int pressures = 0;
#ifdef PROPRIO_KO
  static Eigen::Matrix<double, 6, 3> HU1() { return Eigen::Matrix<double, 6, 3>::Zero(); }
#else
  static Eigen::Matrix<double, 6, 2> HU1() { return Eigen::Matrix<double, 6, 2>::Zero(); }
#endif
};

int main() {
  using N = proprio::NoiseFor<cf::Oscillator, BadImus>;
  // the class-level checks fire when the type is instantiated: no member needs compiling
  return sizeof(proprio::Estimator<cf::Oscillator, BadImus, N, proprio::strategies::SteadyStateKalman>) > 0 ? 0 : 1;
}
