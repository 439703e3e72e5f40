// proprio: the offline toolchain's command line. `proprio --help` lists the sub-commands.
#include <exception>
#include <iostream>

#include "cli.hpp"
#include "proprio/codegen/error.hpp"

int main(int argc, char** argv) {
  CLI::App app{"proprio: FEM models, balanced model reduction and real-time estimator generation for soft robots"};
  app.require_subcommand(1);
  app.footer("The end-to-end demo on the built-in robots is a program of its own: proprio-demo (docs/demo.md).");
  proprio::cli::add_mesh_command(app);
  proprio::cli::add_static_command(app);
  proprio::cli::add_modes_command(app);
  proprio::cli::add_simulate_command(app);
  proprio::cli::add_export_command(app);
  proprio::cli::add_reduce_command(app);
  proprio::cli::add_place_command(app);
  proprio::cli::add_generate_command(app);
  proprio::cli::add_identify_command(app);
  proprio::cli::add_estimate_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const proprio::codegen::Error& e) {
    std::cerr << "proprio: error: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "proprio: internal error: " << e.what() << "\n";
    return 3;
  }
  return 0;
}
