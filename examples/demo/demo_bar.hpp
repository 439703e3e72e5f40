// proprio-demo, bar studies (thesis §4.1), shared between demo_bar.cpp (the static estimator on
// one segment) and demo_bar_moving.cpp (the contact moving between segments; the 10-case bank is
// in its own translation unit because it is the slowest code of the program to compile).
#pragma once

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
// The moving-contact estimator's factor on the rate rows' noise variance (docs/demo.md: the
// reduced models miss the first milliseconds of a move's response, which the gyro rows see
// most; measured on four records, not derived: x 600 and x 3000 lose dwells, x 1000-1500 none).
inline constexpr double kMovingRateNoiseScale = 1000.0;
// The static bank's identification force prior (StaticLeastSquaresOptions::identification_force_sigma)
// in units of the moving force's random-part RMS: 30, about 10x the mean force (kMovingMeanOverRms).
// Chosen on the noise-free per-sample leads of the true case over every other, from the generated
// static responses (docs/demo.md), not on the record: of 10, 30 and 100x, 30x has the largest
// smallest lead over the segments past the first IMU (seg3-seg9); 10x puts seg4 ahead of a load
// on seg3.
inline constexpr double kMovingForcePrior = 30.0;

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
