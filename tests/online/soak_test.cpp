// 10^5-step AugmentedKalman soak (default run); the 10^7 one is soak_long_test.cpp.
#include "soak.hpp"

TEST(Soak, AugmentedKalman1e5Steps) { proprio_test::run_soak(100000, 20); }
