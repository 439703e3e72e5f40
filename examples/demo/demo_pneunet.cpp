// proprio-demo, PneuNet study (thesis §4.2): random chamber pressures and a random tip contact
// force; pressure-sensor and IMU readings with noise; the augmented-state Kalman filter of
// MATH.md §4 estimating shape and tip force together, and the momentum observer of §9 for
// comparison (thesis Fig. 4.8). The estimators are the committed generated type
// proprio::robots::pneunet::tip.
#include <iostream>
#include <map>

#include "demo_estimation.hpp"
#include "proprio/robots/pneunet/pneunet.hpp"

#ifndef PROPRIO_ROBOTS_DIR
#error "PROPRIO_ROBOTS_DIR must name the folder of the built-in robot files"
#endif

namespace proprio::demo {
namespace {

namespace pn = proprio::robots::pneunet;
using Model = pn::tip;
using Sensors = pn::tip_sensors;
using Noise = NoiseFor<Model, Sensors>;
using Kalman = Estimator<Model, Sensors, Noise, strategies::AugmentedKalman>;
using Observer = Estimator<Model, Sensors, Noise, strategies::MomentumObserver>;

// Pressure sensor noise (a 0-34 kPa gauge sensor such as the thesis's 33A-005G-2210 read by a
// 12-bit ADC: ~10 Pa quantisation, with electrical noise): our assumption, docs/demo.md.
constexpr double kPressureNoisePa = 50.0;
// Tilt gain of the IMUs' attitude filters (ImuFilterOptions::tilt_gain, 1/s), run_pneunet_studies.
constexpr double kTiltGainPerS = 0.5;

/// The pressure readings' noise carried into the process noise: the prediction Z_{k+1} = A1 Z_k +
/// Af f_k + Ap p_k (MATH.md §4) is fed the read pressures p_k + e_k, e_k ~ N(0, sigma^2 I) white,
/// so its error gains Ap e_k: Q_z += sigma^2 Ap Ap^T (exact for white reading noise). Without it
/// the filter reads every pressure-noise kick of the velocities as a change of the contact force
/// (docs/demo.md: measured with the true pressures fed instead, and by the gate's rejections).
Noise with_pressure_noise(const Noise& n, double sigma_pa) {
  const Eigen::Matrix<double, 2 * Model::r, Model::p> Ap = Model::Ap();
  Eigen::Matrix<double, 2 * Model::r, 2 * Model::r> Qz = n.Qz();
  Qz.noalias() += sigma_pa * sigma_pa * Ap * Ap.transpose();
  const Noise out = Noise::make(n.R(), Qz, n.Cf());
  if (!out.valid()) throw codegen::Error("pressure-noise term of case tip gives an invalid Q_z");
  return out;
}

}  // namespace

std::vector<StudyResult> run_pneunet_studies(const Settings& s) {
  const RobotRun run = load_robot_run(std::filesystem::path(PROPRIO_ROBOTS_DIR) / "pneunet.yaml", {Model::name});
  check_generated_is_current(run, pn::info::source_hash, pn::info::n, Model::name, Model::U1_out(),
                             output_nodes<pn::info>());
  codegen::show_progress("pneunet: Kalman filter and momentum observer study");
  const double duration = s.quick ? 1.0 : 6.0;
  codegen::RandomInputOptions o;
  o.duration = duration;
  o.dt = pn::info::dt;
  o.seed = s.seeds.pneunet_inputs;
  const Eigen::Vector3d lo = run.model.mesh.nodes.rowwise().minCoeff(), hi = run.model.mesh.nodes.rowwise().maxCoeff();
  o.force_rms = codegen::auto_force_rms(run.model, {Model::contact_case}, 0.03 * pn::info::length / (hi - lo).norm());
  o.force_cutoff_hz = 1.0;
  o.pressure_max = 20e3;
  o.pressure_cutoff_hz = 2.0;
  o.ramp = s.settle_s;
  o.contact_schedule = {Model::contact_case};
  const codegen::InputSeries inputs = codegen::RandomInputs(o).generate(Model::p);

  const auto [visible, snr] = visible_force_directions<Model, Sensors>(o.force_rms);
  // The attitude filters' tilt gain: 0.5/s instead of the helper's 2/s (crossover 0.08 Hz, a decade
  // below the 1-2 Hz inputs). The PneuNet's IMUs accelerate (the one near the tip most), and the
  // accelerometer's tilt reference carries that motion: at 2/s it put 10-20 mrad of slow tilt
  // error on the tip IMU (of a 150 mrad bend), which the filter read as force (docs/demo.md). The
  // price is the gyro bias's tilt offset, bias / gain = 1.7 mrad.
  ImuFilterOptions imu_filter;
  imu_filter.tilt_gain = kTiltGainPerS;
  ImuFrontEnd<pn::info, Sensors> imu(run.model, s.seeds.pneunet_imu, codegen::ImuNoise::mpu9250(), imu_filter);
  std::mt19937_64 rng(s.seeds.pneunet_pressure);
  std::normal_distribution<double> normal(0.0, kPressureNoisePa);
  const codegen::ReducedModel& red = run.reduced.at(Model::name);
  const int tip = nearest_node(run.model, Eigen::Vector3d(pn::info::output_positions().col(pn::info::outputs - 1)));
  const long vtu_every = std::lround((s.quick ? 0.25 : 0.1) / inputs.dt);
  const std::vector<double> snapshot_times = s.quick ? std::vector<double>{0.5, 1.0} : std::vector<double>{1.5, 3.0, 4.5};
  auto kept = [&](long k) {
    if (k % vtu_every == 0) return true;
    for (double ts : snapshot_times)
      if (k == std::lround(ts / inputs.dt)) return true;
    return false;
  };

  // 1. Ground truth and sensor readings, recorded. The shape error of any estimate is exact from
  //    |x|^2 and U_1^T x: |x - U_1 xi|^2 = |x|^2 - 2 xi^T U_1^T x + xi^T (U_1^T U_1) xi.
  using Measurement = ImuFrontEnd<pn::info, Sensors>::Measurement;
  using Pressures = Eigen::Matrix<double, Model::p, 1>;
  std::vector<Measurement> ys;
  std::vector<ImuMask> masks;
  std::vector<Pressures> pressures;  // p_{k-1} as read by the pressure sensors, fed at sample k
  std::vector<double> x2;
  std::vector<Eigen::VectorXd> U1tx;
  std::vector<Eigen::Vector3d> tip_true;
  std::map<long, Eigen::VectorXd> x_kept;
  Pressures p_measured = Pressures::Zero();
  // Measurement consistency: the IMU path's error against H x of the true state (H the
  // generator's measurement matrix, the rigid part of each plate's motion, MATH.md §6), in units
  // of the generator's assumed noise: what R claims to describe.
  const MeasurementLayout layout{Sensors::imus, Sensors::rates};
  const Eigen::VectorXd r_assumed = Sensors::default_R_diagonal();
  const codegen::SparseMatrix H = codegen::imu_measurement_matrix(run.model, imu.plates());
  const int nd = 6 * Sensors::imus;
  double e2_displacement = 0.0, e2_velocity = 0.0;
  long e_samples = 0;
  run_ground_truth(run.model, inputs, [&](long k, const Eigen::VectorXd& x, const Eigen::VectorXd& v, const Eigen::VectorXd& a) {
    ys.push_back(imu.measure(x, v, a, inputs.dt));
    masks.push_back(imu.mask());
    if (inputs.time(k) >= s.settle_s) {
      ++e_samples;
      const int rd = layout.displacement_row(0);
      e2_displacement += ((ys.back().segment(rd, nd) - Eigen::VectorXd(H * x)).array().square() / r_assumed.segment(rd, nd).array()).sum();
      if (Sensors::rates)
        e2_velocity += ((ys.back().segment(0, nd) - Eigen::VectorXd(H * v)).array().square() / r_assumed.segment(0, nd).array()).sum();
    }
    // Z_k = A1 Z_{k-1} + Af f_{k-1} + Ap p_{k-1} (MATH.md §4): the step at sample k predicts with
    // the pressure applied over the last sample period, then updates with y_k.
    pressures.push_back(p_measured);
    for (int c = 0; c < Model::p; ++c) p_measured[c] = inputs.pressure(c, k) + normal(rng);
    x2.push_back(x.squaredNorm());
    U1tx.push_back(red.U1.transpose() * x);
    tip_true.push_back(node_displacement(run.model, tip, x));
    if (kept(k)) x_kept[k] = x;
  });
  const Eigen::MatrixXd U1tU1 = red.U1.transpose() * red.U1;
  Eigen::MatrixXd U1_tip_rows(3, Model::r);
  for (int c = 0; c < 3; ++c) {
    const int i = free_dof(run.model, tip, c);
    U1_tip_rows.row(c) = i < 0 ? Eigen::RowVectorXd::Zero(Model::r) : Eigen::RowVectorXd(red.U1.row(i));
  }

  // 2. The generated Kalman filter on the record, as the real-time loop would run it, for a few
  //    noise settings; the first is the reported one, the others show the sensitivity. The
  //    reported one models what is known of the sensors and the model: the pressure readings'
  //    noise in Q_z (with_pressure_noise) and the generated model error in R (with_model_error:
  //    the truncated modes' lag behind the force and the gyro bias, docs/codegen.md). The
  //    truncation term of MATH.md §6 (noise_with_truncation_term) is in the sweep. The momentum
  //    observer runs on the reported filter's state (the thesis's arrangement, §4.2).
  struct KalmanSetting {
    const char* name;
    double process_scale;  ///< Q_z = process_scale * the generator's default
    double walk_scale;     ///< C_f = walk_scale * the generator's default
    bool truncation;       ///< R with the truncation term of MATH.md §6
    bool gate;             ///< chi-square innovation gate on
    bool model_error = false;       ///< R with the generated model error (with_model_error)
    bool heading_drift = false;     ///< R with the heading-drift term (with_heading_drift)
    bool rate_truncation_per_column = false;  ///< truncation term's rate block with each U_2 column's frequency
    bool pressure_noise = false;    ///< Q_z with the pressure readings' noise (with_pressure_noise)
  };
  const std::vector<KalmanSetting> settings = {{"pressure-noise term, model-error term", 1.0, 1.0, false, true, true, false, false, true},
                                               {"pressure-noise term", 1.0, 1.0, false, true, false, false, false, true},
                                               {"pressure-noise term, model-error term, heading drift", 1.0, 1.0, false, true, true, true, false, true},
                                               {"pressure-noise term, model-error term, C_f x0.1", 1.0, 0.1, false, true, true, false, false, true},
                                               {"pressure-noise term, model-error term, C_f x10", 1.0, 10.0, false, true, true, false, false, true},
                                               {"pressure-noise term, model-error term, truncation term", 1.0, 1.0, true, true, true, false, false, true},
                                               {"model-error term", 1.0, 1.0, false, true, true},
                                               {"truncation term", 1.0, 1.0, true, true},
                                               {"truncation term, U_2 column frequencies on rates", 1.0, 1.0, true, true, false, false, true},
                                               {"generator defaults", 1.0, 1.0, false, true},
                                               {"defaults + truncation term, no gate", 1.0, 1.0, true, false},
                                               {"truncation term, Q_z x100", 100.0, 1.0, true, true}};
  // Squared frequency of each truncated column (Rayleigh quotient on the full model), for the
  // rate block of the truncation term (noise_with_truncation_term).
  Eigen::VectorXd u2_omega2(red.U2.cols());
  for (Eigen::Index j = 0; j < red.U2.cols(); ++j) {
    const Eigen::VectorXd u = red.U2.col(j);
    u2_omega2(j) = u.dot(run.model.K * u) / u.dot(run.model.M * u);
  }
  MomentumObserverOptions mo;
  mo.lambda = Sensors::lambda;
  auto observer = std::make_unique<Observer>(default_noise<Model, Sensors>(), mo);
  std::vector<double> latency_observer;
  nlohmann::json sweep = nlohmann::json::array();
  Trace tr;
  std::uint64_t rejections = 0;
  std::map<long, Eigen::VectorXd> xhat_kept;
  for (std::size_t si = 0; si < settings.size(); ++si) {
    const KalmanSetting& ks = settings[si];
    Noise noise = ks.truncation ? noise_with_truncation_term<Model, Sensors>(ks.rate_truncation_per_column ? &u2_omega2 : nullptr)
                                : default_noise<Model, Sensors>();
    if (ks.model_error) noise = with_model_error<Model, Sensors>(noise);
    if (ks.heading_drift) noise = with_heading_drift<pn::info, Model, Sensors>(noise);
    noise = Noise::make(noise.R(), ks.process_scale * noise.Qz(), ks.walk_scale * noise.Cf());
    if (ks.pressure_noise) noise = with_pressure_noise(noise, kPressureNoisePa);
    AugmentedKalmanOptions ko;
    if (!ks.gate) ko.gate_probability = 1.0;
    auto kalman = std::make_unique<Kalman>(noise, ko);
    if (kalman->status() != Status::ok || observer->status() != Status::ok)
      throw codegen::Error(std::string("pneunet estimators: ") + to_string(kalman->status()) + ", " + to_string(observer->status()));
    const bool reported = si == 0;
    Trace t;
    t.dt = inputs.dt;
    for (std::size_t k = 0; k < ys.size(); ++k) {
      Status st = Status::ok;
      t.latency_ns.push_back(timed_ns([&] { st = kalman->step(ys[k], pressures[k], masks[k]); }));
      t.status.push_back(static_cast<int>(st));
      t.nis.push_back(kalman->core().last_nis());
      const auto xi = kalman->xi();
      t.t.push_back(inputs.time(static_cast<long>(k)));
      t.force_true.push_back(inputs.force.col(static_cast<Eigen::Index>(k)));
      t.force_est.push_back(Model::force_basis() * kalman->force());  // contact x, y, z
      t.shape_err2.push_back(std::max(0.0, x2[k] - 2.0 * xi.dot(U1tx[k]) + xi.dot(U1tU1 * xi)));
      t.shape_norm2.push_back(x2[k]);
      if (reported) {
        latency_observer.push_back(timed_ns([&] { observer->core().observe(kalman->xi(), kalman->xi_dot(), pressures[k]); }));
        t.force_alt.push_back(Model::force_basis() * observer->force());
        t.probe_true.push_back(tip_true[k]);
        t.probe_est.push_back(U1_tip_rows * xi);
        if (x_kept.count(static_cast<long>(k))) xhat_kept[static_cast<long>(k)] = red.U1 * xi;
      }
    }
    nlohmann::json m = {{"setting", ks.name}, {"process_noise_scale", ks.process_scale}, {"force_walk_scale", ks.walk_scale},
                        {"truncation_term", ks.truncation}, {"pressure_noise_term", ks.pressure_noise},
                        {"model_error_term", ks.model_error}, {"gate", ks.gate}, {"rejections", kalman->rejections()}};
    m.update(shape_metrics(t, run.model.n() / 3, s.settle_s));
    m.update(force_metrics(t.force_true, t.force_est, visible, t.dt, s.settle_s));
    sweep.push_back(m);
    if (reported) tr = std::move(t), rejections = kalman->rejections();
  }
  ShapeSeries vtu(run.model, s.out / "pneunet", "kalman_shapes");
  std::vector<std::pair<Eigen::VectorXd, Eigen::VectorXd>> snapshots;
  for (const auto& [k, x] : x_kept) {
    if (k % vtu_every == 0) vtu.add(inputs.time(k), k, x, xhat_kept.at(k));
    for (double ts : snapshot_times)
      if (k == std::lround(ts / inputs.dt)) snapshots.emplace_back(x, xhat_kept.at(k));
  }
  vtu.finish();

  const int nodes = run.model.n() / 3;
  nlohmann::json j = {{"study", "pneunet_kalman"},
                      {"robot", "pneunet"},
                      {"n_dof", run.model.n()},
                      {"case", Model::name},
                      {"r", Model::r},
                      {"imus", Sensors::imus},
                      {"estimator", "AugmentedKalman (MATH.md §4)"},
                      {"duration_s", duration},
                      {"settling_s", s.settle_s},
                      {"pressure_range_pa", {0.0, o.pressure_max}},
                      {"pressure_noise_pa", kPressureNoisePa},
                      {"imu_tilt_gain_per_s", kTiltGainPerS},
                      {"force_direction_snr", std::vector<double>(snr.data(), snr.data() + snr.size())}};
  j.update(shape_metrics(tr, nodes, s.settle_s));
  j.update(force_metrics(tr.force_true, tr.force_est, visible, tr.dt, s.settle_s));
  j["step_latency_ns_median"] = median(tr.latency_ns);
  j["kalman_rejections"] = rejections;
  j.update(nis_metrics(tr, Noise::ny, s.settle_s));
  // RMS of (IMU measurement - true plate relative motion) / assumed noise sigma: 1 if R is right.
  j["imu_error_over_assumed_noise"] = {
      {"displacement", std::sqrt(e2_displacement / std::max(1.0, 6.0 * Sensors::imus * static_cast<double>(e_samples)))},
      {"velocity", Sensors::rates ? nlohmann::json(std::sqrt(e2_velocity / std::max(1.0, 6.0 * Sensors::imus * static_cast<double>(e_samples))))
                                  : nlohmann::json(nullptr)}};
  j["kalman_setting"] = settings.front().name;
  j["kalman_sweep"] = sweep;
  double tip_max = 0.0, tip2 = 0.0;
  for (const auto& u : tr.probe_true) tip_max = std::max(tip_max, u.norm()), tip2 += u.squaredNorm();
  j["tip_displacement_max_over_length"] = tip_max / pn::info::length;
  j["tip_displacement_rms_over_length"] = std::sqrt(tip2 / static_cast<double>(tr.probe_true.size())) / pn::info::length;
  j["vtu"] = (std::filesystem::path("pneunet") / "kalman_shapes.pvd").string();
  nlohmann::json obs = {{"estimator", "MomentumObserver (MATH.md §9) on the Kalman filter's xi, xi'"}, {"observer_gain_per_s", mo.observer_gain}};
  obs.update(force_metrics(tr.force_true, tr.force_alt, visible, tr.dt, s.settle_s));
  obs["step_latency_ns_median"] = median(latency_observer);
  j["momentum_observer"] = obs;

  StudyResult res;
  const std::filesystem::path fig = s.out / "figures";
  std::vector<Panel> force;
  const char* axis[3] = {"x", "y", "z"};
  for (int c = 0; c < 3; ++c)
    force.push_back({std::string("f_") + axis[c] + " (N)",
                     {{"full order", tr.t, component(tr.force_true, c)},
                      {"Kalman filter", tr.t, component(tr.force_est, c)},
                      {"momentum observer", tr.t, component(tr.force_alt, c)}}});
  res.figures.push_back(plot(fig, "fig4_8_pneunet_force", "PneuNet: tip contact force, full order against the estimators", "t (s)", force));
  std::vector<double> err;
  for (std::size_t k = 0; k < tr.t.size(); ++k) err.push_back(std::sqrt(tr.shape_err2[k] / nodes) * 1e3);
  res.figures.push_back(plot(fig, "pneunet_state_error", "PneuNet, Kalman filter: shape error over time (RMS over nodes)", "t (s)",
                             {{"error (mm)", {{"U_1 xi^", tr.t, err}}},
                              {"tip u_y (mm)", {{"full order", tr.t, component(tr.probe_true, 1, 1e3)}, {"Kalman filter", tr.t, component(tr.probe_est, 1, 1e3)}}}}));
  std::vector<Panel> shapes;
  for (std::size_t i = 0; i < snapshots.size(); ++i) {
    std::vector<double> zt, yt, ze, ye;
    for (int node = 0; node < run.model.mesh.node_count(); ++node) {
      Eigen::Vector3d ut = Eigen::Vector3d::Zero(), ue = Eigen::Vector3d::Zero();
      for (int c = 0; c < 3; ++c) {
        const int d = free_dof(run.model, node, c);
        if (d >= 0) ut[c] = snapshots[i].first[d], ue[c] = snapshots[i].second[d];
      }
      const Eigen::Vector3d X = run.model.mesh.nodes.col(node);
      zt.push_back(1e3 * (X.z() + ut.z())), yt.push_back(1e3 * (X.y() + ut.y()));
      ze.push_back(1e3 * (X.z() + ue.z())), ye.push_back(1e3 * (X.y() + ue.y()));
    }
    shapes.push_back({"y (mm), t = " + fmt(snapshot_times[i]) + " s",
                      {{"full order", zt, yt, "points pt 7 ps 0.3"}, {"estimate", ze, ye, "points pt 6 ps 0.3"}}});
  }
  res.figures.push_back(plot(fig, "fig4_9_pneunet_shapes", "PneuNet: shape snapshots, full order against the Kalman estimate (side view)", "z (mm)", shapes));

  std::ostringstream md;
  md << "## PneuNet, Kalman filter and momentum observer (thesis §4.2)\n\n"
     << "Full-order PMI model (" << run.model.n() << " dof) under random chamber pressures (0-20 kPa, 2 Hz band) and a random "
     << "tip force (" << fmt(j["force_rms_n"].get<double>()) << " N RMS, 1 Hz band); pressures read with " << kPressureNoisePa
     << " Pa noise, " << Sensors::imus << " IMUs (MPU-9250 noise; attitude filters' tilt gain " << kTiltGainPerS << "/s). Generated type `pneunet::tip` (r = " << Model::r
     << "), augmented state of dimension " << 2 * Model::r + Model::q << ". Tip displacement up to "
     << fmt(100 * j["tip_displacement_max_over_length"].get<double>()) << " % of the length. Force errors are over the "
     << visible.cols() << " force directions the IMUs see above their noise (signal-to-noise " << j["force_direction_snr"].dump()
     << "; docs/demo.md).\n\n"
     << "| quantity | Kalman filter | momentum observer |\n|---|---|---|\n"
     << "| tip force relative RMS error | " << fmt(j["force_rel_rms_error"]["total"].get<double>()) << " | "
     << fmt(obs["force_rel_rms_error"]["total"].get<double>()) << " |\n"
     << "| tip force RMS error | " << fmt(j["force_rms_error_n"].get<double>()) << " N | " << fmt(obs["force_rms_error_n"].get<double>()) << " N |\n"
     << "| force delay | " << fmt(j["force_delay_ms"].get<double>()) << " ms | " << fmt(obs["force_delay_ms"].get<double>()) << " ms |\n"
     << "| shape relative RMS error | " << fmt(j["shape_rel_rms_error"].get<double>()) << " | |\n"
     << "| step latency, median | " << fmt(j["step_latency_ns_median"].get<double>()) << " ns | "
     << fmt(obs["step_latency_ns_median"].get<double>()) << " ns |\n\n"
     << "![force](figures/fig4_8_pneunet_force.png)\n![error](figures/pneunet_state_error.png)\n"
     << "![shapes](figures/fig4_9_pneunet_shapes.png)\n\n"
     << "True and estimated shapes for ParaView: `pneunet/kalman_shapes.pvd`.\n\n"
     << "Kalman filter noise settings on the same record (the first is the one reported above):\n\n"
     << "| setting | tip-force rel. RMS error | shape rel. RMS error | gate rejections |\n|---|---|---|---|\n";
  for (const auto& m : sweep)
    md << "| " << m["setting"].get<std::string>() << " | " << fmt(m["force_rel_rms_error"]["total"].get<double>()) << " | "
       << fmt(m["shape_rel_rms_error"].get<double>()) << " | " << m["rejections"].get<std::uint64_t>() << " |\n";
  md << "\n";
  res.summary = j;
  res.report = md.str();
  codegen::show_progress("");
  return {res};
}

}  // namespace proprio::demo
