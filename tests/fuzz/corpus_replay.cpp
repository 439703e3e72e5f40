// The committed seed corpus as a regression test of the default (gcc) build: every file under the
// folders given goes once through a fuzz target's entry point, compiled here under the name
// proprio_fuzz_<target> (CMakeLists.txt). A reader must return or throw
// proprio::codegen::Error (fuzz_one() swallows it); a crash or another exception ends the run
// with a non-zero status, naming the file. No fuzzing and no sanitizers: docs/fuzzing.md.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

extern "C" int proprio_fuzz_robot_file(const std::uint8_t* data, std::size_t size);
extern "C" int proprio_fuzz_stl(const std::uint8_t* data, std::size_t size);
extern "C" int proprio_fuzz_matrix_market(const std::uint8_t* data, std::size_t size);
extern "C" int proprio_fuzz_recordings(const std::uint8_t* data, std::size_t size);

namespace {

using Target = int (*)(const std::uint8_t*, std::size_t);

Target target_named(const std::string& name) {
  if (name == "robot_file") return proprio_fuzz_robot_file;
  if (name == "stl") return proprio_fuzz_stl;
  if (name == "matrix_market") return proprio_fuzz_matrix_market;
  if (name == "recordings") return proprio_fuzz_recordings;
  return nullptr;
}

}  // namespace

int main(int argc, char** argv) {
  const Target target = argc >= 3 ? target_named(argv[1]) : nullptr;
  if (target == nullptr) {
    std::fprintf(stderr, "usage: %s robot_file|stl|matrix_market|recordings FOLDER...\n", argv[0]);
    return 2;
  }
  std::vector<std::filesystem::path> inputs;
  for (int a = 2; a < argc; ++a)
    for (const auto& entry : std::filesystem::recursive_directory_iterator(argv[a]))
      if (entry.is_regular_file()) inputs.push_back(entry.path());
  if (inputs.empty()) {
    std::fprintf(stderr, "%s: no input under the folders given\n", argv[1]);
    return 1;
  }
  for (const auto& file : inputs) {
    std::ifstream in(file, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    // A copy of its own, as libFuzzer gives: a reader that reads past the end reads past this.
    const std::vector<std::uint8_t> data(bytes.begin(), bytes.end());
    try {
      target(data.data(), data.size());
    } catch (const std::exception& e) {
      std::fprintf(stderr, "%s: %s: an exception other than codegen::Error escaped: %s\n", argv[1], file.c_str(), e.what());
      return 1;
    }
  }
  std::printf("%s: %zu inputs, each returned or threw codegen::Error\n", argv[1], inputs.size());
  return 0;
}
