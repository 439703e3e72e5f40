#pragma once
// Internal (emit): free text in a generated file, such as the robot file's name, rendered so that
// it cannot leave the comment or the string literal it stands in. Names that become code (the
// robot's and the cases') are not rendered but validated (check_generated_names, names.hpp).
//
// Printable ASCII stays as it is, except '\' (it would escape the next character of a literal,
// or join the next line to a comment), '"' (it would end a literal) and '?' (with trigraphs,
// which -std=c++14 still enables, "??/" is a '\'). Everything else, newlines and non-ASCII bytes
// included, becomes a three-digit octal escape: a literal keeps the exact bytes, and a comment
// stays on one line.
#include <string>
#include <string_view>

namespace proprio::codegen::detail {

/// `text` as a C++ string literal, quotes included: "..." holding exactly text's bytes.
std::string cpp_string_literal(std::string_view text);

/// `text` for the inside of a // comment: one line, whatever it holds.
std::string cpp_comment_text(std::string_view text);

}  // namespace proprio::codegen::detail
