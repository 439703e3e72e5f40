// proprio generate ROBOT.yaml --out DIR [--json] [--check] [--no-full] [--lambda L] [--allow-unobservable]
//                  [--route R] [--ritz-tolerance T] [--instantiate CASE:STRATEGY ...] [--estimators-source FILE]
// Robot file -> fixed-size C++ model types per contact case (docs/codegen.md). With --check,
// nothing is written: the headers under DIR are compared numerically with a fresh generation
// (exit status 1 and the first difference when they are not current, or when the robot's folder
// holds a file this generation would not write).
#include <algorithm>
#include <fstream>
#include <iostream>
#include <iterator>
#include <optional>

#include "cli.hpp"
#include "proprio/codegen/emit.hpp"

namespace proprio::cli {

void add_generate_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("generate", "Generate fixed-size C++ model, sensor-set and case-list types for a robot");
  auto robot_file = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  auto check = std::make_shared<bool>(false);
  auto no_full = std::make_shared<bool>(false);
  auto allow = std::make_shared<bool>(false);
  auto lambda = std::make_shared<std::optional<double>>();
  auto tolerance = std::make_shared<double>(1e-9);
  auto route = std::make_shared<std::string>();
  auto ritz_tolerance = std::make_shared<std::optional<double>>();
  auto instantiate = std::make_shared<std::vector<std::string>>();
  auto estimators_source = std::make_shared<std::string>();
  cmd->add_option("robot", *robot_file, "robot file (YAML)")->required();
  const auto mesh = add_mesh_options(*cmd);
  cmd->add_option("--out", *out, "output directory (headers go to DIR/proprio/robots/<robot>/)")->required();
  cmd->add_flag("--json", *json, "print the generation report as JSON");
  cmd->add_flag("--check", *check, "compare DIR's headers with a fresh generation instead of writing");
  cmd->add_option("--tolerance", *tolerance, "--check: relative tolerance on numbers (docs/codegen.md)")
      ->check(finite_number(0.0, Bound::inclusive));
  cmd->add_flag("--no-full", *no_full, "skip the full-shape headers (full/)");
  cmd->add_flag("--allow-unobservable", *allow,
                "emit sensor sets with rank(H U_1) < r marked observable = false instead of failing");
  cmd->add_option("--lambda", *lambda, "lambda of the static estimator (3.4); default r / E_0 (docs/codegen.md)")
      ->check(finite_number(0.0, Bound::inclusive));
  cmd->add_option("--route", *route, "reduction route: auto | dense | ritz (docs/reduction.md)");
  cmd->add_option("--ritz-tolerance", *ritz_tolerance, "Ritz route: relative change of the leading Hankel values accepted")
      ->check(finite_number(0.0, Bound::exclusive));
  cmd->add_option("--instantiate", *instantiate,
                  "also emit the estimators library (estimators.hpp, estimators.cpp) compiling Estimator<CASE, ..., STRATEGY> "
                  "once; CASE * for every case; repeatable (docs/codegen.md)");
  cmd->add_option("--estimators-source", *estimators_source,
                  "write estimators.cpp to FILE instead of DIR/proprio/robots/<robot>/ (a build system's fixed path)");
  cmd->callback([=] {
    codegen::GenerateOptions options;
    if (!route->empty()) options.route = codegen::parse_route(*route);
    options.ritz_tolerance = *ritz_tolerance;
    options.allow_unobservable = *allow;
    options.full_shape = !*no_full;
    options.lambda = *lambda;
    options.mesh = *mesh;
    options.progress = [](std::string_view stage, double fraction) {
      show_progress(std::string(stage) + (fraction > 0 && fraction < 1 ? " " + std::to_string(static_cast<int>(100 * fraction)) + "%" : ""));
    };
    const codegen::GeneratedRobot g = codegen::generate(*robot_file, options);
    std::vector<codegen::EmittedFile> files = codegen::emit_headers(g, options.full_shape);
    std::vector<codegen::EstimatorInstance> instances;
    for (const std::string& text : *instantiate) instances.push_back(codegen::parse_estimator_instance(text));
    std::vector<codegen::EmittedFile> library = codegen::emit_estimators(g, instances);
    if (library.empty() && !estimators_source->empty())
      throw codegen::GenerateError("--estimators-source needs at least one --instantiate CASE:STRATEGY");
    if (!library.empty() && !estimators_source->empty()) {
      // the source goes where the build system expects it (an absolute path, or one relative to the cwd)
      const auto source = std::find_if(library.begin(), library.end(),
                                       [](const codegen::EmittedFile& f) { return f.path.extension() == ".cpp"; });
      if (source == library.end()) throw codegen::GenerateError("internal: the estimators library has no .cpp file");
      source->path = std::filesystem::absolute(*estimators_source).lexically_normal();
    }
    files.insert(files.end(), library.begin(), library.end());
    show_progress("");
    if (*check) {
      bool current = true;
      for (const auto& f : files) {
        const std::filesystem::path target = std::filesystem::path(*out) / f.path;
        std::ifstream in(target, std::ios::binary);
        if (!in) {
          std::cout << printable(target.string()) << ": missing\n";
          current = false;
          continue;
        }
        const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        const codegen::TextComparison c = codegen::compare_generated(text, f.text, *tolerance, 0.0);
        if (!c.same) {
          std::cout << printable(target.string()) << ": differs: " << c.first_difference << "\n";
          current = false;
        }
      }
      for (const auto& extra : codegen::unexpected_files(files, g.robot.name, *out)) {
        std::cout << printable((std::filesystem::path(*out) / extra).string()) << ": not written by this generation (stale or foreign)\n";
        current = false;
      }
      if (!current) throw codegen::GenerateError("generated headers under '" + *out + "' are not current; update with `proprio generate " + *robot_file + " --out " + *out + "`");
      std::cout << files.size() << " headers under " << printable(*out) << " are current\n";
      return;
    }
    const codegen::WrittenFiles written = codegen::write_files(files, g.robot.name, *out);
    for (const auto& stale : written.removed)
      std::cerr << "removed " << printable((std::filesystem::path(*out) / stale).string()) << " (an earlier generation's, not written by this one)\n";
    if (*json) {
      std::cout << codegen::generation_report_json(g) << "\n";
      return;
    }
    for (const auto& c : g.cases)
      std::cout << c.model.name << ": r = " << c.model.r << ", H U_1 rank " << c.observability.hu1_rank
                << (c.observability.observable() ? "" : " (NOT observable)") << ", lambda " << c.lambda
                << (c.steady_state_gain.size() ? "" : ", no steady-state gain (DARE did not settle)") << "\n";
    std::cout << "wrote " << written.written.size() << " files under " << printable((std::filesystem::path(*out) / "proprio/robots" / g.robot.name).string()) << "\n";
  });
}

}  // namespace proprio::cli
