// MovingContactEstimator needs each contact case's sensor set (its H U_1 and static response), not
// only the models: a cases type made for the SwitchingEstimator (models and transfers) is refused.
#include "common.hpp"
#include "proprio/moving_contact.hpp"

struct Cases {
  using models = std::tuple<cf::Oscillator, cf::Oscillator>;
#ifndef PROPRIO_KO
  using sensors = std::tuple<cf::OscillatorImus, cf::OscillatorImus>;
#endif
};

int main() { return static_cast<int>(sizeof(proprio::MovingContactEstimator<Cases>) > 0 ? 0 : 1); }
