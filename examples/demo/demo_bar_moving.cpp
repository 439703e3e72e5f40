// proprio-demo, bar moving-contact study (MATH.md §8, beyond the thesis): a sustained press moves
// abruptly between segments; the MovingContactEstimator over the 10 generated cases
// (include/proprio/moving_contact.hpp, docs/math.md §8b) identifies the segment and estimates the
// force and shape. The SwitchingEstimator bank over the 10 static estimators (identify mode) runs
// on the same record for comparison (demo_bar_bank.cpp).
#include "demo_bar.hpp"

#include "proprio/moving_contact.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace proprio::demo {
namespace {

// The cases report their force in x, y, z only if no case removed a direction.
template <std::size_t... I>
bool every_case_estimates_xyz(std::index_sequence<I...>) {
  return (CaseModel<I>::force_basis().isIdentity() && ...);
}

// The model error of a move (docs/demo.md, "Moving contact"). Each case's model_error_R()
// (docs/codegen.md, "Model error") is sum_j E_b(j) C_f,b E_b(j)^T, the reduced model's step-response
// error under the generator's force random walk C_f,b per sample. A move is one step of the whole
// force, whose prior variance is the detector's `initial_force_variance` s^2 per component, and its
// error rings out within about one challenger window of W samples (10-30 ms against W = 20): per
// sample of the window, sum_j E_b(j) s^2 E_b(j)^T / W = model_error_R() s^2 / (W C_f,b), with
// C_f,b of the case's first (bending) component. The cases share the mean of it over the cases: the
// detector compares its hypotheses by likelihood, and with each case's own term a case whose term
// is large (seg0, whose load strains imu0's plate) explains every transient after a move.
template <std::size_t... I>
Eigen::MatrixXd move_model_error(std::index_sequence<I...>, const MovingContactOptions& o) {
  const double w = static_cast<double>(o.window) * static_cast<double>(sizeof...(I));
  return ((Eigen::MatrixXd(CaseSensors<I>::model_error_R()) * (o.initial_force_variance / CaseSensors<I>::default_Cf_diagonal()(0))) + ...) / w;
}

// The MovingContactEstimator's noise for one case (docs/demo.md, "Moving contact"): the
// generator's default with the heading-drift term and the model error of a move `model_error`
// (move_model_error, or zero); C_f x 0.01 on the force directions the IMUs see (`visible`, contact x, y, z)
// and x 1e-6 on the others (the bar's axial force: a random walk there is state the IMUs cannot
// correct, and it leaks into the rates).
template <std::size_t I>
NoiseFor<CaseModel<I>, CaseSensors<I>> detector_noise(const Eigen::MatrixXd& model_error, const Eigen::MatrixXd& visible) {
  using M = CaseModel<I>;
  using S = CaseSensors<I>;
  auto n = with_heading_drift<bar::info, M, S>(default_noise<M, S>(), kHeadingDriftRad);
  const Eigen::MatrixXd Pv = M::force_basis().transpose() * visible * visible.transpose() * M::force_basis();
  const Eigen::MatrixXd T = 0.1 * Pv + 1e-3 * (Eigen::MatrixXd::Identity(M::q, M::q) - Pv);
  const Mat<M::q, M::q> Cf = T * n.Cf() * T;
  auto out = NoiseFor<M, S>::make(n.R() + model_error, n.Qz(), Cf);
  if (!out.valid()) throw codegen::Error(std::string("moving-contact noise of case ") + M::name + " is not valid");
  return out;
}

using Detector = MovingContactEstimator<bar::cases>;

template <std::size_t... I>
std::unique_ptr<Detector> make_detector(std::index_sequence<I...> seq, const MovingContactOptions& o, bool model_error,
                                        const Eigen::MatrixXd& visible) {
  const Eigen::MatrixXd e = model_error ? move_model_error(seq, o) : Eigen::MatrixXd::Zero(Detector::ny, Detector::ny);
  return std::make_unique<Detector>(Detector::NoiseTuple{detector_noise<I>(e, visible)...}, o);
}

// One setting of the moving-contact estimator: its options and whether R has the model error of a move.
struct DetectorSetting {
  std::string label;
  MovingContactOptions options;
  bool model_error = true;
};

nlohmann::json setting_json(const DetectorSetting& d) {
  const MovingContactOptions& o = d.options;
  return {{"setting", d.label},
          {"model_error_term", d.model_error},
          {"spawn_every", o.spawn_every},
          {"window", o.window},
          {"threshold", o.threshold},
          {"delay", o.delay},
          {"margin", o.margin},
          {"max_wait", o.max_wait},
          {"drop_lead", o.drop_lead},
          {"challenger_force_sigma_n", o.challenger_force_sigma}};
}

// Fraction of each dwell's samples (more than grace_s after its start) on the right case.
std::vector<double> per_dwell_accuracy(const Trace& tr, double grace_s) {
  const std::size_t grace = static_cast<std::size_t>(std::lround(grace_s / tr.dt));
  std::vector<double> out;
  std::size_t start = 0;
  for (std::size_t k = 1; k <= tr.case_true.size(); ++k) {
    if (k < tr.case_true.size() && tr.case_true[k] == tr.case_true[k - 1]) continue;
    std::size_t right = 0, counted = 0;
    for (std::size_t i = start + (start > 0 ? grace : 0); i < k; ++i, ++counted) right += tr.case_est[i] == tr.case_true[i];
    if (counted > 0) out.push_back(static_cast<double>(right) / static_cast<double>(counted));
    start = k;
  }
  return out;
}

}  // namespace

