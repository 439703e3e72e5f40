// proprio mesh ROBOT.yaml [--vtu FILE] [--json] [--mesh-time-limit S]: mesh a robot and report its size
// and quality; add_mesh_options(), the meshing options of every sub-command that reads a robot file.
#include <iostream>

#include "cli.hpp"
#include "proprio/codegen/mesh.hpp"
#include "proprio/codegen/vtu.hpp"

namespace proprio::cli {

std::shared_ptr<codegen::MeshOptions> add_mesh_options(CLI::App& cmd) {
  auto options = std::make_shared<codegen::MeshOptions>();
  cmd.add_option("--mesh-time-limit", options->time_limit_s,
                 "seconds gmsh may work before the run is stopped (docs/robot-file.md, \"Limits\")")
      ->check(finite_number(0.0, Bound::exclusive))
      ->capture_default_str();
  return options;
}

void add_mesh_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("mesh", "Mesh a robot: nodes, elements, free dof, quality figures");
  auto robot_file = std::make_shared<std::string>();
  auto vtu = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  cmd->add_option("robot", *robot_file, "robot file (YAML)")->required();
  const auto mesh = add_mesh_options(*cmd);
  cmd->add_option("--vtu", *vtu, "write the mesh to this .vtu file (ParaView)");
  cmd->add_flag("--json", *json, "print JSON");
  cmd->callback([=] {
    codegen::RobotSpec robot;
    const codegen::FemModel model = load_model(*robot_file, &robot, *mesh);
    const codegen::MeshQuality q = codegen::mesh_quality(model.mesh);
    if (!vtu->empty()) codegen::write_vtu(*vtu, model.mesh);
    nlohmann::json out = {
        {"robot", robot.name},
        {"element", model.mesh.element == codegen::ElementType::tet4 ? "tet4" : "tet10"},
        {"nodes", model.mesh.node_count()},
        {"elements", model.mesh.element_count()},
        {"boundary_faces", model.mesh.boundary.cols()},
        {"clamped_nodes", model.clamped_nodes.size()},
        {"dof", model.n()},
        {"contact_cases", model.contacts.size()},
        {"chambers", model.chambers.size()},
        {"quality",
         {{"volume_total_m3", q.total_volume}, {"volume_min_m3", q.min_volume}, {"volume_max_m3", q.max_volume},
          {"edge_min_m", q.min_edge}, {"edge_mean_m", q.mean_edge}, {"edge_max_m", q.max_edge},
          {"radius_ratio_min", q.min_radius_ratio}, {"radius_ratio_mean", q.mean_radius_ratio}}}};
    if (*json) {
      std::cout << out.dump(2) << "\n";
      return;
    }
    std::cout << robot.name << ": " << model.mesh.node_count() << " nodes, " << model.mesh.element_count() << " "
              << out["element"].get<std::string>() << " elements, " << model.n() << " free dof ("
              << model.clamped_nodes.size() << " clamped nodes), " << model.contacts.size() << " contact cases, "
              << model.chambers.size() << " chambers\n"
              << "  volume " << q.total_volume << " m^3, edge " << q.min_edge << " .. " << q.max_edge
              << " m (mean " << q.mean_edge << "), radius ratio min " << q.min_radius_ratio << " mean "
              << q.mean_radius_ratio << "\n";
  });
}

}  // namespace proprio::cli
