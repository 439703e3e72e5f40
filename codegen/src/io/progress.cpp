#include "proprio/codegen/progress.hpp"

#include "proprio/codegen/printable.hpp"

#include <unistd.h>

#include <cstdio>
#include <iostream>

namespace proprio::codegen {

void show_progress(const std::string& message) {
  static const bool tty = isatty(fileno(stderr)) != 0;
  if (tty) std::cerr << "\r\033[2K" << printable(message) << std::flush;
}

}  // namespace proprio::codegen
