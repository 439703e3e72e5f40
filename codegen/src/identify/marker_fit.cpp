// The Ceres fit of the identification (MATH.md §10): one residual block per seen marker and frame,
//   r = (R c + t - site - d(theta)) / sigma,
// the camera pose (R as an angle-axis vector, t) by automatic differentiation, the marker model's
// d(theta) through one shared prediction of every marker at every frame, whose derivatives are
// central differences of whole predictions (a model run is far cheaper than thousands of
// per-block differences would be). A Huber loss keeps a swapped marker from pulling the fit.
#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>
#include <string>

#include "marker_fit.hpp"
#include "proprio/codegen/error.hpp"

namespace proprio::codegen::identify_detail {

Theta theta_of(const Material& m) {
  Theta t;
  t << std::log(m.youngs_modulus), m.poisson_ratio, std::log(m.density), m.rayleigh_mass, m.rayleigh_stiffness;
  return t;
}

Material material_of(const Theta& t, Material base) {
  base.youngs_modulus = std::exp(t[0]);
  base.poisson_ratio = t[1];
  base.density = std::exp(t[2]);
  base.rayleigh_mass = t[3];
  base.rayleigh_stiffness = t[4];
  return base;
}

namespace {

constexpr double kNuMin = limits::poisson_min, kNuMax = limits::poisson_max;  // the robot file's

/// Central-difference step of parameter i: relative for the logarithms, scaled for the others
/// (alpha ~ 1/s, beta ~ ms for a soft robot; the floors keep a zero start differentiable).
double step(const Theta& theta, int i) {
  static constexpr std::array<double, kParameters> floor{1.0, 0.1, 1.0, 1e-2, 1e-5};
  return 1e-5 * std::max(std::abs(theta[i]), floor[static_cast<std::size_t>(i)]);
}

/// Every marker's displacement at every frame for the last theta asked, and its derivatives.
class SharedPrediction {
 public:
  /// `differentiated`: the parameters whose derivatives jacobian() takes (the free ones, and held
  /// ones whose uncertainty the covariance allows for).
  SharedPrediction(MarkerModel& model, const std::array<bool, kParameters>& differentiated)
      : model_(model), free_(differentiated) {}

  const Eigen::MatrixXd& values(const double* theta) {
    const Theta t = Eigen::Map<const Theta>(theta);
    if (!have_values_ || t != values_at_) {
      model_.predict(t, D_);
      values_at_ = t;
      have_values_ = true;
    }
    return D_;
  }

  const std::array<Eigen::MatrixXd, kParameters>& jacobian(const double* theta) {
    const Theta t = Eigen::Map<const Theta>(theta);
    if (!have_jacobian_ || t != jacobian_at_) {
      Eigen::MatrixXd plus, minus;
      model_.differentiate_at(t);
      for (int i = 0; i < kParameters; ++i) {
        if (!free_[static_cast<std::size_t>(i)]) {
          dD_[static_cast<std::size_t>(i)].setZero(D_.rows(), D_.cols());
          continue;
        }
        if (model_.derivative(i, t, dD_[static_cast<std::size_t>(i)])) continue;
        Theta a = t, b = t;
        double h = step(t, i);
        if (i == 1) h = std::min(h, 0.5 * (0.4999 - t[1]));  // stay below nu = 0.5
        a[i] += h;
        b[i] -= h;
        model_.predict(a, plus);
        model_.predict(b, minus);
        dD_[static_cast<std::size_t>(i)] = (plus - minus) / (2.0 * h);
      }
      jacobian_at_ = t;
      have_jacobian_ = true;
    }
    return dD_;
  }

