// proprio static ROBOT.yaml --force CONTACT=fx,fy,fz [--pressure CHAMBER=Pa] --probe x,y,z [--json]
// Static displacement K u = A_e f + B_p p (MATH.md §1 with x'' = x' = 0) at a probe point,
// interpolated with the shape functions of the element that contains it.
#include <iostream>
#include <limits>

#include "cli.hpp"
#include "proprio/codegen/error.hpp"

namespace proprio::cli {

void add_static_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("static", "Static displacement at a probe point under contact forces and pressures");
  auto robot_file = std::make_shared<std::string>();
  auto forces = std::make_shared<std::vector<std::string>>();
  auto pressures = std::make_shared<std::vector<std::string>>();
  auto probe = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  cmd->add_option("robot", *robot_file, "robot file (YAML)")->required();
  const auto mesh = add_mesh_options(*cmd);
  cmd->add_option("--force", *forces, "contact force CONTACT=fx,fy,fz in N (repeatable)");
  cmd->add_option("--pressure", *pressures, "chamber pressure CHAMBER=Pa (repeatable)");
  cmd->add_option("--probe", *probe, "probe point x,y,z in m")->required();
  cmd->add_flag("--json", *json, "print JSON");
  cmd->callback([=] {
    const codegen::FemModel model = load_model(*robot_file, nullptr, *mesh);
    const Eigen::Vector3d point = parse_vec3(*probe, "--probe");
    Eigen::VectorXd load = Eigen::VectorXd::Zero(model.n());
    for (const auto& f : *forces) {
      const auto [name, value] = split_assignment(f, "--force");
      load += model.contacts[model.contact_index(name)].A_e * parse_vec3(value, "--force " + name);
    }
    for (const auto& p : *pressures) {
      const auto [name, value] = split_assignment(p, "--pressure");
      load += model.B_p.col(model.chamber_index(name)) * parse_number(value, "--pressure " + name + " (Pa)");
    }
    const codegen::SparseMatrix probe_rows = codegen::point_interpolation(model, point);
    const Eigen::VectorXd u = model.K_factor()->solve(load);
    const Eigen::Vector3d d = probe_rows * u;
    check_displacement(model, u.allFinite() ? d.norm() : std::numeric_limits<double>::infinity(), "the displacement at the probe");
    if (*json) {
      std::cout << nlohmann::json{{"probe", to_json(point)}, {"displacement", to_json(d)}}.dump(2) << "\n";
    } else {
      std::cout << "displacement at (" << point.transpose() << ") m: " << d.transpose() << " m\n";
    }
  });
}

}  // namespace proprio::cli
