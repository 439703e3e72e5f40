// proprio::cli::run(): the `proprio` program's command line, its sub-commands and its exit
// statuses, as a function so that tests run it in their own process (main.cpp calls it).
#include <exception>
#include <iostream>

#include "cli.hpp"
#include "run.hpp"
#include "proprio/codegen/error.hpp"
#include "proprio/codegen/printable.hpp"

namespace proprio::cli {

int run(int argc, const char* const* argv) {
  CLI::App app{"proprio: FEM models, balanced model reduction and real-time estimator generation for soft robots"};
  app.require_subcommand(1);
  app.footer("The end-to-end demo on the built-in robots is a program of its own: proprio-demo (docs/demo.md).");
  add_mesh_command(app);
  add_static_command(app);
  add_modes_command(app);
  add_simulate_command(app);
  add_export_command(app);
  add_reduce_command(app);
  add_place_command(app);
  add_generate_command(app);
  add_identify_command(app);
  add_estimate_command(app);
  // Every message quotes the user's text (paths, names, option values) through printable(): a
  // control character in a file name reaches the terminal as an escape, not as a command.
  app.failure_message([](const CLI::App* a, const CLI::Error& e) {
    std::string text = codegen::printable(e.what()) + "\n";
    if (a->get_help_ptr() != nullptr) text += "Run with " + a->get_help_ptr()->get_name() + " for more information.\n";
    return text;
  });
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const codegen::Error& e) {
    std::cerr << "proprio: error: " << codegen::printable(e.what()) << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "proprio: internal error: " << codegen::printable(e.what()) << "\n";
    return 3;
  }
  return 0;
}

}  // namespace proprio::cli
