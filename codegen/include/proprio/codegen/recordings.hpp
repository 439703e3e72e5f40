#pragma once
// Recordings of a robot, real or simulated (thesis chapter 5): the sensor log, the motion-capture
// markers and the force sensor's log that the replay and the identification read. Offline: the
// readers allocate and throw RecordingError, whose message names the file, the line and the
// column (docs/recordings.md).
#include <Eigen/Core>
#include <filesystem>
#include <iosfwd>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "proprio/codegen/error.hpp"
#include "proprio/codegen/robot.hpp"

namespace proprio::codegen {

/// A recording that cannot be read: unreadable, a missing or unknown column, a cell that is not a
/// number, time not increasing.
class RecordingError : public Error {
 public:
  using Error::Error;
};

/// A CSV file of numbers under one header row of column names (comma-separated, no quoting; blanks
/// around a cell ignored; CRLF or LF line ends). An empty cell or `nan` (any case) is NaN: a missing
/// sample. Any other cell must be a finite decimal number.
struct CsvTable {
  std::string source;                        ///< the file's name, for messages
  std::vector<std::string> columns;          ///< header, in file order, each name once
  std::vector<std::vector<double>> values;   ///< values[column][row]
  std::vector<int> lines;                    ///< lines[row]: the row's line in the file (1-based)

  std::size_t rows() const { return lines.size(); }
  /// Index of the column named `name`, or -1.
  int find(std::string_view name) const;
};

/// Parse a CSV table from `in`; `source` names it in messages. Throws RecordingError naming the
/// line and column of the first problem (no header, a repeated or empty column name, a row with
/// another number of cells, a cell that is not a number or not finite).
CsvTable parse_csv_table(std::istream& in, const std::string& source);
/// parse_csv_table() of a file; also throws when the file cannot be opened.
CsvTable read_csv_table(const std::filesystem::path& file);

/// A sensor log (docs/recordings.md): sample k at time t[k] (s, strictly increasing); per IMU of
/// the robot file, in its order, the accelerometer (m/s^2) and gyroscope (rad/s) in the IMU's body
/// frame; per chamber, its pressure (Pa). NaN marks a missing sample (the estimator masks it).
struct SensorLog {
  std::vector<std::string> imus, chambers;  ///< the robot file's names, in its order
  std::vector<double> t;
  Eigen::MatrixXd accel;     ///< (3 imus) x samples: rows 3i..3i+2 are IMU i's ax, ay, az
  Eigen::MatrixXd gyro;      ///< (3 imus) x samples: gx, gy, gz
  Eigen::MatrixXd pressure;  ///< chambers x samples

  std::size_t samples() const { return t.size(); }
};

/// The log's columns for `robot`, in the order write_sensor_log() writes them: `t`, then per IMU
/// `<imu>.ax, .ay, .az, .gx, .gy, .gz`, then per chamber `<chamber>.p`.
std::vector<std::string> sensor_log_columns(const RobotSpec& robot);

/// The sensor log of `robot` in a CSV table. Columns may come in any order; every column of
/// sensor_log_columns() must be present, and no other. Throws RecordingError naming the file and,
/// where there is one, the line and column: a missing column (with the IMU or chamber it belongs
/// to), a column naming no IMU or chamber of the robot, a missing or non-increasing time.
SensorLog sensor_log_from_table(const CsvTable& table, const RobotSpec& robot);
/// sensor_log_from_table() of read_csv_table(file).
SensorLog read_sensor_log(const std::filesystem::path& file, const RobotSpec& robot);

/// One sample of a sensor log, read as it arrives (SensorLogReader).
struct SensorSample {
  double t = 0.0;
  Eigen::VectorXd accel, gyro;  ///< 3 imus each: IMU i's x, y, z at 3i..3i+2 (NaN: missing)
  Eigen::VectorXd pressure;     ///< chambers
  int line = 0;                 ///< the sample's line in the text (1-based)
};

/// A sensor log read one row at a time, for a robot streaming its samples (`proprio estimate --log
/// -`): the header is checked on construction as sensor_log_from_table() checks it, each row as it
/// is read, with the same cell rules and the same messages (times must increase strictly).
class SensorLogReader {
 public:
  /// Reads the header row from `in`; `source` names the text in messages. Throws RecordingError.
  SensorLogReader(std::istream& in, const std::string& source, const RobotSpec& robot);
  ~SensorLogReader();
  SensorLogReader(const SensorLogReader&) = delete;
  SensorLogReader& operator=(const SensorLogReader&) = delete;
  /// The next sample; false at the end of the text. Throws RecordingError on a bad row.
  bool next(SensorSample& sample);
  const std::vector<std::string>& imus() const { return imus_; }
  const std::vector<std::string>& chambers() const { return chambers_; }

