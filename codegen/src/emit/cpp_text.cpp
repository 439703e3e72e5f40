// Free text for generated C++ (cpp_text.hpp).
#include "cpp_text.hpp"

namespace proprio::codegen::detail {
namespace {

std::string escaped(std::string_view text) {
  std::string out;
  for (const char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    if (c == '\\' || c == '"' || c == '?') {
      out += '\\';
      out += ch;
    } else if (c >= 0x20 && c < 0x7f) {
      out += ch;
    } else {
      // Octal, not \x: a hex escape would swallow a hex digit that follows it.
      out += '\\';
      out += static_cast<char>('0' + ((c >> 6) & 7));
      out += static_cast<char>('0' + ((c >> 3) & 7));
      out += static_cast<char>('0' + (c & 7));
    }
  }
  return out;
}

}  // namespace

std::string cpp_string_literal(std::string_view text) {
  std::string out(1, '"');
  out += escaped(text);
  out += '"';
  return out;
}

std::string cpp_comment_text(std::string_view text) { return escaped(text); }

}  // namespace proprio::codegen::detail
