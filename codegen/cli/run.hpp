#pragma once
// The `proprio` program as a function (app.cpp), for main.cpp and for tests that run it in-process.

namespace proprio::cli {

/// Parses `argv` (argv[0] the program's name), runs the sub-command, prints its output on
/// stdout and its errors on stderr, and returns the exit status: 0; 1 for an error the offline
/// toolchain reports (codegen::Error); 3 for an internal error; CLI11's status for a command line
/// it refuses (105 for a value out of range).
int run(int argc, const char* const* argv);

}  // namespace proprio::cli
