#pragma once
// Internal (offline): locale-independent, round-trip-exact text for doubles, shared by the
// Matrix Market, VTU, CSV and JSON writers of the simulate/export modules. std::to_chars with no
// precision gives the shortest decimal string that parses back to the same double (C++17
// [charconv]), so every written number is exact to the bit, independent of the C locale.
#include <charconv>
#include <string>
#include <system_error>
#include <type_traits>

namespace proprio::codegen::detail {

/// Append the shortest exact decimal form of `value` to `out`. Non-finite values are written as
/// "nan", "inf", "-inf" (what to_chars gives; Matrix Market and VTK readers accept them).
inline void append_number(std::string& out, double value) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  out.append(buffer, result.ptr);
}

template <class Integer, std::enable_if_t<std::is_integral_v<Integer>, int> = 0>
inline void append_number(std::string& out, Integer value) {
  char buffer[24];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  out.append(buffer, result.ptr);
}

inline std::string number_text(double value) {
  std::string s;
  append_number(s, value);
  return s;
}

}  // namespace proprio::codegen::detail
