#pragma once
// Replay (thesis §5.3, docs/replay.md): a recorded sensor log run sample by sample
// through the online raw-IMU helper (include/proprio/imu.hpp) and the run-time-sized estimator
// (include/proprio/dynamic.hpp) of one contact case, built from the generator's own numbers
// (runtime_model.hpp), then checked against motion-capture markers and a force sensor's log.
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
  Eigen::Vector3d force = Eigen::Vector3d::Zero();  ///< contact force x, y, z (force_basis() f, MATH.md §7), N
  /// normalized innovation squared of the update (AugmentedKalman); StaticLeastSquares: the
  /// whitened residual |(I - W W^+) L^-1 y_d|^2 of the quasi-static hypothesis, its analogue
  double nis = 0.0;
  Status status = Status::ok;
};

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
             ImuFilterOptions filter = ImuFilterOptions{});
  ~CaseReplay();
  CaseReplay(const CaseReplay&) = delete;
  CaseReplay& operator=(const CaseReplay&) = delete;

  /// One sample: raw IMU (3 imus each) and pressures (chambers). A missing pressure (NaN) holds
  /// the chamber's last pressure (0 before any), since the model needs every input.
  const ReplayStep& step(double t, const Eigen::Ref<const Eigen::VectorXd>& accel, const Eigen::Ref<const Eigen::VectorXd>& gyro,
                         const Eigen::Ref<const Eigen::VectorXd>& pressure);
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

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string name_;
  std::size_t index_ = 0;
};

/// `proprio estimate`'s inputs (docs/replay.md).
struct ReplayRequest {
  std::filesystem::path log;
  std::string contact_case;  ///< empty: the robot's only case (refused when it has several)
  ReplayStrategy strategy = ReplayStrategy::automatic;
  bool moving = false;       ///< the moving contact: refused (its estimator has compile-time sizes only)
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
  std::vector<std::filesystem::path> files;  ///< written
  std::vector<std::string> warnings;         ///< what could not be written (the plot without gnuplot), the numbers standing
};

/// The contact case a request runs: `contact_case`, or the robot's only case. Checks the request
/// before any work: throws Error for --markers without --marker-sites (or the reverse), --moving
/// (refused: docs/replay.md), an unknown case (naming the robot's cases) or no case given for a
/// robot with several.
std::string replay_case(const RobotSpec& robot, const ReplayRequest& request);

/// The header of estimates.csv: t, case, fx, fy, fz, xi0 .. xi<r-1>, nis, status.
std::string estimates_header(const CaseReplay& replay);
/// One row of estimates.csv (numbers exact to the bit; the status by name, status.hpp).
std::string estimates_row(const CaseReplay& replay, const ReplayStep& step);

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
