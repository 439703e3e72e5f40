// proprio modes ROBOT.yaml --count K [--json]: natural frequencies of the clamped model.
#include <iostream>

#include "cli.hpp"
#include "proprio/codegen/modes.hpp"

namespace proprio::cli {

void add_modes_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("modes", "Natural frequencies of the clamped model");
  auto robot_file = std::make_shared<std::string>();
  auto count = std::make_shared<int>(6);
  auto json = std::make_shared<bool>(false);
  cmd->add_option("robot", *robot_file, "robot file (YAML)")->required();
  const auto mesh = add_mesh_options(*cmd);
  cmd->add_option("--count", *count, "number of modes")->check(whole_number(1));
  cmd->add_flag("--json", *json, "print JSON");
  cmd->callback([=] {
    const codegen::FemModel model = load_model(*robot_file, nullptr, *mesh);
    show_progress("computing " + std::to_string(*count) + " modes");
    const codegen::Modes modes = codegen::lowest_modes(model.K, model.M, *count);
    show_progress("");
    const Eigen::VectorXd f = modes.frequencies_hz();
    if (*json) {
      std::cout << nlohmann::json{{"frequencies_hz", to_json(f)}}.dump(2) << "\n";
      return;
    }
    for (Eigen::Index i = 0; i < f.size(); ++i) std::cout << "mode " << i + 1 << ": " << f(i) << " Hz\n";
  });
}

}  // namespace proprio::cli
