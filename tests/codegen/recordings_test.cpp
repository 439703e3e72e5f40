// Recordings (recordings.hpp): the CSV table and the sensor log, round trips and every bad file.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "proprio/codegen/recordings.hpp"
#include "support/error_message.hpp"
#include "support/scratch_files.hpp"

using namespace proprio::codegen;
using proprio::codegen::test::error_message;

namespace {

RobotSpec two_imus_one_chamber() {
  RobotSpec r;
  r.name = "finger";
  r.sensors.imus = {ImuSpec{"base", {}}, ImuSpec{"tip", {}}};
  r.actuation = {ChamberSpec{"c0", {}}};
  return r;
}

CsvTable table(const std::string& text) {
  std::istringstream in(text);
  return parse_csv_table(in, "log.csv");
}


std::string header() {
  std::string h;
  for (const std::string& c : sensor_log_columns(two_imus_one_chamber())) h += (h.empty() ? "" : ",") + c;
  return h;
}

std::string row(double t, const std::string& first_cell = "0.5") {
  std::ostringstream s;
  s << t << "," << first_cell;
  for (int c = 1; c < 12; ++c) s << "," << c;
  s << ",2e3";
  return s.str();
}

}  // namespace

TEST(CsvTable, ReadsNumbersAndMissingCells) {
  const CsvTable t = table("a, b ,c\r\n1,  , NaN\r\n\r\n+2.5,-3e-2,4\n");
  ASSERT_EQ(t.columns, (std::vector<std::string>{"a", "b", "c"}));
  ASSERT_EQ(t.rows(), 2u);
  EXPECT_EQ(t.lines, (std::vector<int>{2, 4}));
  EXPECT_EQ(t.values[0][1], 2.5);
  EXPECT_EQ(t.values[1][1], -3e-2);
  EXPECT_TRUE(std::isnan(t.values[1][0]));
  EXPECT_TRUE(std::isnan(t.values[2][0]));
  EXPECT_EQ(t.find("c"), 2);
  EXPECT_EQ(t.find("d"), -1);
}

TEST(CsvTable, BadFilesNameTheLineAndColumn) {
  EXPECT_EQ(error_message([] { table(""); }), "log.csv: no header row (the file is empty)");
  EXPECT_EQ(error_message([] { table("a,,c\n"); }), "log.csv: line 1, column 2: empty column name");
  EXPECT_EQ(error_message([] { table("a,b,a\n"); }), "log.csv: line 1, column 3: column `a` appears twice");
  EXPECT_EQ(error_message([] { table("a,b\n1,2\n3\n"); }), "log.csv: line 3: 1 cells, the header has 2");
  EXPECT_EQ(error_message([] { table("a,b\n1,2\n3,x4\n"); }), "log.csv: line 3, column 2 (`b`): `x4` is not a number");
  EXPECT_EQ(error_message([] { table("a,b\n1,2 3\n"); }), "log.csv: line 2, column 2 (`b`): `2 3` is not a number");
  EXPECT_EQ(error_message([] { table("a,b\n1,inf\n"); }), "log.csv: line 2, column 2 (`b`): `inf` is not a finite number");
  EXPECT_EQ(error_message([] { table("a,b\n1e999,1\n"); }), "log.csv: line 2, column 1 (`a`): `1e999` is not a finite number");
  EXPECT_EQ(error_message([] { read_csv_table("/nonexistent/dir/log.csv"); }), "/nonexistent/dir/log.csv: cannot open for reading");
}

TEST(SensorLog, ColumnsFollowTheRobotFile) {
  EXPECT_EQ(header(), "t,base.ax,base.ay,base.az,base.gx,base.gy,base.gz,tip.ax,tip.ay,tip.az,tip.gx,tip.gy,tip.gz,c0.p");
}

TEST(SensorLog, ColumnsInAnyOrderAndMissingSamples) {
  const RobotSpec robot = two_imus_one_chamber();
  // the columns reversed; tip.gz missing on the second sample
  std::vector<std::string> cols = sensor_log_columns(robot);
  std::string h, r1, r2;
  for (std::size_t i = cols.size(); i-- > 0;) {
    h += cols[i] + (i ? "," : "");
    r1 += std::to_string(i) + (i ? "," : "");
    r2 += (cols[i] == "tip.gz" ? std::string("") : std::to_string(10 + i)) + (i ? "," : "");
  }
  const SensorLog log = sensor_log_from_table(table(h + "\n" + r1 + "\n" + r2 + "\n"), robot);
  ASSERT_EQ(log.samples(), 2u);
  EXPECT_EQ(log.t[0], 0.0);
  EXPECT_EQ(log.t[1], 10.0);
  EXPECT_EQ(log.accel(0, 0), 1.0);   // base.ax: column 1 of the canonical order
  EXPECT_EQ(log.gyro(5, 0), 12.0);   // tip.gz
  EXPECT_TRUE(std::isnan(log.gyro(5, 1)));
  EXPECT_EQ(log.pressure(0, 1), 23.0);
}

