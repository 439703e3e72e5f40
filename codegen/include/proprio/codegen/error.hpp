#pragma once
// Offline errors. The offline toolchain throws; the CLI catches at the top, prints the message and
// exits non-zero. Each message names the problem and, where there is one, the file and key.
#include <stdexcept>
#include <string>

#include "proprio/codegen/printable.hpp"

namespace proprio::codegen {

/// Base of every error the offline toolchain reports to the user. The message goes through
/// printable() (printable.hpp): the paths, names and values it quotes reach a terminal as text,
/// whoever prints it.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(printable(message)) {}
};

/// A robot file that is unreadable, has a missing/unknown key or a value out of range.
class RobotFileError : public Error {
 public:
  using Error::Error;
};

/// A geometry or mesh that cannot be meshed or is invalid (inverted, degenerate, disconnected,
/// non-watertight STL, unreadable .msh).
class MeshError : public Error {
 public:
  using Error::Error;
};

/// A model that cannot be assembled as asked (no clamped node, a region that selects nothing, ...).
class ModelError : public Error {
 public:
  using Error::Error;
};

}  // namespace proprio::codegen
