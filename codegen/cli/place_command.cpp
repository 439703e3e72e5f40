// proprio place ROBOT.yaml --count M [--objective observability|identification] [--candidates surface|FILE]
//               [--case NAME] [--json]
// IMU placement (MATH.md §7, §11): M sites maximizing the smallest singular value of the
// observability gramian of (A1, H U_1), worst case over the chosen contact cases (default: all),
// or, for identification, the worst pair's separation among sets meeting the rank condition.
// Reports the chosen set's case separations (confusable_pairs) either way.
#include <fstream>
#include <map>
#include <sstream>
#include <iostream>

#include "cli.hpp"
#include "proprio/codegen/emit.hpp"
#include "proprio/codegen/error.hpp"
#include "proprio/codegen/reduce.hpp"
#include "proprio/codegen/sensors.hpp"

namespace proprio::cli {
namespace {

// A candidates file: one site "x y z" (or "x,y,z") per line, '#' starts a comment.
std::vector<Eigen::Vector3d> read_candidates(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw codegen::Error("--candidates: cannot read '" + file + "'");
  std::vector<Eigen::Vector3d> sites;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    line = line.substr(0, line.find('#'));
    for (char& c : line)
      if (c == ',') c = ' ';
    std::istringstream s(line);
    Eigen::Vector3d p;
    std::string rest;
    if (!(s >> p.x())) continue;  // blank line
    if (!(s >> p.y() >> p.z()) || (s >> rest))
      throw codegen::Error(file + ":" + std::to_string(number) + ": expected three numbers x y z");
    sites.push_back(p);
  }
  if (sites.empty()) throw codegen::Error("--candidates: '" + file + "' lists no site");
  return sites;
}

nlohmann::json sites_json(const std::vector<Eigen::Vector3d>& sites) {
  nlohmann::json j = nlohmann::json::array();
  for (const auto& s : sites) j.push_back(to_json(s));
  return j;
}

}  // namespace

void add_place_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("place", "Choose IMU sites that maximize observability (MATH.md §7)");
  auto robot_file = std::make_shared<std::string>();
  auto count = std::make_shared<int>(2);
  auto candidates = std::make_shared<std::string>("surface");
  auto max_candidates = std::make_shared<int>(120);
  auto cases = std::make_shared<std::vector<std::string>>();
  auto json = std::make_shared<bool>(false);
  auto objective = std::make_shared<codegen::PlacementObjective>(codegen::PlacementObjective::observability);
  cmd->add_option("robot", *robot_file, "robot file (YAML)")->required();
  const auto mesh = add_mesh_options(*cmd);
  cmd->add_option("--count", *count, "number of IMUs")->required()->check(whole_number(1));
  cmd->add_option("--candidates", *candidates, "'surface' (sampled surface nodes) or a file of x y z lines");
  cmd->add_option("--max-candidates", *max_candidates, "surface candidates to sample")->check(whole_number(1));
  cmd->add_option("--objective", *objective, "observability (MATH.md §7, default) or identification (MATH.md §11)")
      ->transform(CLI::CheckedTransformer(std::map<std::string, codegen::PlacementObjective>{
          {"observability", codegen::PlacementObjective::observability},
          {"identification", codegen::PlacementObjective::identification}}));
  cmd->add_option("--case", *cases, "contact case to place for (repeatable; default: all)");
  cmd->add_flag("--json", *json, "print JSON");
  cmd->callback([=] {
    codegen::RobotSpec robot;
    const codegen::FemModel model = load_model(*robot_file, &robot, *mesh);
    codegen::RobotReductionOptions options = codegen::robot_reduction_options(robot);
    options.cases = *cases;
    options.compute_errors = false;
    show_progress("reducing " + robot.name);
    const codegen::ReductionResult reduced = codegen::reduce_robot(model, options);
    // Static responses K^-1 A_e f0 at the generator's force scale in the most compliant direction
    // (docs/codegen.md), for the case separations of MATH.md §11.
    const codegen::DefaultNoise noise;
    const auto Kf = model.K_factor();
    const double displacement = noise.force_scale_fraction * codegen::robot_length(model);
    std::vector<codegen::PlacementCase> placement_cases;
    std::vector<std::string> names;
    for (const auto& m : reduced.models) {
      const Eigen::MatrixXd Phi = Kf->solve(Eigen::MatrixXd(model.contacts[static_cast<std::size_t>(model.contact_index(m.name))].A_e));
      const Eigen::VectorXd f0 = codegen::static_force_scales(model, Phi, displacement, "contact case '" + m.name + "'");
      placement_cases.push_back({m.U1, codegen::discretize(m).A1, Phi * f0.minCoeff()});
      names.push_back(m.name);
    }
    const auto sites = *candidates == "surface" ? codegen::surface_candidates(model, *max_candidates)
                                                : read_candidates(*candidates);
    show_progress("placing " + std::to_string(*count) + " IMUs among " + std::to_string(sites.size()) + " candidates");
    const codegen::Placement placed = codegen::place_imus(model, placement_cases, *count, sites, true, *objective,
                                                          noise.orientation_std_rad);
    const codegen::SparseMatrix H = codegen::imu_measurement_matrix(model, placed.plates);
    std::vector<Eigen::MatrixXd> responses;
    for (const auto& c : placement_cases) responses.push_back(H * c.static_response);
    const auto separations = codegen::case_separations(
        responses, codegen::plate_noise_variances(placed.plates, noise.orientation_std_rad).asDiagonal().toDenseMatrix());
    show_progress("");
    nlohmann::json alternatives = nlohmann::json::array();
    for (const auto& [alt, sigma] : placed.alternatives)
      alternatives.push_back({{"sites", sites_json(alt)}, {"sigma_min", sigma}});
    nlohmann::json observability = nlohmann::json::array();
    for (std::size_t k = 0; k < reduced.models.size(); ++k) {
      const auto& m = reduced.models[k];
      const auto d = codegen::discretize(m);
      const auto rep = codegen::analyze_observability(codegen::imu_measurement_matrix(model, placed.plates) * m.U1, d.A1, d.Af);
      observability.push_back({{"case", m.name}, {"r", m.r}, {"hu1_rank", rep.hu1_rank},
                               {"observable", rep.observable()}, {"summary", rep.describe()}});
    }
    nlohmann::json out = {{"robot", robot.name},
                          {"objective", *objective == codegen::PlacementObjective::identification ? "identification" : "observability"},
                          {"sites", sites_json(placed.sites)}, {"sigma_min", placed.sigma_min},
                          {"rank_condition", placed.rank_condition}, {"alternatives", alternatives},
                          {"candidates", sites.size()}, {"observability", observability}};
    out.update(nlohmann::json::parse(codegen::separations_json(separations, names)));
    if (*json) {
      std::cout << out.dump(2) << "\n";
      return;
    }
    std::cout << robot.name << ": " << *count << " IMUs, sigma_min " << placed.sigma_min << "\n";
    for (const auto& s : placed.sites) std::cout << "  at " << s.transpose() << "\n";
    for (const auto& o : observability) std::cout << "  " << o["case"].get<std::string>() << ": " << o["summary"].get<std::string>() << "\n";
    if (!separations.empty()) {
      const auto& w = separations.front();
      std::cout << "  worst pair " << names[static_cast<std::size_t>(w.a)] << " / " << names[static_cast<std::size_t>(w.b)]
                << ": separation " << w.separation << " (MATH.md §11; below " << codegen::kConfusableSeparation
                << " the pair is confusable), " << out["confusable_pairs"].size() << " confusable pair(s)\n";
    }
  });
}

}  // namespace proprio::cli
