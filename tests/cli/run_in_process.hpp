#pragma once
// Test support: the `proprio` program run in the test's own process (proprio::cli::run(), what
// main() calls), with its stdout and stderr collected together: a process start and the loading
// of its libraries cost more than most cases.
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "run.hpp"
#include "support/run_program.hpp"

namespace proprio::test {

/// `proprio ARGS...`: its exit status and what it printed (gmsh's watchdog, which ends the
/// process, is tested in a death test).
inline Result run_proprio(std::vector<std::string> args) {
  args.insert(args.begin(), "proprio");
  std::vector<const char*> argv;
  for (const std::string& a : args) argv.push_back(a.c_str());
  std::ostringstream out;
  std::streambuf* const cout = std::cout.rdbuf(out.rdbuf());
  std::streambuf* const cerr = std::cerr.rdbuf(out.rdbuf());
  Result r;
  r.exit_code = proprio::cli::run(static_cast<int>(argv.size()), argv.data());
  std::cout.rdbuf(cout);
  std::cerr.rdbuf(cerr);
  r.out = out.str();
  return r;
}

}  // namespace proprio::test
