#pragma once
// Files for tests that write: a fresh temporary folder that is removed when the test is done, and
// a file's bytes.
#include <stdlib.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

namespace proprio::test {

/// A new empty folder <tmp>/<prefix>_XXXXXX (mkdtemp: its own for each test and process, also
/// when several build trees run their tests at once), removed with everything in it when the
/// object is destroyed, also when the test fails. PROPRIO_KEEP_SCRATCH=1 in the environment keeps
/// it, to look at what a failing test wrote.
class ScratchFolder {
 public:
  explicit ScratchFolder(const std::string& prefix) {
    std::string pattern = (std::filesystem::temp_directory_path() / (prefix + "_XXXXXX")).string();
    std::vector<char> name(pattern.begin(), pattern.end());
    name.push_back('\0');
    if (::mkdtemp(name.data()) == nullptr) throw std::runtime_error("cannot make a temporary folder " + pattern);
    path_ = name.data();
  }
  ~ScratchFolder() {
    const char* keep = std::getenv("PROPRIO_KEEP_SCRATCH");
    if (keep != nullptr && std::string(keep) == "1") return;
    std::error_code ignored;  // a destructor does not throw; what it cannot remove stays
    std::filesystem::remove_all(path_, ignored);
  }
  ScratchFolder(const ScratchFolder&) = delete;
  ScratchFolder& operator=(const ScratchFolder&) = delete;

  const std::filesystem::path& path() const { return path_; }
  operator const std::filesystem::path&() const { return path_; }  // NOLINT: used as the path it is
  std::filesystem::path operator/(const std::filesystem::path& p) const { return path_ / p; }
  std::string string() const { return path_.string(); }

 private:
  std::filesystem::path path_;
};

/// Writes `text` to `file` (its folders made first); returns `file`.
inline std::filesystem::path write_file(const std::filesystem::path& file, const std::string& text) {
  std::filesystem::create_directories(file.parent_path());
  std::ofstream(file, std::ios::binary) << text;
  return file;
}

inline std::string read_text(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

}  // namespace proprio::test
