#pragma once
// Standard-normal draws into fixed-size vectors, in an order every compiler keeps.
#include <Eigen/Core>

#include <random>

namespace proprio::codegen {

/// A standard-normal 3-vector from `rng`, one draw per component, z first. A constructor's
/// arguments have no evaluation order, so Vector3d(normal(rng), normal(rng), normal(rng)) gives
/// each compiler its own vector for the same seed (GCC draws z first, Clang x); z first keeps the
/// records that docs/ was measured on.
template <class Engine>
Eigen::Vector3d normal_vector3(std::normal_distribution<double>& normal, Engine& rng) {
  Eigen::Vector3d d;
  for (int c = 2; c >= 0; --c) d(c) = normal(rng);
  return d;
}

}  // namespace proprio::codegen
