#pragma once
// libFuzzer entry points of the offline readers (issue 24): each reader either returns or throws
// proprio::codegen::Error; anything else (a crash, a hang, another exception escaping, a sanitizer
// report) is a finding. docs/fuzzing.md says how to run them.
#include <cstddef>
#include <cstdint>
#include <string>

#include "proprio/codegen/error.hpp"

/// Runs `read(text)` and swallows the offline toolchain's own errors, which are the expected
/// outcome of most inputs.
template <class Read>
int fuzz_one(const std::uint8_t* data, std::size_t size, Read&& read) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    read(text);
  } catch (const proprio::codegen::Error&) {
  }
  return 0;
}
