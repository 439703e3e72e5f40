// Compile-fail tests: small model and sensor types shared by the _ok/_ko sources.
#pragma once

#include "models/oscillator.hpp"
#include "models/synthetic.hpp"
#include "proprio/estimator.hpp"

namespace cf {
using proprio_test::Oscillator;
using proprio_test::OscillatorImus;
using Actuated = proprio_test::Synthetic<2, 1, 2>;  // two chambers
using ActuatedImus = proprio_test::SyntheticImus<Actuated, 1, true>;
using OscNoise = proprio::NoiseFor<Oscillator, OscillatorImus>;
}  // namespace cf
