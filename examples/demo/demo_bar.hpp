// proprio-demo, bar studies (thesis §4.1), shared between demo_bar.cpp (the static estimator on
// one segment), demo_bar_moving.cpp (the contact moving between segments) and demo_bar_bank.cpp
// (the 10-case static bank on the same record, in a translation unit of its own because, with the
// moving-contact estimator, it is the slowest code of the program to compile).
#pragma once

#include <array>
#include <vector>

#include "demo.hpp"
#include "demo_estimation.hpp"
#include "proprio/robots/bar/bar.hpp"

namespace proprio::demo {

namespace bar = proprio::robots::bar;

// The static study's contact case: a segment at 70-80 % of the length, loaded at random.
using StudyCase = bar::seg7;
using StudySensors = bar::seg7_sensors;

inline constexpr double kForceCutoffHz = 0.15;
// Moving contact (bar_inputs): mean force over the random part's RMS, the random part's static
// tip deflection over the length, and the taper at a change of segment: 0, a sustained press
// moved abruptly (a finger sliding to the next segment). The moving-contact estimator needs the
// load at the change to see where it went; a lift-off and landing carry no load at the change
// (docs/demo.md, "Moving contact").
inline constexpr double kMovingMeanOverRms = 3.0;
inline constexpr double kMovingRmsFraction = 0.03;
inline constexpr double kMovingTaperS = 0.0;
// The static bank's identification force prior (StaticLeastSquaresOptions::identification_force_sigma)
// in units of the moving force's random-part RMS: 30, about 10x the mean force (kMovingMeanOverRms).
// Chosen on the noise-free per-sample leads of the true case over every other, from the generated
// static responses (docs/demo.md), not on the record: of 10, 30 and 100x, 30x has the largest
// smallest lead over the segments past the first IMU (seg3-seg9); 10x puts seg4 ahead of a load
// on seg3.
inline constexpr double kMovingForcePrior = 30.0;

template <std::size_t I>
using CaseModel = std::tuple_element_t<I, bar::cases::models>;
template <std::size_t I>
using CaseSensors = std::tuple_element_t<I, bar::cases::sensors>;

/// The moving-contact record: the IMU measurements and masks of every sample and the true
/// displacements of the output nodes, with the inputs that drove the ground truth.
struct BarRecord {
  using Measurement = ImuFrontEnd<bar::info, StudySensors>::Measurement;
  const codegen::InputSeries* inputs = nullptr;
  std::vector<Measurement> ys;
  std::vector<ImuMask> masks;
  std::vector<Eigen::VectorXd> x_out;
};
/// Each case's best challenger lead over the active filter (MovingContactEstimator::leads()).
using BarLeads = std::array<double, bar::cases::count>;

/// An estimator on the record, as the real-time loop would run it; the leads too when the
/// estimator has them and `leads` is given.
template <class Est>
Trace replay_record(Est& est, const BarRecord& rec, std::vector<BarLeads>* leads = nullptr) {
  const codegen::InputSeries& inputs = *rec.inputs;
  Trace tr;
  tr.dt = inputs.dt;
  for (std::size_t k = 0; k < rec.ys.size(); ++k) {
    Status st = Status::ok;
    tr.latency_ns.push_back(timed_ns([&] { st = est.step(rec.ys[k], rec.masks[k]); }));
    tr.status.push_back(static_cast<int>(st));
    tr.t.push_back(inputs.time(static_cast<long>(k)));
    tr.force_true.push_back(inputs.force.col(static_cast<Eigen::Index>(k)));
    tr.force_est.push_back(est.force());
    tr.shape_err2.push_back((rec.x_out[k] - est.node_displacements()).squaredNorm());
    tr.shape_norm2.push_back(rec.x_out[k].squaredNorm());
    tr.case_true.push_back(inputs.contact[k]);
    tr.case_est.push_back(static_cast<int>(est.active_case()));
    if constexpr (requires { est.leads(); })
      if (leads) leads->push_back(est.leads());
    if constexpr (requires { est.last_nis(); }) tr.nis.push_back(est.last_nis());
  }
  return tr;
}

/// For comparison with the moving-contact estimator: the SwitchingEstimator over the 10 static
/// estimators (options `so`, heading-drift term, identification force prior) on the record
/// (demo_bar_bank.cpp).
Trace bar_bank_replay(const BarRecord& rec, const SwitchingOptions& so, double heading_drift_rad, double force_sigma);

/// Random force amplitude (RMS per component) that bends the bar's tip by `fraction` of its
/// length in a static response (codegen::auto_force_rms scales by the bounding-box diagonal).
double force_rms_for(const RobotRun& run, const std::vector<int>& cases, double fraction);
/// The bar's random force record (quasi-static: see the definition); `force_rms` from
/// force_rms_for (solves with the robot's factor of K: computed once per study).
codegen::InputSeries bar_inputs(std::vector<int> schedule, double force_rms, double duration, double switch_period,
                                std::uint64_t seed);

StudyResult bar_static_study(const RobotRun& run, const Settings& s);
StudyResult bar_moving_contact_study(const RobotRun& run, const Settings& s, const std::vector<int>& schedule, double period);

}  // namespace proprio::demo
