// proprio, construction time: the IMU front end's errors as measurement-noise covariances (MATH.md
// §6; docs/math.md §6): the attitude filter's orientation error (imu.hpp's ImuAttitudeFilter)
// from an IMU's noise figures, and what a rotation error does to a plate's 6 rows of a kind: a
// measurement noise R derived from a data sheet instead of assumed. Not included by
// proprio.hpp: only the code that builds an R needs it (its fixed-size products cost every
// translation unit that parses them).
#pragma once

#include <Eigen/Core>

#include <cmath>

#include "proprio/imu.hpp"
#include "proprio/status.hpp"

namespace proprio {

/// Per-sample noise figures of one IMU, the same on every body axis: a data sheet's densities
/// times the square root of the equivalent noise bandwidth, and the residual gyro bias left by an
/// at-rest calibration (codegen::ImuNoise is the same model for the synthesis).
struct ImuNoiseFigures {
  double gyro_sigma = 0.0;   ///< rad/s, white noise of one gyro sample per axis
  double accel_sigma = 0.0;  ///< m/s^2, white noise of one accelerometer sample per axis
  double gyro_bias = 0.0;    ///< rad/s, standard deviation of each axis's constant residual bias
};

/// Covariance (3 x 3, world frame) of ImuAttitudeFilter's orientation error, from the noise
/// figures, the filter's options and the sample period dt (MATH.md §6; docs/math.md §6):
///  - tilt (the two axes normal to `o.up`): the filter's error obeys
///    e+ = (1 - c)(e + dt (n_g + b)) + c n_a / g,  c = tilt_gain dt,
///    so white gyro noise n_g and accelerometer noise n_a (the tilt reference a / |a| moves by
///    n_a / g) leave the stationary variance [(1 - c)^2 dt^2 sg^2 + c^2 sa^2 / g^2] / (c (2 - c)),
///    and a constant bias b (std b per axis) the offset (1 - c) b / tilt_gain;
///  - heading (about `o.up`, not seen by the accelerometer) is the gyro's integral since the
///    at-rest calibration: variance sg^2 dt t + b^2 t^2 at time t, taken as its mean over
///    t in [0, horizon_s], sg^2 dt T / 2 + b^2 T^2 / 3 (tilt_gain 0: the tilt axes too).
/// The accelerometer's reading of the plate's own acceleration is not included (it depends on
/// the motion). Returns invalid_argument (out unchanged) for negative or non-finite figures,
/// dt <= 0, horizon_s < 0, a zero `up` or c >= 1.
inline Status attitude_error_covariance(const ImuNoiseFigures& n, const ImuFilterOptions& o, double dt, double horizon_s,
                                        Eigen::Matrix3d& out) noexcept {
  const double c = o.tilt_gain * dt;
  const bool ok = n.gyro_sigma >= 0.0 && n.accel_sigma >= 0.0 && n.gyro_bias >= 0.0 && dt > 0.0 && horizon_s >= 0.0 &&
                  std::isfinite(n.gyro_sigma + n.accel_sigma + n.gyro_bias + dt + horizon_s + o.tilt_gain + o.gravity) &&
                  c >= 0.0 && c < 1.0 && o.gravity > 0.0 && o.up.allFinite() && o.up.norm() > 0.0;
  if (!ok) return Status::invalid_argument;
  const double sg2 = n.gyro_sigma * n.gyro_sigma, b2 = n.gyro_bias * n.gyro_bias, ag = n.accel_sigma / o.gravity;
  const double heading = 0.5 * sg2 * dt * horizon_s + b2 * horizon_s * horizon_s / 3.0;
  double tilt = heading;
  if (c > 0.0) {
    const double offset = (1.0 - c) / o.tilt_gain;
    tilt = ((1.0 - c) * (1.0 - c) * dt * dt * sg2 + c * c * ag * ag) / (c * (2.0 - c)) + offset * offset * b2;
  }
  const Eigen::Vector3d u = o.up.normalized();
  const Eigen::Matrix3d uu = u * u.transpose();
  out = tilt * (Eigen::Matrix3d::Identity() - uu) + heading * uu;
  return Status::ok;
}

/// Covariance (6 x 6) of one IMU's 6 rows of a kind (displacements or rates) for a rotation
/// error of covariance `sigma` (3 x 3, world frame): the rows are A theta with
/// A = [-[p_ij(0)]_x; -[p_jk(0)]_x] (ImuPlateTracker), so their noise is A sigma A^T, of rank 3.
/// The model's rows H x lie in range(A) too (the rigid projector, docs/math.md §6), so the three
/// directions off range(A) carry neither signal nor noise: they get the variance
/// trace(A sigma A^T) / 3 to keep R positive definite, and any positive value there gives the
/// same estimates and the same innovation statistic (their innovation is zero). A consistent
/// filter's NIS therefore has 3 degrees of freedom per IMU and kind (MeasurementLayout::rank).
/// Displacement rows: `sigma` from attitude_error_covariance; rate rows: (sg^2 + b^2) I, the
/// gyro's noise and bias. Returns invalid_argument (out unchanged) for a non-finite or
/// non-symmetric `sigma`, or a plate whose vectors are parallel.
inline Status plate_rows_covariance(const ImuPlate& plate, const Eigen::Matrix3d& sigma,
                                    Eigen::Matrix<double, 6, 6>& out) noexcept {
  if (!sigma.allFinite() || !plate.p_ij.allFinite() || !plate.p_jk.allFinite() ||
      !((sigma - sigma.transpose()).cwiseAbs().maxCoeff() <= 1e-12 * sigma.cwiseAbs().maxCoeff()))
    return Status::invalid_argument;
  const auto cross = [](const Eigen::Vector3d& p) {
    Eigen::Matrix3d m;
    m << 0.0, -p.z(), p.y(), p.z(), 0.0, -p.x(), -p.y(), p.x(), 0.0;
    return m;
  };
  Eigen::Matrix<double, 6, 3> A;
  A.topRows<3>() = -cross(plate.p_ij);
  A.bottomRows<3>() = -cross(plate.p_jk);
  const Eigen::Matrix3d G = A.transpose() * A;
  // G^-1 by its adjugate (G is 3 x 3 symmetric): keeps Eigen/LU out of this header's users.
  Eigen::Matrix3d adj;
  adj.col(0) = G.col(1).cross(G.col(2));
  adj.col(1) = G.col(2).cross(G.col(0));
  adj.col(2) = G.col(0).cross(G.col(1));
  const double det = G.col(0).dot(adj.col(0));
  if (!(det > 1e-12 * G.trace() * G.trace() * G.trace())) return Status::invalid_argument;
  const Eigen::Matrix<double, 6, 6> P = A * (adj.transpose() / det) * A.transpose();  // projector on range(A)
  const Eigen::Matrix<double, 6, 6> in_range = A * sigma * A.transpose();
  out = in_range + (in_range.trace() / 3.0) * (Eigen::Matrix<double, 6, 6>::Identity() - P);
  return Status::ok;
}

}  // namespace proprio
