#include <sstream>

#include <nlohmann/json.hpp>

#include "cli_common.hpp"
#include "proprio/codegen/error.hpp"

namespace proprio::cli {

codegen::FemModel load_model(const std::string& robot_file, codegen::RobotSpec* robot_out) {
  codegen::FemModel model = codegen::load_model(robot_file, robot_out, show_progress);
  show_progress("");
  return model;
}

Eigen::Vector3d parse_vec3(const std::string& text, const std::string& what) {
  Eigen::Vector3d v;
  std::istringstream in(text);
  char c1 = 0, c2 = 0;
  std::string rest;
  if (!(in >> v.x() >> c1 >> v.y() >> c2 >> v.z()) || c1 != ',' || c2 != ',' || (in >> rest))
    throw codegen::Error(what + ": expected three comma-separated numbers x,y,z, got '" + text + "'");
  if (!v.allFinite()) throw codegen::Error(what + ": values must be finite, got '" + text + "'");
  return v;
}

std::pair<std::string, std::string> split_assignment(const std::string& text, const std::string& what) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == text.size())
    throw codegen::Error(what + ": expected NAME=VALUE, got '" + text + "'");
  return {text.substr(0, eq), text.substr(eq + 1)};
}

nlohmann::json to_json(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }
nlohmann::json to_json(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

}  // namespace proprio::cli
