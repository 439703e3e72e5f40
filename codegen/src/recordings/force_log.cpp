// The force sensor's log (recordings.hpp, docs/recordings.md): t, fx, fy, fz and the optional
// case, read and write; the missing-sample rule of recorded inputs.
#include <cmath>

#include "io/number_text.hpp"
#include "proprio/codegen/recordings.hpp"
#include "recordings/cells.hpp"

namespace proprio::codegen {
namespace {
const std::vector<std::string> kColumns = {"t", "fx", "fy", "fz"};
const std::string kCase = "case";
}  // namespace

ForceLog force_log_from_table(const CsvTable& table) {
  for (std::size_t c = 0; c < table.columns.size(); ++c)
    if (recordings::index_of(kColumns, table.columns[c]) < 0 && table.columns[c] != kCase)
      throw RecordingError(table.source + ": line 1, column " + std::to_string(c + 1) + ": `" + table.columns[c] +
                           "` is not a column of a force log: expected t, fx, fy, fz and optionally case");
  int index[4];
  for (int e = 0; e < 4; ++e) {
    index[e] = table.find(kColumns[static_cast<std::size_t>(e)]);
    if (index[e] < 0)
      throw RecordingError(table.source + ": no column `" + kColumns[static_cast<std::size_t>(e)] + "` (" +
                           (e == 0 ? std::string("the time") : "the force's " + std::string(1, char('x' + e - 1)) + " component, N") + ")");
  }
  ForceLog log;
  log.t = table.values[static_cast<std::size_t>(index[0])];
  recordings::check_times(log.t, table.lines, table.source, index[0] + 1, "t");
  const Eigen::Index n = static_cast<Eigen::Index>(table.rows());
  log.force.resize(3, n);
  // A table of no samples leaves the matrix empty (a row of a 3 x 0 matrix offsets a null pointer).
  for (int a = 0; a < 3 && n > 0; ++a)
    log.force.row(a) = Eigen::Map<const Eigen::RowVectorXd>(table.values[static_cast<std::size_t>(index[a + 1])].data(), n);
  if (const int c = table.find(kCase); c >= 0) {
    const std::vector<double>& v = table.values[static_cast<std::size_t>(c)];
    for (std::size_t k = 0; k < v.size(); ++k) {
      if (std::isnan(v[k])) {
        log.contact_case.push_back(ForceLog::unnamed_case);
        continue;
      }
      if (v[k] != std::floor(v[k]) || v[k] < -1.0 || v[k] > 1e6)
        throw RecordingError(recordings::cell_location(table.source, table.lines[k], c + 1, kCase) + ": " +
                             detail::number_text(v[k]) + " is not a contact case (a case's index in the robot file, or -1 for none)");
      log.contact_case.push_back(static_cast<int>(v[k]));
    }
  }
  return log;
}

ForceLog read_force_log(const std::filesystem::path& file) { return force_log_from_table(read_csv_table(file)); }

void write_force_log(const std::filesystem::path& file, const ForceLog& log) {
  if (log.contact_case.empty()) return recordings::write_table(file, kColumns, log.t, log.force);
  if (log.contact_case.size() != log.samples())
    throw RecordingError(file.string() + ": the force log has " + std::to_string(log.contact_case.size()) + " cases for " +
                         std::to_string(log.samples()) + " samples");
  Eigen::MatrixXd values(4, log.force.cols());
  values.topRows(3) = log.force;
  for (std::size_t k = 0; k < log.contact_case.size(); ++k)
    values(3, static_cast<Eigen::Index>(k)) = log.contact_case[k] == ForceLog::unnamed_case ? std::nan("") : log.contact_case[k];
  std::vector<std::string> columns = kColumns;
  columns.push_back(kCase);
  recordings::write_table(file, columns, log.t, values);
}

void fill_missing_samples(const std::vector<double>& t, Eigen::Ref<Eigen::RowVectorXd, 0, Eigen::InnerStride<>> v,
                          const std::string& what) {
  const Eigen::Index n = v.size();
  Eigen::Index prev = -1;
  for (Eigen::Index k = 0; k < n; ++k) {
    if (std::isnan(v[k])) continue;
    if (prev < 0)
      for (Eigen::Index j = 0; j < k; ++j) v[j] = v[k];
    else
      for (Eigen::Index j = prev + 1; j < k; ++j) {
        const double w = (t[static_cast<std::size_t>(j)] - t[static_cast<std::size_t>(prev)]) /
                         (t[static_cast<std::size_t>(k)] - t[static_cast<std::size_t>(prev)]);
        v[j] = (1.0 - w) * v[prev] + w * v[k];
      }
    prev = k;
  }
  if (prev < 0) throw RecordingError(what + " has no sample: every cell is empty or NaN");
  for (Eigen::Index j = prev + 1; j < n; ++j) v[j] = v[prev];
}

}  // namespace proprio::codegen
