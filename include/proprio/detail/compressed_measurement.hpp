// proprio online side, internal: what the two Kalman strategies share at construction (MATH.md
// §4, augmented_kalman.hpp's header comment): the measurement matrix on Z = [xi'; xi], the
// augmented transition, and the compression of the measurement to its sufficient statistic.
#pragma once

#include <Eigen/Core>

#include "proprio/detail/dense.hpp"
#include "proprio/detail/measurement_layout.hpp"

namespace proprio::detail {

/// Size of the compressed measurement: [xi'; xi] (2r) with rates (ny = 2 nd), xi (r) without.
template <int R, int ND, int NY>
inline constexpr int compressed_rows =
    (NY == Eigen::Dynamic || ND == Eigen::Dynamic || R == Eigen::Dynamic) ? Eigen::Dynamic : (NY == 2 * ND ? 2 * R : R);

/// Hz (ny x 2r): measurement matrix on Z = [xi'; xi] for the layout of (3.12).
template <int NY, int Z, int R, int ND>
void build_hz(const Eigen::Matrix<double, ND, R>& hu1, const MeasurementLayout& lay, Eigen::Matrix<double, NY, Z>& hz) {
  const Eigen::Index r = hu1.cols(), nd = hu1.rows();
  hz.setZero(lay.rows(), 2 * r);
  hz.block(lay.displacement_row(0), r, nd, r) = hu1;
  if (lay.rates) hz.block(0, 0, nd, r) = hu1;
}

/// F = [[A1, Af], [0, I]] (x x x), the augmented transition of §4 (construction time).
template <int = 0>
Eigen::MatrixXd augmented_transition(const Eigen::MatrixXd& A1, const Eigen::MatrixXd& Af) {
  const Eigen::Index z = A1.rows(), q = Af.cols(), x = z + q;
  Eigen::MatrixXd F = Eigen::MatrixXd::Zero(x, x);
  F.topLeftCorner(z, z) = A1;
  F.topRightCorner(z, q) = Af;
  F.bottomRightCorner(q, q).setIdentity();
  return F;
}

/// blkdiag(Q_z, C_f), the covariance of the augmented process noise w_k of §4.
template <int = 0>
Eigen::MatrixXd augmented_process_noise(const Eigen::MatrixXd& Qz, const Eigen::MatrixXd& Cf) {
  const Eigen::Index z = Qz.rows(), q = Cf.rows();
  Eigen::MatrixXd Q = Eigen::MatrixXd::Zero(z + q, z + q);
  Q.topLeftCorner(z, z) = Qz;
  Q.bottomRightCorner(q, q) = Cf;
  return Q;
}

/// Augmented transition F (x x x) and actuation G (x x p) of §4 (construction time).
template <class MD>
void build_augmented(const MD& m, Eigen::MatrixXd& F, Eigen::MatrixXd& G) {
  const Eigen::Index z = m.A1.rows();
  F = augmented_transition(m.A1, m.Af);
  G.setZero(F.rows(), m.Ap.cols());
  G.block(0, 0, z, m.Ap.cols()) = m.Ap;
}

/// The compression of the header comment, computed at construction: for y = Hc z + e,
/// e ~ N(0, R), Hc (ny x nc) of full column rank, z_m = Cc y is the sufficient statistic for z,
/// with covariance Rc; the part of the innovation statistic outside the range of Hc is
/// |LwT y|^2 and log det S = log det S_c + logdet_offset. Shared by the Kalman strategies.
/// Dynamic sizes (detail/dense.hpp), whatever the estimator's. With R = Lr Lr^T and the whitened
/// Hw = Lr^-1 Hc, W = R^-1 - R^-1 Hc Rc Hc^T R^-1 = Lr^-T (I - Hw Rc Hw^T) Lr^-1, and the bracket
/// is the orthogonal projector off the range of Hw (rank ny - nc, eigenvalues 0 and 1): its
/// semidefinite factor G G^T gives L_w = Lr^-T G. Only |L_w^T y| is used, the same for any such G.
enum class Compression { ok, noise_not_positive_definite, rank_deficient };
struct CompressedMeasurement {
  Eigen::MatrixXd Rc;           ///< nc x nc: (Hc^T R^-1 Hc)^-1
  Eigen::MatrixXd Cc;           ///< nc x ny: Rc Hc^T R^-1
  Eigen::MatrixXd LwT;          ///< (ny - nc) x ny: L_w^T, L_w L_w^T = R^-1 - R^-1 Hc Rc Hc^T R^-1
  double logdet_offset = 0.0;   ///< log det R - log det Rc

  template <int = 0>
  Compression init(const Eigen::MatrixXd& R, const Eigen::MatrixXd& Hc) {
    using Eigen::MatrixXd;
    const Eigen::Index ny = R.rows(), nc = Hc.cols();
    MatrixXd Lr;
    if (!dense::cholesky(R, Lr)) return Compression::noise_not_positive_definite;
    MatrixXd Hw = Hc;
    dense::lower_solve_in_place(Lr, Hw);
    const MatrixXd info = dense::product(Hw.transpose(), Hw);  // Hc^T R^-1 Hc
    MatrixXd Li;
    if (!dense::cholesky(info, Li)) return Compression::rank_deficient;
    MatrixXd Rc0 = MatrixXd::Identity(nc, nc);
    dense::cholesky_solve_in_place(Li, Rc0);
    Rc = 0.5 * (Rc0 + Rc0.transpose());
    const MatrixXd HwRc = dense::product(Hw, Rc);
    MatrixXd CcT = HwRc;
    dense::lower_transposed_solve_in_place(Lr, CcT);  // Lr^-T Hw Rc = R^-1 Hc Rc
    Cc = CcT.transpose();
    MatrixXd off = -dense::product(HwRc, Hw.transpose());
    off.diagonal().array() += 1.0;
    MatrixXd G;
    if (!dense::semidefinite_factor(0.5 * (off + off.transpose()), ny - nc, G)) return Compression::rank_deficient;
    dense::lower_transposed_solve_in_place(Lr, G);  // L_w
    LwT = G.transpose();
    logdet_offset = dense::log_det_from_cholesky(Lr) + dense::log_det_from_cholesky(Li);
    return Compression::ok;
  }
};

}  // namespace proprio::detail
