// proprio online side: raw IMU samples (body-frame accelerometer and gyro) to the relative
// measurements of MATH.md §6, (4.2)-(4.3), in the small-rotation form the linear model predicts:
//   d = [theta x p_ij(0); theta x p_jk(0)],      theta = log(dR) (rotation vector), dR = R(t) R(0)^T
//   v = d' = [theta' x p_ij(0); theta' x p_jk(0)], theta' = J_l(theta)^-1 w,  w = R(t) omega_body
// with R(t) the IMU's world-from-body orientation, p_ij(0) = x_i - x_j of the plate nodes at
// rest (world frame) and J_l the left Jacobian of SO(3). (R(t) - I) p of (4.2) equals theta x p
// to first order; the model H x is linear in the plate's rotation, and theta x p is what it
// predicts to second order in theta, (R - I) p only to first. The difference matters most for
// the rates: w x dR p differs from theta' x p by O(|theta| |w| |p|), which for a PneuNet bent by
// 0.1-0.2 rad was 8 times the generator's rate-noise sigma (docs/demo.md, IMU consistency).
//
// Orientation: a complementary filter on the unit quaternion (Mahony's, proportional term):
// the gyro is integrated exactly over each sample (q <- q * exp(omega dt / 2)), then the tilt is
// pulled toward the accelerometer's gravity direction with gain tilt_gain (1/s), only while
// | |a| - g | < accel_tolerance * g (the thesis's "acceleration small enough").
// WHAT IT CANNOT SEE: rotation about the gravity axis (heading / yaw, about world up). The accelerometer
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

/// The shortest rotation taking the unit vector a onto the unit vector b, in closed form:
/// q ~ (1 + a.b, a x b) (half the angle, about the common normal), and half a turn about an axis
/// normal to a when they are opposite. Eigen's Quaternion::FromTwoVectors computes the same but
/// runs a JacobiSVD for the opposite case, and being non-template code in this header it cost
/// every translation unit that includes it ~10 s of compile time (docs/performance.md).
inline Eigen::Quaterniond rotation_between(const Eigen::Vector3d& a, const Eigen::Vector3d& b) noexcept {
  const double c = a.dot(b);
  if (c < -1.0 + 1e-12) {
    Eigen::Vector3d axis = a.cross(Eigen::Vector3d::UnitX());
    if (axis.squaredNorm() < 1e-12) axis = a.cross(Eigen::Vector3d::UnitY());
    axis.normalize();
    return Eigen::Quaterniond(0.0, axis.x(), axis.y(), axis.z());
  }
  const Eigen::Vector3d v = a.cross(b);
  return Eigen::Quaterniond(1.0 + c, v.x(), v.y(), v.z()).normalized();
}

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
  /// World up, the opposite of gravity, in the model's frame (unit): the robot file's `gravity`
  /// key, -gravity / |gravity|; world z without it. Heading is the rotation about this axis.
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
};

/// World-from-body orientation from gyro + accelerometer (tilt observable, yaw gyro-only).
class ImuAttitudeFilter {
 public:
  Status init(const Eigen::Quaterniond& world_from_body, const ImuFilterOptions& o = ImuFilterOptions{}) noexcept {
    if (!world_from_body.coeffs().allFinite() || !(world_from_body.norm() > 0.0) || !(o.tilt_gain >= 0.0) ||
        !(o.gravity > 0.0) || !(o.accel_tolerance >= 0.0) || !o.up.allFinite() || !(o.up.norm() > 0.0))
      return status_ = Status::invalid_argument;
    q_ = world_from_body.normalized();
    opt_ = o;
    opt_.up.normalize();
    return status_ = Status::ok;
  }

