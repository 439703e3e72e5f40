// Runs the `proprio` program as a user would and checks its JSON and its errors.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "support/scratch_files.hpp"

namespace {

namespace fs = std::filesystem;

struct Result {
  int exit_code = -1;
  std::string out;  // stdout and stderr together
};

Result run(const std::string& args) {
  const std::string cmd = std::string(PROPRIO_CLI) + " " + args + " 2>&1";
  Result r;
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) return r;
  char buf[4096];
  while (std::fgets(buf, sizeof buf, pipe)) r.out += buf;
  const int status = pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return r;
}

const fs::path& scratch() {
  static const proprio::test::ScratchFolder dir("proprio_cli_test");
  return dir.path();
}

// A coarse cantilever so that the program's tests take a second, not a minute.
const char* kCoarseBar = R"(name: coarse_bar
geometry: {kind: box, size: [0.01, 0.01, 0.1]}
mesh: {element: tet10, size: 0.005}
material: {youngs_modulus: 1.0e6, poisson_ratio: 0.3, density: 1000, rayleigh: {mass: 0.5, stiffness: 0.001}}
fixed: [{plane: {point: [0, 0, 0], normal: [0, 0, 1]}}]
contacts: [{name: tip, region: {plane: {point: [0, 0, 0.1], normal: [0, 0, 1]}}}]
simulation: {dt: 0.001}
)";

fs::path write_robot(const std::string& name, const std::string& text) {
  const fs::path p = scratch() / (name + ".yaml");
  std::ofstream(p) << text;
  return p;
}

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const auto at = s.find(from);
  if (at == std::string::npos) ADD_FAILURE() << "test setup: '" << from << "' not in the robot text";
  else s.replace(at, from.size(), to);
  return s;
}

TEST(Cli, MeshReportsSizesAsJson) {
  const Result r = run("mesh " + write_robot("bar", kCoarseBar).string() + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["robot"], "coarse_bar");
  EXPECT_EQ(j["element"], "tet10");
  EXPECT_GT(j["elements"].get<int>(), 0);
  // dof = 3 x (nodes - clamped nodes)
  EXPECT_EQ(j["dof"].get<int>(), 3 * (j["nodes"].get<int>() - j["clamped_nodes"].get<int>()));
  EXPECT_NEAR(j["quality"]["volume_total_m3"].get<double>(), 1e-5, 1e-9);
}

TEST(Cli, StaticTipDeflectionMatchesBeamTheory) {
  // F L^3 / (3 E I) for the square section: I = a^4 / 12.
  const double F = 1e-3, L = 0.1, E = 1e6, a = 0.01, I = a * a * a * a / 12;
  const Result r = run("static " + write_robot("bar", kCoarseBar).string() +
                       " --force tip=0.001,0,0 --probe 0.005,0.005,0.1 --json");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  const double ux = j["displacement"][0].get<double>();
  EXPECT_NEAR(ux, F * L * L * L / (3 * E * I), 0.05 * F * L * L * L / (3 * E * I));
  EXPECT_LT(std::abs(j["displacement"][1].get<double>()), 1e-3 * ux);
  EXPECT_EQ(j["probe"][2].get<double>(), 0.1);
}

TEST(Cli, ModesAreAscendingAndMatchTheFirstBendingFrequency) {
  const double L = 0.1, E = 1e6, a = 0.01, I = a * a * a * a / 12, rho = 1000, A = a * a;
  const double f1 = 1.8751 * 1.8751 / (2 * M_PI) * std::sqrt(E * I / (rho * A * L * L * L * L));
  const Result r = run("modes " + write_robot("bar", kCoarseBar).string() + " --count 4 --json");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto f = nlohmann::json::parse(r.out)["frequencies_hz"].get<std::vector<double>>();
  ASSERT_EQ(f.size(), 4u);
  for (std::size_t i = 1; i < f.size(); ++i) EXPECT_LE(f[i - 1], f[i]);
  EXPECT_NEAR(f[0], f1, 0.05 * f1);  // two equal bending modes (square section)
  EXPECT_NEAR(f[1], f1, 0.05 * f1);
}

