// The sensor log (recordings.hpp, docs/recordings.md): columns for a robot, read and write.
#include <sstream>

#include "proprio/codegen/recordings.hpp"
#include "recordings/cells.hpp"

namespace proprio::codegen {
namespace {

constexpr const char* kImuChannels[6] = {"ax", "ay", "az", "gx", "gy", "gz"};

std::vector<std::string> columns_for(const std::vector<std::string>& imus, const std::vector<std::string>& chambers) {
  std::vector<std::string> cols{"t"};
  for (const std::string& imu : imus)
    for (const char* ch : kImuChannels) cols.push_back(imu + "." + ch);
  for (const std::string& c : chambers) cols.push_back(c + ".p");
  return cols;
}

std::string name_list(const std::vector<std::string>& names) {
  if (names.empty()) return "none";
  std::string s;
  for (const std::string& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}

std::vector<std::string> imu_names(const RobotSpec& robot) {
  std::vector<std::string> out;
  for (const ImuSpec& i : robot.sensors.imus) out.push_back(i.name);
  return out;
}

std::vector<std::string> chamber_names(const RobotSpec& robot) {
  std::vector<std::string> out;
  for (const ChamberSpec& c : robot.actuation) out.push_back(c.name);
  return out;
}

bool contains(const std::vector<std::string>& v, std::string_view s) { return recordings::index_of(v, s) >= 0; }

// Per column of sensor_log_columns(), its index among `columns` (the text's header); throws naming
// a column the robot gives no log, or a column of the robot that is missing.
std::vector<int> column_index(const std::vector<std::string>& columns, const std::string& source, const RobotSpec& robot,
                              const std::vector<std::string>& imus, const std::vector<std::string>& chambers) {
  const std::vector<std::string> expected = columns_for(imus, chambers);
  // Every column of the file must be one the robot gives a log: an unknown one is refused by name
  // (a misspelt IMU would otherwise read as that IMU missing throughout).
  for (std::size_t c = 0; c < columns.size(); ++c) {
    const std::string& name = columns[c];
    if (contains(expected, name)) continue;
    std::ostringstream s;
    s << source << ": line 1, column " << c + 1 << ": `" << name << "` is not a column of robot `" << robot.name
      << "`'s sensor log: ";
    const std::size_t dot = name.rfind('.');
    const std::string owner = dot == std::string::npos ? name : name.substr(0, dot);
    const std::string channel = dot == std::string::npos ? "" : name.substr(dot + 1);
    if (dot == std::string::npos)
      s << "expected t, <imu>.ax/.ay/.az/.gx/.gy/.gz or <chamber>.p";
    else if (contains(imus, owner))
      s << "IMU `" << owner << "` has the channels ax, ay, az, gx, gy, gz";
    else if (contains(chambers, owner))
      s << "chamber `" << owner << "` has the channel p";
    else
      s << "`" << owner << "` names no IMU (" << name_list(imus) << ") and no chamber (" << name_list(chambers) << ")";
    throw RecordingError(s.str());
  }
  std::vector<int> index(expected.size());
  for (std::size_t e = 0; e < expected.size(); ++e) {
    index[e] = recordings::index_of(columns, expected[e]);
    if (index[e] >= 0) continue;
    std::string whose = "the time";
    if (e > 0 && e <= 6 * imus.size()) whose = "IMU `" + imus[(e - 1) / 6] + "`";
    else if (e > 0) whose = "chamber `" + chambers[e - 1 - 6 * imus.size()] + "`";
    throw RecordingError(source + ": no column `" + expected[e] + "` (" + whose + " of robot `" + robot.name + "`)");
  }
  return index;
}

}  // namespace

std::vector<std::string> sensor_log_columns(const RobotSpec& robot) { return columns_for(imu_names(robot), chamber_names(robot)); }

SensorLog sensor_log_from_table(const CsvTable& table, const RobotSpec& robot) {
  SensorLog log;
  log.imus = imu_names(robot);
  log.chambers = chamber_names(robot);
  const std::vector<int> index = column_index(table.columns, table.source, robot, log.imus, log.chambers);
  const std::size_t n = table.rows();
  const std::vector<double>& t = table.values[static_cast<std::size_t>(index[0])];
  recordings::check_times(t, table.lines, table.source, index[0] + 1, "t");
  log.t = t;
  const Eigen::Index m = static_cast<Eigen::Index>(log.imus.size()), nc = static_cast<Eigen::Index>(log.chambers.size());
  const Eigen::Index ns = static_cast<Eigen::Index>(n);
  log.accel.resize(3 * m, ns);
  log.gyro.resize(3 * m, ns);
  log.pressure.resize(nc, ns);
  auto column = [&](std::size_t e) { return Eigen::Map<const Eigen::RowVectorXd>(table.values[static_cast<std::size_t>(index[e])].data(), ns); };
  // A table of no samples leaves the matrices empty (a row of a 3m x 0 matrix offsets a null pointer).
  for (Eigen::Index i = 0; i < m && ns > 0; ++i)
    for (int a = 0; a < 3; ++a) {
      log.accel.row(3 * i + a) = column(static_cast<std::size_t>(1 + 6 * i + a));
      log.gyro.row(3 * i + a) = column(static_cast<std::size_t>(1 + 6 * i + 3 + a));
    }
  for (Eigen::Index c = 0; c < nc && ns > 0; ++c) log.pressure.row(c) = column(static_cast<std::size_t>(1 + 6 * m + c));
  return log;
}

struct SensorLogReader::Rows {
  Rows(std::istream& in, const std::string& source) : csv(in, source) {}
  recordings::CsvReader csv;
};

SensorLogReader::SensorLogReader(std::istream& in, const std::string& source, const RobotSpec& robot)
    : rows_(std::make_unique<Rows>(in, source)), imus_(imu_names(robot)), chambers_(chamber_names(robot)) {
  index_ = column_index(rows_->csv.columns(), source, robot, imus_, chambers_);
}

SensorLogReader::~SensorLogReader() = default;

bool SensorLogReader::next(SensorSample& sample) {
  if (!rows_->csv.next(row_)) return false;
  const int line = rows_->csv.line();
  const double t = row_[static_cast<std::size_t>(index_[0])];
  // the whole-file reader's time rule and message, on this row and the one before
  if (last_line_ == 0) recordings::check_times({t}, {line}, rows_->csv.source(), index_[0] + 1, "t");
  else recordings::check_times({last_t_, t}, {last_line_, line}, rows_->csv.source(), index_[0] + 1, "t");
  last_t_ = t;
  last_line_ = line;
  const Eigen::Index m = static_cast<Eigen::Index>(imus_.size()), nc = static_cast<Eigen::Index>(chambers_.size());
  sample.t = t;
  sample.line = line;
  sample.accel.resize(3 * m);
  sample.gyro.resize(3 * m);
  sample.pressure.resize(nc);
  auto cell = [&](std::size_t e) { return row_[static_cast<std::size_t>(index_[e])]; };
  for (Eigen::Index i = 0; i < m; ++i)
    for (int a = 0; a < 3; ++a) {
      sample.accel(3 * i + a) = cell(static_cast<std::size_t>(1 + 6 * i + a));
      sample.gyro(3 * i + a) = cell(static_cast<std::size_t>(1 + 6 * i + 3 + a));
    }
  for (Eigen::Index c = 0; c < nc; ++c) sample.pressure(c) = cell(static_cast<std::size_t>(1 + 6 * m + c));
  return true;
}

SensorLog read_sensor_log(const std::filesystem::path& file, const RobotSpec& robot) {
  return sensor_log_from_table(read_csv_table(file), robot);
}

void write_sensor_log(const std::filesystem::path& file, const SensorLog& log) {
  const Eigen::Index m = static_cast<Eigen::Index>(log.imus.size()), nc = static_cast<Eigen::Index>(log.chambers.size());
  const Eigen::Index n = static_cast<Eigen::Index>(log.t.size());
  if (log.accel.rows() != 3 * m || log.gyro.rows() != 3 * m || log.pressure.rows() != nc || log.accel.cols() != n ||
      log.gyro.cols() != n || log.pressure.cols() != n)
    throw RecordingError(file.string() + ": the sensor log's sizes disagree (" + std::to_string(n) + " samples, " +
                         std::to_string(m) + " IMUs, " + std::to_string(nc) + " chambers)");
  Eigen::MatrixXd values(6 * m + nc, n);  // the columns' order: per IMU ax, ay, az, gx, gy, gz
  for (Eigen::Index i = 0; i < m; ++i) {
    values.middleRows(6 * i, 3) = log.accel.middleRows(3 * i, 3);
    values.middleRows(6 * i + 3, 3) = log.gyro.middleRows(3 * i, 3);
  }
  values.bottomRows(nc) = log.pressure;
  recordings::write_table(file, columns_for(log.imus, log.chambers), log.t, values);
}

}  // namespace proprio::codegen
