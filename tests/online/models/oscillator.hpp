// Test model with known answers: a two-mode oscillator (r = 2), one force component (q = 1),
// no chambers, one IMU with rates. Mr, Cr, Kr are literals; A1, Af, Ap follow from MATH.md §4.
#pragma once

#include "models/pmi.hpp"
#include "proprio/sensors.hpp"

namespace proprio_test {

/// The oscillator's matrices (models.cpp): Mr, Kr literals, Rayleigh Cr = 0.5 Mr + 0.002 Kr
/// (MATH.md §1), Brf = (1, 0.4), outputs U1_out; the projection gain, Phi_out and A1, Af, Ap
/// follow from them.
proprio::DynamicModel oscillator_model(double dt);

struct Oscillator : ModelFromData<Oscillator, 2, 1, 0, 1> {
  static constexpr double dt = 1e-3;
  static constexpr const char* name = "oscillator";
  static constexpr int contact_case = 0;
  static const Data& data() {
    static const Data d = fixed_model<Data>(oscillator_model(dt));
    return d;
  }
};

struct OscillatorImus {
  using model = Oscillator;
  static constexpr int imus = 1;
  static constexpr bool rates = true;
  static constexpr bool observable = true;
  static constexpr int pressures = 0;
  static Eigen::Matrix<double, 6, 2> HU1() {
    Eigen::Matrix<double, 6, 2> h;
    h << 1.0, 0.0, 0.0, 1.0, 0.5, 0.5, -0.2, 0.7, 0.3, -0.4, 0.1, 0.9;
    return h;
  }
};

}  // namespace proprio_test