// MATH.md §11: place reports every pair of cases' separation, and --objective identification
// improves the worst pair over the observability placement (four segments, two IMUs, r = 6).
TEST(Cli, PlaceForIdentificationReportsAndImprovesTheWorstPair) {
  const std::string robot =
      write_robot("segments", replace(replace(kCoarseBar, "[{name: tip, region: {plane: {point: [0, 0, 0.1], normal: [0, 0, 1]}}}]",
                                              "[{segments: {axis: z, from: 0.0, to: 0.1, count: 4, prefix: seg}}]"),
                                      "simulation: {dt: 0.001}\n", "simulation: {dt: 0.001}\nreduction: {max_order: 6}\n"))
          .string();
  auto worst = [&](const std::string& objective) {
    const Result r = run("place " + robot + " --count 2 --max-candidates 24 --objective " + objective + " --json");
    EXPECT_EQ(r.exit_code, 0) << r.out;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j.at("objective"), objective);
    EXPECT_TRUE(j.at("rank_condition").get<bool>());
    EXPECT_EQ(j.at("case_separations").size(), 6u);
    for (const auto& p : j.at("confusable_pairs")) EXPECT_LT(p.at("separation").get<double>(), 1.0);
    return j.at("case_separations").at(0).at("separation").get<double>();
  };
  const double observability = worst("observability"), identification = worst("identification");
  EXPECT_GT(identification, observability);
  const Result bad = run("place " + robot + " --count 2 --objective bogus");
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.out.find("--objective"), std::string::npos) << bad.out;
}

TEST(Cli, SimulateWritesGroundTruth) {
  const fs::path out = scratch() / "sim";
  // The IMU site is recorded as a probe; the inputs fade in over 0.2 s, so run past that.
  const std::string robot = std::string(kCoarseBar) + "sensors: {imus: [{name: imu0, at: [0.01, 0.005, 0.09]}]}\n";
  const Result r = run("simulate " + write_robot("bar", robot).string() +
                       " --duration 0.3 --seed 3 --snapshots 2 --out " + out.string() + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["steps"].get<long>(), 300);
  EXPECT_GT(j["max_probe_displacement_m"].get<double>(), 0.0);
  EXPECT_TRUE(fs::exists(out / "timeseries.csv"));
  EXPECT_TRUE(fs::exists(out / "scenario.json"));
  EXPECT_TRUE(fs::exists(out / "snapshots.pvd"));
}

TEST(Cli, ExportWritesMatrixMarketFiles) {
  const fs::path out = scratch() / "export";
  const Result r = run("export " + write_robot("bar", kCoarseBar).string() + " --case tip --out " + out.string());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  for (const char* f : {"M.mtx", "K.mtx", "A_e.mtx", "B_p.mtx", "model.json"}) EXPECT_TRUE(fs::exists(out / f)) << f;
  const Result bad = run("export " + write_robot("bar", kCoarseBar).string() + " --case nope --out " + out.string());
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.out.find("nope"), std::string::npos) << bad.out;
}

struct BadInput {
  const char* what;
  std::string robot;    // robot file text
  const char* command;  // the sub-command
  const char* options;  // after the robot file
  const char* message;  // expected in the output
};

// The case's name in ctest (gtest_discover_tests names a case by its printed parameter).
void PrintTo(const BadInput& b, std::ostream* os) { *os << b.what; }
class CliBadInput : public ::testing::TestWithParam<BadInput> {};

TEST_P(CliBadInput, ExitsNonZeroNamingTheProblem) {
  const BadInput& c = GetParam();
  const Result r = run(std::string(c.command) + " " + write_robot("bad", c.robot).string() + " " + c.options);
  EXPECT_EQ(r.exit_code, 1) << c.what << ": " << r.out;
  EXPECT_NE(r.out.find(c.message), std::string::npos) << c.what << ": expected '" << c.message << "' in:\n" << r.out;
  EXPECT_EQ(r.out.find("internal error"), std::string::npos) << r.out;
}

INSTANTIATE_TEST_SUITE_P(
    Cli, CliBadInput,
    ::testing::Values(
        BadInput{"missing key", replace(kCoarseBar, "mesh: {element: tet10, size: 0.005}\n", ""), "mesh", "--json", "mesh"},
        BadInput{"unknown key", replace(kCoarseBar, "simulation:", "simulashun:"), "mesh", "--json", "simulashun"},
        BadInput{"nu >= 0.5", replace(kCoarseBar, "poisson_ratio: 0.3", "poisson_ratio: 0.5"), "mesh", "--json",
                 "poisson_ratio"},
        BadInput{"E <= 0", replace(kCoarseBar, "youngs_modulus: 1.0e6", "youngs_modulus: -1"), "mesh", "--json",
                 "youngs_modulus"},
        BadInput{"no clamped node",
                 replace(kCoarseBar, "point: [0, 0, 0], normal", "point: [0, 0, -0.5], normal"), "mesh", "--json",
                 "fixed"},
        BadInput{"empty contact region",
                 replace(kCoarseBar, "point: [0, 0, 0.1], normal", "point: [0, 0, 0.7], normal"), "mesh", "--json",
                 "tip"},
        BadInput{"unreadable STL",
                 replace(kCoarseBar, "{kind: box, size: [0.01, 0.01, 0.1]}",
                         std::string("{kind: stl, path: ") + PROPRIO_TEST_DATA_DIR + "/not_an_stl.stl}"),
                 "mesh", "--json", "not_an_stl.stl"},
        BadInput{"non-watertight STL",
                 replace(kCoarseBar, "{kind: box, size: [0.01, 0.01, 0.1]}",
                         std::string("{kind: stl, path: ") + PROPRIO_TEST_DATA_DIR + "/cube_open.stl, scale: 0.001}"),
                 "mesh", "--json", "watertight"},
        BadInput{"unknown contact", kCoarseBar, "static", "--force nope=1,0,0 --probe 0.005,0.005,0.1", "nope"},
        BadInput{"probe outside", kCoarseBar, "static", "--force tip=1,0,0 --probe 1,1,1", "outside"},
        BadInput{"malformed force", kCoarseBar, "static", "--force tip=1,0 --probe 0.005,0.005,0.1", "--force"}));

