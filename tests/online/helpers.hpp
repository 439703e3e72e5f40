// Shared test helpers: reduced-model truth simulation (MATH.md §4) and noise construction.
#pragma once

#include <Eigen/Dense>

#include <random>

#include "proprio/noise.hpp"
#include "proprio/sensors.hpp"

namespace proprio_test {

/// Simulates the reduced model itself: Z+ = A1 Z + Af f + Ap p, y = [H U_1 xi'; H U_1 xi] + e.
template <class Model, class Sensors>
struct ReducedTruth {
  static constexpr int r = Model::r, ny = proprio::measurement_rows_v<Sensors>;
  Eigen::Matrix<double, 2 * r, 1> Z = Eigen::Matrix<double, 2 * r, 1>::Zero();
  std::mt19937 gen{12345};
  std::normal_distribution<double> normal{0.0, 1.0};
  double sigma = 0.0;  // measurement noise standard deviation (i.i.d. rows)

  template <class F, class P>
  void step(const F& f, const P& p) {
    Eigen::Matrix<double, 2 * r, 1> zn = Model::A1() * Z + Model::Af() * f;
    if constexpr (Model::p > 0) zn += Model::Ap() * p;
    Z = zn;
  }
  Eigen::Matrix<double, ny, 1> measure() {
    Eigen::Matrix<double, ny, 1> y;
    const auto hu1 = Sensors::HU1();
    const int nd = 6 * Sensors::imus;
    if constexpr (Sensors::rates) {
      y.head(nd) = hu1 * Z.head(r);
      y.tail(nd) = hu1 * Z.tail(r);
    } else {
      y = hu1 * Z.tail(r);
    }
    for (int i = 0; i < ny; ++i) y(i) += sigma * normal(gen);
    return y;
  }
  Eigen::Matrix<double, r, 1> xi() const { return Z.tail(r); }
  Eigen::Matrix<double, r, 1> xi_dot() const { return Z.head(r); }
};

/// Diagonal noise: R = sigma_y^2 I, Q_z = qz I, C_f = cf I.
template <class N>
N diagonal_noise(double sigma_y, double qz, double cf) {
  return N::make(N::RMatrix::Identity() * sigma_y * sigma_y, N::QzMatrix::Identity() * qz,
                 N::CfMatrix::Identity() * cf);
}

inline bool is_spd(const Eigen::MatrixXd& P) {
  if ((P - P.transpose()).cwiseAbs().maxCoeff() > 1e-12 * P.cwiseAbs().maxCoeff()) return false;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(P);
  return es.eigenvalues().minCoeff() > 0.0;
}

}  // namespace proprio_test
