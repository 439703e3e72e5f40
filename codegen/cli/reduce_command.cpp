// proprio reduce ROBOT.yaml [--case NAME] [--energy E] [--route auto|dense|ritz] [--out FILE] [--json]
// Position-balanced model reduction of every (or one) contact case (MATH.md §3), with a-posteriori
// errors against the full model; the reduced models are saved in one file per robot.
#include <iostream>
#include <optional>

#include "cli.hpp"
#include "proprio/codegen/reduce.hpp"

namespace proprio::cli {

void add_reduce_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("reduce", "Balanced model reduction per contact case, with errors against the full model");
  auto robot_file = std::make_shared<std::string>();
  auto cases = std::make_shared<std::vector<std::string>>();
  auto energy = std::make_shared<std::optional<double>>();
  auto max_order = std::make_shared<std::optional<int>>();
  auto route = std::make_shared<std::string>("auto");
  auto out = std::make_shared<std::string>();
  auto no_errors = std::make_shared<bool>(false);
  auto json = std::make_shared<bool>(false);
  cmd->add_option("robot", *robot_file, "robot file (YAML)")->required();
  const auto mesh = add_mesh_options(*cmd);
  cmd->add_option("--case", *cases, "contact case (repeatable; default: all)");
  cmd->add_option("--energy", *energy, "retained Hankel-value energy in (0, 1] (default: the robot file's)")
      ->check(finite_number(0.0, Bound::exclusive, 1.0));
  cmd->add_option("--max-order", *max_order, "cap on the reduced order r (default: the robot file's)")
      ->check(whole_number(1));
  cmd->add_option("--route", *route, "auto | dense | ritz (docs/reduction.md)");
  cmd->add_option("--out", *out, "reduction file to write (default: <robot>.reduction.json)");
  cmd->add_flag("--no-errors", *no_errors, "skip the a-posteriori error evaluation");
  cmd->add_flag("--json", *json, "print JSON");
  cmd->callback([=] {
    codegen::RobotSpec robot;
    const codegen::FemModel model = load_model(*robot_file, &robot, *mesh);
    codegen::RobotReductionOptions options = codegen::robot_reduction_options(robot);
    if (*energy) options.reduction.energy = **energy;
    if (*max_order) options.reduction.max_order = **max_order;
    options.reduction.route = codegen::parse_route(*route);
    options.cases = *cases;
    options.compute_errors = !*no_errors;
    const codegen::ReductionResult result = codegen::reduce_robot(
        model, options, [](std::string_view stage, double fraction) {
          show_progress(std::string(stage) + " " + std::to_string(static_cast<int>(100 * fraction)) + "%");
        });
    show_progress("");
    const std::string file = out->empty() ? robot.name + ".reduction.json" : *out;
    codegen::write_reduction_file(file, codegen::make_reduction_file(result, model));
    if (*json) {
      std::cout << codegen::reduction_report_json(result) << "\n";
      return;
    }
    for (const auto& c : result.cases)
      std::cout << c.case_name << ": n = " << c.n << ", r = " << c.r << " (" << c.route << "), energy "
                << c.energy_retained << ", freq error " << c.freq_error_max << ", time error "
                << c.time_error_rel_rms << ", " << c.time_s << " s\n";
    std::cout << "wrote " << printable(file) << "\n";
  });
}

}  // namespace proprio::cli
