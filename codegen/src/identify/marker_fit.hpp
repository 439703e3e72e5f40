#pragma once
// The identification's two halves (private to the identify module): marker models, which predict
// every marker's displacement at every frame from the material parameters, and the Ceres fit of
// those parameters with the camera pose to the measured markers.
#include <Eigen/Core>
#include <array>
#include <memory>
#include <vector>

#include "proprio/codegen/fem.hpp"
#include "proprio/codegen/identify.hpp"
#include "proprio/codegen/registration.hpp"

namespace proprio::codegen::identify_detail {

/// The parameter vector, in identified_parameter_names() order, positive ones by their logarithm:
/// theta = (ln E, nu, ln rho, alpha, beta).
constexpr int kParameters = 5;
using Theta = Eigen::Matrix<double, kParameters, 1>;
Theta theta_of(const Material& m);
Material material_of(const Theta& theta, Material base);
inline bool logarithmic(int i) { return i == 0 || i == 2; }

/// The known inputs at the model's samples: u_k = [f_k (3, zero without a force log); p_k (chambers)].
struct InputSamples {
  double dt = 0.0;          ///< uniform sample period of the log (s)
  double t0 = 0.0;          ///< time of sample 0
  Eigen::MatrixXd u;        ///< (3 + p) x samples
  /// u at time t, linear between samples (clamped to the first and last).
  Eigen::VectorXd at(double t) const;
};
/// The log's pressures and the force log's forces (interpolated onto the log's times); missing
/// samples interpolated from their neighbours. Throws RecordingError naming the file: a log
/// whose sampling is not uniform (within 1 %), a force log that does not cover the log.
InputSamples input_samples(const IdentificationRecord& record, int chambers);

/// Predicts D (3 markers x frames): rows 3j..3j+2 of column f are marker j's displacement at frame
/// f, from theta. Implementations: quasi-static and modal (marker_models.cpp).
class MarkerModel {
 public:
  virtual ~MarkerModel() = default;
  virtual void predict(const Theta& theta, Eigen::MatrixXd& D) = 0;
  /// dD / dtheta_i in closed form, if the model has it (false: the fit takes central differences).
  virtual bool derivative(int /*i*/, const Theta& /*theta*/, Eigen::MatrixXd& /*dD*/) { return false; }
  /// Called before the central differences at theta: a model that approximates about a centre
  /// (modal_model()'s Ritz subspace) moves it here, so that theta +- h are in one approximation.
  virtual void differentiate_at(const Theta& /*theta*/) {}
};

/// x(t) = K(E, nu)^-1 (B u(t) + rho G_1 g) / at the frames' times (MATH.md §10: static
/// displacements scale as 1/E for fixed nu, and the gravity load as rho / E).
std::unique_ptr<MarkerModel> quasi_static_model(const MaterialBasis& basis,
                                                const SparseMatrix& B, const Eigen::Vector3d& gravity,
                                                const SparseMatrix& T, const InputSamples& inputs,
                                                const std::vector<double>& frame_t);
/// PMI on the `modes` lowest modes of (K_1(nu), M_1) in the coordinates x = Phi_1 z,
///   rho z'' + (alpha rho + beta E lambda_i) z' + E lambda_i z = Phi_1^T u,
/// (Rayleigh damping keeps the modes decoupled, so this is the full-order PMI restricted to them,
/// MATH.md §2), plus the static response of the other modes (K_1^-1 - Phi_1 Lambda^-1 Phi_1^T) u / E.
/// Starts at the static equilibrium of the first sample. The modes at nu are found in a Ritz
/// subspace built at a nearby centre (marker_models.cpp).
std::unique_ptr<MarkerModel> modal_model(const MaterialBasis& basis, const SparseMatrix& B, const Eigen::Vector3d& gravity,
                                         const SparseMatrix& T, const InputSamples& inputs,
                                         const std::vector<double>& frame_t, int modes);

/// One observation: marker j seen at frame f at `camera` (camera frame), nominal site `site`.
struct Observation {
  int marker = 0, frame = 0;
  Eigen::Vector3d camera, site;
};

struct FitSettings {
  std::array<bool, kParameters> free{};  ///< estimated (else held at theta's value)
  double sigma = 1e-3;                   ///< marker noise (m) whitening the residuals
  double robust_threshold = 3.0;         ///< Huber, in units of sigma
  int max_iterations = 100;
  /// A held parameter with a standard deviation here (> 0) is not known, only believed within it:
  /// FitResult::theta_covariance_marginal allows for it (its column in the Fisher information,
  /// with the prior information 1 / std^2 on its diagonal).
  std::array<double, kParameters> held_std{};
};

struct FitResult {
  Theta theta;
  RigidTransform pose;
  /// Covariance of (free theta entries, pose tangent 6) from the robust-weighted Fisher
  /// information at the solution, scaled to `sigma`; (kParameters x kParameters) block for theta,
  /// zero rows / columns for the held ones.
  Eigen::Matrix<double, kParameters, kParameters> theta_covariance;
  /// The same, marginal over the held parameters with a FitSettings::held_std: the intervals of
  /// the free ones when the held ones are not known.
  Eigen::Matrix<double, kParameters, kParameters> theta_covariance_marginal;
  double sigma_estimate = 0.0;  ///< from the inlier residuals
  int iterations = 0;
  bool converged = false;
  std::vector<double> marker_weight;  ///< per marker, its mean robust weight (1: inlier)
};

/// The start of a fit in E and rho, by a scan over the time scale (MATH.md §10 notes). At a fixed
/// w = ln sqrt(E / rho) every marker model's displacements are D(E, rho) = A(w) / E + G(w): the
/// response to the inputs scales as 1 / E (rho z'' + c z' + E lambda z = l, divided by E, depends on
/// rho / E and c / E only) and the gravity sag is rho g / E. So at each w of a grid spanning
/// [w0 - span, w0 + span] in steps of `step` (w0 that of theta), A and G come from two predictions
/// (at E, rho and 2 E, 2 rho) and the compliance 1 / E that fits the observations best is a scalar
/// least squares (reweighted for the Huber loss); the grid point of least robust cost is returned,
/// its other entries theta's. The time scale is what makes a dynamic record's misfit multimodal (a
/// resonance placed on the wrong side of a peak of the input's spectrum), the compliance is not.
/// Returns theta when no grid point has a positive compliance (a record whose inputs move no marker).
Theta time_scale_start(MarkerModel& model, const std::vector<Observation>& observations, const Theta& theta,
                       const RigidTransform& pose, double sigma, double robust_threshold, double span, double step);

/// Fit theta (its free entries, within the robot file's limits for nu, alpha, beta >= 0) and the camera
/// pose to `observations` (only these; the held-out ones are not passed), starting from theta and
/// `pose`. Throws Error if Ceres reports a failure.
FitResult fit_markers(MarkerModel& model, const std::vector<Observation>& observations, int markers,
                      const Theta& theta, const RigidTransform& pose, const FitSettings& settings);

}  // namespace proprio::codegen::identify_detail
