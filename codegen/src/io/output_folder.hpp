#pragma once
// Internal (offline): the rule of every writer into an output folder (`simulate --out`, `export
// --out`): nothing is written through a symbolic link, which could point out of the folder.
#include <filesystem>
#include <string>

#include "proprio/codegen/error.hpp"

namespace proprio::codegen::detail {

/// Throws Error ("`who`: ...") if `file`, or a folder between `dir` and it, is a symbolic link.
/// `file` lies inside `dir`; `dir` itself is the user's choice and may be a link.
inline void check_inside(const std::filesystem::path& dir, const std::filesystem::path& file, const std::string& who) {
  std::filesystem::path step = dir;
  for (const auto& part : file.lexically_relative(dir)) {
    step /= part;
    if (std::filesystem::is_symlink(std::filesystem::symlink_status(step)))
      throw Error(who + ": '" + step.string() + "' is a symbolic link: nothing is written through one, it could lead out of '" +
                  dir.string() + "'; remove it");
  }
}

}  // namespace proprio::codegen::detail
