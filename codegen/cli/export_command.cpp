// proprio export ROBOT.yaml --case NAME --out DIR: the clamped model of one contact case in Matrix
// Market format plus model.json, for checking our numbers in MATLAB, Octave or SciPy.
#include <iostream>

#include "cli.hpp"
#include "proprio/codegen/matrix_market.hpp"

namespace proprio::cli {

void add_export_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("export", "Write M, K, A_e, B_p (Matrix Market) and model.json for one contact case");
  auto robot_file = std::make_shared<std::string>();
  auto case_name = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  cmd->add_option("robot", *robot_file, "robot file (YAML)")->required();
  const auto mesh = add_mesh_options(*cmd);
  cmd->add_option("--case", *case_name, "contact case name")->required();
  cmd->add_option("--out", *out, "output folder")->required();
  cmd->add_flag("--json", *json, "print JSON");
  cmd->callback([=] {
    codegen::RobotSpec robot;
    const codegen::FemModel model = load_model(*robot_file, &robot, *mesh);
    const codegen::ExportedFiles f = codegen::export_model(model, *case_name, *out, robot.name);
    const nlohmann::json j = {{"robot", robot.name}, {"case", *case_name}, {"n", model.n()},
                              {"files", {{"M", f.M.string()}, {"K", f.K.string()}, {"A_e", f.A_e.string()},
                                         {"B_p", f.B_p.string()}, {"model", f.model_json.string()}}}};
    if (*json)
      std::cout << j.dump(2) << "\n";
    else
      std::cout << "wrote " << printable(f.M.string()) << ", " << printable(f.K.string()) << ", " << printable(f.A_e.string())
                << ", " << printable(f.B_p.string()) << ", " << printable(f.model_json.string()) << "\n";
  });
}

}  // namespace proprio::cli
