// Actuation (pressures) given to the estimator of a model without pressure chambers.
#include "common.hpp"
#include "proprio/strategies/augmented_kalman.hpp"

using Est = proprio::Estimator<cf::Oscillator, cf::OscillatorImus, cf::OscNoise, proprio::strategies::AugmentedKalman>;
// As with a generated estimators library: the filter itself is compiled elsewhere, so this
// translation unit compiles the two step() forms (where the check sits) and nothing below them.
extern template class proprio::Estimator<cf::Oscillator, cf::OscillatorImus, cf::OscNoise, proprio::strategies::AugmentedKalman>;

int main() {
  Est e(cf::OscNoise{});
  const Eigen::Matrix<double, 12, 1> y = Eigen::Matrix<double, 12, 1>::Zero();
#ifdef PROPRIO_KO
  const Eigen::Vector2d pressures(1.0, 2.0);
  return static_cast<int>(e.step(y, pressures));
#else
  return static_cast<int>(e.step(y));
#endif
}