 private:
  MarkerModel& model_;
  std::array<bool, kParameters> free_;
  Theta values_at_, jacobian_at_;
  bool have_values_ = false, have_jacobian_ = false;
  Eigen::MatrixXd D_;
  std::array<Eigen::MatrixXd, kParameters> dD_;
};

/// d(theta) of one marker at one frame (3 residuals, one block of kParameters).
class MarkerDisplacement : public ceres::SizedCostFunction<3, kParameters> {
 public:
  MarkerDisplacement(SharedPrediction& shared, int marker, int frame) : shared_(shared), row_(3 * marker), col_(frame) {}

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const Eigen::MatrixXd& D = shared_.values(parameters[0]);
    for (int r = 0; r < 3; ++r) residuals[r] = D(row_ + r, col_);
    if (!std::isfinite(residuals[0]) || !std::isfinite(residuals[1]) || !std::isfinite(residuals[2])) return false;
    if (jacobians && jacobians[0]) {
      const auto& dD = shared_.jacobian(parameters[0]);
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < kParameters; ++c) jacobians[0][r * kParameters + c] = dD[static_cast<std::size_t>(c)](row_ + r, col_);
    }
    return true;
  }

 private:
  SharedPrediction& shared_;
  int row_, col_;
};

struct MarkerResidual {
  MarkerResidual(SharedPrediction& shared, const Observation& o, double sigma)
      : displacement(new MarkerDisplacement(shared, o.marker, o.frame)), camera(o.camera), site(o.site),
        inv_sigma(1.0 / sigma) {}

  template <class T>
  bool operator()(const T* angle_axis, const T* translation, const T* theta, T* r) const {
    const T c[3] = {T(camera.x()), T(camera.y()), T(camera.z())};
    T p[3];
    ceres::AngleAxisRotatePoint(angle_axis, c, p);
    T d[3];
    if (!displacement(theta, d)) return false;
    for (int i = 0; i < 3; ++i) r[i] = (p[i] + translation[i] - T(site[i]) - d[i]) * T(inv_sigma);
    return true;
  }

  ceres::CostFunctionToFunctor<3, kParameters> displacement;
  Eigen::Vector3d camera, site;
  double inv_sigma;
};

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d s;
  s << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return s;
}

}  // namespace

Theta time_scale_start(MarkerModel& model, const std::vector<Observation>& observations, const Theta& theta,
                       const RigidTransform& pose, double sigma, double robust_threshold, double span, double step) {
  // The observations in the model's frame, less their sites: what D must match.
  std::vector<Eigen::Vector3d> y;
  y.reserve(observations.size());
  for (const Observation& o : observations) y.push_back(pose.apply(o.camera) - o.site);
  const double a2 = robust_threshold * robust_threshold, inv_s2 = 1.0 / (sigma * sigma);
  Theta best = theta;
  double best_cost = std::numeric_limits<double>::infinity();
  Eigen::MatrixXd D1, D2;
  const int count = static_cast<int>(std::floor(span / step));
  for (int g = -count; g <= count; ++g) {
    // ln E + dw, ln rho - dw: the time scale moves by dw, E rho stays.
    Theta t = theta;
    t[0] += g * step;
    t[2] -= g * step;
    Theta t2 = t;
    t2[0] += std::log(2.0);
    t2[2] += std::log(2.0);
    model.predict(t, D1);
    model.predict(t2, D2);
    const Eigen::MatrixXd A = 2.0 * (D1 - D2), G = 2.0 * D2 - D1;  // D(E / s, rho / s) = s A + G
    std::vector<double> w(observations.size(), 1.0);
    double s = 0.0, cost = 0.0;
    for (int sweep = 0; sweep < 4; ++sweep) {  // least squares, then reweighted for the Huber loss
      double num = 0.0, den = 0.0;
      for (std::size_t k = 0; k < observations.size(); ++k) {
        const Observation& o = observations[k];
        const Eigen::Vector3d ak = A.block<3, 1>(3 * o.marker, o.frame);
        num += w[k] * ak.dot(y[k] - G.block<3, 1>(3 * o.marker, o.frame));
        den += w[k] * ak.squaredNorm();
      }
      if (!(den > 0.0) || !(num > 0.0)) break;
      s = num / den;
      cost = 0.0;
      for (std::size_t k = 0; k < observations.size(); ++k) {
        const Observation& o = observations[k];
        const double r2 =
            (y[k] - G.block<3, 1>(3 * o.marker, o.frame) - s * A.block<3, 1>(3 * o.marker, o.frame)).squaredNorm() * inv_s2;
        w[k] = r2 <= a2 ? 1.0 : std::sqrt(a2 / r2);
        cost += r2 <= a2 ? r2 : 2.0 * std::sqrt(a2 * r2) - a2;  // Huber, as ceres::HuberLoss
      }
    }
    if (s > 0.0 && cost < best_cost) {
      best_cost = cost;
      best = t;
      best[0] -= std::log(s);
      best[2] -= std::log(s);
    }
  }
  return best;
}

