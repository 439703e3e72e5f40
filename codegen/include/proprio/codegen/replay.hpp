#pragma once
// Replay (thesis §5.3, docs/replay.md): a recorded sensor log run sample by sample
// through the online raw-IMU helper (include/proprio/imu.hpp) and a run-time-sized estimator built
// from the generator's own numbers (runtime_model.hpp): one contact case's (include/proprio/dynamic.hpp)
// or the moving contact's (DynamicMovingContactEstimator, include/proprio/moving_contact.hpp), then
// checked against motion-capture markers and a force sensor's log.
// Offline: allocates and throws (RecordingError for a bad record, Error for a bad request).
#include <Eigen/Core>
#include <filesystem>
#include <iosfwd>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "proprio/codegen/emit.hpp"
#include "proprio/codegen/fem.hpp"
#include "proprio/codegen/recordings.hpp"
#include "proprio/codegen/sensors.hpp"
#include "proprio/imu.hpp"
#include "proprio/moving_contact.hpp"
#include "proprio/sensors.hpp"
#include "proprio/status.hpp"

namespace proprio::codegen {

/// A sensor log's raw IMU samples to the measurement vector y of MATH.md (3.12) and the IMU mask,
/// one proprio::ImuPlateTracker per IMU (the relative measurements of (4.2), imu.hpp). Each IMU's
/// rest orientation is the tilt of its first complete sample's accelerometer, heading 0
/// (unobservable; the convention of the synthesized mounting): the log must start with the robot
/// at rest, unless set_rest() gives the rest orientations from a record at rest. An IMU with any
/// missing (NaN) channel in a sample is masked for that sample, never fed to the filter as a
/// number; its attitude filter then integrates over the time since its last complete sample.
/// Before its first complete sample it is masked.
class ImuLogFrontEnd {
 public:
  /// `plates`: the generated robot's IMU plates (GeneratedRobot::plates), in the log's IMU order.
  ImuLogFrontEnd(const std::vector<ImuPlate>& plates, bool rates, ImuFilterOptions filter = ImuFilterOptions{});
  /// One sample at time t: accel, gyro of size 3 imus (body frame). Returns y; mask() tells the
  /// IMUs left out.
  const Eigen::VectorXd& measure(double t, const Eigen::Ref<const Eigen::VectorXd>& accel,
                                 const Eigen::Ref<const Eigen::VectorXd>& gyro);
  ImuMask mask() const { return mask_; }
  int imus() const { return static_cast<int>(trackers_.size()); }
  /// The rest orientations from `rest`, a sensor log of the robot at rest (`--rest FILE`): each
  /// IMU's tilt from its mean accelerometer reading (rest_mean()), heading 0. The
  /// replayed log may then start deformed: each attitude filter starts at the tilt of its IMU's
  /// first complete sample, and the measurements stay relative to rest (ImuPlateTracker's
  /// two-orientation init). Before the first sample only; throws RecordingError naming an IMU
  /// without an accelerometer sample in `rest`.
  void set_rest(const SensorLog& rest, const std::string& source);

