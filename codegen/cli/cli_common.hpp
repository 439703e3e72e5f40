#pragma once
// The helpers the sub-commands share (common.cpp), declared without CLI11 so that common.cpp
// compiles without it; cli.hpp includes this header.
#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <utility>

#include "proprio/codegen/fem.hpp"
#include "proprio/codegen/progress.hpp"
#include "proprio/codegen/robot.hpp"

namespace proprio::cli {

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
