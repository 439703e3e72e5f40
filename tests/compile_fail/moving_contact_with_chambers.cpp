// MovingContactEstimator over contact cases whose models have pressure chambers (not supported:
// the chambers' response would have to be carried across a change of contact case).
#include "common.hpp"
#include "proprio/moving_contact.hpp"

#ifdef PROPRIO_KO
struct Cases {
  using models = std::tuple<cf::Actuated, cf::Actuated>;
  using sensors = std::tuple<cf::ActuatedImus, cf::ActuatedImus>;
};
#else
struct Cases {
  using models = std::tuple<cf::Oscillator, cf::Oscillator>;
  using sensors = std::tuple<cf::OscillatorImus, cf::OscillatorImus>;
};
#endif

int main() { return static_cast<int>(sizeof(proprio::MovingContactEstimator<Cases>) > 0 ? 0 : 1); }
