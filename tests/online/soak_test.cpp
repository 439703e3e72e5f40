// AugmentedKalman soaks: 10^5 steps in the default run, 10^7 in the suite SoakLong (label "long",
// outside the default run; tests/CMakeLists.txt).
#include "soak.hpp"

TEST(Soak, AugmentedKalman1e5Steps) { proprio_test::run_soak(100000, 20); }

TEST(SoakLong, AugmentedKalman1e7Steps) { proprio_test::run_soak(10000000, 200); }
