#pragma once
// Internal (offline, recordings module): the text of one recorded cell and the checks every
// recording shares, so that the CSV and TRC readers accept and refuse alike.
#include <Eigen/Core>
#include <filesystem>
#include <iosfwd>
#include <string>
#include <string_view>
#include <vector>

namespace proprio::codegen::recordings {

/// Index of `s` in `names`, or -1.
int index_of(const std::vector<std::string>& names, std::string_view s);
/// `s` without blanks at either end.
std::string_view trim(std::string_view s);
/// The cells of `line` between `separator`s, each trimmed.
std::vector<std::string_view> split_cells(std::string_view line, char separator);
/// A cell's number into `v`: NaN for an empty cell or `nan` (any case: a missing sample), else a
/// finite decimal. Returns what is wrong with any other cell ("`x` is not a number"), else empty:
/// the caller adds where the cell is (built only for a bad cell).
std::string parse_cell(std::string_view cell, double& v);
/// A cell's text shortened for a message.
std::string shown(std::string_view cell);
/// "<source>: line L, column C (`name`)".
std::string cell_location(const std::string& source, int line, int column, const std::string& name);
/// Throws RecordingError unless every t[k] is present and after t[k - 1]; lines[k] is sample k's
/// line, `column` (1-based) and `name` its time column's.
void check_times(const std::vector<double>& t, const std::vector<int>& lines, const std::string& source, int column,
                 const std::string& name);

/// The rows of a numeric CSV text one at a time, with the cell rules of CsvTable
/// (recordings.hpp): parse_csv_table() reads a whole file through it, SensorLogReader a stream as
/// it arrives. Throws RecordingError naming the line and column of the first problem.
class CsvReader {
 public:
  /// Reads and checks the header row (no header, a repeated or empty column name).
  CsvReader(std::istream& in, std::string source);
  /// The next non-blank row's numbers, one per column (NaN: missing); false at the end of the text.
  bool next(std::vector<double>& row);
  const std::vector<std::string>& columns() const { return columns_; }
  const std::string& source() const { return source_; }
  int line() const { return line_; }  ///< the last row's line (1-based)

 private:
  bool next_line();
  std::string where(std::size_t column) const;

  std::istream& in_;
  std::string source_, text_;
  std::vector<std::string> columns_;
  int line_ = 0;
};

/// Write `text` to `file`; RecordingError when it cannot be written.
void write_text(const std::filesystem::path& file, const std::string& text);
/// Write a recording as CSV: the header `columns` (the first `t`), then row k = t[k] and column k
/// of `values` ((columns - 1) x samples), numbers exact to the bit, NaN as an empty cell. Throws
/// RecordingError when the sizes disagree or the file cannot be written.
void write_table(const std::filesystem::path& file, const std::vector<std::string>& columns, const std::vector<double>& t,
                 const Eigen::MatrixXd& values);

}  // namespace proprio::codegen::recordings
