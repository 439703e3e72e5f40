// proprio online side, internal header of two public types: the IMU mask of a sample and the row
// layout of the measurement vector (MATH.md (3.12)), documented with the sensor-set concept in
// sensors.hpp, which includes this. Here so that the strategies' internal helpers
// (detail/common.hpp) need no public header.
#pragma once

#include <cstdint>

namespace proprio {

/// Which IMUs are missing in a sample (bit i set = IMU i masked: predict-only for its rows).
struct ImuMask {
  std::uint32_t missing = 0;
  static constexpr ImuMask none() noexcept { return ImuMask{0u}; }
  static constexpr ImuMask only_missing(int imu) noexcept { return ImuMask{1u << imu}; }
  constexpr bool is_missing(int imu) const noexcept { return ((missing >> imu) & 1u) != 0u; }
  constexpr bool any() const noexcept { return missing != 0u; }
  constexpr ImuMask with_missing(int imu) const noexcept { return ImuMask{missing | (1u << imu)}; }
};

/// Row layout of y for m IMUs (sensors.hpp: rates rows first, then displacement rows).
struct MeasurementLayout {
  int imus = 0;
  bool rates = false;
  constexpr int rows() const noexcept { return (rates ? 12 : 6) * imus; }
  /// Independent values among the rows: each IMU's 6 rows of a kind are A theta, a plate rotation
  /// of 3 components (plate_rows_covariance, imu_noise.hpp), so a consistent filter's normalized
  /// innovation squared has this many degrees of freedom, not rows() (MATH.md §11).
  constexpr int rank() const noexcept { return (rates ? 6 : 3) * imus; }
  constexpr int displacement_row(int imu) const noexcept { return (rates ? 6 * imus : 0) + 6 * imu; }
  constexpr int velocity_row(int imu) const noexcept { return 6 * imu; }  // only if rates
};

}  // namespace proprio
