#pragma once
// Small 3-D geometry shared by the IMU sources (sensors.cpp, imu_synthesis.cpp); not installed.
#include <Eigen/Core>

namespace proprio::codegen::detail {

/// [v]_x, the matrix of the cross product: [v]_x w = v x w, so theta x p = -[p]_x theta.
inline Eigen::Matrix3d cross_matrix(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

}  // namespace proprio::codegen::detail