StudyResult bar_moving_contact_study(const RobotRun& run, const Settings& s, const std::vector<int>& schedule, double period) {
  const double duration = period * static_cast<double>(schedule.size());
  const double force_rms = force_rms_for(run, schedule, kMovingRmsFraction);
  const double force_mean = kMovingMeanOverRms * force_rms;  // |mean force| (bar_inputs)
  const codegen::InputSeries inputs = bar_inputs(schedule, force_rms, duration, period, s.seeds.bar_moving_inputs);
  ImuFrontEnd<bar::info, StudySensors> imu(run.model, s.seeds.bar_moving_imu);
  imu.level_on_first_sample();

  // 1. The ground truth and the IMU measurements, recorded (shape at the generated output nodes:
  //    the IMU plates and segment centres, which every case's U1_out covers).
  const std::vector<int> out_nodes = output_nodes<bar::info>();
  BarRecord rec;
  rec.inputs = &inputs;
  // The IMU path against the full-order plate motion (H x, H v of the true state, H the
  // generator's), in units of the generator's assumed sigma, by time since the last move: says
  // whether the rate rows' disagreement right after a step move is in the IMU front end.
  const codegen::SparseMatrix H = codegen::imu_measurement_matrix(run.model, imu.plates());
  const Eigen::VectorXd r_assumed = StudySensors::default_R_diagonal();
  const int nd = 6 * StudySensors::imus;
  const std::array<double, 3> bin_end{0.01, 0.05, period};  // s after a move
  std::array<double, 3> e2_rate{}, e2_disp{};
  std::array<long, 3> e_samples{};
  run_ground_truth(run.model, inputs, [&](long k, const Eigen::VectorXd& x, const Eigen::VectorXd& v, const Eigen::VectorXd& a) {
    rec.ys.push_back(imu.measure(x, v, a, inputs.dt));
    rec.masks.push_back(imu.mask());
    const double t = inputs.time(k), since = t - period * std::floor(t / period + 1e-9);
    if (t >= period) {  // after the first move
      const std::size_t b = since < bin_end[0] ? 0 : since < bin_end[1] ? 1 : 2;
      const Eigen::VectorXd& y = rec.ys.back();
      e2_rate[b] += ((y.head(nd) - Eigen::VectorXd(H * v)).array().square() / r_assumed.head(nd).array()).sum();
      e2_disp[b] += ((y.tail(nd) - Eigen::VectorXd(H * x)).array().square() / r_assumed.tail(nd).array()).sum();
      ++e_samples[b];
    }
    Eigen::VectorXd xo(3 * static_cast<Eigen::Index>(out_nodes.size()));
    for (std::size_t o = 0; o < out_nodes.size(); ++o)
      xo.segment<3>(3 * static_cast<Eigen::Index>(o)) = node_displacement(run.model, out_nodes[o], x);
    rec.x_out.push_back(std::move(xo));
  }, /*from_static_equilibrium=*/true);

  const Eigen::MatrixXd visible = visible_force_directions<StudyCase, StudySensors>(force_rms).first;
  if (!every_case_estimates_xyz(std::make_index_sequence<bar::cases::count>{}))
    throw codegen::Error("bar moving contact: a case removed a force direction (force_basis() is not the identity), so the "
                         "cases' forces are not comparable component by component");
  // 2. The moving-contact estimator on the record: the reported setting first, then its
  //    sensitivity (docs/demo.md).
  MovingContactOptions base;
  base.initial_case = static_cast<std::size_t>(schedule.front());
  base.challenger_force_sigma = 0.3 * force_mean;
  base.initial_force_variance = force_mean * force_mean;
  // No margin: with the model error of a move in R, the margin rule (the best case must lead
  // every other by `margin` before the switch) holds the switch until max_wait while a neighbour
  // is close and then takes the neighbour (committed record: seg9 -> seg5 read as seg6, 0.82 with
  // margin 20 against 0.99 without; chosen on the committed seeds and seed 1, docs/demo.md).
  base.margin = 0.0;
  std::vector<DetectorSetting> settings{{"reported", base, true}};
  settings.push_back({"no model-error term", base, false});
  {
    MovingContactOptions o = base;
    o.margin = MovingContactOptions{}.margin;
    settings.push_back({"margin " + fmt(o.margin), o, true});
  }
  {
    MovingContactOptions o = base;
    o.spawn_every = 5;
    o.window = 5;
    settings.push_back({"spawn every 5, window 5", o, true});
  }
  nlohmann::json sweep = nlohmann::json::array();
  Trace tr;
  std::vector<BarLeads> leads;
  for (std::size_t i = 0; i < settings.size(); ++i) {
    auto est = make_detector(std::make_index_sequence<bar::cases::count>{}, settings[i].options, settings[i].model_error, visible);
    if (est->status() != Status::ok) throw codegen::Error(std::string("bar moving-contact estimator: ") + to_string(est->status()));
    Trace t = replay_record(*est, rec, i == 0 ? &leads : nullptr);
    nlohmann::json m = identification_metrics(t, 0.05);
    m.update(setting_json(settings[i]));
    m["force_rel_rms_error"] = force_metrics(t.force_true, t.force_est, visible, t.dt, s.settle_s)["force_rel_rms_error"]["total"];
    m["case_identification_accuracy_per_dwell"] = per_dwell_accuracy(t, 0.05);
    m.update(nis_metrics(t, Detector::ny, s.settle_s));
    sweep.push_back(m);
    if (i == 0) tr = std::move(t);
  }
  // 3. For comparison: the SwitchingEstimator over the 10 static estimators in identify mode
  //    (the forgotten quasi-static likelihood ratio with a force prior).
  nlohmann::json bank_metrics;
  {
    SwitchingOptions so;
    so.mode = SwitchingOptions::Mode::identify;
    so.initial_case = static_cast<std::size_t>(schedule.front());
    so.score = SwitchingOptions::Score::forgotten;
    so.forgetting = 0.995;
    so.hysteresis = 5.0;
    const Trace t = bar_bank_replay(rec, so, kHeadingDriftRad, kMovingForcePrior * force_rms);
    bank_metrics = identification_metrics(t, 0.05);
    bank_metrics["force_rel_rms_error"] = force_metrics(t.force_true, t.force_est, visible, t.dt, s.settle_s)["force_rel_rms_error"]["total"];
    bank_metrics["estimator"] = "SwitchingEstimator, 10 StaticLeastSquares cases, identify mode (forgotten 0.995, hysteresis 5, force prior)";
    bank_metrics["step_latency_ns_median"] = median(t.latency_ns);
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
                      {"force_mean_n", force_mean},
                      {"force_rms_n", force_rms},
                      {"r", StudyCase::r},
                      {"imus", StudySensors::imus},
                      {"estimator", "MovingContactEstimator over the 10 generated cases (superposition, challengers per change time)"},
                      {"shape_nodes", "the generated output nodes (IMU plates, segment centres)"},
                      {"duration_s", duration},
                      {"settling_s", s.settle_s}};
  {
    nlohmann::json e;
    const char* names[3] = {"0_10ms", "10_50ms", "after_50ms"};
    for (std::size_t b = 0; b < 3; ++b) {
      const double n = std::max(1.0, static_cast<double>(nd) * static_cast<double>(e_samples[b]));
      e[names[b]] = {{"rate", std::sqrt(e2_rate[b] / n)}, {"displacement", std::sqrt(e2_disp[b] / n)}, {"samples", e_samples[b]}};
    }
    j["imu_error_over_assumed_noise_after_move"] = e;
  }
  j.update(shape_metrics(tr, static_cast<int>(out_nodes.size()), s.settle_s));
  j.update(force_metrics(tr.force_true, tr.force_est, visible, tr.dt, s.settle_s));
  j.update(identification_metrics(tr, 0.05));
  j.update(nis_metrics(tr, Detector::ny, s.settle_s));
  j["case_identification_accuracy_per_dwell"] = per_dwell_accuracy(tr, 0.05);
  j["identification_settings"] = setting_json(settings[0]);
  j["identification_sweep"] = sweep;
  j["static_bank_comparison"] = bank_metrics;
  j["step_latency_ns_median"] = median(tr.latency_ns);

  StudyResult res;
  std::vector<double> ct, ce;
  for (std::size_t k = 0; k < tr.t.size(); ++k) ct.push_back(tr.case_true[k]), ce.push_back(tr.case_est[k]);
  const std::filesystem::path fig = s.out / "figures";
  res.figures.push_back(plot(fig, "bar_moving_contact", "Bar: moving contact identified by the moving-contact estimator", "t (s)",
                             {{"segment", {{"true segment", tr.t, ct, "steps lw 2"}, {"identified", tr.t, ce, "steps"}}},
                              {"|f| (N)", {{"truth", tr.t, [&] { std::vector<double> o; for (auto& f : tr.force_true) o.push_back(f.norm()); return o; }()},
                                           {"estimate", tr.t, [&] { std::vector<double> o; for (auto& f : tr.force_est) o.push_back(f.norm()); return o; }()}}}}));
  // Each case's best challenger lead over the active filter (the active case's is 0), clipped to
  // [-100, 100]: a lead past the threshold starts a decision.
  {
    std::vector<Curve> curves;
    for (std::size_t c = 0; c < bar::cases::count; ++c) {
      std::vector<double> d;
      for (const BarLeads& l : leads) d.push_back(std::isfinite(l[c]) ? std::clamp(l[c], -100.0, 100.0) : -100.0);
      curves.push_back({bar::info::case_names[c], tr.t, std::move(d), "lines"});
    }
    res.figures.push_back(plot(fig, "bar_identification_scores",
                               "Bar, moving contact: each case's best challenger lead over the active filter", "t (s)",
                               {{"lead (log-likelihood)", std::move(curves)}}));
  }
  std::ostringstream md;
  md << "## Bar, moving contact (beyond the thesis: MATH.md §8 with case identification)\n\n"
     << "A press of " << fmt(force_mean) << " N (plus a random part of " << fmt(force_rms) << " N RMS) moves abruptly every "
     << fmt(period) << " s through the segments " << j["schedule"].dump()
     << ". The `MovingContactEstimator` (docs/math.md §8b) superposes the cases' reduced responses: the segment the "
     << "load left keeps its state as a free remnant, and challengers \"the load moved to segment b now\", spawned every "
     << settings[0].options.spawn_every << " samples, compete with the active filter by their innovation log-likelihood "
     << "(docs/demo.md).\n\n"
     << "| quantity | value |\n|---|---|\n"
     << "| case identification accuracy (> 50 ms after each change) | " << fmt(j["case_identification_accuracy"].get<double>()) << " |\n"
     << "| per dwell | " << j["case_identification_accuracy_per_dwell"].dump() << " |\n"
     << "| switch latency, mean | " << fmt(j["switch_latency_ms"].get<double>()) << " ms |\n"
     << "| shape relative RMS error (output nodes) | " << fmt(j["shape_rel_rms_error"].get<double>()) << " |\n"
     << "| force relative RMS error (observable directions) | " << fmt(j["force_rel_rms_error"]["total"].get<double>()) << " |\n"
     << "| step latency, median | " << fmt(j["step_latency_ns_median"].get<double>()) << " ns |\n"
     << "| NIS mean (dimension " << Detector::ny << "), in the 95 % band | " << fmt(j["nis_mean"].get<double>()) << ", "
     << fmt(j["nis_in_95_band_fraction"].get<double>()) << " |\n"
     << "| static bank (comparison): accuracy, force error | " << fmt(bank_metrics["case_identification_accuracy"].get<double>())
     << ", " << fmt(bank_metrics["force_rel_rms_error"].get<double>()) << " |\n\n"
     << "![moving contact](figures/bar_moving_contact.png)\n\n"
     << "![identification leads](figures/bar_identification_scores.png)\n\n"
     << "Sensitivity (same record; model error: R with the generated model-error term):\n\n"
     << "| setting | model error | accuracy | switch latency | force error |\n|---|---|---|---|---|\n";
  for (const auto& m : sweep)
    md << "| " << m["setting"].get<std::string>() << " | " << (m["model_error_term"].get<bool>() ? "yes" : "no") << " | "
       << fmt(m["case_identification_accuracy"].get<double>()) << " | " << fmt(m["switch_latency_ms"].get<double>()) << " ms | "
       << fmt(m["force_rel_rms_error"].get<double>()) << " |\n";
  md << "\n";
  res.summary = j;
  res.report = md.str();
  return res;
}

}  // namespace proprio::demo
