// `proprio demo`, bar moving-contact study (MATH.md §8, beyond the thesis): the contact moves
// between segments and a SwitchingEstimator over the 10 generated static estimators identifies it.
#include "demo_bar.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace proprio::cli::demo {
namespace {

template <class Model, class Sensors>
using BankEstimator = Estimator<Model, Sensors, NoiseFor<Model, Sensors>, strategies::StaticLeastSquares>;

template <std::size_t I>
using CaseModel = std::tuple_element_t<I, bar::cases::models>;
template <std::size_t I>
using CaseSensors = std::tuple_element_t<I, bar::cases::sensors>;

template <std::size_t I>
BankEstimator<CaseModel<I>, CaseSensors<I>> bank_member(double heading_drift_rad, double force_sigma) {
  StaticLeastSquaresOptions o;
  o.lambda = CaseSensors<I>::lambda;
  o.compute_likelihood = true;  // the quasi-static likelihood ratio: the identification score
  o.identification_force_sigma = force_sigma;
  auto noise = default_noise<CaseModel<I>, CaseSensors<I>>();
  if (heading_drift_rad > 0.0) noise = with_heading_drift<bar::info, CaseModel<I>, CaseSensors<I>>(noise, heading_drift_rad);
  return BankEstimator<CaseModel<I>, CaseSensors<I>>(noise, o);
}

// The bank reports the active case's force in x, y, z only if no case removed a direction.
template <std::size_t... I>
bool every_case_estimates_xyz(std::index_sequence<I...>) {
  return (CaseModel<I>::force_basis().isIdentity() && ...);
}

template <std::size_t... I>
auto make_bank(std::index_sequence<I...>, const SwitchingOptions& options, double heading_drift_rad, double force_sigma) {
  using Bank = SwitchingEstimator<bar::cases, BankEstimator<CaseModel<I>, CaseSensors<I>>...>;
  return std::make_unique<Bank>(bank_member<I>(heading_drift_rad, force_sigma)..., options);
}

// One identification setting of the bank: the switching options, the sigma of R's heading-drift
// term (0: none) and the force prior's sigma (infinity: none; StaticLeastSquaresOptions).
struct BankSetting {
  SwitchingOptions switching;
  double heading_drift_rad;
  double force_sigma;
};

nlohmann::json setting_json(const BankSetting& b) {
  const SwitchingOptions& so = b.switching;
  return {{"score", so.score == SwitchingOptions::Score::cusum ? "cusum" : "forgotten"},
          {"forgetting", so.forgetting},
          {"hysteresis", so.hysteresis},
          {"dwell", so.dwell},
          {"heading_drift_rad", b.heading_drift_rad},
          // null: no prior (JSON has no infinity)
          {"force_prior_sigma_n", std::isinf(b.force_sigma) ? nlohmann::json(nullptr) : nlohmann::json(b.force_sigma)}};
}

}  // namespace

