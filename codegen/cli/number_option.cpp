// finite_number(): the check every floating-point option of a sub-command goes through (cli.hpp).
#include <charconv>
#include <cmath>
#include <sstream>

#include "cli.hpp"

namespace proprio::cli {

CLI::Validator finite_number(double min, Bound bound) {
  std::ostringstream range;
  range << (bound == Bound::inclusive ? ">= " : "> ") << min;
  const std::string allowed = "a finite number " + range.str();
  return CLI::Validator(
      [=](std::string& text) -> std::string {
        double v = 0.0;
        const char* begin = text.data() + (text.size() > 1 && text[0] == '+' ? 1 : 0);
        const char* end = text.data() + text.size();
        const auto res = std::from_chars(begin, end, v);
        if (res.ec != std::errc() || res.ptr != end) return "expected " + allowed + ", got '" + text + "'";
        if (!std::isfinite(v) || (bound == Bound::inclusive ? !(v >= min) : !(v > min)))
          return "must be " + allowed + ", got '" + text + "'";
        return {};
      },
      "NUMBER " + range.str(), "finite_number");
}

}  // namespace proprio::cli
