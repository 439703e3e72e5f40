// Matrix Market coordinate files: writer and reader (see matrix_market.hpp).
#include "proprio/codegen/matrix_market.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <fstream>
#include <sstream>
#include <string_view>

#include "number_text.hpp"
#include "proprio/codegen/error.hpp"

namespace proprio::codegen {

namespace {

std::string lower(std::string_view s) {
  std::string out(s);
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

/// Splits a line into whitespace-separated tokens (views into the line).
std::vector<std::string_view> tokens(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
    const std::size_t start = i;
    while (i < line.size() && !std::isspace(static_cast<unsigned char>(line[i]))) ++i;
    if (i > start) out.push_back(line.substr(start, i - start));
  }
  return out;
}

template <class T>
bool parse_token(std::string_view token, T& value) {
  const char* first = token.data();
  const char* last = first + token.size();
  if (first != last && *first == '+') ++first;  // from_chars does not take a leading '+'
  const auto result = std::from_chars(first, last, value);
  return result.ec == std::errc() && result.ptr == last;
}

}  // namespace

bool is_exactly_symmetric(const SparseMatrix& matrix) {
  if (matrix.rows() != matrix.cols()) return false;
  const SparseMatrix transposed = matrix.transpose();
  // Compare entry by entry including the pattern: A and A^T must store the same values, where an
  // entry missing on one side counts as an exact zero.
  const SparseMatrix difference = matrix - transposed;
  for (int j = 0; j < difference.outerSize(); ++j)
    for (SparseMatrix::InnerIterator it(difference, j); it; ++it)
      if (it.value() != 0.0) return false;
  return true;
}

void write_matrix_market(const std::filesystem::path& file, const SparseMatrix& matrix,
                         MatrixMarketSymmetry symmetry, const std::string& comment) {
  const bool symmetric = symmetry == MatrixMarketSymmetry::symmetric;
  if (symmetric) {
    if (matrix.rows() != matrix.cols())
      throw Error("Matrix Market: cannot write a " + std::to_string(matrix.rows()) + " x " +
                  std::to_string(matrix.cols()) + " matrix as symmetric (" + file.string() + ")");
    for (int j = 0; j < matrix.outerSize(); ++j)
      for (SparseMatrix::InnerIterator it(matrix, j); it; ++it)
        if (it.value() != matrix.coeff(it.col(), it.row()))
          throw Error("Matrix Market: matrix written to " + file.string() +
                      " as symmetric is not exactly symmetric: entry (" +
                      std::to_string(it.row() + 1) + ", " + std::to_string(it.col() + 1) +
                      ") differs from its transpose");
  }

  long long count = 0;
  for (int j = 0; j < matrix.outerSize(); ++j)
    for (SparseMatrix::InnerIterator it(matrix, j); it; ++it)
      if (!symmetric || it.row() >= it.col()) ++count;

  std::string text = "%%MatrixMarket matrix coordinate real ";
  text += symmetric ? "symmetric\n" : "general\n";
  std::istringstream lines(comment);
  for (std::string line; std::getline(lines, line);) text += "% " + line + "\n";
  detail::append_number(text, static_cast<long long>(matrix.rows()));
  text += ' ';
  detail::append_number(text, static_cast<long long>(matrix.cols()));
  text += ' ';
  detail::append_number(text, count);
  text += '\n';
  text.reserve(text.size() + static_cast<std::size_t>(count) * 36);
  for (int j = 0; j < matrix.outerSize(); ++j)
    for (SparseMatrix::InnerIterator it(matrix, j); it; ++it) {
      if (symmetric && it.row() < it.col()) continue;
      detail::append_number(text, it.row() + 1);
      text += ' ';
      detail::append_number(text, it.col() + 1);
      text += ' ';
      detail::append_number(text, it.value());
      text += '\n';
    }

  std::ofstream out(file, std::ios::binary);
  if (!out) throw Error("Matrix Market: cannot open " + file.string() + " for writing");
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
  if (!out) throw Error("Matrix Market: writing " + file.string() + " failed");
}

SparseMatrix read_matrix_market(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw Error("Matrix Market: cannot open " + file.string());
  std::ostringstream buffer;
  buffer << in.rdbuf();
  const std::string text = buffer.str();
  const std::string where = "Matrix Market file " + file.string();

  std::size_t pos = 0;
  long line_number = 0;
  auto next_line = [&](std::string_view& line) {
    if (pos >= text.size()) return false;
    std::size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    line = std::string_view(text).substr(pos, end - pos);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos = end + 1;
    ++line_number;
    return true;
  };
  auto fail = [&](const std::string& what) -> Error {
    return Error(where + ", line " + std::to_string(line_number) + ": " + what);
  };

  std::string_view line;
  if (!next_line(line)) throw Error(where + " is empty");
  const auto header = tokens(line);
  if (header.size() != 5 || lower(header[0]) != "%%matrixmarket" || lower(header[1]) != "matrix")
    throw fail("expected the header '%%MatrixMarket matrix coordinate real general'");
  if (lower(header[2]) != "coordinate")
    throw fail("only the 'coordinate' (sparse) format is supported, not '" +
               std::string(header[2]) + "'");
  const std::string field = lower(header[3]);
  if (field != "real" && field != "integer" && field != "double" && field != "pattern")
    throw fail("unsupported field '" + std::string(header[3]) +
               "' (real, double, integer or pattern)");
  const std::string symmetry = lower(header[4]);
  if (symmetry != "general" && symmetry != "symmetric" && symmetry != "skew-symmetric")
    throw fail("unsupported symmetry '" + std::string(header[4]) +
               "' (general, symmetric or skew-symmetric)");
  const bool pattern = field == "pattern";

  // Size line: the first line that is neither a comment nor blank.
  std::vector<std::string_view> size;
  while (next_line(line)) {
    if (!line.empty() && line.front() == '%') continue;
    size = tokens(line);
    if (!size.empty()) break;
  }
  long long rows = 0, cols = 0, count = 0;
  if (size.size() != 3 || !parse_token(size[0], rows) || !parse_token(size[1], cols) ||
      !parse_token(size[2], count) || rows < 0 || cols < 0 || count < 0)
    throw fail("expected the size line 'rows columns entries'");
  if (rows > (1LL << 31) - 1 || cols > (1LL << 31) - 1)
    throw fail("matrix too large for 32-bit indices");
  if (symmetry != "general" && rows != cols)
    throw fail("a " + symmetry + " matrix must be square");

  std::vector<Eigen::Triplet<double>> triplets;
  triplets.reserve(static_cast<std::size_t>(symmetry == "general" ? count : 2 * count));
  long long read = 0;
  while (read < count && next_line(line)) {
    if (!line.empty() && line.front() == '%') continue;
    const auto entry = tokens(line);
    if (entry.empty()) continue;
    long long i = 0, j = 0;
    double value = 1.0;
    if (entry.size() != (pattern ? 2u : 3u) || !parse_token(entry[0], i) ||
        !parse_token(entry[1], j) || (!pattern && !parse_token(entry[2], value)))
      throw fail(pattern ? "expected 'row column'" : "expected 'row column value'");
    if (i < 1 || i > rows || j < 1 || j > cols)
      throw fail("index (" + std::to_string(i) + ", " + std::to_string(j) +
                 ") outside the " + std::to_string(rows) + " x " + std::to_string(cols) +
                 " matrix");
    if (symmetry != "general" && i < j)
      throw fail("a " + symmetry + " file stores the lower triangle only, found entry (" +
                 std::to_string(i) + ", " + std::to_string(j) + ")");
    if (symmetry == "skew-symmetric" && i == j)
      throw fail("a skew-symmetric matrix has no diagonal entries");
    const int r = static_cast<int>(i - 1), c = static_cast<int>(j - 1);
    triplets.emplace_back(r, c, value);
    if (symmetry == "symmetric" && r != c) triplets.emplace_back(c, r, value);
    if (symmetry == "skew-symmetric") triplets.emplace_back(c, r, -value);
    ++read;
  }
  if (read < count)
    throw Error(where + ": the size line announces " + std::to_string(count) +
                " entries, the file has " + std::to_string(read));
  while (next_line(line))
    if (!line.empty() && line.front() != '%' && !tokens(line).empty())
      throw fail("more entries than the " + std::to_string(count) + " the size line announces");

  SparseMatrix matrix(static_cast<int>(rows), static_cast<int>(cols));
  matrix.setFromTriplets(triplets.begin(), triplets.end());  // sums duplicates
  return matrix;
}

}  // namespace proprio::codegen
