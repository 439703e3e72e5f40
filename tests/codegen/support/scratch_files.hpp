#pragma once
// Files for tests that write output folders: a fresh folder per test and process, and a file's
// bytes.
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace proprio::test {

/// An empty folder <tmp>/<program>_<pid>/<test>, removed first if an earlier run left it.
inline std::filesystem::path scratch_folder(const std::string& program, const std::string& test) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / (program + "_" + std::to_string(::getpid())) / test;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

inline std::string read_text(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

}  // namespace proprio::test
