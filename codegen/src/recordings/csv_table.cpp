// CsvTable: the numeric CSV reader under every recording (recordings.hpp).
#include <fstream>
#include <istream>
#include <sstream>

#include "proprio/codegen/recordings.hpp"
#include "recordings/cells.hpp"

namespace proprio::codegen {
namespace recordings {

CsvReader::CsvReader(std::istream& in, std::string source) : in_(in), source_(std::move(source)) {
  bool header = false;
  while (!header && next_line()) header = !trim(text_).empty();
  if (!header) throw RecordingError(source_ + ": no header row (the file is empty)");
  for (std::string_view name : split_cells(text_, ',')) {
    const std::size_t c = columns_.size();
    if (name.empty()) throw RecordingError(where(c) + ": empty column name");
    if (index_of(columns_, name) >= 0) throw RecordingError(where(c) + ": column `" + shown(name) + "` appears twice");
    columns_.emplace_back(name);
  }
}

bool CsvReader::next_line() {
  if (!std::getline(in_, text_)) {
    if (in_.bad()) throw RecordingError(source_ + ": read error after line " + std::to_string(line_));
    return false;
  }
  ++line_;
  if (!text_.empty() && text_.back() == '\r') text_.pop_back();
  return true;
}

std::string CsvReader::where(std::size_t column) const {
  std::ostringstream s;
  s << source_ << ": line " << line_ << ", column " << column + 1;
  if (column < columns_.size()) s << " (`" << columns_[column] << "`)";
  return s.str();
}

bool CsvReader::next(std::vector<double>& row) {
  do {
    if (!next_line()) return false;
  } while (trim(text_).empty());
  const std::vector<std::string_view> cells = split_cells(text_, ',');
  if (cells.size() != columns_.size())
    throw RecordingError(source_ + ": line " + std::to_string(line_) + ": " + std::to_string(cells.size()) +
                         " cells, the header has " + std::to_string(columns_.size()));
  row.resize(cells.size());
  for (std::size_t c = 0; c < cells.size(); ++c)
    if (const std::string problem = parse_cell(cells[c], row[c]); !problem.empty())
      throw RecordingError(where(c) + ": " + problem);
  return true;
}

}  // namespace recordings

int CsvTable::find(std::string_view name) const { return recordings::index_of(columns, name); }

CsvTable parse_csv_table(std::istream& in, const std::string& source) {
  recordings::CsvReader reader(in, source);
  CsvTable table;
  table.source = source;
  table.columns = reader.columns();
  table.values.resize(table.columns.size());
  std::vector<double> row;
  while (reader.next(row)) {
    for (std::size_t c = 0; c < row.size(); ++c) table.values[c].push_back(row[c]);
    table.lines.push_back(reader.line());
  }
  return table;
}

CsvTable read_csv_table(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw RecordingError(file.string() + ": cannot open for reading");
  return parse_csv_table(in, file.string());
}

}  // namespace proprio::codegen
