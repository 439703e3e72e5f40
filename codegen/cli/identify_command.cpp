// proprio identify ROBOT.yaml --markers FILE --marker-sites FILE --inputs FILE [--force-log FILE --case NAME]
// [--rest FILE] [--stage static|dynamic|both] [--fix NAME=VALUE ...] [--marker-noise M] --out DIR [--json]:
// the material fitted to motion-capture markers (thesis chapter 5, MATH.md §10; identify.hpp),
// written as DIR/identified.yaml, DIR/report.json, DIR/residuals.csv and .png (docs/identify.md).
#include <filesystem>
#include <fstream>
#include <iostream>

#include "cli.hpp"
#include "proprio/codegen/identify.hpp"
#include "proprio/codegen/plot.hpp"
#include "proprio/codegen/registration.hpp"

namespace proprio::cli {

void add_identify_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("identify", "Fit the material (E, nu, rho, Rayleigh damping) to motion-capture markers");
  auto robot_file = std::make_shared<std::string>();
  auto markers = std::make_shared<std::string>();
  auto sites = std::make_shared<std::string>();
  auto inputs = std::make_shared<std::string>();
  auto force_log = std::make_shared<std::string>();
  auto force_case = std::make_shared<std::string>();
  auto rest = std::make_shared<std::string>();
  auto stage = std::make_shared<std::string>("both");
  auto fixes = std::make_shared<std::vector<std::string>>();
  auto out = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  auto options = std::make_shared<codegen::IdentifyOptions>();
  cmd->add_option("robot", *robot_file, "robot file (YAML): its material is the prior and the fit's start")->required();
  const auto mesh = add_mesh_options(*cmd);
  cmd->add_option("--markers", *markers, "marker record (TRC or CSV, camera frame; frame 0 at rest unless --rest)")->required();
  cmd->add_option("--rest", *rest, "marker record of the robot at rest, no inputs, same camera: the registration's rest frame");
  cmd->add_option("--marker-sites", *sites, "the markers' sites on the body (marker-sites file)")->required();
  cmd->add_option("--inputs", *inputs, "sensor log whose chamber pressures drive the model")->required();
  cmd->add_option("--force-log", *force_log, "force sensor log (N, model frame) pressing contact case --case");
  cmd->add_option("--case", *force_case, "the contact case the force sensor presses");
  cmd->add_option("--stage", *stage, "static (quasi-static record) | dynamic (random actuation) | both")
      ->capture_default_str();
  cmd->add_option("--fix", *fixes, "hold a parameter at a value, NAME=VALUE (repeatable; names as in report.json)");
  cmd->add_option("--marker-noise", options->marker_noise, "marker coordinate noise (m); 0 = estimated")
      ->check(finite_number(0.0, Bound::inclusive))
      ->capture_default_str();
  cmd->add_option("--holdout", options->holdout_fraction, "fraction of the last frames held out of the fit")
      ->check(finite_number(0.0, Bound::inclusive, 0.9))
      ->capture_default_str();
  cmd->add_option("--identifiable-fraction", options->identifiable_fraction,
                  "a parameter whose standard deviation exceeds this fraction of its value is held at its prior")
      ->check(finite_number(0.0, Bound::exclusive))
      ->capture_default_str();
  cmd->add_option("--out", *out, "output folder")->required();
  cmd->add_flag("--json", *json, "print report.json");
  cmd->callback([=] {
    codegen::RobotSpec robot;
    const codegen::FemModel model = load_model(*robot_file, &robot, *mesh);
    options->stage = codegen::parse_identify_stage(*stage);
    for (const std::string& f : *fixes) {
      const auto [name, value] = split_assignment(f, "--fix");
      options->fixed[name] = parse_number(value, "--fix " + name);
    }
    codegen::IdentificationRecord record;
    show_progress("reading " + *markers);
    record.markers = codegen::read_markers(*markers);
    record.sites = codegen::read_marker_sites(*sites);
    if (!rest->empty()) record.rest = codegen::read_markers(*rest);
    record.inputs = codegen::read_sensor_log(*inputs, robot);
    if (!force_log->empty()) {
      if (force_case->empty()) throw codegen::Error("--force-log needs --case NAME: the contact case it presses");
      record.force = codegen::read_force_log(*force_log);
      record.force_case = *force_case;
    } else if (!force_case->empty()) {
      throw codegen::Error("--case " + *force_case + " needs --force-log FILE");
    }
    show_progress("identifying " + robot.name);
    const codegen::IdentificationResult r = codegen::identify(robot, model, record, *options);
    show_progress("");
    const std::filesystem::path dir = *out;
    std::filesystem::create_directories(dir);
    codegen::write_identified_robot(*robot_file, r.material, dir / "identified.yaml");
    const nlohmann::json report = codegen::identification_report(r);
    std::ofstream(dir / "report.json") << report.dump(2) << "\n";
    std::ofstream res(dir / "residuals.csv");
    res << "t,marker_rms_m,fitted\n";
    for (std::size_t f = 0; f < r.frame_t.size(); ++f)
      res << r.frame_t[f] << "," << (std::isfinite(r.frame_rms_m[f]) ? std::to_string(r.frame_rms_m[f]) : "") << ","
          << (r.frame_fitted[f] ? 1 : 0) << "\n";
    if (!res) throw codegen::Error((dir / "residuals.csv").string() + ": cannot be written");
    codegen::Curve fitted{"fitted frames", {}, {}, "points pt 7 ps 0.3"}, held{"held-out frames", {}, {}, "points pt 7 ps 0.3"};
    for (std::size_t f = 0; f < r.frame_t.size(); ++f) {
      if (!std::isfinite(r.frame_rms_m[f])) continue;
      codegen::Curve& c = r.frame_fitted[f] ? fitted : held;
      c.x.push_back(r.frame_t[f]);
      c.y.push_back(1e3 * r.frame_rms_m[f]);
    }
    try {
      codegen::plot(dir, "residuals", robot.name + ": marker error of the identified model", "t (s)",
                    {{"RMS marker error (mm)", {fitted, held}}});
    } catch (const codegen::Error& e) {
      std::cerr << "proprio identify: warning: no residual plot: " << printable(e.what()) << "\n";  // the results stand
    }
    if (*json) {
      std::cout << report.dump(2) << "\n";
      return;
    }
    for (const codegen::IdentifiedParameter& p : r.parameters) {
      std::cout << p.name << " = " << p.value;
      if (p.fixed) std::cout << " (fixed)";
      else if (p.identifiable) std::cout << " [" << p.ci95_lo << ", " << p.ci95_hi << "] (" << p.stage << ")";
      else if (!p.stage.empty()) std::cout << " (not identifiable from this record: held at the prior)";
      else std::cout << " (not estimated by this stage: the prior)";
      std::cout << "\n";
    }
    for (const codegen::ModalDamping& d : r.modal_damping)
      std::cout << "mode at " << d.frequency_hz << " Hz: damping ratio " << d.damping_ratio << "\n";
    std::cout << "marker RMS " << r.marker_rms_m << " m (held out " << r.holdout_marker_rms_m << " m), registration RMS "
              << r.registration_rms_m << " m, " << r.time_s << " s; wrote " << printable((dir / "identified.yaml").string()) << "\n";
  });
}

}  // namespace proprio::cli
