// `proprio demo`, bar studies (thesis §4.1): the static estimator of MATH.md §5 on one contact
// segment, then the contact moving between segments, identified by the switching estimator.
// The estimators are the committed generated types proprio::robots::bar::seg<k>.
#include <iostream>

#include "cli.hpp"
#include "demo_estimation.hpp"
#include "proprio/robots/bar/bar.hpp"

#ifndef PROPRIO_ROBOTS_DIR
#error "PROPRIO_ROBOTS_DIR must name the folder of the built-in robot files"
#endif

namespace proprio::cli::demo {
namespace {

namespace bar = proprio::robots::bar;

// The static study's contact case: a segment at 70-80 % of the length, loaded at random.
using StudyCase = bar::seg7;
using StudySensors = bar::seg7_sensors;
using StaticEstimator = Estimator<StudyCase, StudySensors, NoiseFor<StudyCase, StudySensors>, strategies::StaticLeastSquares>;

template <class Model, class Sensors>
using BankEstimator = Estimator<Model, Sensors, NoiseFor<Model, Sensors>, strategies::StaticLeastSquares>;

template <std::size_t I>
using CaseModel = std::tuple_element_t<I, bar::cases::models>;
template <std::size_t I>
using CaseSensors = std::tuple_element_t<I, bar::cases::sensors>;

template <std::size_t I>
BankEstimator<CaseModel<I>, CaseSensors<I>> bank_member() {
  StaticLeastSquaresOptions o;
  o.lambda = CaseSensors<I>::lambda;
  o.compute_likelihood = true;  // projection residual: the identification score (switching.hpp)
  return BankEstimator<CaseModel<I>, CaseSensors<I>>(default_noise<CaseModel<I>, CaseSensors<I>>(), o);
}

template <std::size_t... I>
auto make_bank(std::index_sequence<I...>, const SwitchingOptions& options) {
  using Bank = SwitchingEstimator<bar::cases, BankEstimator<CaseModel<I>, CaseSensors<I>>...>;
  return std::make_unique<Bank>(bank_member<I>()..., options);
}

constexpr double kForceCutoffHz = 0.15;

// Random force amplitude (RMS per component) that bends the bar's tip by `fraction` of its length
// in a static response (codegen::auto_force_rms scales by the bounding-box diagonal).
double force_rms_for(const RobotRun& run, const std::vector<int>& cases, double fraction) {
  const Eigen::Vector3d lo = run.model.mesh.nodes.rowwise().minCoeff(), hi = run.model.mesh.nodes.rowwise().maxCoeff();
  return codegen::auto_force_rms(run.model, cases, fraction * bar::info::length / (hi - lo).norm());
}

// `force_rms` from force_rms_for (one factorization of K per call: computed once per study).
codegen::InputSeries bar_inputs(const Settings& s, std::vector<int> schedule, double force_rms, double duration,
                                double switch_period, std::uint64_t seed) {
  codegen::RandomInputOptions o;
  o.duration = duration;
  o.dt = bar::info::dt;
  o.seed = seed;
  o.force_rms = force_rms;
  // Quasi-static loading (the static estimator's premise, MATH.md §5): the force's band stays a
  // decade below the bar's first natural frequency (1.5 Hz).
  o.force_cutoff_hz = kForceCutoffHz;
  o.ramp = s.settle_s;
  o.contact_schedule = std::move(schedule);
  o.switch_period = switch_period;
  o.switch_taper = 0.02;
  return codegen::RandomInputs(o).generate(0);
}

Eigen::Vector3d node_displacement(const codegen::FemModel& model, int node, const Eigen::VectorXd& x) {
  Eigen::Vector3d u;
  for (int c = 0; c < 3; ++c) {
    const int i = free_dof(model, node, c);
    u[c] = i < 0 ? 0.0 : x[i];
  }
  return u;
}

StudyResult static_study(const RobotRun& run, const Settings& s) {
  const double duration = s.quick ? 2.0 : 8.0;
  const double force_rms = force_rms_for(run, {StudyCase::contact_case}, 0.05);
  const codegen::InputSeries inputs = bar_inputs(s, {StudyCase::contact_case}, force_rms, duration, 0.0, 11);
  const auto [visible, snr] = visible_force_directions<StudyCase, StudySensors>(force_rms);
  const codegen::ReducedModel& red = run.reduced.at(StudyCase::name);
  const Eigen::MatrixXd& Phi = run.Phi.at(StudyCase::name);

  StaticLeastSquaresOptions options;
  options.lambda = StudySensors::lambda;
  auto est = std::make_unique<StaticEstimator>(default_noise<StudyCase, StudySensors>(), options);
  if (est->status() != Status::ok) throw codegen::Error(std::string("bar static estimator: ") + to_string(est->status()));
  ImuFrontEnd<bar::info, StudySensors> imu(run.model, 21);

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
    xhat.noalias() = red.U1 * est->xi();
    xproj.noalias() = Phi * est->force();
    tr.t.push_back(inputs.time(k));
    tr.force_true.push_back(inputs.force.col(k));
    tr.force_est.push_back(est->force());
    tr.shape_err2.push_back((x - xhat).squaredNorm());
    tr.shape_err2_projected.push_back((x - xproj).squaredNorm());
    tr.shape_norm2.push_back(x.squaredNorm());
    tr.probe_true.push_back(node_displacement(run.model, tip, x));
    tr.probe_est.push_back(node_displacement(run.model, tip, xhat));
    tr.probe_projected.push_back(node_displacement(run.model, tip, xproj));
    if (k % vtu_every == 0) vtu.add(inputs.time(k), k, x, xproj);
  });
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

StudyResult moving_contact_study(const RobotRun& run, const Settings& s, const std::vector<int>& schedule, double period) {
  const double duration = period * static_cast<double>(schedule.size());
  const double force_rms = force_rms_for(run, schedule, 0.05);
  const codegen::InputSeries inputs = bar_inputs(s, schedule, force_rms, duration, period, 12);
  ImuFrontEnd<bar::info, StudySensors> imu(run.model, 22);

  // 1. The ground truth and the IMU measurements, recorded (shape at the generated output nodes:
  //    the IMU plates and segment centres, which every case's U1_out covers).
  const std::vector<int> out_nodes = output_nodes<bar::info>();
  using Measurement = ImuFrontEnd<bar::info, StudySensors>::Measurement;
  std::vector<Measurement> ys;
  std::vector<ImuMask> masks;
  std::vector<Eigen::VectorXd> x_out;
  run_ground_truth(run.model, inputs, [&](long, const Eigen::VectorXd& x, const Eigen::VectorXd& v, const Eigen::VectorXd& a) {
    ys.push_back(imu.measure(x, v, a, inputs.dt));
    masks.push_back(imu.mask());
    Eigen::VectorXd xo(3 * static_cast<Eigen::Index>(out_nodes.size()));
    for (std::size_t o = 0; o < out_nodes.size(); ++o)
      xo.segment<3>(3 * static_cast<Eigen::Index>(o)) = node_displacement(run.model, out_nodes[o], x);
    x_out.push_back(std::move(xo));
  });

  // 2. The switching bank on the record, as the real-time loop would run it, for a few
  //    identification settings; the first is the reported one (chosen on the quick run's record,
  //    docs/demo.md), the others show the sensitivity.
  const Eigen::MatrixXd visible = visible_force_directions<StudyCase, StudySensors>(force_rms).first;
  auto replay = [&](const SwitchingOptions& so) {
    auto bank = make_bank(std::make_index_sequence<bar::cases::count>{}, so);
    if (bank->status() != Status::ok) throw codegen::Error(std::string("bar switching estimator: ") + to_string(bank->status()));
    Trace tr;
    tr.dt = inputs.dt;
    for (std::size_t k = 0; k < ys.size(); ++k) {
      Status st = Status::ok;
      tr.latency_ns.push_back(timed_ns([&] { st = bank->step(ys[k], masks[k]); }));
      tr.status.push_back(static_cast<int>(st));
      tr.t.push_back(inputs.time(static_cast<long>(k)));
      tr.force_true.push_back(inputs.force.col(static_cast<Eigen::Index>(k)));
      tr.force_est.push_back(bank->force());
      tr.shape_err2.push_back((x_out[k] - bank->node_displacements()).squaredNorm());
      tr.shape_norm2.push_back(x_out[k].squaredNorm());
      tr.case_true.push_back(inputs.contact[k]);
      tr.case_est.push_back(static_cast<int>(bank->active_case()));
    }
    return tr;
  };
  std::vector<SwitchingOptions> settings;
  for (double forgetting : {0.995, 0.98, 0.999})
    for (double hysteresis : {20.0, 5.0}) {
      SwitchingOptions so;
      so.mode = SwitchingOptions::Mode::identify;
      so.initial_case = static_cast<std::size_t>(schedule.front());
      so.forgetting = forgetting;
      so.hysteresis = hysteresis;
      settings.push_back(so);
    }
  nlohmann::json sweep = nlohmann::json::array();
  Trace tr;
  for (std::size_t i = 0; i < settings.size(); ++i) {
    Trace t = replay(settings[i]);
    nlohmann::json m = identification_metrics(t, 0.05);
    m["forgetting"] = settings[i].forgetting;
    m["hysteresis"] = settings[i].hysteresis;
    m["dwell"] = settings[i].dwell;
    sweep.push_back(m);
    if (i == 0) tr = std::move(t);
  }

  nlohmann::json j = {{"study", "bar_moving_contact"},
                      {"robot", "bar"},
                      {"n_dof", run.model.n()},
                      {"case", "moving"},
                      {"schedule", [&] {
                         nlohmann::json a = nlohmann::json::array();
                         for (int c : schedule) a.push_back(bar::info::case_names[static_cast<std::size_t>(c)]);
                         return a;
                       }()},
                      {"switch_period_s", period},
                      {"r", StudyCase::r},
                      {"imus", StudySensors::imus},
                      {"estimator", "SwitchingEstimator over the 10 generated StaticLeastSquares cases, identify mode"},
                      {"shape_nodes", "the generated output nodes (IMU plates, segment centres)"},
                      {"duration_s", duration},
                      {"settling_s", s.settle_s}};
  j.update(shape_metrics(tr, static_cast<int>(out_nodes.size()), s.settle_s));
  j.update(force_metrics(tr.force_true, tr.force_est, visible, tr.dt, s.settle_s));
  j.update(identification_metrics(tr, 0.05));
  j["identification_settings"] = {{"forgetting", settings[0].forgetting}, {"hysteresis", settings[0].hysteresis}, {"dwell", settings[0].dwell}};
  j["identification_sweep"] = sweep;
  j["step_latency_ns_median"] = median(tr.latency_ns);

  StudyResult res;
  std::vector<double> ct, ce;
  for (std::size_t k = 0; k < tr.t.size(); ++k) ct.push_back(tr.case_true[k]), ce.push_back(tr.case_est[k]);
  const std::filesystem::path fig = s.out / "figures";
  res.figures.push_back(plot(fig, "bar_moving_contact", "Bar: moving contact identified by the switching estimator", "t (s)",
                             {{"segment", {{"true segment", tr.t, ct, "steps lw 2"}, {"identified", tr.t, ce, "steps"}}},
                              {"|f| (N)", {{"truth", tr.t, [&] { std::vector<double> o; for (auto& f : tr.force_true) o.push_back(f.norm()); return o; }()},
                                           {"estimate", tr.t, [&] { std::vector<double> o; for (auto& f : tr.force_est) o.push_back(f.norm()); return o; }()}}}}));
  std::ostringstream md;
  md << "## Bar, moving contact (beyond the thesis: MATH.md §8 with case identification)\n\n"
     << "The contact moves every " << fmt(period) << " s through the segments " << j["schedule"].dump()
     << "; a `SwitchingEstimator` over all " << bar::cases::count << " generated static estimators picks the active case "
     << "by projection residual with hysteresis.\n\n"
     << "| quantity | value |\n|---|---|\n"
     << "| case identification accuracy (> 50 ms after each change) | " << fmt(j["case_identification_accuracy"].get<double>()) << " |\n"
     << "| switch latency, mean | " << fmt(j["switch_latency_ms"].get<double>()) << " ms |\n"
     << "| shape relative RMS error (output nodes) | " << fmt(j["shape_rel_rms_error"].get<double>()) << " |\n"
     << "| force relative RMS error | " << fmt(j["force_rel_rms_error"]["total"].get<double>()) << " |\n"
     << "| step latency of the bank, median | " << fmt(j["step_latency_ns_median"].get<double>()) << " ns |\n\n"
     << "![moving contact](figures/bar_moving_contact.png)\n\n"
     << "Sensitivity to the identification settings (same record):\n\n| forgetting | hysteresis | accuracy | switch latency |\n|---|---|---|---|\n";
  for (const auto& m : sweep)
    md << "| " << m["forgetting"].get<double>() << " | " << m["hysteresis"].get<double>() << " | "
       << fmt(m["case_identification_accuracy"].get<double>()) << " | " << fmt(m["switch_latency_ms"].get<double>()) << " ms |\n";
  md << "\n";
  res.summary = j;
  res.report = md.str();
  return res;
}

}  // namespace

std::vector<StudyResult> run_bar_studies(const Settings& s) {
  const std::vector<int> schedule = s.quick ? std::vector<int>{9, 5} : std::vector<int>{9, 5, 7, 3, 8, 6};
  const double period = s.quick ? 1.0 : 2.0;
  const RobotRun run = load_robot_run(std::filesystem::path(PROPRIO_ROBOTS_DIR) / "bar.yaml", {StudyCase::name});
  check_generated_is_current(run, bar::info::source_hash, bar::info::n, StudyCase::name, generated_U1_out<StudyCase>(),
                             output_nodes<bar::info>());
  std::vector<StudyResult> out;
  progress("bar: static estimator study");
  out.push_back(static_study(run, s));
  progress("bar: moving-contact study");
  out.push_back(moving_contact_study(run, s, schedule, period));
  progress("");
  return out;
}

}  // namespace proprio::cli::demo