 private:
  std::vector<proprio::ImuPlate> plates_;
  std::vector<ImuPlateTracker> trackers_;
  std::vector<double> last_t_;  ///< per IMU, the time of its last complete sample (NaN: none yet)
  std::vector<Eigen::Quaterniond> rest_;  ///< set_rest()'s, empty without
  std::vector<ImuMeasurement> measurements_;
  ImuFilterOptions filter_;
  MeasurementLayout layout_;
  Eigen::VectorXd y_;
  ImuMask mask_{};
};

/// What one replay step reports (a row of estimates.csv).
struct ReplayStep {
  double t = 0.0;
  std::size_t contact_case = 0;  ///< the (active) contact case, an index into the robot file's cases
  Eigen::Vector3d force = Eigen::Vector3d::Zero();  ///< contact force x, y, z (force_basis() f, MATH.md §7), N
  /// normalized innovation squared of the update (AugmentedKalman); StaticLeastSquares: the
  /// whitened residual |(I - W W^+) L^-1 y_d|^2 of the quasi-static hypothesis, its analogue
  double nis = 0.0;
  Status status = Status::ok;
};

/// What the replay's noise adds to the generator's default (runtime_default_noise(), docs/replay.md
/// "Noise"): the terms the demo's PneuNet filter adds.
struct ReplayNoiseOptions {
  /// R += the case's model_error_R() (docs/codegen.md, "Model error"; Noise::add_model_error()).
  bool model_error = false;
  /// sigma (Pa) of the pressure readings' white noise: Q_z += sigma^2 Ap Ap^T (the prediction is fed
  /// the read pressures, so its error gains Ap e_k; docs/demo.md, "PneuNet"). 0: none.
  double pressure_noise_pa = 0.0;
  /// sigma (rad) of each IMU's heading drift: R's displacement block of every IMU +=
  /// heading_drift_covariance() (include/proprio/imu.hpp; gravity the robot file's, world -z
  /// without the key). The heading is the gyro's integral alone, so a gyro bias turns it without
  /// bound; with the term an estimator does not read that rotation as shape. 0: none.
  double heading_drift_rad = 0.0;
};

/// The pressures applied over the interval before each sample, for a log read whole (MATH.md §4:
/// Z_k = A1 Z_{k-1} + Af f_{k-1} + Ap p_{k-1}): column k is row k-1's pressures, column 0 zero (the
/// log starts at rest). A missing cell is first filled by fill_missing_samples() (recordings.hpp),
/// the rule `identify` applies to its inputs. chambers x samples.
Eigen::MatrixXd applied_pressures(const SensorLog& log);
/// The online strategy a replay runs (include/proprio/strategies/), spelt as `proprio generate
/// --instantiate` spells it.
enum class ReplayStrategy {
  automatic,           ///< StaticLeastSquares without chambers, AugmentedKalman with (docs/replay.md)
  AugmentedKalman,     ///< default options
  StaticLeastSquares,  ///< lambda of the generated sensor set, the quasi-static residual as NIS
};
/// "AugmentedKalman" or "StaticLeastSquares"; throws Error naming the text and the choices.
ReplayStrategy parse_replay_strategy(const std::string& text);

/// The estimator of one contact case over a sensor log, sample by sample, with the generator's
/// default noise (runtime_default_noise()). The strategy by default (docs/replay.md, "Strategy"):
/// StaticLeastSquares (3.4)-(3.5) for a case without chambers, as the demo's bar study: its
/// estimate is the one sample's, so a force direction the IMUs barely see (the axial force on a
/// slender body) stays where the prior puts it instead of drifting as a random walk would;
/// AugmentedKalman for a case with chambers, which StaticLeastSquares cannot take.
class CaseReplay {
 public:
  /// Throws Error naming the case and the robot's cases when `contact_case` is not one of them, for
  /// StaticLeastSquares on a case with chambers, and when the estimator refuses the generated
  /// matrices (its status). The attitude filters' world up is -gravity of the robot file when it
  /// has the key (filter.up otherwise).
  CaseReplay(const GeneratedRobot& robot, const std::string& contact_case, ReplayStrategy strategy = ReplayStrategy::automatic,
             ImuFilterOptions filter = ImuFilterOptions{}, ReplayNoiseOptions noise = ReplayNoiseOptions{});
  ~CaseReplay();
  CaseReplay(const CaseReplay&) = delete;
  CaseReplay& operator=(const CaseReplay&) = delete;

