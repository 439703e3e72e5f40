// Replay (codegen/src/replay, docs/replay.md): a synthetic record of a small cantilever, written
// by simulate, read back and run through `proprio estimate`'s path; the stream mode gives the file
// mode's rows; masked samples, bad records and bad requests.
#include <gtest/gtest.h>

#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "proprio/codegen/emit.hpp"
#include "proprio/codegen/fem.hpp"
#include "proprio/codegen/registration.hpp"
#include "proprio/codegen/replay.hpp"
#include "proprio/codegen/simulate.hpp"
#include "support/error_message.hpp"
#include "support/scratch_files.hpp"

namespace pc = proprio::codegen;
using pc::test::error_message;
using proprio::test::read_text;

namespace {

// One generation and one synthetic record (0.5 s on `tip`, markers without noise) for every test.
class Replay : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // the cantilever of tests/generated: two IMUs of rank 3 each (r = 6), two contact cases
    robot_ = std::make_unique<pc::RobotSpec>();
    model_ = std::make_unique<pc::FemModel>(pc::load_model(std::filesystem::path(PROPRIO_GENERATED_DATA_DIR) / "tiny.yaml", robot_.get()));
    generated_ = std::make_unique<pc::GeneratedRobot>(pc::generate(*robot_, *model_, {}));
    dir_ = proprio::test::scratch_folder("codegen_replay_test", "record");
    pc::SimulateRequest request;
    request.inputs.duration = 0.5;
    request.inputs.seed = 5;
    request.inputs.contact_schedule = {1};
    // quasi-static loading, the default (static) estimator's premise: the band a decade below the
    // cantilever's first natural frequency, with a steep roll-off
    request.inputs.force_cutoff_hz = 2.0;
    request.inputs.force_filter_order = 4;
    request.snapshot_count = 0;
    request.sensor_log = dir_ / "sensors.csv";
    request.force_log = dir_ / "force.csv";
    request.markers = dir_ / "markers.trc";
    request.marker_sites = {{"tip", Eigen::Vector3d(0.005, 0.005, 0.08)}, {"top", Eigen::Vector3d(0.0, 0.01, 0.06)},
                            {"mid", Eigen::Vector3d(0.01, 0.0, 0.04)}, {"low", Eigen::Vector3d(0.0, 0.0, 0.02)}};
    request.marker_noise = 0.0;
    summary_ = pc::simulate_to_directory(*robot_, *model_, request, dir_ / "truth");
  }
  static void TearDownTestSuite() {
    generated_.reset();
    model_.reset();
    robot_.reset();
  }
  static pc::ReplayRequest request(const std::string& contact_case = "tip") {
    pc::ReplayRequest r;
    r.log = dir_ / "sensors.csv";
    r.contact_case = contact_case;
    r.vtu_frames = 3;
    return r;
  }
  // The sensor log with `edit` applied to its text.
  static std::filesystem::path edited_log(const std::string& name, const std::function<void(std::vector<std::string>&)>& edit) {
    std::istringstream in(read_text(dir_ / "sensors.csv"));
    std::vector<std::string> lines;
    for (std::string l; std::getline(in, l);) lines.push_back(l);
    edit(lines);
    const std::filesystem::path file = dir_ / name;
    std::ofstream out(file);
    for (const std::string& l : lines) out << l << "\n";
    return file;
  }

  static inline std::unique_ptr<pc::RobotSpec> robot_;
  static inline std::unique_ptr<pc::FemModel> model_;
  static inline std::unique_ptr<pc::GeneratedRobot> generated_;
  static inline std::filesystem::path dir_;
  static inline pc::SimulateSummary summary_;
};

