#pragma once
// Test support: the message of the offline error a call throws, to compare with the exact text.
#include <string>

#include "proprio/codegen/error.hpp"

namespace proprio::codegen::test {

/// The what() of the codegen::Error that `f()` throws, "" if it throws none.
template <class F>
std::string error_message(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace proprio::codegen::test
