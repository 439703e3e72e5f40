#pragma once
// The helpers the sub-commands share (common.cpp), declared without CLI11 so that common.cpp
// compiles without it; cli.hpp includes this header.
#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <utility>

#include "proprio/codegen/fem.hpp"
#include "proprio/codegen/printable.hpp"
#include "proprio/codegen/progress.hpp"
#include "proprio/codegen/robot.hpp"

namespace proprio::cli {

/// codegen::load_model with its stages on the progress line (cleared at the end).
codegen::FemModel load_model(const std::string& robot_file, codegen::RobotSpec* robot_out, const codegen::MeshOptions& mesh);

/// The whole of `text` as a number (std::from_chars; a leading '+' allowed), nullopt if it is not
/// one. NaN and infinities are numbers here: the callers say whether they are allowed.
std::optional<double> read_number(const std::string& text);
/// `text` as a finite number; throws codegen::Error naming `what` otherwise.
double parse_number(const std::string& text, const std::string& what);
/// "x,y,z" -> vector; throws codegen::Error naming `what` on a malformed value.
Eigen::Vector3d parse_vec3(const std::string& text, const std::string& what);
/// "NAME=value" -> (NAME, value); throws codegen::Error naming `what`.
std::pair<std::string, std::string> split_assignment(const std::string& text, const std::string& what);

/// Throws codegen::Error unless `displacement` (m, the largest of `what`) is finite; prints a
/// warning on stderr when it exceeds 20 % of the body's size (the largest side of the mesh's
/// bounding box): the linear model's range (docs/fem.md, "Range").
void check_displacement(const codegen::FemModel& model, double displacement, const std::string& what);

nlohmann::json to_json(const Eigen::VectorXd& v);
nlohmann::json to_json(const Eigen::Vector3d& v);

using codegen::printable;
using codegen::show_progress;

}  // namespace proprio::cli
