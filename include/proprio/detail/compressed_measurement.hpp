// proprio online side, internal: what the two Kalman strategies share at construction (MATH.md
// §4, augmented_kalman.hpp's header comment): the measurement matrix on Z = [xi'; xi], the
// augmented transition, and the compression of the measurement to its sufficient statistic.
#pragma once

#include <Eigen/Core>

#include "proprio/detail/dense.hpp"
#include "proprio/detail/dense_decompositions.hpp"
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

/// Augmented transition F (x x x) and actuation G (x x p) of §4 (construction time).
template <class MD>
void build_augmented(const MD& m, Eigen::MatrixXd& F, Eigen::MatrixXd& G) {
  const Eigen::Index z = m.A1.rows(), q = m.Af.cols(), x = z + q;
  F.setZero(x, x);
  F.block(0, 0, z, z) = m.A1;
  F.block(0, z, z, q) = m.Af;
  F.block(z, z, q, q).setIdentity();
  G.setZero(x, m.Ap.cols());
  G.block(0, 0, z, m.Ap.cols()) = m.Ap;
}

/// The compression of the header comment, computed at construction: for y = Hc z + e,
/// e ~ N(0, R), Hc (ny x nc) of full column rank, z_m = Cc y is the sufficient statistic for z,
/// with covariance Rc; the part of the innovation statistic outside the range of Hc is
/// |LwT y|^2 and log det S = log det S_c + logdet_offset. Shared by the Kalman strategies.
/// Dynamic sizes (detail/dense.hpp), whatever the estimator's: L_w from the SVD of the positive
/// semidefinite W (U = V on its nonzero values).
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
    MatrixXd Rinv = MatrixXd::Identity(ny, ny);
    dense::cholesky_solve_in_place(Lr, Rinv);
    const MatrixXd RinvHc = Rinv * Hc;
    const MatrixXd info = Hc.transpose() * RinvHc;
    MatrixXd Li;
    if (!dense::cholesky(info, Li)) return Compression::rank_deficient;
    MatrixXd Rc0 = MatrixXd::Identity(nc, nc);
    dense::cholesky_solve_in_place(Li, Rc0);
    Rc = 0.5 * (Rc0 + Rc0.transpose());
    Cc = Rc * RinvHc.transpose();
    const MatrixXd W = Rinv - RinvHc * Cc;
    const dense::ThinSvd svd = dense::thin_svd(0.5 * (W + W.transpose()));
    const Eigen::Index nw = ny - nc;
    LwT = svd.s.head(nw).cwiseSqrt().asDiagonal() * svd.U.leftCols(nw).transpose();
    logdet_offset = dense::log_det_from_cholesky(Lr) + dense::log_det_from_cholesky(Li);
    return Compression::ok;
  }
};

}  // namespace proprio::detail
