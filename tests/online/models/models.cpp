// The numerical helpers of the test models (models/*.hpp), compiled once into the library
// proprio_test_models instead of in every test's translation unit.
#include <Eigen/Dense>

#include <cmath>
#include <random>

#include "models/chain.hpp"
#include "models/oscillator.hpp"
#include "models/pmi.hpp"
#include "models/synthetic.hpp"

namespace proprio_test {

void pmi_discretize(proprio::DynamicModel& d) {
  const Eigen::Index r = d.Mr.rows();
  const double T = d.dt;
  const Eigen::MatrixXd &Mr = d.Mr, &Cr = d.Cr, &Kr = d.Kr;
  const Eigen::MatrixXd R1 = Mr / T + Cr / 2.0 + Kr * T / 4.0;
  const Eigen::MatrixXd R2 = -Mr / T + Cr / 2.0 + Kr * T / 4.0;
  const Eigen::PartialPivLU<Eigen::MatrixXd> lu(R1);
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(r, r);
  const Eigen::MatrixXd R1R2 = lu.solve(R2), R1K = lu.solve(Kr);
  Eigen::MatrixXd A1(2 * r, 2 * r);
  A1 << -R1R2, -R1K, (T / 2.0) * (I - R1R2), I - (T / 2.0) * R1K;
  const Eigen::MatrixXd Bf = lu.solve(d.Brf);
  const Eigen::MatrixXd Bp = lu.solve(d.Brp);
  Eigen::MatrixXd Af(2 * r, Bf.cols()), Ap(2 * r, Bp.cols());
  Af << Bf, (T / 2.0) * Bf;
  Ap << Bp, (T / 2.0) * Bp;
  d.A1 = A1;
  d.Af = Af;
  d.Ap = Ap;
}

namespace {

/// The rest of a reduced model whose U_1 is orthonormal, from Mr, Cr, Kr, Brf, Brp, U1_out and dt:
/// Phi_r = Kr^-1 Brf, the (3.5) projection gain (Phi_r^T Phi_r)^-1 Phi_r^T (as a pseudo-inverse),
/// Phi_out = U1_out Phi_r, and A1, Af, Ap by pmi_discretize().
void complete_reduced_model(proprio::DynamicModel& m) {
  const Eigen::MatrixXd Phi = m.Kr.llt().solve(m.Brf);
  m.projection_gain = Phi.completeOrthogonalDecomposition().pseudoInverse();
  m.Phi_out = m.U1_out * Phi;
  pmi_discretize(m);
}

}  // namespace

Eigen::MatrixXd random_matrix(Eigen::Index rows, Eigen::Index cols, unsigned seed) {
  std::mt19937 gen(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::MatrixXd m(rows, cols);
  for (Eigen::Index j = 0; j < cols; ++j)
    for (Eigen::Index i = 0; i < rows; ++i) m(i, j) = n(gen);
  return m;
}

proprio::DynamicModel synthetic_model(int r, int q, int p, int no, unsigned seed, double dt) {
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
  m.U1_out = random_matrix(3 * no, r, seed + 3) * 0.01;
  complete_reduced_model(m);
  return m;
}

Eigen::MatrixXd synthetic_hu1(int m, int r, unsigned seed) { return random_matrix(6 * m, r, seed); }

proprio::DynamicModel oscillator_model(double dt) {
  proprio::DynamicModel m;
  m.dt = dt;
  m.Mr.resize(2, 2);
  m.Mr << 2.0, 0.3, 0.3, 1.0;
  m.Kr.resize(2, 2);
  m.Kr << 400.0, -50.0, -50.0, 900.0;
  m.Cr = 0.5 * m.Mr + 0.002 * m.Kr;  // Rayleigh, MATH.md §1
  m.Brf.resize(2, 1);
  m.Brf << 1.0, 0.4;
  m.Brp.setZero(2, 0);
  m.U1_out.resize(3, 2);
  m.U1_out << 1.0, 0.5, 0.2, -0.3, 0.0, 1.0;
  complete_reduced_model(m);
  return m;
}

const ChainFull& ChainFull::get() {
  static const ChainFull c = [] {
    ChainFull f;
    Eigen::MatrixXd K1 = Eigen::MatrixXd::Zero(nodes, nodes);
    for (int i = 0; i < nodes; ++i) {
      K1(i, i) = (i == nodes - 1) ? 1.0 : 2.0;
      if (i + 1 < nodes) K1(i, i + 1) = K1(i + 1, i) = -1.0;
    }
    const Eigen::Vector3d kdir(1.0, 1.7, 2.9);
    f.K = Eigen::MatrixXd::Zero(n, n);
    for (int a = 0; a < nodes; ++a)
      for (int b = 0; b < nodes; ++b)
        for (int d = 0; d < 3; ++d) f.K(3 * a + d, 3 * b + d) = 2000.0 * kdir(d) * K1(a, b);
    f.M = 0.05 * Eigen::MatrixXd::Identity(n, n);
    f.C = 0.8 * f.M + 1e-4 * f.K;
    const int plates[2][3] = {{1, 2, 3}, {6, 7, 8}};  // 0-based nodes
    f.H = Eigen::MatrixXd::Zero(12, n);
    for (int m = 0; m < 2; ++m)
      for (int d = 0; d < 3; ++d) {
        f.H(6 * m + d, 3 * plates[m][0] + d) = 1.0;
        f.H(6 * m + d, 3 * plates[m][1] + d) = -1.0;
        f.H(6 * m + 3 + d, 3 * plates[m][1] + d) = 1.0;
        f.H(6 * m + 3 + d, 3 * plates[m][2] + d) = -1.0;
      }
    return f;
  }();
  return c;
}

Eigen::MatrixXd ChainFull::basis(int node) {
  const ChainFull& f = get();
  Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> es(f.K, f.M);
  Eigen::MatrixXd V(n, r);
  V.leftCols(6) = es.eigenvectors().leftCols(6);
  V.rightCols(3) = f.K.llt().solve(Ae(node));
  // M-orthonormalize (Gram-Schmidt in the M inner product, twice for stability)
  for (int pass = 0; pass < 2; ++pass)
    for (int j = 0; j < r; ++j) {
      for (int i = 0; i < j; ++i) V.col(j) -= (V.col(i).transpose() * f.M * V.col(j)).value() * V.col(i);
      V.col(j) /= std::sqrt((V.col(j).transpose() * f.M * V.col(j)).value());
    }
  return V;
}

proprio::DynamicModel chain_case_model(int node, int contact_case, double dt) {
  const ChainFull& f = ChainFull::get();
  const Eigen::MatrixXd U = ChainFull::basis(node), Ae = ChainFull::Ae(node);
  proprio::DynamicModel m;
  m.dt = dt;
  m.contact_case = contact_case;
  m.Mr = U.transpose() * f.M * U;
  m.Kr = U.transpose() * f.K * U;
  m.Cr = U.transpose() * f.C * U;
  m.Brf = U.transpose() * Ae;
  m.Brp.setZero(U.cols(), 0);
  const Eigen::MatrixXd Phi = f.K.llt().solve(Ae);
  m.projection_gain = (Phi.transpose() * Phi).ldlt().solve(Phi.transpose() * U);
  m.U1_out = U.middleRows(3 * (ChainFull::nodes - 1), 3);
  m.Phi_out = Phi.middleRows(3 * (ChainFull::nodes - 1), 3);
  pmi_discretize(m);
  return m;
}

Eigen::MatrixXd chain_transfer(int to_node, int from_node) {
  const Eigen::MatrixXd& M = ChainFull::get().M;
  const Eigen::MatrixXd Ut = ChainFull::basis(to_node), Uf = ChainFull::basis(from_node);
  return (Ut.transpose() * M * Ut).ldlt().solve(Ut.transpose() * M * Uf);
}

ChainSimulator::ChainSimulator(double dt) : T(dt) {
  const ChainFull& f = ChainFull::get();
  M1 = f.M / T + f.C / 2.0 + f.K * T / 4.0;
  M2 = -f.M / T + f.C / 2.0 + f.K * T / 4.0;
  lu.compute(M1);
  x = Eigen::VectorXd::Zero(ChainFull::n);
  v = Eigen::VectorXd::Zero(ChainFull::n);
}

void ChainSimulator::step(const Eigen::VectorXd& u) {
  const Eigen::VectorXd vn = lu.solve(u - M2 * v - ChainFull::get().K * x);
  x += T / 2.0 * (v + vn);
  v = vn;
}

}  // namespace proprio_test
