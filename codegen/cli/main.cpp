// proprio: the offline toolchain's command line. `proprio --help` lists the sub-commands;
// proprio::cli::run() (app.cpp) is the program.
#include "run.hpp"

int main(int argc, char** argv) { return proprio::cli::run(argc, argv); }