StudyResult bar_moving_contact_study(const RobotRun& run, const Settings& s, const std::vector<int>& schedule, double period) {
  const double duration = period * static_cast<double>(schedule.size());
  const double force_rms = force_rms_for(run, schedule, kMovingRmsFraction);
  const codegen::InputSeries inputs = bar_inputs(schedule, force_rms, duration, period, 12);
  ImuFrontEnd<bar::info, StudySensors> imu(run.model, 22);
  imu.level_on_first_sample();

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
  }, /*from_static_equilibrium=*/true);

  // 2. The switching bank on the record, as the real-time loop would run it, for a few
  //    identification settings; the first is the reported one (below), the others show the
  //    sensitivity.
  const Eigen::MatrixXd visible = visible_force_directions<StudyCase, StudySensors>(force_rms).first;
  if (!every_case_estimates_xyz(std::make_index_sequence<bar::cases::count>{}))
    throw codegen::Error("bar moving contact: a case removed a force direction (force_basis() is not the identity), so the "
                         "cases' forces are not comparable component by component");
  // scores (optional): every case's identification score per sample, the forgotten score or the
  // CUSUM lead as the setting says (the report's score figure, of the reported setting)
  using Scores = std::array<double, bar::cases::count>;
  auto replay = [&](const BankSetting& b, std::vector<Scores>* scores) {
    auto bank = make_bank(std::make_index_sequence<bar::cases::count>{}, b.switching, b.heading_drift_rad, b.force_sigma);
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
      if (scores) scores->push_back(bank->likelihood_scores());
    }
    return tr;
  };
  std::vector<BankSetting> settings;
  constexpr double no_prior = std::numeric_limits<double>::infinity();
  auto setting = [&](SwitchingOptions::Score score, double forgetting, double hysteresis, double drift, double force_sigma) {
    SwitchingOptions so;
    so.mode = SwitchingOptions::Mode::identify;
    so.initial_case = static_cast<std::size_t>(schedule.front());
    so.score = score;
    so.forgetting = forgetting;
    so.hysteresis = hysteresis;
    settings.push_back({so, drift, force_sigma});
  };
  using Score = SwitchingOptions::Score;
  // The reported setting first: the forgotten score (0.995, hysteresis 5) with a weak force prior,
  // sigma_f = kMovingForcePrior x the force's RMS (about 10x its mean), which rejects a case when
  // it needs a force far beyond the run's (a segment nearer the clamp than every IMU,
  // docs/demo.md). It scored best of the sweep on both the quick and the full record.
  for (double k : {kMovingForcePrior, 10.0, 100.0}) setting(Score::forgotten, 0.995, 5.0, kHeadingDriftRad, k * force_rms);
  for (double k : {kMovingForcePrior, 10.0, 100.0}) setting(Score::cusum, 1.0, 20.0, kHeadingDriftRad, k * force_rms);
  for (double drift : {kHeadingDriftRad, 0.0}) {
    for (double hysteresis : {20.0, 5.0, 50.0}) setting(Score::cusum, 1.0, hysteresis, drift, no_prior);
    for (double forgetting : {0.995, 0.98, 0.999})
      for (double hysteresis : {20.0, 5.0}) setting(Score::forgotten, forgetting, hysteresis, drift, no_prior);
  }
  nlohmann::json sweep = nlohmann::json::array();
  Trace tr;
  std::vector<Scores> scores;
  for (std::size_t i = 0; i < settings.size(); ++i) {
    Trace t = replay(settings[i], i == 0 ? &scores : nullptr);
    nlohmann::json m = identification_metrics(t, 0.05);
    m.update(setting_json(settings[i]));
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
  // The same on the samples more than half a landing after each change, when the force is past
  // half its level: what the bank does once there is a load to locate (docs/demo.md).
  j["case_identification_accuracy_after_landing"] = identification_metrics(tr, 0.5 * kMovingTaperS)["case_identification_accuracy"];
  j["identification_settings"] = setting_json(settings[0]);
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
  // Each case's score minus the true case's (> 0: that wrong case leads; with the CUSUM score the
  // leads are over the active case, so the true case's is 0 while it is active), clipped to
  // [-400, 100] so that the near-ties, which decide, stay readable.
  {
    std::vector<Curve> curves;
    for (std::size_t c = 0; c < bar::cases::count; ++c) {
      std::vector<double> d;
      for (std::size_t k = 0; k < scores.size(); ++k) {
        const int truth = tr.case_true[k];
        const double lead = truth >= 0 ? scores[k][c] - scores[k][static_cast<std::size_t>(truth)] : 0.0;
        d.push_back(std::clamp(lead, -400.0, 100.0));
      }
      curves.push_back({bar::info::case_names[c], tr.t, std::move(d), "lines"});
    }
    res.figures.push_back(plot(fig, "bar_identification_scores",
                               "Bar, moving contact: each case's score minus the true case's (> 0: a wrong case leads)", "t (s)",
                               {{"score lead (log-likelihood)", std::move(curves)}}));
  }
  std::ostringstream md;
  md << "## Bar, moving contact (beyond the thesis: MATH.md §8 with case identification)\n\n"
     << "The contact moves every " << fmt(period) << " s through the segments " << j["schedule"].dump()
     << "; a `SwitchingEstimator` over all " << bar::cases::count << " generated static estimators picks the active case "
     << "by the likelihood ratio of each case's quasi-static hypothesis with a weak prior on the contact force, with "
     << "hysteresis; R carries the heading-drift term (docs/demo.md).\n\n"
     << "| quantity | value |\n|---|---|\n"
     << "| case identification accuracy (> 50 ms after each change) | " << fmt(j["case_identification_accuracy"].get<double>()) << " |\n"
     << "| the same, > " << fmt(0.5 * kMovingTaperS) << " s after each change (the force past half its level) | "
     << fmt(j["case_identification_accuracy_after_landing"].get<double>()) << " |\n"
     << "| switch latency, mean | " << fmt(j["switch_latency_ms"].get<double>()) << " ms |\n"
     << "| shape relative RMS error (output nodes) | " << fmt(j["shape_rel_rms_error"].get<double>()) << " |\n"
     << "| force relative RMS error | " << fmt(j["force_rel_rms_error"]["total"].get<double>()) << " |\n"
     << "| step latency of the bank, median | " << fmt(j["step_latency_ns_median"].get<double>()) << " ns |\n\n"
     << "![moving contact](figures/bar_moving_contact.png)\n\n"
     << "![identification scores](figures/bar_identification_scores.png)\n\n"
     << "Sensitivity to the identification settings (same record; heading drift: the sigma of R's heading-drift term, "
     << "0 = none; score: Page's CUSUM lead over the active case, or the exponentially forgotten log-likelihood; "
     << "force prior: the sigma of the score's contact-force prior, - = none):\n\n"
     << "| heading drift (rad) | score | forgetting | hysteresis | force prior (N) | accuracy | switch latency |\n|---|---|---|---|---|---|---|\n";
  for (const auto& m : sweep)
    md << "| " << m["heading_drift_rad"].get<double>() << " | " << m["score"].get<std::string>() << " | "
       << (m["score"] == "cusum" ? std::string("-") : fmt(m["forgetting"].get<double>())) << " | " << m["hysteresis"].get<double>() << " | "
       << (m["force_prior_sigma_n"].is_null() ? std::string("-") : fmt(m["force_prior_sigma_n"].get<double>())) << " | "
       << fmt(m["case_identification_accuracy"].get<double>()) << " | " << fmt(m["switch_latency_ms"].get<double>()) << " ms |\n";
  md << "\n";
  res.summary = j;
  res.report = md.str();
  return res;
}

}  // namespace proprio::cli::demo
