#pragma once
// Which contact cases a sensor set can tell apart (MATH.md §11): the static separation of every
// pair of cases' noise-whitened static responses at the sensors.
#include <Eigen/Core>
#include <vector>

namespace proprio::codegen {

/// How well a sensor set tells contact cases a and b apart from their static responses.
struct CaseSeparation {
  int a = 0;  ///< case index, a < b
  int b = 0;
  /// min(s(a|b), s(b|a)) below: noise sigmas of one sample between the response to a force of
  /// the force scale f0 in one case and the closest response any force in the other case gives.
  double separation = 0.0;
  /// Smallest principal angle between the two cases' visible response ranges (rad); 0 when a
  /// case has no visible force direction.
  double principal_angle_rad = 0.0;
};

/// Static distinguishability of contact cases by one sensor set (MATH.md §11). Case i's
/// whitened static response is Psi_i = L^-1 S_i (L L^T = R), with S_i = H K^-1 A_e,i f0_i
/// (`responses[i]`, 6m x q_i: H the IMU displacement rows, f0_i one force size per case, the
/// smallest of its static_force_scales(): a force that deflects the body by the generator's
/// scale in its most compliant direction). Its visible part is the thin SVD
/// Psi_i = U_i Sigma_i V_i^T restricted to the singular values >= `visible` (directions a force
/// of size f0 moves by at least that many noise sigmas; an axial force on a slender body does
/// not), Q_i = U_i,vis. Then
///   s(i|j) = sigma_min((I - Q_j Q_j^T) U_i,vis Sigma_i,vis)
/// is the smallest distance, in noise sigmas, from the response to a visible force of size f0
/// in case i to every visible response of case j; 0 when i has no visible direction, so such a
/// case is confusable with every other. The pair's separation is min(s(i|j), s(j|i)), and its
/// principal angle acos(sigma_max(Q_i^T Q_j)). On a cantilever two loads proximal to every IMU
/// differ only by scale and score about 0 (MATH.md §11). Returns every pair i < j, in order of
/// separation, smallest first. Sizes: R is 6m x 6m, symmetric positive definite; every response
/// has 6m rows. Throws Error on mismatched sizes or an R that is not positive definite.
std::vector<CaseSeparation> case_separations(const std::vector<Eigen::MatrixXd>& responses, const Eigen::MatrixXd& R,
                                             double visible = 1.0);

/// case_separations() on responses already whitened (R = I), the form placement evaluates.
std::vector<CaseSeparation> whitened_case_separations(const std::vector<Eigen::MatrixXd>& whitened,
                                                      double visible = 1.0);

}  // namespace proprio::codegen
