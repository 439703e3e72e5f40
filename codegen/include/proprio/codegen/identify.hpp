#pragma once
// Material identification from motion-capture markers (thesis chapter 5, MATH.md §10): the
// robot's E, nu, rho and Rayleigh alpha, beta fitted so that the model's marker trajectories
// T_m S_m x(t) under the recorded inputs match the measured ones, with Ceres Solver (bounds, a
// robust loss), the Fisher information J^T J for intervals and identifiability. Offline:
// allocates, throws Error / RecordingError / ModelError with names. Usage: docs/identify.md.
#include <Eigen/Core>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "proprio/codegen/fem.hpp"
#include "proprio/codegen/recordings.hpp"
#include "proprio/codegen/registration.hpp"
#include "proprio/codegen/robot.hpp"

namespace proprio::codegen {

/// One recording to identify from: markers in the camera's frame (frame `registration.frame` with
/// the robot at rest), their nominal sites in the model's frame, and the known inputs that drive
/// the model: the log's chamber pressures and, when given, a force sensor pressing one contact case.
struct IdentificationRecord {
  MarkerRecord markers;
  std::vector<MarkerSite> sites;
  SensorLog inputs;               ///< its `<chamber>.p` columns are used (a missing sample: interpolated)
  std::optional<ForceLog> force;  ///< N, in the model's frame, on contact case `force_case`
  std::string force_case;
  /// A separate rest record (`--rest FILE`): markers of the robot at rest with no inputs, in the
  /// same camera. The registration is then on its mean frame (rest_frame()) and `markers` may
  /// start deformed; without it, on frame `registration.frame` of `markers`.
  std::optional<MarkerRecord> rest;
};

/// static: E, nu, rho (rho only through gravity) with the quasi-static model
///   x(t) = K(E, nu)^-1 (B_u u(t) + rho G_1 g), for a slow record (the thesis's pressure ramp, 5.5);
/// dynamic: E, rho, alpha, beta with the dynamic model (nu from the robot file or the static
/// stage): the PMI scheme (MATH.md §2) on the lowest modes plus the static response of the others,
/// for a random-actuation record (5.6); both: static, then dynamic from its result on one record.
enum class IdentifyStage { static_only, dynamic_only, both };
IdentifyStage parse_identify_stage(const std::string& text);  ///< static | dynamic | both

struct IdentifyOptions {
  IdentifyStage stage = IdentifyStage::both;
  /// Parameters held at a value, by the robot file's name (identified_parameter_names()).
  std::map<std::string, double> fixed;
  /// A parameter whose standard deviation from (J^T J)^-1 exceeds this fraction of its value is
  /// not identifiable from the record: held at its prior and reported so (MATH.md §10 notes).
  double identifiable_fraction = 0.1;
  /// Standard deviation of a marker coordinate (m); 0: estimated from the fit's residuals.
  double marker_noise = 0.0;
  /// Huber loss threshold in units of the marker noise: a swapped or misplaced marker's residuals
  /// weigh linearly, not quadratically.
  double robust_threshold = 3.0;
  /// The last fraction of the frames is left out of the fit and reported as holdout_marker_rms_m.
  double holdout_fraction = 0.2;
  int modes = 12;           ///< dynamic stage: modes integrated; the others enter statically
  int max_iterations = 100; ///< Ceres iterations per fit
  RegistrationOptions registration;
};

/// The names of the identified parameters, as in the robot file and report.json: youngs_modulus,
/// poisson_ratio, density, rayleigh_mass, rayleigh_stiffness.
const std::vector<std::string>& identified_parameter_names();

struct IdentifiedParameter {
  std::string name;
  double value = 0.0;  ///< the estimate, or the prior when not identifiable or fixed
  double prior = 0.0;  ///< the robot file's value (the fit's start)
  /// 95 % interval from the Fisher information, allowing for the parameters held because the record
  /// does not inform them (a held nu: also spanning the fits at both ends of its range; a held
  /// Rayleigh coefficient: its range given the first mode's damping; docs/identify.md); NaN if not estimated.
  double ci95_lo = 0.0, ci95_hi = 0.0;
  /// Standard deviation / value (of ln value for E and rho) from the Fisher information; for a
  /// parameter found not identifiable, the one that made it so; NaN if no stage estimated it.
  double relative_std = 0.0;
  bool identifiable = false;
  bool fixed = false;        ///< held by the caller (--fix)
  std::string stage;         ///< the stage that estimated it or found it not identifiable; "" if none tried
};

/// One natural mode of the identified model: omega_i = sqrt(E lambda_i / rho), and its Rayleigh
/// damping ratio zeta_i = alpha / (2 omega_i) + beta omega_i / 2 (MATH.md §10 notes).
struct ModalDamping {
  double frequency_hz = 0.0;
  double damping_ratio = 0.0;
};

struct IdentificationResult {
  Material material;                          ///< the robot's material with the estimates in it
  std::vector<IdentifiedParameter> parameters;  ///< in identified_parameter_names() order
  Registration registration;                  ///< the rest frame's camera-to-model fit (before the joint fit)
  RigidTransform camera_to_model;             ///< refined with the material in the last fit
  double marker_noise_m = 0.0;                ///< given, or estimated from the residuals
  double marker_rms_m = 0.0;                  ///< RMS marker position error over the fitted frames
  double holdout_marker_rms_m = 0.0;          ///< the same over the held-out frames (NaN if none)
  double registration_rms_m = 0.0;
  double time_s = 0.0;
  std::vector<ModalDamping> modal_damping;    ///< the lowest modes (up to 4) of the identified model
  std::vector<std::string> outlier_markers;   ///< down-weighted by the robust loss in the last fit
  std::vector<double> frame_t, frame_rms_m;   ///< per frame, the RMS marker error (the residual plot)
  std::vector<bool> frame_fitted;             ///< false for the held-out frames
  int iterations = 0;                         ///< Ceres iterations over all fits
};

/// Identify `robot`'s material (the prior, and the model assembled from it, `model`) from `record`.
/// Throws RecordingError naming the file and what is wrong (a marker without a site, inputs that
/// do not cover the markers' times, a force log without a contact case, fewer than 3 markers seen
/// in the rest frame), Error for an unknown
/// parameter name or a fixed value out of range.
IdentificationResult identify(const RobotSpec& robot, const FemModel& model, const IdentificationRecord& record,
                              const IdentifyOptions& options = {});

/// report.json (docs/identify.md): parameters {name: {value, ci95, identifiable, ...}},
/// marker_rms_m, holdout_marker_rms_m, registration_rms_m, time_s, ...
nlohmann::json identification_report(const IdentificationResult& result);

/// The robot file `robot_file` with its `material` block replaced by `material` (other keys as they
/// are, relative paths made absolute so that the copy works from another folder), written to `out`.
void write_identified_robot(const std::filesystem::path& robot_file, const Material& material,
                            const std::filesystem::path& out);

}  // namespace proprio::codegen
