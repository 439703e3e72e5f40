// Terminal-safe text (printable.hpp).
#include "proprio/codegen/printable.hpp"

#include <cstdint>

namespace proprio::codegen {
namespace {

void hex_escape(std::string& out, unsigned char c) {
  constexpr char digits[] = "0123456789abcdef";
  out += "\\x";
  out += digits[c >> 4];
  out += digits[c & 15];
}

/// Length of the well-formed UTF-8 sequence at text[i] (RFC 3629: no overlong forms, no
/// surrogates, at most U+10FFFF) and its code point; 0 if there is none.
std::size_t utf8_sequence(std::string_view text, std::size_t i, std::uint32_t& code) {
  const auto byte = [&](std::size_t k) { return static_cast<unsigned char>(text[k]); };
  const unsigned char c = byte(i);
  std::size_t n = 0;
  std::uint32_t min = 0;
  if (c >= 0xc2 && c <= 0xdf) n = 2, code = c & 0x1fu, min = 0x80;
  else if (c >= 0xe0 && c <= 0xef) n = 3, code = c & 0x0fu, min = 0x800;
  else if (c >= 0xf0 && c <= 0xf4) n = 4, code = c & 0x07u, min = 0x10000;
  else return 0;
  if (i + n > text.size()) return 0;
  for (std::size_t k = 1; k < n; ++k) {
    if ((byte(i + k) & 0xc0) != 0x80) return 0;
    code = (code << 6) | (byte(i + k) & 0x3fu);
  }
  if (code < min || code > 0x10ffff || (code >= 0xd800 && code <= 0xdfff)) return 0;
  return n;
}

bool terminal_control(std::uint32_t code) {
  return (code >= 0x80 && code <= 0x9f) || code == 0x200e || code == 0x200f || (code >= 0x202a && code <= 0x202e) ||
         (code >= 0x2066 && code <= 0x2069);
}

}  // namespace

std::string printable(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (std::size_t i = 0; i < text.size();) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c >= 0x20 && c < 0x7f) {
      out += static_cast<char>(c);
      ++i;
    } else if (c == '\n' || c == '\t' || c == '\r') {
      out += c == '\n' ? "\\n" : c == '\t' ? "\\t" : "\\r";
      ++i;
    } else if (c < 0x80) {
      hex_escape(out, c);
      ++i;
    } else {
      std::uint32_t code = 0;
      const std::size_t n = utf8_sequence(text, i, code);
      if (n == 0) {
        hex_escape(out, c);
        ++i;
      } else {
        for (std::size_t k = 0; k < n; ++k)
          if (terminal_control(code)) hex_escape(out, static_cast<unsigned char>(text[i + k]));
          else out += text[i + k];
        i += n;
      }
    }
  }
  return out;
}

}  // namespace proprio::codegen
