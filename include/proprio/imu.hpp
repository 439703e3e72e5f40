// proprio online side: raw IMU samples (body-frame accelerometer and gyro) to the relative
// measurements of MATH.md §6, (4.2)-(4.3):
//   d = [u_i - u_j; u_j - u_k] = (dR - I) [p_ij(0); p_jk(0)],   dR = R(t) R(0)^T
//   v = d'                      = [w x dR p_ij(0); w x dR p_jk(0)], w = R(t) omega_body
// with R(t) the IMU's world-from-body orientation and p_ij(0) = x_i - x_j of the plate nodes at
// rest (world frame).
//
// Orientation: a complementary filter on the unit quaternion (Mahony's, proportional term):
// the gyro is integrated exactly over each sample (q <- q * exp(omega dt / 2)), then the tilt is
// pulled toward the accelerometer's gravity direction with gain tilt_gain (1/s), only while
// | |a| - g | < accel_tolerance * g (the thesis's "acceleration small enough").
// WHAT IT CANNOT SEE: rotation about the gravity axis (heading / yaw, world z). The accelerometer
// is blind to it, so that component is the integral of the gyro alone: it is exact only up to
// the gyro's bias and noise, and drifts without bound. Relative displacements produced by a
// rotation of the plate about the vertical therefore carry that drift; a placement whose IMUs
// mainly rotate about gravity (a robot bending in the horizontal plane) needs a magnetometer or
// another heading reference, which this helper does not take.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>

#include "proprio/sensors.hpp"
#include "proprio/status.hpp"

namespace proprio {

/// One raw sample, body frame: specific force in m/s^2 (reads +g upward at rest), rate in rad/s.
struct RawImuSample {
  Eigen::Vector3d accel = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero();
};

/// Rest geometry of an IMU plate (MATH.md §6): world-frame relative vectors of three plate nodes
/// i < j < k, p_ij(0) = x_i - x_j and p_jk(0) = x_j - x_k.
struct ImuPlate {
  Eigen::Vector3d p_ij = Eigen::Vector3d::Zero();
  Eigen::Vector3d p_jk = Eigen::Vector3d::Zero();
};

struct ImuFilterOptions {
  double tilt_gain = 2.0;         ///< 1/s, accelerometer correction of the tilt
  double gravity = 9.80665;       ///< m/s^2
  double accel_tolerance = 0.1;   ///< relative; no correction when |a| is farther from g
};

/// World-from-body orientation from gyro + accelerometer (tilt observable, yaw gyro-only).
class ImuAttitudeFilter {
 public:
  Status init(const Eigen::Quaterniond& world_from_body, const ImuFilterOptions& o = ImuFilterOptions{}) noexcept {
    if (!world_from_body.coeffs().allFinite() || !(world_from_body.norm() > 0.0) || !(o.tilt_gain >= 0.0) ||
        !(o.gravity > 0.0) || !(o.accel_tolerance >= 0.0))
      return status_ = Status::invalid_argument;
    q_ = world_from_body.normalized();
    opt_ = o;
    return status_ = Status::ok;
  }

