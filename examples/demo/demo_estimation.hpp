#pragma once
// The estimation half of proprio-demo, templated on the generated model and sensor-set types:
// synthetic raw IMU samples -> the online raw-IMU helper (include/proprio/imu.hpp) -> the
// measurement vector y of the generated sensor set -> the generated fixed-size Estimator.
// This is the code path of a robot's real-time loop; only the ground truth around it is offline.
#include <Eigen/Cholesky>
#include <Eigen/SVD>
#include <chrono>
#include <cmath>
#include <memory>
#include <random>
#include <tuple>
#include <utility>

#include "demo.hpp"
#include "proprio/proprio.hpp"

namespace proprio::demo {

/// Raw IMU samples (MPU-9250-like, codegen::ImuSynthesizer) of the plates of a generated robot,
/// turned into the sensor set's y by one proprio::ImuPlateTracker per IMU.
template <class Info, class Sensors>
class ImuFrontEnd {
 public:
  static constexpr int imus = Sensors::imus;
  static constexpr int ny = measurement_rows_v<Sensors>;
  using Measurement = Eigen::Matrix<double, ny, 1>;

  /// `filter`: the attitude filters' options (ImuFilterOptions, imu.hpp), e.g. a lower tilt_gain
  /// for IMUs that accelerate much (the accelerometer's tilt reference then carries the motion).
  ImuFrontEnd(const codegen::FemModel& model, std::uint64_t seed, codegen::ImuNoise noise = codegen::ImuNoise::mpu9250(),
              ImuFilterOptions filter = ImuFilterOptions{})
      : plates_(plates_from_nodes(model, nodes(), names())), synth_(model, plates_, noise, seed), filter_(filter) {
    for (int i = 0; i < imus; ++i) {
      const auto& p = plates_[static_cast<std::size_t>(i)];
      // The IMU at rest reads gravity only: its tilt from that sample, heading 0 (not observable,
      // and the same convention as the simulated mounting).
      ImuAttitudeFilter f;
      const codegen::ImuReading rest = synth_.rest_reading(static_cast<std::size_t>(i));
      if (f.init_from_accel(rest.accel) != Status::ok)
        throw codegen::Error("IMU " + p.name + ": its rest reading does not give an orientation");
      ImuPlate plate{p.p_ij, p.p_jk};
      rest_[static_cast<std::size_t>(i)] = f.orientation();
      if (trackers_[static_cast<std::size_t>(i)].init(plate, f.orientation(), filter_) != Status::ok)
        throw codegen::Error("IMU " + p.name + ": invalid plate");
    }
  }

  /// For a robot that starts deformed (at a static equilibrium): the first sample levels each
  /// IMU's attitude filter from its accelerometer (heading kept at the rest convention, 0), so
  /// the measurements relative to rest are right from the first sample.
  void level_on_first_sample() { level_on_first_ = true; }

  /// y for the full-order state (x, v, a) at one sample; `dt` the sample period.
  const Measurement& measure(const Eigen::VectorXd& x, const Eigen::VectorXd& v, const Eigen::VectorXd& a, double dt) {
    synth_.sample(x, v, a, readings_);
    if (level_on_first_) {
      level_on_first_ = false;
      for (int i = 0; i < imus; ++i) {
        const auto& p = plates_[static_cast<std::size_t>(i)];
        ImuAttitudeFilter f;
        if (f.init_from_accel(readings_[static_cast<std::size_t>(i)].accel) != Status::ok ||
            trackers_[static_cast<std::size_t>(i)].init(ImuPlate{p.p_ij, p.p_jk}, rest_[static_cast<std::size_t>(i)], f.orientation(), filter_) != Status::ok)
          throw codegen::Error("IMU " + p.name + ": its first reading does not give an orientation");
      }
    }
    for (int i = 0; i < imus; ++i) {
      const auto& r = readings_[static_cast<std::size_t>(i)];
      RawImuSample s{r.accel, r.gyro};
      auto& m = measurements_[static_cast<std::size_t>(i)];
      if (trackers_[static_cast<std::size_t>(i)].update(s, dt, m) != Status::ok) m.valid = false;
    }
    mask_ = pack_measurements(measurements_, Sensors::rates, y_);
    return y_;
  }
  ImuMask mask() const { return mask_; }
  const std::vector<codegen::ImuPlate>& plates() const { return plates_; }