TEST(SensorLog, WriteReadRoundTripIsExact) {
  const RobotSpec robot = two_imus_one_chamber();
  SensorLog log;
  log.imus = {"base", "tip"};
  log.chambers = {"c0"};
  const int n = 50;
  log.t.resize(n);
  log.accel = Eigen::MatrixXd::Random(6, n) * 9.81;
  log.gyro = Eigen::MatrixXd::Random(6, n) * 0.1;
  log.pressure = Eigen::MatrixXd::Random(1, n).cwiseAbs() * 2e4;
  for (int k = 0; k < n; ++k) log.t[static_cast<std::size_t>(k)] = 1e-3 * k + 1.0 / 3.0;
  log.accel(2, 7) = std::numeric_limits<double>::quiet_NaN();
  const proprio::test::ScratchFolder dir("proprio_recordings_test");
  const auto file = dir / "log.csv";
  write_sensor_log(file, log);
  SensorLog back = read_sensor_log(file, robot);
  std::filesystem::remove(file);
  ASSERT_EQ(back.samples(), log.samples());
  EXPECT_EQ(back.t, log.t);
  EXPECT_TRUE(std::isnan(back.accel(2, 7)));
  log.accel(2, 7) = back.accel(2, 7) = 0.0;
  EXPECT_EQ(back.accel, log.accel);
  EXPECT_EQ(back.gyro, log.gyro);
  EXPECT_EQ(back.pressure, log.pressure);
}

TEST(SensorLog, BadLogsNameTheProblem) {
  const RobotSpec robot = two_imus_one_chamber();
  auto from = [&](const std::string& text) { return [&robot, text] { sensor_log_from_table(table(text), robot); }; };
  const std::string h = header();
  EXPECT_EQ(error_message(from(h + "\n" + row(0.0) + "\n" + row(0.001) + "\n")), "");
  // an extra column, and why it is not one of the robot's
  const std::pair<std::string, std::string> extra[] = {
      {"tip.ax2", "IMU `tip` has the channels ax, ay, az, gx, gy, gz"},
      {"mid.ax", "`mid` names no IMU (base, tip) and no chamber (c0)"},
      {"c0.q", "chamber `c0` has the channel p"},
      {"time", "expected t, <imu>.ax/.ay/.az/.gx/.gy/.gz or <chamber>.p"},
  };
  for (const auto& [column, why] : extra)
    EXPECT_EQ(error_message(from(h + "," + column + "\n")),
              "log.csv: line 1, column 15: `" + column + "` is not a column of robot `finger`'s sensor log: " + why);
  EXPECT_EQ(error_message(from(h.substr(0, h.size() - 5) + "\n")), "log.csv: no column `c0.p` (chamber `c0` of robot `finger`)");
  EXPECT_EQ(error_message(from(h.substr(2) + "\n")), "log.csv: no column `t` (the time of robot `finger`)");
  EXPECT_EQ(error_message(from(h + "\n" + row(0.0) + "\n" + row(0.0) + "\n")),
            "log.csv: line 3, column 1 (`t`): time 0 s is not after 0 s on line 2 (times must increase strictly)");
  EXPECT_EQ(error_message(from(h + "\n" + row(0.002) + "\n" + row(0.001) + "\n")),
            "log.csv: line 3, column 1 (`t`): time 0.001 s is not after 0.002 s on line 2 (times must increase strictly)");
  EXPECT_EQ(error_message(from(h + "\n,1,2,3,4,5,6,7,8,9,10,11,12,13\n")), "log.csv: line 2, column 1 (`t`): the time is missing");
  EXPECT_EQ(error_message(from(h + "\n" + row(0.0, "abc") + "\n")), "log.csv: line 2, column 2 (`base.ax`): `abc` is not a number");
}

