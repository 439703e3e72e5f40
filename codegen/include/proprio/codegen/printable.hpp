#pragma once
// Text from a user (a file path, a name, an option's value) as it may be shown on a terminal: a
// message that quotes it cannot move the cursor, change colours, clear the screen, reorder what
// follows or start a line of its own.
#include <string>
#include <string_view>

namespace proprio::codegen {

/// `text` with every byte a terminal would act on written as a C escape: newline, tab and
/// carriage return as \n, \t, \r, other control characters (C0, DEL), the C1 controls
/// U+0080-U+009F, the bidirectional controls (U+200E, U+200F, U+202A-U+202E, U+2066-U+2069) and
/// bytes that are not UTF-8 as \xNN, one per byte. Printable ASCII and other UTF-8 are kept, and
/// so is '\': the result holds only printable text, so printable(printable(t)) == printable(t)
/// and a message escaped where it is formed and again where it is printed reads the same.
std::string printable(std::string_view text);

}  // namespace proprio::codegen