 private:
  static std::vector<std::array<int, 3>> nodes() {
    std::vector<std::array<int, 3>> n;
    for (const auto& p : Info::imu_plate_nodes) n.push_back({p[0], p[1], p[2]});
    return n;
  }
  static std::vector<std::string> names() { return {Info::imu_names.begin(), Info::imu_names.end()}; }

  std::vector<codegen::ImuPlate> plates_;
  codegen::ImuSynthesizer synth_;
  ImuFilterOptions filter_;
  std::vector<codegen::ImuReading> readings_;
  std::array<ImuPlateTracker, static_cast<std::size_t>(imus)> trackers_{};
  std::array<Eigen::Quaterniond, static_cast<std::size_t>(imus)> rest_{};
  bool level_on_first_ = false;
  std::array<ImuMeasurement, static_cast<std::size_t>(imus)> measurements_{};
  Measurement y_ = Measurement::Zero();
  ImuMask mask_{};
};

/// The generator's default noise of one case (docs/codegen.md, "Default noise").
template <class Model, class Sensors>
NoiseFor<Model, Sensors> default_noise() {
  using N = NoiseFor<Model, Sensors>;
  N n = N::make(Sensors::default_R_diagonal().asDiagonal(), Sensors::default_Qz_diagonal().asDiagonal(),
                Sensors::default_Cf_diagonal().asDiagonal());
  if (!n.valid()) throw codegen::Error(std::string("default noise of case ") + Model::name + " is not valid");
  return n;
}

/// The noise `n` with the generated measurement rows' model error added to R
/// (Sensors::model_error_R(): what the reduced model misses at the sensors under the
/// generator's force process, and the gyro bias; docs/codegen.md "Model error").
template <class Model, class Sensors>
NoiseFor<Model, Sensors> with_model_error(NoiseFor<Model, Sensors> n) {
  if (n.add_model_error(Sensors::model_error_R()) != Status::ok)
    throw codegen::Error(std::string("model-error term of case ") + Model::name + " gives an invalid R");
  return n;
}

/// The default noise with the truncation term of MATH.md §6 added to R:
///   R_eff = R + c (H U_2) diag(sigma_2) (H U_2)^T   (rates: c omega_1^2 on the velocity block).
/// The Hankel values are in the reduction's weighted input units; c converts them to metres^2 by
/// matching the retained part to the generator's prior (the one behind lambda, docs/codegen.md):
///   c trace(H U_1 diag(sigma_1) U_1^T H^T) = trace(H U_1 (Kr^-1 / lambda) U_1^T H^T).
///
/// `rate_omega2` (optional, one per U_2 column): the rate block uses each truncated column's own
/// squared frequency, c (H U_2) diag(omega_j^2 sigma_2j) (H U_2)^T, instead of omega_1^2 for all:
/// a truncated column vibrates faster than the lowest mode, so its velocity is larger.
template <class Model, class Sensors>
NoiseFor<Model, Sensors> noise_with_truncation_term(const Eigen::VectorXd* rate_omega2 = nullptr) {
  using N = NoiseFor<Model, Sensors>;
  N n = default_noise<Model, Sensors>();
  const Eigen::MatrixXd hu1 = Sensors::HU1(), kr = Model::Kr();
  const Eigen::VectorXd s1 = Model::hankel_values().head(Model::r);
  const double prior = (hu1 * kr.llt().solve(hu1.transpose())).trace() / Sensors::lambda;
  const double c = prior / (hu1 * s1.asDiagonal() * hu1.transpose()).trace();
  const double w1 = 2.0 * 3.141592653589793 * Model::lowest_frequency_hz;
  const MeasurementLayout layout{Sensors::imus, Sensors::rates};
  if (n.add_truncation_term(layout, Sensors::HU2(), Model::sigma2(), c, rate_omega2 ? 0.0 : c * w1 * w1) != Status::ok)
    throw codegen::Error(std::string("truncation term of case ") + Model::name + " gives an invalid R");
  if (rate_omega2 && Sensors::rates) {
    const Eigen::MatrixXd hu2 = Sensors::HU2();
    if (rate_omega2->size() != hu2.cols()) throw codegen::Error("truncation term: one frequency per U_2 column");
    const Eigen::VectorXd s = Model::sigma2().cwiseProduct(*rate_omega2);
    Eigen::Matrix<double, N::ny, N::ny> R = n.R();
    const int nd = 6 * Sensors::imus;
    R.topLeftCorner(nd, nd) += c * hu2 * s.asDiagonal() * hu2.transpose();
    n = N::make(R, n.Qz(), n.Cf());
    if (!n.valid()) throw codegen::Error(std::string("rate truncation term of case ") + Model::name + " gives an invalid R");
  }
  return n;
}

/// Heading drift (include/proprio/imu.hpp, heading_drift_covariance) added to R's displacement
/// block of every IMU: the IMUs' heading is gyro-only and drifts (gyro bias 0.05 deg/s after
/// calibration, codegen::ImuNoise::mpu9250: 0.3-0.6 deg over a 6-12 s run), so the estimators
/// should not read it as shape or as a contact case. sigma_rad well above that drift makes the
/// one direction per IMU a nuisance. Gravity is the synthesizer's, world -z.
inline constexpr double kHeadingDriftRad = 0.05;
template <class Info, class Model, class Sensors>
NoiseFor<Model, Sensors> with_heading_drift(const NoiseFor<Model, Sensors>& n, double sigma_rad = kHeadingDriftRad) {
  using N = NoiseFor<Model, Sensors>;
  Eigen::Matrix<double, N::ny, N::ny> R = n.R();
  const MeasurementLayout layout{Sensors::imus, Sensors::rates};
  const Eigen::Vector3d gravity(0, 0, -9.80665);
  for (int i = 0; i < Sensors::imus; ++i) {
    Eigen::Matrix<double, 6, 6> C;
    const ImuPlate plate{Info::imu_p_ij().col(i), Info::imu_p_jk().col(i)};
    if (heading_drift_covariance(plate, gravity, sigma_rad, C) != Status::ok)
      throw codegen::Error("heading drift term: invalid plate or sigma");
    R.template block<6, 6>(layout.displacement_row(i), layout.displacement_row(i)) += C;
  }
  N out = N::make(R, n.Qz(), n.Cf());
  if (!out.valid()) throw codegen::Error(std::string("heading drift term of case ") + Model::name + " gives an invalid R");
  return out;
}

/// Force directions the IMUs see above their noise (docs/demo.md): the right singular vectors of
///   G = R_d^{-1/2} H U_1 Kr^{-1} U_1^T A_e * f_rms
/// (a static force of the run's RMS size, mapped to the displacement measurements in units of
/// their noise) with singular value >= 1, in contact-force coordinates (force_basis(), MATH.md §7). An
/// axial force on a slender body moves no IMU plate's orientation: it is observable in rank, not
/// in practice. Returns 3 x k (orthonormal) and the singular values.
template <class Model, class Sensors>
std::pair<Eigen::MatrixXd, Eigen::VectorXd> visible_force_directions(double force_rms) {
  // H U_1 Kr^-1 Brf: the reduced model's static response at the sensors (the metric is defined on
  // it, docs/demo.md; Sensors::static_response() is the full model's)
  const Eigen::MatrixXd psi = reduced_static_response(Sensors::HU1(), Model::Kr(), Model::Brf());
  const Eigen::VectorXd r = Sensors::default_R_diagonal().tail(psi.rows());  // displacement rows
  const Eigen::MatrixXd G = r.cwiseSqrt().cwiseInverse().asDiagonal() * psi * force_rms;
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(G, Eigen::ComputeFullV);
  Eigen::Index k = 0;
  while (k < svd.singularValues().size() && svd.singularValues()(k) >= 1.0) ++k;
  return {Model::force_basis() * svd.matrixV().leftCols(k), svd.singularValues()};
}

template <class Info>
std::vector<int> output_nodes() {
  return {Info::output_nodes.begin(), Info::output_nodes.end()};
}

/// Wall-clock time of one call, ns.
template <class F>
double timed_ns(F&& f) {
  const auto t0 = std::chrono::steady_clock::now();
  f();
  return std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace proprio::demo
