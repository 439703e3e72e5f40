// The Matrix Market reader (codegen/src/io/matrix_market.cpp) on arbitrary bytes. It reads files,
// so each input goes through one file of this process's own, removed when the process ends.
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <system_error>

#include "fuzz_main.hpp"
#include "proprio/codegen/matrix_market.hpp"

namespace {

struct InputFile {
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() / ("proprio_fuzz_" + std::to_string(::getpid()) + ".mtx");
  ~InputFile() {
    std::error_code ignored;
    std::filesystem::remove(path, ignored);
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const InputFile file;
  return fuzz_one(data, size, [](const std::string& text) {
    std::ofstream(file.path, std::ios::binary | std::ios::trunc) << text;
    (void)proprio::codegen::read_matrix_market(file.path);
  });
}