  /// One sample: raw IMU (3 imus each) and `applied`, the pressures applied over the interval
  /// since the previous sample (chambers): the previous row's, applied_pressures(). A stream,
  /// which cannot see the next row, passes the previous row's as read: a missing one (NaN) then
  /// holds the last pressure applied (0 before any).
  const ReplayStep& step(double t, const Eigen::Ref<const Eigen::VectorXd>& accel, const Eigen::Ref<const Eigen::VectorXd>& gyro,
                         const Eigen::Ref<const Eigen::VectorXd>& applied);
  /// ImuLogFrontEnd::set_rest(), before the first step.
  void set_rest(const SensorLog& rest, const std::string& source);
  /// The reduced state xi (r) after the last step.
  Eigen::VectorXd xi() const;
  const std::string& case_name() const { return name_; }
  ReplayStrategy strategy() const;
  std::size_t case_index() const { return index_; }
  int r() const;
  /// U_1 (n x r) of the case, for the full shape x = U_1 xi.
  const Eigen::MatrixXd& U1() const;
  /// The shape's basis and coordinates, x = shape_basis() shape_coordinates(): U_1 and xi.
  const Eigen::MatrixXd& shape_basis() const { return U1(); }
  Eigen::VectorXd shape_coordinates() const { return xi(); }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string name_;
  std::size_t index_ = 0;
};

/// The moving-contact options a replay runs (docs/replay.md, "Moving contact"): the detector's
/// defaults (MovingContactOptions), the force scale s of the contact forces expected
/// (challenger_force_sigma = 0.3 s, initial_force_variance = s^2, as the demo sets them from its
/// forces), `initial_case` the robot file's first case. `force_scale_n` <= 0: the generator's
/// force scale, the mean over the cases of their smallest f0_k (the force that moves the farthest
/// node by 5 % of the robot's length, docs/codegen.md "Default noise").
MovingContactOptions replay_moving_options(const GeneratedRobot& robot, double force_scale_n = 0.0);

/// The moving contact over every contact case of the robot (DynamicMovingContactEstimator,
/// include/proprio/moving_contact.hpp) over a sensor log, sample by sample, with each case's
/// generator's default noise (and `noise`'s terms).
class MovingReplay {
 public:
  /// Throws Error for a robot with fewer than two cases, with chambers (the moving-contact
  /// estimator does not carry their response across a move), placed IMUs (CaseReplay), or when the
  /// estimator refuses the generated matrices or the options (its status).
  MovingReplay(const GeneratedRobot& robot, const MovingContactOptions& options, ImuFilterOptions filter = ImuFilterOptions{},
               ReplayNoiseOptions noise = ReplayNoiseOptions{});
  ~MovingReplay();
  MovingReplay(const MovingReplay&) = delete;
  MovingReplay& operator=(const MovingReplay&) = delete;

