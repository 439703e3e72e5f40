// proprio estimate ROBOT.yaml --log FILE|- [--case NAME [--strategy S] | --moving [--force-scale N]]
//                  [--model-error] [--pressure-noise PA] [--heading-drift RAD] [--markers FILE --marker-sites FILE]
//                  [--force-log FILE] [--rest FILE] [--tilt-gain G] [--out DIR] [--vtu-frames N] [--json]
// Replay (docs/replay.md): a recorded sensor log through the online raw-IMU helper and the
// run-time-sized estimator of one contact case, or of the moving contact, built from the same
// reduction as `proprio generate`'s types (replay.hpp); with markers and a force log, the estimates
// checked against them.
#include <fstream>
#include <iostream>

#include "cli.hpp"
#include "proprio/codegen/replay.hpp"

namespace proprio::cli {

void add_estimate_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("estimate", "Replay a sensor log through the estimator of one contact case or the moving contact");
  auto robot_file = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto req = std::make_shared<codegen::ReplayRequest>();
  auto json = std::make_shared<bool>(false);
  auto strategy = std::make_shared<std::string>();
  cmd->add_option("robot", *robot_file, "robot file (YAML)")->required();
  const auto mesh = add_mesh_options(*cmd);
  cmd->add_option("--log", req->log, "sensor log (docs/recordings.md); - reads standard input and writes estimates to standard output")
      ->required();
  cmd->add_option("--case", req->contact_case, "contact case to estimate (default: the robot's only case)");
  cmd->add_flag("--moving", req->moving, "the moving contact between every contact case (MovingContactEstimator), instead of --case");
  cmd->add_option("--force-scale", req->force_scale_n,
                  "--moving: the contact forces' scale (N; default: the generator's force scale, docs/replay.md)")
      ->check(finite_number(0.0, Bound::exclusive));
  cmd->add_flag("--model-error", req->noise.model_error, "add the generated model error to R (docs/codegen.md, \"Model error\")");
  cmd->add_option("--pressure-noise", req->noise.pressure_noise_pa,
                  "the pressure readings' noise sigma (Pa): Q_z += sigma^2 Ap Ap^T (default 0: none)")
      ->check(finite_number(0.0, Bound::inclusive));
  cmd->add_option("--heading-drift", req->noise.heading_drift_rad,
                  "the IMUs' heading drift sigma (rad) added to R (default 0: none; the demo's bar: 0.05)")
      ->check(finite_number(0.0, Bound::inclusive));
  cmd->add_option("--strategy", *strategy,
                  "AugmentedKalman or StaticLeastSquares (default: StaticLeastSquares without chambers, AugmentedKalman with)");
  cmd->add_option("--markers", req->markers, "motion-capture markers (TRC or CSV) to check the shape against");
  cmd->add_option("--marker-sites", req->marker_sites, "the markers' sites on the body (marker-sites file)");
  cmd->add_option("--force-log", req->force_log, "force sensor's log (t, fx, fy, fz) on the contact case");
  cmd->add_option("--rest", req->rest, "a sensor log of the robot at rest: the IMUs' rest orientations, for a log that starts deformed");
  cmd->add_option("--tilt-gain", req->tilt_gain, "the IMU attitude filters' tilt correction gain (1/s; the demo's PneuNet: 0.5)")
      ->check(finite_number(0.0, Bound::inclusive))
      ->capture_default_str();
  cmd->add_option("--out", *out, "output folder (estimates.csv, report.json, ...); with --log -, report.json only");
  cmd->add_option("--vtu-frames", req->vtu_frames, "about this many estimated shapes in shapes.pvd (0 = none)")
      ->check(whole_number(0))
      ->capture_default_str();
  cmd->add_flag("--json", *json, "print report.json");
  cmd->callback([=] {
    if (!strategy->empty()) req->strategy = codegen::parse_replay_strategy(*strategy);
    const bool stream = req->log == "-";
    if (stream && (!req->markers.empty() || !req->marker_sites.empty() || !req->force_log.empty()))
      throw codegen::Error("--log -: --markers, --marker-sites and --force-log need a log file (they are compared after the run)");
    if (!stream && out->empty()) throw codegen::Error("--out DIR is required with a log file");
    codegen::RobotSpec robot;
    const codegen::FemModel model = load_model(*robot_file, &robot, *mesh);
    codegen::GenerateOptions options;  // the robot file's reduction, as `proprio generate`
    options.progress = [](std::string_view stage, double) { show_progress(std::string(stage)); };
    // the case is checked before the reduction's seconds are spent
    const std::string contact_case = codegen::replay_case(robot, *req);
    if (!req->moving) req->contact_case = contact_case;
    // no header is written, so the source bytes (hashed into a banner) are not needed
    const codegen::GeneratedRobot g = codegen::generate(robot, model, {}, options);
    show_progress("");
    codegen::ReplaySummary s;
    if (stream) {
      s = codegen::replay_stream(g, *req, std::cin, "<stdin>", std::cout);
      if (!out->empty()) {
        std::filesystem::create_directories(*out);
        std::ofstream f(std::filesystem::path(*out) / "report.json");
        if (!(f << codegen::replay_report_json(s) << "\n")) throw codegen::Error(*out + "/report.json: cannot write");
      }
      if (*json) std::cerr << codegen::replay_report_json(s) << "\n";  // stdout carries the estimates
      return;
    }
    s = codegen::replay_to_directory(g, model, *req, *out);
    for (const std::string& w : s.warnings) std::cerr << "proprio estimate: warning: " << w << "\n";
    if (*json) {
      std::cout << codegen::replay_report_json(s) << "\n";
      return;
    }
    std::cout << s.samples << " samples of " << (req->moving ? "the moving contact" : "case " + s.contact_case) << " (" << s.strategy
              << "), " << s.realtime_factor << "x real time, NIS mean " << s.nis_mean;
    if (s.switches) std::cout << ", " << *s.switches << " moves";
    if (s.case_accuracy) std::cout << ", case right in " << *s.case_accuracy << " of " << s.case_samples << " force samples";
    if (s.marker_rms_m) std::cout << ", marker RMS " << *s.marker_rms_m << " m";
    if (s.force_rms_error_n) std::cout << ", force RMS error " << *s.force_rms_error_n << " N (" << *s.force_rel_rms_error << ")";
    std::cout << "\nwrote";
    for (const auto& f : s.files) std::cout << " " << printable(f.string());
    std::cout << "\n";
  });
}

}  // namespace proprio::cli
