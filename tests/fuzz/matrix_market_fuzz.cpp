// The Matrix Market reader (codegen/src/io/matrix_market.cpp) on arbitrary bytes. It reads files,
// so each input goes through one file of this process's own.
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "fuzz_main.hpp"
#include "proprio/codegen/matrix_market.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::filesystem::path file =
      std::filesystem::temp_directory_path() / ("proprio_fuzz_" + std::to_string(::getpid()) + ".mtx");
  return fuzz_one(data, size, [](const std::string& text) {
    std::ofstream(file, std::ios::binary | std::ios::trunc) << text;
    (void)proprio::codegen::read_matrix_market(file);
  });
}