// `proprio estimate --log -` (docs/replay.md) on the tiny cantilever of tests/generated: a robot
// piping its samples gets one line per line, the header for the header, for one case and for the
// moving contact.
TEST(Cli, EstimateFromStandardInputAnswersEveryLine) {
  const fs::path log = scratch() / "stream.csv";
  std::ofstream(log) << "t,a.ax,a.ay,a.az,a.gx,a.gy,a.gz,b.ax,b.ay,b.az,b.gx,b.gy,b.gz\n"
                        "0,0,0,9.81,0,0,0,0,0,9.81,0,0,0\n"
                        "0.001,0,0,9.81,0.01,0,0,,,,,,\n"
                        "0.002,0,0,9.81,0.01,0,0,0,0,9.81,0,0,0\n";
  const std::string robot = std::string(PROPRIO_GENERATED_DATA_DIR) + "/tiny.yaml";
  const Result r = run("estimate " + robot + " --log - --case tip < " + log.string());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto lines_of = [](const std::string& text) {
    std::istringstream in(text);
    std::vector<std::string> out;
    for (std::string l; std::getline(in, l);) out.push_back(l);
    return out;
  };
  const std::vector<std::string> got = lines_of(r.out);
  ASSERT_EQ(got.size(), 4u) << r.out;
  EXPECT_EQ(got[0], "t,case,fx,fy,fz,xi0,xi1,xi2,xi3,xi4,xi5,nis,status");
  EXPECT_EQ(got[2].substr(got[2].rfind(',') + 1), "masked");  // IMU b's empty cells
  // the moving contact over both cases: the active case per line, no xi
  const Result moving = run("estimate " + robot + " --log - --moving < " + log.string());
  ASSERT_EQ(moving.exit_code, 0) << moving.out;
  const std::vector<std::string> rows = lines_of(moving.out);
  ASSERT_EQ(rows.size(), 4u) << moving.out;
  EXPECT_EQ(rows[0], "t,case,fx,fy,fz,nis,status");
  EXPECT_EQ(rows[1].substr(0, 6), "0,mid,");
  const Result both = run("estimate " + robot + " --log - --moving --case tip < " + log.string());
  EXPECT_EQ(both.exit_code, 1);
  EXPECT_NE(both.out.find("--moving runs every contact case; it takes no --case"), std::string::npos) << both.out;
  const Result strategy = run("estimate " + robot + " --log - --case tip --strategy Kalman < " + log.string());
  EXPECT_EQ(strategy.exit_code, 1);
  EXPECT_NE(strategy.out.find("--strategy: `Kalman` is not a replay strategy"), std::string::npos) << strategy.out;
  const Result markers = run("estimate " + robot + " --log - --case tip --markers m.trc --marker-sites s.txt < " + log.string());
  EXPECT_EQ(markers.exit_code, 1);
  EXPECT_NE(markers.out.find("--log -: --markers"), std::string::npos) << markers.out;
}

TEST(Cli, MissingRobotFileIsAClearError) {
  const Result r = run("mesh /nonexistent/robot.yaml");
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_NE(r.out.find("/nonexistent/robot.yaml"), std::string::npos) << r.out;
}

TEST(Cli, HelpListsTheSubcommands) {
  const Result r = run("--help");
  EXPECT_EQ(r.exit_code, 0);
  for (const char* sub : {"mesh", "static", "modes", "simulate", "export", "estimate"})
    EXPECT_NE(r.out.find(sub), std::string::npos) << sub;
}

}  // namespace
