// Motion-capture markers (recordings.hpp, docs/recordings.md): TRC and CSV, read and write.
#include <cmath>
#include <fstream>
#include <istream>
#include <sstream>

#include "io/number_text.hpp"
#include "proprio/codegen/recordings.hpp"
#include "recordings/cells.hpp"

namespace proprio::codegen {
namespace {

using recordings::index_of;

constexpr char kAxes[3] = {'x', 'y', 'z'};

bool is_trc(std::istream& in) {
  std::string first;
  const std::streampos start = in.tellg();
  std::getline(in, first);
  in.clear();
  in.seekg(start);
  return first.rfind("PathFileType", 0) == 0;
}

/// Lines of a TRC file with their numbers, CR dropped.
struct Lines {
  std::istream& in;
  std::string source;
  std::string text;
  int number = 0;
  bool next() {
    if (!std::getline(in, text)) return false;
    ++number;
    if (!text.empty() && text.back() == '\r') text.pop_back();
    return true;
  }
  void need(const char* what) {
    if (!next()) throw RecordingError(source + ": ends before its " + what + " (line " + std::to_string(number + 1) + ")");
  }
  std::string at() const { return source + ": line " + std::to_string(number); }
};

}  // namespace

MarkerRecord parse_markers_trc(std::istream& in, const std::string& source) {
  using recordings::split_cells;
  Lines l{in, source, {}, 0};
  l.need("PathFileType line");
  if (split_cells(l.text, '\t').front() != "PathFileType")
    throw RecordingError(l.at() + ": a TRC file starts with `PathFileType`");
  l.need("header keys (DataRate, NumMarkers, Units, ...)");
  std::vector<std::string> keys;
  for (std::string_view k : split_cells(l.text, '\t')) keys.emplace_back(k);
  const int units_key = index_of(keys, "Units"), markers_key = index_of(keys, "NumMarkers");
  if (units_key < 0) throw RecordingError(l.at() + ": no `Units` key among the header keys");
  if (markers_key < 0) throw RecordingError(l.at() + ": no `NumMarkers` key among the header keys");
  l.need("header values");
  const std::vector<std::string_view> values = split_cells(l.text, '\t');
  if (values.size() < keys.size())
    throw RecordingError(l.at() + ": " + std::to_string(values.size()) + " header values for " + std::to_string(keys.size()) +
                         " keys");
  const std::string_view units = values[static_cast<std::size_t>(units_key)];
  if (units != "mm" && units != "m")
    throw RecordingError(recordings::cell_location(source, l.number, units_key + 1, "Units") + ": units `" +
                         recordings::shown(units) + "`: expected mm or m");
  const double scale = units == "mm" ? 1e-3 : 1.0;
  double count = 0.0;
  const std::string count_problem = recordings::parse_cell(values[static_cast<std::size_t>(markers_key)], count);
  if (!count_problem.empty() || !(count >= 1.0) || count != std::floor(count) || count > 1e5)
    throw RecordingError(recordings::cell_location(source, l.number, markers_key + 1, "NumMarkers") + ": `" +
                         recordings::shown(values[static_cast<std::size_t>(markers_key)]) + "` is not a marker count (1 or more)");
  const std::size_t m = static_cast<std::size_t>(count);

  MarkerRecord rec;
  l.need("marker names (Frame#, Time, <marker> ...)");
  const std::vector<std::string_view> names = split_cells(l.text, '\t');
  if (names.size() < 2 || names[0] != "Frame#" || names[1] != "Time")
    throw RecordingError(l.at() + ": the marker-name line starts with `Frame#` and `Time`");
  for (std::size_t j = 0; j < m; ++j) {
    const std::size_t c = 2 + 3 * j;
    const std::string_view name = c < names.size() ? names[c] : std::string_view();
    if (name.empty())
      throw RecordingError(l.at() + ", column " + std::to_string(c + 1) + ": no name for marker " + std::to_string(j + 1) +
                           " of the " + std::to_string(m) + " that NumMarkers gives");
    if (index_of(rec.markers, name) >= 0)
      throw RecordingError(l.at() + ", column " + std::to_string(c + 1) + ": marker `" + recordings::shown(name) + "` appears twice");
    rec.markers.emplace_back(name);
  }
  for (std::size_t c = 2 + 3 * m; c < names.size(); ++c)
    if (!names[c].empty())
      throw RecordingError(l.at() + ", column " + std::to_string(c + 1) + ": marker `" + recordings::shown(names[c]) +
                           "` beyond the " + std::to_string(m) + " that NumMarkers gives");
  l.need("component line (X1, Y1, Z1, ...)");

  std::vector<int> lines;
  std::vector<double> data;  // frame after frame, 3 m values each
  while (l.next()) {
    if (recordings::trim(l.text).empty()) continue;
    const std::vector<std::string_view> cells = split_cells(l.text, '\t');
    if (cells.size() > 2 + 3 * m)
      throw RecordingError(l.at() + ": " + std::to_string(cells.size()) + " cells, more than Frame#, Time and 3 x " +
                           std::to_string(m) + " coordinates");
    auto column_name = [&](std::size_t c) {
      return c == 0 ? std::string("Frame#") : c == 1 ? std::string("Time") : rec.markers[(c - 2) / 3] + "." + kAxes[(c - 2) % 3];
    };
    double v = 0.0;
    for (std::size_t c = 0; c < 2 + 3 * m; ++c) {
      // cells a writer left off the end of a row are markers not seen
      const std::string problem = recordings::parse_cell(c < cells.size() ? cells[c] : std::string_view(), v);
      if (!problem.empty())
        throw RecordingError(recordings::cell_location(source, l.number, static_cast<int>(c + 1), column_name(c)) + ": " + problem);
      if (c == 1) rec.t.push_back(v);
      else if (c >= 2) data.push_back(v * scale);
    }
    lines.push_back(l.number);
  }
  if (in.bad()) throw RecordingError(l.at() + ": read error");
  recordings::check_times(rec.t, lines, source, 2, "Time");
  rec.positions = Eigen::Map<const Eigen::MatrixXd>(data.data(), static_cast<Eigen::Index>(3 * m),
                                                    static_cast<Eigen::Index>(rec.t.size()));
  return rec;
}

MarkerRecord markers_from_table(const CsvTable& table) {
  MarkerRecord rec;
  const int t_col = table.find("t");
  if (t_col < 0) throw RecordingError(table.source + ": no column `t` (the time)");
  // each column but t is <marker>.<axis>; markers in the order of their first column
  for (std::size_t c = 0; c < table.columns.size(); ++c) {
    const std::string& name = table.columns[c];
    if (static_cast<int>(c) == t_col) continue;
    const std::size_t dot = name.rfind('.');
    if (dot == std::string::npos || dot == 0 || dot + 2 != name.size() || (name.back() != 'x' && name.back() != 'y' && name.back() != 'z'))
      throw RecordingError(table.source + ": line 1, column " + std::to_string(c + 1) + ": `" + name +
                           "` is not a marker column: expected t or <marker>.x, .y, .z");
    const std::string marker = name.substr(0, dot);
    if (index_of(rec.markers, marker) < 0) rec.markers.push_back(marker);
  }
  const Eigen::Index m = static_cast<Eigen::Index>(rec.markers.size()), n = static_cast<Eigen::Index>(table.rows());
  rec.positions.resize(3 * m, n);
  for (Eigen::Index j = 0; j < m; ++j)
    for (int a = 0; a < 3; ++a) {
      const std::string col = rec.markers[static_cast<std::size_t>(j)] + "." + kAxes[a];
      const int c = table.find(col);
      if (c < 0) throw RecordingError(table.source + ": no column `" + col + "` (marker `" + rec.markers[static_cast<std::size_t>(j)] + "`)");
      if (n > 0)  // a table of no samples: no row to fill (Eigen's row of a 3m x 0 matrix offsets a null pointer)
        rec.positions.row(3 * j + a) = Eigen::Map<const Eigen::RowVectorXd>(table.values[static_cast<std::size_t>(c)].data(), n);
    }
  rec.t = table.values[static_cast<std::size_t>(t_col)];
  recordings::check_times(rec.t, table.lines, table.source, t_col + 1, "t");
  return rec;
}

MarkerRecord read_markers(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw RecordingError(file.string() + ": cannot open for reading");
  if (is_trc(in)) return parse_markers_trc(in, file.string());
  return markers_from_table(parse_csv_table(in, file.string()));
}

void write_markers(const std::filesystem::path& file, const MarkerRecord& rec) {
  const Eigen::Index m = static_cast<Eigen::Index>(rec.markers.size()), n = static_cast<Eigen::Index>(rec.t.size());
  if (rec.positions.rows() != 3 * m || rec.positions.cols() != n)
    throw RecordingError(file.string() + ": the marker record's sizes disagree (" + std::to_string(n) + " frames, " +
                         std::to_string(m) + " markers, positions " + std::to_string(rec.positions.rows()) + " x " +
                         std::to_string(rec.positions.cols()) + ")");
  if (file.extension() != ".trc") {
    std::vector<std::string> cols{"t"};
    for (const std::string& name : rec.markers)
      for (char a : kAxes) cols.push_back(name + "." + a);
    recordings::write_table(file, cols, rec.t, rec.positions);
    return;
  }
  // TRC in millimetres: the keys of the common writers; the rate from the first interval
  const double rate = n >= 2 ? 1.0 / (rec.t[1] - rec.t[0]) : 0.0;
  std::string pre = "PathFileType\t4\t(X/Y/Z)\t" + file.filename().string() + "\n";
  pre += "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n";
  std::string r, count = std::to_string(n);
  detail::append_number(r, rate);
  pre += r + "\t" + r + "\t" + count + "\t" + std::to_string(m) + "\tmm\t" + r + "\t1\t" + count + "\n";
  std::string names = "Frame#\tTime", axes = "\t";
  for (Eigen::Index j = 0; j < m; ++j) {
    names += "\t" + rec.markers[static_cast<std::size_t>(j)] + "\t\t";
    for (char a : kAxes) {
      axes += '\t';
      axes += static_cast<char>(a - 'a' + 'A');
      axes += std::to_string(j + 1);
    }
  }
  pre += names + "\n" + axes + "\n\n";
  // rows: Frame# (from 1), Time, each marker's X, Y, Z in mm
  std::string text = pre;
  for (Eigen::Index k = 0; k < n; ++k) {
    text += std::to_string(k + 1) + "\t";
    detail::append_number(text, rec.t[static_cast<std::size_t>(k)]);
    for (Eigen::Index i = 0; i < 3 * m; ++i) {
      text += '\t';
      if (!std::isnan(rec.positions(i, k))) detail::append_number(text, rec.positions(i, k) * 1e3);
    }
    text += '\n';
  }
  recordings::write_text(file, text);
}

Eigen::VectorXd rest_mean(const Eigen::MatrixXd& columns) {
  Eigen::VectorXd mean = Eigen::VectorXd::Constant(columns.rows(), std::nan(""));
  for (Eigen::Index b = 0; b + 3 <= columns.rows(); b += 3) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    Eigen::Index count = 0;
    for (Eigen::Index k = 0; k < columns.cols(); ++k) {
      const Eigen::Vector3d v = columns.col(k).segment<3>(b);
      if (v.allFinite()) sum += v, ++count;
    }
    if (count > 0) mean.segment<3>(b) = sum / static_cast<double>(count);
  }
  return mean;
}

}  // namespace proprio::codegen
