// The robot-file parser (codegen/src/robot/) on arbitrary bytes.
#include "fuzz_main.hpp"
#include "proprio/codegen/robot.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return fuzz_one(data, size, [](const std::string& text) { (void)proprio::codegen::parse_robot(text, "/nonexistent"); });
}
