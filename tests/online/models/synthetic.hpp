// Test and benchmark models of any size: Synthetic<R, Q, P, NO, Seed> is a reduced model with
// M-orthonormal coordinates (Mr = I), modal frequencies 5, 10, 15, ... Hz rotated by a random
// orthogonal matrix, Rayleigh damping, random input matrices; SyntheticImus<Model, M, Rates>
// a random H U_1 (full column rank when 6M >= R, and marked unobservable otherwise, as the
// generator would).
#pragma once

#include <Eigen/Dense>

#include <cmath>
#include <random>

#include "models/pmi.hpp"
#include "proprio/model.hpp"

namespace proprio_test {

inline Eigen::MatrixXd random_matrix(Eigen::Index rows, Eigen::Index cols, unsigned seed) {
  std::mt19937 gen(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::MatrixXd m(rows, cols);
  for (Eigen::Index j = 0; j < cols; ++j)
    for (Eigen::Index i = 0; i < rows; ++i) m(i, j) = n(gen);
  return m;
}

/// The synthetic reduced model as dynamic-size data: one code path (and one instantiation) for
/// every size; the fixed-size model types below copy it, so both paths see identical numbers.
inline proprio::DynamicModel synthetic_model(int r, int q, int p, int no, unsigned seed, double dt = 1e-3) {
  proprio::DynamicModel m;
  m.dt = dt;
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(random_matrix(r, r, seed));
  const Eigen::MatrixXd V = qr.householderQ();
  Eigen::VectorXd w2(r);
  for (int i = 0; i < r; ++i) w2(i) = std::pow(2.0 * M_PI * 5.0 * (i + 1), 2);
  m.Mr = Eigen::MatrixXd::Identity(r, r);
  const Eigen::MatrixXd K = V * w2.asDiagonal() * V.transpose();
  m.Kr = 0.5 * (K + K.transpose());
  m.Cr = 1.0 * m.Mr + 2e-4 * m.Kr;
  m.Brf = random_matrix(r, q, seed + 1) * 10.0;
  m.Brp = random_matrix(r, p, seed + 2) * 10.0;
  m.projection_gain = reduced_projection_gain(m.Kr, m.Brf);
  m.U1_out = random_matrix(3 * no, r, seed + 3) * 0.01;
  m.Phi_out = m.U1_out * m.Kr.llt().solve(m.Brf);
  pmi_discretize(m);
  return m;
}

/// Copies dynamic model data into fixed-size data (sizes must match).
template <class Data>
Data fixed_model(const proprio::DynamicModel& d) {
  Data m;
  m.A1 = d.A1; m.Af = d.Af; m.Ap = d.Ap; m.Mr = d.Mr; m.Cr = d.Cr; m.Kr = d.Kr;
  m.Brf = d.Brf; m.Brp = d.Brp; m.projection_gain = d.projection_gain;
  m.U1_out = d.U1_out; m.Phi_out = d.Phi_out; m.dt = d.dt; m.contact_case = d.contact_case;
  return m;
}

/// H U_1 of a synthetic sensor set with m IMUs (6m x r).
inline Eigen::MatrixXd synthetic_hu1(int m, int r, unsigned seed) { return random_matrix(6 * m, r, seed); }

template <int R, int Q, int P, int NO = 1, unsigned Seed = 1>
struct Synthetic : ModelFromData<Synthetic<R, Q, P, NO, Seed>, R, Q, P, NO> {
  using Data = proprio::ModelData<R, Q, P, NO>;
  static constexpr double dt = 1e-3;
  static constexpr const char* name = "synthetic";
  static constexpr int contact_case = 0;
  static const Data& data() {
    static const Data d = fixed_model<Data>(synthetic_model(R, Q, P, NO, Seed, dt));
    return d;
  }
};

template <class Model, int M, bool Rates, unsigned Seed = 7>
struct SyntheticImus {
  using model = Model;
  static constexpr int imus = M;
  static constexpr bool rates = Rates;
  static constexpr bool observable = 6 * M >= Model::r;
  static constexpr int pressures = Model::p;
  static const Eigen::Matrix<double, 6 * M, Model::r>& HU1() {
    static const Eigen::Matrix<double, 6 * M, Model::r> h = synthetic_hu1(M, Model::r, Seed);
    return h;
  }
};

}  // namespace proprio_test
