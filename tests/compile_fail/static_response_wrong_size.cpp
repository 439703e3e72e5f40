// A sensor set whose optional static response at the sensors (H K^-1 A_e) does not have q columns.
#include "common.hpp"
#include "proprio/strategies/static_least_squares.hpp"

struct BadResponse {
  using model = cf::Oscillator;
  static constexpr int imus = 1;
  static constexpr bool rates = true;
  static constexpr bool observable = true;
  static constexpr int pressures = 0;
  static Eigen::Matrix<double, 6, 2> HU1() { return Eigen::Matrix<double, 6, 2>::Identity(); }
#ifdef PROPRIO_KO
  static Eigen::Matrix<double, 6, 2> static_response() { return Eigen::Matrix<double, 6, 2>::Identity(); }
#else
  static Eigen::Matrix<double, 6, 1> static_response() { return Eigen::Matrix<double, 6, 1>::Ones(); }
#endif
};

int main() {
  using N = proprio::NoiseFor<cf::Oscillator, BadResponse>;
  // the class-level checks fire when the type is instantiated: no member needs compiling
  return sizeof(proprio::Estimator<cf::Oscillator, BadResponse, N, proprio::strategies::StaticLeastSquares>) > 0 ? 0 : 1;
}
