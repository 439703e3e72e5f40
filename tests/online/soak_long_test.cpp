// 10^7-step AugmentedKalman soak, labelled "long" (outside the default run).
#include "soak.hpp"

TEST(Soak, AugmentedKalman1e7Steps) { proprio_test::run_soak(10000000, 200); }
