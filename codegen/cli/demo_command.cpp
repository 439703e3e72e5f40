// proprio demo [--out DIR] [--quick]: the main job on the built-in robots (examples/robots):
// mesh, assemble, natural modes, balanced reduction per contact case with its errors against the
// full model, and a full-order PMI simulation under random inputs; a summary on the terminal and
// in DIR/summary.json.
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "cli.hpp"
#include "proprio/codegen/modes.hpp"
#include "proprio/codegen/reduce.hpp"
#include "proprio/codegen/simulate.hpp"

#ifndef PROPRIO_ROBOTS_DIR
#error "PROPRIO_ROBOTS_DIR must name the folder of the built-in robot files"
#endif

namespace proprio::cli {
namespace {

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

nlohmann::json run_robot(const std::filesystem::path& file, const std::filesystem::path& out, bool quick) {
  const auto t0 = std::chrono::steady_clock::now();
  codegen::RobotSpec robot;
  const codegen::FemModel model = load_model(file.string(), &robot);
  const double t_model = seconds_since(t0);

  progress(robot.name + ": natural modes");
  const Eigen::VectorXd f = codegen::lowest_modes(model.K, model.M, 3).frequencies_hz();

  codegen::RobotReductionOptions options = codegen::robot_reduction_options(robot);
  if (quick && model.contacts.size() > 2) options.cases = {model.contacts.front().name, model.contacts.back().name};
  const auto t1 = std::chrono::steady_clock::now();
  const codegen::ReductionResult reduced = codegen::reduce_robot(model, options, [&](std::string_view stage, double x) {
    progress(robot.name + ": " + std::string(stage) + " " + std::to_string(static_cast<int>(100 * x)) + "%");
  });
  const double t_reduce = seconds_since(t1);
  codegen::write_reduction_file(out / (robot.name + ".reduction.json"), codegen::make_reduction_file(reduced, model));

  codegen::SimulateRequest sim;
  sim.inputs.duration = quick ? 0.2 : 2.0;
  sim.inputs.seed = 1;
  sim.snapshot_count = quick ? 2 : 40;
  progress(robot.name + ": full-order simulation");
  const codegen::SimulateSummary s = codegen::simulate_to_directory(robot, model, sim, out / robot.name);
  progress("");

  nlohmann::json cases = nlohmann::json::array();
  for (const auto& c : reduced.cases)
    cases.push_back({{"case", c.case_name}, {"r", c.r}, {"route", c.route}, {"energy_retained", c.energy_retained},
                     {"freq_error_max", c.freq_error_max}, {"time_error_rel_rms", c.time_error_rel_rms}});
  return {{"robot", robot.name},
          {"n_dof", model.n()},
          {"nodes", model.mesh.node_count()},
          {"elements", model.mesh.element_count()},
          {"first_frequencies_hz", to_json(f)},
          {"model_time_s", t_model},
          {"reduction_time_s", t_reduce},
          {"cases", cases},
          {"simulation",
           {{"steps", s.steps}, {"dt", s.dt}, {"force_rms_n", s.force_rms},
            {"max_probe_displacement_m", s.max_probe_displacement}, {"step_time_us", s.step_time_us}}}};
}

}  // namespace

void add_demo_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("demo", "The end-to-end demo on the built-in robots (bar, PneuNet)");
  auto out = std::make_shared<std::string>("demo-out");
  auto quick = std::make_shared<bool>(false);
  cmd->add_option("--out", *out, "output folder");
  cmd->add_flag("--quick", *quick, "a short run (used by the tests)");
  cmd->callback([=] {
    const std::filesystem::path dir(*out);
    std::filesystem::create_directories(dir);
    nlohmann::json summary = {{"studies", nlohmann::json::array()}};
    for (const char* name : {"bar", "pneunet"}) {
      const nlohmann::json study = run_robot(std::filesystem::path(PROPRIO_ROBOTS_DIR) / (std::string(name) + ".yaml"), dir, *quick);
      summary["studies"].push_back(study);
      std::cout << study["robot"].get<std::string>() << ": " << study["n_dof"] << " dof, first modes "
                << study["first_frequencies_hz"].dump() << " Hz; model " << study["model_time_s"].get<double>()
                << " s, reduction " << study["reduction_time_s"].get<double>() << " s\n";
      for (const auto& c : study["cases"])
        std::cout << "  case " << c["case"].get<std::string>() << ": r = " << c["r"] << ", energy "
                  << c["energy_retained"].get<double>() << ", freq error " << c["freq_error_max"].get<double>()
                  << ", time error " << c["time_error_rel_rms"].get<double>() << "\n";
      const auto& s = study["simulation"];
      std::cout << "  full-order PMI: " << s["steps"] << " steps, " << s["step_time_us"].get<double>()
                << " us/step, largest IMU-site displacement " << s["max_probe_displacement_m"].get<double>() << " m\n";
    }
    std::ofstream(dir / "summary.json") << summary.dump(2) << "\n";
    std::cout << "wrote " << (dir / "summary.json").string() << "\n";
  });
}

}  // namespace proprio::cli
