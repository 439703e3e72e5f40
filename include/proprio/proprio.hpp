// proprio online side: umbrella header (Eigen only, header-only). See docs/online.md.
#pragma once

#include "proprio/status.hpp"
#include "proprio/model.hpp"
#include "proprio/sensors.hpp"
#include "proprio/noise.hpp"
#include "proprio/imu.hpp"
#include "proprio/strategies/static_least_squares.hpp"
#include "proprio/strategies/augmented_kalman.hpp"
#include "proprio/strategies/steady_state_kalman.hpp"
#include "proprio/strategies/momentum_observer.hpp"
#include "proprio/estimator.hpp"
#include "proprio/switching.hpp"
#include "proprio/moving_contact.hpp"
#include "proprio/dynamic.hpp"
