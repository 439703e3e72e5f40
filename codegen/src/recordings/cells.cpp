// The recordings module's shared cell rules (cells.hpp).
#include "recordings/cells.hpp"

#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>

#include "io/number_text.hpp"
#include "proprio/codegen/recordings.hpp"

namespace proprio::codegen::recordings {

int index_of(const std::vector<std::string>& names, std::string_view s) {
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == s) return static_cast<int>(i);
  return -1;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> split_cells(std::string_view line, char separator) {
  std::vector<std::string_view> cells;
  std::size_t start = 0;
  while (true) {
    const std::size_t end = line.find(separator, start);
    cells.push_back(trim(line.substr(start, end == std::string_view::npos ? std::string_view::npos : end - start)));
    if (end == std::string_view::npos) return cells;
    start = end + 1;
  }
}

std::string shown(std::string_view cell) {
  constexpr std::size_t max = 40;
  return cell.size() <= max ? std::string(cell) : std::string(cell.substr(0, max)) + "...";
}

std::string parse_cell(std::string_view cell, double& v) {
  v = std::numeric_limits<double>::quiet_NaN();
  if (cell.empty()) return {};
  if (cell.size() == 3 && std::tolower(static_cast<unsigned char>(cell[0])) == 'n' &&
      std::tolower(static_cast<unsigned char>(cell[1])) == 'a' && std::tolower(static_cast<unsigned char>(cell[2])) == 'n')
    return {};
  const char* first = cell.data() + (cell.front() == '+' ? 1 : 0);
  const char* last = cell.data() + cell.size();
  const auto [end, ec] = std::from_chars(first, last, v);
  const bool number = ec == std::errc() && end == last;
  if (number && std::isfinite(v)) return {};
  std::string problem(1, '`');
  problem += shown(cell);
  problem += ec == std::errc::result_out_of_range || number ? "` is not a finite number" : "` is not a number";
  return problem;
}

std::string cell_location(const std::string& source, int line, int column, const std::string& name) {
  return source + ": line " + std::to_string(line) + ", column " + std::to_string(column) + " (`" + name + "`)";
}

void check_times(const std::vector<double>& t, const std::vector<int>& lines, const std::string& source, int column,
                 const std::string& name) {
  for (std::size_t k = 0; k < t.size(); ++k) {
    const std::string at = cell_location(source, lines[k], column, name);
    if (std::isnan(t[k])) throw RecordingError(at + ": the time is missing");
    if (k > 0 && !(t[k] > t[k - 1]))
      throw RecordingError(at + ": time " + detail::number_text(t[k]) + " s is not after " + detail::number_text(t[k - 1]) +
                           " s on line " + std::to_string(lines[k - 1]) + " (times must increase strictly)");
  }
}

void write_text(const std::filesystem::path& file, const std::string& text) {
  std::ofstream out(file, std::ios::binary);
  if (!(out << text) || !out.flush()) throw RecordingError(file.string() + ": cannot write");
}

void write_table(const std::filesystem::path& file, const std::vector<std::string>& columns, const std::vector<double>& t,
                 const Eigen::MatrixXd& values) {
  const Eigen::Index n = static_cast<Eigen::Index>(t.size());
  if (values.cols() != n || values.rows() + 1 != static_cast<Eigen::Index>(columns.size()))
    throw RecordingError(file.string() + ": the record's sizes disagree (" + std::to_string(n) + " times, " +
                         std::to_string(values.cols()) + " samples of " + std::to_string(values.rows()) + " values, " +
                         std::to_string(columns.size()) + " columns)");
  std::string text;
  for (std::size_t c = 0; c < columns.size(); ++c) {
    if (c) text += ',';
    text += columns[c];
  }
  text += '\n';
  for (Eigen::Index k = 0; k < n; ++k) {
    detail::append_number(text, t[static_cast<std::size_t>(k)]);
    for (Eigen::Index i = 0; i < values.rows(); ++i) {
      text += ',';
      if (!std::isnan(values(i, k))) detail::append_number(text, values(i, k));
    }
    text += '\n';
  }
  write_text(file, text);
}

}  // namespace proprio::codegen::recordings
