// Test models: PMI discretization of a reduced model (MATH.md §4) and a CRTP base turning a
// proprio::ModelData built once at run time into a type satisfying the model concept.
#pragma once

#include <Eigen/Dense>

#include "proprio/model.hpp"

namespace proprio_test {

/// MATH.md §4: A1, Af, Ap from Mr, Cr, Kr, Brf = U_1^T A_e, Brp = U_1^T B_p and T.
template <class MD>
void pmi_discretize(MD& d) {
  const Eigen::Index r = d.Mr.rows();
  const double T = d.dt;
  const Eigen::MatrixXd Mr = d.Mr, Cr = d.Cr, Kr = d.Kr;
  const Eigen::MatrixXd R1 = Mr / T + Cr / 2.0 + Kr * T / 4.0;
  const Eigen::MatrixXd R2 = -Mr / T + Cr / 2.0 + Kr * T / 4.0;
  const Eigen::PartialPivLU<Eigen::MatrixXd> lu(R1);
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(r, r);
  const Eigen::MatrixXd R1R2 = lu.solve(R2), R1K = lu.solve(Kr);
  Eigen::MatrixXd A1(2 * r, 2 * r);
  A1 << -R1R2, -R1K, (T / 2.0) * (I - R1R2), I - (T / 2.0) * R1K;
  const Eigen::MatrixXd Bf = lu.solve(Eigen::MatrixXd(d.Brf));
  const Eigen::MatrixXd Bp = lu.solve(Eigen::MatrixXd(d.Brp));
  Eigen::MatrixXd Af(2 * r, Bf.cols()), Ap(2 * r, Bp.cols());
  Af << Bf, (T / 2.0) * Bf;
  Ap << Bp, (T / 2.0) * Bp;
  d.A1 = A1;
  d.Af = Af;
  d.Ap = Ap;
}

/// Gives a model type the static member functions of the concept from `D::data()`.
template <class D, int R, int Q, int P, int NO>
struct ModelFromData {
  static constexpr int r = R, q = Q, p = P, outputs = NO;
  using Data = proprio::ModelData<R, Q, P, NO>;
  static const proprio::Mat<2 * R, 2 * R>& A1() { return D::data().A1; }
  static const proprio::Mat<2 * R, Q>& Af() { return D::data().Af; }
  static const proprio::Mat<2 * R, P>& Ap() { return D::data().Ap; }
  static const proprio::Mat<R, R>& Mr() { return D::data().Mr; }
  static const proprio::Mat<R, R>& Cr() { return D::data().Cr; }
  static const proprio::Mat<R, R>& Kr() { return D::data().Kr; }
  static const proprio::Mat<R, Q>& Brf() { return D::data().Brf; }
  static const proprio::Mat<R, P>& Brp() { return D::data().Brp; }
  static const proprio::Mat<Q, R>& projection_gain() { return D::data().projection_gain; }
  static const proprio::Mat<3 * NO, R>& U1_out() { return D::data().U1_out; }
  static const proprio::Mat<3 * NO, Q>& Phi_out() { return D::data().Phi_out; }
};

/// Reduced-space quasi-static projection gain (Phi_r^T Phi_r)^-1 Phi_r^T with Phi_r = Kr^-1 Brf:
/// the (3.5) projection for a model whose U_1 is orthonormal.
inline Eigen::MatrixXd reduced_projection_gain(const Eigen::MatrixXd& Kr, const Eigen::MatrixXd& Brf) {
  const Eigen::MatrixXd Phi = Kr.llt().solve(Brf);
  return Phi.completeOrthogonalDecomposition().pseudoInverse();
}

}  // namespace proprio_test
