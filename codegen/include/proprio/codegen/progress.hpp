#pragma once
// A one-line progress display on stderr for the offline programs (`proprio`, `proprio-demo`).
#include <string>

namespace proprio::codegen {

/// Replaces the progress line on stderr with `message` ("" clears it); does nothing when stderr
/// is not a terminal, so logs and test output stay clean.
void show_progress(const std::string& message);

}  // namespace proprio::codegen
