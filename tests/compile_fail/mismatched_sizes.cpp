// A sensor set whose H U_1 block does not have r columns.
#include "common.hpp"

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
  proprio::Estimator<cf::Oscillator, BadImus, N, proprio::strategies::SteadyStateKalman> e(N{});
  return static_cast<int>(e.status());
}