FitResult fit_markers(MarkerModel& model, const std::vector<Observation>& observations, int markers,
                      const Theta& theta0, const RigidTransform& pose0, const FitSettings& settings) {
  if (observations.empty()) throw Error("identify: no marker observation to fit");
  SharedPrediction shared(model, settings.free);
  Theta theta = theta0;
  double angle_axis[3], translation[3] = {pose0.translation.x(), pose0.translation.y(), pose0.translation.z()};
  const Eigen::Matrix3d R0 = pose0.rotation;  // column-major, as ceres::RotationMatrixToAngleAxis reads it
  ceres::RotationMatrixToAngleAxis(R0.data(), angle_axis);

  ceres::Problem::Options problem_options;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  ceres::HuberLoss loss(settings.robust_threshold);
  for (const Observation& o : observations)
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<MarkerResidual, 3, 3, 3, kParameters>(
                                 new MarkerResidual(shared, o, settings.sigma)),
                             &loss, angle_axis, translation, theta.data());
  std::vector<int> held;
  for (int i = 0; i < kParameters; ++i)
    if (!settings.free[static_cast<std::size_t>(i)]) held.push_back(i);
  if (held.size() == static_cast<std::size_t>(kParameters)) {
    problem.SetParameterBlockConstant(theta.data());
  } else {
    if (!held.empty()) problem.SetManifold(theta.data(), new ceres::SubsetManifold(kParameters, held));
    if (settings.free[1]) {
      problem.SetParameterLowerBound(theta.data(), 1, kNuMin);
      problem.SetParameterUpperBound(theta.data(), 1, kNuMax);
    }
    for (int i : {3, 4})
      if (settings.free[static_cast<std::size_t>(i)]) problem.SetParameterLowerBound(theta.data(), i, 0.0);
  }

  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY;
  options.max_num_iterations = settings.max_iterations;
  options.function_tolerance = 1e-12;
  options.gradient_tolerance = 1e-14;
  options.parameter_tolerance = 1e-12;
  options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  if (summary.termination_type == ceres::FAILURE || !summary.IsSolutionUsable())
    throw Error("identify: the fit failed (Ceres: " + summary.message + ")");

  FitResult out;
  out.theta = theta;
  out.iterations = static_cast<int>(summary.iterations.size());
  out.converged = summary.termination_type == ceres::CONVERGENCE;
  Eigen::Matrix3d R;
  ceres::AngleAxisToRotationMatrix(angle_axis, R.data());
  out.pose.rotation = R;
  out.pose.translation = Eigen::Vector3d(translation[0], translation[1], translation[2]);

  // The robust-weighted Fisher information of (theta, pose tangent), whitened by sigma: J^T W J.
  // The held parameters with a held_std need their columns too, at the solution only.
  std::array<bool, kParameters> differentiated = settings.free;
  for (int i = 0; i < kParameters; ++i)
    differentiated[static_cast<std::size_t>(i)] = settings.free[static_cast<std::size_t>(i)] || settings.held_std[static_cast<std::size_t>(i)] > 0.0;
  SharedPrediction at_solution(model, differentiated);
  SharedPrediction& prediction = differentiated == settings.free ? shared : at_solution;
  const Eigen::MatrixXd& D = prediction.values(theta.data());
  const auto& dD = prediction.jacobian(theta.data());
  constexpr int np = kParameters + 6;
  Eigen::Matrix<double, np, np> F = Eigen::Matrix<double, np, np>::Zero();
  std::vector<double> weight_sum(static_cast<std::size_t>(markers), 0.0), count(static_cast<std::size_t>(markers), 0.0);
  double inlier_ss = 0.0, inlier_n = 0.0;
  const double a = settings.robust_threshold;
  for (const Observation& o : observations) {
    const Eigen::Vector3d Rc = R * o.camera;
    const Eigen::Vector3d raw = Rc + out.pose.translation - o.site - D.block<3, 1>(3 * o.marker, o.frame);
    const double s = raw.squaredNorm() / (settings.sigma * settings.sigma);
    const double w = s <= a * a ? 1.0 : a / std::sqrt(s);  // Huber's rho'(s)
    weight_sum[static_cast<std::size_t>(o.marker)] += w;
    count[static_cast<std::size_t>(o.marker)] += 1.0;
    if (w == 1.0) {
      inlier_ss += raw.squaredNorm();
      inlier_n += 3.0;
    }
    Eigen::Matrix<double, 3, np> J;
    for (int i = 0; i < kParameters; ++i)
      J.col(i) = -dD[static_cast<std::size_t>(i)].block<3, 1>(3 * o.marker, o.frame);
    J.block<3, 3>(0, kParameters) = -skew(Rc);  // d(exp(w) R c)/dw at w = 0
    J.block<3, 3>(0, kParameters + 3).setIdentity();
    F.noalias() += (w / (settings.sigma * settings.sigma)) * J.transpose() * J;
  }
  for (int m = 0; m < markers; ++m)
    out.marker_weight.push_back(count[static_cast<std::size_t>(m)] > 0 ? weight_sum[static_cast<std::size_t>(m)] / count[static_cast<std::size_t>(m)] : 0.0);
  int free_count = 6;
  for (bool f : settings.free) free_count += f ? 1 : 0;
  out.sigma_estimate = inlier_n > free_count ? std::sqrt(inlier_ss / (inlier_n - free_count)) : settings.sigma;

  // Covariance of the free entries: the pseudo-inverse on the free block (held rows are zero);
  // marginal: on the free and the uncertain held entries, these with their prior information.
  const auto covariance = [&](bool marginal) {
    std::vector<int> idx;
    for (int i = 0; i < np; ++i)
      if (i >= kParameters || settings.free[static_cast<std::size_t>(i)] ||
          (marginal && settings.held_std[static_cast<std::size_t>(i)] > 0.0))
        idx.push_back(i);
    Eigen::MatrixXd Ff(idx.size(), idx.size());
    for (std::size_t r = 0; r < idx.size(); ++r) {
      for (std::size_t c = 0; c < idx.size(); ++c) Ff(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) = F(idx[r], idx[c]);
      const int i = idx[r];
      if (i < kParameters && !settings.free[static_cast<std::size_t>(i)]) {
        const double sd = settings.held_std[static_cast<std::size_t>(i)];
        Ff(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(r)) += 1.0 / (sd * sd);
      }
    }
    // Scale to unit diagonal so that the eigenvalue cut is about information, not units.
    const Eigen::VectorXd scale = Ff.diagonal().cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
    const Eigen::MatrixXd Fs = scale.asDiagonal() * Ff * scale.asDiagonal();
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(Fs);
    const double cut = 1e-12 * eig.eigenvalues().cwiseAbs().maxCoeff();
    Eigen::VectorXd inv = eig.eigenvalues();
    // A direction the data do not inform gets a variance of 10^12 of the best-informed one's: large
    // enough that the parameters along it are judged not identifiable, finite so no NaN spreads.
    for (Eigen::Index i = 0; i < inv.size(); ++i) inv[i] = 1.0 / std::max(inv[i], cut);
    const Eigen::MatrixXd cov = scale.asDiagonal() * eig.eigenvectors() * inv.asDiagonal() *
                                eig.eigenvectors().transpose() * scale.asDiagonal();
    Eigen::Matrix<double, kParameters, kParameters> theta_cov = Eigen::Matrix<double, kParameters, kParameters>::Zero();
    for (std::size_t r = 0; r < idx.size(); ++r)
      for (std::size_t c = 0; c < idx.size(); ++c)
        if (idx[r] < kParameters && idx[c] < kParameters && settings.free[static_cast<std::size_t>(idx[r])] &&
            settings.free[static_cast<std::size_t>(idx[c])])
          theta_cov(idx[r], idx[c]) = cov(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c));
    return theta_cov;
  };
  out.theta_covariance = covariance(false);
  out.theta_covariance_marginal = covariance(true);
  return out;
}

}  // namespace proprio::codegen::identify_detail