TEST(SensorLog, SizesMustAgreeToWrite) {
  SensorLog log;
  log.imus = {"a"};
  log.t = {0.0};
  log.accel.setZero(3, 1);
  log.gyro.setZero(2, 1);
  EXPECT_EQ(error_message([&] { write_sensor_log("unused.csv", log); }),
            "unused.csv: the sensor log's sizes disagree (1 samples, 1 IMUs, 0 chambers)");
}

namespace {

MarkerRecord three_markers(int frames) {
  MarkerRecord rec;
  rec.markers = {"m1", "tip", "base"};
  for (int k = 0; k < frames; ++k) rec.t.push_back(0.01 * k);
  rec.positions = Eigen::MatrixXd::Random(9, frames) * 0.2;
  rec.positions(4, 1) = std::numeric_limits<double>::quiet_NaN();  // tip's y not seen in frame 1
  return rec;
}

MarkerRecord trc(const std::string& text) {
  std::istringstream in(text);
  return parse_markers_trc(in, "run.trc");
}

const std::string kTrcHead =
    "PathFileType\t4\t(X/Y/Z)\trun.trc\n"
    "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n";

}  // namespace

TEST(Markers, CsvAndTrcRoundTrips) {
  const MarkerRecord rec = three_markers(20);
  const proprio::test::ScratchFolder dir("proprio_recordings_test");
  for (const char* name : {"markers.csv", "markers.trc"}) {
    const auto file = dir / name;
    write_markers(file, rec);
    const MarkerRecord back = read_markers(file);
    std::filesystem::remove(file);
    ASSERT_EQ(back.markers, rec.markers) << name;
    EXPECT_EQ(back.t, rec.t) << name;
    ASSERT_EQ(back.positions.cols(), rec.positions.cols()) << name;
    EXPECT_TRUE(std::isnan(back.positions(4, 1))) << name;
    for (Eigen::Index k = 0; k < rec.positions.size(); ++k) {
      if (k == rec.positions.rows() + 4) continue;
      // CSV exact in metres; TRC in millimetres: x * 1e3 * 1e-3 within a rounding
      EXPECT_NEAR(back.positions(k), rec.positions(k), std::string(name).ends_with(".csv") ? 0.0 : 1e-16) << name;
    }
  }
}

