// The force sensor's log (recordings.hpp, docs/recordings.md): t, fx, fy, fz, read and write.
#include "proprio/codegen/recordings.hpp"
#include "recordings/cells.hpp"

namespace proprio::codegen {
namespace {
const std::vector<std::string> kColumns = {"t", "fx", "fy", "fz"};
}  // namespace

ForceLog force_log_from_table(const CsvTable& table) {
  for (std::size_t c = 0; c < table.columns.size(); ++c)
    if (recordings::index_of(kColumns, table.columns[c]) < 0)
      throw RecordingError(table.source + ": line 1, column " + std::to_string(c + 1) + ": `" + table.columns[c] +
                           "` is not a column of a force log: expected t, fx, fy, fz");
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
  return log;
}

ForceLog read_force_log(const std::filesystem::path& file) { return force_log_from_table(read_csv_table(file)); }

void write_force_log(const std::filesystem::path& file, const ForceLog& log) {
  recordings::write_table(file, kColumns, log.t, log.force);
}

}  // namespace proprio::codegen
