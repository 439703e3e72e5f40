#pragma once
// IMU measurement model, observability analysis and IMU placement (MATH.md §6–§7).
#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <array>
#include <string>
#include <vector>

#include "proprio/codegen/error.hpp"
#include "proprio/codegen/fem.hpp"

namespace proprio::codegen {

/// The plate an IMU is bonded to: three non-collinear, unclamped boundary nodes i < j < k
/// nearest its site, assumed to move rigidly with it (MATH.md §6).
struct ImuPlate {
  std::string name;
  Eigen::Vector3d site = Eigen::Vector3d::Zero();
  std::array<int, 3> nodes{};                       ///< mesh node indices, ascending
  Eigen::Vector3d p_ij = Eigen::Vector3d::Zero();   ///< rest vector x_i - x_j
  Eigen::Vector3d p_jk = Eigen::Vector3d::Zero();   ///< rest vector x_j - x_k
  /// Plate size: the longer of |p_ij|, |p_jk|. Orientation noise sigma_theta maps to relative
  /// displacement noise of about sigma_theta * size (MATH.md §6).
  double size() const { return std::max(p_ij.norm(), p_jk.norm()); }
};

/// A site farther from the body than make_plate() accepts (a ModelError naming the IMU).
class SiteError : public ModelError {
 public:
  using ModelError::ModelError;
};

/// Build the plate of an IMU at `site`. Throws SiteError if the site lies farther than the mesh's
/// longest surface edge from every unclamped surface node (docs/robot-file.md, "Limits"), and
/// ModelError if no three suitable nodes exist.
ImuPlate make_plate(const FemModel& model, const std::string& name, const Eigen::Vector3d& site);

/// H (6m x n, eq. 4.3): rows [u_i - u_j; u_j - u_k] per IMU, over the free dofs (clamped
/// dofs contribute nothing). Relative velocities use the same H.
SparseMatrix measurement_matrix(const FemModel& model, const std::vector<ImuPlate>& plates);

/// Projector (6 x 6) onto what an IMU can measure of its plate: the relative displacements of a
/// rigid rotation theta, [theta x p_ij; theta x p_jk], a 3-dimensional subspace. The FEM lets a
/// plate strain as well; an IMU cannot see that, so one IMU carries at most 3 independent
/// displacement measurements (and 3 rates), whatever the rank of its 6 raw rows. theta is the
/// linearized best-fit (Kabsch) rotation of the three nodes about their centroid, the same fit
/// the IMU synthesizer's orientation uses (plate_motion), so P is oblique: strain maps to the
/// rotation Kabsch would read from it.
Eigen::Matrix<double, 6, 6> rigid_projector(const ImuPlate& plate);

/// The measurement matrix the estimators use: blkdiag(rigid_projector(plate_i)) H. Synthetic
/// measurements (R(t) - I)[p_ij; p_jk] lie in this range already; observability and placement
/// are judged on it, so a single IMU can never look like more than a 3-axis rotation sensor.
SparseMatrix imu_measurement_matrix(const FemModel& model, const std::vector<ImuPlate>& plates);

/// Which rotations an IMU's orientation estimate sees. The accelerometer measures tilt only:
/// rotation about the gravity direction is invisible to it and comes from gyro integration
/// alone (drifts). Returned as unit axes in the world frame.
struct RotationVisibility {
  std::vector<Eigen::Vector3d> seen_by_accelerometer;  ///< two axes orthogonal to gravity
  Eigen::Vector3d unseen_by_accelerometer;             ///< the gravity axis
};
RotationVisibility rotation_visibility(const Eigen::Vector3d& gravity_direction);

/// Observability of one reduced model with one sensor set (MATH.md §7).
struct ObservabilityReport {
  int r = 0;                           ///< reduced order
  int q = 0;                           ///< force components of the contact case
  Eigen::VectorXd hu1_singular_values; ///< of H U_1 (6m x r), descending
  int hu1_rank = 0;                    ///< numerical rank of H U_1; must equal r
  int augmented_rank = 0;              ///< rank of the augmented pair's observability matrix
  int augmented_dim = 0;               ///< 2r + q
  /// Orthonormal bases (q x .) of the force directions that reach the reduced motion
  /// (range of Af^T) and of those that do not (null space of Af): the latter are not
  /// observable and are removed from the estimated force basis.
  Eigen::MatrixXd observable_force_basis;
  Eigen::MatrixXd unobservable_force_directions;
  bool observable() const { return hu1_rank == r; }
  /// A sentence for the user: what is and isn't observable, and why.
  std::string describe() const;
};

/// `hu1` = H U_1 (6m x r; use imu_measurement_matrix for H); `A1` (2r x 2r) and `Af` (2r x q) from the reduced PMI model (§4).
/// `relative_tolerance` is on singular values relative to the largest.
ObservabilityReport analyze_observability(const Eigen::MatrixXd& hu1, const Eigen::MatrixXd& A1,
                                          const Eigen::MatrixXd& Af, bool with_rates = true,
                                          double relative_tolerance = 1e-9);

/// Discrete observability gramian W = sum_k (A1^T)^k Cz^T Cz A1^k of (A1, Cz) by the doubling
/// (Smith) iteration, Cz = [[H U_1, 0], [0, H U_1]] (rates and displacements) or [0, H U_1].
/// Throws Error if A1 is not Schur stable (spectral radius >= 1).
Eigen::MatrixXd observability_gramian(const Eigen::MatrixXd& A1, const Eigen::MatrixXd& hu1,
                                      bool with_rates = true);

/// Noise variances of the 6 rows per IMU of H (6m): (sigma * plate size)^2 on each of an
/// IMU's rows, sigma an orientation (rad) or rate (rad/s) standard deviation (MATH.md §6). The
/// generator's default R (docs/codegen.md) and the distinguishability of cases use it.
Eigen::VectorXd plate_noise_variances(const std::vector<ImuPlate>& plates, double sigma);

/// What placement maximizes. `observability` (MATH.md §7): the smallest singular value of the
/// observability gramian of (A1, H U_1), worst case. `identification` (MATH.md §11): among sets
/// meeting the rank condition rank(H U_1) = r for every case, the worst pair's separation
/// (case_separations()); the gramian criterion breaks ties and ranks sets that do not meet it.
enum class PlacementObjective { observability, identification };

/// IMU placement (MATH.md §7, §11): choose `count` sites among `candidates` for `objective`.
/// Observability with several contact cases: each case's gramians are normalised by the trace
/// of that case's gramian with every candidate, and a set scores the minimum over cases.
/// Identification needs every case's `static_response` (K^-1 A_e f0, case_separations())
/// and the orientation noise `orientation_std_rad` of the displacement rows
/// (plate_noise_variances()). Search: all subsets when there are at most 30,000, else greedy
/// followed by pairwise swaps. Throws Error for a count below 1, fewer distinct candidate plates
/// than `count`, or identification without the static responses or a positive noise.
struct PlacementCase {
  Eigen::MatrixXd U1;  ///< n x r
  Eigen::MatrixXd A1;  ///< 2r x 2r
  /// n x q: K^-1 A_e f0, the case's scaled static response (identification only).
  Eigen::MatrixXd static_response;
};
struct Placement {
  std::vector<Eigen::Vector3d> sites;
  std::vector<ImuPlate> plates;
  double sigma_min = 0.0;  ///< smallest singular value of the gramian (worst case, normalised
                           ///< as above when there are several cases; raw for one case)
  bool rank_condition = false;     ///< rank(H U_1) = r for every case
  double worst_separation = 0.0;   ///< identification: the worst pair's separation; else 0
  /// Runner-up configurations (sites, sigma_min), best first.
  std::vector<std::pair<std::vector<Eigen::Vector3d>, double>> alternatives;
};
Placement place_imus(const FemModel& model, const std::vector<PlacementCase>& cases, int count,
                     const std::vector<Eigen::Vector3d>& candidates, bool with_rates = true,
                     PlacementObjective objective = PlacementObjective::observability,
                     double orientation_std_rad = 0.0);

/// sigma_min of the observability gramian of fixed plates for one case (to compare placements).
double placement_sigma_min(const FemModel& model, const PlacementCase& c, const std::vector<ImuPlate>& plates,
                           bool with_rates = true);

/// Candidate IMU sites on the surface: unclamped boundary nodes, thinned to at most
/// `max_candidates` by a deterministic farthest-point sampling.
std::vector<Eigen::Vector3d> surface_candidates(const FemModel& model, int max_candidates = 200);

}  // namespace proprio::codegen