TEST(Markers, TrcInMetresAndRowsCutShort) {
  const MarkerRecord rec = trc(kTrcHead + "100\t100\t2\t2\tm\t100\t1\t2\nFrame#\tTime\ta\t\t\tb\t\t\n\t\tX1\tY1\tZ1\tX2\tY2\tZ2\n\n"
                               "1\t0\t1\t2\t3\t4\t5\t6\n2\t0.01\t1\t2\t3\n");
  ASSERT_EQ(rec.markers, (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(rec.positions(5, 0), 6.0);
  EXPECT_TRUE(std::isnan(rec.positions(3, 1)));  // b not seen in frame 2: the row ends after a
}

TEST(Markers, BadFilesNameTheLineAndColumn) {
  const std::string names = "Frame#\tTime\ta\t\t\tb\t\t\n\t\tX1\tY1\tZ1\tX2\tY2\tZ2\n";
  const std::string values = "100\t100\t2\t2\tmm\t100\t1\t2\n";
  const std::pair<std::string, std::string> cases[] = {
      {"", "run.trc: ends before its PathFileType line (line 1)"},
      {kTrcHead + "100\t100\t2\t2\tcm\t100\t1\t2\n" + names, "run.trc: line 3, column 5 (`Units`): units `cm`: expected mm or m"},
      {"PathFileType\t4\nDataRate\tNumMarkers\n100\t2\n" + names, "run.trc: line 2: no `Units` key among the header keys"},
      {kTrcHead + "100\t100\t2\ttwo\tmm\t100\t1\t2\n" + names,
       "run.trc: line 3, column 4 (`NumMarkers`): `two` is not a marker count (1 or more)"},
      {kTrcHead + values + "Frame#\tTime\ta\t\t\t\n\t\tX1\n",
       "run.trc: line 4, column 6: no name for marker 2 of the 2 that NumMarkers gives"},
      {kTrcHead + values + "Frame#\tTime\ta\t\t\ta\t\t\n\t\tX1\n", "run.trc: line 4, column 6: marker `a` appears twice"},
      {kTrcHead + values + names + "1\t0\t1\t2\tx\t4\t5\t6\n", "run.trc: line 6, column 5 (`a.z`): `x` is not a number"},
      {kTrcHead + values + names + "1\t0\t1\t2\t3\t4\t5\t6\t7\n",
       "run.trc: line 6: 9 cells, more than Frame#, Time and 3 x 2 coordinates"},
      {kTrcHead + values + names + "1\t0.02\t1\n2\t0.01\t1\n",
       "run.trc: line 7, column 2 (`Time`): time 0.01 s is not after 0.02 s on line 6 (times must increase strictly)"},
  };
  for (const auto& c : cases) EXPECT_EQ(error_message([&] { trc(c.first); }), c.second);
  EXPECT_EQ(error_message([] { markers_from_table(table("t,a.x,a.y\n0,1,2\n")); }), "log.csv: no column `a.z` (marker `a`)");
  EXPECT_EQ(error_message([] { markers_from_table(table("t,a.x,a.y,a.z,a.w\n")); }),
            "log.csv: line 1, column 5: `a.w` is not a marker column: expected t or <marker>.x, .y, .z");
  EXPECT_EQ(error_message([] { markers_from_table(table("a.x,a.y,a.z\n")); }), "log.csv: no column `t` (the time)");
}

TEST(ForceLog, RoundTripAndBadLogs) {
  ForceLog log;
  log.t = {0.0, 0.001, 0.002};
  log.force = Eigen::Matrix3Xd::Random(3, 3);
  log.force(1, 2) = std::numeric_limits<double>::quiet_NaN();
  const proprio::test::ScratchFolder dir("proprio_recordings_test");
  const auto file = dir / "force.csv";
  write_force_log(file, log);
  const ForceLog back = read_force_log(file);
  std::filesystem::remove(file);
  EXPECT_EQ(back.t, log.t);
  EXPECT_TRUE(std::isnan(back.force(1, 2)));
  EXPECT_EQ(back.force.col(0), log.force.col(0));
  EXPECT_EQ(error_message([] { force_log_from_table(table("t,fx,fy\n")); }), "log.csv: no column `fz` (the force's z component, N)");
  EXPECT_EQ(error_message([] { force_log_from_table(table("t,fx,fy,fz,mz\n")); }),
            "log.csv: line 1, column 5: `mz` is not a column of a force log: expected t, fx, fy, fz and optionally case");
  // the case each sample presses: written and read back, an empty cell unnamed, -1 none
  log.contact_case = {1, ForceLog::unnamed_case, ForceLog::no_case};
  write_force_log(file, log);
  EXPECT_EQ(read_force_log(file).contact_case, log.contact_case);
  std::filesystem::remove(file);
  EXPECT_TRUE(force_log_from_table(table("t,fx,fy,fz\n0,1,2,3\n")).contact_case.empty());
  EXPECT_EQ(error_message([] { force_log_from_table(table("t,fx,fy,fz,case\n0,1,2,3,0.5\n")); }),
            "log.csv: line 2, column 5 (`case`): 0.5 is not a contact case (a case's index in the robot file, or -1 for none)");
  EXPECT_EQ(error_message([] { force_log_from_table(table("t,fx,fy,fz,case\n0,1,2,3,-2\n")); }),
            "log.csv: line 2, column 5 (`case`): -2 is not a contact case (a case's index in the robot file, or -1 for none)");
  EXPECT_EQ(error_message([] { force_log_from_table(table("t,fx,fy,fz\n1,0,0,0\n1,0,0,0\n")); }),
            "log.csv: line 3, column 1 (`t`): time 1 s is not after 1 s on line 2 (times must increase strictly)");
}

// A recorded input's missing samples: linear in time between the samples seen, held at the ends.
TEST(FillMissingSamples, LinearBetweenTheSamplesSeenHeldAtTheEnds) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  Eigen::RowVectorXd v(6);
  v << nan, 1.0, nan, nan, 4.0, nan;
  fill_missing_samples({0.0, 1.0, 2.0, 3.0, 4.0, 5.0}, v, "p");
  EXPECT_EQ(v, (Eigen::RowVectorXd(6) << 1.0, 1.0, 2.0, 3.0, 4.0, 4.0).finished());
  Eigen::RowVectorXd none = Eigen::RowVectorXd::Constant(2, nan);
  EXPECT_EQ(error_message([&] { fill_missing_samples({0.0, 1.0}, none, "the column 'c.p'"); }),
            "the column 'c.p' has no sample: every cell is empty or NaN");
}
