// finite_number() and whole_number(): the checks every numeric option of a sub-command goes
// through (cli.hpp), so that the rules and the messages are the same everywhere.
#include <charconv>
#include <cmath>
#include <limits>
#include <sstream>

#include "cli.hpp"

namespace proprio::cli {
namespace {

/// "a finite number > 0" / "a finite number in (0, 1]".
std::string number_rule(double min, Bound bound, double max) {
  std::ostringstream range;
  if (std::isinf(max))
    range << (bound == Bound::inclusive ? ">= " : "> ") << min;
  else
    range << "in " << (bound == Bound::inclusive ? "[" : "(") << min << ", " << max << "]";
  return range.str();
}

}  // namespace

CLI::Validator finite_number(double min, Bound bound, double max) {
  const std::string rule = number_rule(min, bound, max);
  const std::string allowed = "a finite number " + rule;
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        const std::optional<double> v = read_number(text);
        if (!v) return "expected " + allowed + ", got '" + text + "'";
        if (!std::isfinite(*v) || (bound == Bound::inclusive ? !(*v >= min) : !(*v > min)) || !(*v <= max))
          return "must be " + allowed + ", got '" + text + "'";
        return {};
      },
      "NUMBER " + rule, "finite_number");
}

CLI::Validator whole_number(long long min, long long max) {
  std::ostringstream range;
  if (max == std::numeric_limits<long long>::max())
    range << ">= " << min;
  else
    range << "in [" << min << ", " << max << "]";
  const std::string allowed = "a whole number " + range.str();
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        long long v = 0;
        const char* begin = text.data() + (text.size() > 1 && text[0] == '+' ? 1 : 0);
        const char* end = text.data() + text.size();
        const auto res = std::from_chars(begin, end, v);
        if (res.ec == std::errc::result_out_of_range) return "must be " + allowed + ", got '" + text + "'";
        if (res.ec != std::errc() || res.ptr != end || begin == end) return "expected " + allowed + ", got '" + text + "'";
        if (v < min || v > max) return "must be " + allowed + ", got '" + text + "'";
        return {};
      },
      "INTEGER " + range.str(), "whole_number");
}

}  // namespace proprio::cli
