// Must NOT compile: a sensor set the generator marked unobservable (rank(H U_1) < r, MATH.md §7)
// is refused by the estimator's compile-time check. The test matches the static_assert message.
#include "proprio/estimator.hpp"
#include "proprio/robots/tiny_one_imu/tiny_one_imu.hpp"
#include "proprio/strategies/steady_state_kalman.hpp"

namespace robot = proprio::robots::tiny_one_imu;
using Est = proprio::Estimator<robot::tip, robot::tip_sensors, proprio::NoiseFor<robot::tip, robot::tip_sensors>,
                               proprio::strategies::SteadyStateKalman>;

int main() { return sizeof(Est) > 0 ? 0 : 1; }
