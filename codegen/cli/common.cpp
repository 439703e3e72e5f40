#include <charconv>
#include <cmath>
#include <iostream>

#include <nlohmann/json.hpp>

#include "cli_common.hpp"
#include "proprio/codegen/error.hpp"

namespace proprio::cli {

codegen::FemModel load_model(const std::string& robot_file, codegen::RobotSpec* robot_out, const codegen::MeshOptions& mesh) {
  codegen::FemModel model = codegen::load_model(robot_file, robot_out, show_progress, mesh);
  show_progress("");
  return model;
}

std::optional<double> read_number(const std::string& text) {
  double v = 0.0;
  const char* begin = text.data() + (text.size() > 1 && text[0] == '+' ? 1 : 0);
  const char* end = text.data() + text.size();
  const auto res = std::from_chars(begin, end, v);
  if (res.ec != std::errc() || res.ptr != end || begin == end) return std::nullopt;
  return v;
}

double parse_number(const std::string& text, const std::string& what) {
  const std::optional<double> v = read_number(text);
  if (!v || !std::isfinite(*v)) throw codegen::Error(what + ": expected a finite number, got '" + text + "'");
  return *v;
}

Eigen::Vector3d parse_vec3(const std::string& text, const std::string& what) {
  const auto c1 = text.find(','), c2 = c1 == std::string::npos ? c1 : text.find(',', c1 + 1);
  if (c2 == std::string::npos || text.find(',', c2 + 1) != std::string::npos)
    throw codegen::Error(what + ": expected three comma-separated numbers x,y,z, got '" + text + "'");
  const std::string part[3] = {text.substr(0, c1), text.substr(c1 + 1, c2 - c1 - 1), text.substr(c2 + 1)};
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) {
    const std::optional<double> x = read_number(part[i]);
    if (!x) throw codegen::Error(what + ": expected three comma-separated numbers x,y,z, got '" + text + "'");
    if (!std::isfinite(*x)) throw codegen::Error(what + ": values must be finite, got '" + text + "'");
    v[i] = *x;
  }
  return v;
}

std::pair<std::string, std::string> split_assignment(const std::string& text, const std::string& what) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == text.size())
    throw codegen::Error(what + ": expected NAME=VALUE, got '" + text + "'");
  return {text.substr(0, eq), text.substr(eq + 1)};
}

void check_displacement(const codegen::FemModel& model, double displacement, const std::string& what) {
  if (!std::isfinite(displacement))
    throw codegen::Error(what + " is not finite: the loads are beyond what double precision holds (make them smaller)");
  const auto& X = model.mesh.nodes;
  const double size = (X.rowwise().maxCoeff() - X.rowwise().minCoeff()).maxCoeff();
  if (displacement > 0.2 * size)
    std::cerr << "proprio: warning: " << what << " " << displacement << " m is " << std::lround(100 * displacement / size)
              << " % of the body's size (" << size
              << " m): beyond 20 % the linear model is outside its range (docs/fem.md, \"Range\")\n";
}

nlohmann::json to_json(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }
nlohmann::json to_json(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

}  // namespace proprio::cli
