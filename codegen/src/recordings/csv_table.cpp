// CsvTable: the numeric CSV reader under every recording (recordings.hpp).
#include <fstream>
#include <istream>
#include <sstream>

#include "proprio/codegen/recordings.hpp"
#include "recordings/cells.hpp"

namespace proprio::codegen {

using recordings::shown;
using recordings::split_cells;
using recordings::trim;

int CsvTable::find(std::string_view name) const { return recordings::index_of(columns, name); }

CsvTable parse_csv_table(std::istream& in, const std::string& source) {
  CsvTable table;
  table.source = source;
  std::string line;
  int number = 0;
  auto where = [&](int line_no, std::size_t column) {
    std::ostringstream s;
    s << source << ": line " << line_no;
    if (column < table.columns.size()) s << ", column " << column + 1 << " (`" << table.columns[column] << "`)";
    else s << ", column " << column + 1;
    return s.str();
  };
  auto next_line = [&]() -> bool {
    if (!std::getline(in, line)) return false;
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    return true;
  };
  bool header = false;
  while (!header && next_line()) header = !trim(line).empty();
  if (!header) throw RecordingError(source + ": no header row (the file is empty)");
  for (std::string_view name : split_cells(line, ',')) {
    const std::size_t c = table.columns.size();
    if (name.empty()) throw RecordingError(where(number, c) + ": empty column name");
    if (table.find(name) >= 0) throw RecordingError(where(number, c) + ": column `" + shown(name) + "` appears twice");
    table.columns.emplace_back(name);
  }
  table.values.resize(table.columns.size());
  while (next_line()) {
    if (trim(line).empty()) continue;
    const std::vector<std::string_view> cells = split_cells(line, ',');
    if (cells.size() != table.columns.size())
      throw RecordingError(source + ": line " + std::to_string(number) + ": " + std::to_string(cells.size()) +
                           " cells, the header has " + std::to_string(table.columns.size()));
    for (std::size_t c = 0; c < cells.size(); ++c) {
      double v;
      if (const std::string problem = recordings::parse_cell(cells[c], v); !problem.empty())
        throw RecordingError(where(number, c) + ": " + problem);
      table.values[c].push_back(v);
    }
    table.lines.push_back(number);
  }
  if (in.bad()) throw RecordingError(source + ": read error after line " + std::to_string(number));
  return table;
}

CsvTable read_csv_table(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw RecordingError(file.string() + ": cannot open for reading");
  return parse_csv_table(in, file.string());
}

}  // namespace proprio::codegen