  /// Initial tilt from one accelerometer sample at rest, heading (yaw) set to `yaw` (unobservable).
  Status init_from_accel(const Eigen::Vector3d& accel, double yaw = 0.0,
                         const ImuFilterOptions& o = ImuFilterOptions{}) noexcept {
    if (!accel.allFinite() || !(accel.norm() > 0.0)) return status_ = Status::invalid_argument;
    // body-frame up direction; the rotation taking it onto world z gives the tilt
    const Eigen::Quaterniond tilt = Eigen::Quaterniond::FromTwoVectors(accel.normalized(), Eigen::Vector3d::UnitZ());
    return init(Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ())) * tilt, o);
  }

  /// Integrates one sample over dt. NaN/Inf input: rejected_nan, orientation unchanged.
  Status update(const RawImuSample& s, double dt) noexcept {
    if (status_ != Status::ok) return Status::not_initialized;
    if (!s.accel.allFinite() || !s.gyro.allFinite() || !std::isfinite(dt)) return Status::rejected_nan;
    if (!(dt > 0.0)) return Status::invalid_argument;
    // predict with the gyro, then correct the tilt with the accelerometer sample of the same
    // instant (correcting before integrating would lag the estimate by one sample's rotation)
    const double angle = s.gyro.norm() * dt;
    if (angle > 0.0) q_ = q_ * Eigen::Quaterniond(Eigen::AngleAxisd(angle, s.gyro.normalized()));
    const double an = s.accel.norm();
    if (an > 0.0 && std::abs(an - opt_.gravity) < opt_.accel_tolerance * opt_.gravity) {
      const Eigen::Vector3d up_meas = s.accel / an;                                  // body frame
      const Eigen::Vector3d up_est = q_.conjugate() * Eigen::Vector3d::UnitZ();      // body frame
      const Eigen::Vector3d corr = opt_.tilt_gain * dt * up_meas.cross(up_est);     // no component about gravity (yaw)
      if (corr.norm() > 0.0) q_ = q_ * Eigen::Quaterniond(Eigen::AngleAxisd(corr.norm(), corr.normalized()));
    }
    q_.normalize();
    return Status::ok;
  }

  const Eigen::Quaterniond& orientation() const noexcept { return q_; }
  Status status() const noexcept { return status_; }

 private:
  Eigen::Quaterniond q_ = Eigen::Quaterniond::Identity();
  ImuFilterOptions opt_{};
  Status status_ = Status::not_initialized;
};

/// One IMU bonded to a plate: raw samples in, ImuMeasurement (relative displacement and rate of
/// the plate vectors, MATH.md (4.2)) out.
class ImuPlateTracker {
 public:
  /// rest_orientation: the IMU's world-from-body orientation R(0) with the robot at rest.
  Status init(const ImuPlate& plate, const Eigen::Quaterniond& rest_orientation,
              const ImuFilterOptions& o = ImuFilterOptions{}) noexcept {
    if (!plate.p_ij.allFinite() || !plate.p_jk.allFinite()) return status_ = Status::invalid_argument;
    plate_ = plate;
    if (Status st = filter_.init(rest_orientation, o); st != Status::ok) return status_ = st;
    q0_ = filter_.orientation();
    return status_ = Status::ok;
  }

  /// A robot that starts deformed: measurements stay relative to `rest_orientation` (from the
  /// calibration at rest), while the attitude filter starts at `current_orientation` (e.g.
  /// ImuAttitudeFilter::init_from_accel of the first sample) instead of converging to it at
  /// tilt_gain from the rest orientation.
  Status init(const ImuPlate& plate, const Eigen::Quaterniond& rest_orientation,
              const Eigen::Quaterniond& current_orientation, const ImuFilterOptions& o = ImuFilterOptions{}) noexcept {
    if (Status st = init(plate, rest_orientation, o); st != Status::ok) return st;
    if (Status st = filter_.init(current_orientation, o); st != Status::ok) return status_ = st;
    return status_;
  }

  Status update(const RawImuSample& s, double dt, ImuMeasurement& out) noexcept {
    if (status_ != Status::ok) return Status::not_initialized;
    const Status st = filter_.update(s, dt);
    if (st != Status::ok) {
      out.valid = false;
      return st;
    }
    measurement(s.gyro, out);
    return Status::ok;
  }

  /// Relative measurement for the current orientation and body rate (no filtering).
  void measurement(const Eigen::Vector3d& gyro_body, ImuMeasurement& out) const noexcept {
    const Eigen::Matrix3d dR = (filter_.orientation() * q0_.conjugate()).toRotationMatrix();
    const Eigen::Vector3d a = dR * plate_.p_ij, b = dR * plate_.p_jk;
    out.displacement.head<3>() = a - plate_.p_ij;
    out.displacement.tail<3>() = b - plate_.p_jk;
    const Eigen::Vector3d w = filter_.orientation() * gyro_body;  // world-frame rate
    out.velocity.head<3>() = w.cross(a);
    out.velocity.tail<3>() = w.cross(b);
    out.valid = true;
  }

  const ImuAttitudeFilter& filter() const noexcept { return filter_; }
  Status status() const noexcept { return status_; }

 private:
  ImuPlate plate_{};
  ImuAttitudeFilter filter_{};
  Eigen::Quaterniond q0_ = Eigen::Quaterniond::Identity();
  Status status_ = Status::not_initialized;
};

}  // namespace proprio
