#pragma once
// Code generation (issue 5, MATH.md §3–§8): robot file -> mesh -> FEM -> reduced model per contact
// case -> IMU plates -> everything the online side needs, as fixed-size C++ types.
//
// Two steps, kept apart so that tests can check the numbers before any text is written:
//  - generate(): the numbers (per case: the §4 PMI matrices, H U_1, the observability report of
//    §7, the static least-squares gain of (3.4), the projection gain of (3.5), output-node rows
//    of U_1 and Phi = K^-1 A_e, the steady-state Kalman gain for the default noise; per robot:
//    the transfer matrices of §8 between every pair of cases);
//  - emit_headers(): the text of the headers under proprio/robots/<robot>/ (layout, banner,
//    sign conventions and determinism: docs/codegen.md).
#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "proprio/codegen/distinguishability.hpp"
#include "proprio/codegen/error.hpp"
#include "proprio/codegen/fem.hpp"
#include "proprio/codegen/reduce.hpp"
#include "proprio/codegen/robot.hpp"
#include "proprio/codegen/sensors.hpp"

namespace proprio::codegen {

/// Generation refused: an unobservable sensor configuration (MATH.md §7), a case name that is
/// not a usable C++ identifier, an output directory that cannot be written, non-finite numbers.
class GenerateError : public Error {
 public:
  using Error::Error;
};

/// The default noise the generated steady-state Kalman gain and static gain are computed for
/// (docs/codegen.md, "Default noise"). Physical scales, not tuning knobs:
///  - IMU orientation noise sigma_theta maps to relative-displacement noise sigma_theta * size of
///    the IMU's plate (MATH.md §6); the gyro's rate noise maps the same way to relative velocity;
///  - the force scale f0_k of each force component is the force that moves the farthest-moving
///    node by `force_scale_fraction` of the robot's length L (the largest distance of a node from
///    the clamped nodes' centroid): f0_k = fraction * L / max_node |Phi(node, k)|, Phi = K^-1 A_e;
///  - the force random walk (MATH.md §4) moves by `force_walk_fraction` f0_k per step:
///    C_f = diag((force_walk_fraction f0_k)^2);
///  - Q_z absorbs model error: `process_fraction` of the static response's scale s_i =
///    max_k |(Kr^-1 Br_f)_ik| f0_k on xi, times omega_1 (lowest reduced natural frequency, rad/s)
///    on xi';
///  - the gyro's residual bias after an at-rest calibration, `gyro_bias_rad_s` per axis, enters the
///    measurement rows' model error (model_error_covariances(), docs/codegen.md "Model error").
struct DefaultNoise {
  double orientation_std_rad = 0.0087;  ///< 0.5 degree tilt (accelerometer-fused orientation)
  double rate_std_rad_s = 0.005;        ///< gyro rate noise (MPU-9250 class, ~1 kHz bandwidth)
  double force_scale_fraction = 0.05;   ///< f0: 5% of the robot's length at the farthest node
  double force_walk_fraction = 0.05;    ///< C_f per step, relative to f0
  double process_fraction = 1e-3;       ///< Q_z, relative to the static response
  double gyro_bias_rad_s = 8.7e-4;      ///< 0.05 deg/s: MPU-9250 class after an at-rest calibration
};

struct GenerateOptions {
  /// lambda of (3.4); empty: the Gaussian-prior default lambda = r / E_0 (docs/codegen.md), E_0
  /// the mean of xi_k^T Kr xi_k over the static responses xi_k = Kr^-1 Br_f e_k f0_k.
  std::optional<double> lambda;
  /// false (default): a case whose H U_1 lacks full column rank r makes generate() throw with the
  /// observability report. true: generate anyway and mark the sensor-set type
  /// `observable = false`, so that the engine's compile-time check fires where it is used.
  bool allow_unobservable = false;
  /// Also emit full/<case>.hpp (all n rows of U_1 and Phi) and full/mesh.hpp.
  bool full_shape = true;
  bool compute_errors = false;  ///< a-posteriori reduction errors (slow; reported in the JSON)
  DefaultNoise noise;
  /// Reduction options; empty: the robot file's `reduction:` block.
  std::optional<RobotReductionOptions> reduction;
  /// Overrides of the reduction route and of the Ritz route's convergence tolerance
  /// (ReductionOptions::ritz_tolerance), applied on top of `reduction` or the robot file's.
  std::optional<ReductionRoute> route;
  std::optional<double> ritz_tolerance;
  MeshOptions mesh;  ///< for generate(robot_file, ...), which meshes the robot file
  ProgressCallback progress;
};

/// A named node whose displacement the generated models report (U1_out, Phi_out rows).
struct OutputNode {
  std::string name;  ///< "imu0.i", "imu0.j", "imu0.k" (plate nodes), "seg3.centre", ...
  int node = -1;     ///< mesh node index
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
};

/// Everything generated for one contact case (all matrices dense, as emitted).
struct GeneratedCase {
  ReducedModel model;
  ReducedDiscreteModel discrete;    ///< A1, Af, Ap (MATH.md §4)
  Eigen::MatrixXd HU1;              ///< 6m x r
  Eigen::MatrixXd static_response;  ///< 6m x q, H K^-1 A_e force_basis: full-order static response at the sensors
  Eigen::MatrixXd HU2;              ///< 6m x extra: truncation term of R_eff (MATH.md §6)
  ObservabilityReport observability;  ///< of the emitted model (after the force basis below)
  /// MATH.md §7: the contact-force components (3) map to the q estimated ones by
  /// f_contact = force_basis f. Identity when every direction reaches the reduced motion; else an
  /// orthonormal basis of the range of Af^T, and the model's Af, Brf, Phi act on f (q < 3).
  Eigen::MatrixXd force_basis;
  Eigen::MatrixXd removed_force_directions;  ///< 3 x (3 - q): the null space of Af, reported
  Eigen::MatrixXd Phi;              ///< n x q, K^-1 A_e force_basis (MATH.md §5)
  Eigen::MatrixXd projection_gain;  ///< q x r, (Phi^T Phi)^-1 Phi^T U_1 (3.5)
  Eigen::MatrixXd U1_out;           ///< 3 outputs x r
  Eigen::MatrixXd Phi_out;          ///< 3 outputs x q
  Eigen::VectorXd force_scale;      ///< f0_k, N (DefaultNoise)
  double lambda = 0.0;              ///< of (3.4)
  Eigen::VectorXd R_diagonal;       ///< default measurement noise, (rates ? 12 : 6) m
  Eigen::VectorXd Qz_diagonal;      ///< 2r
  Eigen::VectorXd Cf_diagonal;      ///< q
  /// ny x ny: the measurement rows' model error (model_error_covariances(), docs/codegen.md)
  Eigen::MatrixXd model_error_R;
  Eigen::MatrixXd static_gain;      ///< r x 6m: (U_1^T H^T R^-1 H U_1 + lambda Kr)^-1 U_1^T H^T R^-1 (3.4)
  Eigen::MatrixXd steady_state_gain;  ///< (2r + q) x ny, empty when the DARE did not settle
  double dare_residual = 0.0;
  double lowest_frequency_hz = 0.0;   ///< of the reduced model (Kr, Mr)
  ReductionErrors errors;             ///< zeros unless GenerateOptions::compute_errors
};

struct GeneratedRobot {
  RobotSpec robot;
  std::string source_name;  ///< file name of the robot file (no directory: output independent of the cwd)
  std::string source_hash;  ///< FNV-1a 64 of the robot file's bytes, "fnv1a64:0123456789abcdef"
  int n = 0;                ///< free dofs
  double length = 0.0;      ///< L of DefaultNoise
  bool rates = true;        ///< gyro-rate rows in the measurement vector
  std::vector<ImuPlate> plates;
  bool placed = false;      ///< plates chosen by place_imus (`sensors: {place: M}`)
  double placement_sigma_min = 0.0;
  std::vector<OutputNode> outputs;
  std::vector<GeneratedCase> cases;
  /// Every pair of cases (indices into `cases`), worst first: how well the sensor set tells them
  /// apart at the default noise's displacement rows (case_separations(), MATH.md §11).
  std::vector<CaseSeparation> separations;
  /// transfer[j][i] = T_ji = (U_j^T M U_j)^-1 U_j^T M U_i (r_j x r_i), MATH.md §8.
  std::vector<std::vector<Eigen::MatrixXd>> transfer;
  Eigen::Matrix3Xd nodes;            ///< mesh node coordinates (for full/mesh.hpp)
  std::vector<int> global_of_free;   ///< free dof i is global dof 3 node + c
  DefaultNoise noise;
};

/// MATH.md §7, applied by generate() to every case after its observability analysis: force
/// directions in the null space of Af never reach the reduced motion. They are reported
/// (removed_force_directions) and removed from the estimated force basis: the case then takes f
/// in the orthonormal basis B = force_basis of the range of Af^T (Af B, Brf B, q = rank Af; the
/// caller multiplies A_e by B before computing Phi), and f_contact = B f. With every direction
/// reaching the motion B = I, so f stays the contact's x, y, z. Throws GenerateError when no
/// direction does. (The reduction keeps every input's static response, so on generate()'s path
/// only a degenerate A_e can lose a direction.)
void restrict_to_observable_forces(GeneratedCase& c, bool rates);

/// The measurement rows' model error of every case (docs/codegen.md, "Model error"; MATH.md §6):
/// the covariance R_model (ny x ny, rows as in include/proprio/sensors.hpp, [rates of every IMU;
/// displacements of every IMU]) of what the case's reduced model misses at the sensors under the
/// force process the generator assumes, plus the IMU front end's gyro bias.
///  - Truncation: E(j) = [H v_j - H U_1 xi'_j; H x_j - H U_1 xi_j - D] (12m x q; 6m rows without
///    rates), the full model's PMI response minus the reduced model's (MATH.md §4) j samples after
///    a unit step of each force component from rest, D = H K^-1 A_e - H U_1 Kr^-1 Brf the static
///    correction (so the displacement rows are those of a model that holds the full static
///    response, the moving-contact estimator's D f; E(j) -> 0). The force is the random walk of
///    MATH.md §4, f_{k+1} = f_k + w_k, w ~ N(0, C_f): a sum of steps, each followed by E, so the
///    stationary covariance of the error is sum_{j=1..J} E(j) C_f E(j)^T. The truncated modes'
///    share (the next Hankel columns U_2 and everything beyond) rings and settles within tens of
///    milliseconds on the built-in robots; J covers `horizon_s` (the rest, the retained modes'
///    slow Galerkin mismatch, is not counted).
///  - The IMU front end: a gyro bias of b rad/s per axis turns each plate's rate rows by
///    [b e_a x p_ij; b e_a x p_jk]: b^2 S S^T per IMU block. The accelerometer's tilt under
///    acceleration and the bias's tilt offset b / k depend on the online attitude filter's gain k
///    and are not included (docs/codegen.md).
/// Pressure inputs are not included (the chambers' pressures are measured inputs). One
/// simulation of the full model with every case's force columns at once (one factor of M1).
/// Needs each case's discrete model, HU1, static_response and Cf_diagonal; throws GenerateError
/// on inconsistent sizes or a non-positive horizon.
std::vector<Eigen::MatrixXd> model_error_covariances(const FemModel& model, const SparseMatrix& H,
                                                     const std::vector<GeneratedCase>& cases,
                                                     const std::vector<ImuPlate>& plates, double gyro_bias, bool rates,
                                                     double horizon_s = 0.25);

/// Run the whole pipeline on a robot file (its bytes are hashed into the banner).
GeneratedRobot generate(const std::filesystem::path& robot_file, const GenerateOptions& options = {});
/// Same on an already loaded robot and its assembled model; `source_bytes` is what is hashed.
GeneratedRobot generate(const RobotSpec& robot, const FemModel& model, std::string_view source_bytes,
                        const GenerateOptions& options = {});

/// The rules of names.hpp on the robot's name and its contact cases' names (the robot-file parser
/// applies them too, with the file and line); throws GenerateError naming the first name refused
/// and why. generate() calls it before any work, emit_headers() before writing any text.
void check_generated_names(const std::string& robot, const std::vector<std::string>& cases);

/// One emitted file, path relative to the output directory (proprio/robots/<robot>/...).
struct EmittedFile {
  std::filesystem::path path;
  std::string text;
};
/// The headers (docs/codegen.md): <robot>.hpp (everything for the loop), info.hpp, one
/// <case>.hpp per contact case (model type and sensor-set type), cases.hpp (case list with the
/// transfer matrices), and with `full_shape` full/mesh.hpp and full/<case>.hpp. Deterministic:
/// the same GeneratedRobot gives the same bytes.
std::vector<EmittedFile> emit_headers(const GeneratedRobot& robot, bool full_shape = true);

/// One estimator the generated estimators library compiles: `proprio::Estimator<case,
/// case_sensors, NoiseFor<...>, strategies::<strategy>>` (`proprio generate --instantiate
/// CASE:STRATEGY`; CASE `*` for every contact case).
struct EstimatorInstance {
  std::string contact_case;
  std::string strategy;  ///< AugmentedKalman, SteadyStateKalman, StaticLeastSquares or MomentumObserver
};
/// "CASE:STRATEGY" -> EstimatorInstance; throws GenerateError naming the text when malformed.
EstimatorInstance parse_estimator_instance(const std::string& text);

/// The explicit-instantiation pair of the estimators asked for (docs/codegen.md, "Estimators
/// library"): proprio/robots/<robot>/estimators.hpp (aliases and `extern template` declarations:
/// a translation unit that includes it compiles none of these estimators) and
/// proprio/robots/<robot>/estimators.cpp (the `template class` definitions, compiled once into
/// the library). Throws GenerateError for an unknown case or strategy, a strategy that cannot
/// run the case (StaticLeastSquares on a case with pressure chambers) or an unobservable sensor
/// set. Empty when `instances` is.
std::vector<EmittedFile> emit_estimators(const GeneratedRobot& robot, const std::vector<EstimatorInstance>& instances);

/// The files under `out_dir`/proprio/robots/<robot>/ that `files` does not hold, relative to
/// `out_dir`, sorted: what an earlier run left (a case since removed, another --instantiate, an
/// interrupted write) or what someone else put there. `proprio generate --check` reports them.
std::vector<std::filesystem::path> unexpected_files(const std::vector<EmittedFile>& files, const std::string& robot,
                                                    const std::filesystem::path& out_dir);

struct WrittenFiles {
  std::vector<std::filesystem::path> written;  ///< as given, under out_dir
  std::vector<std::filesystem::path> removed;  ///< stale generated files of the old folder, relative to out_dir
};
/// Write `files` under `out_dir`. The robot's folder proprio/robots/<robot>/ is written as a whole
/// next to itself and swapped in by one rename, so that a reader sees the old set or the new one,
/// never a mix, and a failed write (a full disk) leaves the old set as it was. What the old folder
/// held that the new set does not is removed and listed; a file there that proprio did not write
/// (no generator banner) is refused by name before anything is written, since it would be lost.
/// A file outside the folder (an absolute --estimators-source) is written to a temporary file
/// with the folder and renamed right after the swap.
WrittenFiles write_files(const std::vector<EmittedFile>& files, const std::string& robot, const std::filesystem::path& out_dir);

/// `proprio generate --json`: robot, source, per case r, observability, gains' status, and the
/// case separations (separations_json()).
std::string generation_report_json(const GeneratedRobot& robot, int indent = 2);

/// A separation below which two cases are confusable: a force of the f0 scale in one case is
/// explained by some force in the other to within one sample's noise (MATH.md §11).
inline constexpr double kConfusableSeparation = 1.0;

/// JSON object text of `proprio place` and `proprio generate --json`'s separations, cases by
/// `case_names`: "confusable_pairs" [{a, b, separation}] (separation < kConfusableSeparation)
/// and "case_separations" (every pair, worst first, with its principal angle).
std::string separations_json(const std::vector<CaseSeparation>& separations, const std::vector<std::string>& case_names);

/// FNV-1a, 64 bit, of a byte string (the source hash of the banner).
std::uint64_t fnv1a64(std::string_view bytes);
/// The source hash of a robot file as the generated headers carry it (info::source_hash):
/// "fnv1a64:" and 16 hex digits of fnv1a64 of the file's bytes. Throws GenerateError if the file
/// cannot be read.
std::string source_hash(const std::filesystem::path& robot_file);

/// Numerical comparison of two generated texts: they must have the same tokens, except that
/// numbers may differ by at most `relative_tolerance` * max(|a|, |b|, `absolute_floor`).
struct TextComparison {
  bool same = true;
  double max_relative_difference = 0.0;
  std::string first_difference;  ///< "line L: 'x' vs 'y'" (empty if same)
};
TextComparison compare_generated(std::string_view a, std::string_view b, double relative_tolerance,
                                 double absolute_floor);

}  // namespace proprio::codegen
