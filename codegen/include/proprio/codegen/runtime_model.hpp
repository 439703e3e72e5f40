#pragma once
// One generated contact case as the online side's run-time-sized model, sensor set and default
// noise (include/proprio/model.hpp, sensors.hpp, noise.hpp): the numbers emit_headers() writes into
// <case>.hpp, taken from the same place, so that a DynamicEstimator built from them runs as the
// fixed-size generated estimator does (`proprio estimate`, docs/replay.md).
#include "proprio/codegen/emit.hpp"
#include "proprio/model.hpp"
#include "proprio/noise.hpp"
#include "proprio/sensors.hpp"

namespace proprio::codegen {

/// The model concept's matrices of case `index` of `robot` (A1, Af, Ap of the PMI discretization,
/// MATH.md §4; Mr, Cr, Kr, Brf, Brp; the projection gain (3.5); U1_out, Phi_out), its dt and its
/// contact_case index. Throws GenerateError for an index out of range.
DynamicModel runtime_model(const GeneratedRobot& robot, std::size_t index);

/// H U_1 (6m x r) and the full model's static response H K^-1 A_e (6m x q) of case `index`, with
/// the robot's IMU count and rate rows. Throws GenerateError for an index out of range.
DynamicSensors runtime_sensors(const GeneratedRobot& robot, std::size_t index);

/// The generator's default noise of case `index` (docs/codegen.md, "Default noise"): R, Q_z and
/// C_f diagonal, the <case>_sensors::default_*_diagonal() of the generated headers. Throws
/// GenerateError for an index out of range or a noise that is not positive definite.
DynamicNoise runtime_default_noise(const GeneratedRobot& robot, std::size_t index);

}  // namespace proprio::codegen
