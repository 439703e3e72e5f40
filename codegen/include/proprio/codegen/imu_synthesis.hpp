#pragma once
// Synthetic IMU readings from the full-order simulation (the validation side, issue 6): what an
// IMU bonded to a plate of the FEM mesh would read, body frame, with MPU-9250-like noise. The
// online raw-IMU helper (include/proprio/imu.hpp) turns these back into the relative
// measurements of MATH.md §6.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <random>
#include <vector>

#include "proprio/codegen/fem.hpp"
#include "proprio/codegen/sensors.hpp"

namespace proprio::codegen {

/// White-noise model of one IMU. Each sample's noise is N(0, sigma^2) per axis with
/// sigma = density * sqrt(equivalent noise bandwidth), plus a constant gyro bias drawn once.
struct ImuNoise {
  double gyro_density = 0.0;   ///< rad/s/sqrt(Hz)
  double accel_density = 0.0;  ///< m/s^2/sqrt(Hz)
  double bandwidth_hz = 0.0;   ///< equivalent noise bandwidth of the sensor's low-pass
  double gyro_bias = 0.0;      ///< rad/s, standard deviation of each axis's constant bias
  double gyro_sigma() const;   ///< rad/s per sample
  double accel_sigma() const;  ///< m/s^2 per sample
  /// MPU-9250 data sheet figures: gyro 0.01 deg/s/sqrt(Hz), accelerometer 300 ug/sqrt(Hz), with
  /// the 184 Hz digital low-pass (equivalent noise bandwidth 1.57 x 184 Hz for a first-order
  /// roll-off), gyro bias 0.05 deg/s after calibration (our assumption).
  static ImuNoise mpu9250();
  static ImuNoise none() { return {}; }
};

/// One raw sample, body frame: specific force (reads +g upward at rest) and angular rate.
struct ImuReading {
  Eigen::Vector3d accel = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero();
};

/// The true motion of one plate at one instant.
struct PlateMotion {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  ///< dR: current from rest (Kabsch fit)
  Eigen::Vector3d omega = Eigen::Vector3d::Zero();         ///< world-frame angular velocity
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();  ///< of the plate's centroid, world
};

/// Rigid motion of a plate from the FEM displacement, velocity and acceleration (free dofs):
/// rotation by the Kabsch fit of the three nodes, angular velocity by least squares on
/// v_a - v_c = omega x (y_a - c).
PlateMotion plate_motion(const FemModel& model, const ImuPlate& plate, const Eigen::VectorXd& x,
                         const Eigen::VectorXd& v, const Eigen::VectorXd& a);

class ImuSynthesizer {
 public:
  /// `gravity` is the world gravity vector (m/s^2); each IMU's rest orientation is
  /// world-from-body `mounting[i]` (identity when not given).
  ImuSynthesizer(const FemModel& model, std::vector<ImuPlate> plates, ImuNoise noise, std::uint64_t seed,
                 Eigen::Vector3d gravity = Eigen::Vector3d(0, 0, -9.80665),
                 std::vector<Eigen::Quaterniond> mounting = {});

  /// Readings of every IMU for the state (x, v) and acceleration a (free dofs).
  void sample(const Eigen::VectorXd& x, const Eigen::VectorXd& v, const Eigen::VectorXd& a,
              std::vector<ImuReading>& out);
  /// The readings an IMU gives at rest (noise-free), to initialise its attitude filter.
  ImuReading rest_reading(std::size_t imu) const;
  const Eigen::Quaterniond& mounting(std::size_t imu) const { return mounting_.at(imu); }
  const std::vector<ImuPlate>& plates() const { return plates_; }

 private:
  const FemModel& model_;
  std::vector<ImuPlate> plates_;
  ImuNoise noise_;
  Eigen::Vector3d gravity_;
  std::vector<Eigen::Quaterniond> mounting_;
  std::vector<Eigen::Vector3d> bias_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

}  // namespace proprio::codegen
