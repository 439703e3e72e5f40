// proprio simulate ROBOT.yaml --duration S --seed N --out DIR [--sensor-log FILE] [--force-log FILE]
// [--markers FILE [--marker-sites FILE|auto:N] [--marker-noise M]] [--pressure-ramp P,S] [--max-time S]
// [--max-memory GB] [--json]: full-order PMI ground
// truth under random band-limited contact forces and chamber pressures (algorithm: simulate.hpp,
// RandomInputOptions; files: docs/simulate-output.md), and the synthetic twin of a recording
// (docs/recordings.md).
#include <charconv>
#include <iostream>

#include "cli.hpp"
#include "proprio/codegen/registration.hpp"
#include "proprio/codegen/simulate.hpp"

namespace proprio::cli {

void add_simulate_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("simulate", "Full-order PMI simulation under random band-limited inputs");
  auto robot_file = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto req = std::make_shared<codegen::SimulateRequest>();
  auto moving = std::make_shared<double>(0.0);
  auto json = std::make_shared<bool>(false);
  req->inputs.duration = 1.0;
  cmd->add_option("robot", *robot_file, "robot file (YAML)")->required();
  const auto mesh = add_mesh_options(*cmd);
  cmd->add_option("--duration", req->inputs.duration, "simulated time (s)")->check(finite_number(0.0, Bound::exclusive));
  cmd->add_option("--seed", req->inputs.seed, "random seed (same seed, same inputs)")->check(whole_number(0));
  cmd->add_option("--out", *out, "output folder")->required();
  cmd->add_option("--force-rms", req->inputs.force_rms, "RMS of each force component (N); 0 = automatic")
      ->check(finite_number(0.0, Bound::inclusive));
  cmd->add_option("--force-cutoff", req->inputs.force_cutoff_hz, "force band limit (Hz)")->check(finite_number(0.0, Bound::exclusive));
  cmd->add_option("--force-highpass", req->inputs.force_highpass_hz,
                  "also high-pass the force here (Hz, below --force-cutoff): a band-pass, energy at the higher modes")
      ->check(finite_number(0.0, Bound::exclusive));
  cmd->add_option("--pressure-max", req->inputs.pressure_max, "chamber pressures lie in [0, this] (Pa)")
      ->check(finite_number(0.0, Bound::inclusive));
  cmd->add_option("--pressure-cutoff", req->inputs.pressure_cutoff_hz, "pressure band limit (Hz)")->check(finite_number(0.0, Bound::exclusive));
  auto ramp = std::make_shared<std::vector<double>>();
  cmd->add_option("--pressure-ramp", *ramp,
                  "P_MAX,SECONDS: every chamber ramps from 0 to P_MAX Pa over SECONDS, then holds (quasi-static)")
      ->delimiter(',')
      ->expected(2)
      ->check(finite_number(0.0, Bound::exclusive));
  cmd->add_option("--move-contact", *moving, "move the contact to the next case every this many s (0 = stay)")
      ->check(finite_number(0.0, Bound::inclusive));
  auto cases = std::make_shared<std::vector<std::string>>();
  cmd->add_option("--case", *cases, "contact case the force presses (repeatable: the cases --move-contact visits; default all, or the first)");
  cmd->add_option("--snapshots", req->snapshot_count, "about this many full-field snapshots (0 = none)")
      ->check(whole_number(0));
  cmd->add_option("--sensor-log", req->sensor_log,
                  "also write the raw IMU and pressure log a robot would record (docs/recordings.md)");
  cmd->add_option("--force-log", req->force_log, "also write the true contact force as a force sensor's log");
  auto sites = std::make_shared<std::string>("auto:10");
  cmd->add_option("--markers", req->markers, "also write marker trajectories (TRC for .trc, else CSV; sites to FILE.sites)");
  cmd->add_option("--marker-sites", *sites, "marker sites: a marker-sites file, or auto:N spread over the surface")
      ->capture_default_str();
  cmd->add_option("--marker-noise", req->marker_noise, "standard deviation of each marker coordinate (m)")
      ->capture_default_str()
      ->check(finite_number(0.0, Bound::inclusive));
  cmd->add_option("--marker-rate", req->marker_rate, "marker frames per second (0 = every sample)")
      ->check(finite_number(0.0, Bound::inclusive))
      ->capture_default_str();
  cmd->add_option("--marker-missing", req->marker_missing, "fraction of marker cells left empty (occlusions)")
      ->check(finite_number(0.0, Bound::inclusive, 0.9))
      ->capture_default_str();
  auto camera = std::make_shared<std::vector<double>>();
  cmd->add_option("--camera", *camera,
                  "DEG,METRES: write the markers in a camera frame turned DEG about a random axis and METRES away (seed + 3)")
      ->delimiter(',')
      ->expected(2)
      ->check(finite_number(0.0, Bound::inclusive));
  auto max_gb = std::make_shared<double>(req->max_bytes / 1e9);
  cmd->add_option("--max-memory", *max_gb, "refuse a run whose record is estimated above this many GB (docs/simulate-output.md, \"Limits\")")
      ->check(finite_number(0.0, Bound::exclusive, 1e6))
      ->capture_default_str();
  cmd->add_option("--max-time", req->max_seconds, "refuse a run estimated to step longer than this many s (docs/simulate-output.md, \"Limits\")")
      ->check(finite_number(0.0, Bound::exclusive, 1e9))
      ->capture_default_str();
  cmd->add_flag("--json", *json, "print JSON");
  cmd->callback([=] {
    codegen::RobotSpec robot;
    const codegen::FemModel model = load_model(*robot_file, &robot, *mesh);
    req->inputs.switch_period = *moving;
    req->max_bytes = *max_gb * 1e9;
    for (const std::string& c : *cases) req->inputs.contact_schedule.push_back(model.contact_index(c));
    if (!camera->empty()) req->camera_to_model = codegen::random_camera((*camera)[0], (*camera)[1], req->inputs.seed + 3);
    if (!ramp->empty()) {
      req->inputs.pressure_max = (*ramp)[0];
      req->inputs.pressure_ramp = (*ramp)[1];
    }
    if (sites->rfind("auto:", 0) == 0) {
      const std::string count = sites->substr(5);
      int n = 0;
      const auto [end, ec] = std::from_chars(count.data(), count.data() + count.size(), n);
      if (ec != std::errc() || end != count.data() + count.size() || n < 3)
        throw codegen::Error("--marker-sites " + *sites + ": auto:N needs a whole number N >= 3");
      req->marker_sites = codegen::spread_marker_sites(model, n);
    } else {
      req->marker_sites = codegen::read_marker_sites(*sites);
    }
    show_progress("simulating " + robot.name);
    const codegen::SimulateSummary s = codegen::simulate_to_directory(robot, model, *req, *out);
    show_progress("");
    check_displacement(model, s.max_probe_displacement, "the largest probe displacement");
    nlohmann::json files = nlohmann::json::array();
    for (const auto& f : s.files) files.push_back(f.string());
    nlohmann::json j = {{"robot", robot.name}, {"dir", s.dir.string()}, {"n", s.n}, {"steps", s.steps},
                              {"dt", s.dt}, {"force_rms_n", s.force_rms},
                              {"max_probe_displacement_m", s.max_probe_displacement},
                              {"final_energy_j", s.final_energy}, {"setup_time_s", s.setup_time_s},
                              {"wall_time_s", s.wall_time_s}, {"step_time_us", s.step_time_us},
                              {"estimate", {{"steps", s.estimate.steps}, {"memory_bytes", s.estimate.bytes},
                                            {"step_nonzeros", s.estimate.nonzeros}, {"wall_time_s", s.estimate.seconds}}},
                              {"files", files}};
    if (!req->markers.empty()) j["camera_to_model"] = codegen::to_json(s.camera_to_model);
    if (*json) {
      std::cout << j.dump(2) << "\n";
      return;
    }
    std::cout << robot.name << ": " << s.steps << " PMI steps of " << s.dt << " s on " << s.n << " dof, "
              << s.step_time_us << " us/step; force RMS " << s.force_rms << " N, largest probe displacement "
              << s.max_probe_displacement << " m; " << s.files.size() << " files in " << printable(s.dir.string()) << "\n";
  });
}

}  // namespace proprio::cli
