// proprio-demo, bar studies (thesis §4.1): the static estimator of MATH.md §5 on one contact
// segment (demo_bar_moving.cpp: the contact moving between segments).
// The estimators are the committed generated types proprio::robots::bar::seg<k>.
#include <iostream>

#include "demo_bar.hpp"

#ifndef PROPRIO_ROBOTS_DIR
#error "PROPRIO_ROBOTS_DIR must name the folder of the built-in robot files"
#endif

namespace proprio::demo {
namespace {
using StaticEstimator = Estimator<StudyCase, StudySensors, NoiseFor<StudyCase, StudySensors>, strategies::StaticLeastSquares>;
}  // namespace

double force_rms_for(const RobotRun& run, const std::vector<int>& cases, double fraction) {
  const Eigen::Vector3d lo = run.model.mesh.nodes.rowwise().minCoeff(), hi = run.model.mesh.nodes.rowwise().maxCoeff();
  return codegen::auto_force_rms(run.model, cases, fraction * bar::info::length / (hi - lo).norm());
}

codegen::InputSeries bar_inputs(std::vector<int> schedule, double force_rms, double duration, double switch_period,
                                std::uint64_t seed) {
  codegen::RandomInputOptions o;
  o.duration = duration;
  o.dt = bar::info::dt;
  o.seed = seed;
  o.force_rms = force_rms;
  // Quasi-static loading (the static estimator's premise, MATH.md §5): the force's band stays a
  // decade below the bar's first natural frequency (1.5 Hz), with a 4th-order roll-off (-80 dB
  // at 1.5 Hz: a 2nd-order one leaks enough that the 3 %-damped mode rings visibly). The
  // process is stationary from t = 0 (warm-up) and the bar starts at its static equilibrium
  // (run_ground_truth), so no start-up transient sets it vibrating either.
  o.force_cutoff_hz = kForceCutoffHz;
  o.force_filter_order = 4;
  o.warmup = 20.0 / kForceCutoffHz;
  o.ramp = 0.0;
  o.contact_schedule = std::move(schedule);
  o.switch_period = switch_period;
  if (switch_period > 0.0) {
    // A moving contact presses: a mean force of kMovingMeanOverRms x the random part's RMS, in the
    // bending plane (x, y; the bar's axis is z), moved to the next segment over kMovingTaperS (0:
    // abruptly; with a lift-off and landing over 1 s, sessions 4-12, the bar did not ring but the
    // load was near zero at each change, docs/demo.md).
    o.force_mean = Eigen::Vector3d(1, 1, 0) * (kMovingMeanOverRms * force_rms / std::sqrt(2.0));
    o.switch_taper = kMovingTaperS;
  }
  return codegen::RandomInputs(o).generate(0);
}

StudyResult bar_static_study(const RobotRun& run, const Settings& s) {
  const double duration = s.quick ? 2.0 : 8.0;
  const double force_rms = force_rms_for(run, {StudyCase::contact_case}, 0.05);
  const codegen::InputSeries inputs = bar_inputs({StudyCase::contact_case}, force_rms, duration, 0.0, s.seeds.bar_static_inputs);
  const auto [visible, snr] = visible_force_directions<StudyCase, StudySensors>(force_rms);
  const codegen::ReducedModel& red = run.reduced.at(StudyCase::name);
  const Eigen::MatrixXd& Phi = run.Phi.at(StudyCase::name);

  StaticLeastSquaresOptions options;
  options.lambda = StudySensors::lambda;
  const auto noise = with_heading_drift<bar::info, StudyCase, StudySensors>(default_noise<StudyCase, StudySensors>());
  auto est = std::make_unique<StaticEstimator>(noise, options);
  // Consistency (MATH.md §11): the displacement rows' residual y_d - H U_1 xi^, whitened by the
  // estimator's R_d, is chi-square with 6m - r degrees of freedom when R_d is right (least
  // squares fits r of the 6m rows; the prior lambda Kr shrinks the fit a little).
  constexpr int nd = 6 * StudySensors::imus;
  const Eigen::LLT<Eigen::MatrixXd> Rd(noise.R().bottomRightCorner(nd, nd));
  const Eigen::MatrixXd HU1 = StudySensors::HU1();
  if (est->status() != Status::ok) throw codegen::Error(std::string("bar static estimator: ") + to_string(est->status()));
  ImuFrontEnd<bar::info, StudySensors> imu(run.model, s.seeds.bar_static_imu);
  imu.level_on_first_sample();  // the run starts at the static equilibrium (bar_inputs)

  const int tip = nearest_node(run.model, Eigen::Vector3d(0, 0, bar::info::length));
  Trace tr;
  tr.dt = inputs.dt;
  ShapeSeries vtu(run.model, s.out / "bar", "static_shapes");
  const long vtu_every = std::lround((s.quick ? 0.25 : 0.1) / inputs.dt);
  Eigen::VectorXd xhat(run.model.n()), xproj(run.model.n());
  run_ground_truth(run.model, inputs, [&](long k, const Eigen::VectorXd& x, const Eigen::VectorXd& v, const Eigen::VectorXd& a) {
    const auto& y = imu.measure(x, v, a, inputs.dt);
    Status st = Status::ok;
    tr.latency_ns.push_back(timed_ns([&] { st = est->step(y, imu.mask()); }));
    tr.status.push_back(static_cast<int>(st));
    tr.nis.push_back(Rd.matrixL().solve(Eigen::VectorXd(y.tail(nd) - HU1 * est->xi())).squaredNorm());
    xhat.noalias() = red.U1 * est->xi();
    const Eigen::Vector3d f = StudyCase::force_basis() * est->force();  // contact x, y, z (MATH.md §7)
    xproj.noalias() = Phi * f;
    tr.t.push_back(inputs.time(k));
    tr.force_true.push_back(inputs.force.col(k));
    tr.force_est.push_back(f);
    tr.shape_err2.push_back((x - xhat).squaredNorm());
    tr.shape_err2_projected.push_back((x - xproj).squaredNorm());
    tr.shape_norm2.push_back(x.squaredNorm());
    tr.probe_true.push_back(node_displacement(run.model, tip, x));
    tr.probe_est.push_back(node_displacement(run.model, tip, xhat));
    tr.probe_projected.push_back(node_displacement(run.model, tip, xproj));
    if (k % vtu_every == 0) vtu.add(inputs.time(k), k, x, xproj);
  }, /*from_static_equilibrium=*/true);
  vtu.finish();

  StudyResult res;
  const int nodes = run.model.n() / 3;
  nlohmann::json j = {{"study", "bar_static"},
                      {"robot", "bar"},
                      {"n_dof", run.model.n()},
                      {"case", StudyCase::name},
                      {"r", StudyCase::r},
                      {"imus", StudySensors::imus},
                      {"estimator", "StaticLeastSquares (3.4) + disturbance projection (3.5)"},
                      {"duration_s", duration},
                      {"settling_s", s.settle_s},
                      {"force_cutoff_hz", kForceCutoffHz},
                      {"force_direction_snr", std::vector<double>(snr.data(), snr.data() + snr.size())}};
  const nlohmann::json shape = shape_metrics(tr, nodes, s.settle_s), projected = shape_metrics(tr, nodes, s.settle_s, true);
  j.update(shape);
  j["projected_shape_rel_rms_error"] = projected["shape_rel_rms_error"];
  j.update(force_metrics(tr.force_true, tr.force_est, visible, tr.dt, s.settle_s));
  j["step_latency_ns_median"] = median(tr.latency_ns);
  j.update(nis_metrics(tr, nd - StudyCase::r, s.settle_s));
  double tip_max = 0.0, tip2 = 0.0;
  for (const auto& u : tr.probe_true) tip_max = std::max(tip_max, u.norm()), tip2 += u.squaredNorm();
  j["tip_displacement_max_over_length"] = tip_max / bar::info::length;
  j["tip_displacement_rms_over_length"] = std::sqrt(tip2 / static_cast<double>(tr.probe_true.size())) / bar::info::length;
  j["vtu"] = (std::filesystem::path("bar") / "static_shapes.pvd").string();

  // Figures (thesis Figs 4.3-4.6).
  const std::filesystem::path fig = s.out / "figures";
  std::vector<double> err, err_proj;
  for (std::size_t k = 0; k < tr.t.size(); ++k) {
    err.push_back(std::sqrt(tr.shape_err2[k] / nodes) * 1e3);
    err_proj.push_back(std::sqrt(tr.shape_err2_projected[k] / nodes) * 1e3);
  }
  res.figures.push_back(plot(fig, "fig4_3_bar_state_error", "Bar, static estimator: shape error over time (RMS over nodes)", "t (s)",
                             {{"error (mm)", {{"least squares U_1 xi^", tr.t, err}, {"projected Phi f^", tr.t, err_proj}}}}));
  std::vector<Panel> noisy, smooth, force;
  const char* axis[3] = {"x", "y", "z"};
  for (int c = 0; c < 2; ++c) {  // the bending directions; the axial one is tiny
    auto mm = [&](const std::vector<Eigen::Vector3d>& v) {
      std::vector<double> o = component(v, c);
      for (double& e : o) e *= 1e3;
      return o;
    };
    noisy.push_back({std::string("tip u_") + axis[c] + " (mm)", {{"full order", tr.t, mm(tr.probe_true)}, {"estimate (3.4)", tr.t, mm(tr.probe_est)}}});
    smooth.push_back({std::string("tip u_") + axis[c] + " (mm)", {{"full order", tr.t, mm(tr.probe_true)}, {"projected (3.5)", tr.t, mm(tr.probe_projected)}}});
  }
  for (int c = 0; c < 3; ++c)
    force.push_back({std::string("f_") + axis[c] + " (N)", {{"truth", tr.t, component(tr.force_true, c)}, {"estimate", tr.t, component(tr.force_est, c)}}});
  res.figures.push_back(plot(fig, "fig4_4_bar_noisy_estimate", "Bar: least-squares shape estimate before projection (tip)", "t (s)", noisy));
  res.figures.push_back(plot(fig, "fig4_5_bar_projected_estimate", "Bar: shape estimate after projection on the disturbance space (tip)", "t (s)", smooth));
  res.figures.push_back(plot(fig, "fig4_6_bar_force", std::string("Bar: contact force on ") + StudyCase::name, "t (s)", force));

  std::ostringstream md;
  md << "## Bar, static estimator (thesis §4.1)\n\n"
     << "Full-order PMI model (" << run.model.n() << " dof) loaded on contact segment `" << StudyCase::name
     << "` by a random force (" << fmt(force_rms) << " N RMS per component, band-limited to " << kForceCutoffHz
     << " Hz, a decade below the first natural frequency); " << StudySensors::imus << " IMUs (MPU-9250 noise), generated type `bar::"
     << StudyCase::name << "` (r = " << StudyCase::r << "). Tip displacement up to "
     << fmt(100 * j["tip_displacement_max_over_length"].get<double>()) << " % of the length. Force errors are over the "
     << visible.cols() << " force directions the IMUs see above their noise (signal-to-noise "
     << j["force_direction_snr"].dump() << "; docs/demo.md): the axial force barely rotates any IMU.\n\n"
     << "| quantity | value |\n|---|---|\n"
     << "| shape relative RMS error, least squares (3.4) | " << fmt(j["shape_rel_rms_error"].get<double>()) << " |\n"
     << "| shape relative RMS error, projected (3.5) | " << fmt(j["projected_shape_rel_rms_error"].get<double>()) << " |\n"
     << "| shape RMS error per node | " << fmt(1e3 * j["shape_rms_error_m"].get<double>()) << " mm |\n"
     << "| force relative RMS error (observable directions) | " << fmt(j["force_rel_rms_error"]["total"].get<double>()) << " |\n"
     << "| force RMS error | " << fmt(j["force_rms_error_n"].get<double>()) << " N |\n"
     << "| force delay | " << fmt(j["force_delay_ms"].get<double>()) << " ms |\n"
     << "| step latency, median | " << fmt(j["step_latency_ns_median"].get<double>()) << " ns |\n\n"
     << "![state error](figures/fig4_3_bar_state_error.png)\n![noisy](figures/fig4_4_bar_noisy_estimate.png)\n"
     << "![projected](figures/fig4_5_bar_projected_estimate.png)\n![force](figures/fig4_6_bar_force.png)\n\n"
     << "True and estimated (projected) shapes for ParaView: `bar/static_shapes.pvd`.\n\n";
  res.summary = j;
  res.report = md.str();
  return res;
}

std::size_t bar_case_count() { return bar::cases::count; }

std::vector<StudyResult> run_bar_studies(const Settings& s) {
  const std::vector<int>& all = s.seeds.schedule;
  const std::vector<int> schedule(all.begin(), all.begin() + static_cast<std::ptrdiff_t>(std::min<std::size_t>(all.size(), s.quick ? 2 : 6)));
  const double period = 2.0;  // s per segment
  const RobotRun run = load_robot_run(std::filesystem::path(PROPRIO_ROBOTS_DIR) / "bar.yaml", {StudyCase::name});
  check_generated_is_current(run, bar::info::source_hash, bar::info::n, StudyCase::name, StudyCase::U1_out(),
                             output_nodes<bar::info>());
  std::vector<StudyResult> out;
  codegen::show_progress("bar: static estimator study");
  out.push_back(bar_static_study(run, s));
  codegen::show_progress("bar: moving-contact study");
  out.push_back(bar_moving_contact_study(run, s, schedule, period));
  codegen::show_progress("");
  return out;
}

}  // namespace proprio::demo