  /// One sample: raw IMU (3 imus each); `applied`: empty (no chambers).
  const ReplayStep& step(double t, const Eigen::Ref<const Eigen::VectorXd>& accel, const Eigen::Ref<const Eigen::VectorXd>& gyro,
                         const Eigen::Ref<const Eigen::VectorXd>& applied);
  /// ImuLogFrontEnd::set_rest(), before the first step.
  void set_rest(const SensorLog& rest, const std::string& source);
  /// The active contact case's name after the last step.
  const std::string& case_name() const;
  std::uint64_t switches() const;
  /// The estimated shape x = shape_basis() shape_coordinates(): [U_1,0 .. U_1,N-1] and every case's
  /// share of the superposition (MovingContactCore::case_shape()), stacked.
  const Eigen::MatrixXd& shape_basis() const;
  Eigen::VectorXd shape_coordinates() const;
  const std::vector<std::string>& case_names() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// `proprio estimate`'s inputs (docs/replay.md).
struct ReplayRequest {
  std::filesystem::path log;
  std::string contact_case;  ///< empty: the robot's only case (refused when it has several)
  ReplayStrategy strategy = ReplayStrategy::automatic;
  bool moving = false;       ///< the moving contact over every case (MovingReplay) instead of one case
  double force_scale_n = 0.0;  ///< --moving: replay_moving_options()'s force scale (<= 0: the generator's)
  ReplayNoiseOptions noise;
  std::filesystem::path markers, marker_sites;  ///< both or neither
  std::filesystem::path force_log;
  std::filesystem::path rest;  ///< a sensor log at rest, for a log that starts deformed (ImuLogFrontEnd::set_rest())
  double tilt_gain = ImuFilterOptions{}.tilt_gain;  ///< 1/s, the attitude filters' accelerometer correction (imu.hpp)
  long vtu_frames = 50;      ///< about this many shapes in the VTU series (0: none)
};

/// What a replay measured (report.json, docs/replay.md).
struct ReplaySummary {
  std::string contact_case;
  std::string strategy;
  std::size_t samples = 0;
  double duration_s = 0.0;       ///< t of the last sample minus t of the first
  double step_time_s = 0.0;      ///< wall time in CaseReplay::step (raw IMU and estimator; no file I/O)
  double realtime_factor = 0.0;  ///< duration_s / step_time_s
  double nis_mean = 0.0;         ///< over the samples with an update (status ok)
  std::size_t updates = 0;       ///< samples with status ok
  std::optional<double> registration_rms_m;  ///< with markers: the rigid fit's residual (register_markers())
  std::optional<double> marker_rms_m;        ///< with markers: estimated against measured, all markers and frames seen
  std::optional<double> force_rms_error_n;   ///< with a force log: sqrt(mean |f_true - f_est|^2)
  std::optional<double> force_rel_rms_error; ///< force_rms_error_n / sqrt(mean |f_true|^2)
  std::optional<Eigen::Vector3d> force_axis_rms_error_n;  ///< per component x, y, z
  std::optional<Eigen::Vector3d> force_axis_rms_n;        ///< the true force's RMS per component
  std::optional<std::uint64_t> switches;        ///< --moving: the detector's moves
  /// --moving, with a force log that names the pressed case (its `case` column): the share of its
  /// samples with a case named whose active case is that one
  std::optional<double> case_accuracy;
  std::size_t case_samples = 0;                 ///< the samples case_accuracy counts
  std::vector<std::filesystem::path> files;  ///< written
  std::vector<std::string> warnings;         ///< what could not be written (the plot without gnuplot), the numbers standing
};

/// The contact case a request runs: `contact_case`, or the robot's only case; "moving" with
/// --moving. Checks the request before any work: throws Error for --markers without --marker-sites
/// (or the reverse), --moving with --case or --strategy, an unknown case (naming the robot's cases)
/// or no case given for a robot with several.
std::string replay_case(const RobotSpec& robot, const ReplayRequest& request);

/// The header of estimates.csv: t, case, fx, fy, fz, xi0 .. xi<r-1>, nis, status (the moving
/// contact: no xi, whose cases' coordinates differ).
std::string estimates_header(const CaseReplay& replay);
std::string estimates_header(const MovingReplay& replay);
/// One row of estimates.csv (numbers exact to the bit; the status by name, status.hpp).
std::string estimates_row(const CaseReplay& replay, const ReplayStep& step);
std::string estimates_row(const MovingReplay& replay, const ReplayStep& step);

/// `proprio estimate ROBOT --log FILE --out DIR`: reads the log (and the markers, marker sites and
/// force log when given; RecordingError naming file, line and column), replays it, writes
/// DIR/estimates.csv, with markers DIR/markers_estimated.csv (model frame; TRC when
/// `request.markers` is one), DIR/replay.png (the estimated force against the force sensor's, the
/// markers' error per frame; plot.hpp, a warning in the summary without gnuplot), DIR/shapes.pvd
/// with DIR/shapes/ (the estimated shape U_1 xi on the mesh), DIR/report.json. `model` is the one
/// `robot` was generated from.
ReplaySummary replay_to_directory(const GeneratedRobot& robot, const FemModel& model, const ReplayRequest& request,
                                  const std::filesystem::path& dir);

/// `--log -`: the sensor log read from `in` one row at a time (SensorLogReader), one line of
/// estimates.csv written to `out` and flushed per line read (the header for the header).
/// `request`'s case, strategy and rest record are used (its log, markers and force log are not).
ReplaySummary replay_stream(const GeneratedRobot& robot, const ReplayRequest& request, std::istream& in,
                            const std::string& source, std::ostream& out);

/// report.json's text.
std::string replay_report_json(const ReplaySummary& summary, int indent = 2);

}  // namespace proprio::codegen