std::vector<std::string> lines_of(const std::string& text) {
  std::istringstream in(text);
  std::vector<std::string> out;
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

TEST_F(Replay, SimulateThenEstimateWritesTheEstimatesAndComparesWithMarkersAndForce) {
  pc::ReplayRequest r = request();
  r.markers = dir_ / "markers.trc";
  r.marker_sites = dir_ / "markers.trc.sites";
  r.force_log = dir_ / "force.csv";
  const auto out = dir_ / "estimate";
  const pc::ReplaySummary s = pc::replay_to_directory(*generated_, *model_, r, out);
  EXPECT_EQ(s.samples, 501u);
  EXPECT_EQ(s.contact_case, "tip");
  EXPECT_GT(s.updates, 400u);  // the gate and the first sample aside, every sample updates
  EXPECT_GT(s.realtime_factor, 0.0);
  for (const auto& f : s.files) EXPECT_TRUE(std::filesystem::exists(f)) << f;
  const std::vector<std::string> rows = lines_of(read_text(out / "estimates.csv"));
  ASSERT_EQ(rows.size(), 502u);
  EXPECT_EQ(rows[0], "t,case,fx,fy,fz,xi0,xi1,xi2,xi3,xi4,xi5,nis,status");
  EXPECT_EQ(rows[1].substr(0, 6), "0,tip,");
  const auto report = nlohmann::json::parse(read_text(out / "report.json"));
  for (const char* key : {"samples", "marker_rms_m", "force_rms_error_n", "force_rel_rms_error", "nis_mean", "realtime_factor"})
    EXPECT_TRUE(report.contains(key)) << key;
  // The markers are noise-free and the camera frame is the model's: the registration is exact, and
  // the shape error is the estimator's, well below the motion (0.26 mm against 3 mm when written).
  EXPECT_EQ(s.strategy, "StaticLeastSquares");
  EXPECT_LT(*s.registration_rms_m, 1e-9);
  EXPECT_LT(*s.marker_rms_m, 0.2 * summary_.max_probe_displacement);
  // The bending forces are seen (errors 0.33 and 0.14 of their RMS when written); the axial one
  // barely turns an IMU and stays near the prior's zero, so its error is about its RMS.
  EXPECT_LT(s.force_axis_rms_error_n->x(), 0.5 * s.force_axis_rms_n->x());
  EXPECT_LT(s.force_axis_rms_error_n->y(), 0.5 * s.force_axis_rms_n->y());
  const pc::MarkerRecord estimated = pc::read_markers(out / "markers_estimated.trc");
  EXPECT_EQ(estimated.markers, (std::vector<std::string>{"tip", "top", "mid", "low"}));
  EXPECT_TRUE(std::filesystem::exists(out / "shapes" / "step_000000.vtu"));
  // the same log from standard input: one line per line, the file's rows
  std::istringstream in(read_text(dir_ / "sensors.csv"));
  std::ostringstream estimates;
  const pc::ReplaySummary streamed = pc::replay_stream(*generated_, request(), in, "<stdin>", estimates);
  EXPECT_EQ(streamed.samples, 501u);
  EXPECT_EQ(estimates.str(), read_text(out / "estimates.csv"));
}

TEST_F(Replay, MissingCellsMaskTheirImuAndARestRecordLetsTheLogStartDeformed) {
  // sample 100: IMU a's gyro z missing; sample 200: both IMUs missing
  const auto log = edited_log("masked.csv", [](std::vector<std::string>& l) {
    auto cells = [](const std::string& line) {
      std::vector<std::string> c;
      std::stringstream s(line);
      for (std::string x; std::getline(s, x, ',');) c.push_back(x);
      return c;
    };
    auto join = [](const std::vector<std::string>& c) {
      std::string s;
      for (std::size_t i = 0; i < c.size(); ++i) s += (i ? "," : "") + c[i];
      return s;
    };
    std::vector<std::string> a = cells(l[101]);
    a[6] = "";
    l[101] = join(a);
    std::vector<std::string> b = cells(l[201]);
    for (std::size_t i = 1; i < b.size(); ++i) b[i] = "nan";
    l[201] = join(b);
  });
  pc::ReplayRequest r = request();
  r.log = log;
  const auto out = dir_ / "masked";
  pc::replay_to_directory(*generated_, *model_, r, out);
  const std::vector<std::string> rows = lines_of(read_text(out / "estimates.csv"));
  EXPECT_EQ(rows[101].substr(rows[101].rfind(',') + 1), "masked");
  EXPECT_EQ(rows[201].substr(rows[201].rfind(',') + 1), "predict_only");
  for (const std::string& row : rows) EXPECT_EQ(row.find("nan"), std::string::npos) << row;

  // Noise-free readings: at rest every IMU reads g upward; the log starts with IMU b turned by
  // 0.01 rad about x. Its first measurement is that rotation relative to rest, theta x p (imu.hpp),
  // with the rest record; without, the first sample is taken as rest.
  const std::vector<pc::ImuPlate>& plates = generated_->plates;
  pc::SensorLog rest;
  rest.imus = {"a", "b"};
  rest.t = {0.0};
  rest.accel = Eigen::Vector3d(0, 0, 9.80665).replicate(2, 1);
  rest.gyro = Eigen::VectorXd::Zero(6);
  const Eigen::Vector3d theta(0.01, 0, 0);
  Eigen::VectorXd accel = rest.accel, gyro = Eigen::VectorXd::Zero(6);
  accel.segment<3>(3) = Eigen::AngleAxisd(theta.norm(), theta.normalized()).inverse() * Eigen::Vector3d(0, 0, 9.80665);
  pc::ImuLogFrontEnd with(plates, true), without(plates, true);
  with.set_rest(rest, "rest.csv");
  const Eigen::VectorXd y = with.measure(1.0, accel, gyro), y0 = without.measure(1.0, accel, gyro);
  const proprio::MeasurementLayout layout{2, true};
  EXPECT_LT((y.segment<3>(layout.displacement_row(1)) - theta.cross(plates[1].p_ij)).norm(), 1e-12 * plates[1].p_ij.norm());
  EXPECT_LT((y.segment<3>(layout.displacement_row(1) + 3) - theta.cross(plates[1].p_jk)).norm(), 1e-12 * plates[1].p_jk.norm());
  EXPECT_LT(y.segment<6>(layout.displacement_row(0)).norm(), 1e-15);
  EXPECT_LT(y0.norm(), 1e-15);
  rest.accel.col(0).segment<3>(3).setConstant(std::nan(""));
  EXPECT_EQ(error_message([&] { with.set_rest(rest, "rest.csv"); }),
            "rest.csv: IMU `b` has no complete sample with a nonzero accelerometer reading, so no rest orientation");
}

TEST_F(Replay, BadLogsAreRefusedWithFileLineAndColumn) {
  const auto extra = edited_log("extra.csv", [](std::vector<std::string>& l) {
    for (auto& line : l) line += ",0";
    l[0] = l[0].substr(0, l[0].size() - 2) + ",c.ax";
  });
  pc::ReplayRequest r = request();
  r.log = extra;
  EXPECT_NE(error_message([&] { pc::replay_to_directory(*generated_, *model_, r, dir_ / "x"); })
                .find("extra.csv: line 1, column 14: `c.ax` is not a column of robot `tiny`'s sensor log"),
            std::string::npos);
  const auto text = edited_log("text.csv", [](std::vector<std::string>& l) { l[3].replace(l[3].find(','), 1, ",x"); });
  r.log = text;
  EXPECT_NE(error_message([&] { pc::replay_to_directory(*generated_, *model_, r, dir_ / "x"); })
                .find("text.csv: line 4, column 2 (`a.ax`): `x"),
            std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(dir_ / "x"));
  // the stream stops at its first bad row, after the rows before it
  std::istringstream in(read_text(text));
  std::ostringstream estimates;
  EXPECT_NE(error_message([&] { pc::replay_stream(*generated_, request(), in, "<stdin>", estimates); })
                .find("<stdin>: line 4, column 2 (`a.ax`)"),
            std::string::npos);
  EXPECT_EQ(lines_of(estimates.str()).size(), 3u);
  std::istringstream backwards("t,a.ax,a.ay,a.az,a.gx,a.gy,a.gz,b.ax,b.ay,b.az,b.gx,b.gy,b.gz\n0.002,0,0,9.8,0,0,0,0,0,9.8,0,0,0\n"
                               "0.001,0,0,9.8,0,0,0,0,0,9.8,0,0,0\n");
  EXPECT_EQ(error_message([&] { pc::replay_stream(*generated_, request(), backwards, "<stdin>", estimates); }),
            "<stdin>: line 3, column 1 (`t`): time 0.001 s is not after 0.002 s on line 2 (times must increase strictly)");
}

TEST(ReplayRequest, BadRequestsAreRefusedByNameBeforeAnyWork) {
  const pc::RobotSpec robot = pc::load_robot(std::filesystem::path(PROPRIO_GENERATED_DATA_DIR) / "tiny.yaml");
  auto request = [](const std::string& contact_case) {
    pc::ReplayRequest r;
    r.contact_case = contact_case;
    return r;
  };
  EXPECT_EQ(error_message([&] { pc::replay_case(robot, request("side")); }),
            "--case: `side` is not a contact case of robot `tiny` (mid, tip)");
  EXPECT_EQ(error_message([&] { pc::replay_case(robot, request("")); }),
            "robot `tiny` has 2 contact cases: choose one with --case NAME (mid, tip)");
  pc::ReplayRequest moving = request("tip");
  moving.moving = true;
  EXPECT_NE(error_message([&] { pc::replay_case(robot, moving); }).find("--moving: the moving-contact estimator"), std::string::npos);
  pc::ReplayRequest half = request("tip");
  half.markers = "markers.trc";
  EXPECT_EQ(error_message([&] { pc::replay_case(robot, half); }), "--markers needs --marker-sites FILE");
  EXPECT_EQ(pc::replay_case(robot, request("mid")), "mid");
}

}  // namespace
