#include "proprio/codegen/imu_synthesis.hpp"

#include <Eigen/SVD>
#include <cmath>
#include <numbers>

#include "proprio/codegen/error.hpp"
#include "geometry_detail.hpp"
#include "linalg/normal_draws.hpp"

namespace proprio::codegen {

double ImuNoise::gyro_sigma() const { return gyro_density * std::sqrt(bandwidth_hz); }
double ImuNoise::accel_sigma() const { return accel_density * std::sqrt(bandwidth_hz); }

ImuNoise ImuNoise::mpu9250() {
  constexpr double deg = std::numbers::pi / 180.0;
  ImuNoise n;
  n.gyro_density = 0.01 * deg;
  n.accel_density = 300e-6 * 9.80665;
  n.bandwidth_hz = 1.57 * 184.0;
  n.gyro_bias = 0.05 * deg;
  return n;
}

namespace {

Eigen::Vector3d node_value(const FemModel& model, const Eigen::VectorXd& field, int node) {
  Eigen::Vector3d out;
  for (int c = 0; c < 3; ++c) {
    const int i = model.free_of_global[3 * node + c];
    out(c) = i >= 0 ? field(i) : 0.0;
  }
  return out;
}

}  // namespace

PlateMotion plate_motion(const FemModel& model, const ImuPlate& plate, const Eigen::VectorXd& x,
                         const Eigen::VectorXd& v, const Eigen::VectorXd& a) {
  if (x.size() != model.n() || v.size() != model.n() || a.size() != model.n())
    throw Error("plate_motion: x, v, a must have n = " + std::to_string(model.n()) + " entries");
  Eigen::Matrix3d rest, now, vel, acc;
  for (int t = 0; t < 3; ++t) {
    const int node = plate.nodes[static_cast<std::size_t>(t)];
    rest.col(t) = model.mesh.nodes.col(node);
    now.col(t) = rest.col(t) + node_value(model, x, node);
    vel.col(t) = node_value(model, v, node);
    acc.col(t) = node_value(model, a, node);
  }
  const Eigen::Vector3d c0 = rest.rowwise().mean(), c = now.rowwise().mean();
  const Eigen::Matrix3d P = rest.colwise() - c0, Q = now.colwise() - c;
  // Kabsch: the rotation R minimizing sum |R p_t - q_t|^2, det R = +1.
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(Q * P.transpose(), Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  PlateMotion m;
  m.rotation = svd.matrixU() * D * svd.matrixV().transpose();
  // omega x q_t = v_t - vbar for the three nodes: -[q_t]_x omega = dv_t, least squares.
  Eigen::Matrix<double, 9, 3> A;
  Eigen::Matrix<double, 9, 1> b;
  const Eigen::Vector3d vbar = vel.rowwise().mean();
  for (int t = 0; t < 3; ++t) {
    A.block<3, 3>(3 * t, 0) = -detail::cross_matrix(Q.col(t));
    b.segment<3>(3 * t) = vel.col(t) - vbar;
  }
  m.omega = A.colPivHouseholderQr().solve(b);
  m.acceleration = acc.rowwise().mean();
  return m;
}

ImuSynthesizer::ImuSynthesizer(const FemModel& model, std::vector<ImuPlate> plates, ImuNoise noise,
                               std::uint64_t seed, Eigen::Vector3d gravity,
                               std::vector<Eigen::Quaterniond> mounting)
    : model_(model), plates_(std::move(plates)), noise_(noise), gravity_(gravity), mounting_(std::move(mounting)),
      rng_(seed) {
  if (mounting_.empty()) mounting_.assign(plates_.size(), Eigen::Quaterniond::Identity());
  if (mounting_.size() != plates_.size()) throw Error("ImuSynthesizer: one mounting orientation per IMU");
  if (!(noise_.gyro_density >= 0 && noise_.accel_density >= 0 && noise_.bandwidth_hz >= 0 && noise_.gyro_bias >= 0))
    throw Error("ImuSynthesizer: noise figures must be non-negative");
  for (std::size_t i = 0; i < plates_.size(); ++i) bias_.emplace_back(noise_.gyro_bias * normal_vector3(normal_, rng_));
}

ImuReading ImuSynthesizer::rest_reading(std::size_t imu) const {
  const Eigen::Matrix3d R = mounting_.at(imu).toRotationMatrix();
  return {R.transpose() * (-gravity_), Eigen::Vector3d::Zero()};
}

void ImuSynthesizer::sample(const Eigen::VectorXd& x, const Eigen::VectorXd& v, const Eigen::VectorXd& a,
                            std::vector<ImuReading>& out) {
  out.resize(plates_.size());
  const double sg = noise_.gyro_sigma(), sa = noise_.accel_sigma();
  for (std::size_t i = 0; i < plates_.size(); ++i) {
    const PlateMotion m = plate_motion(model_, plates_[i], x, v, a);
    const Eigen::Matrix3d R = m.rotation * mounting_[i].toRotationMatrix();  // world from body
    // Specific force: what the proof mass feels, a - g, in the body frame.
    out[i].accel = R.transpose() * (m.acceleration - gravity_);
    out[i].gyro = R.transpose() * m.omega + bias_[i];
    for (int c = 0; c < 3; ++c) {
      out[i].accel(c) += sa * normal_(rng_);
      out[i].gyro(c) += sg * normal_(rng_);
    }
  }
}

}  // namespace proprio::codegen
