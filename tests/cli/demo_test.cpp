// `proprio-demo --quick` end to end (issue 6): the generated fixed-size estimators against the
// full-order ground truth on the built-in robots. The bounds are loose enough for a 1 s record
// yet far below what a broken estimator gives: with the Kalman measurement update off, or the
// wrong contact case, the relative errors are of order 1 (docs/demo.md, "What the test checks").
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

namespace {

namespace fs = std::filesystem;

// Bounds for the quick run (2 s bar, 1 s PneuNet records), 2-4x the values measured on this
// machine (docs/demo.md, "What the test checks"): bar shape 0.032, force 0.101; moving contact
// identification 1.0 (per dwell 1.0 and 1.0), force 0.063; PneuNet shape 0.016, tip force
// 0.089; on the second seed bar 0.027 / 0.051, moving contact 0.965 (1.0, 0.93), force 0.045.
// A filter without its measurement update leaves the force at zero (error 1); an estimator that
// never leaves its initial case scores 0.5, with 0 on the second dwell; the static bank (the
// comparison) identifies 0.64 of the quick record.
constexpr double kBarShapeBound = 0.08;
constexpr double kBarForceBound = 0.25;
constexpr double kMovingAccuracyBound = 0.9;
constexpr double kMovingDwellBound = 0.8;
constexpr double kMovingForceBound = 0.3;
constexpr double kPneuNetShapeBound = 0.10;
constexpr double kPneuNetForceBound = 0.3;

// What `proprio-demo --quick --out PROPRIO_DEMO_DIR` wrote (the ctest fixture demo.quick_run,
// which also fails if the program exits non-zero), and `--quick --seed 1 --robot bar --out
// PROPRIO_DEMO_SEED_DIR` (demo.quick_run_second_seed).
struct Demo {
  nlohmann::json summary;
  fs::path dir;
};

Demo read_demo(const fs::path& dir) {
  Demo r;
  r.dir = dir;
  std::ifstream in(r.dir / "summary.json");
  if (in) r.summary = nlohmann::json::parse(in);
  return r;
}
const Demo& quick_demo() {
  static const Demo d = read_demo(PROPRIO_DEMO_DIR);
  return d;
}
const Demo& second_seed_demo() {
  static const Demo d = read_demo(PROPRIO_DEMO_SEED_DIR);
  return d;
}

const nlohmann::json& study(const std::string& name, const Demo& d = quick_demo()) {
  static const nlohmann::json none;
  if (!d.summary.is_object()) {
    ADD_FAILURE() << "no " << (d.dir / "summary.json") << ": did its demo run fail?";
    return none;
  }
  for (const auto& s : d.summary.at("studies"))
    if (s.at("study") == name) return s;
  ADD_FAILURE() << "no study " << name;
  return none;
}

TEST(Demo, SummaryHasEveryStudyAndKey) {
  const Demo& d = quick_demo();
  ASSERT_TRUE(d.summary.is_object()) << "no " << (d.dir / "summary.json") << ": did demo.quick_run fail?";
  ASSERT_EQ(d.summary.at("studies").size(), 3u);
  for (const auto& s : d.summary.at("studies")) {
    for (const char* key : {"robot", "n_dof", "case", "r", "imus", "estimator", "shape_rel_rms_error", "shape_rms_error_m",
                            "force_rel_rms_error", "force_rms_error_n", "force_delay_ms", "step_latency_ns_median"})
      EXPECT_TRUE(s.contains(key)) << s.at("study") << " lacks " << key;
    EXPECT_TRUE(s.at("force_rel_rms_error").contains("per_axis"));
    EXPECT_GT(s.at("n_dof").get<int>(), 1000);
    EXPECT_GT(s.at("step_latency_ns_median").get<double>(), 0.0);
  }
  EXPECT_TRUE(study("bar_moving_contact").contains("case_identification_accuracy"));
  EXPECT_TRUE(study("bar_moving_contact").contains("switch_latency_ms"));
  EXPECT_TRUE(study("bar_moving_contact").contains("case_identification_accuracy_per_dwell"));
  EXPECT_TRUE(study("bar_moving_contact").contains("static_bank_comparison"));
  EXPECT_EQ(d.summary.at("targets").size(), 5u);
  // filter consistency (MATH.md §11) of every study's reported estimator
  for (const char* name : {"bar_static", "bar_moving_contact", "pneunet_kalman"})
    for (const char* key : {"nis_mean", "nis_dimension", "nis_in_95_band_fraction"})
      EXPECT_TRUE(study(name).contains(key)) << name << " lacks " << key;
}

// Without --seed the committed seeds and schedule (docs/demo.md, "Seeds"), recorded in the summary.
TEST(Demo, SummaryRecordsTheCommittedSeeds) {
  const nlohmann::json& s = quick_demo().summary;
  ASSERT_TRUE(s.contains("seed") && s.contains("seeds"));
  EXPECT_TRUE(s.at("seed").is_null());
  const nlohmann::json& seeds = s.at("seeds");
  EXPECT_EQ(seeds.at("bar_static").at("inputs"), 11);
  EXPECT_EQ(seeds.at("bar_static").at("imu"), 21);
  EXPECT_EQ(seeds.at("bar_moving_contact").at("inputs"), 12);
  EXPECT_EQ(seeds.at("bar_moving_contact").at("imu"), 22);
  EXPECT_EQ(seeds.at("bar_moving_contact").at("schedule"), nlohmann::json({9, 5, 7, 3, 8, 6}));
  EXPECT_EQ(seeds.at("pneunet_kalman").at("inputs"), 31);
  EXPECT_EQ(seeds.at("pneunet_kalman").at("imu"), 41);
  EXPECT_EQ(seeds.at("pneunet_kalman").at("pressure_noise"), 42);
  EXPECT_EQ(study("bar_moving_contact").at("schedule"), nlohmann::json({"seg9", "seg5"}));  // quick: the first 2
}

TEST(Demo, BarStaticEstimatorRecoversShapeAndForce) {
  const nlohmann::json& s = study("bar_static");
  EXPECT_GE(s.at("r").get<int>(), 6);  // bar.yaml: max_order 9, energy 0.999
  EXPECT_LE(s.at("r").get<int>(), 9);
  EXPECT_LT(s.at("shape_rel_rms_error").get<double>(), kBarShapeBound);
  EXPECT_LT(s.at("force_rel_rms_error").at("total").get<double>(), kBarForceBound);
  // the input amplitude is the documented one: the tip moves a few per cent of the length
  EXPECT_GT(s.at("tip_displacement_max_over_length").get<double>(), 0.02);
  EXPECT_LT(s.at("tip_displacement_max_over_length").get<double>(), 0.25);
}

TEST(Demo, MovingContactIsIdentified) {
  const nlohmann::json& s = study("bar_moving_contact");
  EXPECT_GT(s.at("case_identification_accuracy").get<double>(), kMovingAccuracyBound);
  for (const auto& dwell : s.at("case_identification_accuracy_per_dwell"))  // a missed move leaves a dwell at ~0
    EXPECT_GT(dwell.get<double>(), kMovingDwellBound);
  EXPECT_LT(s.at("force_rel_rms_error").at("total").get<double>(), kMovingForceBound);
  EXPECT_GE(s.at("contact_changes").get<int>(), 1);
}

// The bar's studies on a second seed (inputs, IMU noise and schedule drawn from --seed 1,
// docs/demo.md "Seeds"): the same bounds.
TEST(Demo, SecondSeedPassesTheBarBounds) {
  const Demo& d = second_seed_demo();
  ASSERT_TRUE(d.summary.is_object()) << "no " << (d.dir / "summary.json") << ": did demo.quick_run_second_seed fail?";
  EXPECT_EQ(d.summary.at("seed"), 1);
  EXPECT_EQ(d.summary.at("studies").size(), 2u);  // --robot bar
  const nlohmann::json& b = study("bar_static", d);
  EXPECT_LT(b.at("shape_rel_rms_error").get<double>(), kBarShapeBound);
  EXPECT_LT(b.at("force_rel_rms_error").at("total").get<double>(), kBarForceBound);
  const nlohmann::json& m = study("bar_moving_contact", d);
  EXPECT_NE(m.at("schedule"), study("bar_moving_contact").at("schedule"));
  EXPECT_GT(m.at("case_identification_accuracy").get<double>(), kMovingAccuracyBound);
  for (const auto& dwell : m.at("case_identification_accuracy_per_dwell")) EXPECT_GT(dwell.get<double>(), kMovingDwellBound);
  EXPECT_LT(m.at("force_rel_rms_error").at("total").get<double>(), kMovingForceBound);
}

TEST(Demo, PneuNetKalmanFilterRecoversTipForceAndShape) {
  const nlohmann::json& s = study("pneunet_kalman");
  EXPECT_EQ(s.at("r").get<int>(), 9);  // pneunet.yaml: max_order 9 for 3 IMUs
  EXPECT_LT(s.at("shape_rel_rms_error").get<double>(), kPneuNetShapeBound);
  EXPECT_LT(s.at("force_rel_rms_error").at("total").get<double>(), kPneuNetForceBound);
  // The reported noise model explains the innovations: 0 of the quick run's samples gated
  // (the earlier setting, truncation term and rate noise x3 without the pressure readings' noise
  // in Q_z, gates 21 of the same 1,001, docs/demo.md).
  EXPECT_LE(s.at("kalman_rejections").get<int>(), 5);
  EXPECT_TRUE(s.contains("momentum_observer"));
  EXPECT_LT(s.at("momentum_observer").at("force_rel_rms_error").at("total").get<double>(), 1.0);
}

TEST(Demo, FiguresAreNonEmptyPngImages) {
  const Demo& d = quick_demo();
  for (const char* name : {"fig4_3_bar_state_error", "fig4_4_bar_noisy_estimate", "fig4_5_bar_projected_estimate",
                           "fig4_6_bar_force", "bar_moving_contact", "fig4_8_pneunet_force", "pneunet_state_error",
                           "fig4_9_pneunet_shapes"}) {
    const fs::path png = d.dir / "figures" / (std::string(name) + ".png");
    ASSERT_TRUE(fs::exists(png)) << png;
    EXPECT_GT(fs::file_size(png), 5000u) << png;  // a plot with curves, not an empty canvas
    std::ifstream in(png, std::ios::binary);
    char sig[8] = {};
    in.read(sig, 8);
    EXPECT_EQ(std::string(sig, 8), std::string("\x89PNG\r\n\x1a\n", 8)) << png;
  }
}

TEST(Demo, ReportAndParaViewSeriesAreWritten) {
  const Demo& d = quick_demo();
  std::ifstream in(d.dir / "report.md");
  const std::string report((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(report.find("figures/fig4_8_pneunet_force.png"), std::string::npos);
  EXPECT_NE(report.find("## Targets"), std::string::npos);
  for (const char* pvd : {"bar/static_shapes.pvd", "pneunet/kalman_shapes.pvd"}) {
    EXPECT_TRUE(fs::exists(d.dir / pvd)) << pvd;
  }
  EXPECT_FALSE(fs::is_empty(d.dir / "bar" / "static_shapes"));
}

}  // namespace
