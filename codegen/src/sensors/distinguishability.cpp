#include "proprio/codegen/distinguishability.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "linalg/dense_algebra.hpp"
#include "proprio/codegen/error.hpp"

namespace proprio::codegen {
namespace {

// The visible part of one whitened response: Q = U_vis (orthonormal) and U_vis Sigma_vis.
struct VisibleRange {
  Eigen::MatrixXd Q, US;
};

VisibleRange visible_range(const Eigen::MatrixXd& psi, double visible) {
  const dense_algebra::Svd svd = dense_algebra::jacobi_svd(psi, Eigen::ComputeThinU);
  const Eigen::Index k = (svd.values.array() >= visible).count();  // descending, so the first k
  return {svd.U.leftCols(k), svd.U.leftCols(k) * svd.values.head(k).asDiagonal()};
}

// s(i|j) = sigma_min((I - Q_j Q_j^T) U_i,vis Sigma_i,vis), 0 when i has no visible direction.
double one_sided(const VisibleRange& i, const VisibleRange& j) {
  if (i.US.cols() == 0) return 0.0;
  const Eigen::MatrixXd residual = i.US - j.Q * (j.Q.transpose() * i.US);
  return dense_algebra::jacobi_svd(residual).values.minCoeff();
}

}  // namespace

std::vector<CaseSeparation> whitened_case_separations(const std::vector<Eigen::MatrixXd>& whitened, double visible) {
  std::vector<VisibleRange> ranges;
  for (const auto& psi : whitened) {
    if (psi.rows() != whitened.front().rows())
      throw Error("case separations: every static response needs the same sensor rows (" +
                  std::to_string(whitened.front().rows()) + "), got " + std::to_string(psi.rows()));
    ranges.push_back(visible_range(psi, visible));
  }
  std::vector<CaseSeparation> out;
  for (std::size_t i = 0; i < ranges.size(); ++i)
    for (std::size_t j = i + 1; j < ranges.size(); ++j) {
      CaseSeparation s;
      s.a = static_cast<int>(i);
      s.b = static_cast<int>(j);
      s.separation = std::min(one_sided(ranges[i], ranges[j]), one_sided(ranges[j], ranges[i]));
      if (ranges[i].Q.cols() > 0 && ranges[j].Q.cols() > 0) {
        const double c = dense_algebra::jacobi_svd(ranges[i].Q.transpose() * ranges[j].Q).values.maxCoeff();
        s.principal_angle_rad = std::acos(std::clamp(c, 0.0, 1.0));
      }
      out.push_back(s);
    }
  std::stable_sort(out.begin(), out.end(),
                   [](const CaseSeparation& x, const CaseSeparation& y) { return x.separation < y.separation; });
  return out;
}

std::vector<CaseSeparation> case_separations(const std::vector<Eigen::MatrixXd>& responses, const Eigen::MatrixXd& R,
                                             double visible) {
  if (responses.empty()) return {};
  const Eigen::Index m = responses.front().rows();
  if (R.rows() != m || R.cols() != m)
    throw Error("case separations: R must be " + std::to_string(m) + " x " + std::to_string(m) + " (the sensor rows), got " +
                std::to_string(R.rows()) + " x " + std::to_string(R.cols()));
  const dense_algebra::Cholesky chol(R);
  if (!chol.ok()) throw Error("case separations: the measurement noise covariance R is not positive definite");
  std::vector<Eigen::MatrixXd> whitened;
  for (const auto& S : responses) {
    if (S.rows() != m)
      throw Error("case separations: every static response needs the same sensor rows (" + std::to_string(m) + "), got " +
                  std::to_string(S.rows()));
    whitened.push_back(chol.solve_lower(S));
  }
  return whitened_case_separations(whitened, visible);
}

}  // namespace proprio::codegen