  /// Initial tilt from one accelerometer sample at rest, heading (yaw) set to `yaw` (unobservable).
  Status init_from_accel(const Eigen::Vector3d& accel, double yaw = 0.0,
                         const ImuFilterOptions& o = ImuFilterOptions{}) noexcept {
    if (!accel.allFinite() || !(accel.norm() > 0.0) || !o.up.allFinite() || !(o.up.norm() > 0.0))
      return status_ = Status::invalid_argument;
    // body-frame up direction; the rotation taking it onto world up gives the tilt
    const Eigen::Vector3d up = o.up.normalized();
    const Eigen::Quaterniond tilt = rotation_between(accel.normalized(), up);
    return init(Eigen::Quaterniond(Eigen::AngleAxisd(yaw, up)) * tilt, o);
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
      const Eigen::Vector3d up_est = q_.conjugate() * opt_.up;                       // body frame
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

/// Heading drift as measurement noise (MATH.md §6: rotation about gravity is not seen by the
/// accelerometer). An IMU's heading is the integral of its gyro alone, so its error grows with
/// the gyro bias and time, unbounded. For the R block of one IMU's 6 displacement rows:
///   sigma^2 a a^T,  a = [g x p_ij(0); g x p_jk(0)],
/// the relative displacements of a unit rotation about the gravity axis g (unit vector along
/// `gravity`). With sigma well above the expected drift, an estimator weighs that one direction
/// per IMU as unknown: its static least squares and case-identification score, which would read
/// the drift as shape or as another contact case, no longer do (docs/demo.md). A robot whose
/// plates bend about gravity loses that information with it, as it must: no IMU holds it.
/// Returns invalid_argument (out unchanged) for a zero or non-finite gravity or sigma < 0.
inline Status heading_drift_covariance(const ImuPlate& plate, const Eigen::Vector3d& gravity, double sigma_rad,
                                       Eigen::Matrix<double, 6, 6>& out) noexcept {
  const double gn = gravity.norm();
  if (!gravity.allFinite() || !(gn > 0.0) || !(sigma_rad >= 0.0) || !std::isfinite(sigma_rad)) return Status::invalid_argument;
  const Eigen::Vector3d g = gravity / gn;
  Eigen::Matrix<double, 6, 1> a;
  a << g.cross(plate.p_ij), g.cross(plate.p_jk);
  out.noalias() = (sigma_rad * sigma_rad) * (a * a.transpose());
  return Status::ok;
}

/// One IMU bonded to a plate: raw samples in, ImuMeasurement (relative displacement and rate of
/// the plate vectors, MATH.md (4.2), small-rotation form of the header) out.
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

  /// Relative measurement for the current orientation and body rate (no filtering), header (4.2).
  void measurement(const Eigen::Vector3d& gyro_body, ImuMeasurement& out) const noexcept {
    const Eigen::Vector3d theta = rotation_vector(filter_.orientation() * q0_.conjugate());
    out.displacement.head<3>() = theta.cross(plate_.p_ij);
    out.displacement.tail<3>() = theta.cross(plate_.p_jk);
    const Eigen::Vector3d w = filter_.orientation() * gyro_body;  // world-frame rate
    const Eigen::Vector3d theta_dot = left_jacobian_inverse_times(theta, w);
    out.velocity.head<3>() = theta_dot.cross(plate_.p_ij);
    out.velocity.tail<3>() = theta_dot.cross(plate_.p_jk);
    out.valid = true;
  }

  /// log of a unit quaternion: the rotation vector of angle in [0, pi].
  static Eigen::Vector3d rotation_vector(Eigen::Quaterniond q) noexcept {
    if (q.w() < 0.0) q.coeffs() = -q.coeffs();
    const double n = q.vec().norm();
    if (n < 1e-8) return 2.0 * q.vec() / q.w();  // angle = 2 atan(n / w), to O(n^3)
    return (2.0 * std::atan2(n, q.w()) / n) * q.vec();
  }

  /// theta' = J_l(theta)^-1 w: the rate of the rotation vector under a world-frame angular
  /// velocity w, J_l^-1 = I - [theta]/2 + c [theta]^2 with c = 1/phi^2 - cot(phi/2) / (2 phi),
  /// phi = |theta| (c -> 1/12 as phi -> 0, 1/pi^2 at phi = pi).
  static Eigen::Vector3d left_jacobian_inverse_times(const Eigen::Vector3d& theta, const Eigen::Vector3d& w) noexcept {
    const double phi = theta.norm();
    const double c = phi < 1e-4 ? 1.0 / 12.0 + phi * phi / 720.0
                                : 1.0 / (phi * phi) - std::cos(0.5 * phi) / (2.0 * phi * std::sin(0.5 * phi));
    const Eigen::Vector3d tw = theta.cross(w);
    return w - 0.5 * tw + c * theta.cross(tw);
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
