// CsvTable: the numeric CSV reader under every recording (recordings.hpp).
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <istream>
#include <limits>
#include <sstream>

#include "proprio/codegen/recordings.hpp"

namespace proprio::codegen {
namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> split_cells(std::string_view line) {
  std::vector<std::string_view> cells;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    cells.push_back(trim(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start)));
    if (comma == std::string_view::npos) return cells;
    start = comma + 1;
  }
}

bool is_nan_word(std::string_view s) {
  return s.size() == 3 && std::tolower(static_cast<unsigned char>(s[0])) == 'n' &&
         std::tolower(static_cast<unsigned char>(s[1])) == 'a' && std::tolower(static_cast<unsigned char>(s[2])) == 'n';
}

/// A cell's text shortened for a message (a cell may be a whole binary line).
std::string shown(std::string_view s) {
  constexpr std::size_t max = 40;
  return s.size() <= max ? std::string(s) : std::string(s.substr(0, max)) + "...";
}

}  // namespace

int CsvTable::find(std::string_view name) const {
  for (std::size_t c = 0; c < columns.size(); ++c)
    if (columns[c] == name) return static_cast<int>(c);
  return -1;
}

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
  for (std::string_view name : split_cells(line)) {
    const std::size_t c = table.columns.size();
    if (name.empty()) throw RecordingError(where(number, c) + ": empty column name");
    if (table.find(name) >= 0) throw RecordingError(where(number, c) + ": column `" + shown(name) + "` appears twice");
    table.columns.emplace_back(name);
  }
  table.values.resize(table.columns.size());
  while (next_line()) {
    if (trim(line).empty()) continue;
    const std::vector<std::string_view> cells = split_cells(line);
    if (cells.size() != table.columns.size())
      throw RecordingError(source + ": line " + std::to_string(number) + ": " + std::to_string(cells.size()) +
                           " cells, the header has " + std::to_string(table.columns.size()));
    for (std::size_t c = 0; c < cells.size(); ++c) {
      const std::string_view cell = cells[c];
      double v = std::numeric_limits<double>::quiet_NaN();
      if (!cell.empty() && !is_nan_word(cell)) {
        const char* first = cell.data() + (cell.front() == '+' ? 1 : 0);
        const auto [end, ec] = std::from_chars(first, cell.data() + cell.size(), v);
        if (ec == std::errc::result_out_of_range || (ec == std::errc() && end == cell.data() + cell.size() && !std::isfinite(v)))
          throw RecordingError(where(number, c) + ": `" + shown(cell) + "` is not a finite number");
        if (ec != std::errc() || end != cell.data() + cell.size())
          throw RecordingError(where(number, c) + ": `" + shown(cell) + "` is not a number");
      }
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