 private:
  struct Rows;
  std::unique_ptr<Rows> rows_;
  std::vector<std::string> imus_, chambers_;
  std::vector<int> index_;  ///< per column of sensor_log_columns(), its column in the text
  std::vector<double> row_;
  double last_t_ = 0.0;
  int last_line_ = 0;
};

/// Write `log` as CSV with the columns of sensor_log_columns() (numbers exact to the bit, NaN as an
/// empty cell), so that read_sensor_log() gives it back. Throws RecordingError when the file
/// cannot be written or the log's sizes disagree.
void write_sensor_log(const std::filesystem::path& file, const SensorLog& log);

/// Marker trajectories from motion capture (docs/recordings.md): frame k at time t[k] (s,
/// strictly increasing), each marker's position in the camera's frame in metres; NaN where the
/// camera did not see a marker.
struct MarkerRecord {
  std::vector<std::string> markers;  ///< in file order
  std::vector<double> t;
  Eigen::MatrixXd positions;         ///< (3 markers) x frames: rows 3j..3j+2 are marker j's x, y, z

  std::size_t frames() const { return t.size(); }
};

/// A record of the robot at rest (`--rest FILE`) reduced to the one reading it stands for: the mean
/// of each 3-row block of `columns` (3k x samples: an IMU's accelerometer, a marker's position)
/// over the samples where that block is finite (a missing cell leaves the sample out); NaN for a
/// block finite in no sample. The sensor log's for ImuLogFrontEnd::set_rest(), the markers' for
/// rest_frame() (registration.hpp).
Eigen::VectorXd rest_mean(const Eigen::MatrixXd& columns);

/// Markers from a TRC file (tab-separated, `PathFileType` first, `Units` mm or m) or a CSV table
/// (`t, <marker>.x, .y, .z`, metres), told apart by the first cell. Throws RecordingError naming
/// the file, line and column: a header key missing or malformed, a wrong units keyword, a marker
/// without its three columns, a cell that is not a number, time not increasing.
MarkerRecord read_markers(const std::filesystem::path& file);
/// read_markers() of a TRC text; `source` names it in messages.
MarkerRecord parse_markers_trc(std::istream& in, const std::string& source);
/// read_markers() of a CSV table.
MarkerRecord markers_from_table(const CsvTable& table);
/// Write `record` as a TRC file in millimetres (the `.trc` extension) or as CSV in metres (any
/// other), numbers exact, NaN as an empty cell. Throws RecordingError on sizes that disagree or a
/// file that cannot be written.
void write_markers(const std::filesystem::path& file, const MarkerRecord& record);

/// A force sensor's log (docs/recordings.md): t (s, strictly increasing), fx, fy, fz (N, in the
/// robot's frame); NaN marks a missing sample. Optionally the contact case it presses per sample.
struct ForceLog {
  static constexpr int no_case = -1;       ///< `case` -1: no contact
  static constexpr int unnamed_case = -2;  ///< `case` missing in that sample
  std::vector<double> t;
  Eigen::Matrix3Xd force;
  /// Per sample, the contact case pressed: an index into the robot file's contacts, no_case or
  /// unnamed_case. Empty without a `case` column.
  std::vector<int> contact_case;

  std::size_t samples() const { return t.size(); }
};

/// The force log of a CSV table with the columns t, fx, fy, fz and optionally `case` (any order, no
/// other; `case` a whole number >= -1 or empty). Throws RecordingError as sensor_log_from_table()
/// does, and for a `case` cell that is not a whole number >= -1.
ForceLog force_log_from_table(const CsvTable& table);
/// force_log_from_table() of read_csv_table(file).
ForceLog read_force_log(const std::filesystem::path& file);
/// Write `log` as CSV (t, fx, fy, fz, and `case` when log.contact_case is not empty), numbers
/// exact, NaN (and unnamed_case) as an empty cell.
void write_force_log(const std::filesystem::path& file, const ForceLog& log);

/// The rule for a missing sample of a recorded input (a chamber's pressure, a force component),
/// for a record read whole (`identify`, `estimate --log FILE`): linear in time between the nearest
/// samples seen, the first seen before it and the last seen after it. `t`: the samples' times.
/// Throws RecordingError naming `what` when no sample of v is seen.
void fill_missing_samples(const std::vector<double>& t, Eigen::Ref<Eigen::RowVectorXd, 0, Eigen::InnerStride<>> v,
                          const std::string& what);

}  // namespace proprio::codegen
