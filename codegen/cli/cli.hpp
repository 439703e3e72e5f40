#pragma once
// The `proprio` program: one sub-command per file, each registering itself on the CLI11 app.
// Offline code throws proprio::codegen::Error; main() turns it into a message and exit code 1.
#include <CLI/CLI.hpp>
#include <Eigen/Core>
#include <iosfwd>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "proprio/codegen/fem.hpp"
#include "proprio/codegen/progress.hpp"
#include "proprio/codegen/robot.hpp"

namespace proprio::cli {

void add_mesh_command(CLI::App& app);
void add_static_command(CLI::App& app);
void add_modes_command(CLI::App& app);
void add_simulate_command(CLI::App& app);
void add_export_command(CLI::App& app);
void add_reduce_command(CLI::App& app);
void add_place_command(CLI::App& app);
void add_generate_command(CLI::App& app);

/// codegen::load_model with its stages on the progress line (cleared at the end).
codegen::FemModel load_model(const std::string& robot_file, codegen::RobotSpec* robot_out = nullptr);

/// "x,y,z" -> vector; throws codegen::Error naming `what` on a malformed value.
Eigen::Vector3d parse_vec3(const std::string& text, const std::string& what);
/// "NAME=value" -> (NAME, value); throws codegen::Error naming `what`.
std::pair<std::string, std::string> split_assignment(const std::string& text, const std::string& what);

nlohmann::json to_json(const Eigen::VectorXd& v);
nlohmann::json to_json(const Eigen::Vector3d& v);

using codegen::show_progress;

}  // namespace proprio::cli
